//! FastSLAM 2.0's proposal tested as math: the conditioning against the
//! information form and, on a linear-Gaussian model, against the joint
//! closed form; the proposal of a particle against a brute-force
//! importance-sampling estimate of the pose posterior; the step's draw and
//! weights against the proposal; with no odometry noise, the same filter
//! as the motion proposal.

#![allow(clippy::unwrap_used, clippy::panic)]

use crate::support;

use nalgebra::{DMatrix, DVector};
use naps_geometry::sensor::{self, RangeBearing};
use naps_geometry::{Footprint, Gaussian2, Mat2, Mat2x3, Mat3, Pose2, Sector, Vec2, Vec3, wrap_angle};
use naps_particle::proposal::{condition, motion_prior, sample};
use naps_particle::{
    MeasurementNoise, Particle, ParticleConfig, ParticleFilter, ParticleScan, PoseGaussian, Proposal, draw, feature,
};
use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use rand_pcg::Pcg64;

fn rng(seed: u64) -> Pcg64 {
    Pcg64::new(0x5eed_0000_0000_0000 ^ u128::from(seed), 0x0a02_bdbf_7bb3_c0a7)
}

/// A symmetric positive-definite 3×3 matrix `L Lᵀ + εI` from nine numbers.
fn spd3(v: &[f64]) -> Mat3 {
    let l = Mat3::new(v[0].abs() + 0.1, 0.0, 0.0, v[1], v[2].abs() + 0.1, 0.0, v[3], v[4], v[5].abs() + 0.1);
    l * l.transpose() + Mat3::identity() * 1e-3
}

fn spd2(v: &[f64]) -> Mat2 {
    let l = Mat2::new(v[0].abs() + 0.1, 0.0, v[1], v[2].abs() + 0.1);
    l * l.transpose()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * (1.0 + a.abs().max(b.abs()))
}

