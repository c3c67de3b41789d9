//! The tree configuration the tests start from (the baseline at a π/8
//! half-angle) and the small constructors the tests share.
#![allow(clippy::unwrap_used, dead_code)]

use naps_geometry::{Gaussian2, Mat2, Mat3, Sector, Vec2};
use naps_hypotheses::{DistanceScale, NiMethod, Scorer, TreeConfig};
use naps_negative_info::monte_carlo::MonteCarlo;

/// The sonar's measurement noise `R` (σ_r 0.03 m, σ_b 0.125°).
pub fn noise() -> Mat2 {
    Mat2::new(0.03f64.powi(2), 0.0, 0.0, 0.125f64.to_radians().powi(2))
}

/// The test configuration for `scorer` and NI `method`, with noise
/// `measurement_noise`: `TreeConfig::baseline` with the half-angle π/8 and
/// `D = ½·d²` (the values these tests were written for).
pub fn config(scorer: Scorer, method: NiMethod, measurement_noise: Mat2) -> TreeConfig {
    let mut c = TreeConfig::baseline(scorer);
    c.sector = Sector::new(20.0, std::f64::consts::FRAC_PI_8).unwrap();
    c.negative_info.method = method;
    c.measurement_noise = measurement_noise;
    c.distance = DistanceScale::HalfSquared;
    c
}

/// The thesis' Monte Carlo NI: 128 points, seed 20110509, the 95 % ellipse.
pub fn mc() -> NiMethod {
    NiMethod::monte_carlo(MonteCarlo::new(128, 20110509, 0.95).unwrap())
}

/// An isotropic Gaussian at `(x, y)` with standard deviation `s`.
pub fn iso(x: f64, y: f64, s: f64) -> Gaussian2 {
    Gaussian2::new_unchecked(Vec2::new(x, y), Mat2::new(s * s, 0.0, 0.0, s * s))
}

/// The diagonal covariance of standard deviations `a`, `b`, `c`.
pub fn diag3(a: f64, b: f64, c: f64) -> Mat3 {
    Mat3::new(a * a, 0.0, 0.0, 0.0, b * b, 0.0, 0.0, 0.0, c * c)
}
