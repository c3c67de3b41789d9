//! The weights on constructed cases: the negative-information factor, its
//! absence without it, the new-feature likelihood; the configuration's and
//! the step's errors.

#![allow(clippy::unwrap_used, clippy::panic)]

use naps_geometry::sensor::{self, RangeBearing};
use naps_geometry::{Footprint, Gaussian2, Mat2, Mat3, Pose2, Sector, Vec2};
use naps_negative_info::{Exact, FootprintProbability};
use naps_particle::{
    MeasurementNoise, NegativeInfo, Particle, ParticleConfig, ParticleError, ParticleFilter, ParticleScan,
};
use rand_pcg::Pcg64;
use std::sync::Arc;

const P_GATE: f64 = 0.99;

fn rng() -> Pcg64 {
    Pcg64::new(0xcafe_f00d_d15e_a5e5, 0x0a02_bdbf_7bb3_c0a7)
}

fn noise() -> MeasurementNoise {
    MeasurementNoise::constant(Mat2::new(0.04, 0.0, 0.0, 1e-4))
}

fn exact() -> Exact {
    Exact::new(1e-12).unwrap()
}

fn config(ni: NegativeInfo) -> ParticleConfig {
    let mut c = ParticleConfig::new(2, P_GATE, noise()).with_negative_info(ni);
    c.resample_below = 0.0; // never resample: the weights are what is tested
    c
}

fn explicit(v: f64) -> NegativeInfo {
    NegativeInfo::Explicit { method: Arc::new(exact()), prior_visibility: v }
}

fn g(x: f64, y: f64, sxx: f64, sxy: f64, syy: f64) -> Gaussian2 {
    Gaussian2::new(Vec2::new(x, y), Mat2::new(sxx, sxy, sxy, syy)).unwrap()
}

/// `ln N(ν; 0, S)` written out, for feature `f` seen from the known pose `x`.
fn ln_match(x: &Pose2, f: &Gaussian2, r: &Mat2, z: &RangeBearing) -> f64 {
    let (_, h) = sensor::observe_jacobians(x, &f.mean).unwrap();
    let s = h * f.cov * h.transpose() + r;
    let nu = z.difference(&sensor::observe(x, &f.mean));
    let d2 = nu.dot(&(s.try_inverse().unwrap() * nu));
    -(2.0 * std::f64::consts::PI).ln() - 0.5 * s.determinant().ln() - 0.5 * d2
}

fn sector() -> Sector {
    Sector::new(20.0, 0.5).unwrap()
}

/// Two particles at the same pose with the same detected feature 0; in
/// particle 0 feature 1 lies inside the footprint (not detected), in
/// particle 1 it lies far outside. Zero odometry noise: the step moves both
/// by exactly `u`. Their weight ratio is `(1 − v̂·P₀)/(1 − v̂·P₁)`, `P`
/// the reference quadrature of feature 1 in the robot's end-of-step frame,
/// written out here (for heading π/2: `(x, y) ↦ (y, −x)`).
#[test]
fn the_ni_factor_of_an_undetected_feature() {
    for (footprint, v) in [(Footprint::single(sector()), 0.8), (Footprint::along_step(sector(), 2.0, 3), 1.0)] {
        let start = Pose2::new(1.0, -1.0, std::f64::consts::FRAC_PI_2);
        let u = Pose2::new(2.0, 0.0, 0.0);
        let f0 = g(1.0, 9.0, 0.25, 0.0, 0.25);
        let inside = g(3.0, 12.0, 0.6, 0.2, 0.3);
        let outside = g(40.0, 12.0, 0.6, 0.2, 0.3);
        let particles = vec![Particle::new(start, vec![f0, inside]), Particle::new(start, vec![f0, outside])];
        let mut pf = ParticleFilter::from_particles(config(explicit(v)), particles, rng()).unwrap();
        let z = RangeBearing::new(8.1, 0.01);
        let scan = ParticleScan { measurements: vec![(z, Pose2::identity())], footprint };
        let report = pf.step(&u, &Mat3::zeros(), &scan).unwrap();
        let end = pf.robot(0);
        assert_eq!(end, pf.robot(1));
        assert!((end.x - 1.0).abs() < 1e-12 && (end.y - 1.0).abs() < 1e-12 && end.theta == std::f64::consts::FRAC_PI_2);
        assert_eq!(pf.matched_at_last_step(0), [Some(0)]);
        assert_eq!(pf.matched_at_last_step(1), [Some(0)]);
        // Feature 1 in the end-of-step frame, rotated by −π/2 by hand (cos π/2
        // rounds to 6e-17, which moves P by ~1e-15).
        let local = |f: &Gaussian2| {
            let d = f.mean - end.position();
            Gaussian2::new_unchecked(
                Vec2::new(d[1], -d[0]),
                Mat2::new(f.cov[(1, 1)], -f.cov[(0, 1)], -f.cov[(0, 1)], f.cov[(0, 0)]),
            )
        };
        let p_in = exact().swept_probability(&local(&inside), &footprint);
        let p_out = exact().swept_probability(&local(&outside), &footprint);
        assert!(p_in > 0.3, "the feature is well inside: P = {p_in}");
        assert_eq!(p_out, 0.0);
        let expected = (1.0 - v * p_in) / (1.0 - v * p_out);
        let ratio = (pf.log_weights()[0] - pf.log_weights()[1]).exp();
        assert!((ratio - expected).abs() < 1e-9, "ratio {ratio}, expected {expected}");
        assert!((pf.weights()[0] / pf.weights()[1] - expected).abs() < 1e-9);
        // Feature 1 of particle 1 is beyond the method's negligible level: skipped, not evaluated.
        assert_eq!((report.ni_evaluations, report.ni_skipped), (1, 1));
        assert_eq!((report.matches, report.new_features, report.resamplings), (2, 0, 0));
        assert_eq!(pf.best(), 1);
    }
}

