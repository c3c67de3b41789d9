//! # naps-negative-info — the negative-information contribution `C_neg`
//!
//! ## What negative information is
//!
//! A hypothesis `h` of the NAPS tree is a data-association history with its
//! own EKF-SLAM map. When `h` places a feature inside the sonar footprint and
//! the scan does not report it, that *absence* is evidence against `h`: the
//! more surely `h` predicts the feature in view, and the more visible the
//! feature is, the less likely the miss [thesis §3.3]. Under the thesis'
//! assumptions (static features, independent detections, one visibility
//! coefficient per feature) the log-probability of all misses of one scan is
//!
//! ```text
//! C_neg,t(h) = Σ_{f unmatched} ln(1 − v̂_f · P_f),      P_f = ∫_{s_t} p_h(f) dA          (3.11)–(3.14)
//! ```
//!
//! where `p_h(f)` is the feature's Gaussian *relative to the sensor* (sensor
//! at the origin looking along +x; robot uncertainty included) and `s_t` the
//! footprint, a [`Sector`] of range `R` and half-angle
//! `α`. This crate computes the pieces of that sum for one feature at a time;
//! the hypothesis crate loops over features and hypotheses.
//!
//! ## Three ways to get `P_f`
//!
//! * [`exact::Exact`] — the reference: the radial integral in closed form
//!   (erf), the bearing integral by adaptive Gauss–Kronrod to an absolute
//!   tolerance. Slow (~30 µs on the baseline case), accurate to the
//!   tolerance; every heuristic is tested against it.
//! * [`monte_carlo::MonteCarlo`] — the thesis' first heuristic [3.3.2]: zero
//!   when the 95 % ellipse misses the footprint, otherwise the fraction of a
//!   fixed, precomputed standard-normal point set (mapped through the Cholesky
//!   factor) that lands in the sector. Sub-microsecond; the visibility comes
//!   from the IIR filter [`visibility::VisibilityFilter`] (3.15).
//! * [`grid`] — the thesis' second heuristic [3.3.3]: a per-hypothesis grid
//!   of scan counts [`grid::ScanGrid`], a Gaussian-weighted scan count `ŝ_f`
//!   per feature, and the binomial probability that a feature scanned `ŝ_f`
//!   times was confirmed fewer than `n_d` times. It does not produce a
//!   per-scan `P_f`; it scores the whole history, and the per-step NI is the
//!   change of its sum.
//!
//! ## A detection probability instead of a visibility
//!
//! The thesis' sonar sees a feature in its sector with one probability `v̂`.
//! A camera's detection probability depends on where the feature is: the
//! MRCLAM camera sees a range interval `[0.94, 8.6]` m and an asymmetric
//! bearing interval, and its `P_D` falls from 0.45 at 1.5 m to 0.07 at 7.5 m
//! (`fixtures/mrclam/dataset6-profile.toml`). [`detection::DetectionTable`]
//! holds such a calibrated `P_D(r, b)` — piecewise constant over range ×
//! bearing cells, with per-robot blind bearings cut out exactly
//! ([`detection::DetectionTable::with_mask`]) — and the miss term becomes
//! `ln(1 − v̂·E_h[P_D])`, the expectation over the feature's relative
//! Gaussian. [`expected::ExpectedDetection`] computes it the three ways the
//! sector mass is computed (exact cell masses, the Monte Carlo point set, a
//! whitened midpoint grid), and [`expected::DetectionFootprint`] hands it to
//! the tree as a [`FootprintProbability`], so the tree's `ln_miss` needs no
//! change. A one-cell table of the sector with value `v`
//! ([`detection::DetectionTable::constant`]) gives exactly the thesis'
//! `v·P_f`. Bursty misses — a camera that missed a feature in the last frame
//! is likely to miss it again — are the two-state visibility
//! [`visibility::TwoStateVisibility`] on top of it.
//!
//! ## Why one interface
//!
//! Exact and Monte Carlo answer the same question — the Gaussian mass of a
//! sector — so they share [`FootprintProbability`]: the hypothesis crate is
//! written once against the trait, the experiment chooses the method, and the
//! tests swap the reference for the heuristic behind the same call. The
//! result is always a probability in `[0, 1]` (clamped; never NaN).
//!
//! ## Error policy
//!
//! Constructors validate their configuration and return an [`NiError`] that
//! carries the offending values. The per-feature hot calls
//! ([`FootprintProbability::probability`], [`ln_miss`], the grid functions)
//! return plain numbers so they can sit in inner loops: an input that is not
//! finite gives the neutral answer (`P = 0`, i.e. no negative information),
//! probabilities are clamped to `[0, 1]`, and logarithms are floored so that
//! a score never becomes `−∞`. [`exact::Exact::estimate`] is the checked
//! variant that reports an invalid Gaussian as an error. Nothing panics.
//!
//! ## The math, equation by equation
//!
//! | docs/MODEL.md / thesis | equation | function |
//! |---|---|---|
//! | (3.11)–(3.12) independence of misses | `p(z_neg∣h) = Π_f (1 − p(z_pos,f∣h))`; `C_neg = Σ_f ln(·)` | summed by the hypothesis crate over [`ln_miss`] |
//! | (3.13)–(3.14) one feature's miss | `ln(1 − v̂_f·P_f)`, floored | [`ln_miss`] |
//! | (3.14) footprint mass | `P_f = ∫_{s_t} p_h(f) dA = ∫_{−α}^{α}∫_0^R N(r·u(b); μ, Σ) r dr db` | [`exact::Exact`] via [`FootprintProbability`] |
//! | §3.3.2 gate | `P_f = 0` if `{(x−μ)ᵀΣ⁻¹(x−μ) ≤ χ²₂(0.95)}` misses `s_t` | [`monte_carlo::MonteCarlo::passes_gate`], [`Sector::ellipse_meets`] |
//! | §3.3.2 Monte Carlo | `P_f ≈ (1/n)·#{i : μ + L z_i ∈ s_t}`, `LLᵀ = Σ` | [`monte_carlo::MonteCarlo`] via [`FootprintProbability`] |
//! | (3.15) visibility IIR filter | `v̂ ← a·y + (1 − a)·v̂`, `v̂₀ = v_ap` | [`visibility::VisibilityFilter::update`] |
//! | §3.3.3 scan counts | `s_c += 1` for cells whose centre is in `s_t` | [`grid::ScanGrid::record_scan`] |
//! | (3.17) weighted scan count | `ŝ_f = Σ_{c∈ellipse} w_cf·s_c` | [`grid::ScanGrid::weighted_scan_count`] |
//! | (3.17) with the current scan, grid untouched | `Σ_{c∈ellipse} w_cf·(s_c + 1[c ∈ s_t])` | [`grid::ScanGrid::weighted_scan_count_with_scan`] |
//! | (3.16) not confirmed | `Σ_{k<n_d} C(ŝ,k) v^k (1−v)^{ŝ−k} = I_{1−v}(ŝ−n_d+1, n_d)` | [`grid::not_confirmed_probability`] |
//! | (3.18) grid visibility | `v̂_f = (d_f + n₀·v_ap)/(ŝ_f + n₀)` (`n₀ = 0`: the literal `d_f/ŝ_f`) | [`grid::grid_visibility`] |
//! | grid NI of a feature | `ln P(not confirmed)` if `d_f < n_d`, else 0 | [`grid::grid_feature_term`] |
//! | camera NI of a feature | `ln(1 − v̂_f·E_h[P_D])`, `E_h[P_D] = ∫ P_D(r(x), b(x))·N(x; μ, Σ) dA` | [`expected::DetectionFootprint`] + [`ln_miss`] |
//! | detection table | `P_D(r, b) = P_cell` on `[r_i, r_{i+1}) × [b_j, b_{j+1})`, 0 outside | [`detection::DetectionTable::p_detect`] |
//! | the thesis as a special case | `P_D = v·1_{s_t}` ⇒ `E_h[P_D] = v·P_f` | [`detection::DetectionTable::constant`] |
//! | annular cell mass | `∫_{b₀}^{b₁}∫_{r₀}^{r₁} N(r·u(b); μ, Σ) r dr db` (the sector: `r₀ = 0`, `b = ∓α`) | [`exact::Exact::annular_estimate`] |
//! | exact `E[P_D]` | `Σ_cells P_cell·mass(cell)`, each cell to `tol/N` | [`expected::ExpectedDetection::Exact`] |
//! | Monte Carlo `E[P_D]` | `(1/n)·Σ_i P_D(μ + L z_i)`, 0 if the gate misses the support | [`expected::ExpectedDetection::MonteCarlo`] |
//! | grid `E[P_D]` | `Σ_ij w_i w_j P_D(μ + L z_ij)`, `w_i = Φ(x_i + h/2) − Φ(x_i − h/2)` on `[−k, k]` | [`expected::WhitenedGrid`] |
//! | bursty (two-state) visibility | `v̂ = 1` after a detection, `P(d∣m₋)/P(d∣d₋)` after a miss, `P(d)/P(d∣d₋)` at the start | [`visibility::TwoStateVisibility`] |
#![cfg_attr(docsrs, feature(doc_cfg))]