proptest! {
    #![proptest_config(support::config(256, 0x2003))]

    /// The Kalman form `K = Σ H_xᵀ T⁻¹` used here equals the information form
    /// `Σ' = (H_xᵀ Q⁻¹ H_x + Σ⁻¹)⁻¹`, `μ' = μ + Σ' H_xᵀ Q⁻¹ ν` (the brief's
    /// and Montemerlo's notation), to 1e-9 relative; and the result is
    /// symmetric positive definite and no wider than the prior.
    #[test]
    fn conditioning_is_the_information_form(
        s in proptest::collection::vec(-1.0f64..1.0, 6),
        h in proptest::collection::vec(-2.0f64..2.0, 6),
        q in proptest::collection::vec(-0.5f64..0.5, 3),
        nu in proptest::collection::vec(-0.3f64..0.3, 2),
        mean in proptest::collection::vec(-0.5f64..0.5, 3),
    ) {
        let prior = PoseGaussian { mean: Vec3::new(mean[0], mean[1], mean[2]), cov: spd3(&s) };
        let h_x = Mat2x3::from_row_slice(&h);
        let q_z = spd2(&q);
        let nu = Vec2::new(nu[0], nu[1]);
        let (post, ln) = condition(&prior, &nu, &h_x, &q_z).unwrap();
        let qi = q_z.try_inverse().unwrap();
        let cov = (h_x.transpose() * qi * h_x + prior.cov.try_inverse().unwrap()).try_inverse().unwrap();
        let mut mu = prior.mean + cov * h_x.transpose() * qi * nu;
        mu[2] = wrap_angle(mu[2]);
        for i in 0..3 {
            prop_assert!(close(post.mean[i], mu[i], 1e-9), "mean {i}: {} vs {}", post.mean[i], mu[i]);
            for j in 0..3 {
                prop_assert!(close(post.cov[(i, j)], cov[(i, j)], 1e-9), "cov {i}{j}");
                prop_assert_eq!(post.cov[(i, j)], post.cov[(j, i)]);
            }
            prop_assert!(post.cov[(i, i)] <= prior.cov[(i, i)] * (1.0 + 1e-12));
        }
        prop_assert!(post.cov.cholesky().is_some());
        // ln N(ν; 0, H Σ Hᵀ + Q) written out.
        let t = h_x * prior.cov * h_x.transpose() + q_z;
        let want = -(std::f64::consts::TAU).ln() - 0.5 * t.determinant().ln()
            - 0.5 * nu.dot(&(t.try_inverse().unwrap() * nu));
        prop_assert!(close(ln, want, 1e-9), "ln {ln} vs {want}");
    }

    /// A linear-Gaussian model `z_j = A_j x + b_j + v_j`, `v_j ~ N(0, Q_j)`,
    /// three measurements: conditioning on them one after the other (each
    /// weight factor at the proposal conditioned on the ones before) gives
    /// the joint closed form — `Σ ln N(ν_j; 0, T_j) = ln N(z; A μ + b,
    /// A Σ Aᵀ + diag(Q_j))` and the batch posterior — to 1e-8 relative.
    /// (The product of factors all at the *predicted* pose would count the
    /// pose uncertainty three times; this test fails for it.)
    #[test]
    fn sequential_weight_is_the_joint_density(
        s in proptest::collection::vec(-1.0f64..1.0, 6),
        a in proptest::collection::vec(-2.0f64..2.0, 18),
        b in proptest::collection::vec(-1.0f64..1.0, 6),
        q in proptest::collection::vec(-0.5f64..0.5, 9),
        z in proptest::collection::vec(-1.0f64..1.0, 6),
        mean in proptest::collection::vec(-0.5f64..0.5, 3),
    ) {
        let prior = PoseGaussian { mean: Vec3::new(mean[0], mean[1], mean[2]), cov: spd3(&s) };
        let aj: Vec<Mat2x3> = (0..3).map(|j| Mat2x3::from_row_slice(&a[6 * j..6 * j + 6])).collect();
        let qj: Vec<Mat2> = (0..3).map(|j| spd2(&q[3 * j..3 * j + 3])).collect();
        let (mut g, mut ln) = (prior, 0.0);
        for j in 0..3 {
            // A heading near 0: keep the wrap out of the linear model.
            let nu = Vec2::new(z[2 * j], z[2 * j + 1]) - (aj[j] * g.mean + Vec2::new(b[2 * j], b[2 * j + 1]));
            let (next, l) = condition(&g, &nu, &aj[j], &qj[j]).unwrap();
            g = next;
            ln += l;
        }
        prop_assume!(g.mean[2].abs() < 3.0);
        let big_a = DMatrix::from_fn(6, 3, |r, c| aj[r / 2][(r % 2, c)]);
        let mut big_q = DMatrix::zeros(6, 6);
        for j in 0..3 {
            for (r, c) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                big_q[(2 * j + r, 2 * j + c)] = qj[j][(r, c)];
            }
        }
        let p0 = DMatrix::from_fn(3, 3, |r, c| prior.cov[(r, c)]);
        let m0 = DVector::from_fn(3, |r, _| prior.mean[r]);
        let innov = DVector::from_column_slice(&z) - (&big_a * &m0 + DVector::from_column_slice(&b));
        let cov = &big_a * &p0 * big_a.transpose() + &big_q;
        let chol = cov.clone().cholesky().unwrap();
        let ln_det: f64 = 2.0 * chol.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
        let want = -3.0 * std::f64::consts::TAU.ln() - 0.5 * ln_det - 0.5 * innov.dot(&chol.solve(&innov));
        prop_assert!(close(ln, want, 1e-8), "ln {ln} vs {want}");
        let gain = &p0 * big_a.transpose() * cov.clone().try_inverse().unwrap();
        let post_mean = &m0 + &gain * &innov;
        let post_cov = &p0 - &gain * &big_a * &p0;
        for i in 0..3 {
            prop_assert!(close(g.mean[i], post_mean[i], 1e-8), "mean {i}");
            for k in 0..3 {
                prop_assert!(close(g.cov[(i, k)], post_cov[(i, k)], 1e-8), "cov {i}{k}");
            }
        }
    }
}

const R_RANGE: f64 = 0.1 * 0.1;
const R_BEARING: f64 = 0.5 * std::f64::consts::PI / 180.0 * (0.5 * std::f64::consts::PI / 180.0);

fn noise() -> MeasurementNoise {
    MeasurementNoise::constant(Mat2::new(R_RANGE, 0.0, 0.0, R_BEARING))
}

