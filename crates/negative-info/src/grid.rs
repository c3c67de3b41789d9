//! The grid-based heuristic [thesis §3.3.3, (3.16)–(3.18); docs/MODEL.md "grid"].
//!
//! Each hypothesis keeps a regular grid of scan counts `s_c`: every scan adds
//! one to each cell whose *centre* lies in the footprint ([`ScanGrid::record_scan`]).
//! A feature is not a single cell but a Gaussian, so its scan count is the
//! Gaussian-weighted average over the cells of its ellipse (3.17),
//!
//! ```text
//! ŝ_f = Σ_{c ∈ ellipse(k)} w_cf · s_c,      w_cf = e^{−q_c/2} / Σ_{c' ∈ ellipse(k)} e^{−q_c'/2},      q_c = (x_c − μ)ᵀΣ⁻¹(x_c − μ)
//! ```
//!
//! — the density at the cell centre times the cell area, renormalised to sum
//! to 1 over the cells whose centre lies in the ellipse `q_c ≤ k`
//! ([`ScanGrid::weighted_scan_count`]). With `n_d` detections needed to
//! confirm a feature and visibility `v`, the probability that a feature
//! scanned `ŝ` times was confirmed fewer than `n_d` times is the binomial
//! tail (3.16)
//!
//! ```text
//! P(not confirmed) = Σ_{k=0}^{n_d−1} C(ŝ, k) v^k (1 − v)^{ŝ−k} = I_{1−v}(ŝ − n_d + 1, n_d)      (ŝ > n_d − 1)
//! ```
//!
//! using the identity `P(X ≤ j) = I_{1−v}(n − j, j + 1)` for `X ~ Bin(n, v)`
//! ([`not_confirmed_probability`]); the right-hand side extends the sum to a
//! real, weighted `ŝ`, continuously (it tends to 1 as `ŝ ↓ n_d − 1`). With
//! `n_d = 1` it is `(1 − v)^ŝ`, the limit of `ln(1 − v·P)` summed over `ŝ`
//! scans of a feature surely in view.
//!
//! The visibility estimate (3.18) is `v̂_f = d_f/ŝ_f` (detections over
//! weighted scans). Literally, a feature never detected has `v̂ = 0` and then
//! `P(not confirmed) = 1`: its absence would carry no information at all,
//! which defeats NI exactly where it matters. [`grid_visibility`] therefore
//! adds a prior of `n₀` pseudo-scans at the a-priori visibility,
//! `v̂ = (d_f + n₀·v_ap)/(ŝ_f + n₀)`; `n₀` (`grid_prior_scans`) is a
//! **\[choice\]** of the configuration, and `n₀ = 0` gives the literal (3.18).

use crate::NiError;
use crate::visibility::clamp_unit;
use naps_geometry::{Footprint, Gaussian2, Pose2, Sector, Vec2, wrap_angle};
use statrs::function::beta::checked_beta_reg;
use std::f64::consts::{FRAC_PI_2, PI};

/// The most cells a [`ScanGrid`] may have.
pub const MAX_CELLS: usize = 4_000_000;
/// Above this many lattice cells in a feature's ellipse box,
/// [`ScanGrid::weighted_scan_count`] stops enumerating cells outside the
/// grid and uses the continuous mass for the normaliser.
const MAX_ELLIPSE_CELLS: f64 = (1u64 << 20) as f64;

/// Per-hypothesis scan counts on a regular grid (cloned when a hypothesis
/// branches, so kept compact: one `u16` per cell).
///
/// Cell `(i, j)` covers `origin + [i·cell, (i+1)·cell) × [j·cell, (j+1)·cell)`
/// and its centre is `origin + ((i + ½)·cell, (j + ½)·cell)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanGrid {
    origin: Vec2,
    cell: f64,
    nx: usize,
    ny: usize,
    counts: Vec<u16>,
}

