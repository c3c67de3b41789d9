//! The reference `P_f` over a swept footprint: the Gaussian mass of the
//! union of the sweeps' sectors, by quadrature to an absolute tolerance
//! (docs/MODEL.md, "swept footprint").
//!
//! Every sweep looks along the robot's x-axis, so each sector is convex in
//! `x` for a fixed `y`: at height `η = y − a_y` above its apex `a` a sector
//! of range `R` and half-angle `α` holds the `x` with
//!
//! ```text
//! a_x + max(−√(R² − η²), |η|·cot α)  ≤  x  ≤  a_x + √(R² − η²),      |η| ≤ R
//! ```
//!
//! (`|η|·cot α` is the edge line, `√(R² − η²)` the arc; for `α ≤ π/2` the
//! slice is empty beyond `|η| = R·sin α`). The union's slice is the union of
//! these `k` intervals, merged after sorting. With the feature's Gaussian
//! written as `y ~ N(μ_y, σ_yy)` and `x | y ~ N(m(y), s²)`,
//! `m(y) = μ_x + (σ_xy/σ_yy)(y − μ_y)`, `s² = det Σ/σ_yy`,
//!
//! ```text
//! P = ∫ N(y; μ_y, σ_yy) · Σ_j [Φ((hi_j − m)/s) − Φ((lo_j − m)/s)] dy
//! ```
//!
//! — one dimension of quadrature, the other in closed form (`erf`). The `y`
//! range is clipped to `μ_y ± 10σ_y` (the mass outside is below 2·10⁻²³) and
//! cut at every kink of the slice — each apex's `a_y`, `a_y ± R·sin α`,
//! `a_y ± R`, and the `y` of every crossing of two sweeps' boundaries, where
//! the merged slice changes (a kink inside a piece fools the Gauss–Kronrod
//! error estimate) — and at `μ_y + σ_y·{0, ±½, ±1, ±2, ±4, ±8}`. Where the
//! conditional-mean line `x = m(y)` crosses a boundary `x = b(y)` at `y*`,
//! the conditional mass steps as `Φ((y − y*)/w)`, `w = s/|b′ − m′|`; when the
//! piece around `y*` is longer than `64w` the step could fall between all
//! its nodes (a Gaussian thin in `x` at an apex is such a spike), so it is
//! also cut at `y*` and `y* ± w·{1, 2, 4, 8}`. Then the pieces are refined by
//! the same global adaptive Gauss–Kronrod as [`crate::exact`]. A singular `Σ` is
//! regularised as there (`Σ + ε·I`, `ε = (10⁻⁴·max(tol, 10⁻⁶)·ℓ)²`).
//!
//! This is an independent method from [`crate::exact::Exact`]'s polar
//! quadrature: on a single sector the two agree to their tolerances, which
//! the tests check, and that is what makes either a reference.

use crate::exact::{Exact, ExactEstimate, FAR_LEVEL, checked_entries, diff_of_products, erf_diff, integrate_adaptive};
use crate::{FootprintProbability, NiError};
use naps_geometry::Sector;
use naps_geometry::{Footprint, Gaussian2};
use std::f64::consts::{FRAC_PI_2, PI, SQRT_2};

/// The exact method as a [`FootprintProbability`]: here, beside the union
/// quadrature its swept footprints need, so that `exact.rs` (one sector)
/// depends on nothing of this module and this module on `exact.rs` only.
impl FootprintProbability for Exact {
    /// [`Exact::estimate`]'s value; an invalid Gaussian gives 0.
    fn probability(&self, g: &Gaussian2, sector: &Sector) -> f64 {
        self.estimate(g, sector).map_or(0.0, |e| e.value)
    }

    /// 0 when the [`FAR_LEVEL`] ellipse misses the footprint; else
    /// [`Exact::estimate`] for one sector, [`union_estimate`]
    /// for several sweeps.
    fn swept_probability(&self, g: &Gaussian2, footprint: &Footprint) -> f64 {
        if !footprint.ellipse_meets(g, FAR_LEVEL) {
            return 0.0;
        }
        match footprint.as_single() {
            Some(sector) => self.probability(g, sector),
            None => union_estimate(self, g, footprint).map_or(0.0, |e| e.value),
        }
    }

