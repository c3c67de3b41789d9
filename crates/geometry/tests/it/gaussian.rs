//! χ² quantiles, 2-D Gaussians (Mahalanobis, ellipse, Cholesky) and the
//! Bhattacharyya distance and coefficient.

use nalgebra::{Matrix3, SMatrix, SVector, Vector1, Vector3};
use naps_geometry::{
    Gaussian2, GeometryError, Mat2, Mat3, Pose2, Vec2, bhattacharyya_coefficient, bhattacharyya_coefficient_pose,
    bhattacharyya_distance, bhattacharyya_distance_pose, chi2_quantile,
};
use proptest::prelude::*;
use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::f64::consts::PI;

// ---------------------------------------------------------------- χ² quantiles

#[test]
fn chi2_two_dof_is_the_closed_form() {
    // For 2 dof the CDF is 1 − e^{−x/2}, so χ²₂(p) = −2 ln(1 − p) exactly;
    // χ²₂(0.95) = −2 ln 0.05 = 5.991464547107979. statrs' safeguarded Newton
    // stops at a relative step of ~1e-14 (its DEFAULT_RELATIVE_ACC), hence 1e-12.
    let q = chi2_quantile(2, 0.95).unwrap();
    assert!((q - (-2.0 * 0.05f64.ln())).abs() < 1e-12, "χ²₂(0.95) = {q}");
    assert!((q - 5.991_464_547_107_979).abs() < 1e-12, "χ²₂(0.95) = {q}");
    for p in [1e-6, 0.01, 0.5, 0.9, 0.99, 0.999_999] {
        let q = chi2_quantile(2, p).unwrap();
        let exact = -2.0 * (1.0 - p).ln();
        assert!((q - exact).abs() <= 1e-12 * (1.0 + exact), "χ²₂({p}) = {q}, exact {exact}");
    }
}

#[test]
fn chi2_four_and_six_dof_round_trip() {
    // Closed-form CDFs for even dof: F₄(x) = 1 − e^{−x/2}(1 + x/2),
    // F₆(x) = 1 − e^{−x/2}(1 + x/2 + x²/8). Both the closed form and statrs'
    // CDF must return p at the quantile; the CDF's slope at these quantiles is
    // ≤ 0.25, so a 1e-12-accurate quantile gives |cdf − p| ≤ ~1e-12.
    let f4 = |x: f64| 1.0 - (-x / 2.0).exp() * (1.0 + x / 2.0);
    let f6 = |x: f64| 1.0 - (-x / 2.0).exp() * (1.0 + x / 2.0 + x * x / 8.0);
    for (dof, f) in [(4usize, &f4 as &dyn Fn(f64) -> f64), (6, &f6)] {
        let dist = ChiSquared::new(dof as f64).unwrap();
        for p in [0.01, 0.05, 0.5, 0.9, 0.95, 0.99, 0.999] {
            let q = chi2_quantile(dof, p).unwrap();
            assert!((dist.cdf(q) - p).abs() < 1e-11, "statrs cdf(χ²_{dof}({p}) = {q}) = {}", dist.cdf(q));
            assert!((f(q) - p).abs() < 1e-11, "closed-form cdf(χ²_{dof}({p}) = {q}) = {}", f(q));
        }
    }
    // Published table values (Abramowitz & Stegun 26.8), 4 decimals.
    assert!((chi2_quantile(4, 0.95).unwrap() - 9.4877).abs() < 1e-4);
    assert!((chi2_quantile(6, 0.95).unwrap() - 12.5916).abs() < 1e-4);
    // Monotone in p and in dof.
    assert!(chi2_quantile(4, 0.9).unwrap() < chi2_quantile(4, 0.95).unwrap());
    assert!(chi2_quantile(2, 0.95).unwrap() < chi2_quantile(4, 0.95).unwrap());
}

#[test]
fn chi2_rejects_bad_arguments() {
    for p in [0.0, 1.0, -0.1, 1.1, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(chi2_quantile(2, p), Err(GeometryError::OutOfRange { .. })),
            "p = {p} accepted: {:?}",
            chi2_quantile(2, p)
        );
    }
    assert!(matches!(chi2_quantile(0, 0.95), Err(GeometryError::OutOfRange { .. })));
    assert!(chi2_quantile(1, 0.95).is_ok());
}

