//! The expected detection probability `E_h[P_D]` of a feature under a
//! [`DetectionTable`], and the adapter that hands it to the hypothesis tree
//! as a [`FootprintProbability`].
//!
//! The thesis' miss term is `ln(1 − v̂_f·P_f)` with `P_f` the Gaussian mass of
//! the sonar sector. A camera with a calibrated `P_D(r, b)` generalises it to
//!
//! ```text
//! NI_f = ln(1 − v̂_f·E_h[P_D]),      E_h[P_D] = ∫ P_D(r(x), b(x)) · N(x; μ, Σ) dA
//! ```
//!
//! over the feature's relative Gaussian (sensor at the origin looking along
//! +x). With `P_D = v` on the sector and 0 elsewhere ([`DetectionTable::constant`])
//! it is `v·P_f`, and with `v̂ = 1` the thesis' term with `v̂ = v`.
//!
//! ```
//! use naps_geometry::{Gaussian2, Mat2, Vec2};
//! use naps_negative_info::{DetectionFootprint, DetectionTable, ExpectedDetection, FootprintProbability, MonteCarlo, ln_miss};
//!
//! // P_D over 2 range × 2 bearing bins (rows: ranges), robot 1's blind bearings cut out.
//! let table = DetectionTable::new(vec![0.9, 4.0, 8.6], vec![-0.59, 0.0, 0.57], vec![0.45, 0.40, 0.20, 0.15])?
//!     .with_mask(&[(-0.591, -0.3)])?;
//! let sector = table.bounding_sector().expect("a table with a nonzero cell"); // the tree's sector
//! let method = ExpectedDetection::MonteCarlo(MonteCarlo::new(128, 20110509, 0.95)?);
//! let camera = DetectionFootprint::new(table, method); // what the tree's NI method holds
//! let feature = Gaussian2::new(Vec2::new(3.0, 0.2), Mat2::identity() * 0.04)?; // sensor frame
//! let p = camera.probability(&feature, &sector);
//! assert!(p > 0.3 && p <= 0.45);
//! assert!(ln_miss(1.0, p, 1e-9) < -0.3); // not seen: evidence against
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Three ways ([`ExpectedDetection`])
//!
//! * **exact** — `Σ_cells P_D(cell)·mass(cell)`, each cell an annular sector
//!   whose mass is [`Exact::annular_estimate`] (the closed-form radial
//!   integral and adaptive Gauss–Kronrod in bearing of [`crate::exact`]; a
//!   sector is the cell `[0, R] × [−α, α]` and gives the same bits). Cells with
//!   `P_D = 0` are skipped. With `N` nonzero cells each is integrated to
//!   `max(tol/N, 10⁻¹³)`, so the sum meets `tol` (`P_D ≤ 1`); a cell at
//!   Euclidean distance `d` from the mean holds at most
//!   `P(|x − μ| ≥ d) ≤ e^{−d²/2λ_max}` of the mass (χ²₂ tail) and is skipped
//!   when that bound is below its tolerance.
//! * **Monte Carlo** — `(1/n)·Σ_i P_D(μ + L z_i)` over the fixed
//!   standard-normal point set of [`MonteCarlo`] (`LLᵀ = Σ`), and 0 when its
//!   χ² gate ellipse misses the table's support. The gate is
//!   [`MonteCarlo::passes_gate`] against the sector `[0, r_max] × [b_min, b_max]`
//!   of the support (rotated to be symmetric), plus a rejection when the
//!   ellipse's bounding disc lies inside the support's inner radius — a
//!   bounding region of the support, so the gate only ever errs towards
//!   counting. Its standard error is `√(Var_h[P_D]/n)`,
//!   `Var_h[P_D] = E_h[P_D²] − E_h[P_D]² ≤ max P_D²/4`.
//! * **grid** ([`WhitenedGrid`]) — a deterministic product midpoint rule in
//!   whitened coordinates: `n × n` cells of width `h = 2k/n` over `[−k, k]²`,
//!   node `z_ij` at each cell's centre, weight the cell's exact standard-normal
//!   mass `w_i·w_j`, `w_i = Φ(x_i + h/2) − Φ(x_i − h/2)`; then
//!   `E ≈ Σ_ij w_i w_j P_D(μ + L z_ij)`. Not Gauss–Hermite: `P_D` is a step
//!   function, so a high-order rule buys nothing at its discontinuities, and
//!   the midpoint cells keep every weight positive and local. The mass beyond
//!   `±k` (`1 − (Σ w_i)²`, 1.1·10⁻⁶ at `k = 5`) is dropped; the error at the
//!   table's edges is `O(h)` (tests/it/detection.rs measures it against exact).
//!
//! Every result lies in `[0, max P_D]` and is never NaN; a Gaussian with
//! non-finite entries gives 0 (the crate's error policy).
//!
//! The point loops look `P_D` up without a square root or `atan2`: the range
//! bin by `x² + y²` against the squared edges, the bearing bin by the signs of
//! the cross products `u(b_j) × p` (tables whose bearings span at most π),
//! each a branch-free count over the edges.
//!
//! ## Cost
//!
//! `cargo bench -p naps-negative-info --bench detection` (criterion-free;
//! median of 31 batches, thread CPU time, release, on a shared 2-core AMD
//! EPYC machine): a table of the MRCLAM profile's shape (18 × 16 cells),
//! a feature in view at 3 m with σ ≈ 0.2–0.3 m — exact (tol 10⁻⁶) ≈ 0.57 ms
//! (some 50–80 cells near the feature are integrated, each to `tol/N`),
//! Monte Carlo 128 points ≈ 2.7 µs and 1024 ≈ 21 µs (≈ 20 ns a point, against
//! ≈ 1 ns for the sector's vectorised count), grid 16 × 16 ≈ 5.3 µs and
//! 32 × 32 ≈ 21 µs; a feature behind the camera 0.1–0.5 µs (the gates).
//!
//! ## The adapter ([`DetectionFootprint`])
//!
//! The tree calls [`FootprintProbability::swept_probability`] and computes
//! `ln(1 − v̂·p)` itself, so a type returning `E[P_D]` there changes the NI term
//! without a change to the tree. Two rules make it a footprint probability:
//!
//! * **Clipped to the sector it is given.** The adapter returns
//!   `E_h[P_D · 1_{s_t}]`: cells (or points) outside the tree's sector count
//!   0. Then a feature whose `k`-ellipse misses the footprint gets exactly 0
//!   ([`FootprintProbability::negligible_beyond`] is `Some(k)` for all three
//!   methods: [`crate::exact::FAR_LEVEL`], the Monte Carlo gate, and `2k²` for
//!   the grid, whose nodes all lie in the `2k²` ellipse), so the tree's
//!   prefilter stays exact for any table. Configure the tree's sector as
//!   [`DetectionTable::bounding_sector`] and nothing is clipped.
//! * **One frame per measurement.** For a footprint of several sweeps the
//!   camera took one frame, at the end of the step: the expectation is taken
//!   at the *last* sweep's apex only (the mean shifted by that apex), not over
//!   the union of the sweeps.

