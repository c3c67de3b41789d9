//! The grid heuristic (3.16)–(3.18), the visibility filter (3.15) and the miss term.

use naps_geometry::{Gaussian2, Mat2, Pose2, Sector, Vec2};
use naps_negative_info::{
    NiError, ScanGrid, VisibilityFilter, grid, grid_feature_term, grid_visibility, ln_miss,
    ln_not_confirmed_probability, not_confirmed_probability,
};
use proptest::prelude::*;
use std::f64::consts::PI;

/// `C(n, k)` in floating point (exact for the n ≤ 60 used here to ~1e-16 relative).
fn binomial(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * f64::from(n - i) / f64::from(i + 1))
}

/// The explicit sum (3.16) for integer ŝ.
fn explicit_sum(s: u32, v: f64, n_d: u32) -> f64 {
    (0..n_d.min(s + 1)).map(|k| binomial(s, k) * v.powi(k as i32) * (1.0 - v).powi((s - k) as i32)).sum()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(0xc62b2c), failure_persistence: None, ..ProptestConfig::default() })]

    /// With n_d = 1, P(not confirmed) = (1 − v)^ŝ for real ŝ, and its log is ŝ·ln(1 − v).
    /// Tolerances: both sides are one `exp`/`ln_1p` from the same product, so 1e-12 relative.
    #[test]
    fn one_detection_is_a_power((s, v) in (0.0..500.0f64, 1e-6..0.999_999f64)) {
        let p = not_confirmed_probability(s, v, 1);
        let want = (1.0 - v).powf(s);
        prop_assert!((p - want).abs() <= 1e-12 * want.max(1e-300), "{p} vs {want}");
        let ln = ln_not_confirmed_probability(s, v, 1);
        let want_ln = s * (-v).ln_1p();
        prop_assert!((ln - want_ln).abs() <= 1e-12 * want_ln.abs().max(1e-300), "{ln} vs {want_ln}");
        prop_assert!((grid_feature_term(s, 0, v, 1, 1e-300) - want_ln.max(1e-300f64.ln())).abs() <= 1e-9);
    }

    /// The incomplete-beta form equals the explicit binomial sum for integer
    /// ŝ and n_d = 1…5. Tolerance 1e-12 absolute + 1e-10 relative: the sum
    /// has ≤ 5 terms each exact to ~1e-15 relative, and statrs' continued
    /// fraction converges to ~1e-14 relative (ln Γ round-off at ŝ ≤ 60).
    #[test]
    fn incomplete_beta_equals_explicit_sum((s, v, n_d) in (0u32..60, 0.001..0.999f64, 1u32..=5)) {
        let p = not_confirmed_probability(f64::from(s), v, n_d);
        let want = explicit_sum(s, v, n_d);
        prop_assert!((p - want).abs() <= 1e-12 + 1e-10 * want, "ŝ {s} v {v} n_d {n_d}: {p} vs {want}");
    }

    /// For real ŝ the extension is monotone: more scans, less chance of
    /// staying unconfirmed; and it lies in [0, 1].
    #[test]
    fn not_confirmed_is_monotone_in_scans((s, ds, v, n_d) in (0.0..80.0f64, 0.0..5.0f64, 0.01..0.99f64, 1u32..=5)) {
        let a = not_confirmed_probability(s, v, n_d);
        let b = not_confirmed_probability(s + ds, v, n_d);
        prop_assert!((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b));
        prop_assert!(b <= a + 1e-12, "ŝ {s} → {}: {a} → {b}", s + ds);
    }

    /// After one scan the counted cells are exactly those whose centres lie
    /// in the footprint (brute force over every cell of the grid).
    #[test]
    fn record_scan_counts_exactly_the_cells_with_centres_inside(
        (x, y, theta, range, alpha, cell) in (-20.0..60.0f64, -20.0..60.0f64, -PI..PI, 1.0..30.0f64, 0.05..3.0f64, 0.3..3.0f64)
    ) {
        let mut grid = ScanGrid::new(Vec2::new(0.0, 0.0), Vec2::new(40.0, 30.0), cell).unwrap();
        let pose = Pose2::new(x, y, theta);
        let sector = Sector::new(range, alpha).unwrap();
        grid.record_scan(&pose, &sector);
        let mut inside = 0;
        for j in 0..grid.ny() as i64 {
            for i in 0..grid.nx() as i64 {
                let want = u16::from(sector.contains(&pose, &grid.cell_center(i, j)));
                prop_assert_eq!(grid.count(i, j), want, "cell ({}, {})", i, j);
                inside += usize::from(want);
            }
        }
        prop_assert_eq!(grid.counts().iter().map(|&c| usize::from(c)).sum::<usize>(), inside);
    }

    /// ŝ of any Gaussian lies between the smallest and the largest count of
    /// the cells it can touch (the weights are a convex combination).
    #[test]
    fn weighted_scan_count_is_a_convex_combination(
        (mx, my, s1, s2, rho) in (0.0..30.0f64, 0.0..30.0f64, 0.01..5.0f64, 0.01..5.0f64, -0.95..0.95f64)
    ) {
        let mut grid = ScanGrid::new(Vec2::new(0.0, 0.0), Vec2::new(30.0, 30.0), 1.0).unwrap();
        grid.record_scan(&Pose2::new(-5.0, 15.0, 0.0), &Sector::new(25.0, 0.5).unwrap());
        grid.record_scan(&Pose2::new(15.0, -5.0, PI / 2.0), &Sector::new(25.0, 0.5).unwrap());
        let cov = Mat2::new(s1 * s1, rho * s1 * s2, rho * s1 * s2, s2 * s2);
        let g = Gaussian2::new(Vec2::new(mx, my), cov).unwrap();
        let s = grid.weighted_scan_count(&g, 5.991);
        prop_assert!((0.0..=2.0 + 1e-12).contains(&s), "ŝ = {s}");
    }
}

