//! A detection-probability table `P_D(r, b)`: the camera's calibrated
//! probability of reporting a feature at range `r` and bearing `b` in the
//! sensor frame (docs/REALDATA.md; `fixtures/mrclam/dataset6-profile.toml`,
//! section `[detection]`).
//!
//! The table is piecewise constant over the cells of a grid of range edges
//! `r₀ < r₁ < … < r_m` and bearing edges `b₀ < b₁ < … < b_n`: cell `(i, j)` is
//! the annular sector `[r_i, r_{i+1}] × [b_j, b_{j+1}]` with value
//! `P_D ∈ [0, 1]`, stored row-major (range rows, bearing columns). Outside the
//! edges `P_D = 0`. A bin holds its lower edge, the last bin both edges
//! (`[r_i, r_{i+1})`, `[r_{m−1}, r_m]`); on a shared edge the upper cell
//! answers. Bearings are wrapped to `(−π, π]` before the look-up, and the
//! bearing edges must lie in `[−π, π]`.
//!
//! The negative information of a missed feature is then
//! `ln(1 − v̂·E_h[P_D])`, the expectation over the feature's relative Gaussian
//! ([`crate::expected`]); [`DetectionTable::constant`] of the sonar sector
//! with value `v` gives back the thesis' `v·P_f`.
//!
//! ## Masks
//!
//! A robot whose own camera is partly blocked has blind bearing intervals
//! (the `blind` lists of the profile). [`DetectionTable::with_mask`] sets the
//! cells of those bearings to 0; a mask edge inside a bin *splits* the bin at
//! the edge (both halves keep the bin's value, the masked one then becomes 0),
//! so the mask is exact rather than rounded to the calibration grid.

use crate::NiError;
use crate::exact::AnnularSector;
use naps_geometry::{Sector, wrap_angle};
use std::f64::consts::PI;

/// A piecewise-constant `P_D(range, bearing)` (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionTable {
    range_edges: Vec<f64>,
    bearing_edges: Vec<f64>,
    /// Row-major: `values[i·(n_bearing_bins) + j]` for range bin `i`, bearing bin `j`.
    values: Vec<f64>,
    max_value: f64,
    support: Option<Support>,
    /// The range edges squared (for look-ups by `x² + y²`).
    range_sq: Vec<f64>,
    /// `(cos b_j, sin b_j)` of the bearing edges (for look-ups by cross products).
    bearing_dirs: Vec<(f64, f64)>,
    /// Whether the bearing edges span at most π (then cross products order them).
    narrow: bool,
}

/// The bounds `(r_min, r_max, b_min, b_max)` of the nonzero cells of a table.
pub type Support = (f64, f64, f64, f64);

impl DetectionTable {
    /// A table over `range_edges × bearing_edges` with `values` row-major
    /// (range bins are rows).
    ///
    /// # Errors
    /// * [`NiError::InvalidEntry`] naming `range_edges` / `bearing_edges`, the
    ///   index and the value, when an edge is not finite, not strictly above
    ///   the previous one, a range edge is negative or a bearing edge outside
    ///   `[−π, π]`;
    /// * [`NiError::SizeMismatch`] for fewer than 2 edges, or a `values`
    ///   length other than `(range bins)·(bearing bins)`;
    /// * [`NiError::InvalidDetectionValue`] naming the cell for a value
    ///   outside `[0, 1]` (or NaN).
    pub fn new(range_edges: Vec<f64>, bearing_edges: Vec<f64>, values: Vec<f64>) -> Result<Self, NiError> {
        check_edges("detection table range_edges", &range_edges, 0.0, f64::INFINITY, "must be ≥ 0")?;
        check_edges("detection table bearing_edges", &bearing_edges, -PI, PI, "must be within [−π, π]")?;
        let (nr, nb) = (range_edges.len() - 1, bearing_edges.len() - 1);
        if values.len() != nr * nb {
            return Err(NiError::SizeMismatch {
                what: "detection table values",
                len: values.len(),
                expected: nr * nb,
                rule: "one value per cell: (range_edges − 1)·(bearing_edges − 1)",
            });
        }
        if let Some(k) = values.iter().position(|v| !(0.0..=1.0).contains(v)) {
            return Err(NiError::InvalidDetectionValue { range_bin: k / nb, bearing_bin: k % nb, value: values[k] });
        }
        let max_value = values.iter().copied().fold(0.0, f64::max);
        let range_sq = range_edges.iter().map(|r| r * r).collect();
        let bearing_dirs = bearing_edges.iter().map(|b| (b.cos(), b.sin())).collect();
        let narrow = bearing_edges[nb] - bearing_edges[0] <= PI;
        let mut table =
            Self { range_edges, bearing_edges, values, max_value, support: None, range_sq, bearing_dirs, narrow };
        table.support = table.compute_support();
        Ok(table)
    }

