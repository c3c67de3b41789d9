//! The detection-probability footprint model: `E_h[P_D]` of a
//! [`DetectionTable`] three ways, against the thesis' sector mass and against
//! an independent brute-force quadrature; masks; the adapter's contract.

use crate::common;
use common::{fixed, gaussian};

use naps_geometry::{Footprint, Gaussian2, Mat2, Sector, Vec2};
use naps_negative_info::{
    AnnularSector, DetectionFootprint, DetectionTable, Exact, ExpectedDetection, FootprintProbability, MonteCarlo,
    NiError, WhitenedGrid,
};
use proptest::prelude::*;
use std::f64::consts::PI;

/// A sector of range 1–50 m and half-angle 0.05–3.0 rad, with a Gaussian
/// whose mean lies within 2R of the apex and standard deviations log-uniform
/// in [1e-3, 20] m (as tests/it/footprint.rs).
fn case_strategy() -> impl Strategy<Value = (Gaussian2, Sector)> {
    (1.0..50.0f64, 0.05..3.0f64).prop_flat_map(|(r, a)| {
        let sector = Sector::new(r, a).expect("valid sector");
        (0.0..2.0 * r, -PI..PI, -3.0..1.301f64, -3.0..1.301f64, 0.0..PI).prop_map(move |(rho, b, l1, l2, th)| {
            (gaussian(rho * b.cos(), rho * b.sin(), 10f64.powf(l1), 10f64.powf(l2), th), sector)
        })
    })
}

/// A camera-like table: ranges [0.5, 8] m in 4 rows, asymmetric bearings
/// [−0.6, 0.55] rad in 3 columns, one zero cell, `P_D` falling with range.
fn camera_table() -> DetectionTable {
    DetectionTable::new(
        vec![0.5, 1.5, 3.0, 5.0, 8.0],
        vec![-0.6, -0.2, 0.1, 0.55],
        vec![
            0.30, 0.45, 0.40, //
            0.35, 0.50, 0.00, //
            0.25, 0.33, 0.28, //
            0.10, 0.15, 0.07,
        ],
    )
    .expect("valid table")
}

/// The table with every value squared (for `E[P_D²]`).
fn squared(table: &DetectionTable) -> DetectionTable {
    let values = table.values().iter().map(|v| v * v).collect();
    DetectionTable::new(table.range_edges().to_vec(), table.bearing_edges().to_vec(), values).expect("squared table")
}

/// Gaussians around the camera table: mean within its bounding annular sector
/// widened by 1 m and 0.3 rad, standard deviations log-uniform in [0.05, 2] m.
fn camera_gaussian() -> impl Strategy<Value = Gaussian2> {
    (0.0..9.0f64, -0.9..0.85f64, -1.3..0.301f64, -1.3..0.301f64, 0.0..PI)
        .prop_map(|(r, b, l1, l2, th)| gaussian(r * b.cos(), r * b.sin(), 10f64.powf(l1), 10f64.powf(l2), th))
}

/// Brute force: `Σ_cells P_D · ∫∫ N(r·u(b)) r dr db` by the polar midpoint
/// rule on each cell, `h` metres in range and `h/r₁` radians in bearing.
fn polar_midpoint(table: &DetectionTable, g: &Gaussian2, h: f64) -> f64 {
    let (r, b) = (table.range_edges(), table.bearing_edges());
    let info = g.cov.try_inverse().expect("invertible covariance");
    let norm = 1.0 / (2.0 * PI * g.cov.determinant().sqrt());
    let mut total = 0.0;
    for i in 0..table.range_bins() {
        for j in 0..table.bearing_bins() {
            let v = table.value(i, j).expect("cell");
            if v == 0.0 {
                continue;
            }
            let nr = ((r[i + 1] - r[i]) / h).ceil() as usize;
            let nb = ((b[j + 1] - b[j]) * r[i + 1] / h).ceil() as usize;
            let (hr, hb) = ((r[i + 1] - r[i]) / nr as f64, (b[j + 1] - b[j]) / nb as f64);
            let mut cell = 0.0;
            for k in 0..nr {
                let rr = r[i] + (k as f64 + 0.5) * hr;
                for l in 0..nb {
                    let bb = b[j] + (l as f64 + 0.5) * hb;
                    let d = Vec2::new(rr * bb.cos(), rr * bb.sin()) - g.mean;
                    cell += (-0.5 * d.dot(&(info * d))).exp() * rr;
                }
            }
            total += v * cell * norm * hr * hb;
        }
    }
    total
}