#[test]
fn not_confirmed_boundary_cases() {
    // v = 0: nothing is ever detected.
    for n_d in 1..=4 {
        assert_eq!(not_confirmed_probability(37.5, 0.0, n_d), 1.0);
    }
    // v = 1: confirmed once ŝ ≥ n_d.
    assert_eq!(not_confirmed_probability(3.0, 1.0, 3), 0.0);
    assert_eq!(not_confirmed_probability(10.0, 1.0, 1), 0.0);
    // ŝ = 0 and ŝ < n_d: there were not enough scans to confirm anything.
    assert_eq!(not_confirmed_probability(0.0, 0.9, 1), 1.0);
    assert_eq!(not_confirmed_probability(1.9, 0.9, 3), 1.0);
    assert_eq!(not_confirmed_probability(2.0, 0.9, 3), 1.0);
    // Continuity at ŝ = n_d − 1: just above it the probability is still ≈ 1.
    assert!(not_confirmed_probability(2.0 + 1e-9, 0.9, 3) > 1.0 - 1e-6);
    // n_d = 0: nothing to confirm.
    assert_eq!(not_confirmed_probability(5.0, 0.5, 0), 0.0);
    // Garbage in, neutral out.
    assert_eq!(not_confirmed_probability(f64::NAN, 0.5, 2), 1.0);
    assert_eq!(not_confirmed_probability(-3.0, 0.5, 1), 1.0);
    assert_eq!(not_confirmed_probability(f64::INFINITY, 0.5, 2), 0.0);
    assert_eq!(not_confirmed_probability(4.0, f64::NAN, 2), 1.0);
    // ln: exact in log space where the probability underflows (0.1^1000 = 1e-1000).
    let ln = ln_not_confirmed_probability(1000.0, 0.9, 1);
    assert!((ln - 1000.0 * 0.1f64.ln()).abs() < 1e-9);
    assert_eq!(ln_not_confirmed_probability(5.0, 1.0, 1), f64::NEG_INFINITY);
}