use crate::detection::DetectionTable;
use crate::exact::{AnnularSector, Exact, ExactEstimate, FAR_LEVEL, MIN_TOLERANCE, checked_entries, erf_diff};
use crate::monte_carlo::MonteCarlo;
use crate::{FootprintProbability, NiError};
use naps_geometry::{Footprint, Gaussian2, Mat2, Sector, Vec2};
use std::f64::consts::{PI, SQRT_2};

/// The most nodes per axis of a [`WhitenedGrid`] (1024² ≈ 10⁶ evaluations a call).
pub const MAX_GRID_NODES: usize = 1024;
/// The largest half-width `k` (in standard deviations) of a [`WhitenedGrid`].
pub const MAX_GRID_HALF_WIDTH: f64 = 10.0;

/// How `E_h[P_D]` is computed (module docs).
#[derive(Debug, Clone, PartialEq)]
pub enum ExpectedDetection {
    /// Cell masses by the reference quadrature, to the tolerance of the [`Exact`].
    Exact(Exact),
    /// The mean of `P_D` over the fixed point set of the [`MonteCarlo`], behind its gate.
    MonteCarlo(MonteCarlo),
    /// The whitened midpoint grid.
    Grid(WhitenedGrid),
}

/// The region in which `P_D` counts: the whole plane, or the sector the
/// tree passes (`[0, R] × [−α, α]`).
#[derive(Debug, Clone, Copy)]
enum Window {
    Plane,
    Sector(Sector),
}

