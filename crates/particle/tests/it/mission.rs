//! The filter over a mission: the draws contract, bit-for-bit determinism,
//! and a small end-to-end run past four features.

#![allow(clippy::unwrap_used, clippy::panic)]

use naps_geometry::sensor::{self, RangeBearing};
use naps_geometry::{Footprint, Gaussian2, Mat2, Mat3, Pose2, Sector, Vec2, wrap_angle};
use naps_negative_info::Exact;
use naps_particle::draw::standard_normal;
use naps_particle::{MeasurementNoise, NegativeInfo, ParticleConfig, ParticleFilter, ParticleScan, ParticleStepReport};
use rand_pcg::Pcg64;
use std::sync::Arc;

fn rng(stream: u128) -> Pcg64 {
    Pcg64::new(0xcafe_f00d_d15e_a5e5, stream)
}

/// The odometry noise σ per step along and across (m), and of the heading (rad).
const SIGMA_XY: f64 = 0.05;
const SIGMA_THETA: f64 = 0.01;
/// The a-priori map's σ (m).
const MAP_SIGMA: f64 = 0.1;
const R_RANGE: f64 = 0.1;
const R_BEARING: f64 = 0.01;

fn noise() -> MeasurementNoise {
    MeasurementNoise::constant(Mat2::new(R_RANGE * R_RANGE, 0.0, 0.0, R_BEARING * R_BEARING))
}

fn sector() -> Sector {
    Sector::new(12.0, 1.2).unwrap()
}

/// The true features: a line of four, alternating sides of the x-axis, so
/// placed that every scan of the 20 m run sees one or two of them (two at
/// the end).
fn truth() -> Vec<Vec2> {
    vec![Vec2::new(10.0, 3.0), Vec2::new(16.0, -3.0), Vec2::new(22.0, 3.0), Vec2::new(28.0, -3.0)]
}

/// The a-priori map: each true feature displaced by `N(0, σ² I)`, σ = 0.2 m,
/// with that covariance.
fn prior_map(rng: &mut Pcg64) -> Vec<Gaussian2> {
    let s = MAP_SIGMA;
    truth()
        .iter()
        .map(|f| {
            let d = Vec2::new(s * standard_normal(rng), s * standard_normal(rng));
            Gaussian2::new(f + d, Mat2::from_diagonal_element(s * s)).unwrap()
        })
        .collect()
}

/// The odometry noise of every step (σ 0.1 m along and across, 0.02 rad).
fn q() -> Mat3 {
    Mat3::from_diagonal(&naps_geometry::Vec3::new(SIGMA_XY * SIGMA_XY, SIGMA_XY * SIGMA_XY, SIGMA_THETA * SIGMA_THETA))
}

/// A mission of `steps` steps of `u = (1, 0, 0)` from the origin: the true
/// poses (moved by `u + w`, `w` drawn as the simulator draws it) and the scans
/// (every true feature in the sector, with range and bearing noise).
fn mission(steps: usize, seed: u128) -> (Vec<Pose2>, Vec<ParticleScan>) {
    let mut world = rng(seed);
    let q = q();
    let mut x = Pose2::identity();
    let (mut poses, mut scans) = (Vec::new(), Vec::new());
    for _ in 0..steps {
        let w = [
            q[(0, 0)].sqrt() * standard_normal(&mut world),
            q[(1, 1)].sqrt() * standard_normal(&mut world),
            q[(2, 2)].sqrt() * standard_normal(&mut world),
        ];
        x = x.compose(&Pose2::new(1.0 + w[0], w[1], w[2]));
        let zs: Vec<RangeBearing> = truth()
            .iter()
            .filter(|f| sector().contains(&x, f))
            .map(|f| {
                let z = sensor::observe(&x, f);
                let (nr, nb) = (standard_normal(&mut world), standard_normal(&mut world));
                RangeBearing::new(z.range + R_RANGE * nr, wrap_angle(z.bearing + R_BEARING * nb))
            })
            .collect();
        poses.push(x);
        scans.push(ParticleScan::at_robot(&zs, Footprint::single(sector())));
    }
    (poses, scans)
}

fn explicit() -> NegativeInfo {
    NegativeInfo::Explicit { method: Arc::new(Exact::new(1e-9).unwrap()), prior_visibility: 0.9 }
}

