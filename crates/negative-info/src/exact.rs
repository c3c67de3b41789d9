//! The reference `P_f`: the Gaussian mass of the sensor sector by quadrature
//! to an absolute tolerance [docs/MODEL.md "exact"; thesis (3.14)].
//!
//! In polar coordinates about the sensor, `x = r·u(b)`, `u(b) = (cos b, sin b)`:
//!
//! ```text
//! P = ∫_{−α}^{α} I(b) db,      I(b) = ∫_0^R N(r·u(b); μ, Σ) r dr
//! ```
//!
//! ## The radial integral in closed form
//!
//! With `A = Σ⁻¹` the exponent along the ray is the quadratic
//! `q(r) = a r² − 2βr + c`, `a = uᵀAu`, `β = uᵀAμ`, `c = μᵀAμ`. Completing the
//! square, `q(r) = (r − m)²/s² + κ` with
//!
//! ```text
//! m = β/a                 the point of the ray closest to μ (in Σ's metric)
//! s² = 1/a                the variance of r along the ray, given the ray
//! κ = c − β²/a            the squared Mahalanobis distance from μ to the line
//! ```
//!
//! and, writing `t₀ = m/(s√2)` and `t_R = (R − m)/(s√2)`,
//!
//! ```text
//! ∫_0^R r e^{−q/2} dr = e^{−κ/2} [ ∫_0^R (r−m) e^{−(r−m)²/2s²} dr + m ∫_0^R e^{−(r−m)²/2s²} dr ]
//!                     = e^{−κ/2} [ s² (e^{−t₀²} − e^{−t_R²}) + m·s·√(π/2)·(erf t_R − erf(−t₀)) ]
//! ```
//!
//! so that, with the normalisation `1/(2π√det Σ)`,
//!
//! ```text
//! I(b) = (1/2π) · [ (√det Σ / v⊥)·(e^{−κ/2−t₀²} − e^{−κ/2−t_R²}) + (m/√v⊥)·√(π/2)·e^{−κ/2}·(erf t_R − erf(−t₀)) ]
//! ```
//!
//! ### Annular sectors
//!
//! The same integrand serves a cell `[r₀, r₁] × [b₀, b₁]` of a detection
//! table ([`crate::detection`]): the radial integral runs from `r₀` instead of
//! 0, i.e. `t₀ = (m − r₀)/(s√2)` and `t_R = (r₁ − m)/(s√2)`, and the bearing
//! integral over `[b₀, b₁]` instead of `[−α, α]`. The sector is the annular
//! sector `[0, R] × [−α, α]`, evaluated through the very same arithmetic
//! ([`Exact::estimate`] and [`Exact::annular_estimate`] of that cell give the
//! same bits). For `r₀ > 0` the bearings where the major axis crosses the
//! inner arc are peak candidates too (see below).
//!
//! ### A form without `Σ⁻¹`
//!
//! For a symmetric 2×2 matrix `(xᵀAx)(yᵀAy) − (xᵀAy)² = det A·(x × y)²`, and
//! `A = adj Σ / det Σ` with `uᵀ(adj Σ)u = u⊥ᵀΣu⊥ =: v⊥`, `u⊥ = (−sin b, cos b)`.
//! Hence
//!
//! ```text
//! κ = (μ·u⊥)² / v⊥          m = uᵀ(adj Σ)μ / v⊥          s² = det Σ / v⊥
//! ```
//!
//! — the perpendicular offset of the mean over the perpendicular variance,
//! the along-ray position of the conditional mean, and the conditional
//! variance. Nothing is inverted, and the cancellation in `c − β²/a` (two
//! numbers of size `|μ|²/λ_min` whose difference can be O(1)) never happens.
//! The evaluation is in the eigenframe `Σ = R(φ)·diag(λ₁, λ₂)·R(φ)ᵀ`,
//! `p = R(φ)ᵀμ`, `β = b − φ`:
//!
//! ```text
//! v⊥ = λ₁ sin²β + λ₂ cos²β      μ·u⊥ = −p_x sin β + p_y cos β      uᵀ(adj Σ)μ = λ₂ cos β·p_x + λ₁ sin β·p_y      det Σ = λ₁λ₂
//! ```
//!
//! — sums of non-negative terms, where the Cartesian `σ_xx s² − 2σ_xy sc + σ_yy c²`
//! would cancel down to `λ₂` along the major axis and lose `log₁₀(λ₁/λ₂)`
//! digits. `λ₁ = tr/2 + √(…)` has no cancellation; `λ₂ = det Σ/λ₁` with
//! `det Σ` by Kahan's fused-multiply-add difference of products, so a nearly
//! singular `Σ` (a line) keeps full relative precision.
//!
//! ### Cancellation
//!
//! `erf t_R − erf(−t₀)` is evaluated as a difference of `erfc` values when
//! both arguments have the same sign (a Gaussian far before or beyond the
//! arc along this ray), so that the tiny difference of two numbers near ±1
//! keeps its relative accuracy. The two bracketed terms can still cancel when
//! the ray points away from the mean (`m < 0`); both are then bounded by
//! `e^{−c/2}` times a modest factor, so the absolute error stays at rounding
//! level and the result is clamped at 0.
//!
//! ## The bearing integral
//!
//! `I(b)` is smooth but can be sharply peaked: a tight Gaussian at distance
//! `|μ|` occupies an angular width of about `√λ_min/|μ|`, and a Gaussian
//! straddling the apex concentrates along its major axis with width
//! `√(λ_min/λ_max)`. An adaptive rule started on `[−α, α]` alone could sample
//! only the tails and stop. So `[−α, α]` is first cut at geometric sequences
//! of bearings `c ± w·2ʲ` around each feature candidate `c` with `w` its
//! width — the mean's bearing and its opposite (`w = √λ₂/|μ|`), the major
//! axis and its opposite (`w = √(λ₂/λ₁)`; a thin Gaussian through the apex),
//! the bearings where the major axis crosses the arc (`w = √λ₂/R`; there the
//! radial cut-off of a thin Gaussian is a sharp step in `b`), all with their
//! 2π images — and into pieces no wider than 0.25 rad. Then global adaptive
//! Gauss–Kronrod (7-point Gauss, 15-point Kronrod) bisects the piece with the
//! largest error estimate until the summed estimate is below the tolerance.
//! The error estimate is the plain `|K₁₅ − G₇|` — the error of the *Gauss*
//! rule, a conservative bound on the Kronrod value that is returned.
//!
//! ## Singular covariances: regularisation
//!
//! A point mass or a line has no density. The eigenvalues are replaced by
//! `λᵢ + ε` (i.e. `Σ + ε·I`), with
//!
//! ```text
//! ε = (10⁻⁴ · max(tol, 10⁻⁶) · ℓ)²,      ℓ = max(R, |μ|)
//! ```
//!
//! (a slightly negative `λ₂` from rounding is first clamped to 0). It is tied
//! to the tolerance: a blur of standard deviation `√ε` moves mass only across
//! the sector's boundary — about `√ε × (the Gaussian's 1-D density across the
//! boundary) × (boundary length)` to first order, and to second order when
//! the density is smooth there — far below `tol` unless the Gaussian is
//! itself narrower than ~`√ε` across the boundary. The floor `√ε ≥ 10⁻¹⁰·ℓ`
//! (at tolerances below 10⁻⁶) keeps the angular peaks wider than ~10⁻¹⁰ rad
//! so that `f64` bearings resolve them. For a point mass at distance `d` from
//! the boundary the result is `Φ(d/√ε)`-close to the 0-or-1 indicator —
//! exact to the tolerance except within a few `√ε` (≈10⁻¹⁰·R at tight
//! tolerances) of the boundary, where the true answer is discontinuous
//! anyway. A line through the apex loses the mass within ~`√ε/tan α` of the
//! apex, where the wedge is narrower than the blur.

