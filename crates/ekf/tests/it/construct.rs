//! `SlamState::from_joint` and the covariance checks of every constructor:
//! shape, finiteness, symmetry and positive semi-definiteness, each refusal
//! naming the entry; round trips bit for bit; the PSD criterion against an
//! independent eigenvalue computation.
#![allow(clippy::unwrap_used, clippy::panic)]

use crate::common;
use common::{dense_cov, scenario};
use faer::Mat;
use nalgebra::DMatrix;
use naps_ekf::{EkfError, PSD_TOLERANCE, SYMMETRY_TOLERANCE, SlamState};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, Vec2};
use proptest::prelude::*;

fn faer_of(p: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(p.nrows(), p.ncols(), |i, j| p[(i, j)])
}

/// A 5-dimensional state's covariance (robot + one feature), well conditioned.
fn base_cov() -> DMatrix<f64> {
    DMatrix::from_row_slice(
        5,
        5,
        &[
            0.04, 0.01, 0.001, 0.02, 0.0, //
            0.01, 0.09, -0.002, 0.0, 0.03, //
            0.001, -0.002, 0.01, 0.0, 0.0, //
            0.02, 0.0, 0.0, 1.0, 0.1, //
            0.0, 0.03, 0.0, 0.1, 4.0,
        ],
    )
}

const MEAN: [f64; 5] = [1.0, 2.0, 0.5, 10.0, -3.0];

#[test]
fn from_joint_round_trips_a_state_bit_for_bit() {
    let s = scenario_state();
    let t = SlamState::from_joint(s.mean(), s.covariance()).unwrap();
    assert_eq!(t.mean(), s.mean());
    assert_eq!(dense_cov(&t), dense_cov(&s));
    t.check_covariance().unwrap();
    // It behaves as the original: the same prediction, the same innovation.
    let (mut a, mut b) = (s.clone(), t);
    let q = Mat3::from_diagonal(&nalgebra::Vector3::new(0.01, 0.02, 1e-4));
    a.predict(&Pose2::new(1.0, 0.2, 0.05), &q).unwrap();
    b.predict(&Pose2::new(1.0, 0.2, 0.05), &q).unwrap();
    assert_eq!(a.mean(), b.mean());
    assert_eq!(dense_cov(&a), dense_cov(&b));
    // But it is a new state: its own id.
    assert_ne!(b.stamp().id(), s.stamp().id());
}

/// A correlated state from the shared random-scenario builder (first case of a fixed seed).
fn scenario_state() -> SlamState {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    scenario().new_tree(&mut runner).unwrap().current().build()
}

#[test]
fn from_joint_wraps_the_heading_and_symmetrises_within_tolerance() {
    let mut p = base_cov();
    // Off by 1e-12 relative: rounding, accepted and stored as the exact mean.
    p[(0, 3)] *= 1.0 + 1e-12;
    let mut mean = MEAN;
    mean[2] = 3.0 * std::f64::consts::PI;
    let s = SlamState::from_joint(&mean, faer_of(&p).as_ref()).unwrap();
    assert!((s.mean()[2] - std::f64::consts::PI).abs() < 1e-12, "{}", s.mean()[2]);
    let c = dense_cov(&s);
    assert_eq!(c[(0, 3)], c[(3, 0)]);
    assert_eq!(c[(0, 3)], 0.5 * p[(0, 3)] + 0.5 * p[(3, 0)]);
    s.check_covariance().unwrap();
}

