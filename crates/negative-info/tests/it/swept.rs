//! `P_f` over a swept footprint — the Gaussian mass of the union of the
//! sweeps' sectors — against independent references:
//!
//! 1. on one sector at the robot, the y-slice quadrature
//!    [`union_estimate`] against the polar quadrature [`Exact::estimate`];
//! 2. on 2–6 sweeps, against an x-slice quadrature written here (the
//!    library slices in y): composite Gauss–Legendre in x, the y-integral of
//!    the conditional Gaussian over the union's x-slice in closed form;
//! 3. the union's mass lies between the largest sweep's and the sum of all,
//!    and grows with every sweep added;
//! 4. Monte Carlo against the exact union, and its shortcuts against its
//!    plain count; the scan grid records the union once per measurement.
#![allow(clippy::unwrap_used)]

use crate::common;
use common::{fixed, rotated_cov};

use naps_geometry::footprint::{Footprint, MAX_SWEEPS};
use naps_geometry::{Gaussian2, Mat2, Pose2, Sector, Vec2, chi2_quantile};
use naps_negative_info::swept::union_estimate;
use naps_negative_info::{Exact, FootprintProbability, MonteCarlo, ScanGrid};
use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use statrs::function::erf::erfc;
use std::cell::Cell;
use std::f64::consts::{FRAC_PI_2, PI, SQRT_2};

/// The Gaussian of the feature relative to the apex `a` (the sweep's own frame).
fn shifted(g: &Gaussian2, a: &Vec2) -> Gaussian2 {
    Gaussian2::new_unchecked(g.mean - a, g.cov)
}

/// A sector of range 1–50 m and half-angle 0.05–3.0 rad.
fn sector() -> impl Strategy<Value = Sector> {
    (1.0..50.0f64, 0.05..3.0f64).prop_map(|(r, a)| Sector::new(r, a).unwrap())
}