use crate::NiError;
pub(crate) use naps_geometry::gaussian::diff_of_products;
use naps_geometry::{Gaussian2, Sector};
use statrs::function::erf::{erf, erfc};
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::{PI, SQRT_2};

/// The smallest absolute tolerance [`Exact::new`] accepts (below it the
/// rounding error of the sum of pieces dominates).
pub const MIN_TOLERANCE: f64 = 1e-13;
/// The largest absolute tolerance [`Exact::new`] accepts.
pub const MAX_TOLERANCE: f64 = 0.1;
/// At most this many bearing pieces are refined; beyond it the estimate is
/// returned with `converged = false`.
pub const MAX_INTERVALS: usize = 20_000;
/// The widest initial bearing piece, radians.
const MAX_PIECE: f64 = 0.25;

/// A cell of the plane in polar coordinates about the sensor: ranges
/// `[r_min, r_max]` and bearings `[b_min, b_max]` (radians, within `[−π, π]`).
/// A [`Sector`] is the cell `[0, R] × [−α, α]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnnularSector {
    r_min: f64,
    r_max: f64,
    b_min: f64,
    b_max: f64,
}

impl AnnularSector {
    /// The cell `[r_min, r_max] × [b_min, b_max]`.
    ///
    /// # Errors
    /// [`NiError::OutOfRange`] naming the bound unless `0 ≤ r_min < r_max < ∞`
    /// and `−π ≤ b_min < b_max ≤ π`.
    pub fn new(r_min: f64, r_max: f64, b_min: f64, b_max: f64) -> Result<Self, NiError> {
        let fail = |what, value, rule| Err(NiError::OutOfRange { what, value, rule });
        if !(r_min.is_finite() && r_min >= 0.0) {
            return fail("annular sector r_min", r_min, "must be finite and ≥ 0");
        }
        if !(r_max.is_finite() && r_max > r_min) {
            return fail("annular sector r_max", r_max, "must be finite and > r_min");
        }
        if !(-PI..=PI).contains(&b_min) {
            return fail("annular sector b_min", b_min, "must be within [−π, π]");
        }
        if !(b_max > b_min && b_max <= PI) {
            return fail("annular sector b_max", b_max, "must be > b_min and ≤ π");
        }
        Ok(Self { r_min, r_max, b_min, b_max })
    }