impl ScanGrid {
    /// A grid of square cells of side `cell` covering the closed rectangle
    /// `[min, max]`, all counts zero. The grid starts at `min` and has
    /// `⌊(max − min)/cell⌋ + 1` cells along each axis.
    ///
    /// # Errors
    /// [`NiError::InvalidGrid`] for non-finite values, `cell ≤ 0` or `max < min`;
    /// [`NiError::GridTooLarge`] beyond [`MAX_CELLS`] cells.
    pub fn new(min: Vec2, max: Vec2, cell: f64) -> Result<Self, NiError> {
        let invalid =
            |rule| NiError::InvalidGrid { min_x: min[0], min_y: min[1], max_x: max[0], max_y: max[1], cell, rule };
        if !(min[0].is_finite() && min[1].is_finite() && max[0].is_finite() && max[1].is_finite() && cell.is_finite()) {
            return Err(invalid("bounds and cell size must be finite"));
        }
        if cell <= 0.0 {
            return Err(invalid("cell size must be > 0"));
        }
        if max[0] < min[0] || max[1] < min[1] {
            return Err(invalid("max must not be below min"));
        }
        let fx = ((max[0] - min[0]) / cell).floor() + 1.0;
        let fy = ((max[1] - min[1]) / cell).floor() + 1.0;
        if fx * fy > MAX_CELLS as f64 {
            return Err(NiError::GridTooLarge { nx: fx, ny: fy, max: MAX_CELLS });
        }
        let (nx, ny) = (fx as usize, fy as usize);
        Ok(Self { origin: min, cell, nx, ny, counts: vec![0; nx * ny] })
    }

    /// The lower-left corner of cell (0, 0).
    #[inline]
    pub fn origin(&self) -> Vec2 {
        self.origin
    }

    /// The cell size, metres.
    #[inline]
    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// Cells along x.
    #[inline]
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Cells along y.
    #[inline]
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// The centre of cell `(i, j)` (defined for any indices, also outside the grid).
    #[inline]
    pub fn cell_center(&self, i: i64, j: i64) -> Vec2 {
        Vec2::new(self.origin[0] + (i as f64 + 0.5) * self.cell, self.origin[1] + (j as f64 + 0.5) * self.cell)
    }

    /// The indices of the cell containing `p`, if it is in the grid.
    #[inline]
    pub fn cell_index(&self, p: &Vec2) -> Option<(usize, usize)> {
        let fi = ((p[0] - self.origin[0]) / self.cell).floor();
        let fj = ((p[1] - self.origin[1]) / self.cell).floor();
        if fi >= 0.0 && fi < self.nx as f64 && fj >= 0.0 && fj < self.ny as f64 {
            Some((fi as usize, fj as usize))
        } else {
            None
        }
    }

    /// The count of cell `(i, j)`; 0 outside the grid.
    #[inline]
    pub fn count(&self, i: i64, j: i64) -> u16 {
        if i < 0 || j < 0 || i as u64 >= self.nx as u64 || j as u64 >= self.ny as u64 {
            return 0;
        }
        self.counts.get(j as usize * self.nx + i as usize).copied().unwrap_or(0)
    }

    /// The count of the cell containing `p` (0 outside the grid).
    #[inline]
    pub fn scans(&self, p: &Vec2) -> u16 {
        self.cell_index(p).and_then(|(i, j)| self.counts.get(j * self.nx + i).copied()).unwrap_or(0)
    }

    /// All counts, row-major from cell (0, 0) (`j·nx + i`).
    #[inline]
    pub fn counts(&self) -> &[u16] {
        &self.counts
    }

    /// One scan: `s_c += 1` (saturating at `u16::MAX`) for every cell whose
    /// centre lies in the footprint `sector` of a sensor at `pose`
    /// (the test is exactly [`Sector::contains`]); cells outside the grid are
    /// ignored, and only the sector's bounding box is visited. A non-finite
    /// pose records nothing.
    pub fn record_scan(&mut self, pose: &Pose2, sector: &Sector) {
        let Some(scan) = self.scan_footprint(pose, sector) else { return };
        for j in scan.j_lo..=scan.j_hi {
            for i in scan.i_lo..=scan.i_hi {
                if scan.covers(self, i, j)
                    && let Some(n) = self.counts.get_mut(j * self.nx + i)
                {
                    *n = n.saturating_add(1);
                }
            }
        }
    }

    /// One measurement over a swept footprint (robot at `pose` at the end of
    /// the step): `s_c += 1` once for every cell whose centre lies in *any*
    /// sweep's sector — a cell is scanned once per measurement, as a feature
    /// is detected at most once per measurement. A single sector at the
    /// robot is exactly [`ScanGrid::record_scan`].
    pub fn record_swept(&mut self, pose: &Pose2, footprint: &Footprint) {
        if let Some(sector) = footprint.as_single() {
            return self.record_scan(pose, sector);
        }
        let poses = sweep_poses(pose, footprint);
        let scans: Vec<ScanFootprint<'_>> =
            poses.iter().filter_map(|p| self.scan_footprint(p, footprint.sector())).collect();
        let mut cells: Vec<usize> = Vec::new();
        for scan in &scans {
            for j in scan.j_lo..=scan.j_hi {
                for i in scan.i_lo..=scan.i_hi {
                    if scan.covers(self, i, j) {
                        cells.push(j * self.nx + i);
                    }
                }
            }
        }
        cells.sort_unstable();
        cells.dedup();
        for c in cells {
            if let Some(n) = self.counts.get_mut(c) {
                *n = n.saturating_add(1);
            }
        }
    }