fn filter_of(robots: &[Pose2], map: &[Gaussian2], proposal: Proposal, seed: u64) -> ParticleFilter {
    let mut c = ParticleConfig::new(robots.len(), 0.999, noise()).with_proposal(proposal);
    c.resample_below = 0.0;
    let particles = robots.iter().map(|r| Particle::new(*r, map.to_vec())).collect();
    ParticleFilter::from_particles(c, particles, rng(seed)).unwrap()
}

/// One constructed case: a robot, a control and its noise, two well
/// separated features 15–25 m ahead, seen by two sweeps mounted off the
/// robot, and a scan drawn from the model at a true pose drawn from the
/// motion model.
struct Case {
    start: Pose2,
    u: Pose2,
    q: Mat3,
    map: Vec<Gaussian2>,
    scan: ParticleScan,
}

fn case(v: &[f64], seed: u64) -> Case {
    let start = Pose2::new(v[0] * 5.0, v[1] * 5.0, v[2] * 3.0);
    let u = Pose2::new(2.0 + v[3], 0.3 * v[4], 0.2 * v[5]);
    let sd = [0.05 + 0.1 * v[6].abs(), 0.05 + 0.1 * v[7].abs(), (0.5 + 0.5 * v[8].abs()).to_radians()];
    let q = Mat3::from_diagonal(&Vec3::new(sd[0] * sd[0], sd[1] * sd[1], sd[2] * sd[2]));
    let predicted = start.compose(&u);
    let mounts = [Pose2::new(0.4, -0.2, -0.15), Pose2::new(0.5, 0.3, 0.2)];
    let mut r = rng(seed);
    let mut n = || draw::standard_normal(&mut r);
    let truth = start.compose(&Pose2::new(u.x + sd[0] * n(), u.y + sd[1] * n(), u.theta + sd[2] * n()));
    let mut map = Vec::new();
    let mut measurements = Vec::new();
    for (k, mount) in mounts.iter().enumerate() {
        let (range, bearing) = (15.0 + 10.0 * v[9 + k].abs(), (if k == 0 { -0.25 } else { 0.25 }) + 0.05 * v[11 + k]);
        let sensor = predicted.compose(mount);
        let mean =
            sensor.position() + range * Vec2::new((sensor.theta + bearing).cos(), (sensor.theta + bearing).sin());
        let var = 0.01 + 0.04 * v[13 + k].abs();
        map.push(Gaussian2::new(mean, Mat2::new(var, 0.0, 0.0, var)).unwrap());
        // The true feature drawn from its a-priori Gaussian, then measured with noise.
        let f = mean + var.sqrt() * Vec2::new(n(), n());
        let zt = sensor::observe(&truth.compose(mount), &f);
        let z = RangeBearing::new(zt.range + R_RANGE.sqrt() * n(), wrap_angle(zt.bearing + R_BEARING.sqrt() * n()));
        measurements.push((z, *mount));
    }
    let footprint = Footprint::single(Sector::new(40.0, 0.6).unwrap());
    Case { start, u, q, map, scan: ParticleScan { measurements, footprint } }
}

/// The pose posterior `p(x | z) ∝ N(x; x₀ ⊕ u, J Q Jᵀ) Π_j N(z_j; h(x ⊕ m_j,
/// μ_j), H_m Σ_j H_mᵀ + R)` (each feature marginalised with the pose known,
/// as the Rao-Blackwellised filter does), by self-normalised importance
/// sampling from the motion model: the weighted mean, covariance and the
/// effective sample size `(Σw)²/Σw²`.
fn importance_sampled(c: &Case, samples: usize, seed: u64) -> (Vec3, Mat3, f64) {
    let mut r = rng(seed);
    let sd = [c.q[(0, 0)].sqrt(), c.q[(1, 1)].sqrt(), c.q[(2, 2)].sqrt()];
    let mut xs = Vec::with_capacity(samples);
    let mut lw = Vec::with_capacity(samples);
    for _ in 0..samples {
        let w = [
            sd[0] * draw::standard_normal(&mut r),
            sd[1] * draw::standard_normal(&mut r),
            sd[2] * draw::standard_normal(&mut r),
        ];
        let x = c.start.compose(&Pose2::new(c.u.x + w[0], c.u.y + w[1], c.u.theta + w[2]));
        let mut l = 0.0;
        for ((z, mount), f) in c.scan.measurements.iter().zip(&c.map) {
            l += feature::predict(&x.compose(mount), f, &noise().r).unwrap().ln_density(z);
        }
        xs.push(x);
        lw.push(l);
    }
    let m = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = lw.iter().map(|l| (l - m).exp()).collect();
    let sum: f64 = w.iter().sum();
    let ess = sum * sum / w.iter().map(|x| x * x).sum::<f64>();
    let reference = c.start.compose(&c.u);
    let d = |x: &Pose2| Vec3::new(x.x - reference.x, x.y - reference.y, wrap_angle(x.theta - reference.theta));
    let mean_d: Vec3 = xs.iter().zip(&w).map(|(x, wi)| d(x) * *wi).sum::<Vec3>() / sum;
    let cov: Mat3 =
        xs.iter().zip(&w).map(|(x, wi)| (d(x) - mean_d) * (d(x) - mean_d).transpose() * *wi).sum::<Mat3>() / sum;
    (Vec3::new(reference.x, reference.y, reference.theta) + mean_d, cov, ess)
}

