//! The Monte Carlo heuristic for `P_f` [thesis §3.3.2; docs/MODEL.md "monte_carlo"].
//!
//! 1. **Gate.** If the `ellipse_probability` ellipse of the feature's
//!    Gaussian, `{x : (x−μ)ᵀΣ⁻¹(x−μ) ≤ k}` with `k = χ²₂(ellipse_probability)`
//!    (5.991 for the thesis' 95 %), does not meet the footprint, `P_f = 0`.
//!    The thesis argues the neglected mass is at most `1 − ellipse_probability`
//!    (the mass outside the ellipse), usually much less.
//! 2. **Count.** Otherwise `P_f = (1/n)·#{i : μ + L·z_i ∈ sector}` with
//!    `L·Lᵀ = Σ` ([`Gaussian2::cholesky_psd`], so a singular `Σ` works) and
//!    `z_1 … z_n` a *fixed* set of standard-normal points drawn once at
//!    construction. The thesis' remark that "any weighted discretization of
//!    points across the ellipse could be precomputed" is the licence for the
//!    fixed set: it makes the score a deterministic function of the
//!    hypothesis, cheap (no random numbers in the hot loop), and identical
//!    across threads.
//!
//! ## The point set
//!
//! `rand_pcg::Pcg64` seeded with `seed_from_u64(seed)`; each point is one
//! Box–Muller pair from two consecutive `next_u64` outputs,
//! `u₁ = (⌊x₁/2¹¹⌋ + 1)·2⁻⁵³ ∈ (0, 1]`, `u₂ = ⌊x₂/2¹¹⌋·2⁻⁵³ ∈ [0, 1)`,
//! `z = √(−2 ln u₁)·(cos 2πu₂, sin 2πu₂)`. This is written out here rather
//! than taken from `rand`'s distributions so that the set is value-stable
//! across `rand` releases; a golden test pins it.
//!
//! No antithetic pairing is used: for the indicator of a sector, a pair
//! `(z, −z)` is positively correlated whenever the sector is roughly
//! symmetric about the mean (a feature deep in view), which can *double* the
//! variance per point; the plain set keeps the simple binomial error bound
//! `sd = √(P(1−P)/n)`.
//!
//! ## Cost
//!
//! The count loop is branch-free over structure-of-arrays coordinates
//! (`p = μ + L·z`, then `|p|² ≤ R²` and the angular test
//! `p_x ≥ 0 ∧ p_x² ≥ |p|²·cos²α` for `α ≤ π/2`, `p_x ≥ 0 ∨ p_x² ≤ |p|²·cos²α`
//! otherwise — exactly [`Sector::contains_local`], with no square root or
//! `atan2`). The gate rejects far features with a few flops before any
//! trigonometry: the ellipse lies within the disc of radius `√(k·λ_max)`
//! around `μ`, so if that disc misses the sector so does the ellipse; only
//! features whose disc touches the sector while their mean lies outside it
//! reach the exact ellipse test [`Sector::ellipse_meets`].
//!
//! The swept count ([`MonteCarlo::count_in_footprint`]) runs under a runtime
//! SIMD dispatch (`pulp`, a safe API): compiled for AVX2 as well as for the
//! x86-64 baseline, it takes the AVX2 version where the CPU has it (four
//! `f64` lanes instead of SSE2's two). Every lane does the comparisons of
//! [`Sector::contains_local`] on the same values, and Rust never contracts
//! `a·b + c` into a fused multiply-add, so the count is the same integer on
//! every CPU (`tests/it/swept.rs` checks it against the per-point test, bit for
//! bit, on random cases; docs/PERFORMANCE.md measured
//! −13 % of a baseline NAPS mission's instructions).
//!
//! Measured (criterion, release, x86-64 baseline SSE2, on a shared 2-core
//! machine), sector R = 20 m, α = π/8, covariance `[[1.2, 0.3], [0.3, 0.8]]`:
//! n = 128 with the mean in view ≈ 0.13 µs (the count loop vectorises to
//! ≈ 1 ns per point), n = 1024 ≈ 0.9 µs; beyond range ≈ 4 ns; in range but
//! behind ≈ 8 ns (the half-angle's sine and cosine are stored in the
//! [`Sector`]); mean just outside an edge with the ellipse reaching in (the
//! exact test runs, then the count) ≈ 0.19 µs at n = 128; a near miss that
//! only the exact test rejects ≈ 0.15–0.2 µs.
//!
//! ## The exact ellipse test
//!
//! The gate's last step is [`naps_geometry::Sector::ellipse_meets`], which
//! decides `E ∩ S ≠ ∅` for the ellipse `E = {q ≤ k}` and the closed sector
//! `S` rigorously — the mean in `S`, or the apex in `E`, or the ellipse's
//! boundary curve entering `S`, found by a branch and bound on the curve's
//! own angle, with no minimisation over the arc (its docs hold the proof). It
//! lives in `naps-geometry`; an earlier version there sampled the arc and
//! could miss a thin ellipse crossing it (a case with exact `P = 0.15` was
//! found by the tests of this crate and is kept as a regression test). It
//! answers "meets" when in doubt (tangency to rounding), the conservative
//! side for a gate: it only costs a count.

