//! The tree configuration the tests start from (the Table 4.1 values at a
//! π/8 half-angle) and the small constructors the tests share.
#![allow(clippy::unwrap_used, dead_code)]

use naps_geometry::{Gaussian2, Mat2, Mat3, Sector, Vec2};
use naps_hypotheses::{DistanceScale, MatchCount, MatchReward, NiMethod, NiSettings, NiState, Scorer, TreeConfig};
use naps_negative_info::monte_carlo::MonteCarlo;

/// The sonar's measurement noise `R` (σ_r 0.03 m, σ_b 0.125°).
pub fn noise() -> Mat2 {
    Mat2::new(0.03f64.powi(2), 0.0, 0.0, 0.125f64.to_radians().powi(2))
}

/// The test configuration for `scorer` and NI `method`, with noise `measurement_noise`.
pub fn config(scorer: Scorer, method: NiMethod, measurement_noise: Mat2) -> TreeConfig {
    TreeConfig {
        scorer,
        max_hypotheses: 30,
        bhattacharyya_threshold: 0.729,
        match_weight: 12.0,
        gate_probability: 0.95,
        min_score: -1e4,
        match_count: MatchCount::APriori,
        measurement_noise,
        sector: Sector::new(20.0, std::f64::consts::FRAC_PI_8).unwrap(),
        negative_info: NiSettings {
            method,
            prior_visibility: 0.9,
            iir_gain: 0.1,
            ellipse_probability: 0.95,
            min_miss_probability: 1e-9,
            evaluate_on: NiState::Posterior,
            two_state: None,
            factors: naps_hypotheses::NiFactors::PerMeasurement,
            features: naps_hypotheses::NiFeatures::All,
        },
        max_assignments: 4096,
        children: naps_hypotheses::Children::All,
        unmatched: naps_hypotheses::Unmatched::NewFeature,
        new_feature: naps_hypotheses::NewFeatureRule::Always,
        distance: DistanceScale::HalfSquared,
        match_reward: MatchReward::PerMatch,
        range_noise_per_metre: 0.0,
    }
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