proptest! {
    #![proptest_config(fixed(96, 0xD37E))]

    /// With `P_D = v` on the sector, the exact `E[P_D]` is `v·P_f` of the
    /// thesis, computed by `Exact` on the sector (the adapter, clipped to that
    /// sector, and the unclipped expectation alike).
    #[test]
    fn constant_table_exact_is_v_times_the_sector_mass((g, sector) in case_strategy(), v in 0.0..=1.0f64) {
        let exact = Exact::new(1e-11).unwrap();
        let reference = v * exact.probability(&g, &sector);
        let table = DetectionTable::constant(&sector, v).unwrap();
        let adapter = DetectionFootprint::new(table.clone(), ExpectedDetection::Exact(exact));
        let clipped = adapter.probability(&g, &sector);
        let plane = ExpectedDetection::Exact(exact).expected(&table, &g);
        prop_assert!((clipped - reference).abs() <= 1e-10, "adapter {clipped} vs v·P {reference}");
        prop_assert!((plane - reference).abs() <= 1e-10, "unclipped {plane} vs v·P {reference}");
    }

    /// The Monte Carlo and grid adapters on a constant table are `v` times
    /// the same method's estimate of the sector mass (same gate, same points).
    #[test]
    fn constant_table_mc_and_grid_are_v_times_their_sector_estimate((g, sector) in case_strategy(), v in 0.0..=1.0f64) {
        let table = DetectionTable::constant(&sector, v).unwrap();
        let mc = MonteCarlo::new(512, 20110509, 0.95).unwrap();
        let grid = WhitenedGrid::new(24, 4.5).unwrap();
        let (mc_ref, grid_ref) = (v * mc.probability(&g, &sector), v * grid.probability(&g, &sector));
        let pd_mc = DetectionFootprint::new(table.clone(), ExpectedDetection::MonteCarlo(mc)).probability(&g, &sector);
        let pd_grid = DetectionFootprint::new(table, ExpectedDetection::Grid(grid)).probability(&g, &sector);
        prop_assert!((pd_mc - mc_ref).abs() <= 1e-12, "pd-monte_carlo {pd_mc} vs v·MC {mc_ref}");
        prop_assert!((pd_grid - grid_ref).abs() <= 1e-12, "pd-grid {pd_grid} vs v·grid {grid_ref}");
    }
}

/// A table of several cells: the exact expectation against the brute-force
/// polar midpoint rule. The midpoint rule's error on a cell is about
/// `(h²/24)·∫(|∂²_r f| + |∂²_s f|) dA ≲ (h²/12)/σ_min²` of the mass; with
/// `h` = 2.5 mm and `σ_min ≥ 0.3` m that is below 6·10⁻⁶ (the cells' edges
/// are the rule's edges, so no step falls inside a panel). Checked with `h`
/// and `h/2` agreeing to that level too.
#[test]
fn several_cells_exact_matches_brute_force_polar_quadrature() {
    let table = camera_table();
    let exact = ExpectedDetection::Exact(Exact::new(1e-9).unwrap());
    let cases = [
        gaussian(2.0, 0.0, 0.4, 0.3, 0.2),
        gaussian(3.1, -0.5, 0.6, 0.3, 1.0),
        gaussian(1.2, 0.4, 0.3, 0.3, 0.0),
        gaussian(6.0, 1.5, 1.5, 0.5, 2.0),
        gaussian(0.3, 0.0, 0.5, 0.4, 0.7),
    ];
    for g in cases {
        let e = exact.expected(&table, &g);
        let estimate = ExpectedDetection::exact_estimate(&Exact::new(1e-9).unwrap(), &table, &g).unwrap();
        assert!(estimate.converged && estimate.error <= 1e-9, "{estimate:?}");
        assert_eq!(estimate.value, e);
        let (coarse, fine) = (polar_midpoint(&table, &g, 5e-3), polar_midpoint(&table, &g, 2.5e-3));
        assert!((coarse - fine).abs() < 2e-5, "brute force not converged: {coarse} vs {fine}");
        assert!((e - fine).abs() < 6e-6, "{g:?}: exact {e} vs brute force {fine}");
        assert!(e > 1e-3, "a case that tests nothing: {e}");
    }
}