impl Window {
    /// `(r_max, b_min, b_max)`.
    fn bounds(&self) -> (f64, f64, f64) {
        match self {
            Window::Plane => (f64::INFINITY, -PI, PI),
            Window::Sector(s) => (s.range(), -s.half_angle(), s.half_angle()),
        }
    }

    /// `P_D · 1_window` at the sensor-frame point `(x, y)`.
    #[inline]
    fn p_detect(&self, table: &DetectionTable, x: f64, y: f64) -> f64 {
        match self {
            Window::Plane => table.p_detect_xy(x, y),
            Window::Sector(s) if s.contains_local(&Vec2::new(x, y)) => table.p_detect_xy(x, y),
            Window::Sector(_) => 0.0,
        }
    }

    /// The support of the table within the window, as `(r₀, r₁, b₀, b₁)`;
    /// `None` when empty.
    fn clip_support(&self, table: &DetectionTable) -> Option<(f64, f64, f64, f64)> {
        let (r0, r1, b0, b1) = table.support()?;
        let (r_max, b_min, b_max) = self.bounds();
        let (r1, b0, b1) = (r1.min(r_max), b0.max(b_min), b1.min(b_max));
        (r0 < r1 && b0 < b1).then_some((r0, r1, b0, b1))
    }
}

impl ExpectedDetection {
    /// `E_h[P_D]` for `g` in the sensor frame, in `[0, max P_D]` (0 for a
    /// Gaussian with non-finite entries or that is not a valid density).
    pub fn expected(&self, table: &DetectionTable, g: &Gaussian2) -> f64 {
        self.evaluate(table, g, &Window::Plane)
    }

    /// `E_h[P_D · 1_sector]`: [`ExpectedDetection::expected`] with `P_D`
    /// counted only inside `sector`, and 0 when the method's χ² ellipse
    /// ([`ExpectedDetection::negligible_beyond`]) misses the sector. What the
    /// adapter [`DetectionFootprint`] returns.
    pub fn expected_in(&self, table: &DetectionTable, g: &Gaussian2, sector: &Sector) -> f64 {
        if !g.is_finite() {
            return 0.0;
        }
        // Monte Carlo's own gate is against the support clipped to the
        // sector, a subset of it: an ellipse that misses the sector fails it.
        let gated = match self {
            ExpectedDetection::MonteCarlo(_) => true,
            _ => sector.ellipse_meets(g, self.negligible_beyond()),
        };
        if !gated {
            return 0.0;
        }
        self.evaluate(table, g, &Window::Sector(*sector))
    }

    /// The χ² level beyond which [`ExpectedDetection::expected_in`] is 0:
    /// [`FAR_LEVEL`] for exact, the gate for Monte Carlo, `2k²` for the grid.
    pub fn negligible_beyond(&self) -> f64 {
        match self {
            ExpectedDetection::Exact(_) => FAR_LEVEL,
            ExpectedDetection::MonteCarlo(mc) => mc.gate(),
            ExpectedDetection::Grid(grid) => grid.level(),
        }
    }

    /// The checked exact variant: `Σ_cells P_D·mass` with the summed error
    /// estimate (`Σ P_D·error`, plus the bounds of the skipped cells), the
    /// number of bearing pieces, and whether every cell converged.
    ///
    /// # Errors
    /// [`NiError::InvalidGaussian`] as [`Exact::estimate`].
    pub fn exact_estimate(exact: &Exact, table: &DetectionTable, g: &Gaussian2) -> Result<ExactEstimate, NiError> {
        exact_cells(exact, table, g, &Window::Plane)
    }

    fn evaluate(&self, table: &DetectionTable, g: &Gaussian2, window: &Window) -> f64 {
        if !g.is_finite() {
            return 0.0;
        }
        let value = match self {
            ExpectedDetection::Exact(exact) => exact_cells(exact, table, g, window).map_or(0.0, |e| e.value),
            ExpectedDetection::MonteCarlo(mc) => monte_carlo(mc, table, g, window),
            ExpectedDetection::Grid(grid) => grid.sum(g, |x, y| window.p_detect(table, x, y)),
        };
        if value.is_nan() { 0.0 } else { value.clamp(0.0, table.max_value()) }
    }
}