pub mod detection;
pub mod exact;
pub mod expected;
pub mod grid;
pub mod monte_carlo;
pub mod swept;
pub mod visibility;

pub use detection::DetectionTable;
pub use exact::{AnnularSector, Exact, ExactEstimate};
pub use expected::{DetectionFootprint, ExpectedDetection, WhitenedGrid};
pub use grid::{ScanGrid, grid_feature_term, grid_visibility, ln_not_confirmed_probability, not_confirmed_probability};
pub use monte_carlo::MonteCarlo;
pub use visibility::{TwoStateVisibility, VisibilityFilter, VisibilityModel, ln_miss};

/// The README's example, compiled and run as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

use naps_geometry::{Footprint, Gaussian2, GeometryError, Sector};

/// What can go wrong in this crate; every variant carries the values that caused it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NiError {
    /// A scalar configuration value outside its allowed range.
    #[error("{what} = {value}: {rule}")]
    OutOfRange {
        /// Which value.
        what: &'static str,
        /// The value given.
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// A count (of points, of cells) outside its allowed range.
    #[error("{what} = {value}: must be within [{min}, {max}]")]
    CountOutOfRange {
        /// Which count.
        what: &'static str,
        /// The count given.
        value: usize,
        /// Smallest allowed.
        min: usize,
        /// Largest allowed.
        max: usize,
    },
    /// A scan grid whose bounds or cell size are not usable.
    #[error("scan grid over [{min_x}, {max_x}] × [{min_y}, {max_y}] m with cell {cell} m: {rule}")]
    InvalidGrid {
        /// Lower-left corner, x.
        min_x: f64,
        /// Lower-left corner, y.
        min_y: f64,
        /// Upper-right corner, x.
        max_x: f64,
        /// Upper-right corner, y.
        max_y: f64,
        /// Cell size, metres.
        cell: f64,
        /// What is wrong.
        rule: &'static str,
    },
    /// A scan grid with more cells than allowed.
    #[error("scan grid of {nx} × {ny} cells exceeds the limit of {max} cells")]
    GridTooLarge {
        /// Cells along x (as a real number: it may not fit an integer).
        nx: f64,
        /// Cells along y.
        ny: f64,
        /// The limit, [`grid::MAX_CELLS`].
        max: usize,
    },
    /// A Gaussian that is not a valid density (non-finite, or a covariance
    /// that is clearly not positive semi-definite).
    #[error("invalid Gaussian ({rule}): mean {mean:?}, covariance (row-major) {cov:?}")]
    InvalidGaussian {
        /// What is wrong.
        rule: &'static str,
        /// Its mean.
        mean: [f64; 2],
        /// Its covariance, row-major.
        cov: [f64; 4],
    },
    /// One entry of a list (an edge of a detection table, a bound of a mask
    /// interval) that breaks a rule.
    #[error("{what}[{index}] = {value}: {rule}")]
    InvalidEntry {
        /// Which list.
        what: &'static str,
        /// The entry's index in it.
        index: usize,
        /// The value given.
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// A list of the wrong length.
    #[error("{what} has {len} entries, expected {expected}: {rule}")]
    SizeMismatch {
        /// Which list.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The length required (the least one, for a minimum).
        expected: usize,
        /// The rule.
        rule: &'static str,
    },
    /// A detection probability outside `[0, 1]`.
    #[error(
        "detection table value at range bin {range_bin}, bearing bin {bearing_bin} = {value}: must be within [0, 1]"
    )]
    InvalidDetectionValue {
        /// The cell's row (range bin).
        range_bin: usize,
        /// The cell's column (bearing bin).
        bearing_bin: usize,
        /// The value given.
        value: f64,
    },
    /// A geometric helper failed (e.g. a χ² quantile of an invalid probability).
    #[error(transparent)]
    Geometry(#[from] GeometryError),
}