/// `k` sweeps of `s` (k in `sweeps`): evenly along a step of up to 1.5 R, or
/// at arbitrary apexes behind and beside the robot (overlapping or not).
fn sweeps_of(s: Sector, sweeps: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Footprint> {
    let r = s.range();
    let along = (0.0..1.5 * r, sweeps.clone()).prop_map(move |(adv, k)| Footprint::along_step(s, adv, k));
    let free = proptest::collection::vec((-1.5 * r..0.3 * r, -0.5 * r..0.5 * r), sweeps).prop_map(move |a| {
        let apexes: Vec<Vec2> = a.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
        Footprint::swept(s, &apexes).unwrap()
    });
    prop_oneof![along, free]
}

/// A footprint of `sweeps` sweeps with a Gaussian whose mean is within 2R
/// of a random sweep's apex at any bearing (or exactly at that apex), with
/// standard deviations log-uniform in `[10^lo, 10^hi]` m and any orientation.
fn case(sweeps: std::ops::RangeInclusive<usize>, lo: f64, hi: f64) -> impl Strategy<Value = (Gaussian2, Footprint)> {
    sector().prop_flat_map(move |s| {
        let r = s.range();
        (sweeps_of(s, sweeps.clone()), 0usize..MAX_SWEEPS, prop_oneof![1 => Just(0.0), 4 => 0.0..2.0 * r], -PI..PI)
            .prop_flat_map(move |(fp, which, rho, bearing)| {
                let a = fp.apexes()[which % fp.apexes().len()];
                let mean = a + Vec2::new(rho * bearing.cos(), rho * bearing.sin());
                (lo..hi, lo..hi, 0.0..PI).prop_map(move |(l1, l2, theta)| {
                    let g = Gaussian2::new_unchecked(mean, rotated_cov(10f64.powf(l1), 10f64.powf(l2), theta));
                    (g, fp)
                })
            })
    })
}

proptest! {
    #![proptest_config(fixed(2048, 0x5EC7))]

    /// (1) One sector at the robot: the y-slice union quadrature and the
    /// polar quadrature are independent methods for the same integral.
    ///
    /// Tolerance: each claims its absolute tolerance τ = 1e-8, so they agree
    /// to 2τ — up to their different regularisations of a thin `Σ`, `Σ + εI`
    /// with `ε = (10⁻¹⁰·ℓ)²`, `ℓ = max(R, |μ|)` (polar) or `R + |μ|` (slices).
    /// `|∂P/∂ε| = |½∫_S N·((x−μ)ᵀΣ⁻²(x−μ) − tr Σ⁻¹)| ≤ tr Σ⁻¹ ≤ 2/λ_min`, so the
    /// regularisations differ by at most `2·ε_slices/λ_min` (≤ 5e-10 here:
    /// σ ≥ 10⁻³ m, ℓ ≤ 150 m). Means at the apex, in, at the edges and
    /// outside; σ from 1 mm to 20 m on each axis (axis ratio to 2·10⁻⁴).
    #[test]
    fn union_of_one_sector_is_the_polar_quadrature((g, fp) in case(1..=1, -3.0, 1.301)) {
        let s = *fp.sector();
        let fp = Footprint::single(s);
        let tol = 1e-8;
        let exact = Exact::new(tol).unwrap();
        let polar = exact.estimate(&g, &s).unwrap();
        let slices = union_estimate(&exact, &g, &fp).unwrap();
        prop_assert!(polar.converged && slices.converged, "polar {polar:?} slices {slices:?} for {g:?} {s:?}");
        let l_min = g.min_eigenvalue();
        let ell = s.range() + g.mean.norm();
        let regularisation = 2.0 * (1e-10 * ell).powi(2) / l_min;
        let diff = (polar.value - slices.value).abs();
        prop_assert!(diff <= 2.0 * tol + regularisation,
            "polar {} vs slices {} (|diff| {diff:e}) for {g:?} {s:?}", polar.value, slices.value);
        // Through the trait: the exact method's far gate drops at most e^{−FAR/2} = 1e-12.
        let via_trait = exact.swept_probability(&g, &fp);
        prop_assert!(via_trait == polar.value || (via_trait == 0.0 && polar.value <= tol + 1e-12));
    }
}

// ---------------------------------------------------------------- (2) x-slices

/// 8-point Gauss–Legendre nodes (positive half) and weights on [−1, 1].
#[allow(clippy::excessive_precision)]
const GL_X: [f64; 4] =
    [0.183_434_642_495_649_8, 0.525_532_409_916_329_0, 0.796_666_477_413_626_7, 0.960_289_856_497_536_3];
#[allow(clippy::excessive_precision)]
const GL_W: [f64; 4] =
    [0.362_683_783_378_362_0, 0.313_706_645_877_887_3, 0.222_381_034_453_374_5, 0.101_228_536_290_376_3];

fn gauss_legendre(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    GL_X.iter().zip(&GL_W).map(|(&x, &w)| w * (f(c - h * x) + f(c + h * x))).sum::<f64>() * h
}

/// The 8-point rule is exact for polynomials of degree ≤ 15 (pins the constants).
#[test]
fn gauss_legendre_constants_are_exact_on_polynomials() {
    for k in 0..=15_i32 {
        let exact = if k % 2 == 0 { 2.0 / f64::from(k + 1) } else { 0.0 };
        let q = gauss_legendre(&|x: f64| x.powi(k), -1.0, 1.0);
        assert!((q - exact).abs() < 1e-14, "degree {k}: {q} vs {exact}");
    }
    assert!((gauss_legendre(&|x: f64| x.powi(16), -1.0, 1.0) - 2.0 / 17.0).abs() > 1e-6);
}

/// The y-intervals of the sector at apex `a` at abscissa `x` (at most two).
fn x_slice(s: &Sector, a: &Vec2, x: f64, out: &mut Vec<(f64, f64)>) {
    let (r, alpha) = (s.range(), s.half_angle());
    let xi = x - a[0];
    if xi.abs() > r {
        return;
    }
    let arc = ((r - xi.abs()) * (r + xi.abs())).sqrt();
    if alpha <= FRAC_PI_2 {
        // Bearing ≤ α < π/2: ahead of the apex, below both the edge line and the arc.
        if xi >= 0.0 {
            let h = (xi * alpha.tan()).min(arc);
            out.push((a[1] - h, a[1] + h));
        }
    } else if xi >= 0.0 {
        out.push((a[1] - arc, a[1] + arc));
    } else {
        // Behind the apex: bearings π − atan(|η|/|ξ|) ≤ α, i.e. |η| ≥ |ξ|·tan(π − α).
        let t = -xi * (PI - alpha).tan();
        if t <= arc {
            out.push((a[1] - arc, a[1] - t));
            out.push((a[1] + t, a[1] + arc));
        }
    }
}

/// Every point where a boundary piece of one sweep crosses one of another:
/// there the merged slice changes and the integrand has a kink at an
/// abscissa no fixed panel knows. Pieces in parametric form: the edges
/// `a + t·(cos α, ±sin α)`, `t ∈ [0, R]`, and the arc `a + R·(cos b, sin b)`,
/// `|b| ≤ α`; segment × segment by a 2×2 solve, segment × arc by the
/// quadratic in `t`, arc × arc by the law of cosines.
fn boundary_crossings(s: &Sector, apexes: &[Vec2]) -> Vec<Vec2> {
    let (r, alpha) = (s.range(), s.half_angle());
    let edges = [Vec2::new(alpha.cos(), alpha.sin()), Vec2::new(alpha.cos(), -alpha.sin())];
    let on_arc = |c: &Vec2, p: &Vec2| {
        let d = p - c;
        d[1].atan2(d[0]).abs() <= alpha + 1e-12
    };
    let in_t = |t: f64| (-1e-12 * r..=r * (1.0 + 1e-12)).contains(&t);
    let mut out = Vec::new();
    for (i, a) in apexes.iter().enumerate() {
        for b in &apexes[i + 1..] {
            for (ea, eb) in edges.iter().flat_map(|ea| edges.iter().map(move |eb| (ea, eb))) {
                // a + t·ea = b + u·eb.
                let det = -ea[0] * eb[1] + ea[1] * eb[0];
                if det != 0.0 {
                    let d = b - a;
                    let t = (-d[0] * eb[1] + d[1] * eb[0]) / det;
                    let u = (ea[0] * d[1] - ea[1] * d[0]) / det;
                    if in_t(t) && in_t(u) {
                        out.push(a + ea * t);
                    }
                }
            }
            for (start, e, centre) in edges.iter().flat_map(|e| [(a, e, b), (b, e, a)]) {
                // |start + t·e − centre|² = R²: t² + 2t·e·w + |w|² − R² = 0, w = start − centre.
                let w = start - centre;
                let (half_b, c) = (e.dot(&w), w.norm_squared() - r * r);
                let disc = half_b * half_b - c;
                if disc >= 0.0 {
                    for t in [-half_b - disc.sqrt(), -half_b + disc.sqrt()] {
                        let p = start + e * t;
                        if in_t(t) && on_arc(centre, &p) {
                            out.push(p);
                        }
                    }
                }
            }
            let d = b - a;
            let dist = d.norm();
            if dist > 0.0 && dist <= 2.0 * r {
                let (phi, beta) = (d[1].atan2(d[0]), (0.5 * dist / r).acos());
                for ang in [phi - beta, phi + beta] {
                    let p = a + Vec2::new(r * ang.cos(), r * ang.sin());
                    if on_arc(a, &p) && on_arc(b, &p) {
                        out.push(p);
                    }
                }
            }
        }
    }
    out
}

/// `Φ(b) − Φ(a)`, `a ≤ b`.
fn normal_mass(a: f64, b: f64) -> f64 {
    0.5 * (erfc(-b / SQRT_2) - erfc(-a / SQRT_2))
}

/// The union's mass by slicing in x: `∫ N(x; μ_x, σ_xx)·Σ_j [Φ((hi_j − m)/s) − Φ((lo_j − m)/s)] dx`
/// with `y | x ~ N(m(x), s²)`, the intervals merged, by 8-point
/// Gauss–Legendre on about `panels·refine` panels, cut at the kinks of the
/// slice: each apex's `a_x`, `a_x + R·cos α`, `a_x ± R`, and the abscissae of
/// the crossings of different sweeps' boundaries ([`boundary_crossings`]).
fn x_slice_reference(g: &Gaussian2, fp: &Footprint, panels: usize, refine: usize) -> f64 {
    let (sxx, sxy, syy) = (g.cov[(0, 0)], 0.5 * (g.cov[(0, 1)] + g.cov[(1, 0)]), g.cov[(1, 1)]);
    let (mx, my) = (g.mean[0], g.mean[1]);
    let sx = sxx.sqrt();
    let slope = sxy / sxx;
    let s_cond = ((sxx * syy - sxy * sxy) / sxx).sqrt();
    let s = fp.sector();
    let r = s.range();
    let behind = if s.half_angle() > FRAC_PI_2 { r } else { 0.0 };
    let lo = fp.apexes().iter().map(|a| a[0] - behind).fold(f64::INFINITY, f64::min).max(mx - 12.0 * sx);
    let hi = fp.apexes().iter().map(|a| a[0] + r).fold(f64::NEG_INFINITY, f64::max).min(mx + 12.0 * sx);
    if lo >= hi {
        return 0.0;
    }
    let mut kinks = Vec::new();
    for a in fp.apexes() {
        kinks.extend([a[0], a[0] + r * s.half_angle().cos(), a[0] + r, a[0] - r]);
    }
    kinks.extend(boundary_crossings(s, fp.apexes()).iter().map(|p| p[0]));
    kinks.retain(|c| *c > lo && *c < hi);
    kinks.push(lo);
    kinks.push(hi);
    kinks.sort_by(f64::total_cmp);
    let integrand = |x: f64| {
        let mut iv = Vec::with_capacity(2 * fp.apexes().len());
        for a in fp.apexes() {
            x_slice(s, a, x, &mut iv);
        }
        iv.sort_by(|p, q| p.0.total_cmp(&q.0));
        let m = my + slope * (x - mx);
        let mut mass = 0.0;
        let mut cur: Option<(f64, f64)> = None;
        for (a, b) in iv {
            cur = match cur {
                Some((c0, c1)) if a <= c1 => Some((c0, c1.max(b))),
                Some((c0, c1)) => {
                    mass += normal_mass((c0 - m) / s_cond, (c1 - m) / s_cond);
                    Some((a, b))
                }
                None => Some((a, b)),
            };
        }
        if let Some((c0, c1)) = cur {
            mass += normal_mass((c0 - m) / s_cond, (c1 - m) / s_cond);
        }
        let t = (x - mx) / sx;
        (-0.5 * t * t).exp() / (sx * (2.0 * PI).sqrt()) * mass
    };
    // Each piece between kinks, mapped by the smoothstep x = x₀ + L·t²(3 − 2t)
    // (dx/dt = 6L·t(1 − t)), which turns a square-root end `√(x₁ − x)` into a
    // smooth `∝ (1 − t)`; then ⌈N·L/span⌉·refine equal panels in t: doubling
    // `refine` halves every panel (nested rules).
    let mut total = 0.0;
    for w in kinks.windows(2) {
        let (x0, len) = (w[0], w[1] - w[0]);
        let mapped = |t: f64| integrand(x0 + len * t * t * (3.0 - 2.0 * t)) * 6.0 * len * t * (1.0 - t);
        let m = ((panels as f64 * len / (hi - lo)).ceil() as usize).max(1) * refine;
        total += (0..m).map(|i| gauss_legendre(&mapped, i as f64 / m as f64, (i + 1) as f64 / m as f64)).sum::<f64>();
    }
    total
}

/// (2) 2–6 sweeps against the x-slice reference.
///
/// Tolerance: the reference's integrand in x is smooth between its kinks,
/// which are all piece ends, and the smoothstep map removes the square-root
/// ends at `a_x ± R`, so each piece's integrand is smooth and the nested
/// composite rules converge fast (8-point Gauss–Legendre: error ∝ h¹⁶): the
/// error of `Q_{2N}` is far below `|Q_N − Q_{2N}|`. We allow twice that
/// estimate, plus the union's tolerance 1e-9 and 1e-12 of summation
/// round-off. The Gaussians keep σ ≥ 0.05·R so that N = 2000 panels resolve
/// them (thin Gaussians are test (1)'s).
#[test]
fn union_of_sweeps_matches_an_x_slice_quadrature() {
    let tol = 1e-9;
    let exact = Exact::new(tol).unwrap();
    let strategy = (5.0..30.0f64, 0.1..2.6f64).prop_flat_map(|(r, alpha)| {
        let s = Sector::new(r, alpha).unwrap();
        (sweeps_of(s, 2..=6), -1.3..0.0f64, -1.3..0.0f64, 0.0..PI, -1.0..1.0f64, -1.0..1.0f64).prop_map(
            move |(fp, l1, l2, theta, u, v)| {
                // Mean within the union's box, widened by R/2.
                let (xa, xb) = (fp.apexes().iter().map(|a| a[0]).fold(f64::INFINITY, f64::min), r);
                let (ya, yb) = (fp.apexes().iter().map(|a| a[1]).fold(f64::INFINITY, f64::min), 0.5 * r);
                let mean = Vec2::new(xa + (u + 1.0) * (xb - xa + 0.5 * r) * 0.5, ya + v * (yb + r));
                (Gaussian2::new_unchecked(mean, rotated_cov(r * 10f64.powf(l1), r * 10f64.powf(l2), theta)), fp)
            },
        )
    });
    let mut runner = TestRunner::new(fixed(192, 0xA11CE));
    let worst = Cell::new(0.0f64);
    runner
        .run(&strategy, |(g, fp)| {
            let u = union_estimate(&exact, &g, &fp).unwrap();
            prop_assert!(u.converged, "{u:?}");
            let coarse = x_slice_reference(&g, &fp, 2000, 1);
            let fine = x_slice_reference(&g, &fp, 2000, 2);
            let estimate = (coarse - fine).abs();
            let diff = (u.value - fine).abs();
            worst.set(worst.get().max(diff));
            prop_assert!(
                diff <= tol + 2.0 * estimate + 1e-12,
                "union {} vs x-slices {fine} (coarse {coarse}): |diff| {diff:e} for {g:?} {fp:?}",
                u.value
            );
            Ok(())
        })
        .unwrap();
    println!("worst |union − x-slice reference| = {:.2e}", worst.get());
}

/// Exact special cases of the union: coincident sweeps are one sector, and
/// sweeps too far apart to overlap add up (each sector's mass by the polar
/// quadrature at its own apex). Tolerances: the two quadratures' 1e-10 each
/// (per sector for the sum).
#[test]
fn coincident_sweeps_are_one_sector_and_disjoint_sweeps_add_up() {
    let tol = 1e-10;
    let exact = Exact::new(tol).unwrap();
    for (r, alpha) in [(20.0, PI / 8.0), (5.0, 1.2), (12.0, 2.4)] {
        let s = Sector::new(r, alpha).unwrap();
        let gs = [
            Gaussian2::new_unchecked(Vec2::new(0.6 * r, 0.1 * r), rotated_cov(0.3 * r, 0.1 * r, 0.4)),
            Gaussian2::new_unchecked(Vec2::new(-2.0 * r, 0.3 * r), rotated_cov(1.5 * r, 0.5 * r, 2.0)),
            Gaussian2::new_unchecked(Vec2::zeros(), rotated_cov(0.2 * r, 0.02 * r, 1.0)),
        ];
        for g in &gs {
            let single = exact.estimate(g, &s).unwrap().value;
            for k in 2..=6 {
                let stacked = union_estimate(&exact, g, &Footprint::along_step(s, 0.0, k)).unwrap().value;
                assert!((stacked - single).abs() <= 2.0 * tol, "R {r} α {alpha} k {k}: {stacked} vs {single}");
                // Apexes 2.5R apart: the sectors (within R of their apex) are disjoint.
                let apexes: Vec<Vec2> = (0..k).map(|i| Vec2::new(-2.5 * r * i as f64, 0.0)).collect();
                let fp = Footprint::swept(s, &apexes).unwrap();
                let sum: f64 = apexes.iter().map(|a| exact.estimate(&shifted(g, a), &s).unwrap().value).sum();
                let union = union_estimate(&exact, g, &fp).unwrap().value;
                assert!((union - sum).abs() <= (k + 1) as f64 * tol, "R {r} α {alpha} k {k}: {union} vs Σ {sum}");
            }
        }
    }
}

proptest! {
    #![proptest_config(fixed(512, 0x3030))]

    /// (3) `max_i P(S_i) ≤ P(∪S_i) ≤ Σ_i P(S_i)`, and each sweep added can
    /// only add mass. Tolerances: every quadrature is within τ = 1e-9, so
    /// the bounds hold to 2τ (max), (k + 1)τ (sum) and 2τ (each added sweep).
    #[test]
    fn union_lies_between_the_largest_sweep_and_the_sum_and_grows_with_sweeps((g, fp) in case(2..=6, -1.5, 1.0)) {
        let tol = 1e-9;
        let exact = Exact::new(tol).unwrap();
        let s = fp.sector();
        let k = fp.apexes().len();
        let each: Vec<f64> = fp.apexes().iter().map(|a| exact.estimate(&shifted(&g, a), s).unwrap().value).collect();
        let union = union_estimate(&exact, &g, &fp).unwrap();
        prop_assert!(union.converged);
        let max = each.iter().copied().fold(0.0, f64::max);
        let sum: f64 = each.iter().sum();
        prop_assert!(union.value >= max - 2.0 * tol, "union {} < max {max} ({each:?})", union.value);
        prop_assert!(union.value <= sum + (k + 1) as f64 * tol, "union {} > Σ {sum} ({each:?})", union.value);
        let mut previous = 0.0;
        for j in 1..=k {
            let prefix = Footprint::swept(*s, &fp.apexes()[..j]).unwrap();
            let p = union_estimate(&exact, &g, &prefix).unwrap().value;
            prop_assert!(p >= previous - 2.0 * tol, "adding sweep {j} lowered P from {previous} to {p}");
            previous = p;
        }
        // The exact method through the trait: the union, or 0 when the far ellipse misses (≤ 1e-12 dropped).
        let via_trait = exact.swept_probability(&g, &fp);
        prop_assert!(via_trait == union.value || (via_trait == 0.0 && union.value <= tol + 1e-12));
    }
}

// ------------------------------------------------------------- (4) Monte Carlo

/// Monte Carlo over a swept footprint against the exact union, 512 random
/// cases for each of n = 128 and 1024 points, at fixed seeds.
///
/// Bound: for a Gaussian independent of the point set the count is
/// Binomial(n, P): the error's standard error is `SE = √(P(1−P)/n)` and 4 SE
/// hold a normal tail of 6·10⁻⁵, but the binomial is skewed when nP is small
/// (one or two stray points exceed 4 SE there), hence "in ≥ 99 % of cases".
/// When the gate rejects a case (the 95 % ellipse misses every sweep), the
/// whole union lies outside the ellipse, so its mass is at most 0.05: that
/// is the neglected mass added to the bound, and it must hold in every case.
/// The exact union's own tolerance, 1e-9, is added throughout.
#[test]
fn monte_carlo_union_is_within_four_standard_errors_of_the_exact_union() {
    let exact = Exact::new(1e-9).unwrap();
    for (n, seed) in [(128usize, 20110509u64), (1024, 77)] {
        let mc = MonteCarlo::new(n, seed, 0.95).unwrap();
        let mut runner = TestRunner::new(fixed(512, 0xBEEF + n as u64));
        let (within, total, gated) = (Cell::new(0usize), Cell::new(0usize), Cell::new(0usize));
        runner
            .run(&case(1..=6, -3.0, 1.301), |(g, fp)| {
                let p = union_estimate(&exact, &g, &fp).unwrap().value;
                let m = mc.swept_probability(&g, &fp);
                let gated_in = fp.apexes().iter().any(|a| mc.passes_gate(&shifted(&g, a), fp.sector()));
                let neglected = if gated_in { 0.0 } else { 1.0 - mc.ellipse_probability() };
                if !gated_in {
                    prop_assert_eq!(m, 0.0);
                    prop_assert!(p <= neglected + 1e-9, "gated out, but the union holds {p}: {g:?} {fp:?}");
                    gated.set(gated.get() + 1);
                }
                let se = (p * (1.0 - p) / n as f64).sqrt();
                total.set(total.get() + 1);
                if (m - p).abs() <= 4.0 * se + neglected + 1e-9 {
                    within.set(within.get() + 1);
                }
                Ok(())
            })
            .unwrap();
        let fraction = within.get() as f64 / total.get() as f64;
        println!("n = {n}: {} of {} within 4 SE ({} gated out)", within.get(), total.get(), gated.get());
        assert!(fraction >= 0.99, "n = {n}: only {:.2} % within 4 SE", 100.0 * fraction);
    }
}

proptest! {
    #![proptest_config(fixed(512, 0x0C0C))]

    /// The Monte Carlo shortcuts do not change its answer: over several
    /// sweeps it is the plain count of mapped points in any sweep's sector
    /// (or 0 when the gate rejects every sweep), the count is exactly
    /// `Footprint::contains_local` of the documented mapped points, and one
    /// sweep at the robot is `probability` bit for bit, however built.
    #[test]
    fn monte_carlo_union_is_its_gated_count_and_one_sweep_is_the_sector((g, fp) in case(1..=6, -3.0, 1.301)) {
        let mc = MonteCarlo::new(256, 11, 0.95).unwrap();
        let n = mc.n_points();
        let s = *fp.sector();
        let l = g.cholesky_psd();
        let brute = (0..n)
            .filter(|&i| {
                let z = mc.point(i).unwrap();
                let p = Vec2::new(g.mean[0] + l[(0, 0)] * z[0], g.mean[1] + (l[(1, 0)] * z[0] + l[(1, 1)] * z[1]));
                fp.contains_local(&p)
            })
            .count();
        prop_assert_eq!(mc.count_in_footprint(&g, &fp), brute);
        if fp.as_single().is_none() {
            let gate = fp.apexes().iter().any(|a| mc.passes_gate(&shifted(&g, a), &s));
            let expected = if gate { brute as f64 / n as f64 } else { 0.0 };
            prop_assert_eq!(mc.swept_probability(&g, &fp), expected);
        }
        let p = mc.probability(&g, &s);
        for one in [Footprint::single(s), Footprint::along_step(s, 3.0, 1), Footprint::swept(s, &[Vec2::zeros()]).unwrap()] {
            prop_assert_eq!(mc.swept_probability(&g, &one).to_bits(), p.to_bits());
            prop_assert_eq!(mc.count_in_footprint(&g, &one), mc.count_in_sector(&g, &s));
        }
    }

    /// The blocked, vectorised union count is the plain per-point test for
    /// point sets that are not a multiple of its block (the padding of the
    /// last block counts nothing) and for sweeps far enough apart that some
    /// are left out of the count (`free` apexes span 1.8 R).
    #[test]
    fn monte_carlo_union_count_is_the_per_point_test_for_any_set_size(
        (g, fp) in case(2..=MAX_SWEEPS, -3.0, 1.301),
        n in prop_oneof![Just(1usize), Just(127), Just(129), 1usize..400],
    ) {
        let mc = MonteCarlo::new(n, 5, 0.95).unwrap();
        let l = g.cholesky_psd();
        let brute = (0..n)
            .filter(|&i| {
                let z = mc.point(i).unwrap();
                let p = Vec2::new(g.mean[0] + l[(0, 0)] * z[0], g.mean[1] + (l[(1, 0)] * z[0] + l[(1, 1)] * z[1]));
                fp.contains_local(&p)
            })
            .count();
        prop_assert_eq!(mc.count_in_footprint(&g, &fp), brute);
    }

    /// The scan grid records a swept measurement once: after `record_swept`
    /// a cell counts 1 exactly when its centre is in some sweep's sector (the
    /// sweep at `pose ⊕ mount(i)`, tested by `Sector::contains`), never 2
    /// where sweeps overlap; the "with this scan" count is the count after
    /// recording, bit for bit; one sweep at the robot is `record_scan`.
    #[test]
    fn scan_grid_records_the_union_once(
        (g, fp) in case(1..=6, -1.0, 0.7),
        (x, y, t) in (-20.0..20.0f64, -20.0..20.0f64, -PI..PI),
    ) {
        let grid = ScanGrid::new(Vec2::new(-60.0, -60.0), Vec2::new(60.0, 60.0), 1.5).unwrap();
        let pose = Pose2::new(x, y, t);
        let mut recorded = grid.clone();
        recorded.record_swept(&pose, &fp);
        let sweeps: Vec<Pose2> = (0..fp.apexes().len()).map(|i| pose.compose(&fp.mount(i))).collect();
        for j in 0..grid.ny() {
            for i in 0..grid.nx() {
                let c = grid.cell_center(i as i64, j as i64);
                let inside = sweeps.iter().any(|p| fp.sector().contains(p, &c));
                prop_assert_eq!(recorded.count(i as i64, j as i64), u16::from(inside), "cell ({}, {})", i, j);
            }
        }
        // The feature in world coordinates: the case's Gaussian placed in the robot's frame.
        let world = Gaussian2::new_unchecked(pose.to_global(&g.mean), g.cov);
        let k = chi2_quantile(2, 0.95).unwrap();
        prop_assert_eq!(
            grid.weighted_scan_count_with_swept(&world, k, &pose, &fp).to_bits(),
            recorded.weighted_scan_count(&world, k).to_bits()
        );
        let mut twice = recorded.clone();
        twice.record_swept(&pose, &fp);
        prop_assert_eq!(
            recorded.weighted_scan_count_with_swept(&world, k, &pose, &fp).to_bits(),
            twice.weighted_scan_count(&world, k).to_bits()
        );
        let mut single = grid.clone();
        single.record_swept(&pose, &Footprint::single(*fp.sector()));
        let mut by_scan = grid.clone();
        by_scan.record_scan(&pose, fp.sector());
        prop_assert_eq!(single, by_scan);
    }
}

/// Two regressions the property tests above found in `union_estimate`.
///
/// (a) A Gaussian at the apex of a narrow sector (α = 0.05), thin along the
/// axis (σ_x = 18 mm) and wide across it (σ_y = 4.5 m): the slice at height
/// η holds `x ≥ |η|·cot α`, so the conditional mass is a spike of width
/// ≈ σ_x·tan α ≈ 1 mm about the apex's y, between pieces 1.3 m long whose
/// Gauss–Kronrod nodes all missed it: 8·10⁻¹³ for a true 6.48·10⁻⁵. With
/// `φ_y(y) = φ_y(0)·(1 − y²/2σ_y² + …)` the slice `|y| ≤ x·tan α` holds
/// `2x·tan α·φ_y(0)·(1 − x²tan²α/6σ_y²)`, and the half-normal moments give
/// `P = 2·tan α·φ_y(0)·σ_x/√(2π)·(1 − σ_x²tan²α/3σ_y²)` up to a relative
/// O((σ_x tan α/σ_y)⁴) ≈ 10⁻¹⁶ (the arc, 1450 σ_x away, is irrelevant); the
/// polar quadrature agrees.
///
/// (b) Two overlapping sweeps: where their x-intervals start to overlap the
/// slice mass has a kink inside a piece, and the Gauss–Kronrod error estimate
/// |K₁₅ − G₇| missed the error: at tolerance 1e-9 the result was 2.7·10⁻⁸
/// off (claimed error 9.8·10⁻¹⁰). The reference is the x-slice quadrature
/// with twice 8 000 panels, whose error is below twice its change from 8 000
/// (test (2)), plus a floor of 5·10⁻¹²: on these sectors the polar, y-slice
/// and x-slice quadratures, each claiming 10⁻¹³, differ by up to 5.5·10⁻¹²
/// (measured), so agreement is not asked below that.
#[test]
fn union_resolves_a_spike_at_the_apex_and_kinks_where_sweeps_overlap() {
    // (a)
    let (sx2, sy2) = (0.000_334_581_643_049_318_5, 20.199_899_267_976_306);
    let g = Gaussian2::new_unchecked(Vec2::zeros(), Mat2::new(sx2, 0.0, 0.0, sy2));
    let s = Sector::new(26.530_584_975_904_08, 0.05).unwrap();
    let t = 0.05f64.tan();
    let analytic = 2.0 * t * sx2.sqrt() / (2.0 * PI * sy2.sqrt()) * (1.0 - sx2 * t * t / (3.0 * sy2));
    for tol in [1e-6, 1e-9, 1e-12] {
        let exact = Exact::new(tol).unwrap();
        let polar = exact.estimate(&g, &s).unwrap().value;
        assert!((polar - analytic).abs() <= tol + 1e-15, "tol {tol}: polar {polar} vs {analytic}");
        for fp in [Footprint::single(s), Footprint::swept(s, &[Vec2::new(0.0, 0.0), Vec2::new(0.0, 0.0)]).unwrap()] {
            let u = union_estimate(&exact, &g, &fp).unwrap();
            assert!(u.converged);
            assert!((u.value - analytic).abs() <= tol + 1e-15, "tol {tol}: {} vs {analytic}", u.value);
            assert!((u.value - polar).abs() <= 2.0 * tol, "tol {tol}: {} vs polar {polar}", u.value);
        }
    }
    // (b)
    let g = Gaussian2::new_unchecked(
        Vec2::new(3.131_650_714_266_556_6, -6.165_506_627_813_836),
        Mat2::new(6.268_883_983_760_867, 5.239_115_972_730_492, 5.239_115_972_730_492, 15.420_935_787_924_616),
    );
    let s = Sector::new(5.0, 1.051_128_526_126_383_6).unwrap();
    let apexes = [
        Vec2::new(-0.422_536_393_053_196_46, 0.526_104_067_389_857_5),
        Vec2::new(-1.236_698_571_466_887, -1.976_393_738_327_550_3),
    ];
    let fp = Footprint::swept(s, &apexes).unwrap();
    let (coarse, fine) = (x_slice_reference(&g, &fp, 8000, 1), x_slice_reference(&g, &fp, 8000, 2));
    for tol in [1e-6, 1e-9, 1e-12] {
        let u = union_estimate(&Exact::new(tol).unwrap(), &g, &fp).unwrap();
        assert!(u.converged);
        let diff = (u.value - fine).abs();
        assert!(diff <= tol + 2.0 * (coarse - fine).abs() + 5e-12, "tol {tol}: {} vs {fine}: {diff:e}", u.value);
    }
}
