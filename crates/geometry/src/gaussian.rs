//! Gaussian helpers: 2-D Gaussians and their ellipses, the Bhattacharyya
//! distance and coefficient, χ² quantiles.
//!
//! ## Bhattacharyya coefficient [4.1.2]
//!
//! For `N(μ₁, Σ₁)` and `N(μ₂, Σ₂)`, with `Σ = (Σ₁ + Σ₂)/2` and `Δ = μ₁ − μ₂`:
//!
//! ```text
//! D_B = ⅛·Δᵀ Σ⁻¹ Δ + ½·ln( det Σ / √(det Σ₁ · det Σ₂) )        BC = exp(−D_B) ∈ (0, 1]
//! ```
//!
//! [`bhattacharyya_distance`] computes `D_B` and [`bhattacharyya_coefficient`]
//! `BC` for any fixed dimension; [`bhattacharyya_distance_pose`] and
//! [`bhattacharyya_coefficient_pose`] for robot poses, where the heading
//! component of `Δ` is wrapped to `(−π, π]`. `BC` underflows to 0 beyond
//! `D_B ≈ 745` (`exp(−745) ≈ 5·10⁻³²⁴`); the distance stays exact there. The log-determinants come from
//! Cholesky factors, so nearly singular covariances lose no precision.
//!
//! ## Ellipses
//!
//! The level set `{x : (x−μ)ᵀΣ⁻¹(x−μ) ≤ k}` of a 2-D Gaussian is an ellipse
//! with semi-axes `√(k·λᵢ)` along the eigenvectors of `Σ`; with
//! `k = χ²₂(0.95) = −2·ln 0.05 ≈ 5.991` it holds 95 % of the mass.

use crate::{GeometryError, Mat2, Pose2, Vec2, pose_difference};
use nalgebra::{SMatrix, SVector};
use statrs::distribution::{ChiSquared, Continuous, ContinuousCDF};

/// A Gaussian in the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gaussian2 {
    /// Mean, metres.
    pub mean: Vec2,
    /// Covariance, square metres (symmetric positive semi-definite).
    pub cov: Mat2,
}

/// An ellipse: the level set of a 2-D Gaussian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// Centre.
    pub center: Vec2,
    /// Longer semi-axis, metres.
    pub semi_major: f64,
    /// Shorter semi-axis, metres.
    pub semi_minor: f64,
    /// Angle of the major axis, radians counter-clockwise from +x.
    pub orientation: f64,
}

impl Gaussian2 {
    /// A Gaussian from its mean and covariance, checked: finite entries, a
    /// symmetric covariance (to 1e-9 relative) with non-negative eigenvalues.
    ///
    /// # Errors
    /// [`GeometryError::NonFinite`] or [`GeometryError::NotPositiveDefinite`].
    pub fn new(mean: Vec2, cov: Mat2) -> Result<Self, GeometryError> {
        for (i, v) in mean.iter().chain(cov.iter()).enumerate() {
            if !v.is_finite() {
                return Err(GeometryError::NonFinite {
                    what: if i < 2 { "Gaussian mean" } else { "Gaussian covariance" },
                    value: *v,
                });
            }
        }
        let g = Self { mean, cov };
        let scale = cov[(0, 0)].abs() + cov[(1, 1)].abs() + f64::MIN_POSITIVE;
        if (cov[(0, 1)] - cov[(1, 0)]).abs() > 1e-9 * scale || g.min_eigenvalue() < -1e-12 * scale {
            return Err(GeometryError::NotPositiveDefinite {
                what: "Gaussian covariance",
                determinant: cov.determinant(),
                entries: cov.transpose().iter().copied().collect(),
            });
        }
        Ok(g)
    }

    /// A Gaussian without checks (for hot loops whose inputs are already valid).
    #[inline]
    pub const fn new_unchecked(mean: Vec2, cov: Mat2) -> Self {
        Self { mean, cov }
    }