/// Without explicit negative information the same undetected feature costs
/// nothing: the weight ratio is the ratio of the two match likelihoods,
/// computed by hand (the particles differ in feature 0 as well), and no
/// footprint probability is asked for.
#[test]
fn without_ni_the_weights_are_the_match_likelihoods() {
    let start = Pose2::new(0.0, 0.0, 0.0);
    let u = Pose2::new(1.0, 0.0, 0.0);
    let end = Pose2::new(1.0, 0.0, 0.0);
    let a0 = g(9.0, 0.0, 0.25, 0.0, 0.25);
    let b0 = g(9.3, 0.2, 0.4, 0.05, 0.3);
    let particles = vec![
        Particle::new(start, vec![a0, g(12.0, 2.0, 0.5, 0.0, 0.5)]),
        Particle::new(start, vec![b0, g(12.0, 40.0, 0.5, 0.0, 0.5)]),
    ];
    let mut pf = ParticleFilter::from_particles(config(NegativeInfo::None), particles, rng()).unwrap();
    let z = RangeBearing::new(8.1, 0.012);
    let scan = ParticleScan::at_robot(&[z], Footprint::single(sector()));
    let report = pf.step(&u, &Mat3::zeros(), &scan).unwrap();
    assert_eq!(pf.matched_at_last_step(0), [Some(0)]);
    assert_eq!(pf.matched_at_last_step(1), [Some(0)]);
    let r = noise().r;
    let expected = ln_match(&end, &a0, &r, &z) - ln_match(&end, &b0, &r, &z);
    let got = pf.log_weights()[0] - pf.log_weights()[1];
    assert!((got - expected).abs() < 1e-9, "log ratio {got}, expected {expected}");
    assert_eq!((report.ni_evaluations, report.ni_skipped), (0, 0));
    // The same particles with explicit NI: now the undetected feature counts.
    let particles = vec![
        Particle::new(start, vec![a0, g(12.0, 2.0, 0.5, 0.0, 0.5)]),
        Particle::new(start, vec![b0, g(12.0, 40.0, 0.5, 0.0, 0.5)]),
    ];
    let mut pf = ParticleFilter::from_particles(config(explicit(1.0)), particles, rng()).unwrap();
    pf.step(&u, &Mat3::zeros(), &scan).unwrap();
    assert!(pf.log_weights()[0] - pf.log_weights()[1] < expected - 0.1);
}

/// A measurement no feature is compatible with makes a new feature and
/// costs `ln p_new`: the density on the gate's boundary `χ²₂(p) = −2 ln(1 − p)`
/// for the `S` of the nearest feature. Particle 0 matches; particle 1, whose
/// feature 0 is 3 m off, declares a new feature.
#[test]
fn a_new_feature_is_as_likely_as_the_least_likely_match() {
    let start = Pose2::identity();
    let a0 = g(9.0, 0.0, 0.1, 0.0, 0.1);
    let b0 = g(9.0, 3.0, 0.1, 0.0, 0.1);
    let particles = vec![Particle::new(start, vec![a0]), Particle::new(start, vec![b0])];
    let mut pf = ParticleFilter::from_particles(config(NegativeInfo::None), particles, rng()).unwrap();
    let z = RangeBearing::new(9.05, 0.0);
    let scan = ParticleScan::at_robot(&[z], Footprint::single(sector()));
    let report = pf.step(&Pose2::identity(), &Mat3::zeros(), &scan).unwrap();
    assert_eq!(pf.matched_at_last_step(0), [Some(0)]);
    assert_eq!(pf.matched_at_last_step(1), [None]);
    assert_eq!((report.matches, report.new_features), (1, 1));
    let r = noise().r;
    let (_, h) = sensor::observe_jacobians(&start, &b0.mean).unwrap();
    let s = h * b0.cov * h.transpose() + r;
    let gate = -2.0 * (1.0 - P_GATE).ln();
    let ln_new = -(2.0 * std::f64::consts::PI).ln() - 0.5 * s.determinant().ln() - 0.5 * gate;
    let expected = ln_match(&start, &a0, &r, &z) - ln_new;
    let got = pf.log_weights()[0] - pf.log_weights()[1];
    assert!((got - expected).abs() < 1e-9, "log ratio {got}, expected {expected}");
    // The new feature sits where the measurement puts it.
    let made = pf.feature_position(1, 1).unwrap();
    assert!((made - Vec2::new(9.05, 0.0)).norm() < 1e-12);
    assert_eq!(pf.feature_position(0, 1), None);
}

