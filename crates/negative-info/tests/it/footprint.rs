//! The footprint probability `P_f`: the exact reference against independent
//! references, and the Monte Carlo heuristic against the exact reference.

use crate::common;
use common::{fixed, gaussian};

use naps_geometry::{Gaussian2, Mat2, Sector, Vec2, chi2_quantile};
use naps_negative_info::{Exact, FootprintProbability, MonteCarlo, NiError, exact, monte_carlo};
use proptest::prelude::*;
use proptest::test_runner::Config;
use std::f64::consts::PI;

/// A sector of range 1–50 m and half-angle 0.05–3.0 rad.
fn sector_strategy() -> impl Strategy<Value = Sector> {
    (1.0..50.0f64, 0.05..3.0f64).prop_map(|(r, a)| Sector::new(r, a).expect("valid sector"))
}

/// A Gaussian with mean within 2R of the apex (any bearing), standard
/// deviations log-uniform in [1e-3, 20] m and a random orientation (so a
/// random correlation), paired with its sector.
fn case_strategy() -> impl Strategy<Value = (Gaussian2, Sector)> {
    sector_strategy().prop_flat_map(|sector| {
        let r = sector.range();
        (0.0..2.0 * r, -PI..PI, -3.0..1.301f64, -3.0..1.301f64, 0.0..PI).prop_map(
            move |(rho, bearing, l1, l2, theta)| {
                let g = gaussian(rho * bearing.cos(), rho * bearing.sin(), 10f64.powf(l1), 10f64.powf(l2), theta);
                (g, sector)
            },
        )
    })
}

/// `Φ(x)`, the standard normal CDF.
fn phi(x: f64) -> f64 {
    0.5 * statrs::function::erf::erfc(-x / std::f64::consts::SQRT_2)
}

proptest! {
    #![proptest_config(Config { cases: 256, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5a061a), failure_persistence: None, ..Config::default() })]

    /// Every method returns a probability, never NaN, over the whole input range.
    #[test]
    fn every_method_returns_a_probability((g, sector) in case_strategy()) {
        let exact = Exact::new(1e-6).unwrap();
        let mc = MonteCarlo::new(128, 7, 0.95).unwrap();
        for p in [exact.probability(&g, &sector), mc.probability(&g, &sector)] {
            prop_assert!((0.0..=1.0).contains(&p), "P = {p} for {g:?} in {sector:?}");
        }
        let e = exact.estimate(&g, &sector).unwrap();
        prop_assert!(e.converged, "not converged: {e:?} for {g:?} in {sector:?}");
        prop_assert!(e.error <= 1e-6);
    }

    /// The counting loop is exactly `Sector::contains_local` applied to the
    /// documented mapped points.
    #[test]
    fn monte_carlo_count_is_contains_local((g, sector) in case_strategy()) {
        let mc = MonteCarlo::new(256, 11, 0.95).unwrap();
        let l = g.cholesky_psd();
        let brute = (0..mc.n_points())
            .filter(|&i| {
                let z = mc.point(i).unwrap();
                let p = Vec2::new(g.mean[0] + l[(0, 0)] * z[0], g.mean[1] + (l[(1, 0)] * z[0] + l[(1, 1)] * z[1]));
                sector.contains_local(&p)
            })
            .count();
        prop_assert_eq!(mc.count_in_sector(&g, &sector), brute);
    }

    /// The fast gate (cheap disc tests, then the exact test) decides exactly
    /// as the exact ellipse test alone: the disc tests only reject ellipses
    /// that cannot meet the sector.
    #[test]
    fn monte_carlo_gate_is_the_exact_ellipse_test((g, sector) in case_strategy()) {
        let mc = MonteCarlo::new(1, 0, 0.95).unwrap();
        prop_assert_eq!(mc.passes_gate(&g, &sector), sector.ellipse_meets(&g, mc.gate()));
    }
}