/// One interface for the per-scan ways to compute `P_f`, the Gaussian mass
/// of the sensed area ([`exact::Exact`], [`monte_carlo::MonteCarlo`], or a
/// method of your own: the hypothesis tree calls only this trait).
pub trait FootprintProbability {
    /// `P_f = ∫_{sector} N(x; g.mean, g.cov) dA` for a feature Gaussian `g`
    /// given in the *sensor frame* (sensor at the origin looking along +x).
    ///
    /// The result is clamped to `[0, 1]` and never NaN; a Gaussian with
    /// non-finite entries gives 0 (no negative information).
    fn probability(&self, g: &Gaussian2, sector: &Sector) -> f64;

    /// `P_f` over a swept footprint — the union of the sweeps' sectors —
    /// for `g` in the robot's end-of-step frame. This is what the tree calls.
    ///
    /// The default is [`FootprintProbability::probability`] for a single
    /// sector and the reference quadrature [`swept::union_estimate`] (at
    /// tolerance 10⁻⁶) for several sweeps; a method with a cheaper union
    /// overrides it. Same contract: in `[0, 1]`, never NaN.
    fn swept_probability(&self, g: &Gaussian2, footprint: &Footprint) -> f64 {
        match footprint.as_single() {
            Some(sector) => self.probability(g, sector),
            None => swept::union_estimate(&exact::Exact { tolerance: 1e-6 }, g, footprint).map_or(0.0, |e| e.value),
        }
    }