/// The proposal of a particle (two matches, two sweeps off the robot, so
/// the conditioning is sequential and relinearised, through the mount's
/// Jacobian) against the importance-sampled posterior on 24 constructed
/// cases (proptest, fixed seed). Tolerance: 5 standard errors of the
/// importance-sampling estimate, `5·√(Σ_ii/ESS)` for a mean and
/// `5·√((Σ_ii Σ_kk + Σ_ik²)/ESS)` for a covariance entry (the Gaussian
/// standard error of a sample covariance), with ESS the sampler's effective
/// sample size (asserted ≥ 1000, of 100 000 draws); the cases (features 15–25 m away, pose
/// σ ≤ 0.15 m, heading σ ≤ 1°) keep the linearisation's error `~σ²/range ≤ 0.0015 m` below
/// one standard error. Dropping the feature term `H_m Σ_f H_mᵀ` from `Q_z`,
/// the mount's Jacobian, or the relinearisation fails it.
#[test]
fn proposal_matches_importance_sampling() {
    let mut runner = TestRunner::new(support::config(24, 0x1A2003));
    let strategy = (proptest::collection::vec(-1.0f64..1.0, 15), 0u64..1 << 32);
    runner
        .run(&strategy, |(v, seed)| {
            let c = case(&v, seed);
            let f = filter_of(&[c.start], &c.map, Proposal::Measurement, 1);
            let p = f.proposal(0, &c.u, &c.q, &c.scan).unwrap();
            prop_assert_eq!(&p.matched, &vec![Some(0), Some(1)]);
            let (mean, cov, ess) = importance_sampled(&c, 100_000, seed ^ 0xabc);
            prop_assert!(ess >= 1000.0, "importance sampling ESS {ess}");
            let g = p.gaussian;
            for i in 0..3 {
                let dm = if i == 2 { wrap_angle(g.mean[i] - mean[i]) } else { g.mean[i] - mean[i] };
                let tol = 5.0 * (cov[(i, i)] / ess).sqrt();
                prop_assert!(dm.abs() <= tol, "mean {i}: proposal {} vs IS {} (tol {tol})", g.mean[i], mean[i]);
                for k in 0..3 {
                    let tol = 5.0 * ((cov[(i, i)] * cov[(k, k)] + cov[(i, k)].powi(2)) / ess).sqrt();
                    let dc = g.cov[(i, k)] - cov[(i, k)];
                    prop_assert!(
                        dc.abs() <= tol,
                        "cov {i}{k}: proposal {} vs IS {} (tol {tol})",
                        g.cov[(i, k)],
                        cov[(i, k)]
                    );
                }
            }
            Ok(())
        })
        .unwrap();
}