    /// The sector as the cell `[0, R] × [−α, α]`.
    #[inline]
    pub fn from_sector(sector: &Sector) -> Self {
        let alpha = sector.half_angle();
        Self { r_min: 0.0, r_max: sector.range(), b_min: -alpha, b_max: alpha }
    }

    /// `(r_min, r_max)`, metres.
    #[inline]
    pub fn ranges(&self) -> (f64, f64) {
        (self.r_min, self.r_max)
    }

    /// `(b_min, b_max)`, radians.
    #[inline]
    pub fn bearings(&self) -> (f64, f64) {
        (self.b_min, self.b_max)
    }

    /// Whether the sensor-frame point `p` lies in the closed cell (bearing by `atan2`).
    #[inline]
    pub fn contains_local(&self, p: &naps_geometry::Vec2) -> bool {
        let r = p[0].hypot(p[1]);
        let b = p[1].atan2(p[0]);
        r >= self.r_min && r <= self.r_max && b >= self.b_min && b <= self.b_max
    }
}

/// The reference quadrature of the footprint probability.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exact {
    /// Absolute tolerance on `P`. Set through [`Exact::new`]; if the field is
    /// set directly to a value outside `[MIN_TOLERANCE, MAX_TOLERANCE]` (or
    /// NaN), it is clamped into that range (NaN → `MIN_TOLERANCE`).
    pub tolerance: f64,
}

/// The result of one quadrature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactEstimate {
    /// The probability, clamped to `[0, 1]`.
    pub value: f64,
    /// The summed error estimate of all pieces (an estimate of `|value − P|`).
    pub error: f64,
    /// How many bearing pieces the final partition has.
    pub intervals: usize,
    /// Whether the error estimate met the tolerance (false only when
    /// [`MAX_INTERVALS`] was reached or a piece could not be split further).
    pub converged: bool,
}

impl Exact {
    /// A reference integrator with absolute tolerance `tolerance`.
    ///
    /// # Errors
    /// [`NiError::OutOfRange`] unless `MIN_TOLERANCE ≤ tolerance ≤ MAX_TOLERANCE`.
    pub fn new(tolerance: f64) -> Result<Self, NiError> {
        if !(MIN_TOLERANCE..=MAX_TOLERANCE).contains(&tolerance) {
            return Err(NiError::OutOfRange {
                what: "exact quadrature tolerance",
                value: tolerance,
                rule: "must be within [1e-13, 0.1]",
            });
        }
        Ok(Self { tolerance })
    }