/// A thin ellipse crossing the arc well inside the sector, which an earlier
/// `Sector::ellipse_meets` (a sampled search along the arc) reported as a
/// miss; its exact footprint probability is 0.15, so the gate must pass it.
/// (The ellipse test itself is tested in `naps-geometry`.)
#[test]
fn gate_passes_a_thin_ellipse_crossing_the_arc() {
    let g = Gaussian2::new_unchecked(
        Vec2::new(0.19005062130815167, -1.262671782032361),
        Mat2::new(0.009629753604346971, 0.029051786497272365, 0.029051786497272365, 0.08766055399160674),
    );
    let sector = Sector::new(1.0, 2.0965156765585036).unwrap();
    let p = Exact::new(1e-9).unwrap().probability(&g, &sector);
    assert!((p - 0.1506).abs() < 1e-3, "exact P = {p}");
    let mc = MonteCarlo::new(1024, 9, 0.95).unwrap();
    assert!(mc.passes_gate(&g, &sector));
    let m = mc.probability(&g, &sector);
    assert!((m - p).abs() <= 4.0 * (p * (1.0 - p) / 1024.0).sqrt() + 2.0 / 1024.0, "MC {m} vs exact {p}");
}

#[test]
fn tight_gaussian_inside_is_one_and_far_outside_is_zero() {
    let exact = Exact::new(1e-9).unwrap();
    let mc128 = MonteCarlo::new(128, 20110509, 0.95).unwrap();
    let mc1024 = MonteCarlo::new(1024, 3, 0.95).unwrap();
    for (r, a) in [(1.0, 0.05), (20.0, PI / 8.0), (50.0, 3.0), (7.0, 1.6)] {
        let sector = Sector::new(r, a).unwrap();
        // σ = 1e-3 at (R/2, 0): the nearest boundary is ≥ min(R/2, (R/2)·sin α) ≥ 0.025 m = 25σ away,
        // so the true P differs from 1 by < e^{−312}.
        let inside = gaussian(r / 2.0, 0.0, 1e-3, 1e-3, 0.3);
        assert!((exact.probability(&inside, &sector) - 1.0).abs() <= 1e-9, "R {r} α {a}");
        assert_eq!(mc128.probability(&inside, &sector), 1.0);
        assert_eq!(mc1024.probability(&inside, &sector), 1.0);
        // At (−3R, 0) with σ ≤ R/4 the sector (inside the disc of radius R) is ≥ 2R = 8σ away: P < e^{−32}.
        // Directly behind the apex at distance R/2 with σ = R/40: the sector is ≥ 20σ away.
        for far in [gaussian(-3.0 * r, 0.0, r / 4.0, r / 8.0, 0.7), gaussian(-r / 2.0, 0.0, r / 40.0, r / 40.0, 0.0)] {
            let behind = a < PI / 2.0 || far.mean[0] < -2.0 * r;
            if behind {
                assert!(exact.probability(&far, &sector) <= 1e-9, "R {r} α {a} {far:?}");
                assert_eq!(mc128.probability(&far, &sector), 0.0);
                assert_eq!(mc1024.probability(&far, &sector), 0.0);
                assert!(!mc128.passes_gate(&far, &sector));
            }
        }
    }
}

/// (a) The full-plane limit: α = π − 10⁻⁶ and R = 10³ for σ ≈ 1. The mass
/// missed is that of the thin wedge behind (angular width 2·10⁻⁶ times an
/// angular density ≤ 1 for these means), plus beyond 10³ m (< e^{−10⁵}):
/// P ≥ 1 − 2·10⁻⁶.
#[test]
fn exact_full_plane_limit_is_one() {
    let exact = Exact::new(1e-9).unwrap();
    let sector = Sector::new(1e3, PI - 1e-6).unwrap();
    for g in [gaussian(0.0, 0.0, 1.0, 1.0, 0.0), gaussian(1.0, 0.5, 1.3, 0.4, 0.6), gaussian(-0.5, 2.0, 2.0, 0.01, 2.0)]
    {
        let p = exact.probability(&g, &sector);
        assert!((1.0 - 2e-6 - 1e-9..=1.0).contains(&p), "P = {p} for {g:?}");
    }
}