// ----------------------------------------------------------- 2-D Gaussians

#[test]
fn mahalanobis_of_a_hand_computed_case() {
    // S = [[4, 2], [2, 3]], det 8, S⁻¹ = ⅛[[3, −2], [−2, 4]], ν = (1, −2):
    // νᵀS⁻¹ν = (3·1 − 2·2·1·(−2) + 4·4)/8 = 27/8 = 3.375.
    let g = Gaussian2::new(Vec2::new(0.5, 1.0), Mat2::new(4.0, 2.0, 2.0, 3.0)).unwrap();
    let d2 = g.mahalanobis_sq(&Vec2::new(1.5, -1.0)).unwrap();
    assert!((d2 - 3.375).abs() < 1e-14, "{d2}");
    assert_eq!(g.mahalanobis_sq(&g.mean).unwrap(), 0.0);
    // A singular covariance cannot be inverted.
    let flat = Gaussian2::new_unchecked(Vec2::zeros(), Mat2::new(1.0, 1.0, 1.0, 1.0));
    assert!(matches!(flat.mahalanobis_sq(&Vec2::new(1.0, 0.0)), Err(GeometryError::NotPositiveDefinite { .. })));
}

#[test]
fn gaussian_new_validates() {
    let m = Vec2::new(1.0, 2.0);
    assert!(Gaussian2::new(m, Mat2::new(1.0, 0.5, 0.5, 1.0)).is_ok());
    assert!(Gaussian2::new(m, Mat2::zeros()).is_ok(), "a point mass is PSD");
    assert!(matches!(Gaussian2::new(m, Mat2::new(1.0, 2.0, 2.0, 1.0)), Err(GeometryError::NotPositiveDefinite { .. })));
    assert!(matches!(Gaussian2::new(m, Mat2::new(1.0, 0.5, 0.4, 1.0)), Err(GeometryError::NotPositiveDefinite { .. })));
    assert!(matches!(
        Gaussian2::new(m, Mat2::new(-1.0, 0.0, 0.0, 1.0)),
        Err(GeometryError::NotPositiveDefinite { .. })
    ));
    assert!(matches!(Gaussian2::new(Vec2::new(f64::NAN, 0.0), Mat2::identity()), Err(GeometryError::NonFinite { .. })));
    assert!(matches!(Gaussian2::new(m, Mat2::new(1.0, 0.0, 0.0, f64::INFINITY)), Err(GeometryError::NonFinite { .. })));
}

#[test]
fn ellipse_of_a_rotated_gaussian() {
    // Σ = R(φ)·diag(9, 1)·R(φ)ᵀ with φ = 0.4: semi-axes √(k·9), √(k·1), orientation φ.
    let phi = 0.4f64;
    let r = nalgebra::Rotation2::new(phi).into_inner();
    let cov = r * Mat2::new(9.0, 0.0, 0.0, 1.0) * r.transpose();
    let g = Gaussian2::new(Vec2::new(3.0, -1.0), cov).unwrap();
    let k = chi2_quantile(2, 0.95).unwrap();
    let e = g.ellipse(k);
    assert!((e.semi_major - (9.0 * k).sqrt()).abs() < 1e-12);
    assert!((e.semi_minor - k.sqrt()).abs() < 1e-12);
    assert!((e.orientation - phi).abs() < 1e-12);
    assert_eq!(e.center, g.mean);
    let (l1, l2) = g.eigenvalues();
    assert!((l1 - 9.0).abs() < 1e-12 && (l2 - 1.0).abs() < 1e-12);
    // A point on the major axis' end has Mahalanobis distance k.
    let tip = g.mean + Vec2::new(phi.cos(), phi.sin()) * e.semi_major;
    assert!((g.mahalanobis_sq(&tip).unwrap() - k).abs() < 1e-12);
}

