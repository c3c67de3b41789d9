//! The Joseph-form update against a dense textbook reference, its invariants
//! (symmetry, PSD, variances never grow) and `posterior_marginal`.
//!
//! Tolerances. Entries of `P` are ≤ ~10 m² here and `S` has condition number
//! ≤ ~1e7 (σ_b ≥ 0.002 rad against variances of several m²), so solving with
//! `S` loses ≤ ~1e7·ε ≈ 2e-9 relative in `K`. The Joseph form is first-order
//! insensitive to an error in `K` (it adds only `E·S·Eᵀ`), so the crate and
//! the dense Joseph reference agree to `1e-9·(1 + max|P|)`. The standard form
//! `(I − KH)P` is first-order sensitive, but the error is `E·H·P` with `E`
//! far below the worst case in practice: 4096 cases stayed within the same
//! `1e-9·(1 + max|P|)`, which is used for it too.

use crate::common;

use common::*;
use nalgebra::DMatrix;
use naps_ekf::{EkfError, Pairing, SlamState, feature_offset};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Vec2, wrap_angle};
use proptest::prelude::*;
use std::f64::consts::PI;

proptest! {
    #![proptest_config(ProptestConfig { cases: 1024, rng_seed: proptest::test_runner::RngSeed::Fixed(0x6c4206), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn update_matches_the_dense_reference_and_keeps_p_spd(
        sc in scenario(),
        picks in picks(),
        (sr, sb, rho) in noise(),
    ) {
        let state = sc.build();
        state.check_covariance().unwrap();
        let r = meas_noise(sr, sb, rho);
        let pairs = pairings(&state, &picks);
        let reference = dense_update(&state, &pairs, &r);
        let ji = state.joint_innovation(&pairs, &r).unwrap();
        let p0 = dense_cov(&state);
        let scale = 1.0 + p0.amax();

        // The innovation, S_J and d² agree with the dense H P Hᵀ + R (one
        // product of O(n) terms each: rounding ≤ 1e-12 relative).
        prop_assert_eq!(ji.len(), pairs.len());
        prop_assert_eq!(ji.dof(), 2 * pairs.len());
        for (i, v) in ji.innovation().iter().enumerate() {
            prop_assert!((v - reference.nu[i]).abs() <= 1e-12, "ν[{i}] = {v} vs {}", reference.nu[i]);
        }
        let k2 = ji.dof();
        let s_scale = 1.0 + reference.s.amax();
        for a in 0..k2 {
            for b in 0..k2 {
                let v = ji.innovation_covariance()[a * k2 + b];
                prop_assert!((v - reference.s[(a, b)]).abs() <= 1e-12 * s_scale, "S[{a},{b}] = {v} vs {}", reference.s[(a, b)]);
            }
        }
        // d² is a ratio through S⁻¹: relative error ≤ cond(S)·ε ≈ 2e-9.
        prop_assert!((ji.mahalanobis_sq() - reference.d2).abs() <= 1e-8 * (1.0 + reference.d2),
            "d² = {} vs {}", ji.mahalanobis_sq(), reference.d2);
        // The individual predictions are the diagonal blocks.
        for (a, pm) in ji.predicted().iter().enumerate() {
            prop_assert_eq!(pm.feature, pairs[a].feature);
            let d2 = pm.mahalanobis_sq(&pairs[a].z).unwrap();
            let inv = pm.s.try_inverse().unwrap();
            let nu = pm.innovation(&pairs[a].z);
            prop_assert!((d2 - nu.dot(&(inv * nu))).abs() <= 1e-9 * (1.0 + d2));
        }

        let mut updated = state.clone();
        updated.update(&ji).unwrap();
        let p1 = dense_cov(&updated);

        // Mean: x + Kν (heading wrapped).
        for (i, v) in updated.mean().iter().enumerate() {
            let d = if i == 2 { wrap_angle(v - reference.mean[i]) } else { v - reference.mean[i] };
            prop_assert!(d.abs() <= 1e-9 * (1.0 + reference.mean[i].abs()), "mean[{i}] = {v} vs {}", reference.mean[i]);
        }
        prop_assert!(updated.mean()[2] > -PI && updated.mean()[2] <= PI);
        // Covariance: the Joseph and the standard reference (see the header).
        let dj = max_abs_diff(&p1, &reference.joseph);
        prop_assert!(dj <= 1e-9 * scale, "|P − P_Joseph| = {dj:e} (scale {scale})");
        let ds = max_abs_diff(&p1, &reference.standard);
        prop_assert!(ds <= 1e-9 * scale, "|P − P_standard| = {ds:e} (scale {scale})");

        // Exactly symmetric, finite, non-negative variances …
        updated.check_covariance().unwrap();
        // … and positive semi-definite: the eigen-solver's own error is
        // ~n·ε·‖P‖ ≪ 1e-9·trace.
        let trace = p1.trace();
        let lmin = min_eigenvalue(&p1);
        prop_assert!(lmin >= -1e-9 * trace, "λ_min = {lmin:e}, trace {trace}");

        // No variance grows: in exact arithmetic diag(P₁) = diag(P₀) − diag(KSKᵀ).
        // Rounding of the expanded update is ≤ ~k·ε·max|P|; 1e-12·scale bounds it.
        let tol = 1e-12 * scale;
        for i in 0..state.dim() {
            prop_assert!(p1[(i, i)] <= p0[(i, i)] + tol, "P[{i},{i}] grew: {} → {}", p0[(i, i)], p1[(i, i)]);
        }
        let robot_trace = |p: &DMatrix<f64>| p[(0, 0)] + p[(1, 1)] + p[(2, 2)];
        prop_assert!(robot_trace(&p1) <= robot_trace(&p0) + tol);
        for pr in &pairs {
            let o = feature_offset(pr.feature);
            let t0 = p0[(o, o)] + p0[(o + 1, o + 1)];
            let t1 = p1[(o, o)] + p1[(o + 1, o + 1)];
            prop_assert!(t1 <= t0 + tol, "trace of feature {} grew: {t0} → {t1}", pr.feature);
            // And strictly shrinks for an observed feature (the measurement is informative).
            prop_assert!(t1 < t0, "feature {} not informed: {t0} → {t1}", pr.feature);
            // The marginal accessor returns the same block.
            let fc = updated.feature_cov(pr.feature).unwrap();
            prop_assert_eq!(fc[(0, 1)], p1[(o, o + 1)]);
        }

        // posterior_marginal predicts the blocks of the updated state without updating.
        let (m, c) = ji.posterior_marginal(&state, &[0, 1, 2]).unwrap();
        for a in 0..3 {
            let d = if a == 2 { wrap_angle(m[a] - updated.mean()[a]) } else { m[a] - updated.mean()[a] };
            prop_assert!(d.abs() <= 1e-9 * (1.0 + m[a].abs()));
            for b in 0..3 {
                prop_assert!((c[(a, b)] - p1[(a, b)]).abs() <= 1e-9 * scale, "robot block [{a},{b}]");
            }
        }
        prop_assert!((m[2] - updated.mean()[2]).abs() <= 1e-9, "heading not wrapped alike: {} vs {}", m[2], updated.mean()[2]);
        for pr in &pairs {
            let o = feature_offset(pr.feature);
            let idx = [0, 1, 2, o, o + 1];
            let (m, c) = ji.posterior_marginal(&state, &idx).unwrap();
            for a in 0..5 {
                if a != 2 {
                    prop_assert!((m[a] - updated.mean()[idx[a]]).abs() <= 1e-9 * (1.0 + m[a].abs()));
                }
                for b in 0..5 {
                    prop_assert!((c[(a, b)] - p1[(idx[a], idx[b])]).abs() <= 1e-9 * scale);
                }
            }
        }
        // An unobserved feature, if any.
        if let Some(other) = (0..state.n_features()).find(|i| pairs.iter().all(|p| p.feature != *i)) {
            let o = feature_offset(other);
            let (m, c) = ji.posterior_marginal(&state, &[o, o + 1]).unwrap();
            for a in 0..2 {
                prop_assert!((m[a] - updated.mean()[o + a]).abs() <= 1e-9 * (1.0 + m[a].abs()));
                for b in 0..2 {
                    prop_assert!((c[(a, b)] - p1[(o + a, o + b)]).abs() <= 1e-9 * scale);
                }
            }
        }
    }

    #[test]
    fn repeated_updates_stay_spd(sc in scenario(), rounds in prop::collection::vec((picks(), noise()), 1..=4)) {
        // Several updates in a row (each with fresh predictions) keep P
        // symmetric PSD and the robot's variances non-increasing.
        let mut state = sc.build();
        for (p, (sr, sb, rho)) in rounds {
            let r = meas_noise(sr, sb, rho);
            let pairs = pairings(&state, &p);
            let before = dense_cov(&state);
            let ji = state.joint_innovation(&pairs, &r).unwrap();
            state.update(&ji).unwrap();
            state.check_covariance().unwrap();
            let after = dense_cov(&state);
            let trace = after.trace();
            prop_assert!(min_eigenvalue(&after) >= -1e-9 * trace);
            for i in 0..3 {
                prop_assert!(after[(i, i)] <= before[(i, i)] + 1e-12 * (1.0 + before.amax()));
            }
        }
    }
}