    /// The eigenvalues `(λ_max, λ_min)` of the (symmetrised) covariance,
    /// closed form for a symmetric 2×2 matrix `[[a, b], [b, c]]`.
    ///
    /// `λ_max = (a + c)/2 + √(((a − c)/2)² + b²)` has no cancellation when
    /// `λ_max > 0`; `λ_min` is then `det Σ / λ_max` with `det Σ = ac − b²` by
    /// Kahan's fused difference of products ([`diff_of_products`]), so a thin
    /// covariance (axis ratio 10⁻⁶, say) keeps full relative precision in its
    /// small eigenvalue, where the textbook `(a + c)/2 − √(…)` would cancel to
    /// rounding noise. (When `λ_max ≤ 0` the difference form has no
    /// cancellation and is used.) An indefinite matrix gives `λ_min < 0`.
    #[inline]
    pub fn eigenvalues(&self) -> (f64, f64) {
        let (a, b, c) = self.cov_entries();
        let m = 0.5 * (a + c);
        let r = (0.25 * (a - c) * (a - c) + b * b).sqrt();
        let l1 = m + r;
        if l1 > 0.0 { (l1, diff_of_products(a, c, b, b) / l1) } else { (l1, m - r) }
    }

    /// The principal axes of the covariance as `(λ₁, λ₂, e₁)` with
    /// `Σ = λ₁·e₁e₁ᵀ + λ₂·e₂e₂ᵀ`, `e₂ = (−e₁_y, e₁_x)`, projected onto the
    /// positive semi-definite matrices: `λ₁ = max(λ_max, 0)` and `λ₂` the
    /// `λ_min` of [`Gaussian2::eigenvalues`] (full relative precision)
    /// clamped into `[0, λ₁]`.
    ///
    /// The unit major axis `e₁` comes without trigonometry from the
    /// eigenvector equation, as the normalised `((a − c)/2 + r, b)` when
    /// `a ≥ c` and `(b, (c − a)/2 + r)` otherwise (`r = √(((a − c)/2)² + b²)`):
    /// sums of terms of one sign, so it is accurate to rounding even for a
    /// nearly isotropic or a very thin covariance. An isotropic covariance
    /// gives `e₁ = (1, 0)`. It is the direction `½·atan2(2b, a − c)` up to sign.
    #[inline]
    pub fn principal_axes(&self) -> (f64, f64, Vec2) {
        let (a, b, c) = self.cov_entries();
        let (l1, l2) = self.eigenvalues();
        let l1 = l1.max(0.0);
        let l2 = if l1 > 0.0 { l2.clamp(0.0, l1) } else { 0.0 };
        let h = 0.5 * (a - c);
        let r = (h * h + b * b).sqrt();
        let (ex, ey) = if h >= 0.0 { (h + r, b) } else { (b, r - h) };
        let n = (ex * ex + ey * ey).sqrt();
        let e1 = if n > 0.0 && n.is_finite() { Vec2::new(ex / n, ey / n) } else { Vec2::new(1.0, 0.0) };
        (l1, l2, e1)
    }

    /// The symmetric part of the covariance as `(σ_xx, σ_xy, σ_yy)`.
    #[inline]
    pub fn cov_entries(&self) -> (f64, f64, f64) {
        (self.cov[(0, 0)], 0.5 * (self.cov[(0, 1)] + self.cov[(1, 0)]), self.cov[(1, 1)])
    }