    /// ŝ_f as [`ScanGrid::weighted_scan_count`] would return it after
    /// [`ScanGrid::record_swept`]`(pose, footprint)`, without modifying the
    /// grid (a single sector: exactly [`ScanGrid::weighted_scan_count_with_scan`]).
    pub fn weighted_scan_count_with_swept(&self, g: &Gaussian2, k: f64, pose: &Pose2, footprint: &Footprint) -> f64 {
        if let Some(sector) = footprint.as_single() {
            return self.weighted_scan_count_with_scan(g, k, pose, sector);
        }
        let poses = sweep_poses(pose, footprint);
        let scans: Vec<ScanFootprint<'_>> =
            poses.iter().filter_map(|p| self.scan_footprint(p, footprint.sector())).collect();
        self.weighted_count_by(g, k, |i, j| {
            let n = self.count(i, j);
            let covered = i >= 0 && j >= 0 && scans.iter().any(|s| s.covers(self, i as usize, j as usize));
            if covered { n.saturating_add(1) } else { n }
        })
    }

    /// The cells [`ScanGrid::record_scan`] visits for one scan (`None`: it records nothing).
    fn scan_footprint<'a>(&self, pose: &'a Pose2, sector: &'a Sector) -> Option<ScanFootprint<'a>> {
        if !pose.is_finite() {
            return None;
        }
        let range = sector.range();
        let alpha = sector.half_angle();
        // Bounding box: the apex, the arc's two ends and the arc's axis-aligned extremes.
        let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (pose.x, pose.x, pose.y, pose.y);
        let mut include = |angle: f64| {
            let (s, c) = angle.sin_cos();
            let (x, y) = (pose.x + range * c, pose.y + range * s);
            x_lo = x_lo.min(x);
            x_hi = x_hi.max(x);
            y_lo = y_lo.min(y);
            y_hi = y_hi.max(y);
        };
        include(pose.theta - alpha);
        include(pose.theta + alpha);
        for k in 0..4 {
            let axis = f64::from(k) * FRAC_PI_2;
            if wrap_angle(axis - pose.theta).abs() <= alpha {
                include(axis);
            }
        }
        // Cell ranges whose centres can be in the box, padded by one cell against rounding.
        let (i_lo, i_hi) = self.index_range(x_lo, x_hi, self.origin[0], self.nx)?;
        let (j_lo, j_hi) = self.index_range(y_lo, y_hi, self.origin[1], self.ny)?;
        let (sin, cos) = pose.theta.sin_cos();
        Some(ScanFootprint { pose, sector, sin, cos, i_lo, i_hi, j_lo, j_hi })
    }

    /// The in-grid index range `[lo, hi]` of cells whose centres may lie in
    /// `[a, b]` along one axis, padded by one cell; `None` if empty.
    fn index_range(&self, a: f64, b: f64, origin: f64, n: usize) -> Option<(usize, usize)> {
        let lo = ((a - origin) / self.cell - 0.5).floor() - 1.0;
        let hi = ((b - origin) / self.cell - 0.5).ceil() + 1.0;
        let last = n as f64 - 1.0;
        if !(hi >= 0.0 && lo <= last) {
            return None;
        }
        Some((lo.max(0.0) as usize, hi.min(last) as usize))
    }