/// A robot just below θ = π whose heading the measurement pushes over the cut.
fn state_at_the_cut() -> (SlamState, Vec<Pairing>, Mat2) {
    let robot = Pose2::new(0.0, 0.0, PI - 0.001);
    let mut s = SlamState::new(robot, &Mat3::from_diagonal(&nalgebra::Vector3::new(0.01, 0.01, 0.04)))
        .expect("valid test fixture");
    // A well-known landmark 10 m away, seen 0.02 rad to the right of where the
    // robot expects it: the heading must turn left by ≈ 0.02, past π.
    let f = robot.to_global(&Vec2::new(10.0, 0.0));
    s.add_prior_feature(&Gaussian2::new(f, Mat2::identity() * 1e-6).expect("valid test fixture"))
        .expect("valid test fixture");
    let r = meas_noise(0.01, 0.001, 0.0);
    let pairs = vec![Pairing { feature: 0, z: RangeBearing::new(10.0, -0.02) }];
    (s, pairs, r)
}

#[test]
fn heading_crossing_pi_is_wrapped_in_update_and_posterior_marginal() {
    let (s, pairs, r) = state_at_the_cut();
    let ji = s.joint_innovation(&pairs, &r).unwrap();
    let mut u = s.clone();
    u.update(&ji).unwrap();
    let theta = u.mean()[2];
    assert!(theta > -PI && theta < -PI + 0.05, "updated heading {theta} should have wrapped past π");
    let (m, _) = ji.posterior_marginal(&s, &[0, 1, 2]).unwrap();
    assert!((m[2] - theta).abs() < 1e-12, "posterior_marginal heading {} vs update's {theta}", m[2]);
    let reference = dense_update(&s, &pairs, &r);
    assert!((reference.mean[2] - theta).abs() < 1e-12);
}