    /// The sector as a one-cell table: ranges `[0, R]`, bearings `[−α, α]`,
    /// value `v` — the thesis' model, `E[P_D] = v·P_f`.
    ///
    /// # Errors
    /// [`NiError::InvalidDetectionValue`] unless `0 ≤ v ≤ 1`.
    pub fn constant(sector: &Sector, v: f64) -> Result<Self, NiError> {
        let alpha = sector.half_angle();
        Self::new(vec![0.0, sector.range()], vec![-alpha, alpha], vec![v])
    }

    /// The range edges, metres.
    #[inline]
    pub fn range_edges(&self) -> &[f64] {
        &self.range_edges
    }

    /// The bearing edges, radians.
    #[inline]
    pub fn bearing_edges(&self) -> &[f64] {
        &self.bearing_edges
    }

    /// The values, row-major (range bins are rows).
    #[inline]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The number of range bins (rows).
    #[inline]
    pub fn range_bins(&self) -> usize {
        self.range_edges.len() - 1
    }

    /// The number of bearing bins (columns).
    #[inline]
    pub fn bearing_bins(&self) -> usize {
        self.bearing_edges.len() - 1
    }

    /// The largest value of the table (0 for an all-zero table).
    #[inline]
    pub fn max_value(&self) -> f64 {
        self.max_value
    }

    /// `P_D` of cell `(range bin i, bearing bin j)`, if it exists.
    #[inline]
    pub fn value(&self, i: usize, j: usize) -> Option<f64> {
        (i < self.range_bins() && j < self.bearing_bins()).then(|| self.values[i * self.bearing_bins() + j])
    }

    /// Cell `(i, j)` as an annular sector, if it exists.
    pub fn cell(&self, i: usize, j: usize) -> Option<AnnularSector> {
        if i >= self.range_bins() || j >= self.bearing_bins() {
            return None;
        }
        let (r, b) = (&self.range_edges, &self.bearing_edges);
        AnnularSector::new(r[i], r[i + 1], b[j], b[j + 1]).ok()
    }

    /// The cells with `P_D > 0`, row by row: `(range bin, bearing bin, P_D)`.
    pub fn nonzero_cells(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        let nb = self.bearing_bins();
        self.values.iter().enumerate().filter(|(_, v)| **v > 0.0).map(move |(k, v)| (k / nb, k % nb, *v))
    }

    /// `P_D(range, bearing)`: the value of the cell holding the point, 0
    /// outside the edges or for a non-finite input. The bearing is wrapped to
    /// `(−π, π]` first.
    #[inline]
    pub fn p_detect(&self, range: f64, bearing: f64) -> f64 {
        if !bearing.is_finite() {
            return 0.0;
        }
        self.p_detect_wrapped(range, wrap_angle(bearing))
    }

    /// [`DetectionTable::p_detect`] for a bearing already in `[−π, π]` (as
    /// `atan2` returns it).
    #[inline]
    pub(crate) fn p_detect_wrapped(&self, range: f64, bearing: f64) -> f64 {
        match (bin(&self.range_edges, range), bin(&self.bearing_edges, bearing)) {
            (Some(i), Some(j)) => self.values[i * self.bearing_bins() + j],
            _ => 0.0,
        }
    }

