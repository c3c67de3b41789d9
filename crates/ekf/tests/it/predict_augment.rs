//! `predict` against the dense `F P Fᵀ + G Q Gᵀ`, and `augment` against an
//! independent evaluation with `inverse_observe_jacobians`.
//!
//! Tolerances: both sides evaluate the same products of at most 3-term sums
//! of entries ≤ ~10 m² with Jacobian entries ≤ ~30 (|u| ≤ 1 m, r ≤ 15 m),
//! so they differ by rounding ≤ ~1e-14·scale; `1e-12·(1 + max|P|)` is used.

use crate::common;

use common::*;
use nalgebra::DMatrix;
use naps_ekf::{EkfError, SlamState, feature_offset};
use naps_geometry::sensor::{inverse_observe, inverse_observe_jacobians};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Vec2, pose_difference};
use proptest::prelude::*;
use std::f64::consts::PI;

proptest! {
    // A fixed seed: a failure is reproducible from the log.
    #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0x6810e2), failure_persistence: None, ..proptest::test_runner::Config::default() })]
    #[test]
    fn predict_matches_f_p_ft_plus_g_q_gt(
        sc in scenario(),
        (phi, delta) in (-PI / 2.0..PI / 2.0, 0.0..4.0f64),
        ql in prop::array::uniform6(-1.0..1.0f64),
    ) {
        let state = sc.build();
        let u = Pose2::turn_then_advance(phi, delta);
        let q = spd3(&ql, [0.1, 0.1, 0.02], [1e-6, 1e-6, 1e-8]);
        let n = state.dim();
        let robot = state.robot();
        let (j1, j2) = robot.compose_jacobians(&u);
        let mut f = DMatrix::identity(n, n);
        let mut g = DMatrix::zeros(n, 3);
        for i in 0..3 {
            for j in 0..3 {
                f[(i, j)] = j1[(i, j)];
                g[(i, j)] = j2[(i, j)];
            }
        }
        let qd = DMatrix::from_fn(3, 3, |i, j| q[(i, j)]);
        let p0 = dense_cov(&state);
        let expected = &f * &p0 * f.transpose() + &g * qd * g.transpose();
        let mut next = state.clone();
        next.predict(&u, &q).unwrap();
        let p1 = dense_cov(&next);
        let scale = 1.0 + expected.amax();
        prop_assert!(max_abs_diff(&p1, &expected) <= 1e-12 * scale, "|P − (FPFᵀ+GQGᵀ)| = {:e}", max_abs_diff(&p1, &expected));
        next.check_covariance().unwrap();
        prop_assert!(min_eigenvalue(&p1) >= -1e-9 * p1.trace());
        // Mean: the robot compounds, the features stay.
        let moved = robot.compose(&u);
        prop_assert!(pose_difference(&next.robot(), &moved).norm() == 0.0);
        prop_assert!(next.robot().theta > -PI && next.robot().theta <= PI);
        prop_assert_eq!(&next.mean()[3..], &state.mean()[3..]);
        // The feature-feature block is untouched bit for bit.
        for i in 3..n {
            for j in 3..n {
                prop_assert_eq!(p1[(i, j)], p0[(i, j)]);
            }
        }
        // Prediction adds uncertainty: P₁ − F P₀ Fᵀ = G Q Gᵀ is PSD, so the
        // robot's variances cannot drop below the noise-free propagation.
        let noiseless = &f * &p0 * f.transpose();
        for i in 0..3 {
            prop_assert!(p1[(i, i)] >= noiseless[(i, i)] - 1e-12 * scale);
        }
    }

    #[test]
    fn augment_adds_the_inverse_measurement_block(
        sc in scenario(),
        (r, b) in (0.5..20.0f64, -PI..PI),
        (sr, sb, rho) in noise(),
    ) {
        let state = sc.build();
        let rz = meas_noise(sr, sb, rho);
        let z = RangeBearing::new(r, b);
        let n = state.dim();
        let p0 = dense_cov(&state);
        let mut next = state.clone();
        let idx = next.augment(&z, &rz).unwrap();
        prop_assert_eq!(idx, state.n_features());
        prop_assert_eq!(next.dim(), n + 2);
        let o = feature_offset(idx);
        prop_assert_eq!(o, n);
        let p1 = dense_cov(&next);

        // Independent evaluation: G_r from inverse_observe_jacobians, dense products.
        let robot = state.robot();
        let (gr, gz) = inverse_observe_jacobians(&robot, &z);
        let grd = DMatrix::from_fn(2, 3, |i, j| gr[(i, j)]);
        let gzd = DMatrix::from_fn(2, 2, |i, j| gz[(i, j)]);
        let rd = DMatrix::from_fn(2, 2, |i, j| rz[(i, j)]);
        let p_r_all = p0.rows(0, 3).into_owned();
        let cross = &grd * &p_r_all; // 2 × n: G_r P_r·
        let prr = p0.view((0, 0), (3, 3)).into_owned();
        let block = &grd * &prr * grd.transpose() + &gzd * &rd * gzd.transpose();
        let scale = 1.0 + p1.amax();
        for a in 0..2 {
            for j in 0..n {
                prop_assert!((p1[(o + a, j)] - cross[(a, j)]).abs() <= 1e-12 * scale, "P[f{a},{j}]");
                prop_assert_eq!(p1[(o + a, j)], p1[(j, o + a)]);
            }
            for c in 0..2 {
                prop_assert!((p1[(o + a, o + c)] - block[(a, c)]).abs() <= 1e-12 * scale, "P_ff[{a},{c}]");
            }
        }
        // The old block is untouched and the mean is g(x_r, z).
        prop_assert_eq!(p1.view((0, 0), (n, n)).into_owned(), p0.clone());
        let f = inverse_observe(&robot, &z);
        prop_assert_eq!(next.feature(idx).unwrap(), f);
        prop_assert_eq!(&next.mean()[..n], state.mean());
        // The grown covariance is symmetric PSD: it is J·blockdiag(P, R)·Jᵀ
        // with J = [[I, 0], [G_r 0, G_z]].
        next.check_covariance().unwrap();
        prop_assert!(min_eigenvalue(&p1) >= -1e-9 * p1.trace(), "λ_min = {:e}", min_eigenvalue(&p1));
        // Full check of that identity.
        let mut j = DMatrix::zeros(n + 2, n + 2);
        for i in 0..n {
            j[(i, i)] = 1.0;
        }
        for a in 0..2 {
            for c in 0..3 {
                j[(n + a, c)] = gr[(a, c)];
            }
            for c in 0..2 {
                j[(n + a, n + c)] = gz[(a, c)];
            }
        }
        let mut big = DMatrix::zeros(n + 2, n + 2);
        big.view_mut((0, 0), (n, n)).copy_from(&p0);
        big.view_mut((n, n), (2, 2)).copy_from(&rd);
        let expected = &j * big * j.transpose();
        prop_assert!(max_abs_diff(&p1, &expected) <= 1e-12 * scale);
        // Re-observing the new feature from the same pose predicts z back.
        let pm = next.predict_measurement(idx, &rz).unwrap();
        prop_assert!(pm.z_hat.difference(&z).norm() <= 1e-12 * (1.0 + r));
    }
}