fn assert_invalid(result: Result<ParticleFilter, ParticleError>, field: &str) {
    match result {
        Err(ParticleError::Invalid { what, .. }) | Err(ParticleError::NonFinite { what, .. }) => {
            assert!(what.contains(field), "{what} should name {field}")
        }
        Err(ParticleError::NotPositiveSemiDefinite { what, .. }) => assert!(what.contains(field)),
        // The measurement noise is checked by `MeasurementNoise::validate` (naps-geometry), its one check.
        Err(ParticleError::Geometry(
            naps_geometry::GeometryError::NonFinite { what, .. }
            | naps_geometry::GeometryError::OutOfRange { what, .. },
        )) => assert!(what.contains(field), "{what} should name {field}"),
        other => panic!("expected an error naming {field}, got {other:?}"),
    }
}

#[test]
fn bad_configurations_are_typed_errors_naming_the_field() {
    let map = [g(5.0, 0.0, 1.0, 0.0, 1.0)];
    let make = |c: ParticleConfig, cov: Mat3| ParticleFilter::new(c, Pose2::identity(), &cov, &map, rng());
    let ok = ParticleConfig::new(10, 0.95, noise());
    let zero = Mat3::zeros();
    assert!(make(ok.clone(), zero).is_ok());
    let mut c = ok.clone();
    c.particles = 0;
    assert_invalid(make(c, zero), "particles");
    for p in [0.0, 1.0, f64::NAN, -0.5] {
        let mut c = ok.clone();
        c.gate_probability = p;
        assert_invalid(make(c, zero), "gate_probability");
    }
    let mut c = ok.clone();
    c.noise.r[(1, 1)] = f64::NAN;
    assert_invalid(make(c, zero), "noise.r");
    let mut c = ok.clone();
    c.noise.r = Mat2::new(0.01, 0.1, 0.1, 0.01);
    assert_invalid(make(c, zero), "noise.r");
    let mut c = ok.clone();
    c.noise.range_per_metre = -1.0;
    assert_invalid(make(c, zero), "range_per_metre");
    let mut c = ok.clone();
    c.resample_below = 1.5;
    assert_invalid(make(c, zero), "resample_below");
    let c = ok.clone().with_negative_info(explicit(1.1));
    assert_invalid(make(c, zero), "prior_visibility");
    assert_invalid(make(ok.clone(), Mat3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0)), "start covariance");
    assert_invalid(make(ok.clone(), Mat3::from_diagonal_element(-1.0)), "start covariance");
    let bad_map = [Gaussian2::new_unchecked(Vec2::new(1.0, 1.0), Mat2::new(1.0, 0.0, 0.0, -1.0))];
    assert!(matches!(
        ParticleFilter::new(ok, Pose2::identity(), &zero, &bad_map, rng()),
        Err(ParticleError::Geometry(_))
    ));
}

/// A step with a bad input is refused and changes nothing, the generator
/// included: the next good step gives the bits an untouched clone gives.
#[test]
fn a_refused_step_changes_nothing() {
    let map = [g(5.0, 0.0, 1.0, 0.0, 1.0)];
    let cov = Mat3::from_diagonal_element(0.01);
    let mut pf =
        ParticleFilter::new(ParticleConfig::new(20, 0.95, noise()), Pose2::identity(), &cov, &map, rng()).unwrap();
    let twin = pf.clone();
    let q = Mat3::from_diagonal_element(0.01);
    let scan = ParticleScan::at_robot(&[RangeBearing::new(4.0, 0.0)], Footprint::single(sector()));
    let bad_scan = ParticleScan::at_robot(&[RangeBearing::new(f64::NAN, 0.0)], Footprint::single(sector()));
    let u = Pose2::new(1.0, 0.0, 0.0);
    assert!(matches!(pf.step(&u, &q, &bad_scan), Err(ParticleError::NonFinite { .. })));
    assert!(matches!(pf.step(&Pose2::new(f64::INFINITY, 0.0, 0.0), &q, &scan), Err(ParticleError::NonFinite { .. })));
    assert!(matches!(pf.step(&u, &Mat3::from_diagonal_element(-0.1), &scan), Err(ParticleError::Invalid { .. })));
    let mut twin = twin;
    pf.step(&u, &q, &scan).unwrap();
    twin.step(&u, &q, &scan).unwrap();
    for i in 0..pf.len() {
        assert_eq!(pf.robot(i), twin.robot(i));
        assert_eq!(pf.weights()[i].to_bits(), twin.weights()[i].to_bits());
    }
}

