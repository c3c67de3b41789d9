//! A criterion-free micro-bench of `E[P_D]`: each method on a camera-like
//! table of the MRCLAM profile's shape (18 range × 16 bearing bins of 0.5 m
//! and 0.1 rad, `P_D` falling from 0.45 to 0.06 with range, zero beyond
//! ±0.6 rad and below 0.5 m), sector = the table's bounding sector.
//!
//! Run: `cargo bench -p naps-negative-info --bench detection`. Prints, per
//! case, the median over 31 batches of the time per call (thread CPU time,
//! `NAPS_BENCH_CLOCK=wall` for wall time).

use naps_devsupport::cpu_clock;

/// The allocator of the `naps` binary, so that the timings measure what it runs.
#[global_allocator]
static GLOBAL: naps_devsupport::Allocator = naps_devsupport::Allocator;

use naps_geometry::{Gaussian2, Mat2, Sector, Vec2};
use naps_negative_info::{
    DetectionFootprint, DetectionTable, Exact, ExpectedDetection, FootprintProbability, MonteCarlo, WhitenedGrid,
};
use std::hint::black_box;
use std::time::Instant;

fn camera_table() -> DetectionTable {
    let range_edges: Vec<f64> = (0..=18).map(|i| 0.5 * f64::from(i)).collect();
    let bearing_edges: Vec<f64> = (0..=16).map(|j| -0.8 + 0.1 * f64::from(j)).collect();
    let mut values = Vec::with_capacity(18 * 16);
    for i in 0..18 {
        for j in 0..16 {
            let (r, b) = (0.5 * f64::from(i) + 0.25, -0.75 + 0.1 * f64::from(j));
            let seen = r > 0.5 && r < 8.5 && b.abs() < 0.6;
            values.push(if seen { 0.45 - 0.05 * (r - 1.5).max(0.0) * 0.95 } else { 0.0 });
        }
    }
    DetectionTable::new(range_edges, bearing_edges, values).expect("table")
}

/// Median nanoseconds per call of `f` over 31 batches of `n` calls.
fn median_ns(n: u32, mut f: impl FnMut() -> f64) -> f64 {
    let wall = cpu_clock::use_wall_clock();
    let mut batches: Vec<f64> = (0..31)
        .map(|_| {
            let (t0, c0) = (Instant::now(), cpu_clock::thread_cpu_ns());
            let mut acc = 0.0;
            for _ in 0..n {
                acc += f();
            }
            black_box(acc);
            let ns = if wall { t0.elapsed().as_nanos() as f64 } else { (cpu_clock::thread_cpu_ns() - c0) as f64 };
            ns / f64::from(n)
        })
        .collect();
    batches.sort_by(f64::total_cmp);
    batches[15]
}

fn main() {
    let table = camera_table();
    let sector = table.bounding_sector().expect("sector");
    let cov = Mat2::new(0.09, 0.02, 0.02, 0.04);
    let cases = [
        ("in view (3.0, 0.3) m", Gaussian2::new_unchecked(Vec2::new(3.0, 0.3), cov)),
        ("on the bearing edge (3.0, 1.9) m", Gaussian2::new_unchecked(Vec2::new(3.0, 1.9), cov)),
        ("behind (−3.0, 0.0) m", Gaussian2::new_unchecked(Vec2::new(-3.0, 0.0), cov)),
    ];
    let methods: Vec<(&str, ExpectedDetection, u32)> = vec![
        ("pd-exact tol 1e-6", ExpectedDetection::Exact(Exact::new(1e-6).expect("tol")), 50),
        ("pd-monte_carlo 128", ExpectedDetection::MonteCarlo(MonteCarlo::new(128, 20110509, 0.95).expect("mc")), 2000),
        ("pd-monte_carlo 1024", ExpectedDetection::MonteCarlo(MonteCarlo::new(1024, 20110509, 0.95).expect("mc")), 300),
        ("pd-grid 16×16 k 4", ExpectedDetection::Grid(WhitenedGrid::new(16, 4.0).expect("grid")), 1000),
        ("pd-grid 32×32 k 5", ExpectedDetection::Grid(WhitenedGrid::new(32, 5.0).expect("grid")), 300),
    ];
    println!("E[P_D] per call, median of 31 batches ({} clock)", cpu_clock::clock_name());
    for (case, g) in &cases {
        for (name, method, n) in &methods {
            let adapter = DetectionFootprint::new(table.clone(), method.clone());
            let p = adapter.probability(g, &sector);
            let ns = median_ns(*n, || adapter.probability(black_box(g), black_box(&sector)));
            println!("{case:34} {name:22} {:10.3} µs   (E = {p:.5}, n = {n})", ns / 1000.0);
        }
        let mc = MonteCarlo::new(128, 20110509, 0.95).expect("mc");
        let thesis = Sector::new(sector.range(), sector.half_angle()).expect("sector");
        let ns = median_ns(2000, || mc.probability(black_box(g), black_box(&thesis)));
        println!("{case:34} {:22} {:10.3} µs   (for comparison)", "monte_carlo 128 sector", ns / 1000.0);
    }
}