/// (b) An isotropic Gaussian centred at the apex: by symmetry the bearing
/// is uniform and independent of the radius, whose law is Rayleigh, so
/// `P = (α/π)·(1 − exp(−R²/(2σ²)))` exactly.
#[test]
fn exact_isotropic_at_apex_matches_closed_form() {
    for tol in [1e-6, 1e-9, 1e-12] {
        let exact = Exact::new(tol).unwrap();
        for (a, r, s) in
            [(0.05, 1.0, 1.0), (PI / 8.0, 20.0, 5.0), (1.0, 3.0, 10.0), (2.9, 50.0, 20.0), (0.4, 1.0, 0.01)]
        {
            let sector = Sector::new(r, a).unwrap();
            let g = gaussian(0.0, 0.0, s, s, 0.0);
            let closed = a / PI * (-(-r * r / (2.0 * s * s)).exp_m1());
            let p = exact.probability(&g, &sector);
            assert!((p - closed).abs() <= 10.0 * tol, "tol {tol} α {a} R {r} σ {s}: {p} vs {closed}");
        }
    }
}

/// A line Gaussian (zero variance across) along the sector's axis: the mass
/// is the 1-D normal mass of [0, R], `Φ((R−m)/σ) − Φ(−m/σ)` — an independent
/// check of the singular-covariance regularisation.
#[test]
fn exact_singular_line_gaussian_matches_one_dimensional_mass() {
    let tol = 1e-9;
    let exact = Exact::new(tol).unwrap();
    for (m, s, r, a) in [(10.0, 3.0, 20.0, PI / 8.0), (2.0, 4.0, 5.0, 0.3), (25.0, 2.0, 20.0, 1.0)] {
        let sector = Sector::new(r, a).unwrap();
        let g = Gaussian2::new_unchecked(Vec2::new(m, 0.0), Mat2::new(s * s, 0.0, 0.0, 0.0));
        let truth = phi((r - m) / s) - phi(-m / s);
        let p = exact.probability(&g, &sector);
        // The regularisation √ε ≈ 1e-10·ℓ blurs across the line; the line stays
        // ≥ m·sin α ≫ √ε from the straight edges, so the change is far below tol.
        assert!((p - truth).abs() <= 10.0 * tol, "m {m} σ {s}: {p} vs {truth}");
        let mc = MonteCarlo::new(4096, 5, 0.95).unwrap();
        let pm = mc.probability(&g, &sector);
        println!("line m {m} σ {s}: exact {p} truth {truth} MC {pm}");
        // The bound of `monte_carlo_is_within_its_error_bound_of_exact`: 4 sd plus two points,
        // or, gated out (the segment [m ± 2.45σ] stops short of R), the 5 % outside the ellipse.
        if mc.passes_gate(&g, &sector) {
            assert!((pm - truth).abs() <= 4.0 * (truth * (1.0 - truth) / 4096.0).sqrt() + 2.0 / 4096.0);
        } else {
            assert!(pm == 0.0 && truth <= 0.05 && m - 2.45 * s > r);
        }
    }
    // A point mass: inside → 1, outside → 0 (it is 1e-3 m or more from the boundary).
    let sector = Sector::new(20.0, PI / 8.0).unwrap();
    for (x, y, inside) in [(10.0, 0.0, true), (19.999, 0.0, true), (20.001, 0.0, false), (10.0, 5.0, false)] {
        let g = Gaussian2::new_unchecked(Vec2::new(x, y), Mat2::zeros());
        let want = if inside { 1.0 } else { 0.0 };
        assert!((exact.probability(&g, &sector) - want).abs() <= 1e-9, "point ({x}, {y})");
        assert_eq!(MonteCarlo::new(16, 1, 0.95).unwrap().probability(&g, &sector), want);
    }
}