    /// The tolerance actually used (the field clamped into range).
    #[inline]
    pub fn effective_tolerance(&self) -> f64 {
        if self.tolerance.is_nan() { MIN_TOLERANCE } else { self.tolerance.clamp(MIN_TOLERANCE, MAX_TOLERANCE) }
    }

    /// The footprint probability with its error estimate.
    ///
    /// # Errors
    /// [`NiError::InvalidGaussian`] when the mean or covariance is not finite,
    /// or the covariance has an eigenvalue below `−10⁻⁹·(|σ_xx| + |σ_yy|)`
    /// (not positive semi-definite beyond rounding).
    pub fn estimate(&self, g: &Gaussian2, sector: &Sector) -> Result<ExactEstimate, NiError> {
        self.annular_estimate(g, &AnnularSector::from_sector(sector))
    }

    /// The Gaussian mass of an annular sector with its error estimate (the
    /// same quadrature; module docs, "Annular sectors").
    ///
    /// # Errors
    /// [`NiError::InvalidGaussian`] as [`Exact::estimate`].
    pub fn annular_estimate(&self, g: &Gaussian2, cell: &AnnularSector) -> Result<ExactEstimate, NiError> {
        let (sxx, sxy, syy, l1) = checked_entries(g)?;
        let tol = self.effective_tolerance();
        let (mx, my) = (g.mean[0], g.mean[1]);
        let radius = mx.hypot(my);
        let (inner, range) = (cell.r_min, cell.r_max);

        // The eigenframe: λ₁ without cancellation, λ₂ = det Σ/λ₁ (Kahan), φ the major axis.
        let phi = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let det = diff_of_products(sxx, syy, sxy, sxy);
        let l1 = l1.max(0.0);
        let l2 = if l1 > 0.0 { (det / l1).clamp(0.0, l1) } else { 0.0 };
        // Regularisation (module docs).
        let ell = range.max(radius);
        let delta = 1e-4 * tol.max(1e-6) * ell;
        let eps = (delta * delta).max(f64::MIN_POSITIVE);
        let (r1, r2) = (l1 + eps, l2 + eps);
        let (sp, cp) = phi.sin_cos();
        let f = RadialIntegral {
            phi,
            l1: r1,
            l2: r2,
            px: cp * mx + sp * my,
            py: -sp * mx + cp * my,
            sqrt_det: (r1 * r2).sqrt(),
            inner,
            range,
        };

        // Peak candidates and their widths.
        let b_mu = my.atan2(mx);
        let w_mu = if radius > 0.0 { (r2.sqrt() / radius).min(1.0) } else { 1.0 };
        let w_phi = (r2 / r1).sqrt().min(1.0);
        let mut peaks = vec![(b_mu, w_mu), (b_mu + PI, w_mu), (phi, w_phi), (phi + PI, w_phi)];
        // Where the major axis μ + s·e₁ crosses the arc |x| = R, a thin Gaussian's radial
        // cut-off erf((R − m)/s_r√2) steps over a bearing width of about √λ₂/R.
        // The inner arc of an annular cell likewise (none for a sector: r₀ = 0).
        let (px, py) = (f.px, f.py);
        for arc in [range, inner] {
            if arc > 0.0 && py.abs() <= arc {
                let half_chord = ((arc - py.abs()) * (arc + py.abs())).sqrt();
                let w_arc = (r2.sqrt() / arc).min(1.0);
                for s_along in [-px - half_chord, -px + half_chord] {
                    let (x, y) = (mx + s_along * cp, my + s_along * sp);
                    peaks.push((y.atan2(x), w_arc));
                }
            }
        }
        let mut cuts = breakpoints(cell.b_min, cell.b_max, &peaks);
        cuts.dedup_by(|b, a| *b - *a <= 4.0 * f64::EPSILON * (1.0 + a.abs()));

        let (value, error, intervals, converged) = integrate_adaptive(|b| f.eval(b), &cuts, tol);
        Ok(ExactEstimate {
            value: if value.is_nan() { 0.0 } else { value.clamp(0.0, 1.0) },
            error,
            intervals,
            converged: converged && error <= tol,
        })
    }
}

/// The χ² level beyond which the exact method, inside the tree, treats a
/// feature's mass in the footprint as zero: `−2·ln(10⁻¹²)`, so at most 10⁻¹²
/// of it is neglected.
pub const FAR_LEVEL: f64 = 55.262_042_231_857_1;