use crate::{FootprintProbability, NiError};
use naps_geometry::footprint::MAX_SWEEPS;
use naps_geometry::{Footprint, Gaussian2, Sector, Vec2, chi2_quantile};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// The largest point set [`MonteCarlo::new`] accepts (2²⁴ points, 256 MiB).
pub const MAX_POINTS: usize = 1 << 24;

/// The Monte Carlo footprint probability with a fixed standard-normal point set.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarlo {
    /// First coordinates of the standard-normal points.
    zx: Vec<f64>,
    /// Second coordinates.
    zy: Vec<f64>,
    /// `max_i |z_i|`: every mapped point lies within `√λ_max·radius` of the mean.
    radius: f64,
    seed: u64,
    ellipse_probability: f64,
    gate: f64,
}

impl MonteCarlo {
    /// A point set of `n_points` standard-normal points drawn from `Pcg64`
    /// seeded with `seed`, and a gate at the `ellipse_probability` ellipse
    /// (0.95 in the thesis).
    ///
    /// # Errors
    /// [`NiError::CountOutOfRange`] unless `1 ≤ n_points ≤ MAX_POINTS`;
    /// [`NiError::OutOfRange`] unless `0 < ellipse_probability < 1`.
    pub fn new(n_points: usize, seed: u64, ellipse_probability: f64) -> Result<Self, NiError> {
        if !(1..=MAX_POINTS).contains(&n_points) {
            return Err(NiError::CountOutOfRange {
                what: "Monte Carlo point count",
                value: n_points,
                min: 1,
                max: MAX_POINTS,
            });
        }
        if !(ellipse_probability > 0.0 && ellipse_probability < 1.0) {
            return Err(NiError::OutOfRange {
                what: "Monte Carlo gate ellipse probability",
                value: ellipse_probability,
                rule: "must be within (0, 1)",
            });
        }
        let gate = chi2_quantile(2, ellipse_probability)?;
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut zx = Vec::with_capacity(n_points);
        let mut zy = Vec::with_capacity(n_points);
        for _ in 0..n_points {
            let (x, y) = box_muller(&mut rng);
            zx.push(x);
            zy.push(y);
        }
        let radius = zx.iter().zip(&zy).map(|(x, y)| x.hypot(*y)).fold(0.0f64, f64::max);
        Ok(Self { zx, zy, radius, seed, ellipse_probability, gate })
    }

    /// The gate `k = χ²₂(ellipse_probability)` (5.991 for 0.95).
    #[inline]
    pub fn gate(&self) -> f64 {
        self.gate
    }

    /// The number of points `n`.
    #[inline]
    pub fn n_points(&self) -> usize {
        self.zx.len()
    }

    /// The seed the point set was drawn with.
    #[inline]
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The probability of the gate ellipse.
    #[inline]
    pub fn ellipse_probability(&self) -> f64 {
        self.ellipse_probability
    }

    /// The `i`-th standard-normal point `z_i`, if `i < n`.
    #[inline]
    pub fn point(&self, i: usize) -> Option<Vec2> {
        Some(Vec2::new(*self.zx.get(i)?, *self.zy.get(i)?))
    }

    /// The point set as coordinate slices `(z_x, z_y)` (for [`crate::expected`]).
    #[inline]
    pub(crate) fn points(&self) -> (&[f64], &[f64]) {
        (&self.zx, &self.zy)
    }

    /// Whether the gate ellipse of `g` meets the footprint (step 1 of the
    /// module docs). `false` for a Gaussian with non-finite entries.
    pub fn passes_gate(&self, g: &Gaussian2, sector: &Sector) -> bool {
        match self.cheap_gate(g, sector) {
            Gate::Misses => false,
            Gate::Meets => true,
            Gate::Undecided => sector.ellipse_meets(g, self.gate),
        }
    }