/// The 2-D midpoint rule in polar coordinates, `n_b × n_r` cells.
fn polar_midpoint(g: &Gaussian2, sector: &Sector, n_b: usize, n_r: usize) -> f64 {
    let info = g.cov.try_inverse().expect("invertible");
    let norm = 1.0 / (2.0 * PI * g.cov.determinant().sqrt());
    let (a, r) = (sector.half_angle(), sector.range());
    let (hb, hr) = (2.0 * a / n_b as f64, r / n_r as f64);
    let mut total = 0.0;
    for ib in 0..n_b {
        let (s, c) = (-a + (ib as f64 + 0.5) * hb).sin_cos();
        let mut row = 0.0;
        for ir in 0..n_r {
            let rr = (ir as f64 + 0.5) * hr;
            let d = Vec2::new(rr * c, rr * s) - g.mean;
            row += (-0.5 * d.dot(&(info * d))).exp() * rr;
        }
        total += row;
    }
    total * norm * hb * hr
}

/// (c) Exact against a brute-force 2000 × 2000 polar midpoint rule on random
/// cases. The midpoint error is `C·h² + O(h⁴)`, so with the 1000 × 1000 rule
/// `|M₁₀₀₀ − M₂₀₀₀|/3` estimates the error of `M₂₀₀₀`; the cases keep
/// σ ≥ 1 m ≥ 10 cell sizes (radial step R/2000 ≤ 0.015 m, arc step
/// 2αR/2000 ≤ 0.06 m) so the expansion holds. Agreement is required to twice
/// that estimate plus the quadrature tolerance and 1e-10 of summation
/// round-off (4·10⁶ terms).
#[test]
fn exact_matches_brute_force_polar_quadrature() {
    let tol = 1e-10;
    let exact = Exact::new(tol).unwrap();
    let mut runner = proptest::test_runner::TestRunner::new(fixed(6, 0x5eed));
    let strategy = (5.0..30.0f64, 0.1..2.0f64, 0.0..1.5f64, -PI..PI, 1.0..15.0f64, 1.0..15.0f64, 0.0..PI);
    let worst = std::cell::Cell::new(0.0f64);
    runner
        .run(&strategy, |(r, a, rho, bearing, s1, s2, theta)| {
            let sector = Sector::new(r, a).unwrap();
            let g = gaussian(rho * r * bearing.cos(), rho * r * bearing.sin(), s1, s2, theta);
            let coarse = polar_midpoint(&g, &sector, 1000, 1000);
            let fine = polar_midpoint(&g, &sector, 2000, 2000);
            let estimate = (coarse - fine).abs() / 3.0;
            let p = exact.probability(&g, &sector);
            let diff = (p - fine).abs();
            let richardson = (4.0 * fine - coarse) / 3.0;
            println!(
                "R {r:.2} α {a:.3} P_exact {p:.12} M2000 {fine:.12} |diff| {diff:.2e} est {estimate:.2e} |exact−Richardson| {:.2e}",
                (p - richardson).abs()
            );
            worst.set(worst.get().max(diff));
            prop_assert!(diff <= 2.0 * estimate + tol + 1e-10, "{diff} > 2·{estimate} for {g:?} {sector:?}");
            Ok(())
        })
        .unwrap();
    println!("worst |exact − M2000| = {:.2e}", worst.get());
}

proptest! {
    #![proptest_config(Config { cases: 96, rng_seed: proptest::test_runner::RngSeed::Fixed(0x2ec80b), failure_persistence: None, ..Config::default() })]

    /// (d) The tolerance is honoured: a loose result is within its tolerance
    /// of a 1e-12 result (whose own error is ≤ 1e-12).
    #[test]
    fn exact_honours_its_tolerance((g, sector) in case_strategy(), k in 3..8i32) {
        let tol = 10f64.powi(-k);
        let loose = Exact::new(tol).unwrap().estimate(&g, &sector).unwrap();
        let tight = Exact::new(1e-12).unwrap().estimate(&g, &sector).unwrap();
        prop_assert!(tight.converged);
        prop_assert!((loose.value - tight.value).abs() <= tol + 1e-12,
            "tol {tol}: {} vs {} for {g:?} {sector:?}", loose.value, tight.value);
    }
}