#[test]
fn from_joint_refuses_a_wrong_shape() {
    let p = faer_of(&base_cov());
    for len in [0, 2, 4, 6] {
        let mean = vec![0.0; len];
        match SlamState::from_joint(&mean, p.as_ref()) {
            Err(EkfError::BadShape { what: "state mean", rows, .. }) => assert_eq!(rows, len),
            other => panic!("length {len}: {other:?}"),
        }
    }
    let p45 = Mat::<f64>::zeros(4, 5);
    match SlamState::from_joint(&MEAN, p45.as_ref()) {
        Err(EkfError::BadShape { what: "joint covariance", rows: 4, cols: 5, rule }) => {
            assert!(rule.contains("5 × 5"), "{rule}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn from_joint_names_a_non_finite_entry() {
    let mut mean = MEAN;
    mean[4] = f64::INFINITY;
    let p = faer_of(&base_cov());
    match SlamState::from_joint(&mean, p.as_ref()) {
        Err(EkfError::NonFiniteEntry { what: "state mean", row: 4, col: 0, value }) => assert!(value.is_infinite()),
        other => panic!("{other:?}"),
    }
    let mut q = base_cov();
    q[(3, 1)] = f64::NAN;
    match SlamState::from_joint(&MEAN, faer_of(&q).as_ref()) {
        Err(EkfError::NonFiniteEntry { what: "joint covariance", row: 3, col: 1, value }) => assert!(value.is_nan()),
        other => panic!("{other:?}"),
    }
}

#[test]
fn from_joint_names_an_asymmetric_pair() {
    let mut p = base_cov();
    p[(1, 4)] = 0.03 * (1.0 + 1e-6); // P[4,1] stays 0.03
    match SlamState::from_joint(&MEAN, faer_of(&p).as_ref()) {
        Err(EkfError::Asymmetric { row: 1, col: 4, upper, lower, allowed, .. }) => {
            assert_eq!((upper, lower), (p[(1, 4)], 0.03));
            // The allowance: 1e-9·√(P₁₁·P₄₄) = 1e-9·√(0.09·4) = 6e-10.
            assert!((allowed - SYMMETRY_TOLERANCE * 0.6).abs() < 1e-22, "{allowed}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn from_joint_names_a_negative_variance_and_an_impossible_correlation() {
    let mut p = base_cov();
    p[(3, 3)] = -1e-12;
    match SlamState::from_joint(&MEAN, faer_of(&p).as_ref()) {
        Err(EkfError::NotPositiveSemiDefinite { index: 3, value, rule: "the variance", .. }) => {
            assert_eq!(value, -1e-12)
        }
        other => panic!("{other:?}"),
    }
    // Correlation of x and the feature's x just beyond 1: every variance
    // positive, the matrix indefinite; the factorisation fails at the later
    // of the two indices.
    let mut q = base_cov();
    let c = (1.0 + 1e-6) * (q[(0, 0)] * q[(3, 3)]).sqrt();
    q[(0, 3)] = c;
    q[(3, 0)] = c;
    match SlamState::from_joint(&MEAN, faer_of(&q).as_ref()) {
        Err(EkfError::NotPositiveSemiDefinite { index: 3, value, .. }) => assert!(value <= 0.0, "{value}"),
        other => panic!("{other:?}"),
    }
    // Correlation exactly 1 (singular, PSD): accepted.
    let mut r = DMatrix::<f64>::zeros(5, 5);
    r[(0, 0)] = 0.04;
    r[(3, 3)] = 1.0;
    r[(0, 3)] = 0.2;
    r[(3, 0)] = 0.2;
    for i in [1, 2, 4] {
        r[(i, i)] = 1.0;
    }
    SlamState::from_joint(&MEAN, faer_of(&r).as_ref()).unwrap();
}

#[test]
fn zero_variances_are_accepted() {
    // A perfectly known robot (as `SlamState::new` with a zero covariance gives).
    let mut s = SlamState::new(Pose2::identity(), &Mat3::zeros()).unwrap();
    s.add_prior_feature(&Gaussian2::new(Vec2::new(5.0, 0.0), Mat2::identity()).unwrap()).unwrap();
    let t = SlamState::from_joint(s.mean(), s.covariance()).unwrap();
    assert_eq!(dense_cov(&t), dense_cov(&s));
}

#[test]
fn new_and_add_prior_feature_refuse_indefinite_covariances() {
    // Before, both symmetrised whatever they were given and accepted it.
    let indefinite = Mat3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    assert!(matches!(
        SlamState::new(Pose2::identity(), &indefinite),
        Err(EkfError::NotPositiveSemiDefinite { what: "robot covariance", index: 1, .. })
    ));
    let asymmetric = Mat3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    assert!(matches!(
        SlamState::new(Pose2::identity(), &asymmetric),
        Err(EkfError::Asymmetric { what: "robot covariance", row: 0, col: 1, .. })
    ));
    let negative = Mat3::from_diagonal(&nalgebra::Vector3::new(1.0, -1.0, 1.0));
    assert!(matches!(
        SlamState::new(Pose2::identity(), &negative),
        Err(EkfError::NotPositiveSemiDefinite { index: 1, rule: "the variance", .. })
    ));
    let mut s = SlamState::new(Pose2::identity(), &Mat3::identity()).unwrap();
    let stamp = s.stamp();
    let bad = Gaussian2::new_unchecked(Vec2::new(5.0, 0.0), Mat2::new(1.0, 1.5, 1.5, 1.0));
    assert!(matches!(
        s.add_prior_feature(&bad),
        Err(EkfError::NotPositiveSemiDefinite { what: "a-priori feature covariance", index: 1, .. })
    ));
    assert_eq!((s.dim(), s.stamp()), (3, stamp), "a refused feature leaves the state unchanged");
}

/// `B·diag(λ)·Bᵀ` for a random `B` (rows scaled by `scale`, the state's units).
fn sym_from(b: &[f64], lambda: &[f64], scale: &[f64]) -> DMatrix<f64> {
    let n = lambda.len();
    let bm = DMatrix::from_fn(n, n, |i, j| b[i * n + j] * scale[i]);
    let p = &bm * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(lambda)) * bm.transpose();
    (&p + p.transpose()) * 0.5
}

/// The smallest eigenvalue of `D⁻¹PD⁻¹` (`D = √diag P`), by nalgebra's
/// symmetric eigen-decomposition — independent of the crate's Cholesky test.
fn min_correlation_eigenvalue(p: &DMatrix<f64>) -> f64 {
    let n = p.nrows();
    let d: Vec<f64> = (0..n).map(|i| p[(i, i)].sqrt()).collect();
    let c = DMatrix::from_fn(n, n, |i, j| p[(i, j)] / (d[i] * d[j]));
    c.symmetric_eigen().eigenvalues.min()
}

proptest! {
    // A fixed seed: a failure is reproducible from the log.
    #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0x1282e7), failure_persistence: None, ..proptest::test_runner::Config::default() })]
    /// Accepted exactly when the correlation matrix has no eigenvalue below
    /// −PSD_TOLERANCE (cases within 1e-3 relative of that boundary are left
    /// out: the eigen-solver's own rounding, ~n·ε ≈ 1e-15, is far smaller,
    /// so the comparison is decided by the matrices, not by rounding).
    #[test]
    fn from_joint_accepts_exactly_the_psd_matrices(
        n_features in 0usize..4,
        b in prop::collection::vec(-1.0..1.0f64, 81),
        lambda in prop::collection::vec(-0.2..1.0f64, 9),
        zeros in 0usize..3,
        scale in prop::collection::vec(-4.0..4.0f64, 9),
    ) {
        let n = 3 + 2 * n_features;
        // Some eigenvalues exactly zero (a singular covariance), the rest random.
        let lambda: Vec<f64> = (0..n).map(|i| if i < zeros { 0.0 } else { lambda[i] }).collect();
        let scale: Vec<f64> = scale[..n].iter().map(|e| 10f64.powf(*e)).collect();
        let p = sym_from(&b[..n * n], &lambda, &scale);
        prop_assume!((0..n).all(|i| p[(i, i)] > 0.0));
        let lmin = min_correlation_eigenvalue(&p);
        prop_assume!((lmin + PSD_TOLERANCE).abs() > 1e-3 * PSD_TOLERANCE);
        let mean = vec![0.5; n];
        let result = SlamState::from_joint(&mean, faer_of(&p).as_ref());
        if lmin >= -PSD_TOLERANCE {
            let s = result.map_err(|e| TestCaseError::fail(format!("refused a PSD matrix (λ_min(C) = {lmin:e}): {e}")))?;
            prop_assert!(s.check_covariance().is_ok());
        } else {
            let refused = matches!(result, Err(EkfError::NotPositiveSemiDefinite { .. }));
            prop_assert!(refused, "accepted λ_min(C) = {lmin:e}: {:?}", result.map(|s| s.dim()));
        }
        // Units do not matter: the verdict is the same with every row and
        // column scaled by another 10^±4.
        let rescale: Vec<f64> = (0..n).map(|i| 10f64.powi((i as i32 % 9) - 4)).collect();
        let q = DMatrix::from_fn(n, n, |i, j| p[(i, j)] * rescale[i] * rescale[j]);
        let again = SlamState::from_joint(&mean, faer_of(&q).as_ref());
        prop_assert_eq!(again.is_ok(), lmin >= -PSD_TOLERANCE);
    }
}