    /// The Gaussian-weighted scan count `ŝ_f` (3.17) of a feature `g`
    /// (world frame) over the cells whose centre lies in its ellipse
    /// `q_c = (x_c − μ)ᵀΣ⁻¹(x_c − μ) ≤ k` (`k = χ²₂(0.95) ≈ 5.991` for the
    /// thesis' 95 % ellipse).
    ///
    /// The weights are `w_c = e^{−q_c/2}` — the density at the centre times
    /// the cell area, up to a constant — renormalised to sum to 1 over those
    /// cells. Cells of the ellipse that lie outside the grid count as never
    /// scanned (`s_c = 0`) but keep their weight. (For an ellipse box of more
    /// than 2²⁰ lattice cells, the cells outside the grid are not enumerated:
    /// the normaliser is then `max(in-grid sum, 2π√det Σ·(1 − e^{−k/2})/cell²)`,
    /// the continuous value of the full sum.)
    ///
    /// When no cell centre lies in the ellipse — a point mass, a line, or a
    /// Gaussian much smaller than a cell — the result is the count of the cell
    /// containing the mean (0 outside the grid); likewise for `k ≤ 0` or NaN.
    /// `Σ⁻¹` is [`Gaussian2::information_regularized`]. A Gaussian with
    /// non-finite entries gives 0.
    pub fn weighted_scan_count(&self, g: &Gaussian2, k: f64) -> f64 {
        self.weighted_count_by(g, k, |i, j| self.count(i, j))
    }

    /// ŝ_f as [`ScanGrid::weighted_scan_count`] would return it after
    /// [`ScanGrid::record_scan`]`(pose, sector)`, without modifying the grid:
    /// `Σ_{c ∈ ellipse(k)} w_cf · (s_c + 1[centre of c ∈ footprint at pose])`
    /// with the same weights (and the same fallbacks: ellipse cells outside
    /// the grid count as never scanned, the extra scan included; no cell
    /// centre in the ellipse → the mean's cell). Saturation as
    /// [`ScanGrid::record_scan`]'s (`s_c + 1` saturates at `u16::MAX`).
    ///
    /// The result is bit-for-bit that of
    /// `{ let mut c = grid.clone(); c.record_scan(pose, sector); c.weighted_scan_count(g, k) }`:
    /// the cells are visited and summed in the same order, and a cell counts
    /// the extra scan exactly when `record_scan` would increment it (the same
    /// bounding box of cells, the same `sin_cos` of the heading and the same
    /// [`Sector::contains_local`] test). A non-finite pose adds no scan, as
    /// in `record_scan`. The cost is that of `weighted_scan_count` plus one
    /// containment test per cell of the ellipse.
    pub fn weighted_scan_count_with_scan(&self, g: &Gaussian2, k: f64, pose: &Pose2, sector: &Sector) -> f64 {
        match self.scan_footprint(pose, sector) {
            None => self.weighted_scan_count(g, k),
            Some(scan) => self.weighted_count_by(g, k, |i, j| {
                let n = self.count(i, j);
                if i >= 0 && j >= 0 && scan.covers(self, i as usize, j as usize) { n.saturating_add(1) } else { n }
            }),
        }
    }

    /// [`ScanGrid::weighted_scan_count`] with the cell counts given by `count`
    /// (0 outside the grid).
    #[inline]
    fn weighted_count_by(&self, g: &Gaussian2, k: f64, count: impl Fn(i64, i64) -> u16) -> f64 {
        if !g.is_finite() {
            return 0.0;
        }
        // The fallback: the count of the cell containing the mean (0 outside the grid).
        let point_read = || self.cell_index(&g.mean).map_or(0.0, |(i, j)| f64::from(count(i as i64, j as i64)));
        let (sxx, _, syy) = g.cov_entries();
        if !(k > 0.0 && k.is_finite() && sxx >= 0.0 && syy >= 0.0) {
            return point_read();
        }
        let info = g.information_regularized();
        let (a00, a01, a11) = (info[(0, 0)], 0.5 * (info[(0, 1)] + info[(1, 0)]), info[(1, 1)]);
        let (mx, my) = (g.mean[0], g.mean[1]);
        // The ellipse's bounding box is μ ± (√(k σ_xx), √(k σ_yy)).
        let (hx, hy) = ((k * sxx).sqrt(), (k * syy).sqrt());
        let lattice = |lo: f64, hi: f64, origin: f64| {
            (((lo - origin) / self.cell - 0.5).floor() - 1.0, ((hi - origin) / self.cell - 0.5).ceil() + 1.0)
        };
        let (i_lo, i_hi) = lattice(mx - hx, mx + hx, self.origin[0]);
        let (j_lo, j_hi) = lattice(my - hy, my + hy, self.origin[1]);
        let n_box = (i_hi - i_lo + 1.0) * (j_hi - j_lo + 1.0);
        let enumerate_all = n_box <= MAX_ELLIPSE_CELLS;
        let (i_lo, i_hi, j_lo, j_hi) = if enumerate_all {
            (i_lo, i_hi, j_lo, j_hi)
        } else {
            let (nx, ny) = (self.nx as f64 - 1.0, self.ny as f64 - 1.0);
            (i_lo.max(0.0), i_hi.min(nx), j_lo.max(0.0), j_hi.min(ny))
        };
        if !(i_lo <= i_hi && j_lo <= j_hi) {
            return point_read();
        }
        let (i_lo, i_hi, j_lo, j_hi) = (i_lo as i64, i_hi as i64, j_lo as i64, j_hi as i64);
        let (mut num, mut den) = (0.0, 0.0);
        for j in j_lo..=j_hi {
            let dy = self.origin[1] + (j as f64 + 0.5) * self.cell - my;
            for i in i_lo..=i_hi {
                let dx = self.origin[0] + (i as f64 + 0.5) * self.cell - mx;
                let q = a00 * dx * dx + 2.0 * a01 * dx * dy + a11 * dy * dy;
                if q <= k {
                    let w = (-0.5 * q).exp();
                    den += w;
                    num += w * f64::from(count(i, j));
                }
            }
        }
        if !enumerate_all {
            let det_info = a00 * a11 - a01 * a01;
            if det_info > 0.0 {
                let continuous = 2.0 * PI / det_info.sqrt() * (-(-0.5 * k).exp_m1()) / (self.cell * self.cell);
                den = den.max(continuous);
            }
        }
        if den > 0.0 { (num / den).clamp(0.0, f64::from(u16::MAX)) } else { point_read() }
    }
}