    /// The few-flop part of [`MonteCarlo::passes_gate`]: beyond range, mean
    /// in the sector, or beyond both straight edges; [`Gate::Undecided`]
    /// leaves the case to the exact ellipse test.
    fn cheap_gate(&self, g: &Gaussian2, sector: &Sector) -> Gate {
        if !g.is_finite() {
            return Gate::Misses;
        }
        let (mx, my) = (g.mean[0], g.mean[1]);
        let (sxx, sxy, syy) = g.cov_entries();
        let half_trace = 0.5 * (sxx + syy);
        let spread = (0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy).sqrt();
        let reach2 = self.gate * (half_trace + spread).max(0.0);
        let reach = reach2.sqrt();
        let range = sector.range();
        let n2 = mx * mx + my * my;
        // Beyond range: the disc of radius `reach` around μ misses the range circle.
        let far = range + reach;
        if n2 > far * far {
            return Gate::Misses;
        }
        if sector.contains_local(&g.mean) {
            return Gate::Meets;
        }
        // Outside the wedge: distance from μ to the two straight edges.
        let (sh, ch) = (sector.sin_half_angle(), sector.cos_half_angle());
        let in_wedge =
            if ch >= 0.0 { mx >= 0.0 && mx * mx >= n2 * ch * ch } else { mx >= 0.0 || mx * mx <= n2 * ch * ch };
        if !in_wedge {
            let edge_dist2 = |ey: f64| {
                let t = (mx * ch + my * ey).clamp(0.0, range);
                let (dx, dy) = (mx - t * ch, my - t * ey);
                dx * dx + dy * dy
            };
            if edge_dist2(sh).min(edge_dist2(-sh)) > reach2 {
                return Gate::Misses;
            }
        }
        Gate::Undecided
    }

    /// Whether the gate ellipse of `g` (robot frame) meets any sweep's
    /// sector: `any` of [`MonteCarlo::passes_gate`] over the apexes, with
    /// every sweep's cheap test before any exact ellipse test (the same
    /// answer: a disjunction does not depend on the order of its terms).
    fn passes_swept_gate(&self, g: &Gaussian2, footprint: &Footprint) -> bool {
        let sector = footprint.sector();
        let mut undecided = [false; MAX_SWEEPS];
        for (u, a) in undecided.iter_mut().zip(footprint.apexes()) {
            match self.cheap_gate(&shifted(g, a), sector) {
                Gate::Meets => return true,
                Gate::Misses => {}
                Gate::Undecided => *u = true,
            }
        }
        footprint.apexes().iter().zip(undecided).any(|(a, u)| u && sector.ellipse_meets(&shifted(g, a), self.gate))
    }

    /// The number of mapped points `μ + L·z_i` inside the sector, ungated
    /// (0 for a Gaussian with non-finite entries).
    ///
    /// A point is counted exactly when `sector.contains_local(&p)` holds for
    /// `p = (μ_x + L₁₁·z_x, μ_y + (L₂₁·z_x + L₂₂·z_y))` (with `L` from
    /// [`Gaussian2::cholesky_psd`]); the loop replicates that test's
    /// arithmetic operation for operation.
    pub fn count_in_sector(&self, g: &Gaussian2, sector: &Sector) -> usize {
        if !g.is_finite() {
            return 0;
        }
        let l = g.cholesky_psd();
        let (l11, l21, l22) = (l[(0, 0)], l[(1, 0)], l[(1, 1)]);
        let (mx, my) = (g.mean[0], g.mean[1]);
        let range = sector.range();
        let r2max = range * range;
        let ch = sector.cos_half_angle();
        let c2 = ch * ch;
        let mut count = 0usize;
        if ch >= 0.0 {
            for (&x, &y) in self.zx.iter().zip(&self.zy) {
                let px = mx + l11 * x;
                let py = my + (l21 * x + l22 * y);
                let r2 = px * px + py * py;
                let inside = (r2 <= r2max) & (px >= 0.0) & (px * px >= r2 * c2);
                count += usize::from(inside);
            }
        } else {
            for (&x, &y) in self.zx.iter().zip(&self.zy) {
                let px = mx + l11 * x;
                let py = my + (l21 * x + l22 * y);
                let r2 = px * px + py * py;
                let inside = (r2 <= r2max) & ((px >= 0.0) | (px * px <= r2 * c2));
                count += usize::from(inside);
            }
        }
        count
    }
}