proptest! {
    #![proptest_config(fixed(128, 0x4D43))]

    /// Monte Carlo within 4 standard errors of exact. With the fixed point
    /// set the error behaves as that of n independent draws of `P_D(x)`:
    /// `SE = √((E[P_D²] − E[P_D]²)/n)`, both moments exact (the second from the
    /// table of squared values). Where the gate (95 % ellipse) rejects, exact
    /// is at most the mass outside the ellipse times max `P_D`.
    #[test]
    fn several_cells_monte_carlo_is_within_four_standard_errors(g in camera_gaussian()) {
        let table = camera_table();
        let n = 4096;
        let mc = MonteCarlo::new(n, 20110509, 0.95).unwrap();
        let exact = Exact::new(1e-10).unwrap();
        let e1 = ExpectedDetection::Exact(exact).expected(&table, &g);
        let e2 = ExpectedDetection::Exact(exact).expected(&squared(&table), &g);
        let se = ((e2 - e1 * e1).max(0.0) / n as f64).sqrt();
        let m = ExpectedDetection::MonteCarlo(mc).expected(&table, &g);
        if m == 0.0 && e1 > 4.0 * se + 1e-9 {
            prop_assert!(e1 <= 0.05 * table.max_value() + 1e-9, "gated out, yet exact {e1}");
        } else {
            prop_assert!((m - e1).abs() <= 4.0 * se + 1e-9, "MC {m} vs exact {e1} (SE {se})");
        }
    }
}

/// The grid (k = 5) against exact on 300 Gaussians around the camera table
/// (a fixed Pcg64 stream; the distribution of `camera_gaussian`).
///
/// Its error sits at the table's steps: a whitened cell straddling a step
/// misplaces at most its weight times the jump, and in the worst case a
/// whole row of cells runs along a step, about `φ(0)·h ≈ 0.4·h` of the mass
/// times the jump (≤ max P_D). The bound tested is `0.5·h·max P_D` (0.039 at
/// n = 64, 0.0098 at n = 256; measured on 2000 such cases: max 1.1·10⁻² and
/// 2.1·10⁻³, mean 4.9·10⁻⁴ and 5.6·10⁻⁵). Off the worst case the error falls
/// faster than h: the mean error at n = 256 must be below a quarter of that
/// at n = 64.
#[test]
fn several_cells_grid_is_within_its_bound() {
    use rand::{Rng, SeedableRng};
    let table = camera_table();
    let exact = ExpectedDetection::Exact(Exact::new(1e-10).unwrap());
    let mut rng = rand_pcg::Pcg64::seed_from_u64(0x6121);
    let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let sizes = [64usize, 256];
    let mut mean = [0.0; 2];
    let cases = 300;
    for _ in 0..cases {
        let (r, b) = (9.0 * u(), -0.9 + 1.75 * u());
        let (l1, l2, th) = (-1.3 + 1.6 * u(), -1.3 + 1.6 * u(), PI * u());
        let g = gaussian(r * b.cos(), r * b.sin(), 10f64.powf(l1), 10f64.powf(l2), th);
        let e = exact.expected(&table, &g);
        for (k, &n) in sizes.iter().enumerate() {
            let q = ExpectedDetection::Grid(WhitenedGrid::new(n, 5.0).unwrap()).expected(&table, &g);
            let bound = 0.5 * (10.0 / n as f64) * table.max_value();
            assert!((q - e).abs() <= bound, "n {n}: grid {q} vs exact {e} for {g:?}");
            mean[k] += (q - e).abs() / cases as f64;
        }
    }
    assert!(mean[1] < 0.25 * mean[0], "mean errors {mean:?}");
}

/// An `f64` that is often not finite.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -20.0..20.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => any::<f64>(),
    ]
}