/// The step draws the pose as `μ + L n` from the proposal, `n` the first
/// three normals of the stream (the draws contract is the motion
/// proposal's), and the weights' ratio is the ratio of the proposals'
/// `exp(log_increment)` — the weight does not depend on the drawn pose.
#[test]
fn the_step_draws_from_the_proposal_and_weighs_by_it() {
    let c = case(&[0.3, -0.2, 0.4, 0.1, -0.5, 0.2, 0.6, -0.4, 0.3, 0.5, -0.1, 0.2, 0.7, 0.4, -0.6], 77);
    let starts = [c.start, c.start.compose(&Pose2::new(0.1, -0.05, 0.004))];
    let mut f = filter_of(&starts, &c.map, Proposal::Measurement, 9);
    let proposals: Vec<_> = (0..2).map(|i| f.proposal(i, &c.u, &c.q, &c.scan).unwrap()).collect();
    let mut r = rng(9);
    let normals: Vec<[f64; 3]> = (0..2)
        .map(|_| [draw::standard_normal(&mut r), draw::standard_normal(&mut r), draw::standard_normal(&mut r)])
        .collect();
    f.step(&c.u, &c.q, &c.scan).unwrap();
    for i in 0..2 {
        assert_eq!(f.robot(i), sample(&proposals[i].gaussian, &normals[i]).unwrap(), "particle {i}");
        assert_eq!(f.matched_at_last_step(i), &proposals[i].matched[..]);
    }
    let want = proposals[0].log_increment - proposals[1].log_increment;
    let got = f.log_weights()[0] - f.log_weights()[1];
    assert!((got - want).abs() < 1e-9, "log weight ratio {got} vs {want}");
    // Not a tautology: the two particles' increments differ.
    assert!(want.abs() > 1e-3, "{want}");
}

/// With no odometry noise the proposal is the predicted pose itself (`Σ =
/// 0`, `T = Q_z`): the measurement proposal is then the motion proposal, bit
/// for bit, weights and maps included.
#[test]
fn without_odometry_noise_the_two_proposals_agree() {
    let c = case(&[0.1, 0.2, -0.3, 0.4, 0.0, -0.2, 0.5, 0.5, 0.5, 0.2, 0.3, -0.4, 0.1, 0.9, 0.3], 5);
    let starts = [c.start, c.start.compose(&Pose2::new(0.3, 0.1, 0.01)), c.start.compose(&Pose2::new(-2.0, 1.0, 0.0))];
    let mut a = filter_of(&starts, &c.map, Proposal::Motion, 3);
    let mut b = filter_of(&starts, &c.map, Proposal::Measurement, 3);
    for _ in 0..3 {
        a.step(&c.u, &Mat3::zeros(), &c.scan).unwrap();
        b.step(&c.u, &Mat3::zeros(), &c.scan).unwrap();
        assert_eq!(a.particles(), b.particles());
        assert_eq!(a.log_weights(), b.log_weights());
    }
    // And the noise matters: with it, the two differ.
    let mut a = filter_of(&starts, &c.map, Proposal::Motion, 3);
    let mut b = filter_of(&starts, &c.map, Proposal::Measurement, 3);
    a.step(&c.u, &c.q, &c.scan).unwrap();
    b.step(&c.u, &c.q, &c.scan).unwrap();
    assert_ne!(a.particles(), b.particles());
}

/// The predicted pose's covariance is `J Q Jᵀ` with `J` the rotation by the
/// start heading (checked against the sample covariance of 20 000 motion
/// draws; tolerance 5 standard errors, `5·√((Σ_ii Σ_kk + Σ_ik²)/n)`).
#[test]
fn the_motion_prior_is_the_motion_model() {
    let start = Pose2::new(1.0, 2.0, 0.7);
    let u = Pose2::new(3.0, 0.5, 0.1);
    let q = Mat3::from_diagonal(&Vec3::new(0.09, 0.01, 0.0004));
    let g = motion_prior(&start, &u, &q);
    let mut r = rng(11);
    let n = 20_000;
    let d: Vec<Vec3> = (0..n)
        .map(|_| {
            let w = [
                0.3 * draw::standard_normal(&mut r),
                0.1 * draw::standard_normal(&mut r),
                0.02 * draw::standard_normal(&mut r),
            ];
            let x = start.compose(&Pose2::new(u.x + w[0], u.y + w[1], u.theta + w[2]));
            Vec3::new(x.x - g.mean[0], x.y - g.mean[1], wrap_angle(x.theta - g.mean[2]))
        })
        .collect();
    let cov: Mat3 = d.iter().map(|v| v * v.transpose()).sum::<Mat3>() / n as f64;
    for i in 0..3 {
        for k in 0..3 {
            let tol = 5.0 * ((g.cov[(i, i)] * g.cov[(k, k)] + g.cov[(i, k)].powi(2)) / n as f64).sqrt();
            assert!((cov[(i, k)] - g.cov[(i, k)]).abs() <= tol, "{i}{k}: {} vs {}", cov[(i, k)], g.cov[(i, k)]);
        }
    }
}