proptest! {
    // A fixed seed: a failure is reproducible from the log.
    #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0xf1959d), failure_persistence: None, ..proptest::test_runner::Config::default() })]
    #[test]
    fn cholesky_psd_reproduces_the_covariance(a in 0.0..10.0f64, c in 0.0..10.0f64, rho in -1.0..1.0f64) {
        let b = rho * (a * c).sqrt();
        let g = Gaussian2::new_unchecked(Vec2::zeros(), Mat2::new(a, b, b, c));
        let l = g.cholesky_psd();
        prop_assert_eq!(l[(0, 1)], 0.0);
        // L Lᵀ = Σ to rounding of entries ≤ 10 (the clamp at a zero pivot only
        // drops a rounding-sized negative number).
        prop_assert!((l * l.transpose() - g.cov).amax() <= 1e-12 * (1.0 + a + c));
    }

    #[test]
    fn density_integrates_to_one_roughly(a in 0.5..2.0f64, c in 0.5..2.0f64, rho in -0.8..0.8f64) {
        // Midpoint rule on [−8σ, 8σ]² with 200² cells: quadrature error ≪ 1e-3.
        let b = rho * (a * c).sqrt();
        let g = Gaussian2::new(Vec2::new(1.0, -1.0), Mat2::new(a, b, b, c)).unwrap();
        let half = 8.0 * a.max(c).sqrt();
        let n = 200;
        let h = 2.0 * half / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let p = g.mean + Vec2::new(-half + (i as f64 + 0.5) * h, -half + (j as f64 + 0.5) * h);
                sum += g.density(&p) * h * h;
            }
        }
        prop_assert!((sum - 1.0).abs() < 1e-3, "∫ density = {sum}");
    }
}

// ---------------------------------------------------- Bhattacharyya coefficient

/// The 1-D closed form: BC = √(2σ₁σ₂/(σ₁²+σ₂²))·exp(−(μ₁−μ₂)²/(4(σ₁²+σ₂²))).
fn bc_1d(dmu: f64, s1: f64, s2: f64) -> f64 {
    let v = s1 * s1 + s2 * s2;
    (2.0 * s1 * s2 / v).sqrt() * (-dmu * dmu / (4.0 * v)).exp()
}

/// A random SPD 3×3 matrix `L Lᵀ + 0.05·I`.
fn spd3() -> impl Strategy<Value = Matrix3<f64>> {
    prop::collection::vec(-1.0..1.0f64, 6).prop_map(|v| {
        let l = Matrix3::new(v[0], 0.0, 0.0, v[1], v[2], 0.0, v[3], v[4], v[5]);
        l * l.transpose() + Matrix3::identity() * 0.05
    })
}

#[test]
fn bhattacharyya_of_identical_gaussians_is_one() {
    let cov = Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.0, -0.2, 0.1, -0.2, 0.5);
    let bc = bhattacharyya_coefficient(&Vector3::zeros(), &cov, &cov).unwrap();
    assert!((bc - 1.0).abs() < 1e-12, "{bc}");
    let p = Pose2::new(3.0, 4.0, PI);
    let bc = bhattacharyya_coefficient_pose(&p, &cov, &Pose2::new(3.0, 4.0, -PI), &cov).unwrap();
    assert!((bc - 1.0).abs() < 1e-12, "θ = π and −π are the same heading: {bc}");
}