/// The world poses of a footprint's sweeps for a robot at `pose`.
fn sweep_poses(pose: &Pose2, footprint: &Footprint) -> Vec<Pose2> {
    (0..footprint.apexes().len()).map(|i| pose.compose(&footprint.mount(i))).collect()
}

/// One scan's footprint on a grid: the cell ranges [`ScanGrid::record_scan`]
/// visits and the rotation it uses (computed once).
#[derive(Debug, Clone, Copy)]
struct ScanFootprint<'a> {
    pose: &'a Pose2,
    sector: &'a Sector,
    sin: f64,
    cos: f64,
    i_lo: usize,
    i_hi: usize,
    j_lo: usize,
    j_hi: usize,
}

impl ScanFootprint<'_> {
    /// Whether this scan increments cell `(i, j)`: it lies in the visited
    /// ranges and its centre is in the footprint (exactly `Pose2::to_local`
    /// with the rotation computed once, then [`Sector::contains_local`]).
    #[inline]
    fn covers(&self, grid: &ScanGrid, i: usize, j: usize) -> bool {
        if !(self.i_lo..=self.i_hi).contains(&i) || !(self.j_lo..=self.j_hi).contains(&j) {
            return false;
        }
        let centre = grid.cell_center(i as i64, j as i64);
        let dx = centre[0] - self.pose.x;
        let dy = centre[1] - self.pose.y;
        let local = Vec2::new(self.cos * dx + self.sin * dy, -self.sin * dx + self.cos * dy);
        self.sector.contains_local(&local)
    }
}

/// `P(fewer than n_d detections in ŝ scans at visibility v)` (3.16):
/// `Σ_{k=0}^{n_d−1} C(ŝ,k) v^k (1−v)^{ŝ−k}`, extended to real `ŝ ≥ 0` as
/// `I_{1−v}(ŝ − n_d + 1, n_d)` for `ŝ > n_d − 1` and 1 for `ŝ ≤ n_d − 1`.
///
/// Exact cases: `v = 0` → 1; `v = 1` → 0 when `ŝ > n_d − 1`; `n_d = 0` → 0
/// (nothing to confirm); `n_d = 1` → `(1 − v)^ŝ` evaluated as
/// `exp(ŝ·ln_1p(−v))`. `v` is clamped to `[0, 1]` (NaN as 0) and `ŝ` to
/// `≥ 0` (NaN as 0). The result is in `[0, 1]`.
pub fn not_confirmed_probability(s_hat: f64, v: f64, n_d: u32) -> f64 {
    if n_d == 0 {
        return 0.0;
    }
    let s = if s_hat.is_nan() { 0.0 } else { s_hat.max(0.0) };
    let v = clamp_unit(v);
    let nd = f64::from(n_d);
    if v == 0.0 || s <= nd - 1.0 {
        return 1.0;
    }
    if v == 1.0 || s.is_infinite() {
        return 0.0;
    }
    if n_d == 1 {
        return (s * (-v).ln_1p()).exp().clamp(0.0, 1.0);
    }
    binomial_tail_beta(s, v, n_d)
}