/// The radial integral `I(b)` of the module docs for one (regularised)
/// Gaussian, held in its eigenframe: `Σ = R(φ)·diag(λ₁, λ₂)·R(φ)ᵀ` and
/// `p = R(φ)ᵀμ`. With `β = b − φ`,
/// `v⊥ = λ₁ sin²β + λ₂ cos²β`, `μ·u⊥ = −p_x sin β + p_y cos β`,
/// `uᵀ(adj Σ)μ = λ₂ cos β·p_x + λ₁ sin β·p_y`: sums of non-negative terms
/// where the Cartesian form `σ_xx s² − 2σ_xy sc + σ_yy c²` would cancel to
/// `λ₂` along the major axis.
#[derive(Debug, Clone, Copy)]
struct RadialIntegral {
    phi: f64,
    l1: f64,
    l2: f64,
    px: f64,
    py: f64,
    sqrt_det: f64,
    /// The inner radius `r₀` (0 for a sector).
    inner: f64,
    /// The outer radius `r₁ = R`.
    range: f64,
}

impl RadialIntegral {
    /// `I(b) = ∫_{r₀}^{R} N(r·u(b); μ, Σ) r dr`.
    #[inline]
    fn eval(&self, b: f64) -> f64 {
        let (s, c) = (b - self.phi).sin_cos();
        let v_perp = self.l1 * s * s + self.l2 * c * c;
        let d_perp = -self.px * s + self.py * c;
        let half_kappa = 0.5 * d_perp * d_perp / v_perp;
        let m = (self.l2 * c * self.px + self.l1 * s * self.py) / v_perp;
        // s_r = √(det Σ / v⊥) > 0 because det Σ = λ₁λ₂ > 0 after regularisation.
        let inv = 1.0 / (SQRT_2 * (self.sqrt_det * self.sqrt_det / v_perp).sqrt());
        // `m − 0.0` is `m` exactly: a sector's bits are those of the plain `m·inv`.
        let t0 = (m - self.inner) * inv;
        let tr = (self.range - m) * inv;
        let term1 = self.sqrt_det / v_perp * ((-half_kappa - t0 * t0).exp() - (-half_kappa - tr * tr).exp());
        let term2 = m / v_perp.sqrt() * (0.5 * PI).sqrt() * (-half_kappa).exp() * erf_diff(-t0, tr);
        let v = (term1 + term2) / (2.0 * PI);
        if v > 0.0 { v } else { 0.0 }
    }

    /// The same for a Gaussian given by its covariance entries (for tests).
    #[cfg(test)]
    fn from_cov(sxx: f64, sxy: f64, syy: f64, mx: f64, my: f64, range: f64) -> Self {
        let g = Gaussian2::new_unchecked(naps_geometry::Vec2::zeros(), naps_geometry::Mat2::new(sxx, sxy, sxy, syy));
        let (l1, _) = g.eigenvalues();
        let l2 = diff_of_products(sxx, syy, sxy, sxy) / l1;
        let phi = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let (sp, cp) = phi.sin_cos();
        let (px, py) = (cp * mx + sp * my, -sp * mx + cp * my);
        Self { phi, l1, l2, px, py, sqrt_det: (l1 * l2).sqrt(), inner: 0.0, range }
    }
}

/// Global adaptive Gauss–Kronrod of `f` over the pieces `cuts` (sorted):
/// bisect the piece with the largest error estimate until the summed
/// estimate is below `tol`, [`MAX_INTERVALS`] pieces are reached or a piece
/// cannot be split. Returns `(value, error, pieces, converged)`, the value
/// re-summed smallest piece first.
pub(crate) fn integrate_adaptive(f: impl Fn(f64) -> f64, cuts: &[f64], tol: f64) -> (f64, f64, usize, bool) {
    let mut heap = BinaryHeap::with_capacity(cuts.len() * 4);
    let mut total_err = 0.0;
    for w in cuts.windows(2) {
        let seg = Segment::new(w[0], w[1], &f);
        total_err += seg.error;
        heap.push(seg);
    }
    let mut converged = true;
    while total_err > tol {
        if heap.len() >= MAX_INTERVALS {
            converged = false;
            break;
        }
        let Some(worst) = heap.pop() else { break };
        let mid = 0.5 * (worst.a + worst.b);
        if !(mid > worst.a && mid < worst.b) {
            heap.push(worst);
            converged = false;
            break;
        }
        let left = Segment::new(worst.a, mid, &f);
        let right = Segment::new(mid, worst.b, &f);
        total_err += left.error + right.error - worst.error;
        heap.push(left);
        heap.push(right);
        if !total_err.is_finite() {
            total_err = heap.iter().map(|p| p.error).sum();
        }
    }
    // Re-sum from the pieces, smallest first, to shed the drift of the running sums.
    let mut pieces: Vec<Segment> = heap.into_vec();
    pieces.sort_by(|p, q| p.value.total_cmp(&q.value));
    let value: f64 = pieces.iter().map(|p| p.value).sum();
    let error: f64 = pieces.iter().map(|p| p.error).sum();
    (value, error, pieces.len(), converged)
}