#[test]
fn grid_visibility_prior_and_literal() {
    // n₀ = 0 is the literal d/ŝ; 0/0 falls back to the prior.
    assert_eq!(grid_visibility(3, 4.0, 0.9, 0.0), 0.75);
    assert_eq!(grid_visibility(0, 0.0, 0.9, 0.0), 0.9);
    // Never detected: the literal gives 0, the prior keeps it away from 0.
    assert_eq!(grid_visibility(0, 10.0, 0.9, 0.0), 0.0);
    assert!((grid_visibility(0, 10.0, 0.9, 5.0) - 4.5 / 15.0).abs() < 1e-15);
    // No scans: the prior.
    assert!((grid_visibility(0, 0.0, 0.8, 5.0) - 0.8).abs() < 1e-15);
    // More detections than weighted scans (ŝ is a weighted estimate): clamped to 1.
    assert_eq!(grid_visibility(5, 3.0, 0.9, 0.0), 1.0);
    // Many scans: the data wins.
    assert!((grid_visibility(900, 1000.0, 0.5, 5.0) - 0.898).abs() < 1e-3);
}

#[test]
fn grid_feature_term_cases() {
    // Confirmed features carry no NI.
    assert_eq!(grid_feature_term(50.0, 1, 0.9, 1, 1e-12), 0.0);
    assert_eq!(grid_feature_term(50.0, 3, 0.9, 2, 1e-12), 0.0);
    // Unconfirmed: ln P(not confirmed), here ŝ ln(1 − v) = 2 ln 0.1.
    assert!((grid_feature_term(2.0, 0, 0.9, 1, 1e-12) - 2.0 * 0.1f64.ln()).abs() < 1e-12);
    // Floored: 0.1^50 = 1e-50 < 1e-12.
    assert!((grid_feature_term(50.0, 0, 0.9, 1, 1e-12) - 1e-12f64.ln()).abs() < 1e-12);
    // n_d = 2 with one detection: P(X ≤ 1 | 10, 0.5) = 11/1024.
    assert!((grid_feature_term(10.0, 1, 0.5, 2, 1e-12) - (11.0f64 / 1024.0).ln()).abs() < 1e-10);
    // v = 1, surely scanned: impossible to miss, the floor.
    assert_eq!(grid_feature_term(3.0, 0, 1.0, 1, 1e-6), 1e-6f64.ln());
}

#[test]
fn scan_grid_construction_and_errors() {
    let g = ScanGrid::new(Vec2::new(-10.0, 0.0), Vec2::new(10.0, 5.0), 1.0).unwrap();
    // ⌊20/1⌋ + 1 = 21 by ⌊5/1⌋ + 1 = 6: the closed rectangle is covered, max included.
    assert_eq!((g.nx(), g.ny()), (21, 6));
    assert_eq!(g.cell_index(&Vec2::new(10.0, 5.0)), Some((20, 5)));
    assert_eq!(g.cell_index(&Vec2::new(-10.0, 0.0)), Some((0, 0)));
    assert_eq!(g.cell_index(&Vec2::new(-10.001, 0.0)), None);
    assert_eq!(g.scans(&Vec2::new(100.0, 0.0)), 0);
    assert_eq!(g.scans(&Vec2::new(f64::NAN, 0.0)), 0);
    assert_eq!(g.cell_center(0, 0), Vec2::new(-9.5, 0.5));
    let zero = Vec2::zeros();
    assert!(
        matches!(ScanGrid::new(zero, Vec2::new(1.0, 1.0), 0.0), Err(NiError::InvalidGrid { cell, .. }) if cell == 0.0)
    );
    assert!(matches!(ScanGrid::new(zero, Vec2::new(1.0, 1.0), -1.0), Err(NiError::InvalidGrid { .. })));
    assert!(matches!(ScanGrid::new(zero, Vec2::new(1.0, 1.0), f64::NAN), Err(NiError::InvalidGrid { .. })));
    assert!(matches!(
        ScanGrid::new(Vec2::new(f64::NAN, 0.0), Vec2::new(1.0, 1.0), 1.0),
        Err(NiError::InvalidGrid { .. })
    ));
    assert!(
        matches!(ScanGrid::new(Vec2::new(2.0, 0.0), Vec2::new(1.0, 1.0), 1.0), Err(NiError::InvalidGrid { min_x, .. }) if min_x == 2.0)
    );
    // 2001 × 2001 = 4 004 001 cells > 4e6.
    assert!(matches!(
        ScanGrid::new(zero, Vec2::new(2000.0, 2000.0), 1.0),
        Err(NiError::GridTooLarge { nx, ny, max }) if nx == 2001.0 && ny == 2001.0 && max == grid::MAX_CELLS
    ));
    assert!(matches!(ScanGrid::new(zero, Vec2::new(1e300, 1e300), 1e-300), Err(NiError::GridTooLarge { .. })));
}