/// The exact method over the nonzero cells of `table` clipped to `window`.
fn exact_cells(
    exact: &Exact,
    table: &DetectionTable,
    g: &Gaussian2,
    window: &Window,
) -> Result<ExactEstimate, NiError> {
    let (_, _, _, l_max) = checked_entries(g)?;
    let (r_max, b_min, b_max) = window.bounds();
    let cells: Vec<(AnnularSector, f64)> = table
        .nonzero_cells()
        .filter_map(|(i, j, v)| {
            let cell = table.cell(i, j)?;
            let ((r0, r1), (b0, b1)) = (cell.ranges(), cell.bearings());
            let (r1, b0, b1) = (r1.min(r_max), b0.max(b_min), b1.min(b_max));
            Some((AnnularSector::new(r0, r1, b0, b1).ok()?, v))
        })
        .collect();
    let tol = (exact.effective_tolerance() / cells.len().max(1) as f64).max(MIN_TOLERANCE);
    let per_cell = Exact { tolerance: tol };
    let lambda_max = l_max.max(0.0);
    let mut out = ExactEstimate { value: 0.0, error: 0.0, intervals: 0, converged: true };
    for (cell, v) in &cells {
        let d = distance_to_cell(&g.mean, cell);
        let bound = if lambda_max > 0.0 {
            (-0.5 * d * d / lambda_max).exp()
        } else if d > 0.0 {
            0.0
        } else {
            1.0
        };
        if bound <= tol {
            out.error += v * bound;
            continue;
        }
        let e = per_cell.annular_estimate(g, cell)?;
        out.value += v * e.value;
        out.error += v * e.error;
        out.intervals += e.intervals;
        out.converged &= e.converged;
    }
    out.value = if out.value.is_nan() { 0.0 } else { out.value.clamp(0.0, table.max_value()) };
    // Per-cell tolerances clamped at MIN_TOLERANCE can add up beyond the call's.
    out.converged &= out.error <= exact.effective_tolerance();
    Ok(out)
}

/// Euclidean distance from `p` to the closed annular sector (0 inside). Off
/// the cell's bearings the nearest point lies on one of its two radial edges
/// (on an arc, the nearest bearing to `p`'s is an end of the arc).
fn distance_to_cell(p: &Vec2, cell: &AnnularSector) -> f64 {
    let ((r0, r1), (b0, b1)) = (cell.ranges(), cell.bearings());
    let (r, b) = (p[0].hypot(p[1]), p[1].atan2(p[0]));
    if b >= b0 && b <= b1 {
        return (r0 - r).max(r - r1).max(0.0);
    }
    let to_edge = |e: f64| {
        let (s, c) = e.sin_cos();
        let t = (p[0] * c + p[1] * s).clamp(r0, r1);
        (p[0] - t * c).hypot(p[1] - t * s)
    };
    to_edge(b0).min(to_edge(b1))
}

/// The Monte Carlo method: gate on the support within the window, then the
/// mean of `P_D·1_window` over the mapped points.
fn monte_carlo(mc: &MonteCarlo, table: &DetectionTable, g: &Gaussian2, window: &Window) -> f64 {
    let Some((r0, r1, b0, b1)) = window.clip_support(table) else { return 0.0 };
    let (mx, my) = (g.mean[0], g.mean[1]);
    let lambda_max = g.max_eigenvalue().max(0.0);
    let reach = (mc.gate() * lambda_max).sqrt();
    let distance = mx.hypot(my);
    // The gate ellipse lies in the disc of radius `reach` around μ.
    if distance + reach < r0 || distance - reach > r1 {
        return 0.0;
    }
    let half = 0.5 * (b1 - b0);
    if half < PI {
        // The support's wedge as a symmetric sector about its mid-bearing c.
        let c = 0.5 * (b0 + b1);
        let rotated = if c == 0.0 { *g } else { rotate(g, -c) };
        let Ok(wedge) = Sector::new(r1, half) else { return 0.0 };
        if !mc.passes_gate(&rotated, &wedge) {
            return 0.0;
        }
    }
    let l = g.cholesky_psd();
    let (l11, l21, l22) = (l[(0, 0)], l[(1, 0)], l[(1, 1)]);
    let (zx, zy) = mc.points();
    let sum: f64 =
        zx.iter().zip(zy).map(|(&x, &y)| window.p_detect(table, mx + l11 * x, my + (l21 * x + l22 * y))).sum();
    sum / zx.len().max(1) as f64
}