proptest! {
    // A fixed seed: a failure is reproducible from the log.
    #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0xd1acdd), failure_persistence: None, ..proptest::test_runner::Config::default() })]
    #[test]
    fn bhattacharyya_is_symmetric_and_in_unit_interval(
        d in prop::collection::vec(-3.0..3.0f64, 3),
        c1 in spd3(),
        c2 in spd3(),
    ) {
        let diff = Vector3::new(d[0], d[1], d[2]);
        let ab = bhattacharyya_coefficient(&diff, &c1, &c2).unwrap();
        let ba = bhattacharyya_coefficient(&(-diff), &c2, &c1).unwrap();
        // Both evaluate the same expression with the operands of each sum
        // swapped: equal to rounding (relative 1e-12).
        prop_assert!((ab - ba).abs() <= 1e-12 * ab.max(1e-300), "{ab} vs {ba}");
        prop_assert!(ab > 0.0 && ab <= 1.0, "{ab}");
        // Same covariances, zero difference: exactly one (to 1e-12).
        let one = bhattacharyya_coefficient(&Vector3::zeros(), &c1, &c1).unwrap();
        prop_assert!((one - 1.0).abs() < 1e-12);
        // Moving the means apart never increases the overlap.
        let further = bhattacharyya_coefficient(&(diff * 2.0), &c1, &c2).unwrap();
        prop_assert!(further <= ab * (1.0 + 1e-12));
    }

    #[test]
    fn bhattacharyya_matches_the_1d_closed_form(dmu in -5.0..5.0f64, s1 in 0.05..5.0f64, s2 in 0.05..5.0f64) {
        let bc = bhattacharyya_coefficient(
            &Vector1::new(dmu),
            &SMatrix::<f64, 1, 1>::new(s1 * s1),
            &SMatrix::<f64, 1, 1>::new(s2 * s2),
        )
        .unwrap();
        let exact = bc_1d(dmu, s1, s2);
        // Two logs and an exp of O(10) arguments: relative rounding ≤ ~1e-14.
        prop_assert!((bc - exact).abs() <= 1e-12 * exact.max(1e-300), "{bc} vs {exact}");
    }

    #[test]
    fn bhattacharyya_of_diagonal_covariances_factorises(
        d in prop::collection::vec(-3.0..3.0f64, 3),
        s1 in prop::collection::vec(0.1..3.0f64, 3),
        s2 in prop::collection::vec(0.1..3.0f64, 3),
    ) {
        let diff = Vector3::new(d[0], d[1], d[2]);
        let c1 = Matrix3::from_diagonal(&Vector3::new(s1[0] * s1[0], s1[1] * s1[1], s1[2] * s1[2]));
        let c2 = Matrix3::from_diagonal(&Vector3::new(s2[0] * s2[0], s2[1] * s2[1], s2[2] * s2[2]));
        let bc = bhattacharyya_coefficient(&diff, &c1, &c2).unwrap();
        let exact: f64 = (0..3).map(|i| bc_1d(d[i], s1[i], s2[i])).product();
        prop_assert!((bc - exact).abs() <= 1e-12 * exact.max(1e-300), "{bc} vs {exact}");
    }

    #[test]
    fn bhattacharyya_pose_wraps_the_heading(
        x in -10.0..10.0f64,
        y in -10.0..10.0f64,
        eps in 1e-4..0.2f64,
        c1 in spd3(),
        c2 in spd3(),
    ) {
        // Poses at θ = π − ε and −π + ε are 2ε apart, not 2π − 2ε.
        let a = Pose2::new(x, y, PI - eps);
        let b = Pose2::new(x + 0.1, y - 0.2, -PI + eps);
        let bc = bhattacharyya_coefficient_pose(&a, &c1, &b, &c2).unwrap();
        let reference = bhattacharyya_coefficient(&Vector3::new(-0.1, 0.2, -2.0 * eps), &c1, &c2).unwrap();
        // The wrapped heading difference carries rounding ≤ ulp(π) ≈ 4.4e-16.
        prop_assert!((bc - reference).abs() <= 1e-12 * reference, "{bc} vs {reference}");
        let unwrapped = bhattacharyya_coefficient(&Vector3::new(-0.1, 0.2, 2.0 * PI - 2.0 * eps), &c1, &c2).unwrap();
        prop_assert!(bc > unwrapped, "{bc} ≤ unwrapped {unwrapped}");
        // Symmetric too.
        let ba = bhattacharyya_coefficient_pose(&b, &c2, &a, &c1).unwrap();
        prop_assert!((bc - ba).abs() <= 1e-12 * bc);
    }
}