    /// `P_D` at the sensor-frame point `(x, y)`, for the Monte Carlo and grid
    /// loops: the range bin by `x² + y²` against the squared edges, and, when
    /// the bearing edges span at most π, the bearing bin by the signs of the
    /// cross products `u(b_j) × p` (no square root, no `atan2`); otherwise as
    /// [`DetectionTable::p_detect`]. It differs from that only for points
    /// within rounding of an edge.
    #[inline]
    pub(crate) fn p_detect_xy(&self, x: f64, y: f64) -> f64 {
        if !self.narrow {
            return self.p_detect_wrapped((x * x + y * y).sqrt(), y.atan2(x));
        }
        let Some(i) = bin(&self.range_sq, x * x + y * y) else { return 0.0 };
        // At or above edge j ⇔ u(b_j) × p ≥ 0: valid for bearings within a span ≤ π,
        // which is where the two outer half-planes intersect.
        let cross = |&(c, s): &(f64, f64)| c * y - s * x;
        let nb = self.bearing_dirs.len() - 1;
        if cross(&self.bearing_dirs[0]) < 0.0 || cross(&self.bearing_dirs[nb]) > 0.0 {
            return 0.0;
        }
        let above = count_while(&self.bearing_dirs, |d| cross(d) >= 0.0);
        self.values[i * nb + above.clamp(1, nb) - 1]
    }

    /// `(r_min, r_max, b_min, b_max)` of the union of the cells with
    /// `P_D > 0`; `None` when every cell is 0.
    #[inline]
    pub fn support(&self) -> Option<Support> {
        self.support
    }

    fn compute_support(&self) -> Option<Support> {
        let (r, b) = (&self.range_edges, &self.bearing_edges);
        self.nonzero_cells().fold(None, |acc, (i, j, _)| {
            let (r0, r1, b0, b1) = acc.unwrap_or((f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY));
            Some((r0.min(r[i]), r1.max(r[i + 1]), b0.min(b[j]), b1.max(b[j + 1])))
        })
    }

    /// The smallest symmetric [`Sector`] that contains the support: range
    /// `r_max`, half-angle `max(|b_min|, |b_max|)`. Configure the tree's
    /// sector with it so that nothing of the table is clipped (the adapter
    /// [`crate::expected::DetectionFootprint`] counts `P_D` only inside the
    /// sector it is given, which keeps the prefilter's promise for any
    /// table). `None` for an all-zero table, or when the half-angle would be
    /// `π` (a [`Sector`] needs `α < π`).
    pub fn bounding_sector(&self) -> Option<Sector> {
        let (_, r1, b0, b1) = self.support()?;
        Sector::new(r1, b0.abs().max(b1.abs())).ok()
    }

    /// This table with the bearings of `mask` (closed intervals `[lo, hi]`,
    /// radians, `lo ≤ hi`, not wrapping through ±π) set to 0 in every range
    /// row. A mask edge strictly inside a bearing bin splits that bin at the
    /// edge first (module docs); edges outside the table are ignored.
    ///
    /// # Errors
    /// [`NiError::InvalidEntry`] naming the interval's index and the bound for
    /// a non-finite bound or `lo > hi`.
    pub fn with_mask(&self, mask: &[(f64, f64)]) -> Result<Self, NiError> {
        for (k, &(lo, hi)) in mask.iter().enumerate() {
            let bad = |what, value, rule| Err(NiError::InvalidEntry { what, index: k, value, rule });
            if !lo.is_finite() {
                return bad("detection mask lower bound", lo, "must be finite");
            }
            if !(hi.is_finite() && hi >= lo) {
                return bad("detection mask upper bound", hi, "must be finite and ≥ the lower bound");
            }
        }
        let old = &self.bearing_edges;
        let (first, last) = (old[0], old[old.len() - 1]);
        let mut edges = old.clone();
        edges.extend(mask.iter().flat_map(|&(lo, hi)| [lo, hi]).filter(|e| *e > first && *e < last));
        edges.sort_by(f64::total_cmp);
        edges.dedup();
        let nb_old = self.bearing_bins();
        let columns: Vec<(usize, bool)> = edges
            .windows(2)
            .map(|w| {
                let mid = 0.5 * (w[0] + w[1]);
                let column = bin(old, mid).unwrap_or(nb_old - 1);
                (column, mask.iter().any(|&(lo, hi)| lo <= mid && mid <= hi))
            })
            .collect();
        let mut values = Vec::with_capacity(self.range_bins() * columns.len());
        for row in self.values.chunks_exact(nb_old) {
            values.extend(columns.iter().map(|&(c, masked)| if masked { 0.0 } else { row[c] }));
        }
        Self::new(self.range_edges.clone(), edges, values)
    }
}