impl MonteCarlo {
    /// True only when every point of the set, mapped by `g`, lies inside the
    /// sector — then the count is `n` and the probability exactly 1 — decided
    /// without visiting the points: the mapped points lie within
    /// `√λ_max·max|z_i|` of the mean, so it suffices that this disc is inside
    /// the (convex, for α ≤ π/2) sector, i.e. that the mean's distance to the
    /// arc and to both edge lines exceeds that radius.
    #[inline]
    fn all_points_inside(&self, g: &Gaussian2, sector: &Sector) -> bool {
        let (sh, ch) = (sector.sin_half_angle(), sector.cos_half_angle());
        if ch < 0.0 {
            return false;
        }
        let (mx, my) = (g.mean[0], g.mean[1]);
        let (sxx, sxy, syy) = g.cov_entries();
        let lambda = 0.5 * (sxx + syy) + (0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy).sqrt();
        let reach = lambda.max(0.0).sqrt() * self.radius;
        let to_arc = sector.range() - mx.hypot(my);
        let to_edges = (mx * sh - my * ch).min(mx * sh + my * ch);
        let margin = 1e-9 * (1.0 + sector.range());
        to_arc.min(to_edges) > reach * (1.0 + 1e-9) + margin
    }
}

impl FootprintProbability for MonteCarlo {
    /// 0 when the gate fails, else [`MonteCarlo::count_in_sector`]` / n`.
    #[inline]
    fn probability(&self, g: &Gaussian2, sector: &Sector) -> f64 {
        if !self.passes_gate(g, sector) {
            return 0.0;
        }
        let n = self.zx.len().max(1);
        if self.all_points_inside(g, sector) {
            return 1.0;
        }
        (self.count_in_sector(g, sector) as f64 / n as f64).clamp(0.0, 1.0)
    }

    /// One sector: [`FootprintProbability::probability`]. Several sweeps: 0
    /// when the gate ellipse misses every sweep's sector, 1 when every mapped
    /// point lies in one sweep's sector, else the fraction of mapped points
    /// in any sweep's sector ([`MonteCarlo::count_in_footprint`]).
    fn swept_probability(&self, g: &Gaussian2, footprint: &Footprint) -> f64 {
        if let Some(sector) = footprint.as_single() {
            return self.probability(g, sector);
        }
        if !self.passes_swept_gate(g, footprint) {
            return 0.0;
        }
        let sector = footprint.sector();
        if footprint.apexes().iter().any(|a| self.all_points_inside(&shifted(g, a), sector)) {
            return 1.0;
        }
        let n = self.zx.len().max(1);
        (self.count_in_footprint(g, footprint) as f64 / n as f64).clamp(0.0, 1.0)
    }

    fn negligible_beyond(&self) -> Option<f64> {
        Some(self.gate)
    }

    fn name(&self) -> &str {
        "monte_carlo"
    }
}

impl MonteCarlo {
    /// The number of mapped points `μ + L·z_i` in any sweep's sector of the
    /// footprint, ungated (0 for a Gaussian with non-finite entries). With a
    /// single sector at the origin it is [`MonteCarlo::count_in_sector`].
    ///
    /// A point `p` is counted exactly when `footprint.contains_local(&p)`
    /// holds, with `p` computed as in [`MonteCarlo::count_in_sector`]. The
    /// loop is that test rearranged so that the compiler vectorises it: per
    /// block of [`BLOCK`] points the mapped points are computed once, then
    /// each sweep's sector marks the points it holds (branch-free, the very
    /// operations of [`Sector::contains_local`] on `p − a`), and the marks
    /// are counted. A sweep whose sector no mapped point can reach is left
    /// out: every `L·z_i` is within `‖L‖_F·max|z_i|` of the mean, so a sector
    /// whose apex is farther than its range plus that (and a rounding
    /// margin) from the mean holds none.
    pub fn count_in_footprint(&self, g: &Gaussian2, footprint: &Footprint) -> usize {
        if !g.is_finite() {
            return 0;
        }
        let l = g.cholesky_psd();
        let (l11, l21, l22) = (l[(0, 0)], l[(1, 0)], l[(1, 1)]);
        let (mx, my) = (g.mean[0], g.mean[1]);
        let sector = footprint.sector();
        let range = sector.range();
        let reach = (l11 * l11 + l21 * l21 + l22 * l22).sqrt() * self.radius;
        let mut apexes = [Vec2::zeros(); MAX_SWEEPS];
        let mut n_apexes = 0;
        for a in footprint.apexes() {
            let (dx, dy) = (mx - a[0], my - a[1]);
            let scale = 1.0 + range + mx.abs() + my.abs() + a[0].abs() + a[1].abs();
            let far = range + reach * (1.0 + 1e-9) + 1e-9 * scale;
            if dx * dx + dy * dy <= far * far {
                apexes[n_apexes] = *a;
                n_apexes += 1;
            }
        }
        let apexes = &apexes[..n_apexes];
        if apexes.is_empty() {
            return 0;
        }
        let r2max = range * range;
        let ch = sector.cos_half_angle();
        let c2 = ch * ch;
        let (zx, zy) = (&self.zx[..], &self.zy[..]);
        let blocks = BlockCount { zx, zy, mean: (mx, my), l: (l11, l21, l22), apexes, r2max, c2, convex: ch >= 0.0 };
        // The widest vectors the CPU has (AVX2 on x86-64 where present, else
        // the baseline's SSE2); the same IEEE operations in every lane and no
        // fused multiply-add (Rust never contracts `a * b + c`), so the same count.
        pulp::Arch::new().dispatch(blocks) as usize
    }
}

