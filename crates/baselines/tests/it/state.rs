//! The baselines on a `SlamState`: the filter step against the EKF's own
//! operations, swept scans (sensor mounts), range-growing noise, a short
//! mission, and the errors.

#![allow(clippy::unwrap_used, clippy::panic)]

use naps_baselines::{
    Baseline, BaselineError, Compatibility, Gates, Innovations, JcbbConfig, MatrixPrediction, Measurement,
    MeasurementNoise, Method, StatePrediction, TieBreak, jcbb,
};
use naps_ekf::SlamState;
use naps_geometry::{Footprint, Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Sector, Vec2, Vec3, sensor};

fn noise() -> MeasurementNoise {
    MeasurementNoise::constant(Mat2::new(0.03f64.powi(2), 0.0, 0.0, 0.002f64.powi(2)))
}

/// A robot at (0, 0) heading East with 0.5 m / 0.03 rad uncertainty and a
/// row of a-priori features 10 m apart ahead.
fn row_state(n: usize) -> SlamState {
    let mut s =
        SlamState::new(Pose2::identity(), &Mat3::from_diagonal(&Vec3::new(0.25, 0.25, 0.03f64.powi(2)))).unwrap();
    for k in 0..n {
        let mean = Vec2::new(8.0 + 4.0 * k as f64, -3.0 + 3.0 * k as f64);
        s.add_prior_feature(&Gaussian2::new(mean, Mat2::from_diagonal_element(0.09)).unwrap()).unwrap();
    }
    s
}

fn same_state(a: &SlamState, b: &SlamState) -> bool {
    let (pa, pb) = (a.covariance(), b.covariance());
    a.mean() == b.mean()
        && a.dim() == b.dim()
        && (0..a.dim()).all(|i| (0..a.dim()).all(|j| pa[(i, j)].to_bits() == pb[(i, j)].to_bits()))
}

fn q() -> Mat3 {
    Mat3::from_diagonal(&Vec3::new(0.01, 0.01, 1e-4))
}

#[test]
fn the_step_is_predict_update_augment() {
    for baseline in [Baseline::jcbb(0.95, noise()), Baseline::nearest_neighbour(0.95, noise())] {
        let mut state = row_state(3);
        let u = Pose2::new(1.0, 0.0, 0.0);
        // Truth: the robot 0.3 m off its estimate; features 0 and 2 seen, plus clutter.
        let truth = Pose2::new(1.3, -0.2, 0.01);
        let scan = [
            Measurement::at_robot(sensor::observe(&truth, &Vec2::new(8.0, -3.0))),
            Measurement::at_robot(RangeBearing::new(5.0, 0.9)),
            Measurement::at_robot(sensor::observe(&truth, &Vec2::new(16.0, 3.0))),
        ];
        // By hand with the EKF's own operations.
        let mut manual = state.clone();
        manual.predict(&u, &q()).unwrap();
        let assignment = vec![Some(0), None, Some(2)];
        let ji =
            StatePrediction::new(&manual, &scan, &noise()).unwrap().joint_innovation(&assignment).unwrap().unwrap();
        let d2 = ji.mahalanobis_sq();
        manual.update(&ji).unwrap();
        let created = manual.augment(&scan[1].z, &noise().r).unwrap();

        let out = baseline.step(&mut state, &u, &q(), &scan).unwrap();
        assert_eq!(out.assignment, assignment, "{:?}", baseline.method);
        assert_eq!(out.features, [Some(0), Some(created), Some(2)]);
        assert_eq!(out.mahalanobis_sq, d2);
        assert_eq!(out.search.is_some(), matches!(baseline.method, Method::Jcbb(_)));
        assert!(same_state(&state, &manual), "the step is not predict, update, augment");
        state.check_covariance().unwrap();
    }
}