/// The bin of `x` among sorted `edges`: `[e_k, e_{k+1})`, the last bin closed;
/// `None` outside (or NaN).
#[inline]
fn bin(edges: &[f64], x: f64) -> Option<usize> {
    let last = edges.len() - 1;
    if !(x >= edges[0] && x <= edges[last]) {
        return None;
    }
    Some(count_while(edges, |e| *e <= x).clamp(1, last) - 1)
}

/// The length of the prefix of `items` on which the monotone `pred` (true,
/// then false) holds: a branch-free count for short lists (a calibration
/// table's few dozen edges, where it beats a binary search's mispredicted
/// branches), a binary search beyond.
#[inline]
fn count_while<T>(items: &[T], pred: impl Fn(&T) -> bool) -> usize {
    if items.len() <= 32 { items.iter().map(|t| usize::from(pred(t))).sum() } else { items.partition_point(pred) }
}

/// At least two finite, strictly increasing edges within `[lo, hi]`.
fn check_edges(what: &'static str, edges: &[f64], lo: f64, hi: f64, bounds: &'static str) -> Result<(), NiError> {
    if edges.len() < 2 {
        return Err(NiError::SizeMismatch { what, len: edges.len(), expected: 2, rule: "at least 2 edges" });
    }
    for (index, &value) in edges.iter().enumerate() {
        let bad = |rule| Err(NiError::InvalidEntry { what, index, value, rule });
        if !value.is_finite() {
            return bad("must be finite");
        }
        if value < lo || value > hi {
            return bad(bounds);
        }
        if index > 0 && value <= edges[index - 1] {
            return bad("must be strictly above the previous edge");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 512,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x7AB1),
            failure_persistence: None,
            ..proptest::test_runner::Config::default()
        })]

        /// The look-up by `(x, y)` (squared ranges, cross products) is the
        /// polar look-up, away from rounding distance of an edge; for a
        /// narrow table (span ≤ π) and a wide one (the `atan2` fallback).
        #[test]
        fn cartesian_lookup_is_the_polar_lookup(r in 0.0..10.0f64, b in -PI..PI) {
            let narrow = DetectionTable::new(
                vec![0.5, 1.5, 3.0, 8.0], vec![-0.6, -0.2, 0.1, 0.55], (1..=9).map(|k| f64::from(k) / 10.0).collect(),
            ).unwrap();
            let wide = DetectionTable::new(vec![0.0, 2.0, 9.0], vec![-3.0, -1.0, 0.5, 3.1], (1..=6).map(|k| f64::from(k) / 10.0).collect()).unwrap();
            for t in [&narrow, &wide] {
                let near = |edges: &[f64], x: f64| edges.iter().any(|e| (e - x).abs() < 1e-9);
                if near(t.range_edges(), r) || near(t.bearing_edges(), b) {
                    continue;
                }
                let (x, y) = (r * b.cos(), r * b.sin());
                proptest::prop_assert_eq!(t.p_detect_xy(x, y), t.p_detect(r, b), "r {} b {}", r, b);
            }
        }
    }

    #[test]
    fn bins_are_half_open_with_the_last_closed() {
        let e = [0.0, 1.0, 2.0];
        assert_eq!(bin(&e, 0.0), Some(0));
        assert_eq!(bin(&e, 1.0), Some(1));
        assert_eq!(bin(&e, 0.999_999), Some(0));
        assert_eq!(bin(&e, 2.0), Some(1));
        assert_eq!(bin(&e, 2.000_001), None);
        assert_eq!(bin(&e, -1e-300), None);
        assert_eq!(bin(&e, f64::NAN), None);
    }
}
