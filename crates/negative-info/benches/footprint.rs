//! Timing of the footprint probability and the grid heuristic on a
//! baseline-like case: sector R = 20 m, α = π/8; feature Gaussian (sensor
//! frame) at (12, 2) with covariance [[1.2, 0.3], [0.3, 0.8]].
//!
//! Run: `cargo bench -p naps-negative-info --bench footprint -- --warm-up-time 1 --measurement-time 2`.
//! Timed with the thread's CPU time (`benches/support` of naps-experiment);
//! `NAPS_BENCH_CLOCK=wall` for wall time.

use naps_devsupport::naps_bench_main;

/// The allocator of the `naps` binary, so that the timings measure what it runs.
#[global_allocator]
static GLOBAL: naps_devsupport::Allocator = naps_devsupport::Allocator;

use criterion::{Criterion, measurement::Measurement};
use naps_geometry::{Gaussian2, Mat2, Pose2, Sector, Vec2};
use naps_negative_info::{Exact, FootprintProbability, MonteCarlo, ScanGrid};
use std::f64::consts::PI;
use std::hint::black_box;

fn cases() -> (Sector, Gaussian2, Gaussian2, Gaussian2, Gaussian2) {
    let sector = Sector::new(20.0, PI / 8.0).expect("sector");
    let cov = Mat2::new(1.2, 0.3, 0.3, 0.8);
    let inside = Gaussian2::new_unchecked(Vec2::new(12.0, 2.0), cov);
    // Beyond range: rejected by the range test alone.
    let far = Gaussian2::new_unchecked(Vec2::new(60.0, 5.0), cov);
    // Within range but behind: rejected by the edge-distance test (one sin_cos).
    let behind = Gaussian2::new_unchecked(Vec2::new(-10.0, 3.0), cov);
    // Mean outside the sector, ellipse touching an edge: the exact ellipse test runs.
    let edge = Gaussian2::new_unchecked(Vec2::new(12.0, 6.5), cov);
    (sector, inside, far, behind, edge)
}

fn footprint<M: Measurement + 'static>(c: &mut Criterion<M>) {
    let (sector, inside, far, behind, edge) = cases();
    for tol in [1e-6, 1e-9] {
        let exact = Exact::new(tol).expect("tolerance");
        c.bench_function(&format!("exact tol {tol:e} inside"), |b| {
            b.iter(|| exact.probability(black_box(&inside), black_box(&sector)))
        });
    }
    for n in [128usize, 1024] {
        let mc = MonteCarlo::new(n, 20110509, 0.95).expect("point set");
        for (name, g) in [("inside", &inside), ("far", &far), ("behind", &behind), ("edge", &edge)] {
            c.bench_function(&format!("monte_carlo {n} {name}"), |b| {
                b.iter(|| mc.probability(black_box(g), black_box(&sector)))
            });
        }
    }
    // The exact ellipse test alone on a thin ellipse crossing the arc (mean outside, P ≈ 0.15).
    let thin = Gaussian2::new_unchecked(
        Vec2::new(0.19005062130815167, -1.262671782032361),
        Mat2::new(0.009629753604346971, 0.029051786497272365, 0.029051786497272365, 0.08766055399160674),
    );
    let wide = Sector::new(1.0, 2.0965156765585036).expect("sector");
    c.bench_function("ellipse_meets thin across the arc", |b| {
        b.iter(|| black_box(&wide).ellipse_meets(black_box(&thin), black_box(5.991464547107979)))
    });
    // And on the edge case of the Monte Carlo benchmarks, and a near miss (k just below d²).
    let (edge_d2, thin_d2) = (sector.mahalanobis_sq_to(&edge), wide.mahalanobis_sq_to(&thin));
    c.bench_function("ellipse_meets edge", |b| {
        b.iter(|| black_box(&sector).ellipse_meets(black_box(&edge), black_box(5.991464547107979)))
    });
    c.bench_function("ellipse_meets near miss (k = 0.999 d², edge)", |b| {
        b.iter(|| black_box(&sector).ellipse_meets(black_box(&edge), black_box(0.999 * edge_d2)))
    });
    c.bench_function("ellipse_meets near miss (k = 0.999 d², thin)", |b| {
        b.iter(|| black_box(&wide).ellipse_meets(black_box(&thin), black_box(0.999 * thin_d2)))
    });
}