    /// True when the mean and every covariance entry are finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.mean.iter().chain(self.cov.iter()).all(|v| v.is_finite())
    }

    /// The largest eigenvalue of the covariance.
    #[inline]
    pub fn max_eigenvalue(&self) -> f64 {
        self.eigenvalues().0
    }

    /// The smallest eigenvalue of the covariance.
    #[inline]
    pub fn min_eigenvalue(&self) -> f64 {
        self.eigenvalues().1
    }

    /// The ellipse `{x : (x−μ)ᵀΣ⁻¹(x−μ) ≤ k}`.
    pub fn ellipse(&self, k: f64) -> Ellipse {
        let (l1, l2) = self.eigenvalues();
        let a = self.cov[(0, 0)];
        let b = 0.5 * (self.cov[(0, 1)] + self.cov[(1, 0)]);
        let c = self.cov[(1, 1)];
        let orientation = 0.5 * (2.0 * b).atan2(a - c);
        Ellipse {
            center: self.mean,
            semi_major: (k * l1.max(0.0)).sqrt(),
            semi_minor: (k * l2.max(0.0)).sqrt(),
            orientation,
        }
    }

    /// The inverse covariance, with a singular covariance regularised by
    /// `1e-12·(1 + trace)` on the diagonal.
    #[inline]
    pub fn information_regularized(&self) -> Mat2 {
        let eps = 1e-12 * (1.0 + self.cov[(0, 0)].abs() + self.cov[(1, 1)].abs());
        let a = self.cov[(0, 0)] + eps;
        let b = 0.5 * (self.cov[(0, 1)] + self.cov[(1, 0)]);
        let c = self.cov[(1, 1)] + eps;
        let det = (a * c - b * b).max(eps * eps);
        Mat2::new(c / det, -b / det, -b / det, a / det)
    }

    /// The squared Mahalanobis distance `(x−μ)ᵀΣ⁻¹(x−μ)`.
    ///
    /// # Errors
    /// [`GeometryError::NotPositiveDefinite`] when `Σ` cannot be inverted.
    pub fn mahalanobis_sq(&self, x: &Vec2) -> Result<f64, GeometryError> {
        let inv = self.cov.try_inverse().ok_or_else(|| GeometryError::NotPositiveDefinite {
            what: "Gaussian covariance",
            determinant: self.cov.determinant(),
            entries: self.cov.transpose().iter().copied().collect(),
        })?;
        let d = x - self.mean;
        Ok(d.dot(&(inv * d)))
    }

    /// A lower-triangular `L` with `L·Lᵀ = Σ` for a positive semi-definite
    /// `Σ`; tiny negative pivots from rounding are clamped to zero, so a
    /// singular covariance (a line or a point mass) still maps standard
    /// normal points onto its support.
    #[inline]
    pub fn cholesky_psd(&self) -> Mat2 {
        let l11 = self.cov[(0, 0)].max(0.0).sqrt();
        let b = 0.5 * (self.cov[(0, 1)] + self.cov[(1, 0)]);
        let l21 = if l11 > 0.0 { b / l11 } else { 0.0 };
        let l22 = (self.cov[(1, 1)] - l21 * l21).max(0.0).sqrt();
        Mat2::new(l11, 0.0, l21, l22)
    }

    /// The density at `x` (regularised as [`Gaussian2::information_regularized`]).
    pub fn density(&self, x: &Vec2) -> f64 {
        let info = self.information_regularized();
        let d = x - self.mean;
        let det_info = info.determinant().max(0.0);
        det_info.sqrt() / (2.0 * std::f64::consts::PI) * (-0.5 * d.dot(&(info * d))).exp()
    }
}

/// `a·b − c·d` with a single rounding error (Kahan's algorithm with fused
/// multiply–adds): `w = c·d` is rounded, its rounding error `e = w − c·d` is
/// recovered exactly by one FMA, and `fma(a, b, −w) + e` is the difference.
/// Where the naive `a*b - c*d` can lose every digit to cancellation (a
/// nearly singular determinant), this is accurate to a couple of ulps of the
/// exact result.
#[inline]
pub fn diff_of_products(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let w = c * d;
    let e = (-c).mul_add(d, w);
    let f = a.mul_add(b, -w);
    f + e
}