proptest! {
    #![proptest_config(fixed(256, 0xBAD0))]

    /// Every method returns a value in `[0, max P_D]`, never NaN, for any
    /// mean and covariance entries (non-finite, not PSD, huge) and any
    /// footprint of the table's bounding sector.
    #[test]
    fn results_lie_in_zero_to_max_for_any_input(
        m in (wild(), wild()), c in (wild(), wild(), wild()), apex in -3.0..0.0f64, range in wild(), bearing in wild(),
    ) {
        let table = camera_table();
        let sector = table.bounding_sector().unwrap();
        let g = Gaussian2::new_unchecked(Vec2::new(m.0, m.1), Mat2::new(c.0, c.1, c.1, c.2));
        let footprint = Footprint::swept(sector, &[Vec2::new(apex, 0.0), Vec2::zeros()]).unwrap();
        let methods = [
            ExpectedDetection::Exact(Exact::new(1e-6).unwrap()),
            ExpectedDetection::MonteCarlo(MonteCarlo::new(128, 1, 0.95).unwrap()),
            ExpectedDetection::Grid(WhitenedGrid::new(16, 4.0).unwrap()),
        ];
        for method in methods {
            let adapter = DetectionFootprint::new(table.clone(), method.clone());
            for p in [
                method.expected(&table, &g),
                adapter.probability(&g, &sector),
                adapter.swept_probability(&g, &footprint),
            ] {
                prop_assert!((0.0..=table.max_value()).contains(&p), "{}: {p} for {g:?}", adapter.name());
            }
        }
        let p = table.p_detect(range, bearing);
        prop_assert!((0.0..=table.max_value()).contains(&p));
    }
}

/// The profile's blind interval of robot 1, [−0.591, −0.3], on its 0.1 rad
/// bearing edges: −0.591 falls inside the bin [−0.6, −0.5], which is split
/// there; −0.3 is an edge already.
#[test]
fn a_mask_edge_inside_a_bin_splits_it() {
    let edges = vec![-0.8, -0.7, -0.6, -0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8];
    let table = DetectionTable::new(vec![0.0, 4.5, 9.0], edges, vec![0.4; 32]).unwrap();
    let masked = table.with_mask(&[(-0.591, -0.3)]).unwrap();
    assert!(masked.bearing_edges().contains(&-0.591), "{:?}", masked.bearing_edges());
    assert_eq!(masked.bearing_bins(), 17, "exactly one bin split");
    let eps = 1e-9;
    for r in [1.0, 6.0] {
        assert_eq!(masked.p_detect(r, -0.591 - eps), 0.4, "just outside the lower edge");
        assert_eq!(masked.p_detect(r, -0.591 + eps), 0.0, "just inside the lower edge");
        assert_eq!(masked.p_detect(r, -0.45), 0.0);
        assert_eq!(masked.p_detect(r, -0.3 - eps), 0.0, "just inside the upper edge");
        assert_eq!(masked.p_detect(r, -0.3 + eps), 0.4, "just outside the upper edge");
        assert_eq!(masked.p_detect(r, 0.2), 0.4);
    }
    // Two masks meeting at the split edge: the support starts exactly at −0.3.
    let both = table.with_mask(&[(-0.591, -0.3), (-0.8, -0.591)]).unwrap();
    assert_eq!(both.support(), Some((0.0, 9.0, -0.3, 0.8)));
    // A mask beyond the table changes nothing.
    assert_eq!(table.with_mask(&[(1.0, 2.0)]).unwrap(), table);
}

proptest! {
    #![proptest_config(fixed(128, 0x3A5C))]

    /// Masking only zeros values: outside the mask `p_detect` is unchanged,
    /// inside it is 0; `E[P_D]` does not grow (exactly for Monte Carlo and the
    /// grid, whose points are the same; within the two tolerances for exact).
    #[test]
    fn masking_is_exact_and_monotone(
        lo in -0.9..0.6f64, width in 0.0..0.6f64, lo2 in -0.9..0.6f64, width2 in 0.0..0.3f64,
        g in camera_gaussian(), probe in (0.0..9.0f64, -0.7..0.7f64),
    ) {
        let table = camera_table();
        let mask = [(lo, lo + width), (lo2, lo2 + width2)];
        let masked = table.with_mask(&mask).unwrap();
        let (r, b) = probe;
        let in_mask = mask.iter().any(|&(l, h)| l <= b && b <= h);
        let near_edge = mask.iter().any(|&(l, h)| (b - l).abs() < 1e-12 || (b - h).abs() < 1e-12);
        if !near_edge {
            let want = if in_mask { 0.0 } else { table.p_detect(r, b) };
            prop_assert_eq!(masked.p_detect(r, b), want);
        }
        let tol = 1e-8;
        let exact = ExpectedDetection::Exact(Exact::new(tol).unwrap());
        prop_assert!(exact.expected(&masked, &g) <= exact.expected(&table, &g) + 2.0 * tol);
        for method in [
            ExpectedDetection::MonteCarlo(MonteCarlo::new(256, 5, 0.95).unwrap()),
            ExpectedDetection::Grid(WhitenedGrid::new(32, 5.0).unwrap()),
        ] {
            prop_assert!(method.expected(&masked, &g) <= method.expected(&table, &g));
        }
    }
}