#[test]
fn a_failed_step_leaves_the_state_unchanged() {
    let baseline = Baseline::jcbb(0.95, noise());
    let mut state = row_state(2);
    let before = state.clone();
    let good = [Measurement::at_robot(RangeBearing::new(8.0, -0.3))];
    let bad = [Measurement::at_robot(RangeBearing::new(f64::NAN, 0.0))];
    let err = baseline.step(&mut state, &Pose2::new(1.0, 0.0, 0.0), &q(), &bad).unwrap_err();
    assert!(matches!(err, BaselineError::NonFinite { what: "measurement", .. }), "{err}");
    let err = baseline.step(&mut state, &Pose2::new(f64::INFINITY, 0.0, 0.0), &q(), &good).unwrap_err();
    assert!(matches!(err, BaselineError::Ekf(_)), "{err}");
    let wrong_p = Baseline { gate_probability: 1.5, ..baseline };
    let err = wrong_p.step(&mut state, &Pose2::new(1.0, 0.0, 0.0), &q(), &good).unwrap_err();
    assert!(matches!(err, BaselineError::Geometry(_)), "{err}");
    assert!(err.to_string().contains("1.5"), "{err}");
    assert!(same_state(&state, &before));
}

/// A swept scan: each measurement is predicted from the sweep that took it
/// (`predict_measurement_mounted`, bit for bit), so the pairings are found;
/// read as taken at the robot, the same scan pairs worse.
#[test]
fn swept_measurements_are_predicted_from_their_sweep() {
    let state = {
        let mut s =
            SlamState::new(Pose2::new(0.0, 0.0, 0.0), &Mat3::from_diagonal(&Vec3::new(0.01, 0.01, 1e-5))).unwrap();
        for f in [Vec2::new(10.0, -2.0), Vec2::new(12.0, 1.0), Vec2::new(9.0, 3.0)] {
            s.add_prior_feature(&Gaussian2::new(f, Mat2::from_diagonal_element(0.0025)).unwrap()).unwrap();
        }
        s
    };
    let footprint = Footprint::along_step(Sector::new(20.0, 0.6).unwrap(), 4.0, 4);
    let sweeps = [0, 1, 3];
    let features = [Vec2::new(10.0, -2.0), Vec2::new(12.0, 1.0), Vec2::new(9.0, 3.0)];
    let zs: Vec<RangeBearing> = sweeps
        .iter()
        .zip(features)
        .map(|(&s, f)| sensor::observe(&state.robot().compose(&footprint.mount(s)), &f))
        .collect();
    let scan = Measurement::from_footprint(&zs, Some(&footprint), &sweeps).unwrap();
    assert_eq!(scan[0].mount, Pose2::new(-3.0, 0.0, 0.0));
    let prediction = StatePrediction::new(&state, &scan, &noise()).unwrap();
    for (j, m) in scan.iter().enumerate() {
        for f in 0..3 {
            let direct =
                state.predict_measurement_mounted(f, &noise().r, &state.robot(), &state.robot_cov(), &m.mount).unwrap();
            assert_eq!(*prediction.predicted(j, f).unwrap(), direct);
        }
    }
    let assoc = Baseline::jcbb(0.95, noise()).associate(&state, &scan).unwrap();
    assert_eq!(assoc.assignment, [Some(0), Some(1), Some(2)]);
    assert!(assoc.mahalanobis_sq() < 1e-12, "{}", assoc.mahalanobis_sq());
    let at_robot: Vec<Measurement> = zs.iter().map(|z| Measurement::at_robot(*z)).collect();
    let wrong = Baseline::jcbb(0.95, noise()).associate(&state, &at_robot).unwrap();
    assert!(wrong.pairings() < 3, "{:?}", wrong.assignment);
    // A star of a swept measurement lands where that sweep saw it.
    let mut s = state.clone();
    let lonely = [Measurement::new(RangeBearing::new(6.0, 0.5), footprint.mount(0))];
    let out = Baseline::jcbb(0.95, noise()).step(&mut s, &Pose2::identity(), &Mat3::zeros(), &lonely).unwrap();
    let expected = sensor::inverse_observe(&state.robot().compose(&footprint.mount(0)), &lonely[0].z);
    assert!((s.feature(out.features[0].unwrap()).unwrap() - expected).norm() < 1e-12);
}