fn grid<M: Measurement + 'static>(c: &mut Criterion<M>) {
    let (sector, _, _, _, _) = cases();
    let mut grid = ScanGrid::new(Vec2::new(-30.0, -30.0), Vec2::new(70.0, 70.0), 1.0).expect("grid");
    let pose = Pose2::new(10.0, 0.0, 1.2);
    c.bench_function("grid record_scan (R 20, α π/8, 1 m cells)", |b| {
        b.iter(|| grid.record_scan(black_box(&pose), black_box(&sector)))
    });
    let world = Gaussian2::new_unchecked(pose.to_global(&Vec2::new(12.0, 2.0)), Mat2::new(1.2, 0.3, 0.3, 0.8));
    c.bench_function("grid weighted_scan_count (k 5.991)", |b| {
        b.iter(|| grid.weighted_scan_count(black_box(&world), black_box(5.991464547107979)))
    });
    let next = Pose2::new(12.0, 2.0, 1.0);
    c.bench_function("grid weighted_scan_count_with_scan (k 5.991)", |b| {
        b.iter(|| grid.weighted_scan_count_with_scan(black_box(&world), black_box(5.991464547107979), &next, &sector))
    });
    c.bench_function("grid clone + record_scan + weighted_scan_count", |b| {
        b.iter(|| {
            let mut g = black_box(&grid).clone();
            g.record_scan(&next, &sector);
            g.weighted_scan_count(black_box(&world), black_box(5.991464547107979))
        })
    });
    c.bench_function("grid clone (100 × 100 cells)", |b| b.iter(|| black_box(&grid).clone()));
}

/// `P_f` (or its grid counterpart) of one feature by each NI method at the
/// baseline settings (`exact_tolerance` 1e-6, `mc_points` 128 with seed
/// 20110509, grid cell 1 m with `n_d` = 1 and 10 prior scans), on the
/// `inside` case — what `C_neg` costs per feature and hypothesis — plus the
/// `ln(1 − v̂·P_f)` that turns a per-scan `P_f` into a score term.
fn per_method<M: Measurement + 'static>(c: &mut Criterion<M>) {
    use naps_negative_info::grid::{grid_feature_term, grid_visibility};
    use naps_negative_info::visibility::ln_miss;
    let (sector, inside, _, _, _) = cases();
    let mut g = c.benchmark_group("pf_per_method");
    let exact = Exact::new(1e-6).expect("tolerance");
    g.bench_function("exact", |b| b.iter(|| exact.probability(black_box(&inside), black_box(&sector))));
    let mc = MonteCarlo::new(128, 20110509, 0.95).expect("point set");
    g.bench_function("monte_carlo", |b| b.iter(|| mc.probability(black_box(&inside), black_box(&sector))));
    let mut grid = ScanGrid::new(Vec2::new(-30.0, -30.0), Vec2::new(70.0, 70.0), 1.0).expect("grid");
    let pose = Pose2::new(10.0, 0.0, 1.2);
    for k in 0..5 {
        grid.record_scan(&Pose2::new(10.0, -2.0 * f64::from(k), 1.2), &sector);
    }
    let world = Gaussian2::new_unchecked(pose.to_global(&inside.mean), inside.cov);
    let next = Pose2::new(10.0, 2.0, 1.2);
    let k95 = 5.991464547107979;
    g.bench_function("grid (weighted count with scan + term)", |b| {
        b.iter(|| {
            let s_hat = grid.weighted_scan_count_with_scan(black_box(&world), k95, &next, &sector);
            let v = grid_visibility(0, s_hat, 0.9, 10.0);
            grid_feature_term(s_hat, 0, v, 1, 1e-9)
        })
    });
    let p = mc.probability(&inside, &sector);
    g.bench_function("ln_miss", |b| b.iter(|| ln_miss(black_box(0.9), black_box(p), 1e-9)));
    g.finish();
}

naps_bench_main!(footprint, grid, per_method);