#[test]
fn support_and_bounding_sector() {
    let table = camera_table();
    assert_eq!(table.support(), Some((0.5, 8.0, -0.6, 0.55)));
    let s = table.bounding_sector().unwrap();
    assert_eq!((s.range(), s.half_angle()), (8.0, 0.6));
    // A zero border shrinks the support; an all-zero table has none.
    let bordered =
        DetectionTable::new(vec![0.0, 1.0, 2.0, 3.0], vec![-1.0, 0.0, 0.5], vec![0.0, 0.0, 0.3, 0.0, 0.0, 0.0])
            .unwrap();
    assert_eq!(bordered.support(), Some((1.0, 2.0, -1.0, 0.0)));
    assert_eq!(bordered.bounding_sector().map(|s| (s.range(), s.half_angle())), Some((2.0, 1.0)));
    let zero = DetectionTable::new(vec![0.0, 1.0], vec![-1.0, 1.0], vec![0.0]).unwrap();
    assert_eq!((zero.support(), zero.bounding_sector()), (None, None));
}

/// The adapter counts `P_D` only inside the sector it is given: with the
/// bounding sector nothing is clipped; with a smaller one the value drops and
/// a feature whose `k`-ellipse misses that sector gets exactly 0 (the
/// tree's prefilter may skip it).
#[test]
fn adapter_is_clipped_to_its_sector_and_keeps_the_prefilter_promise() {
    let table = camera_table();
    let full = table.bounding_sector().unwrap();
    let narrow = Sector::new(4.0, 0.15).unwrap();
    let g = gaussian(3.0, 0.35, 0.6, 0.4, 0.3);
    for method in [
        ExpectedDetection::Exact(Exact::new(1e-9).unwrap()),
        ExpectedDetection::MonteCarlo(MonteCarlo::new(2048, 3, 0.95).unwrap()),
        ExpectedDetection::Grid(WhitenedGrid::new(48, 5.0).unwrap()),
    ] {
        let adapter = DetectionFootprint::new(table.clone(), method.clone());
        let (plane, in_full, in_narrow) =
            (method.expected(&table, &g), adapter.probability(&g, &full), adapter.probability(&g, &narrow));
        assert!((plane - in_full).abs() <= 1e-9, "{}: {plane} vs {in_full}", adapter.name());
        assert!(in_narrow < in_full - 0.01, "{}: {in_narrow} vs {in_full}", adapter.name());
        let k = adapter.negligible_beyond().unwrap();
        // In the table's support, 2 m = 20σ beyond the narrow sector's arc: its k-ellipse misses.
        let off = gaussian(6.0, 0.0, 0.1, 0.1, 0.0);
        assert!(!narrow.ellipse_meets(&off, k));
        assert!((method.expected(&table, &off) - 0.15).abs() < 0.01, "{}", adapter.name());
        assert_eq!(adapter.probability(&off, &narrow), 0.0, "{}", adapter.name());
    }
}