#[test]
fn scan_counts_saturate() {
    let mut g = ScanGrid::new(Vec2::zeros(), Vec2::new(2.0, 2.0), 1.0).unwrap();
    let pose = Pose2::new(-1.0, 1.0, 0.0);
    let sector = Sector::new(10.0, 1.0).unwrap();
    for _ in 0..(u32::from(u16::MAX) + 10) {
        g.record_scan(&pose, &sector);
    }
    assert_eq!(g.scans(&Vec2::new(1.5, 1.5)), u16::MAX);
    assert!(g.counts().iter().all(|&c| c == u16::MAX));
    // A non-finite pose records nothing (and does not panic).
    let mut h = ScanGrid::new(Vec2::zeros(), Vec2::new(2.0, 2.0), 1.0).unwrap();
    h.record_scan(&Pose2::new(f64::NAN, 0.0, 0.0), &sector);
    assert!(h.counts().iter().all(|&c| c == 0));
}

#[test]
fn weighted_scan_count_reads_scanned_unscanned_and_point_cells() {
    let mut grid = ScanGrid::new(Vec2::new(-50.0, -50.0), Vec2::new(50.0, 50.0), 1.0).unwrap();
    // Three scans of a wide footprint from the origin: every cell centre with x > 0 and |x| ≤ 40 m
    // within ±2.5 rad of +x is scanned three times.
    let sector = Sector::new(40.0, 2.5).unwrap();
    for _ in 0..3 {
        grid.record_scan(&Pose2::identity(), &sector);
    }
    let k = 5.991;
    // Entirely inside the scanned region (the ellipse reaches ≤ 2.45·1.5 m from (20, 0)): exactly 3.
    let inside = Gaussian2::new(Vec2::new(20.0, 0.0), Mat2::new(2.25, 0.5, 0.5, 1.0)).unwrap();
    assert!((grid.weighted_scan_count(&inside, k) - 3.0).abs() < 1e-12);
    // Entirely in the unscanned region behind the sensor: 0.
    let behind = Gaussian2::new(Vec2::new(-30.0, 0.0), Mat2::new(2.25, 0.5, 0.5, 1.0)).unwrap();
    assert_eq!(grid.weighted_scan_count(&behind, k), 0.0);
    // Half in, half out of the grid (x from 47 to 53 m, the grid stops at 50): outside cells have weight
    // but no scans, and the inside ones were never scanned (beyond 40 m): 0.
    let edge = Gaussian2::new(Vec2::new(50.0, 0.0), Mat2::new(1.0, 0.0, 0.0, 1.0)).unwrap();
    assert_eq!(grid.weighted_scan_count(&edge, k), 0.0);
    // A point mass reads its cell; so does a Gaussian much smaller than a cell.
    let point = Gaussian2::new(Vec2::new(10.3, 0.7), Mat2::zeros()).unwrap();
    assert_eq!(grid.weighted_scan_count(&point, k), 3.0);
    let tiny = Gaussian2::new(Vec2::new(-10.3, 0.7), Mat2::identity() * 1e-6).unwrap();
    assert_eq!(grid.weighted_scan_count(&tiny, k), 0.0);
    assert_eq!(grid.weighted_scan_count(&point, 0.0), 3.0);
    assert_eq!(grid.weighted_scan_count(&point, f64::NAN), 3.0);
    // A Gaussian straddling the boundary of the scanned region: strictly between.
    let straddle = Gaussian2::new(Vec2::new(40.0, 0.0), Mat2::new(4.0, 0.0, 0.0, 4.0)).unwrap();
    let s = grid.weighted_scan_count(&straddle, k);
    assert!(s > 0.5 && s < 2.5, "ŝ = {s}");
    // A Gaussian far larger than the grid: finite, within [0, 3], and the normaliser counts the
    // mass outside the grid (almost all of it), so ŝ is small.
    let huge = Gaussian2::new(Vec2::zeros(), Mat2::identity() * 1e6).unwrap();
    let s = grid.weighted_scan_count(&huge, k);
    assert!((0.0..0.05).contains(&s), "ŝ = {s}");
    // Non-finite: 0.
    let nan = Gaussian2::new_unchecked(Vec2::new(f64::NAN, 0.0), Mat2::identity());
    assert_eq!(grid.weighted_scan_count(&nan, k), 0.0);
}