    fn negligible_beyond(&self) -> Option<f64> {
        Some(FAR_LEVEL)
    }

    fn name(&self) -> &str {
        "exact"
    }
}

/// The Gaussian mass of the footprint's union of sectors to absolute
/// tolerance `exact.tolerance` (clamped as [`Exact::effective_tolerance`]).
///
/// # Errors
/// [`NiError::InvalidGaussian`] as [`Exact::estimate`].
pub fn union_estimate(exact: &Exact, g: &Gaussian2, footprint: &Footprint) -> Result<ExactEstimate, NiError> {
    let (sxx, sxy, syy, _) = checked_entries(g)?;
    let tol = exact.effective_tolerance();
    let sector = footprint.sector();
    let (range, alpha) = (sector.range(), sector.half_angle());
    let apexes = footprint.apexes();
    let (mx, my) = (g.mean[0], g.mean[1]);
    let reach = apexes.iter().map(|a| a.norm()).fold(0.0, f64::max);
    let ell = range + reach + mx.hypot(my);
    let delta = 1e-4 * tol.max(1e-6) * ell;
    let eps = (delta * delta).max(f64::MIN_POSITIVE);
    let (sxx, syy) = (sxx.max(0.0) + eps, syy.max(0.0) + eps);
    let det = diff_of_products(sxx, syy, sxy, sxy).max(eps * eps);
    let sy = syy.sqrt();
    let slope = sxy / syy;
    let s = (det / syy).sqrt();
    let half_height = if alpha < FRAC_PI_2 { range * alpha.sin() } else { range };
    let y_lo = apexes.iter().map(|a| a[1]).fold(f64::INFINITY, f64::min) - half_height;
    let y_hi = apexes.iter().map(|a| a[1]).fold(f64::NEG_INFINITY, f64::max) + half_height;
    let (lo, hi) = (y_lo.max(my - 10.0 * sy), y_hi.min(my + 10.0 * sy));
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        return Ok(ExactEstimate { value: 0.0, error: 0.0, intervals: 0, converged: true });
    }
    let cot = alpha.cos() / alpha.sin();
    let slice = Slice { apexes, range, cot, mx, my, slope, s, sy };
    let mut cuts = vec![lo, hi];
    for a in apexes {
        for c in [a[1], a[1] - range * alpha.sin(), a[1] + range * alpha.sin(), a[1] - range, a[1] + range] {
            cuts.push(c);
        }
    }
    for k in [0.0, 0.5, -0.5, 1.0, -1.0, 2.0, -2.0, 4.0, -4.0, 8.0, -8.0] {
        cuts.push(my + k * sy);
    }
    let steps = boundary_cuts(apexes, range, alpha, (mx - slope * my, slope), s, (lo, hi), &mut cuts);
    cuts.retain(|c| *c >= lo && *c <= hi);
    cuts.sort_by(f64::total_cmp);
    // A step of width w at y* in a piece much longer than w can fall between
    // every node: cut at y* and at y* ± w·{1, 2, 4, 8} (Φ((y − y*)/w) is flat to
    // 10⁻¹⁵ beyond 8w). GK15's outermost nodes sit 0.4 % of a piece from its
    // ends, so pieces shorter than 64w see the step, and the bisection resolves it.
    let mut ladders = Vec::new();
    for (y, w) in steps {
        let next = cuts.partition_point(|c| *c < y);
        let before = if next > 0 { y - cuts[next - 1] } else { 0.0 };
        let after = cuts.get(next).map_or(0.0, |c| c - y);
        if before.max(after) > 64.0 * w {
            ladders.push(y);
            for k in [1.0, 2.0, 4.0, 8.0] {
                ladders.extend([y - k * w, y + k * w]);
            }
        }
    }
    ladders.retain(|c| *c >= lo && *c <= hi);
    cuts.extend(ladders);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup_by(|b, a| *b - *a <= 4.0 * f64::EPSILON * (1.0 + a.abs()));
    let (value, error, intervals, converged) = integrate_adaptive(|y| slice.eval(y), &cuts, tol);
    Ok(ExactEstimate {
        value: if value.is_nan() { 0.0 } else { value.clamp(0.0, 1.0) },
        error,
        intervals,
        converged: converged && error <= tol,
    })
}