/// The covariance entries `(σ_xx, σ_xy, σ_yy)` and `λ_max` of a valid
/// Gaussian: finite, and positive semi-definite beyond rounding (no
/// eigenvalue or variance below `−10⁻⁹·(|σ_xx| + |σ_yy|)`).
///
/// # Errors
/// [`NiError::InvalidGaussian`] naming the rule, with the mean and covariance.
pub(crate) fn checked_entries(g: &Gaussian2) -> Result<(f64, f64, f64, f64), NiError> {
    let invalid = |rule| NiError::InvalidGaussian {
        rule,
        mean: [g.mean[0], g.mean[1]],
        cov: [g.cov[(0, 0)], g.cov[(0, 1)], g.cov[(1, 0)], g.cov[(1, 1)]],
    };
    if !g.is_finite() {
        return Err(invalid("non-finite entries"));
    }
    let (sxx, sxy, syy) = g.cov_entries();
    let (l1, l2) = g.eigenvalues();
    let scale = sxx.abs() + syy.abs();
    if l2 < -1e-9 * scale || sxx < -1e-9 * scale || syy < -1e-9 * scale {
        return Err(invalid("covariance not positive semi-definite"));
    }
    Ok((sxx, sxy, syy, l1))
}

/// `erf(y) − erf(x)` for `x ≤ y`, by `erfc` when both have the same sign.
#[inline]
pub(crate) fn erf_diff(x: f64, y: f64) -> f64 {
    if x >= 0.0 {
        erfc(x) - erfc(y)
    } else if y <= 0.0 {
        erfc(-y) - erfc(-x)
    } else {
        erf(y) - erf(x)
    }
}