/// The determinant by Gaussian elimination with partial pivoting (for error reports).
fn determinant_by_elimination<const D: usize>(m: &SMatrix<f64, D, D>) -> f64 {
    let mut a = *m;
    let mut det = 1.0;
    for k in 0..D {
        let p = (k..D).max_by(|&i, &j| a[(i, k)].abs().total_cmp(&a[(j, k)].abs())).unwrap_or(k);
        if a[(p, k)] == 0.0 {
            return 0.0;
        }
        if p != k {
            a.swap_rows(p, k);
            det = -det;
        }
        det *= a[(k, k)];
        for i in k + 1..D {
            let f = a[(i, k)] / a[(k, k)];
            for j in k..D {
                a[(i, j)] -= f * a[(k, j)];
            }
        }
    }
    det
}

/// `ln det` and the Cholesky factor of a symmetric positive-definite matrix.
fn logdet_and_cholesky<const D: usize>(
    m: &SMatrix<f64, D, D>,
    what: &'static str,
) -> Result<(f64, nalgebra::Cholesky<f64, nalgebra::Const<D>>), GeometryError> {
    let not_pd = || GeometryError::NotPositiveDefinite {
        what,
        determinant: determinant_by_elimination(m),
        entries: m.transpose().iter().copied().collect(),
    };
    if m.iter().any(|v| !v.is_finite()) {
        return Err(not_pd());
    }
    let sym = (m + m.transpose()) * 0.5;
    let chol = sym.cholesky().ok_or_else(not_pd)?;
    let logdet = 2.0 * chol.l_dirty().diagonal().iter().map(|v| v.ln()).sum::<f64>();
    if !logdet.is_finite() {
        return Err(not_pd());
    }
    Ok((logdet, chol))
}

/// The Bhattacharyya coefficient of `N(μ₁, Σ₁)` and `N(μ₂, Σ₂)` given their
/// mean difference `Δ = μ₁ − μ₂` (see the module docs): `exp(−D_B)` of
/// [`bhattacharyya_distance`]. It underflows to 0 beyond `D_B ≈ 745`; compare
/// distances where that matters.
///
/// # Errors
/// [`GeometryError::NotPositiveDefinite`] when `Σ₁`, `Σ₂` or their average
/// is not positive definite; [`GeometryError::NonFinite`] for a non-finite `Δ`.
pub fn bhattacharyya_coefficient<const D: usize>(
    diff: &SVector<f64, D>,
    cov1: &SMatrix<f64, D, D>,
    cov2: &SMatrix<f64, D, D>,
) -> Result<f64, GeometryError> {
    Ok((-bhattacharyya_distance(diff, cov1, cov2)?).exp())
}

/// The Bhattacharyya distance
/// `D_B = ⅛·ΔᵀΣ⁻¹Δ + ½·ln(det Σ / √(det Σ₁ · det Σ₂))`, `Σ = (Σ₁ + Σ₂)/2`,
/// of `N(μ₁, Σ₁)` and `N(μ₂, Σ₂)` given `Δ = μ₁ − μ₂` (see the module docs).
/// It is ≥ 0 (a rounding error below 0 is returned as 0) and finite wherever
/// the covariances are positive definite, also where the coefficient
/// `exp(−D_B)` underflows.
///
/// # Errors
/// [`GeometryError::NotPositiveDefinite`] when `Σ₁`, `Σ₂` or their average
/// is not positive definite; [`GeometryError::NonFinite`] for a non-finite `Δ`.
pub fn bhattacharyya_distance<const D: usize>(
    diff: &SVector<f64, D>,
    cov1: &SMatrix<f64, D, D>,
    cov2: &SMatrix<f64, D, D>,
) -> Result<f64, GeometryError> {
    let ld1 = log_det_spd(cov1, "first covariance of the Bhattacharyya coefficient")?;
    let ld2 = log_det_spd(cov2, "second covariance of the Bhattacharyya coefficient")?;
    bhattacharyya_distance_with_log_dets(diff, cov1, ld1, cov2, ld2)
}