#[test]
fn empty_update_is_a_no_op() {
    let (s, _, r) = state_at_the_cut();
    let ji = s.joint_innovation(&[], &r).unwrap();
    assert!(ji.is_empty());
    assert_eq!(ji.mahalanobis_sq(), 0.0);
    assert_eq!(ji.dof(), 0);
    let mut u = s.clone();
    u.update(&ji).unwrap();
    assert_eq!(u.mean(), s.mean());
    assert_eq!(dense_cov(&u), dense_cov(&s));
    let (m, c) = ji.posterior_marginal(&s, &[3, 4]).unwrap();
    assert_eq!((m[0], m[1], c[(0, 0)]), (s.mean()[3], s.mean()[4], dense_cov(&s)[(3, 3)]));
}

#[test]
fn errors_leave_the_state_unchanged() {
    let (s, pairs, r) = state_at_the_cut();
    // An innovation of another state (different dimension).
    let mut bigger = s.clone();
    bigger.augment(&RangeBearing::new(5.0, 0.1), &r).unwrap();
    let ji_big = bigger.joint_innovation(&pairs, &r).unwrap();
    let mut t = s.clone();
    assert!(matches!(t.update(&ji_big), Err(EkfError::StaleInnovation { .. })));
    assert_eq!(t.mean(), s.mean());
    assert!(matches!(ji_big.posterior_marginal(&s, &[0]), Err(EkfError::StaleInnovation { .. })));
    let ji = s.joint_innovation(&pairs, &r).unwrap();
    assert!(ji.posterior_marginal(&s, &[s.dim()]).is_err(), "index out of range");
    // Duplicate, missing features and non-finite measurements.
    let dup = vec![pairs[0], pairs[0]];
    assert!(matches!(s.joint_innovation(&dup, &r), Err(EkfError::DuplicateFeature { feature: 0 })));
    let missing = vec![Pairing { feature: 7, z: pairs[0].z }];
    assert!(matches!(s.joint_innovation(&missing, &r), Err(EkfError::NoSuchFeature { feature: 7, n_features: 1 })));
    let nan = vec![Pairing { feature: 0, z: RangeBearing::new(f64::NAN, 0.0) }];
    assert!(matches!(s.joint_innovation(&nan, &r), Err(EkfError::NonFinite { .. })));
    // A singular innovation covariance (no noise, no uncertainty) is an error, not a panic.
    let mut exact = SlamState::new(Pose2::identity(), &Mat3::zeros()).unwrap();
    exact.add_prior_feature(&Gaussian2::new(Vec2::new(5.0, 0.0), Mat2::zeros()).unwrap()).unwrap();
    let z = vec![Pairing { feature: 0, z: RangeBearing::new(5.0, 0.0) }];
    assert!(matches!(exact.joint_innovation(&z, &Mat2::zeros()), Err(EkfError::NotPositiveDefinite { .. })));
    let pm = exact.predict_measurement(0, &Mat2::zeros()).unwrap();
    assert!(matches!(pm.mahalanobis_sq(&z[0].z), Err(EkfError::NotPositiveDefinite { .. })));
    // A feature at the robot's position.
    let mut on_top = SlamState::new(Pose2::identity(), &Mat3::identity()).unwrap();
    on_top.add_prior_feature(&Gaussian2::new(Vec2::zeros(), Mat2::identity()).unwrap()).unwrap();
    assert!(matches!(on_top.predict_measurement(0, &r), Err(EkfError::Geometry(_))));
}