#[test]
fn from_footprint_follows_the_scan_rule() {
    let zs = [RangeBearing::new(5.0, 0.0), RangeBearing::new(6.0, 0.1)];
    let footprint = Footprint::along_step(Sector::new(20.0, 0.4).unwrap(), 3.0, 3);
    let at_robot = Measurement::from_footprint(&zs, None, &[]).unwrap();
    assert!(at_robot.iter().all(|m| m.mount == Pose2::identity()));
    // No sweep indices: the last sweep (here at the robot) for all.
    let last = Measurement::from_footprint(&zs, Some(&footprint), &[]).unwrap();
    assert!(last.iter().all(|m| m.mount == footprint.mount(2)));
    let given = Measurement::from_footprint(&zs, Some(&footprint), &[0, 1]).unwrap();
    assert_eq!((given[0].mount, given[1].mount), (footprint.mount(0), footprint.mount(1)));
    assert_eq!(given[1].z, zs[1]);
    let err = Measurement::from_footprint(&zs, Some(&footprint), &[0]).unwrap_err();
    assert!(matches!(err, BaselineError::Shape { got: 1, expected: 2, .. }), "{err}");
    let err = Measurement::from_footprint(&zs, Some(&footprint), &[0, 3]).unwrap_err();
    assert!(matches!(err, BaselineError::Invalid { value: 3.0, .. }), "{err}");
    // Without a footprint there is one sweep, the robot's (as `Scan::check`).
    assert!(Measurement::from_footprint(&zs, None, &[0, 0]).is_ok());
    assert!(matches!(Measurement::from_footprint(&zs, None, &[0, 1]), Err(BaselineError::Invalid { value: 1.0, .. })));
}

/// `R` grows with range as the tree's `noise_at`: at the feature's predicted
/// distance from the sensor for gating, at the measured range for a star.
#[test]
fn range_growing_noise_is_the_trees() {
    let grow = MeasurementNoise { r: noise().r, range_per_metre: 0.01 };
    assert_eq!(grow.at(10.0)[(0, 0)], noise().r[(0, 0)] + (0.01f64 * 10.0) * (0.01 * 10.0));
    assert_eq!(grow.at(10.0)[(1, 1)], noise().r[(1, 1)]);
    let state = row_state(2);
    let mount = Pose2::new(-1.0, 0.5, 0.0);
    let scan = [Measurement::new(RangeBearing::new(9.0, -0.3), mount)];
    let prediction = StatePrediction::new(&state, &scan, &grow).unwrap();
    for f in 0..2 {
        let dist = (state.feature(f).unwrap() - state.robot().compose(&mount).position()).norm();
        let direct =
            state.predict_measurement_mounted(f, &grow.at(dist), &state.robot(), &state.robot_cov(), &mount).unwrap();
        assert_eq!(*prediction.predicted(0, f).unwrap(), direct);
    }
    let mut s = state.clone();
    let far = [Measurement::at_robot(RangeBearing::new(15.0, 1.0))];
    Baseline::jcbb(0.95, grow).step(&mut s, &Pose2::identity(), &Mat3::zeros(), &far).unwrap();
    let mut manual = state.clone();
    manual.augment(&far[0].z, &grow.at(15.0)).unwrap();
    assert!(same_state(&s, &manual));
}