/// `ln det Σ` of a symmetric positive-definite matrix by Cholesky, the
/// per-Gaussian part of [`bhattacharyya_coefficient`]: a caller comparing one
/// Gaussian with many computes it once.
///
/// # Errors
/// [`GeometryError::NotPositiveDefinite`] naming `what`.
pub fn log_det_spd<const D: usize>(m: &SMatrix<f64, D, D>, what: &'static str) -> Result<f64, GeometryError> {
    Ok(logdet_and_cholesky(m, what)?.0)
}

/// [`bhattacharyya_coefficient`] with `ln det Σ₁` and `ln det Σ₂` already
/// computed by [`log_det_spd`]; the result is bit-identical.
///
/// # Errors
/// [`GeometryError::NotPositiveDefinite`] when the average is not positive
/// definite; [`GeometryError::NonFinite`] for a non-finite `Δ`.
pub fn bhattacharyya_with_log_dets<const D: usize>(
    diff: &SVector<f64, D>,
    cov1: &SMatrix<f64, D, D>,
    ld1: f64,
    cov2: &SMatrix<f64, D, D>,
    ld2: f64,
) -> Result<f64, GeometryError> {
    Ok((-bhattacharyya_distance_with_log_dets(diff, cov1, ld1, cov2, ld2)?).exp())
}

/// [`bhattacharyya_distance`] with `ln det Σ₁` and `ln det Σ₂` already
/// computed by [`log_det_spd`]; the result is bit-identical.
///
/// # Errors
/// [`GeometryError::NotPositiveDefinite`] when the average is not positive
/// definite; [`GeometryError::NonFinite`] for a non-finite `Δ`.
pub fn bhattacharyya_distance_with_log_dets<const D: usize>(
    diff: &SVector<f64, D>,
    cov1: &SMatrix<f64, D, D>,
    ld1: f64,
    cov2: &SMatrix<f64, D, D>,
    ld2: f64,
) -> Result<f64, GeometryError> {
    if let Some(&value) = diff.iter().find(|v| !v.is_finite()) {
        return Err(GeometryError::NonFinite { what: "mean difference of the Bhattacharyya distance", value });
    }
    let avg = (cov1 + cov2) * 0.5;
    let (ld, chol) = logdet_and_cholesky(&avg, "average covariance of the Bhattacharyya coefficient")?;
    // ΔᵀΣ̄⁻¹Δ = |L⁻¹Δ|² with Σ̄ = L·Lᵀ.
    let mut w = *diff;
    chol.l_dirty().solve_lower_triangular_mut(&mut w);
    let db = 0.125 * w.norm_squared() + 0.5 * (ld - 0.5 * (ld1 + ld2));
    // D_B ≥ 0 (det Σ̄ ≥ √(det Σ₁·det Σ₂) by concavity of ln det); rounding can
    // take the determinant term a few ulps below 0. `exp(−0) = 1`, so the
    // coefficient is the former `exp(−D_B).min(1)` bit for bit.
    Ok(db.max(0.0))
}

/// The Bhattacharyya coefficient of two robot-pose Gaussians `(x, y, θ)`,
/// with the heading difference wrapped to `(−π, π]`.
///
/// # Errors
/// As [`bhattacharyya_coefficient`].
pub fn bhattacharyya_coefficient_pose(
    mean1: &Pose2,
    cov1: &crate::Mat3,
    mean2: &Pose2,
    cov2: &crate::Mat3,
) -> Result<f64, GeometryError> {
    bhattacharyya_coefficient(&pose_difference(mean1, mean2), cov1, cov2)
}

/// The Bhattacharyya distance of two robot-pose Gaussians `(x, y, θ)`, with
/// the heading difference wrapped to `(−π, π]`.
///
/// # Errors
/// As [`bhattacharyya_distance`].
pub fn bhattacharyya_distance_pose(
    mean1: &Pose2,
    cov1: &crate::Mat3,
    mean2: &Pose2,
    cov2: &crate::Mat3,
) -> Result<f64, GeometryError> {
    bhattacharyya_distance(&pose_difference(mean1, mean2), cov1, cov2)
}