/// A swept footprint: the camera's one frame is at the last sweep's apex.
#[test]
fn swept_footprint_uses_the_last_sweep() {
    let table = camera_table();
    let sector = table.bounding_sector().unwrap();
    let g = gaussian(2.5, 0.2, 0.5, 0.3, 0.4);
    let apexes = [Vec2::new(-1.0, 0.0), Vec2::new(-0.5, 0.1), Vec2::new(0.3, -0.2)];
    let footprint = Footprint::swept(sector, &apexes).unwrap();
    let last = Gaussian2::new_unchecked(g.mean - apexes[2], g.cov);
    for method in [
        ExpectedDetection::Exact(Exact::new(1e-9).unwrap()),
        ExpectedDetection::MonteCarlo(MonteCarlo::new(512, 3, 0.95).unwrap()),
        ExpectedDetection::Grid(WhitenedGrid::new(32, 5.0).unwrap()),
    ] {
        let adapter = DetectionFootprint::new(table.clone(), method);
        let swept = adapter.swept_probability(&g, &footprint);
        assert_eq!(swept, adapter.probability(&last, &sector), "{}", adapter.name());
        assert_ne!(swept, adapter.probability(&g, &sector), "{}: the apex matters here", adapter.name());
        assert_eq!(adapter.swept_probability(&g, &Footprint::single(sector)), adapter.probability(&g, &sector));
    }
}

/// Annular cells add up: the mass of `[r₀, r₂] × [b₀, b₂]` is the sum of its
/// four sub-cells (the inner radius and asymmetric bearings of the shared
/// integrand), and an annulus is the difference of two sectors.
#[test]
fn annular_cells_add_up() {
    let exact = Exact::new(1e-12).unwrap();
    for g in [gaussian(2.0, 0.3, 0.5, 0.2, 0.4), gaussian(0.5, -0.2, 1.0, 0.1, 2.0), gaussian(-1.0, 0.0, 2.0, 2.0, 0.0)]
    {
        let whole = exact.annular_estimate(&g, &AnnularSector::new(0.7, 3.0, -0.4, 1.1).unwrap()).unwrap().value;
        let parts: f64 = [(0.7, 1.9, -0.4, 0.2), (1.9, 3.0, -0.4, 0.2), (0.7, 1.9, 0.2, 1.1), (1.9, 3.0, 0.2, 1.1)]
            .iter()
            .map(|&(a, b, c, d)| exact.annular_estimate(&g, &AnnularSector::new(a, b, c, d).unwrap()).unwrap().value)
            .sum();
        assert!((whole - parts).abs() < 1e-11, "{whole} vs {parts}");
        let ring = exact.annular_estimate(&g, &AnnularSector::new(1.0, 2.5, -0.8, 0.8).unwrap()).unwrap().value;
        let outer = exact.probability(&g, &Sector::new(2.5, 0.8).unwrap());
        let inner = exact.probability(&g, &Sector::new(1.0, 0.8).unwrap());
        assert!((ring - (outer - inner)).abs() < 1e-11, "{ring} vs {outer} − {inner}");
        assert!(ring > 1e-4);
    }
}

#[test]
fn whitened_grid_weights_and_sector_quadrature() {
    let grid = WhitenedGrid::new(64, 5.0).unwrap();
    let w: f64 = grid.weights().iter().sum();
    let want = 1.0 - 2.0 * 0.5 * statrs::function::erf::erfc(5.0 / std::f64::consts::SQRT_2);
    assert!((w - want).abs() < 1e-14, "Σw = {w}, 2Φ(5) − 1 = {want}");
    assert!((grid.truncated_mass() - (1.0 - want * want)).abs() < 1e-14);
    assert_eq!(grid.level(), 50.0);
    // A Gaussian deep inside a sector: the grid gives its untruncated mass.
    let sector = Sector::new(20.0, 0.8).unwrap();
    assert!((grid.probability(&gaussian(10.0, 0.0, 1.0, 0.5, 0.3), &sector) - want * want).abs() < 1e-12);
}

