//! Measurements from a sensor mounted off the robot's origin (a sweep of a
//! swept footprint is such a mount, behind the end of the step): the
//! predicted measurement's Jacobians against central differences of
//! `h(x_r ⊕ mount, f)`, `S` against the dense `H P Hᵀ + R`, and
//! `augment_mounted` against the inverse measurement from the mounted pose.
//! The identity mount must be the unmounted path bit for bit.
//!
//! Tolerances: central differences with step 1e-6 have truncation error
//! O(h²·|h'''|) ≲ 1e-10 for ranges ≥ 0.5 m and rounding ε·|h|/h ≲ 1e-9;
//! `1e-6` absolute on Jacobian entries ≤ ~30 leaves a wide margin and still
//! catches a missing lever arm (entries of size |mount| ≥ 0.1). Products of
//! the same 3-term sums agree to rounding, `1e-12·(1 + max|P|)`.

use crate::common;

use common::*;
use nalgebra::DMatrix;
use naps_geometry::sensor::{inverse_observe, observe};
use naps_geometry::{Mat2x3, Pose2, RangeBearing, Vec2, wrap_angle};
use proptest::prelude::*;
use std::f64::consts::PI;

fn mount() -> impl Strategy<Value = Pose2> {
    (-4.0..1.0f64, -1.0..1.0f64, -0.5..0.5f64).prop_map(|(x, y, t)| Pose2::new(x, y, t))
}

proptest! {
    // A fixed seed: a failure is reproducible from the log.
    #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0xca63ab), failure_persistence: None, ..proptest::test_runner::Config::default() })]
    #[test]
    fn mounted_prediction_matches_central_differences_and_dense_s(
        sc in scenario(),
        m in mount(),
        (sr, sb, rho) in noise(),
    ) {
        let state = sc.build();
        let r = meas_noise(sr, sb, rho);
        let robot = state.robot();
        let prr = state.robot_cov();
        for i in 0..state.n_features() {
            let f = state.feature(i).unwrap();
            let sensor = robot.compose(&m);
            prop_assume!((f - sensor.position()).norm() > 0.5);
            let pm = state.predict_measurement_mounted(i, &r, &robot, &prr, &m).unwrap();
            let z = observe(&sensor, &f);
            prop_assert!((pm.z_hat.range - z.range).abs() <= 1e-12 && wrap_angle(pm.z_hat.bearing - z.bearing).abs() <= 1e-12);
            // ∂h/∂x_r by central differences of h(x_r ⊕ m, f).
            let h = 1e-6;
            let mut num = Mat2x3::zeros();
            for k in 0..3 {
                let mut a = robot.to_vector();
                let mut b = robot.to_vector();
                a[k] += h;
                b[k] -= h;
                let za = observe(&Pose2::from_vector(&a).compose(&m), &f);
                let zb = observe(&Pose2::from_vector(&b).compose(&m), &f);
                num[(0, k)] = (za.range - zb.range) / (2.0 * h);
                num[(1, k)] = wrap_angle(za.bearing - zb.bearing) / (2.0 * h);
            }
            prop_assert!((pm.h_robot - num).abs().max() <= 1e-6, "H_r {} vs numeric {}", pm.h_robot, num);
            // S against the dense H P Hᵀ + R.
            let n = state.dim();
            let mut hd = DMatrix::zeros(2, n);
            let o = naps_ekf::feature_offset(i);
            for a in 0..2 {
                for c in 0..3 {
                    hd[(a, c)] = pm.h_robot[(a, c)];
                }
                hd[(a, o)] = pm.h_feature[(a, 0)];
                hd[(a, o + 1)] = pm.h_feature[(a, 1)];
            }
            let p = dense_cov(&state);
            let s = &hd * &p * hd.transpose() + DMatrix::from_fn(2, 2, |a, b| r[(a, b)]);
            let scale = 1.0 + s.amax();
            for a in 0..2 {
                for b in 0..2 {
                    prop_assert!((pm.s[(a, b)] - s[(a, b)]).abs() <= 1e-12 * scale);
                }
            }
        }
    }

    #[test]
    fn augment_mounted_places_the_feature_from_the_mounted_pose(
        sc in scenario(),
        m in mount(),
        (range, b) in (0.5..20.0f64, -PI..PI),
        (sr, sb, rho) in noise(),
    ) {
        let state = sc.build();
        let rz = meas_noise(sr, sb, rho);
        let z = RangeBearing::new(range, b);
        let mut next = state.clone();
        let idx = next.augment_mounted(&z, &rz, &m).unwrap();
        let robot = state.robot();
        let expected = inverse_observe(&robot.compose(&m), &z);
        prop_assert!((next.feature(idx).unwrap() - expected).norm() <= 1e-12 * (1.0 + expected.norm()));
        // G_r by central differences; the new cross-covariance is G_r P_r·.
        let h = 1e-6;
        let mut gr = Mat2x3::zeros();
        for k in 0..3 {
            let mut a = robot.to_vector();
            let mut bb = robot.to_vector();
            a[k] += h;
            bb[k] -= h;
            let fa = inverse_observe(&Pose2::from_vector(&a).compose(&m), &z);
            let fb = inverse_observe(&Pose2::from_vector(&bb).compose(&m), &z);
            let d: Vec2 = (fa - fb) / (2.0 * h);
            gr[(0, k)] = d[0];
            gr[(1, k)] = d[1];
        }
        let cross = next.robot_feature_cov(idx).unwrap();
        let expected_cross = state.robot_cov() * gr.transpose();
        let scale = 1.0 + state.robot_cov().abs().max() * 30.0;
        prop_assert!((cross - expected_cross).abs().max() <= 1e-6 * scale, "P_rf {} vs {}", cross, expected_cross);
        next.check_covariance().unwrap();
    }

    #[test]
    fn identity_mount_is_the_unmounted_path_bit_for_bit(
        sc in scenario(),
        (range, b) in (0.5..20.0f64, -PI..PI),
        (sr, sb, rho) in noise(),
    ) {
        let state = sc.build();
        let r = meas_noise(sr, sb, rho);
        let (robot, prr) = (state.robot(), state.robot_cov());
        for i in 0..state.n_features() {
            let a = state.predict_measurement_with(i, &r, &robot, &prr);
            let m = state.predict_measurement_mounted(i, &r, &robot, &prr, &Pose2::identity());
            prop_assert_eq!(a.ok(), m.ok());
        }
        let z = RangeBearing::new(range, b);
        let (mut x, mut y) = (state.clone(), state.clone());
        x.augment(&z, &r).unwrap();
        y.augment_mounted(&z, &r, &Pose2::identity()).unwrap();
        prop_assert_eq!(x.mean(), y.mean());
        prop_assert!(dense_cov(&x) == dense_cov(&y));
    }
}