#[test]
fn predict_rejects_non_finite_inputs_and_leaves_the_state() {
    let mut s = SlamState::new(Pose2::new(1.0, 2.0, 0.3), &Mat3::identity()).unwrap();
    s.add_prior_feature(&Gaussian2::new(Vec2::new(5.0, 5.0), Mat2::identity()).unwrap()).unwrap();
    let before = (s.mean().to_vec(), dense_cov(&s));
    let q = Mat3::identity() * 0.01;
    assert!(matches!(s.predict(&Pose2::new(f64::NAN, 0.0, 0.0), &q), Err(EkfError::NonFinite { .. })));
    let mut bad_q = q;
    bad_q[(1, 2)] = f64::INFINITY;
    assert!(matches!(s.predict(&Pose2::new(1.0, 0.0, 0.0), &bad_q), Err(EkfError::NonFinite { .. })));
    assert!(matches!(s.augment(&RangeBearing::new(f64::NAN, 0.0), &Mat2::identity()), Err(EkfError::NonFinite { .. })));
    assert_eq!((s.mean().to_vec(), dense_cov(&s)), before);
    // Construction validates too.
    assert!(SlamState::new(Pose2::new(0.0, f64::NAN, 0.0), &Mat3::identity()).is_err());
    assert!(SlamState::new(Pose2::identity(), &(Mat3::identity() * f64::INFINITY)).is_err());
    assert!(s.add_prior_feature(&Gaussian2::new_unchecked(Vec2::new(f64::NAN, 0.0), Mat2::identity())).is_err());
    assert_eq!(s.n_features(), 1);
}

#[test]
fn new_and_prior_features_layout() {
    // The heading is wrapped on construction; priors are uncorrelated blocks.
    let cov = Mat3::new(1.0, 0.1, 0.0, 0.1, 2.0, 0.0, 0.0, 0.0, 0.5);
    let mut s = SlamState::new(Pose2::new(0.0, 0.0, 3.0 * PI), &cov).unwrap();
    assert_eq!(s.robot().theta, PI);
    assert_eq!(s.dim(), 3);
    assert_eq!(s.n_features(), 0);
    let g = Gaussian2::new(Vec2::new(3.0, 4.0), Mat2::new(0.5, 0.2, 0.2, 0.7)).unwrap();
    assert_eq!(s.add_prior_feature(&g).unwrap(), 0);
    assert_eq!(s.add_prior_feature(&g).unwrap(), 1);
    assert_eq!(s.dim(), 7);
    assert_eq!(feature_offset(1), 5);
    let p = dense_cov(&s);
    assert_eq!(p.view((3, 3), (2, 2)).into_owned(), DMatrix::from_row_slice(2, 2, &[0.5, 0.2, 0.2, 0.7]));
    assert_eq!(p.view((0, 3), (3, 4)).amax(), 0.0);
    assert_eq!(p.view((3, 5), (2, 2)).amax(), 0.0);
    assert_eq!(s.robot_cov(), cov);
    assert_eq!(s.feature(1).unwrap(), Vec2::new(3.0, 4.0));
    assert!(matches!(s.feature(2), Err(EkfError::NoSuchFeature { feature: 2, n_features: 2 })));
    assert!(s.feature_cov(2).is_err() && s.robot_feature_cov(2).is_err() && s.robot_feature_marginal(2).is_err());
    let (m, c) = s.robot_feature_marginal(1).unwrap();
    assert_eq!(m, nalgebra::SVector::<f64, 5>::from_column_slice(&[0.0, 0.0, PI, 3.0, 4.0]));
    assert_eq!(c[(4, 4)], 0.7);
    assert_eq!(c[(0, 1)], 0.1);
    assert_eq!(c[(0, 3)], 0.0);
    s.check_covariance().unwrap();
}