/// `I_{1−v}(ŝ − n_d + 1, n_d)` for `ŝ > n_d − 1`, `0 < v < 1` (no special cases).
fn binomial_tail_beta(s: f64, v: f64, n_d: u32) -> f64 {
    let nd = f64::from(n_d);
    checked_beta_reg(s - nd + 1.0, nd, 1.0 - v).map_or(1.0, |p| if p.is_nan() { 1.0 } else { p.clamp(0.0, 1.0) })
}

/// `ln` of [`not_confirmed_probability`], computed in log space for `n_d = 1`
/// (`ŝ·ln_1p(−v)`, exact even where the probability underflows); for
/// `n_d ≥ 2` the logarithm of the probability (so `−∞` once it underflows
/// below ~1e-308). `−∞` when the probability is 0.
pub fn ln_not_confirmed_probability(s_hat: f64, v: f64, n_d: u32) -> f64 {
    let s = if s_hat.is_nan() { 0.0 } else { s_hat.max(0.0) };
    let vc = clamp_unit(v);
    if n_d == 1 && vc > 0.0 && vc < 1.0 && s > 0.0 && s.is_finite() {
        return s * (-vc).ln_1p();
    }
    not_confirmed_probability(s_hat, v, n_d).ln()
}

/// The grid visibility estimate (3.18) with a prior:
/// `v̂ = (d_f + n₀·v_ap)/(ŝ_f + n₀)`, clamped to `[0, 1]`.
///
/// `n₀ = prior_scans` (`grid_prior_scans`, a **\[choice\]**) pseudo-scans at
/// the a-priori visibility `v_ap = prior_visibility` keep a never-detected
/// feature's visibility away from 0; `n₀ = 0` is the literal `d_f/ŝ_f`,
/// with `0/0 → v_ap`. Negative or NaN `n₀` and `ŝ` count as 0; `v_ap` is
/// clamped to `[0, 1]` (NaN as 0).
pub fn grid_visibility(detections: u32, s_hat: f64, prior_visibility: f64, prior_scans: f64) -> f64 {
    let v_ap = clamp_unit(prior_visibility);
    let n0 = if prior_scans > 0.0 { prior_scans } else { 0.0 };
    let s = if s_hat > 0.0 { s_hat } else { 0.0 };
    let den = s + n0;
    if den <= 0.0 {
        return v_ap;
    }
    if den.is_infinite() {
        // ŝ or n₀ infinite: the prior weight n₀/(ŝ+n₀) decides.
        return if n0.is_infinite() && s.is_finite() { v_ap } else { 0.0 };
    }
    clamp_unit((f64::from(detections) + n0 * v_ap) / den)
}

/// The grid NI term of one feature: `ln P(not confirmed)`
/// ([`ln_not_confirmed_probability`]) if `detections < n_d`, else 0 (a
/// confirmed feature's absence from a scan is not evidence of anything);
/// floored at `ln(floor)` like [`crate::ln_miss`], with `floor` clamped to
/// `[f64::MIN_POSITIVE, 1]` (NaN as `f64::MIN_POSITIVE`).
pub fn grid_feature_term(s_hat: f64, detections: u32, v: f64, n_d: u32, floor: f64) -> f64 {
    if detections >= n_d {
        return 0.0;
    }
    let floor = if floor.is_nan() { f64::MIN_POSITIVE } else { floor.clamp(f64::MIN_POSITIVE, 1.0) };
    let ln_p = ln_not_confirmed_probability(s_hat, v, n_d);
    if ln_p.is_nan() { 0.0 } else { ln_p.max(floor.ln()).min(0.0) }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The incomplete-beta path itself reproduces `(1 − v)^ŝ` for `n_d = 1`
    /// (`I_x(a, 1) = x^a`), so the closed-form shortcut in
    /// [`not_confirmed_probability`] does not hide a wrong formula. The
    /// continued fraction converges to ~1e-15 relative; the bound 1e-12
    /// relative leaves room for the `ln Γ` round-off at ŝ up to 200.
    #[test]
    fn beta_path_matches_closed_form_for_one_detection() {
        for &s in &[0.3, 1.0, 2.5, 7.0, 40.0, 200.0] {
            for &v in &[0.01, 0.1, 0.5, 0.9, 0.99] {
                let closed = (1.0_f64 - v).powf(s);
                let beta = binomial_tail_beta(s, v, 1);
                assert!((beta - closed).abs() <= 1e-12 * closed.max(1e-300), "ŝ {s} v {v}: {beta} vs {closed}");
            }
        }
    }
}