#[test]
fn bhattacharyya_pose_near_the_cut_with_a_tight_heading() {
    // σ_θ = 0.05 rad: headings π − 0.01 and −π + 0.01 overlap almost fully,
    // while an unwrapped 2π − 0.02 difference would give BC ≈ e^{−1.1e4/…} ≈ 0.
    let cov = Mat3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0025));
    let a = Pose2::new(0.0, 0.0, PI - 0.01);
    let b = Pose2::new(0.0, 0.0, -PI + 0.01);
    let bc = bhattacharyya_coefficient_pose(&a, &cov, &b, &cov).unwrap();
    // Exact: exp(−⅛·0.02²/0.0025) = exp(−0.02).
    assert!((bc - (-0.02f64).exp()).abs() < 1e-12, "{bc}");
}

#[test]
fn bhattacharyya_rejects_non_positive_definite_covariances() {
    let good = Matrix3::identity();
    let indefinite = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    let singular = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0));
    let nan = Matrix3::from_diagonal(&Vector3::new(1.0, f64::NAN, 1.0));
    let zero = Vector3::zeros();
    for bad in [indefinite, singular, nan, -good] {
        assert!(matches!(
            bhattacharyya_coefficient(&zero, &bad, &good),
            Err(GeometryError::NotPositiveDefinite { .. })
        ));
        assert!(matches!(
            bhattacharyya_coefficient(&zero, &good, &bad),
            Err(GeometryError::NotPositiveDefinite { .. })
        ));
        let p = Pose2::identity();
        assert!(bhattacharyya_coefficient_pose(&p, &bad, &p, &good).is_err());
    }
    // A 2-D instance: the const-generic version works in any dimension.
    let bc =
        bhattacharyya_coefficient(&SVector::<f64, 2>::new(1.0, 0.0), &Mat2::identity(), &Mat2::identity()).unwrap();
    assert!((bc - (-0.125f64).exp()).abs() < 1e-15, "{bc}");
}

/// `λ_min` keeps its relative precision for a thin covariance, where the
/// textbook `(a + c)/2 − √(…)` cancels: `[[1, b], [b, 1]]` with `b = 1 − δ`
/// has the eigenvalues `1 ± b`, and `1 − b` is exact in floating point.
#[test]
fn small_eigenvalue_of_a_thin_covariance_is_accurate() {
    for delta in [1e-4, 1e-8, 1e-10, 1e-12] {
        let b = 1.0 - delta;
        let g = Gaussian2::new_unchecked(Vec2::zeros(), Mat2::new(1.0, b, b, 1.0));
        let (l1, l2) = g.eigenvalues();
        let exact = 1.0 - b;
        assert!((l1 - (1.0 + b)).abs() <= 1e-15, "δ {delta}: λ₁ {l1}");
        assert!((l2 - exact).abs() <= 1e-14 * exact, "δ {delta}: λ₂ {l2} vs {exact}");
        let (p1, p2, e1) = g.principal_axes();
        assert_eq!((p1, p2), (l1, l2));
        // The major axis is the diagonal (1, 1)/√2 (up to sign).
        assert!((e1[0].abs() - 0.5f64.sqrt()).abs() < 1e-15 && (e1[0] - e1[1]).abs() < 1e-15, "{e1:?}");
    }
    // Indefinite and negative matrices keep the sign of λ_min; a PSD projection clamps it.
    let g = Gaussian2::new_unchecked(Vec2::zeros(), Mat2::new(1.0, 2.0, 2.0, 1.0));
    assert_eq!(g.eigenvalues(), (3.0, -1.0));
    assert_eq!(g.principal_axes().1, 0.0);
    let g = Gaussian2::new_unchecked(Vec2::zeros(), Mat2::new(-1.0, 0.0, 0.0, -2.0));
    assert_eq!(g.eigenvalues(), (-1.0, -2.0));
    assert_eq!(g.principal_axes(), (0.0, 0.0, Vec2::new(1.0, 0.0)));
    // The isotropic case has no preferred axis: e₁ = (1, 0).
    let g = Gaussian2::new_unchecked(Vec2::zeros(), Mat2::identity() * 2.0);
    assert_eq!(g.principal_axes(), (2.0, 2.0, Vec2::new(1.0, 0.0)));
}