#[test]
fn visibility_filter_fixed_points_and_rate() {
    let a = 0.1;
    let f = VisibilityFilter::new(a).unwrap();
    let v_ap = 0.9;
    let mut v = f.start(v_ap);
    assert_eq!(v, v_ap);
    // y ≡ 0: v_t = (1 − a)^t · v_ap.
    for t in 1..=50 {
        v = f.update(v, false);
        assert!((v - (1.0 - a).powi(t) * v_ap).abs() < 1e-14, "t {t}");
    }
    // y ≡ 1: v_t − 1 = (1 − a)^t (v_0 − 1).
    let v0 = v;
    for t in 1..=50 {
        v = f.update(v, true);
        assert!((v - (1.0 - (1.0 - a).powi(t) * (1.0 - v0))).abs() < 1e-14, "t {t}");
    }
    // Fixed points.
    assert_eq!(f.update(1.0, true), 1.0);
    assert_eq!(f.update(0.0, false), 0.0);
    // a = 0 freezes, a = 1 follows the last scan.
    assert_eq!(VisibilityFilter::new(0.0).unwrap().update(0.7, true), 0.7);
    assert_eq!(VisibilityFilter::new(1.0).unwrap().update(0.7, false), 0.0);
    for bad in [-0.1, 1.1, f64::NAN] {
        assert!(matches!(VisibilityFilter::new(bad), Err(NiError::OutOfRange { .. })), "{bad}");
    }
    assert!(matches!(VisibilityFilter::new(2.0), Err(NiError::OutOfRange { value, .. }) if value == 2.0));
}

#[test]
fn ln_miss_is_ln_one_minus_vp_with_a_floor() {
    assert_eq!(ln_miss(1.0, 1.0, 1e-9), 1e-9f64.ln());
    assert!(ln_miss(1.0, 1.0, 1e-9).is_finite());
    assert!((ln_miss(0.9, 0.5, 1e-9) - (0.55f64).ln()).abs() < 1e-15);
    assert_eq!(ln_miss(0.0, 1.0, 1e-9), 0.0);
    assert_eq!(ln_miss(0.9, 0.0, 1e-9), 0.0);
    // Small products keep their precision (ln_1p): ln(1 − 1e-20) = −1e-20.
    assert!((ln_miss(1e-10, 1e-10, 1e-9) + 1e-20).abs() < 1e-35);
    // Clamping: out-of-range inputs act as their nearest valid value, NaN as 0.
    assert_eq!(ln_miss(2.0, 1.0, 1e-9), 1e-9f64.ln());
    assert_eq!(ln_miss(f64::NAN, 1.0, 1e-9), 0.0);
    assert_eq!(ln_miss(1.0, 1.0, 0.0), f64::MIN_POSITIVE.ln());
    assert!(ln_miss(1.0, 1.0, f64::NAN).is_finite());
}

/// The grid's counterpart of "P → 1 deep inside, → 0 far outside": after one
/// scan from the origin, a tight Gaussian at (R/2, 0) has ŝ = 1 (so with
/// n_d = 1 its miss probability is 1 − v, as for P = 1), and one at (−3R, 0)
/// or behind the apex has ŝ = 0 (no NI). Cells of R/100 keep the cell centre
/// nearest (R/2, 0) within R/140 of it, far inside the sector.
#[test]
fn grid_tight_inside_reads_one_scan_far_reads_none() {
    for (r, a) in [(1.0, 0.05), (20.0, PI / 8.0), (50.0, 3.0), (7.0, 1.6)] {
        let sector = Sector::new(r, a).unwrap();
        let mut grid = ScanGrid::new(Vec2::new(-4.0 * r, -2.0 * r), Vec2::new(2.0 * r, 2.0 * r), r / 100.0).unwrap();
        grid.record_scan(&Pose2::identity(), &sector);
        let k = 5.991;
        let tight = |x: f64, y: f64| Gaussian2::new(Vec2::new(x, y), Mat2::identity() * 1e-6).unwrap();
        let s_in = grid.weighted_scan_count(&tight(r / 2.0, 0.0), k);
        assert_eq!(s_in, 1.0, "R {r} α {a}");
        assert!((not_confirmed_probability(s_in, 0.9, 1) - 0.1).abs() < 1e-15);
        let far = Gaussian2::new(Vec2::new(-3.0 * r, 0.0), Mat2::identity() * (r / 4.0).powi(2)).unwrap();
        assert_eq!(grid.weighted_scan_count(&far, k), 0.0, "R {r} α {a}");
        if a < PI / 2.0 {
            assert_eq!(grid.weighted_scan_count(&tight(-r / 2.0, 0.0), k), 0.0);
        }
        assert_eq!(grid_feature_term(0.0, 0, 0.9, 1, 1e-12), 0.0);
    }
}