/// A measurement so far away that the new feature it makes cannot be
/// represented (`G_z R G_zᵀ` overflows) fails every particle: `Extinct`,
/// and the filter is unchanged.
#[test]
fn when_every_particle_fails_the_step_is_extinct() {
    let map = [g(5.0, 0.0, 1.0, 0.0, 1.0)];
    let mut pf =
        ParticleFilter::new(ParticleConfig::new(5, 0.95, noise()), Pose2::identity(), &Mat3::zeros(), &map, rng())
            .unwrap();
    let before = pf.clone();
    let scan = ParticleScan::at_robot(&[RangeBearing::new(1e300, 0.3)], Footprint::single(sector()));
    let err = pf.step(&Pose2::identity(), &Mat3::zeros(), &scan).unwrap_err();
    assert_eq!(err, ParticleError::Extinct { particles: 5 });
    assert_eq!(pf.particles(), before.particles());
    assert_eq!(pf.weights(), before.weights());
}

/// A measurement taken by a sweep behind the end pose is predicted from that
/// sweep's mount: measured exactly from there it matches, with the density
/// of `S` at the mounted sensor pose (from the end pose it would not match).
#[test]
fn a_swept_measurement_is_predicted_from_its_mount() {
    let footprint = Footprint::along_step(sector(), 3.0, 3);
    let robot = Pose2::new(2.0, 1.0, 0.4);
    let f0 = g(9.0, 4.0, 0.3, 0.05, 0.2);
    let f1 = g(10.0, -2.0, 0.3, 0.0, 0.3);
    let mount = footprint.mount(0);
    assert_eq!(mount, Pose2::new(-2.0, 0.0, 0.0));
    let sensor = robot.compose(&mount);
    let z = sensor::observe(&sensor, &f0.mean);
    let scan = ParticleScan::from_sweeps(&[z], footprint, &[0]).unwrap();
    assert_eq!(scan.measurements, [(z, mount)]);
    // Particle 1 holds feature 0 with twice the covariance: the log weight
    // ratio is that of the two match densities from the mounted sensor.
    let wide = g(9.0, 4.0, 0.6, 0.1, 0.4);
    let particles = vec![Particle::new(robot, vec![f0, f1]), Particle::new(robot, vec![wide, f1])];
    let mut pf = ParticleFilter::from_particles(config(NegativeInfo::None), particles, rng()).unwrap();
    pf.step(&Pose2::identity(), &Mat3::zeros(), &scan).unwrap();
    assert_eq!(pf.robot(0), robot);
    assert_eq!(pf.matched_at_last_step(0), [Some(0)]);
    assert_eq!(pf.matched_at_last_step(1), [Some(0)]);
    let r = noise().r;
    let expected = ln_match(&sensor, &f0, &r, &z) - ln_match(&sensor, &wide, &r, &z);
    let got = pf.log_weights()[0] - pf.log_weights()[1];
    assert!((got - expected).abs() < 1e-9, "log ratio {got}, expected {expected}");
    let from_robot = ln_match(&robot, &f0, &r, &sensor::observe(&robot, &f0.mean))
        - ln_match(&robot, &wide, &r, &sensor::observe(&robot, &f0.mean));
    assert!((from_robot - expected).abs() > 1e-3, "the test must tell the mount from the robot");
    // From the end pose instead, the same measurement would not match f0.
    let scan_at_robot = ParticleScan::at_robot(&[z], footprint);
    let particles = vec![Particle::new(robot, vec![f0, f1]), Particle::new(robot, vec![wide, f1])];
    let mut pf = ParticleFilter::from_particles(config(NegativeInfo::None), particles, rng()).unwrap();
    pf.step(&Pose2::identity(), &Mat3::zeros(), &scan_at_robot).unwrap();
    assert_eq!(pf.matched_at_last_step(0), [None]);
    // The sweep indices are checked.
    assert!(matches!(ParticleScan::from_sweeps(&[z], footprint, &[3]), Err(ParticleError::Invalid { .. })));
    assert!(matches!(ParticleScan::from_sweeps(&[z, z], footprint, &[0]), Err(ParticleError::Shape { .. })));
    let last = ParticleScan::from_sweeps(&[z], footprint, &[]).unwrap();
    assert_eq!(last.measurements[0].1, footprint.mount(2));
}