#[test]
fn constructor_errors_name_the_field_and_value() {
    let msg = |e: NiError| e.to_string();
    let e = DetectionTable::new(vec![0.0, 1.0, 1.0], vec![-1.0, 1.0], vec![0.1, 0.1]).unwrap_err();
    assert!(matches!(e, NiError::InvalidEntry { what: "detection table range_edges", index: 2, value: 1.0, .. }));
    assert!(msg(e).contains("range_edges[2] = 1"));
    let e = DetectionTable::new(vec![0.0, 1.0], vec![-1.0, 4.0], vec![0.1]).unwrap_err();
    assert!(matches!(e, NiError::InvalidEntry { what: "detection table bearing_edges", index: 1, value: 4.0, .. }));
    let e = DetectionTable::new(vec![-0.5, 1.0], vec![-1.0, 1.0], vec![0.1]).unwrap_err();
    assert!(matches!(e, NiError::InvalidEntry { index: 0, value: -0.5, .. }), "{e}");
    let e = DetectionTable::new(vec![0.0, f64::NAN], vec![-1.0, 1.0], vec![0.1]).unwrap_err();
    assert!(msg(e).contains("range_edges[1] = NaN"));
    let e = DetectionTable::new(vec![0.0], vec![-1.0, 1.0], vec![]).unwrap_err();
    assert!(matches!(e, NiError::SizeMismatch { what: "detection table range_edges", len: 1, expected: 2, .. }));
    let e = DetectionTable::new(vec![0.0, 1.0, 2.0], vec![-1.0, 0.0, 1.0], vec![0.1; 3]).unwrap_err();
    assert!(matches!(e, NiError::SizeMismatch { what: "detection table values", len: 3, expected: 4, .. }));
    let e = DetectionTable::new(vec![0.0, 1.0, 2.0], vec![-1.0, 0.0, 1.0], vec![0.1, 0.2, 1.5, 0.0]).unwrap_err();
    assert_eq!(e, NiError::InvalidDetectionValue { range_bin: 1, bearing_bin: 0, value: 1.5 });
    assert!(msg(e).contains("range bin 1, bearing bin 0 = 1.5"));
    let e = DetectionTable::constant(&Sector::new(5.0, 0.5).unwrap(), -0.1).unwrap_err();
    assert!(matches!(e, NiError::InvalidDetectionValue { value, .. } if value == -0.1));
    let e = camera_table().with_mask(&[(0.1, 0.2), (0.3, 0.25)]).unwrap_err();
    assert!(matches!(e, NiError::InvalidEntry { what: "detection mask upper bound", index: 1, value: 0.25, .. }));
    let e = camera_table().with_mask(&[(f64::NEG_INFINITY, 0.2)]).unwrap_err();
    assert!(matches!(e, NiError::InvalidEntry { what: "detection mask lower bound", index: 0, .. }));
    let e = WhitenedGrid::new(0, 5.0).unwrap_err();
    assert!(matches!(e, NiError::CountOutOfRange { what: "whitened grid nodes per axis", value: 0, .. }));
    let e = WhitenedGrid::new(8, 0.0).unwrap_err();
    assert!(matches!(e, NiError::OutOfRange { what: "whitened grid half-width k", value: 0.0, .. }));
    let e = AnnularSector::new(2.0, 1.0, -0.1, 0.1).unwrap_err();
    assert!(matches!(e, NiError::OutOfRange { what: "annular sector r_max", value: 1.0, .. }));
    let e = AnnularSector::new(0.0, 1.0, 0.2, 0.1).unwrap_err();
    assert!(matches!(e, NiError::OutOfRange { what: "annular sector b_max", value: 0.1, .. }));
}

/// The Monte Carlo gate is the support's own wedge, turned to be symmetric
/// about its mid-bearing: a table seeing only bearings [0.3, 0.9] rad gates
/// a feature at bearing 0.8 in and one at −0.4 out (both ±0.1 m at 3 m),
/// and one in the blind disc inside r_min out, all as exact says.
#[test]
fn monte_carlo_gate_follows_an_off_centre_support() {
    let table = DetectionTable::new(vec![1.0, 4.0], vec![0.3, 0.9], vec![0.5]).unwrap();
    let mc = ExpectedDetection::MonteCarlo(MonteCarlo::new(1024, 7, 0.95).unwrap());
    let exact = ExpectedDetection::Exact(Exact::new(1e-10).unwrap());
    let at = |r: f64, b: f64, s: f64| gaussian(r * b.cos(), r * b.sin(), s, s, 0.0);
    let inside = at(3.0, 0.8, 0.1);
    let (m, e) = (mc.expected(&table, &inside), exact.expected(&table, &inside));
    assert!(e > 0.45 && (m - e).abs() < 0.02, "MC {m} vs exact {e}");
    for out in [at(3.0, -0.4, 0.1), at(0.3, 0.6, 0.1)] {
        assert_eq!(mc.expected(&table, &out), 0.0);
        assert!(exact.expected(&table, &out) < 1e-12);
    }
}