/// The quantile `χ²_dof(p)`: the value a χ² variable with `dof` degrees of
/// freedom stays below with probability `p` (`chi2_quantile(2, 0.95) ≈ 5.991`).
///
/// Accurate to a relative 2·10⁻¹³ for dof 1…10 and `p` from 10⁻¹² to
/// `1 − 10⁻¹²` (tested against a double-double reference in `tests/it/chi2.rs`).
///
/// # Errors
/// [`GeometryError::OutOfRange`] for `dof = 0` or `p` outside (0, 1).
pub fn chi2_quantile(dof: usize, p: f64) -> Result<f64, GeometryError> {
    if !(p > 0.0 && p < 1.0) {
        return Err(GeometryError::OutOfRange { what: "χ² probability", value: p, rule: "must be within (0, 1)" });
    }
    let dist = ChiSquared::new(dof as f64).map_err(|_| GeometryError::OutOfRange {
        what: "χ² degrees of freedom",
        value: dof as f64,
        rule: "must be ≥ 1",
    })?;
    if dof == 0 {
        return Err(GeometryError::OutOfRange { what: "χ² degrees of freedom", value: 0.0, rule: "must be ≥ 1" });
    }
    // statrs stops its Newton iteration once a step is below ~1e-9 (relative),
    // leaving the quantile ~1e-9 off (χ²₂(0.95) came out 5.9914645461 instead
    // of −2 ln 0.05 = 5.9914645471), and in the far lower tail its answer is
    // off by orders of magnitude (χ²₁(1e−6) came out 9.3e−10, not 1.5708e−12).
    // Polish it with Newton steps on the cdf (on the survival function in the
    // upper half, where 1 − cdf keeps its precision), keeping a step only
    // while it reduces the residual. A full step that would leave (0, ∞) or
    // not reduce the residual is halved until it does: near 0 the cdf is
    // concave (dof 1) and a full Newton step from the right overshoots below
    // zero — one halving lands on `x·p/F(x)`, the geometric mean of `F(x)` and
    // `p` for `F ∝ √x`, so the log-error halves per step until Newton's
    // quadratic convergence takes over. Only when no halving (down to a step
    // that no longer changes `x`) reduces the residual is `x` final.
    let upper = p > 0.5;
    let target = if upper { 1.0 - p } else { p };
    let residual = |x: f64| if upper { dist.sf(x) - target } else { dist.cdf(x) - target };
    let mut x = dist.inverse_cdf(p);
    if x == 0.0 {
        // The quantile underflows (dof 1 below p ≈ 1e−154): 0 is its nearest double.
        return Ok(0.0);
    }
    if !(x > 0.0 && x.is_finite()) {
        return Err(GeometryError::NonFinite { what: "χ² quantile (before refinement)", value: x });
    }
    let mut res = residual(x);
    for _ in 0..CHI2_MAX_NEWTON_STEPS {
        let density = dist.pdf(x);
        if !(density > 0.0 && density.is_finite() && res != 0.0) {
            break;
        }
        // d sf/dx = −pdf, d cdf/dx = +pdf: the full Newton step is x − step.
        let mut step = if upper { -res / density } else { res / density };
        let mut improved = false;
        for _ in 0..CHI2_MAX_HALVINGS {
            let next = x - step;
            if next == x {
                break;
            }
            if next > 0.0 && next.is_finite() {
                let next_res = residual(next);
                if next_res.abs() < res.abs() {
                    x = next;
                    res = next_res;
                    improved = true;
                    break;
                }
            }
            step *= 0.5;
        }
        if !improved {
            break;
        }
    }
    Ok(x)
}

/// Newton steps of [`chi2_quantile`]'s refinement at most (from statrs' worst
/// start seen, see `tests/it/chi2.rs`, it needs far fewer).
const CHI2_MAX_NEWTON_STEPS: usize = 64;

/// Halvings of one Newton step at most: `2⁻⁶⁴` of a step is far below one
/// ulp of `x` for any step the refinement takes.
const CHI2_MAX_HALVINGS: usize = 64;