/// One mission `seed`: its world (`mission`), its a-priori map and the
/// filter's generator are three streams of that seed.
fn run(
    particles: usize,
    ni: NegativeInfo,
    seed: u128,
    steps: usize,
) -> (ParticleFilter, Vec<Pose2>, Vec<ParticleStepReport>) {
    let (poses, scans) = mission(steps, 1000 + seed);
    let map = prior_map(&mut rng(2000 + seed));
    let config = ParticleConfig::new(particles, 0.99, noise()).with_negative_info(ni);
    let mut pf = ParticleFilter::new(config, Pose2::identity(), &Mat3::zeros(), &map, rng(seed)).unwrap();
    let reports = scans.iter().map(|scan| pf.step(&Pose2::new(1.0, 0.0, 0.0), &q(), scan).unwrap()).collect();
    (pf, poses, reports)
}

/// The documented draw order: `new` takes three normals per particle
/// (x, y, θ) and maps them through the Cholesky factor of the start
/// covariance; a step takes three more per particle, `w_k = √Q_kk·n_k`.
#[test]
fn the_draws_follow_the_contract() {
    let start = Pose2::new(1.0, 2.0, 0.5);
    let cov = Mat3::new(0.04, 0.01, 0.0, 0.01, 0.09, 0.0, 0.0, 0.0, 0.0025);
    let l = cov.cholesky().unwrap().l();
    let map = prior_map(&mut rng(8));
    let config = ParticleConfig::new(5, 0.95, noise());
    let mut pf = ParticleFilter::new(config, start, &cov, &map, rng(3)).unwrap();
    let mut replay = rng(3);
    let mut expected = Vec::new();
    for i in 0..5 {
        let n = naps_geometry::Vec3::new(
            standard_normal(&mut replay),
            standard_normal(&mut replay),
            standard_normal(&mut replay),
        );
        let d = l * n;
        let x = Pose2::new(start.x + d[0], start.y + d[1], wrap_angle(start.theta + d[2]));
        let got = pf.robot(i);
        assert!((got.x - x.x).abs() < 1e-12 && (got.y - x.y).abs() < 1e-12 && (got.theta - x.theta).abs() < 1e-12);
        expected.push(got);
    }
    let u = Pose2::new(1.0, 0.2, 0.1);
    let empty = ParticleScan::at_robot(&[], Footprint::single(sector()));
    let report = pf.step(&u, &q(), &empty).unwrap();
    assert_eq!(report.resamplings, 0, "no measurement, uniform weights: no resampling");
    let q = q();
    for (i, x) in expected.iter().enumerate() {
        let w: Vec<f64> = (0..3).map(|k| q[(k, k)].sqrt() * standard_normal(&mut replay)).collect();
        assert_eq!(pf.robot(i), x.compose(&Pose2::new(u.x + w[0], u.y + w[1], u.theta + w[2])));
    }
}