/// The Gaussian of `R(θ)·x` for `x ~ g`.
fn rotate(g: &Gaussian2, theta: f64) -> Gaussian2 {
    let (s, c) = theta.sin_cos();
    let r = Mat2::new(c, -s, s, c);
    let cov = r * g.cov * r.transpose();
    Gaussian2::new_unchecked(r * g.mean, (cov + cov.transpose()) * 0.5)
}

/// The whitened midpoint grid (module docs): `n × n` nodes over `[−k, k]²`.
#[derive(Debug, Clone, PartialEq)]
pub struct WhitenedGrid {
    half_width: f64,
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl WhitenedGrid {
    /// `n` nodes per axis over `±k` standard deviations.
    ///
    /// # Errors
    /// [`NiError::CountOutOfRange`] unless `1 ≤ n ≤ MAX_GRID_NODES`;
    /// [`NiError::OutOfRange`] unless `0 < k ≤ MAX_GRID_HALF_WIDTH`.
    pub fn new(n: usize, k: f64) -> Result<Self, NiError> {
        if !(1..=MAX_GRID_NODES).contains(&n) {
            return Err(NiError::CountOutOfRange {
                what: "whitened grid nodes per axis",
                value: n,
                min: 1,
                max: MAX_GRID_NODES,
            });
        }
        if !(k > 0.0 && k <= MAX_GRID_HALF_WIDTH) {
            return Err(NiError::OutOfRange {
                what: "whitened grid half-width k",
                value: k,
                rule: "must be within (0, 10] standard deviations",
            });
        }
        let h = 2.0 * k / n as f64;
        let nodes: Vec<f64> = (0..n).map(|i| -k + (i as f64 + 0.5) * h).collect();
        // Φ(b) − Φ(a) = ½·(erf(b/√2) − erf(a/√2)), by erfc in the tails.
        let weights = nodes.iter().map(|x| 0.5 * erf_diff((x - 0.5 * h) / SQRT_2, (x + 0.5 * h) / SQRT_2)).collect();
        Ok(Self { half_width: k, nodes, weights })
    }

    /// Nodes per axis `n`.
    #[inline]
    pub fn n(&self) -> usize {
        self.nodes.len()
    }

    /// The half-width `k`, standard deviations.
    #[inline]
    pub fn half_width(&self) -> f64 {
        self.half_width
    }

    /// The nodes `x_i` of one axis.
    #[inline]
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// The weights `w_i` of one axis (`Σ w_i = 2Φ(k) − 1`).
    #[inline]
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The Gaussian mass the grid drops: `1 − (Σ w_i)²`.
    pub fn truncated_mass(&self) -> f64 {
        let w: f64 = self.weights.iter().sum();
        1.0 - w * w
    }

    /// `2k²`: every node lies in the ellipse of this χ² level.
    #[inline]
    pub fn level(&self) -> f64 {
        2.0 * self.half_width * self.half_width
    }

    /// `Σ_i w_i Σ_j w_j f(μ + L·(x_i, x_j))` (0 for a non-finite Gaussian).
    pub fn sum(&self, g: &Gaussian2, f: impl Fn(f64, f64) -> f64) -> f64 {
        if !g.is_finite() {
            return 0.0;
        }
        let l = g.cholesky_psd();
        let (l11, l21, l22) = (l[(0, 0)], l[(1, 0)], l[(1, 1)]);
        let (mx, my) = (g.mean[0], g.mean[1]);
        let mut total = 0.0;
        for (&xi, &wi) in self.nodes.iter().zip(&self.weights) {
            let (px, py0) = (mx + l11 * xi, my + l21 * xi);
            let row: f64 = self.nodes.iter().zip(&self.weights).map(|(&xj, &wj)| wj * f(px, py0 + l22 * xj)).sum();
            total += wi * row;
        }
        total
    }
}

impl FootprintProbability for WhitenedGrid {
    /// The grid's own quadrature of the sector's indicator; 0 when the `2k²`
    /// ellipse misses the sector.
    fn probability(&self, g: &Gaussian2, sector: &Sector) -> f64 {
        if !g.is_finite() || !sector.ellipse_meets(g, self.level()) {
            return 0.0;
        }
        let p = self.sum(g, |x, y| if sector.contains_local(&Vec2::new(x, y)) { 1.0 } else { 0.0 });
        if p.is_nan() { 0.0 } else { p.clamp(0.0, 1.0) }
    }