/// The initial cuts of `[b₀, b₁]` (`[−α, α]` for a sector): its ends,
/// uniform cuts no wider than [`MAX_PIECE`], and for each peak `(c, w)` (and
/// its 2π images) the bearings `c` and `c ± w·2ʲ`, sorted.
fn breakpoints(b0: f64, b1: f64, peaks: &[(f64, f64)]) -> Vec<f64> {
    let mut cuts = Vec::with_capacity(256);
    // For b₀ = −α, b₁ = α: `b₁ − b₀ = 2α` exactly, so the cuts are those of `−α + 2α·i/n`.
    let width = b1 - b0;
    let n_uniform = ((width / MAX_PIECE).ceil() as usize).max(1);
    for i in 0..=n_uniform {
        cuts.push(b0 + width * i as f64 / n_uniform as f64);
    }
    let inside = |b: f64| b > b0 && b < b1;
    for &(centre, width) in peaks {
        let centre = naps_geometry::wrap_angle(centre);
        let width = if width.is_finite() && width > 0.0 { width } else { 1.0 };
        for image in [centre - 2.0 * PI, centre, centre + 2.0 * PI] {
            // Skip images whose whole geometric ladder stays outside [−α, α].
            if image + 2.0 * PI < b0 || image - 2.0 * PI > b1 {
                continue;
            }
            if inside(image) {
                cuts.push(image);
            }
            let mut h = width;
            while h < 4.0 * PI {
                for b in [image - h, image + h] {
                    if inside(b) {
                        cuts.push(b);
                    }
                }
                h *= 2.0;
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts
}

/// One bearing piece with its Gauss–Kronrod value and error estimate, ordered by error.
#[derive(Debug, Clone, Copy)]
struct Segment {
    a: f64,
    b: f64,
    value: f64,
    error: f64,
}

impl Segment {
    fn new(a: f64, b: f64, f: &impl Fn(f64) -> f64) -> Self {
        let (value, error) = gauss_kronrod_15(f, a, b);
        let error = if error.is_nan() { f64::INFINITY } else { error };
        Self { a, b, value: if value.is_nan() { 0.0 } else { value }, error }
    }
}

impl PartialEq for Segment {
    fn eq(&self, other: &Self) -> bool {
        self.error.total_cmp(&other.error) == Ordering::Equal
    }
}
impl Eq for Segment {}
impl PartialOrd for Segment {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Segment {
    fn cmp(&self, other: &Self) -> Ordering {
        self.error.total_cmp(&other.error)
    }
}

/// Kronrod nodes on [0, 1] (descending; the last is the centre).
#[allow(clippy::excessive_precision)] // QUADPACK's digits, verbatim, for auditability
const XGK: [f64; 8] = [
    0.991_455_371_120_812_639_206_854_697_526_329,
    0.949_107_912_342_758_524_526_189_684_047_851,
    0.864_864_423_359_769_072_789_712_788_640_926,
    0.741_531_185_599_394_439_863_864_773_280_788,
    0.586_087_235_467_691_130_294_144_845_693_013,
    0.405_845_151_377_397_166_906_606_412_076_961,
    0.207_784_955_007_898_467_600_689_403_773_245,
    0.0,
];
/// Kronrod weights matching [`XGK`].
#[allow(clippy::excessive_precision)] // QUADPACK's digits, verbatim, for auditability
const WGK: [f64; 8] = [
    0.022_935_322_010_529_224_963_732_008_058_970,
    0.063_092_092_629_978_553_290_700_663_189_204,
    0.104_790_010_322_250_183_839_876_322_541_518,
    0.140_653_259_715_525_918_745_189_590_510_238,
    0.169_004_726_639_267_902_826_583_426_598_550,
    0.190_350_578_064_785_409_913_256_402_421_014,
    0.204_432_940_075_298_892_414_161_999_234_649,
    0.209_482_141_084_727_828_012_999_174_891_714,
];
/// Gauss weights of the 7-point rule at `XGK[1], XGK[3], XGK[5], XGK[7]`.
#[allow(clippy::excessive_precision)] // QUADPACK's digits, verbatim, for auditability
const WG: [f64; 4] = [
    0.129_484_966_168_869_693_270_611_432_679_082,
    0.279_705_391_489_276_667_901_467_771_423_780,
    0.381_830_050_505_118_944_950_369_775_488_975,
    0.417_959_183_673_469_387_755_102_040_816_327,
];

/// `∫_a^b f` by the 15-point Kronrod rule, with `|K₁₅ − G₇|` as error estimate.
fn gauss_kronrod_15(f: impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let centre = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let fc = f(centre);
    let mut kronrod = WGK[7] * fc;
    let mut gauss = WG[3] * fc;
    for j in 0..7 {
        let dx = half * XGK[j];
        let sum = f(centre - dx) + f(centre + dx);
        kronrod += WGK[j] * sum;
        if j % 2 == 1 {
            gauss += WG[j / 2] * sum;
        }
    }
    (kronrod * half, ((kronrod - gauss) * half).abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// GK15 integrates polynomials of degree ≤ 22 exactly and G7 those of
    /// degree ≤ 13: this pins every node and weight constant (a wrong digit
    /// in any of them shows up as an error far above 1e-14 for some degree).
    #[test]
    fn gauss_kronrod_constants_are_exact_on_polynomials() {
        for k in 0..=22_i32 {
            let exact = if k % 2 == 0 { 2.0 / f64::from(k + 1) } else { 0.0 };
            let (kr, err) = gauss_kronrod_15(|x| x.powi(k), -1.0, 1.0);
            assert!((kr - exact).abs() < 1e-14, "Kronrod degree {k}: {kr} vs {exact}");
            if k <= 13 {
                // err = |K − G| and K is exact, so err is the Gauss error.
                assert!(err < 1e-14, "Gauss degree {k}: |K−G| = {err}");
            }
        }
        // Degree 14 is the first that the 7-point Gauss rule gets wrong.
        let (_, err) = gauss_kronrod_15(|x| x.powi(14), -1.0, 1.0);
        assert!(err > 1e-6);
    }

    /// The closed-form radial integral against a fine composite Simpson rule
    /// along the ray, for several bearings and an anisotropic Gaussian.
    /// Simpson with 20 000 panels on [0, R] has error ≲ R·h⁴·max|f⁗|/180,
    /// below 1e-12 here (h = 1e-3, f smooth on the scale σ ≥ 0.5 m).
    #[test]
    fn radial_closed_form_matches_numerical_ray_integral() {
        let (sxx, sxy, syy) = (1.3, 0.4, 0.6);
        let (mx, my) = (6.0, -1.5);
        let det = sxx * syy - sxy * sxy;
        let range = 20.0;
        let f = RadialIntegral::from_cov(sxx, sxy, syy, mx, my, range);
        let (ixx, ixy, iyy) = (syy / det, -sxy / det, sxx / det);
        let density = |x: f64, y: f64| {
            let (dx, dy) = (x - mx, y - my);
            (-0.5 * (ixx * dx * dx + 2.0 * ixy * dx * dy + iyy * dy * dy)).exp() / (2.0 * PI * det.sqrt())
        };
        for b in [-0.9, -0.3, -0.2, 0.0, 0.4, 2.5, 3.1] {
            let (s, c) = f64::sin_cos(b);
            let n = 20_000;
            let h = range / n as f64;
            let g = |r: f64| density(r * c, r * s) * r;
            let mut sum = g(0.0) + g(range);
            for i in 1..n {
                sum += if i % 2 == 1 { 4.0 } else { 2.0 } * g(i as f64 * h);
            }
            let simpson = sum * h / 3.0;
            let closed = f.eval(b);
            assert!((closed - simpson).abs() < 1e-12, "b = {b}: closed {closed} vs Simpson {simpson}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 48,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0xB0A7),
            failure_persistence: None,
            ..proptest::test_runner::Config::default()
        })]

        /// The adaptive bearing integration against a dense composite rule
        /// that knows nothing of the breakpoint heuristics: GK15 on uniform
        /// pieces of width h = 10⁻⁴ rad. Every angular feature of I(b) here
        /// is wider than √λ₂/max(|μ|, R) ≥ 0.05/100 = 5·10⁻⁴ rad = 5h, so the
        /// dense rule (15 nodes per h) is accurate to far below 1e-12; the
        /// adaptive result must match it to its tolerance 1e-10.
        #[test]
        fn adaptive_bearing_integral_matches_dense_composite_rule(
            range in 1.0..50.0f64, alpha in 0.05..3.0f64, rho in 0.0..2.0f64, bearing in -PI..PI,
            l1 in -1.3..1.301f64, l2 in -1.3..1.301f64, theta in 0.0..PI,
        ) {
            let (s1, s2) = (10f64.powf(l1), 10f64.powf(l2));
            let (st, ct) = theta.sin_cos();
            let sxx = ct * ct * s1 * s1 + st * st * s2 * s2;
            let syy = st * st * s1 * s1 + ct * ct * s2 * s2;
            let sxy = ct * st * (s1 * s1 - s2 * s2);
            let (mx, my) = (rho * range * bearing.cos(), rho * range * bearing.sin());
            let g = Gaussian2::new_unchecked(naps_geometry::Vec2::new(mx, my), naps_geometry::Mat2::new(sxx, sxy, sxy, syy));
            let sector = Sector::new(range, alpha).unwrap();
            let adaptive = Exact::new(1e-10).unwrap().estimate(&g, &sector).unwrap();
            let f = RadialIntegral::from_cov(sxx, sxy, syy, mx, my, range);
            let n = (2.0 * alpha / 1e-4).ceil() as usize;
            let h = 2.0 * alpha / n as f64;
            let dense: f64 = (0..n).map(|i| gauss_kronrod_15(|b| f.eval(b), -alpha + i as f64 * h, -alpha + (i + 1) as f64 * h).0).sum();
            proptest::prop_assert!((adaptive.value - dense).abs() <= 1e-10 + 1e-12,
                "adaptive {} vs dense {dense} ({} pieces)", adaptive.value, adaptive.intervals);
        }
    }
}