    /// The χ² level `k` beyond which this method treats a feature as unseen:
    /// if its `k`-ellipse misses the footprint, `swept_probability` is 0. A
    /// caller may then skip the feature without asking (the tree's
    /// prefilter does). `None` (the default): no such promise.
    fn negligible_beyond(&self) -> Option<f64> {
        None
    }

    /// A short name for reports.
    fn name(&self) -> &str {
        "custom"
    }
}

impl<T: FootprintProbability + ?Sized> FootprintProbability for &T {
    #[inline]
    fn probability(&self, g: &Gaussian2, sector: &Sector) -> f64 {
        (**self).probability(g, sector)
    }
    #[inline]
    fn swept_probability(&self, g: &Gaussian2, footprint: &Footprint) -> f64 {
        (**self).swept_probability(g, footprint)
    }
    fn negligible_beyond(&self) -> Option<f64> {
        (**self).negligible_beyond()
    }
    fn name(&self) -> &str {
        (**self).name()
    }
}

impl<T: FootprintProbability + ?Sized> FootprintProbability for Box<T> {
    #[inline]
    fn probability(&self, g: &Gaussian2, sector: &Sector) -> f64 {
        (**self).probability(g, sector)
    }
    #[inline]
    fn swept_probability(&self, g: &Gaussian2, footprint: &Footprint) -> f64 {
        (**self).swept_probability(g, footprint)
    }
    fn negligible_beyond(&self) -> Option<f64> {
        (**self).negligible_beyond()
    }
    fn name(&self) -> &str {
        (**self).name()
    }
}