/// Pushes onto `cuts` the `y` of every crossing of two boundary pieces (edge
/// segments and arcs) of the sweeps: there the merged slice changes and the
/// integrand has a kink, which the Gauss–Kronrod error estimate does not see
/// reliably. Returns the steps `(y*, w)`: where the conditional-mean line
/// `x = p + q·y` crosses a boundary piece `x = b(y)` the conditional mass
/// steps as `Φ((y − y*)/w)`, `w = s/|b′ − q|` (a Gaussian thin in `x` at an
/// apex makes this a spike of width `s·tan α`).
fn boundary_cuts(
    apexes: &[naps_geometry::Vec2],
    range: f64,
    alpha: f64,
    mean_line: (f64, f64),
    s: f64,
    (lo, hi): (f64, f64),
    cuts: &mut Vec<f64>,
) -> Vec<(f64, f64)> {
    let (sa, ca) = alpha.sin_cos();
    let cot = ca / sa;
    let slack = 1e-9;
    // A boundary piece: an edge segment {a + t·(cos α, ±sin α), 0 ≤ t ≤ R} as the
    // line x = p + q·y, or the arc of the circle about `a` with |bearing| ≤ α.
    #[derive(Clone, Copy)]
    enum Piece {
        Edge { a: naps_geometry::Vec2, sign: f64 },
        Arc { a: naps_geometry::Vec2 },
    }
    let on = |piece: &Piece, x: f64, y: f64| match *piece {
        Piece::Edge { a, sign } => {
            let t = (y - a[1]) / (sign * sa);
            t >= -slack * range && t <= range * (1.0 + slack)
        }
        Piece::Arc { a } => (y - a[1]).atan2(x - a[0]).abs() <= alpha + slack,
    };
    let line = |piece: &Piece| match *piece {
        Piece::Edge { a, sign } => Some((a[0] - sign * a[1] * cot, sign * cot)),
        Piece::Arc { .. } => None,
    };
    // The points where the line x = p + q·y meets the circle of radius R about `a`.
    let line_circle = |(p, q): (f64, f64), a: naps_geometry::Vec2| {
        let (u, v) = (p - a[0], a[1]);
        // (u + q·y)² + (y − v)² = R²  ⇔  (1 + q²)y² + 2(qu − v)y + u² + v² − R² = 0.
        let (qa, qb, qc) = (1.0 + q * q, q * u - v, u * u + v * v - range * range);
        let disc = qb * qb - qa * qc;
        if disc.is_nan() || disc < 0.0 {
            return [None, None];
        }
        let root = disc.sqrt();
        [(-qb - root) / qa, (-qb + root) / qa].map(|y| Some((p + q * y, y)))
    };
    let pieces: Vec<Piece> = apexes
        .iter()
        .flat_map(|&a| [Piece::Edge { a, sign: 1.0 }, Piece::Edge { a, sign: -1.0 }, Piece::Arc { a }])
        .collect();
    let mut points: Vec<(f64, f64)> = Vec::new();
    for (i, p1) in pieces.iter().enumerate() {
        for p2 in &pieces[i + 1..] {
            points.clear();
            match (*p1, *p2, line(p1), line(p2)) {
                (_, _, Some((a1, b1)), Some((a2, b2))) if b1 != b2 => {
                    let y = (a2 - a1) / (b1 - b2);
                    points.push((a1 + b1 * y, y));
                }
                (_, Piece::Arc { a }, Some(l), None) | (Piece::Arc { a }, _, None, Some(l)) => {
                    points.extend(line_circle(l, a).into_iter().flatten());
                }
                (Piece::Arc { a: c1 }, Piece::Arc { a: c2 }, None, None) => {
                    let d = c2 - c1;
                    let dist = d.norm();
                    if dist > 0.0 && dist <= 2.0 * range {
                        let h = ((range - 0.5 * dist) * (range + 0.5 * dist)).sqrt();
                        let mid = (c1 + c2) * 0.5;
                        let (ux, uy) = (d[0] / dist, d[1] / dist);
                        points.push((mid[0] - h * uy, mid[1] + h * ux));
                        points.push((mid[0] + h * uy, mid[1] - h * ux));
                    }
                }
                _ => {}
            }
            for &(x, y) in &points {
                if y.is_finite() && on(p1, x, y) && on(p2, x, y) {
                    cuts.push(y);
                }
            }
        }
    }
    // The conditional mean's crossings and the widths of its steps there.
    let span = hi - lo;
    let (pm, qm) = mean_line;
    let mut steps = Vec::new();
    for piece in &pieces {
        points.clear();
        let mut slopes = [0.0f64; 2];
        match (*piece, line(piece)) {
            (_, Some((p, q))) if q != qm => {
                let y = (pm - p) / (q - qm);
                points.push((p + q * y, y));
                slopes[0] = q;
            }
            (Piece::Arc { a }, None) => {
                for (k, pt) in line_circle(mean_line, a).into_iter().flatten().enumerate() {
                    points.push(pt);
                    // On the circle dx/dy = −(y − a_y)/(x − a_x).
                    slopes[k] = -(pt.1 - a[1]) / (pt.0 - a[0]);
                }
            }
            _ => {}
        }
        for (&(x, y), &b) in points.iter().zip(&slopes) {
            if !(y.is_finite() && y > lo && y < hi && on(piece, x, y)) {
                continue;
            }
            let w = s / (b - qm).abs();
            steps.push((y, if w.is_nan() { span } else { w.max(1e-12 * span) }));
        }
    }
    steps
}