/// A random grid: origin, extent, cell size and a few recorded scans.
fn scanned_grid() -> impl Strategy<Value = ScanGrid> {
    let scan = (-30.0..70.0f64, -30.0..70.0f64, -PI..PI, 1.0..30.0f64, 0.05..3.0f64);
    ((-20.0..20.0f64, -20.0..20.0f64), (1.0..40.0f64, 1.0..40.0f64), 0.3..3.0f64, prop::collection::vec(scan, 0..4))
        .prop_map(|((ox, oy), (w, h), cell, scans)| {
            let mut grid =
                ScanGrid::new(Vec2::new(ox, oy), Vec2::new(ox + w, oy + h), cell).expect("valid test fixture");
            for (x, y, t, r, a) in scans {
                grid.record_scan(&Pose2::new(x, y, t), &Sector::new(r, a).expect("valid test fixture"));
            }
            grid
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(0x12c774), failure_persistence: None, ..ProptestConfig::default() })]

    /// The one-extra-scan query equals cloning, scanning and querying, to the
    /// last bit: both visit the same cells in the same order with the same
    /// counts. Gaussians range from far below a cell (the fallback to the
    /// mean's cell) to several metres, with means up to a fifth of the grid
    /// outside it (ellipses partly or wholly outside the grid); the extra scan
    /// is either aimed at the mean from up to 1.2 R away (so that it usually
    /// covers part of the ellipse) or taken from anywhere around the grid.
    #[test]
    fn weighted_scan_count_with_scan_is_clone_scan_query(
        grid in scanned_grid(),
        (fx, fy) in (-0.2..1.2f64, -0.2..1.2f64),
        (l1, l2, phi, k) in (-2.5..0.8f64, -2.5..0.8f64, 0.0..PI, 0.5..30.0f64),
        (aimed, px, py, pt) in (prop::bool::ANY, -0.5..1.5f64, -0.5..1.5f64, -PI..PI),
        (r, a, reach, jitter) in (1.0..30.0f64, 0.05..3.0f64, 0.0..1.2f64, -1.0..1.0f64),
    ) {
        let (o, size) = (grid.origin(), Vec2::new(grid.nx() as f64, grid.ny() as f64) * grid.cell());
        let mean = Vec2::new(o[0] + fx * size[0], o[1] + fy * size[1]);
        let (s1, s2) = (10f64.powf(l1), 10f64.powf(l2));
        let (sp, cp) = phi.sin_cos();
        let rot = Mat2::new(cp, -sp, sp, cp);
        let cov = rot * Mat2::new(s1 * s1, 0.0, 0.0, s2 * s2) * rot.transpose();
        let g = Gaussian2::new_unchecked(mean, (cov + cov.transpose()) * 0.5);
        let pose = if aimed {
            // From `reach·R` away along the bearing pt, heading at the mean to within (α + 0.5)·jitter.
            let (sb, cb) = pt.sin_cos();
            Pose2::new(mean[0] - reach * r * cb, mean[1] - reach * r * sb, pt + (a + 0.5) * jitter)
        } else {
            Pose2::new(o[0] + px * size[0], o[1] + py * size[1], pt)
        };
        let sector = Sector::new(r, a).unwrap();
        let fast = grid.weighted_scan_count_with_scan(&g, k, &pose, &sector);
        let mut scanned = grid.clone();
        scanned.record_scan(&pose, &sector);
        let slow = scanned.weighted_scan_count(&g, k);
        prop_assert_eq!(fast.to_bits(), slow.to_bits(), "with_scan {} vs clone + scan {}", fast, slow);
        // The grid is untouched, and the extra scan adds between 0 and 1 (a convex combination of 0/1 increments).
        let before = grid.weighted_scan_count(&g, k);
        prop_assert!(fast >= before - 1e-12 && fast <= before + 1.0 + 1e-12, "{before} → {fast}");
    }
}