/// Same inputs and seed: the same bits, after 20 steps with resampling and
/// explicit negative information; another seed: other bits.
#[test]
fn two_runs_with_one_seed_are_bit_identical() {
    let (a, _, reports) = run(40, explicit(), 11, 20);
    let (b, _, _) = run(40, explicit(), 11, 20);
    assert!(reports.iter().any(|r| r.resamplings > 0), "the run should exercise resampling");
    let bits = |pf: &ParticleFilter| -> Vec<u64> {
        (0..pf.len())
            .flat_map(|i| {
                let x = pf.robot(i);
                [x.x.to_bits(), x.y.to_bits(), x.theta.to_bits(), pf.weights()[i].to_bits()]
            })
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    for i in 0..a.len() {
        assert_eq!(a.particles()[i], b.particles()[i]);
    }
    let (c, _, _) = run(40, explicit(), 12, 20);
    assert_ne!(bits(&a), bits(&c));
}

/// Dead reckoning on this straight line: the linearised position variance
/// after `n` unit steps is `n·σ_x² + n·σ_y² + σ_θ²·Σ_{m<n} m²` (the heading
/// error of step `k` displaces every later step sideways).
fn dead_reckoning_sigma(n: usize) -> f64 {
    let q = q();
    let sum_m2: f64 = (1..n).map(|m| (m * m) as f64).sum();
    (n as f64 * (q[(0, 0)] + q[(1, 1)]) + q[(2, 2)] * sum_m2).sqrt()
}

/// 200 particles, 20 steps past the four features, over 8 missions (seeds
/// 1–8; world, map and filter each a stream of the seed), with and without
/// explicit NI. Dead reckoning alone ends with a position error of σ_DR
/// ≈ 0.59 m (mean absolute ≈ 0.5 m: the error is mostly across track);
/// the map must do better:
///
/// - every mission's best particle is within σ_DR of the truth, and their
///   mean error is below σ_DR/2 (measured during development: means 0.14 m
///   and 0.16 m, missions' sd ≈ 0.08 m, so the standard error of a mean of
///   8 is ≈ 0.03 m and the bound is 4–5 of them away);
/// - the heading (observed through one or two bearings at a time) stays
///   within 3σ of dead reckoning's `σ_θ·√20` — a divergence check only:
///   without explicit NI, a particle that explains an a-priori feature by a
///   feature of its own can keep a heading error;
/// - with explicit NI the best particles carry fewer features of their own
///   (an a-priori feature in the footprint left unmatched costs
///   `ln(1 − v̂P_f)`): over the 8 missions, strictly fewer in total.
#[test]
fn end_to_end_the_map_beats_dead_reckoning() {
    let sigma = dead_reckoning_sigma(20);
    let sigma_theta = q()[(2, 2)].sqrt() * 20f64.sqrt();
    assert!((sigma - 0.589).abs() < 0.001, "σ_DR = {sigma}");
    let missions = 8;
    let mut own = [0usize; 2];
    for (k, ni) in [NegativeInfo::None, explicit()].into_iter().enumerate() {
        let label = format!("{ni:?}");
        let mut sum = 0.0;
        for seed in 1..=missions {
            let (pf, poses, reports) = run(200, ni.clone(), seed, 20);
            let end = poses[19];
            let best = pf.robot(pf.best());
            let err = (best.position() - end.position()).norm();
            let err_theta = wrap_angle(best.theta - end.theta).abs();
            assert!(err < sigma, "{label}, mission {seed}: position error {err} m, σ_DR {sigma} m");
            assert!(err_theta < 3.0 * sigma_theta, "{label}, mission {seed}: heading error {err_theta} rad");
            sum += err;
            own[k] += pf.particle(pf.best()).unwrap().features().len() - truth().len();
            assert!(reports.iter().all(|r| r.failed_particles == 0 && r.ni_evaluations + r.ni_skipped <= 200 * 4));
            assert!((pf.weights().iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(pf.ess() >= 1.0 && pf.ess() <= 200.0 + 1e-9);
        }
        let mean = sum / missions as f64;
        assert!(mean < 0.5 * sigma, "{label}: mean position error {mean} m, bound {} m", 0.5 * sigma);
    }
    assert!(own[1] < own[0], "own features of the best particles: {own:?} (without, with NI)");
}

/// `parents` tells where each particle came from: itself when a step does
/// not resample; under resampling a non-decreasing list (systematic
/// resampling walks the weights in order) whose children are copies of
/// their parent — the same pose and map for the same parent.
#[test]
fn parents_follow_the_resampling() {
    let (scans, map) = (mission(12, 1007).1, prior_map(&mut rng(2007)));
    for (below, resamples) in [(0.0, false), (1.0, true)] {
        let mut config = ParticleConfig::new(64, 0.99, noise()).with_negative_info(explicit());
        config.resample_below = below;
        let mut pf = ParticleFilter::new(config, Pose2::identity(), &Mat3::zeros(), &map, rng(7)).unwrap();
        assert_eq!(pf.parents(), (0..64).collect::<Vec<_>>(), "before any step");
        for scan in &scans {
            let report = pf.step(&Pose2::new(1.0, 0.0, 0.0), &q(), scan).unwrap();
            assert_eq!(report.resamplings == 1, resamples);
            let parents = pf.parents().to_vec();
            assert_eq!(parents.len(), 64);
            if !resamples {
                assert_eq!(parents, (0..64).collect::<Vec<_>>());
                continue;
            }
            assert!(parents.windows(2).all(|w| w[0] <= w[1]) && parents.iter().all(|&p| p < 64), "{parents:?}");
            for i in 1..64 {
                if parents[i] == parents[i - 1] {
                    let (a, b) = (pf.particle(i - 1).unwrap(), pf.particle(i).unwrap());
                    assert_eq!((a.robot(), a.features()), (b.robot(), b.features()), "particles {} and {i}", i - 1);
                }
            }
        }
    }
}
