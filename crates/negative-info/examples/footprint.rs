//! The probability `P_f` that a feature lies in the sonar footprint, three
//! ways, and the negative information of not seeing it.
//!
//! `cargo run -p naps-negative-info --example footprint`

use naps_geometry::{Gaussian2, Mat2, Pose2, Sector, Vec2, chi2_quantile};
use naps_negative_info::grid::{ScanGrid, grid_feature_term, grid_visibility};
use naps_negative_info::{Exact, FootprintProbability, MonteCarlo, VisibilityFilter, ln_miss};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Table 4.1's footprint: 30 m range, 11.25° half-angle.
    let sonar = Sector::new(30.0, 11.25f64.to_radians())?;
    let exact = Exact::new(1e-9)?;
    let mc = MonteCarlo::new(1000, 20110509, 0.95)?;
    let visibility = 0.8;
    let floor = 1e-9;

    println!("feature (sensor frame)          P exact   P Monte Carlo   ln(1 − v·P)");
    for (x, y, s) in [(20.0, 0.0, 2.0), (20.0, 4.0, 2.0), (28.0, 0.0, 3.0), (20.0, 12.0, 1.0), (5.0, 0.0, 6.0)] {
        let feature = Gaussian2::new(Vec2::new(x, y), Mat2::identity() * (s * s))?;
        let estimate = exact.estimate(&feature, &sonar)?;
        let p_mc = mc.probability(&feature, &sonar);
        println!(
            "({x:4.1}, {y:4.1}) m ± {s:.1} m           {:.5}   {p_mc:.5}         {:8.4}",
            estimate.value,
            ln_miss(visibility, estimate.value, floor) + 0.0 // + 0.0: print −0 as 0
        );
    }

    // The visibility filter: three misses, then a detection.
    let filter = VisibilityFilter::new(0.1)?;
    let mut v = filter.start(0.9);
    for detected in [false, false, false, true] {
        v = filter.update(v, detected);
        println!("detected {detected:5}: v̂ = {v:.4}");
    }

    // The grid heuristic: a feature scanned five times, never confirmed.
    let mut grid = ScanGrid::new(Vec2::new(-10.0, -40.0), Vec2::new(80.0, 40.0), 1.0)?;
    for k in 0..5 {
        grid.record_scan(&Pose2::new(f64::from(k), 0.0, 0.0), &sonar);
    }
    let feature = Gaussian2::new(Vec2::new(22.0, 0.0), Mat2::identity() * 1.0)?;
    let s_hat = grid.weighted_scan_count(&feature, chi2_quantile(2, 0.95)?);
    let v = grid_visibility(0, s_hat, 0.9, 2.0);
    println!("grid: ŝ_f = {s_hat:.3} scans, v̂ = {v:.3}, NI term {:.4}", grid_feature_term(s_hat, 0, v, 1, floor));
    Ok(())
}