/// A tiny deterministic normal generator (splitmix64, Box–Muller).
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sample(&mut self) -> f64 {
        let (a, b) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// A short mission: 12 steps of 1.5 m along a line of known features; both
/// baselines pair every detection of an a-priori feature with it, map the
/// clutter as new features, and end within 3σ of the true pose.
#[test]
fn a_short_mission_tracks_a_known_map() {
    let map: Vec<Vec2> = (0..6).map(|k| Vec2::new(6.0 + 5.0 * k as f64, if k % 2 == 0 { 2.0 } else { -2.0 })).collect();
    let sector = Sector::new(12.0, 0.7).unwrap();
    let (sr, sb) = (0.03, 0.002);
    let noise = MeasurementNoise::constant(Mat2::new(sr * sr, 0.0, 0.0, sb * sb));
    for baseline in [Baseline::jcbb(0.95, noise), Baseline::nearest_neighbour(0.95, noise)] {
        let mut rng = Normal(2001);
        let mut state = SlamState::new(Pose2::identity(), &Mat3::from_diagonal(&Vec3::new(0.04, 0.04, 1e-4))).unwrap();
        for f in &map {
            state.add_prior_feature(&Gaussian2::new(*f, Mat2::from_diagonal_element(0.04)).unwrap()).unwrap();
        }
        let mut truth = Pose2::new(0.1, -0.1, 0.005);
        let u = Pose2::new(1.5, 0.0, 0.0);
        let q = Mat3::from_diagonal(&Vec3::new(0.02f64.powi(2), 0.02f64.powi(2), 0.005f64.powi(2)));
        let (mut paired, mut created) = (0, 0);
        for step in 0..12 {
            truth = truth.compose(&Pose2::new(1.5 + 0.02 * rng.sample(), 0.02 * rng.sample(), 0.005 * rng.sample()));
            let mut scan: Vec<(Option<usize>, Measurement)> = map
                .iter()
                .enumerate()
                .filter(|(_, f)| sector.contains(&truth, f))
                .map(|(k, f)| {
                    let z = sensor::observe(&truth, f);
                    let z = RangeBearing::new(z.range + sr * rng.sample(), z.bearing + sb * rng.sample());
                    (Some(k), Measurement::at_robot(z))
                })
                .collect();
            if step % 4 == 1 {
                scan.insert(0, (None, Measurement::at_robot(RangeBearing::new(4.0 + rng.uniform(), 0.5))));
            }
            let ms: Vec<Measurement> = scan.iter().map(|(_, m)| *m).collect();
            let out = baseline.step(&mut state, &u, &q, &ms).unwrap();
            for ((source, _), a) in scan.iter().zip(&out.assignment) {
                match source {
                    Some(k) => {
                        assert_eq!(*a, Some(*k), "{:?} step {step}", baseline.method);
                        paired += 1;
                    }
                    None => {
                        assert_eq!(*a, None, "{:?} step {step}: clutter paired", baseline.method);
                        created += 1;
                    }
                }
            }
            state.check_covariance().unwrap();
        }
        assert!(paired >= 20 && created == 3, "{paired} pairings, {created} new");
        assert_eq!(state.n_features(), map.len() + created);
        let (est, cov) = (state.robot(), state.robot_cov());
        let err = [est.x - truth.x, est.y - truth.y, naps_geometry::wrap_angle(est.theta - truth.theta)];
        for i in 0..3 {
            assert!(
                err[i].abs() <= 3.0 * cov[(i, i)].sqrt(),
                "{:?}: axis {i} off by {} (σ {})",
                baseline.method,
                err[i],
                cov[(i, i)].sqrt()
            );
        }
    }
}

#[test]
fn bad_inputs_are_errors_with_their_values() {
    let state = row_state(2);
    let scan = [Measurement::at_robot(RangeBearing::new(8.0, -0.3))];
    for p in [0.0, 1.0, -0.5, f64::NAN] {
        assert!(matches!(Gates::new(p, 2), Err(BaselineError::Geometry(_))), "p = {p}");
        assert!(Baseline::jcbb(p, noise()).associate(&state, &scan).is_err());
    }
    let nan_mount = [Measurement::new(RangeBearing::new(8.0, 0.0), Pose2::new(f64::NAN, 0.0, 0.0))];
    let err = StatePrediction::new(&state, &nan_mount, &noise()).unwrap_err();
    assert!(matches!(err, BaselineError::NonFinite { what: "sensor mount", .. }), "{err}");
    let skew = MeasurementNoise::constant(Mat2::new(1.0, 0.1, 0.0, 1.0));
    // The noise is checked by `MeasurementNoise::validate`, its one check (the tree and the particle filter call it too).
    let asymmetric = naps_geometry::GeometryError::OutOfRange {
        what: "noise.r asymmetry (r[0][1] − r[1][0])",
        value: 0.1,
        rule: "must be 0 (R symmetric)",
    };
    assert!(matches!(StatePrediction::new(&state, &scan, &skew), Err(BaselineError::Geometry(e)) if e == asymmetric));
    let nan_noise = MeasurementNoise { r: noise().r, range_per_metre: f64::NAN };
    assert!(matches!(
        StatePrediction::new(&state, &scan, &nan_noise),
        Err(BaselineError::Geometry(naps_geometry::GeometryError::NonFinite { what: "noise.range_per_metre", .. }))
    ));

    let prediction = StatePrediction::new(&state, &scan, &noise()).unwrap();
    let err = prediction.joint_innovation(&[None, None]).unwrap_err();
    assert!(matches!(err, BaselineError::Shape { got: 2, expected: 1, .. }), "{err}");
    assert!(prediction.joint_innovation(&[None]).unwrap().is_none());
    let err = prediction.predicted(0, 5).unwrap_err();
    assert!(matches!(err, BaselineError::OutOfRange { feature: 5, features: 2, .. }), "{err}");
    assert!(err.to_string().contains("feature 5"), "{err}");
    assert!(matches!(
        prediction.joint_sq(&[(0, 0), (0, 1)]),
        Err(BaselineError::Duplicate { what: "measurement", .. })
    ));

    // Predictions as matrices.
    let h = vec![RangeBearing::new(10.0, 0.0); 2];
    let eye = |d: usize| (0..d * d).map(|i| if i % (d + 1) == 0 { 1.0 } else { 0.0 }).collect::<Vec<f64>>();
    let z = vec![RangeBearing::new(10.0, 0.0); 2];
    let r = vec![Mat2::identity(); 2];
    let err = MatrixPrediction::new(h.clone(), eye(3), z.clone(), r.clone()).unwrap_err();
    assert!(matches!(err, BaselineError::Shape { got: 9, expected: 16, .. }), "{err}");
    let err = MatrixPrediction::new(h.clone(), eye(4), z.clone(), r[..1].to_vec()).unwrap_err();
    assert!(matches!(err, BaselineError::Shape { got: 1, expected: 2, .. }), "{err}");
    let mut skewed = eye(4);
    skewed[1] = 0.5;
    assert!(matches!(
        MatrixPrediction::new(h.clone(), skewed, z.clone(), r.clone()),
        Err(BaselineError::Invalid { .. })
    ));
    let mut nan = eye(4);
    nan[5] = f64::NAN;
    assert!(matches!(
        MatrixPrediction::new(h.clone(), nan, z.clone(), r.clone()),
        Err(BaselineError::NonFinite { .. })
    ));
    let twins = MatrixPrediction::new(h, eye(4), z, r).unwrap();
    assert!(matches!(twins.joint_sq(&[(0, 1), (1, 1)]), Err(BaselineError::Duplicate { what: "feature", index: 1 })));
    assert_eq!(twins.joint_sq(&[]).unwrap(), 0.0);

    // Gate tables.
    assert!(matches!(Gates::from_quantiles(0.95, vec![]), Err(BaselineError::Invalid { .. })));
    assert!(matches!(Gates::from_quantiles(0.95, vec![5.99, -1.0]), Err(BaselineError::Invalid { value: -1.0, .. })));
    let short = Gates::from_quantiles(0.95, vec![5.99]).unwrap();
    assert_eq!(short.joint(0), None);
    assert_eq!(short.joint(2), None);
    assert!(matches!(Compatibility::with_gates(&twins, short), Err(BaselineError::Invalid { .. })));
}

/// A prediction that cannot be made (a feature at the sensor) pairs with
/// nothing and is counted; the rest of the scan is associated.
#[test]
fn a_failed_prediction_pairs_with_nothing() {
    let mut state = row_state(1);
    state.add_prior_feature(&Gaussian2::new(Vec2::zeros(), Mat2::from_diagonal_element(0.01)).unwrap()).unwrap();
    let scan = [Measurement::at_robot(sensor::observe(&state.robot(), &Vec2::new(8.0, -3.0)))];
    let compat = Compatibility::new(StatePrediction::new(&state, &scan, &noise()).unwrap(), 0.95).unwrap();
    assert_eq!(compat.individual_failures(), 1);
    assert_eq!(compat.mahalanobis_sq(0, 1), None);
    assert_eq!(compat.candidates(0), [0]);
    assert_eq!(jcbb(&compat, &JcbbConfig { ties: TieBreak::SmallestDistance }).assignment, [Some(0)]);
    let assoc = Baseline::nearest_neighbour(0.95, noise()).associate(&state, &scan).unwrap();
    assert_eq!((assoc.assignment, assoc.individual_failures), (vec![Some(0)], 1));
}

/// The same steps give the same bits.
#[test]
fn steps_are_deterministic() {
    let run = || {
        let mut s = row_state(3);
        let b = Baseline { method: Method::Jcbb(TieBreak::SmallestDistance), gate_probability: 0.99, noise: noise() };
        let mut outs = Vec::new();
        for k in 0..4 {
            let scan = [
                Measurement::at_robot(RangeBearing::new(8.0 - k as f64, -0.35)),
                Measurement::at_robot(RangeBearing::new(12.0 - k as f64, 0.0)),
            ];
            outs.push(b.step(&mut s, &Pose2::new(1.0, 0.0, 0.0), &q(), &scan).unwrap());
        }
        (s, outs)
    };
    let (a, oa) = run();
    let (b, ob) = run();
    assert!(same_state(&a, &b));
    assert_eq!(oa, ob);
}