    /// The grid's quadrature of the union of the sweeps' sectors.
    fn swept_probability(&self, g: &Gaussian2, footprint: &Footprint) -> f64 {
        if let Some(sector) = footprint.as_single() {
            return self.probability(g, sector);
        }
        if !g.is_finite() || !footprint.ellipse_meets(g, self.level()) {
            return 0.0;
        }
        let p = self.sum(g, |x, y| if footprint.contains_local(&Vec2::new(x, y)) { 1.0 } else { 0.0 });
        if p.is_nan() { 0.0 } else { p.clamp(0.0, 1.0) }
    }

    fn negligible_beyond(&self) -> Option<f64> {
        Some(self.level())
    }

    fn name(&self) -> &str {
        "whitened_grid"
    }
}

/// A [`DetectionTable`] and a way to compute `E[P_D]`, as a
/// [`FootprintProbability`] for the tree (module docs, "The adapter").
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionFootprint {
    table: DetectionTable,
    method: ExpectedDetection,
}

impl DetectionFootprint {
    /// The adapter for `table` computed by `method`.
    pub fn new(table: DetectionTable, method: ExpectedDetection) -> Self {
        Self { table, method }
    }

    /// The table.
    #[inline]
    pub fn table(&self) -> &DetectionTable {
        &self.table
    }

    /// The method.
    #[inline]
    pub fn method(&self) -> &ExpectedDetection {
        &self.method
    }
}

impl FootprintProbability for DetectionFootprint {
    /// `E_h[P_D · 1_sector]` ([`ExpectedDetection::expected_in`]), in `[0, max P_D]`.
    fn probability(&self, g: &Gaussian2, sector: &Sector) -> f64 {
        self.method.expected_in(&self.table, g, sector)
    }

    /// [`DetectionFootprint::probability`] at the last sweep's apex: the
    /// camera takes one frame per measurement, at the end of the step.
    fn swept_probability(&self, g: &Gaussian2, footprint: &Footprint) -> f64 {
        let apex = footprint.apexes().last().copied().unwrap_or_else(Vec2::zeros);
        let at_apex = Gaussian2::new_unchecked(g.mean - apex, g.cov);
        self.probability(&at_apex, footprint.sector())
    }

    fn negligible_beyond(&self) -> Option<f64> {
        Some(self.method.negligible_beyond())
    }

    fn name(&self) -> &str {
        match self.method {
            ExpectedDetection::Exact(_) => "pd-exact",
            ExpectedDetection::MonteCarlo(_) => "pd-monte_carlo",
            ExpectedDetection::Grid(_) => "pd-grid",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance to a cell against a brute-force minimum over a fine polar
    /// grid of the cell's boundary and interior.
    #[test]
    fn distance_to_cell_matches_brute_force() {
        let cell = AnnularSector::new(1.0, 3.0, -0.4, 0.7).expect("cell");
        let brute = |p: &Vec2| {
            let mut best = f64::INFINITY;
            for i in 0..=400 {
                for j in 0..=400 {
                    let r = 1.0 + 2.0 * i as f64 / 400.0;
                    let b = -0.4 + 1.1 * j as f64 / 400.0;
                    best = best.min((p[0] - r * b.cos()).hypot(p[1] - r * b.sin()));
                }
            }
            best
        };
        for p in [
            Vec2::new(2.0, 0.1),
            Vec2::new(0.2, 0.0),
            Vec2::new(5.0, 0.3),
            Vec2::new(1.0, -2.0),
            Vec2::new(-1.0, 0.5),
            Vec2::new(0.0, 0.0),
            Vec2::new(0.5, 3.0),
        ] {
            let (d, b) = (distance_to_cell(&p, &cell), brute(&p));
            // The brute-force grid is 5 mm fine: it overestimates by at most that.
            assert!(d <= b + 1e-12 && b - d < 6e-3, "{p:?}: {d} vs brute {b}");
        }
    }

    #[test]
    fn rotation_moves_the_mean_and_keeps_the_spread() {
        let g = Gaussian2::new_unchecked(Vec2::new(2.0, 0.0), Mat2::new(1.0, 0.0, 0.0, 0.25));
        let r = rotate(&g, PI / 2.0);
        assert!((r.mean[0]).abs() < 1e-15 && (r.mean[1] - 2.0).abs() < 1e-15);
        assert!((r.cov[(0, 0)] - 0.25).abs() < 1e-15 && (r.cov[(1, 1)] - 1.0).abs() < 1e-15);
    }
}