/// The integrand: the density of `y` times the conditional mass of the slice.
struct Slice<'a> {
    apexes: &'a [naps_geometry::Vec2],
    range: f64,
    cot: f64,
    mx: f64,
    my: f64,
    slope: f64,
    s: f64,
    sy: f64,
}

impl Slice<'_> {
    fn eval(&self, y: f64) -> f64 {
        let t = (y - self.my) / self.sy;
        let density = (-0.5 * t * t).exp() / (self.sy * (2.0 * PI).sqrt());
        if density == 0.0 {
            return 0.0;
        }
        let mut intervals: [(f64, f64); naps_geometry::footprint::MAX_SWEEPS] =
            [(0.0, 0.0); naps_geometry::footprint::MAX_SWEEPS];
        let mut n = 0;
        for a in self.apexes {
            let eta = y - a[1];
            if eta.abs() > self.range {
                continue;
            }
            let arc = ((self.range - eta.abs()) * (self.range + eta.abs())).sqrt();
            let lo = (-arc).max(eta.abs() * self.cot);
            if lo <= arc {
                intervals[n] = (a[0] + lo, a[0] + arc);
                n += 1;
            }
        }
        let intervals = &mut intervals[..n];
        intervals.sort_by(|p, q| p.0.total_cmp(&q.0));
        let m = self.mx + self.slope * (y - self.my);
        let w = 1.0 / (self.s * SQRT_2);
        let mut mass = 0.0;
        let mut current: Option<(f64, f64)> = None;
        for &(a, b) in intervals.iter() {
            current = match current {
                Some((c0, c1)) if a <= c1 => Some((c0, c1.max(b))),
                Some((c0, c1)) => {
                    mass += 0.5 * erf_diff((c0 - m) * w, (c1 - m) * w);
                    Some((a, b))
                }
                None => Some((a, b)),
            };
        }
        if let Some((c0, c1)) = current {
            mass += 0.5 * erf_diff((c0 - m) * w, (c1 - m) * w);
        }
        density * mass.max(0.0)
    }
}