#[test]
fn joint_innovation_from_validates_its_predictions() {
    let mut s = SlamState::new(Pose2::identity(), &Mat3::identity()).unwrap();
    for p in [Vec2::new(5.0, 0.0), Vec2::new(0.0, 5.0), Vec2::new(5.0, 5.0)] {
        s.add_prior_feature(&Gaussian2::new(p, Mat2::identity()).unwrap()).unwrap();
    }
    let r = meas_noise(0.1, 0.01, 0.0);
    let pairs: Vec<Pairing> = (0..3).map(|i| Pairing { feature: i, z: RangeBearing::new(6.0, 0.1) }).collect();
    let predicted: Vec<_> = (0..3).map(|i| s.predict_measurement(i, &r).unwrap()).collect();
    // Reusing the individual predictions gives the same joint innovation.
    let a = s.joint_innovation_from(predicted.clone(), &pairs).unwrap();
    let b = s.joint_innovation(&pairs, &r).unwrap();
    assert_eq!(a.innovation(), b.innovation());
    assert_eq!(a.innovation_covariance(), b.innovation_covariance());
    assert_eq!(a.mahalanobis_sq(), b.mahalanobis_sq());
    // Mismatched order is an error.
    let swapped = vec![predicted[1], predicted[0], predicted[2]];
    assert!(s.joint_innovation_from(swapped, &pairs).is_err());
    // Fewer or more predictions than pairings are errors, not panics.
    assert!(s.joint_innovation_from(predicted[..2].to_vec(), &pairs).is_err());
    assert!(s.joint_innovation_from(predicted[..1].to_vec(), &pairs[..1]).is_ok());
    let mut extra = predicted.clone();
    extra.push(predicted[0]);
    assert!(s.joint_innovation_from(extra, &pairs).is_err());
    assert!(s.joint_innovation_from(Vec::new(), &pairs).is_err());
    // A prediction naming a feature the state does not have is an error, not a panic.
    let mut bogus = predicted[0];
    bogus.feature = 9;
    let bogus_pairs = vec![Pairing { feature: 9, z: pairs[0].z }, pairs[1]];
    assert!(s.joint_innovation_from(vec![bogus, predicted[1]], &bogus_pairs).is_err());
    // Duplicates are rejected as in joint_innovation.
    let dup_pairs = vec![pairs[0], pairs[0]];
    assert!(matches!(
        s.joint_innovation_from(vec![predicted[0], predicted[0]], &dup_pairs),
        Err(EkfError::DuplicateFeature { feature: 0 })
    ));
}