/// Monte Carlo against exact, for a fixed point set and random cases.
///
/// Origin of the bound: for a Gaussian independent of the point set, the
/// count of mapped points in the sector is Binomial(n, P), so the error has
/// standard deviation `√(P(1−P)/n)`; 4 of them bound a two-sided normal tail
/// of 6·10⁻⁵. The binomial is discrete and skewed when `nP` is small, where
/// the normal tail is far too optimistic: with `+ 1/n` (one point of slack),
/// `P(|error| > bound)` computed from the exact binomial reaches 1.2·10⁻³ at
/// `nP ≈ 0.05` (two points land where 0.05 are expected; this was seen in
/// this test), so the slack is two points, `+ 2/n`, which brings the exact
/// binomial failure probability to ≤ 8·10⁻⁵ per case for every P (checked
/// for n = 128 and 1024 over P from 10⁻⁶ to 0.9). The gate: when Monte Carlo
/// returns 0 because the ellipse misses the sector, the whole sector lies
/// outside the 95 % ellipse, so `P ≤ 1 − 0.95`. The seed of the cases is
/// fixed so that this statistical test is deterministic.
#[test]
fn monte_carlo_is_within_its_error_bound_of_exact() {
    let exact = Exact::new(1e-9).unwrap();
    for (n, seed) in [(128usize, 20110509u64), (1024, 77)] {
        let mc = MonteCarlo::new(n, seed, 0.95).unwrap();
        let mut runner = proptest::test_runner::TestRunner::new(fixed(256, 0xC0FFEE + n as u64));
        let (sum_sq, count, gated) =
            (std::cell::Cell::new(0.0f64), std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
        runner
            .run(&case_strategy(), |(g, sector)| {
                let p = exact.probability(&g, &sector);
                let m = mc.probability(&g, &sector);
                if mc.passes_gate(&g, &sector) {
                    let bound = 4.0 * (p * (1.0 - p) / n as f64).sqrt() + 2.0 / n as f64 + 1e-9;
                    prop_assert!((m - p).abs() <= bound, "n {n}: MC {m} exact {p} bound {bound} for {g:?} {sector:?}");
                    sum_sq.set(sum_sq.get() + (m - p) * (m - p));
                    count.set(count.get() + 1);
                } else {
                    prop_assert_eq!(m, 0.0);
                    prop_assert!(p <= 1.0 - 0.95 + 1e-9, "gated out but exact P = {p}");
                    gated.set(gated.get() + 1);
                }
                Ok(())
            })
            .unwrap();
        println!(
            "n = {n}: RMS error {:.4} over {} gated-in cases ({} gated out)",
            (sum_sq.get() / count.get() as f64).sqrt(),
            count.get(),
            gated.get()
        );
    }
}

/// The average over independent point sets converges to exact: with S sets
/// of n points, the mean has standard error `√(P(1−P)/(nS))` (the sets are
/// independent), and it must fall within 4 of them.
#[test]
fn monte_carlo_average_over_point_sets_converges_to_exact() {
    let exact = Exact::new(1e-12).unwrap();
    let cases = [
        (gaussian(12.0, 2.0, 1.2, 0.7, 0.4), Sector::new(20.0, PI / 8.0).unwrap()),
        (gaussian(19.0, -1.0, 2.0, 1.0, 1.0), Sector::new(20.0, PI / 8.0).unwrap()),
        (gaussian(0.5, 0.5, 3.0, 0.2, 2.0), Sector::new(10.0, 2.0).unwrap()),
    ];
    let (sets, n) = (300u64, 128usize);
    for (g, sector) in cases {
        let p = exact.probability(&g, &sector);
        let mean = (0..sets).map(|s| MonteCarlo::new(n, 1000 + s, 0.95).unwrap().probability(&g, &sector)).sum::<f64>()
            / sets as f64;
        let se = (p * (1.0 - p) / (n as f64 * sets as f64)).sqrt();
        println!("P {p:.6} mean over {sets} sets {mean:.6} (SE {se:.2e}, error {:.2} SE)", (mean - p).abs() / se);
        assert!((mean - p).abs() <= 4.0 * se, "mean {mean} vs exact {p} (SE {se})");
    }
}

/// Monte Carlo error against n on a baseline-like case (printed for the report);
/// asserts the 4-sd bound at each n.
#[test]
fn monte_carlo_error_shrinks_with_n() {
    // On the arc, so that P is far from 0 and 1 and the error is all statistics.
    let g = gaussian(19.5, 2.0, 1.2, 0.7, 0.4);
    let sector = Sector::new(20.0, PI / 8.0).unwrap();
    let p = Exact::new(1e-12).unwrap().probability(&g, &sector);
    for n in [32usize, 128, 512, 2048, 8192] {
        let seeds = 64u64;
        let rms = ((0..seeds)
            .map(|s| {
                let e = MonteCarlo::new(n, s, 0.95).unwrap().probability(&g, &sector) - p;
                e * e
            })
            .sum::<f64>()
            / seeds as f64)
            .sqrt();
        let sd = (p * (1.0 - p) / n as f64).sqrt();
        println!("n {n:5}: RMS error over {seeds} sets {rms:.5}, binomial sd {sd:.5}");
        // The RMS of 64 draws is within a factor 1.5 of the sd with overwhelming
        // probability (χ²₆₄/64 ∈ [0.44, 2.25] at far beyond 4σ), plus one point of discreteness.
        assert!(rms <= 1.5 * sd + 1.0 / n as f64, "n {n}: rms {rms} vs sd {sd}");
    }
}

/// The point set and one probability are pinned so that they cannot change silently.
#[test]
fn monte_carlo_golden_values() {
    let mc = MonteCarlo::new(128, 20110509, 0.95).unwrap();
    let z0 = mc.point(0).unwrap();
    let z1 = mc.point(1).unwrap();
    println!("z0 = ({:.17}, {:.17}), z1 = ({:.17}, {:.17})", z0[0], z0[1], z1[0], z1[1]);
    // The benchmark case (well inside: every point lands) and the same Gaussian on the arc.
    let g = Gaussian2::new_unchecked(Vec2::new(12.0, 2.0), Mat2::new(1.2, 0.3, 0.3, 0.8));
    let on_arc = Gaussian2::new_unchecked(Vec2::new(19.5, 3.0), Mat2::new(1.2, 0.3, 0.3, 0.8));
    let sector = Sector::new(20.0, PI / 8.0).unwrap();
    let p = mc.probability(&g, &sector);
    let p_arc = mc.probability(&on_arc, &sector);
    println!("P = {p:.17} ({} of 128)", mc.count_in_sector(&g, &sector));
    println!("P_arc = {p_arc:.17} ({} of 128)", mc.count_in_sector(&on_arc, &sector));
    let golden_z0 = Vec2::new(GOLDEN_Z0.0, GOLDEN_Z0.1);
    let golden_z1 = Vec2::new(GOLDEN_Z1.0, GOLDEN_Z1.1);
    // 1e-12: libm's ln/sin/cos may differ in the last ulp across platforms.
    assert!((z0 - golden_z0).norm() < 1e-12, "z0 {z0:?}");
    assert!((z1 - golden_z1).norm() < 1e-12, "z1 {z1:?}");
    assert_eq!(p, GOLDEN_P);
    assert_eq!(mc.count_in_sector(&g, &sector), 128);
    assert_eq!(mc.count_in_sector(&on_arc, &sector), 77);
    assert_eq!(p_arc, GOLDEN_P_ARC);
    assert!((mc.gate() - 5.991464547107979).abs() < 1e-9);
    assert_eq!(mc.n_points(), 128);
    assert_eq!(mc.seed(), 20110509);
    assert!(mc.point(128).is_none());
}
const GOLDEN_Z0: (f64, f64) = (-0.714_280_001_786_441_1, -0.290_324_472_744_354_36);
const GOLDEN_Z1: (f64, f64) = (-1.820_606_042_179_197_2, -0.540_831_389_056_215_1);
/// 128 of 128 points.
const GOLDEN_P: f64 = 1.0;
/// 77 of 128 points.
const GOLDEN_P_ARC: f64 = 77.0 / 128.0;

#[test]
fn constructors_reject_bad_configuration_with_the_values() {
    assert_eq!(
        Exact::new(0.0),
        Err(NiError::OutOfRange {
            what: "exact quadrature tolerance",
            value: 0.0,
            rule: "must be within [1e-13, 0.1]"
        })
    );
    assert!(matches!(Exact::new(f64::NAN), Err(NiError::OutOfRange { value, .. }) if value.is_nan()));
    assert!(matches!(Exact::new(0.5), Err(NiError::OutOfRange { value, .. }) if value == 0.5));
    assert!(Exact::new(exact::MIN_TOLERANCE).is_ok());
    assert!(matches!(MonteCarlo::new(0, 1, 0.95), Err(NiError::CountOutOfRange { value: 0, min: 1, .. })));
    assert!(matches!(
        MonteCarlo::new(monte_carlo::MAX_POINTS + 1, 1, 0.95),
        Err(NiError::CountOutOfRange { value, .. }) if value == monte_carlo::MAX_POINTS + 1
    ));
    for bad in [0.0, 1.0, -0.1, f64::NAN] {
        assert!(matches!(MonteCarlo::new(8, 1, bad), Err(NiError::OutOfRange { .. })), "{bad}");
    }
    let mc = MonteCarlo::new(8, 1, 0.99).unwrap();
    assert!((mc.gate() - chi2_quantile(2, 0.99).unwrap()).abs() < 1e-12);
}

/// Invalid Gaussians: the checked path reports them, the trait path gives 0, nothing is NaN.
#[test]
fn invalid_gaussians_give_zero_or_an_error() {
    let sector = Sector::new(20.0, PI / 8.0).unwrap();
    let exact = Exact::new(1e-6).unwrap();
    let mc = MonteCarlo::new(64, 1, 0.95).unwrap();
    let nan = Gaussian2::new_unchecked(Vec2::new(f64::NAN, 0.0), Mat2::identity());
    let inf = Gaussian2::new_unchecked(Vec2::new(10.0, 0.0), Mat2::new(f64::INFINITY, 0.0, 0.0, 1.0));
    let indefinite = Gaussian2::new_unchecked(Vec2::new(10.0, 0.0), Mat2::new(1.0, 2.0, 2.0, 1.0));
    for g in [nan, inf, indefinite] {
        assert!(matches!(exact.estimate(&g, &sector), Err(NiError::InvalidGaussian { .. })), "{g:?}");
        assert_eq!(exact.probability(&g, &sector), 0.0);
        let p = mc.probability(&g, &sector);
        assert!((0.0..=1.0).contains(&p), "{g:?}: {p}");
    }
    assert_eq!(mc.probability(&nan, &sector), 0.0);
    assert_eq!(mc.probability(&inf, &sector), 0.0);
    // The trait is usable through references and boxes.
    let methods: Vec<Box<dyn FootprintProbability>> = vec![Box::new(exact), Box::new(mc.clone())];
    let g = gaussian(10.0, 0.0, 1e-3, 1e-3, 0.0);
    for m in &methods {
        assert!((m.probability(&g, &sector) - 1.0).abs() < 1e-6);
    }
    let by_ref: &dyn FootprintProbability = &&mc;
    assert_eq!(by_ref.probability(&g, &sector), 1.0);
}
