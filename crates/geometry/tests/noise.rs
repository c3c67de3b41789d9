//! `MeasurementNoise`: the one definition of the range-growing `R` that the
//! tree, the baselines and the particle filter share.

use naps_geometry::{Mat2, MeasurementNoise};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn r() -> Mat2 {
    Mat2::new(0.03 * 0.03, 1e-7, 1e-7, (0.125f64).to_radians().powi(2))
}

#[test]
fn constant_noise_ignores_the_range() {
    let n = MeasurementNoise::constant(r());
    for range in [0.0, 1.0, 20.0, 1e6] {
        assert_eq!(n.at(range), r());
    }
}

proptest! {
    #![proptest_config(Config { cases: 256, rng_seed: RngSeed::Fixed(17), failure_persistence: None, ..Config::default() })]

    /// Only the range variance grows, by exactly `(c·ρ)²`; the bearing
    /// variance and the cross terms stay those of `R`.
    #[test]
    fn only_the_range_variance_grows(c in 0.0f64..0.1, range in 0.0f64..50.0) {
        let n = MeasurementNoise { r: r(), range_per_metre: c };
        let at = n.at(range);
        prop_assert_eq!(at[(0, 0)], r()[(0, 0)] + (c * range) * (c * range));
        prop_assert_eq!(at[(1, 1)], r()[(1, 1)]);
        prop_assert_eq!(at[(0, 1)], r()[(0, 1)]);
        prop_assert_eq!(at[(1, 0)], r()[(1, 0)]);
        // Monotone in the range.
        prop_assert!(n.at(range + 1.0)[(0, 0)] >= at[(0, 0)]);
    }
}