/// The block loop of [`MonteCarlo::count_in_footprint`], inlined into the
/// SIMD dispatch so that it is compiled for each instruction set.
struct BlockCount<'a> {
    zx: &'a [f64],
    zy: &'a [f64],
    mean: (f64, f64),
    l: (f64, f64, f64),
    apexes: &'a [Vec2],
    r2max: f64,
    c2: f64,
    convex: bool,
}

impl pulp::WithSimd for BlockCount<'_> {
    type Output = u64;

    // Every call below is `inline(always)`, so the whole loop is compiled
    // inside the dispatcher's `#[target_feature]` function.
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> u64 {
        let ((mx, my), (l11, l21, l22)) = (self.mean, self.l);
        let (mut px, mut py, mut hit) = ([0.0f64; BLOCK], [0.0f64; BLOCK], [0u64; BLOCK]);
        let mut count = 0u64;
        for (zx, zy) in self.zx.chunks(BLOCK).zip(self.zy.chunks(BLOCK)) {
            // A short last block is padded with NaN, which no sector holds.
            px.fill(f64::NAN);
            py.fill(f64::NAN);
            for (i, (&zx, &zy)) in zx.iter().zip(zy).enumerate() {
                px[i] = mx + l11 * zx;
                py[i] = my + (l21 * zx + l22 * zy);
            }
            hit.fill(0);
            for a in self.apexes {
                mark_in_sector(&mut hit, &px, &py, a, self.r2max, self.c2, self.convex);
            }
            count += hit.iter().sum::<u64>();
        }
        count
    }
}

/// Sets `hit[i]` to 1 where `(px[i], py[i]) − a` lies in the sector of
/// range² `r2max` and `cos²α = c2` (`convex`: `α ≤ π/2`): the operations of
/// [`Sector::contains_local`], branch-free over a fixed-size block.
// `!(r2 > r2max)` on purpose: the very comparison of `Sector::contains_local`
// (NaN included), so the counts stay bit for bit.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[inline(always)]
fn mark_in_sector(
    hit: &mut [u64; BLOCK],
    px: &[f64; BLOCK],
    py: &[f64; BLOCK],
    a: &Vec2,
    r2max: f64,
    c2: f64,
    convex: bool,
) {
    let (ax, ay) = (a[0], a[1]);
    if convex {
        for i in 0..BLOCK {
            let (qx, qy) = (px[i] - ax, py[i] - ay);
            let r2 = qx * qx + qy * qy;
            hit[i] |= u64::from(!(r2 > r2max)) & u64::from(qx >= 0.0) & u64::from(qx * qx >= r2 * c2);
        }
    } else {
        for i in 0..BLOCK {
            let (qx, qy) = (px[i] - ax, py[i] - ay);
            let r2 = qx * qx + qy * qy;
            hit[i] |= u64::from(!(r2 > r2max)) & (u64::from(qx >= 0.0) | u64::from(qx * qx <= r2 * c2));
        }
    }
}

/// Points per block of [`MonteCarlo::count_in_footprint`] (the baseline's
/// whole set: 128).
const BLOCK: usize = 128;

/// What the few-flop part of the gate decided.
enum Gate {
    Misses,
    Meets,
    Undecided,
}

/// `g` seen from apex `a`: the mean moved by `−a`.
#[inline]
fn shifted(g: &Gaussian2, a: &Vec2) -> Gaussian2 {
    Gaussian2::new_unchecked(g.mean - a, g.cov)
}

/// One standard-normal point by Box–Muller from two `u64` draws (module docs).
#[inline]
fn box_muller(rng: &mut Pcg64) -> (f64, f64) {
    const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
    let u1 = ((rng.next_u64() >> 11) + 1) as f64 * SCALE;
    let u2 = (rng.next_u64() >> 11) as f64 * SCALE;
    let r = (-2.0 * u1.ln()).sqrt();
    let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
    (r * c, r * s)
}