proptest! {
    // A fixed seed: a failure is reproducible from the log.
    #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0xcd108e), failure_persistence: None, ..proptest::test_runner::Config::default() })]
    /// The principal axes reproduce the covariance: `λ₁e₁e₁ᵀ + λ₂e₂e₂ᵀ = Σ`
    /// to rounding, with `e₁` a unit vector and `λ₁ ≥ λ₂ ≥ 0`.
    #[test]
    fn principal_axes_reproduce_the_covariance(s1 in 1e-3..10.0f64, s2 in 1e-3..10.0f64, phi in -PI..PI) {
        let (sp, cp) = phi.sin_cos();
        let r = Mat2::new(cp, -sp, sp, cp);
        let cov = r * Mat2::new(s1 * s1, 0.0, 0.0, s2 * s2) * r.transpose();
        let g = Gaussian2::new_unchecked(Vec2::zeros(), (cov + cov.transpose()) * 0.5);
        let (l1, l2, e1) = g.principal_axes();
        prop_assert!(l1 >= l2 && l2 >= 0.0);
        prop_assert!((e1.norm() - 1.0).abs() < 1e-15);
        let e2 = Vec2::new(-e1[1], e1[0]);
        let back = e1 * e1.transpose() * l1 + e2 * e2.transpose() * l2;
        prop_assert!((back - g.cov).amax() <= 1e-14 * (s1 * s1 + s2 * s2), "{back:?} vs {:?}", g.cov);
        // And the eigenvalues are those of the construction, λ₂ to ~κ·ε relative (the entries are rounded).
        let (big, small) = if s1 >= s2 { (s1 * s1, s2 * s2) } else { (s2 * s2, s1 * s1) };
        prop_assert!((l1 - big).abs() <= 1e-14 * big);
        prop_assert!((l2 - small).abs() <= 1e-14 * big, "λ₂ {l2} vs {small}");
    }
}

/// Kahan's difference of products is exact where the naive one cancels.
#[test]
fn kahan_difference_of_products_is_exact_where_naive_cancels() {
    use naps_geometry::gaussian::diff_of_products;
    // (1 + 2⁻²⁷)² − (1 + 2⁻²⁶) = 2⁻⁵⁴ exactly; the naive product rounds it away.
    let a = 1.0 + 2f64.powi(-27);
    let naive = a * a - (1.0 + 2f64.powi(-26));
    assert_eq!(diff_of_products(a, a, 1.0 + 2f64.powi(-26), 1.0), 2f64.powi(-54));
    assert_ne!(naive, 2f64.powi(-54));
}

// ------------------------------------------------------ Bhattacharyya distance

/// The 1-D closed form `D_B = Δ²/(4(σ₁²+σ₂²)) + ½·ln((σ₁²+σ₂²)/(2σ₁σ₂))`.
fn db_1d(dmu: f64, s1: f64, s2: f64) -> f64 {
    let v = s1 * s1 + s2 * s2;
    dmu * dmu / (4.0 * v) + 0.5 * (v / (2.0 * s1 * s2)).ln()
}