/// The same identity at the edges: saturated counts, a non-finite pose, a
/// Gaussian far larger than the grid (the continuous normaliser), a point
/// mass (the mean's cell, inside and outside the grid), a non-finite
/// Gaussian and `k ≤ 0`.
#[test]
fn weighted_scan_count_with_scan_edge_cases() {
    let check = |grid: &ScanGrid, g: &Gaussian2, k: f64, pose: &Pose2, sector: &Sector| {
        let mut scanned = grid.clone();
        scanned.record_scan(pose, sector);
        let (fast, slow) = (grid.weighted_scan_count_with_scan(g, k, pose, sector), scanned.weighted_scan_count(g, k));
        assert_eq!(fast.to_bits(), slow.to_bits(), "{g:?} k {k} {pose:?}: {fast} vs {slow}");
        fast
    };
    let k = 5.991;
    let sector = Sector::new(10.0, 1.0).unwrap();
    let pose = Pose2::new(-1.0, 1.0, 0.0);
    // Saturated: every cell at u16::MAX stays there.
    let mut sat = ScanGrid::new(Vec2::zeros(), Vec2::new(2.0, 2.0), 1.0).unwrap();
    for _ in 0..u32::from(u16::MAX) {
        sat.record_scan(&pose, &sector);
    }
    assert!(sat.counts().iter().all(|&c| c == u16::MAX));
    let g = Gaussian2::new(Vec2::new(1.5, 1.5), Mat2::identity() * 0.5).unwrap();
    assert_eq!(check(&sat, &g, k, &pose, &sector), f64::from(u16::MAX));
    // One below saturation: the extra scan reaches it.
    let mut near = ScanGrid::new(Vec2::zeros(), Vec2::new(2.0, 2.0), 1.0).unwrap();
    for _ in 0..u32::from(u16::MAX) - 1 {
        near.record_scan(&pose, &sector);
    }
    assert_eq!(check(&near, &g, k, &pose, &sector), f64::from(u16::MAX));
    let mut grid = ScanGrid::new(Vec2::new(-50.0, -50.0), Vec2::new(50.0, 50.0), 1.0).unwrap();
    grid.record_scan(&Pose2::identity(), &Sector::new(40.0, 2.5).unwrap());
    let scan = (Pose2::new(10.0, -5.0, 1.4), Sector::new(30.0, 0.4).unwrap());
    let nan_pose = Pose2::new(f64::NAN, 0.0, 0.0);
    let cases = [
        Gaussian2::new(Vec2::new(12.0, 3.0), Mat2::new(4.0, 1.0, 1.0, 2.0)).unwrap(),
        Gaussian2::new(Vec2::zeros(), Mat2::identity() * 1e6).unwrap(),
        Gaussian2::new(Vec2::new(10.3, 0.7), Mat2::zeros()).unwrap(),
        Gaussian2::new(Vec2::new(80.0, 0.7), Mat2::zeros()).unwrap(),
        Gaussian2::new(Vec2::new(49.0, 10.0), Mat2::identity() * 9.0).unwrap(),
        Gaussian2::new_unchecked(Vec2::new(f64::NAN, 0.0), Mat2::identity()),
    ];
    for g in &cases {
        for kk in [k, 0.0, f64::NAN] {
            check(&grid, g, kk, &scan.0, &scan.1);
            check(&grid, g, kk, &nan_pose, &scan.1);
        }
    }
    // The point mass at (10.3, 0.7) lies in the extra scan's footprint: its cell reads 1 + 1.
    assert!(scan.1.contains(&scan.0, &grid.cell_center(60, 50)));
    assert_eq!(grid.weighted_scan_count_with_scan(&cases[2], k, &scan.0, &scan.1), 2.0);
    assert_eq!(grid.weighted_scan_count(&cases[2], k), 1.0);
}