proptest! {
    // A fixed seed: a failure is reproducible from the log.
    #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0x7b415e), failure_persistence: None, ..proptest::test_runner::Config::default() })]
    #[test]
    fn bhattacharyya_distance_of_equal_covariances_is_an_eighth_of_the_mahalanobis(
        d in prop::collection::vec(-30.0..30.0f64, 3),
        c in spd3(),
    ) {
        let diff = Vector3::new(d[0], d[1], d[2]);
        let db = bhattacharyya_distance(&diff, &c, &c).unwrap();
        // (Σ + Σ)/2 = Σ exactly, so the determinant term is exactly 0 and
        // D_B = ⅛·ΔᵀΣ⁻¹Δ; here Σ⁻¹ by LU instead of Cholesky. Both solves are
        // backward stable and cond(Σ) ≤ ~61 for spd3 (λ ∈ [0.05, 3.05]):
        // relative error ≲ 61·10·ε ≈ 1.4e-13, so 1e-12.
        let inv = c.try_inverse().unwrap();
        let exact = 0.125 * diff.dot(&(inv * diff));
        prop_assert!((db - exact).abs() <= 1e-12 * exact, "{db} vs {exact}");
    }

    #[test]
    fn bhattacharyya_distance_matches_the_1d_closed_form(
        dmu in -50.0..50.0f64,
        s1 in 0.01..5.0f64,
        s2 in 0.01..5.0f64,
    ) {
        let db = bhattacharyya_distance(
            &Vector1::new(dmu),
            &SMatrix::<f64, 1, 1>::new(s1 * s1),
            &SMatrix::<f64, 1, 1>::new(s2 * s2),
        )
        .unwrap();
        let exact = db_1d(dmu, s1, s2);
        // The determinant term is a difference of logs of magnitude ≤ |ln 1e-4|
        // ≈ 9.2: absolute rounding ≤ ~4·9.2·ε ≈ 1e-14; the Mahalanobis term is
        // a few roundings relative.
        prop_assert!((db - exact).abs() <= 1e-13 + 1e-12 * exact, "{db} vs {exact}");
        prop_assert!(db >= 0.0);
    }

    #[test]
    fn bhattacharyya_coefficient_is_exp_of_minus_the_distance(
        d in prop::collection::vec(-1e3..1e3f64, 3),
        c1 in spd3(),
        c2 in spd3(),
    ) {
        // Far apart (|Δ| up to 1e3 against σ ≤ ~1.7) the coefficient
        // underflows to 0 while the distance stays finite; both are the same
        // computation, so they agree bit for bit.
        let diff = Vector3::new(d[0], d[1], d[2]);
        let db = bhattacharyya_distance(&diff, &c1, &c2).unwrap();
        let bc = bhattacharyya_coefficient(&diff, &c1, &c2).unwrap();
        prop_assert!(db.is_finite() && db >= 0.0, "{db}");
        prop_assert_eq!(bc, (-db).exp());
        let (a, b) = (Pose2::new(d[0], d[1], 0.5), Pose2::new(0.0, 0.0, -0.25));
        let db_pose = bhattacharyya_distance_pose(&a, &c1, &b, &c2).unwrap();
        prop_assert_eq!(bhattacharyya_coefficient_pose(&a, &c1, &b, &c2).unwrap(), (-db_pose).exp());
    }
}

#[test]
fn bhattacharyya_distance_beyond_the_coefficients_underflow() {
    // σ₁ = σ₂ = 0.01, Δ = 10: D_B = 100/(4·2e-4) = 125 000, far past 745.
    let (c, diff) = (SMatrix::<f64, 1, 1>::new(1e-4), Vector1::new(10.0));
    let db = bhattacharyya_distance(&diff, &c, &c).unwrap();
    assert!((db - 125_000.0).abs() <= 1e-12 * 125_000.0, "{db}");
    assert_eq!(bhattacharyya_coefficient(&diff, &c, &c).unwrap(), 0.0);
    // Near the threshold the coefficient is subnormal, then 0; the distance grows on.
    let at = |dmu: f64| bhattacharyya_distance(&Vector1::new(dmu), &c, &c).unwrap();
    assert!(at(0.77) > 740.0 && at(0.78) > at(0.77));
}

#[test]
fn bhattacharyya_distance_pose_wraps_the_heading_and_rejects_nan() {
    let cov = Mat3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0025));
    let a = Pose2::new(0.0, 0.0, PI - 0.01);
    let b = Pose2::new(0.0, 0.0, -PI + 0.01);
    // ⅛·0.02²/0.0025 = 0.02; the wrapped difference carries ≤ ulp(2π) ≈ 8.9e-16
    // absolute, 4.4e-14 relative, doubled by the square: |δD_B| ≤ 1.8e-15.
    let db = bhattacharyya_distance_pose(&a, &cov, &b, &cov).unwrap();
    assert!((db - 0.02).abs() < 2e-15, "{db}");
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    assert!(matches!(bhattacharyya_distance(&nan, &cov, &cov), Err(GeometryError::NonFinite { .. })));
    assert!(matches!(bhattacharyya_coefficient(&nan, &cov, &cov), Err(GeometryError::NonFinite { .. })));
}
