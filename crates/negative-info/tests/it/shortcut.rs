//! The Monte Carlo method's shortcuts must not change its answer: the
//! probability always equals the plain count over the point set (or 0 when
//! the gate fails).
#![allow(clippy::unwrap_used)]

use naps_geometry::{Gaussian2, Mat2, Sector, Vec2};
use naps_negative_info::FootprintProbability;
use naps_negative_info::monte_carlo::MonteCarlo;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, rng_seed: proptest::test_runner::RngSeed::Fixed(0x22a924), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn probability_equals_the_plain_count(
        range in 2.0f64..40.0, half in 0.05f64..1.5,
        fx in 0.0f64..1.0, fy in -1.0f64..1.0,
        s1 in 0.001f64..3.0, s2 in 0.001f64..3.0, rho in -0.95f64..0.95,
    ) {
        let mc = MonteCarlo::new(128, 20110509, 0.95).unwrap();
        let sector = Sector::new(range, half).unwrap();
        // Means spread over and around the sector, many deep inside.
        let mean = Vec2::new(fx * range * 1.1, fy * range * half.tan().min(2.0) * fx);
        let c = rho * s1 * s2;
        let g = Gaussian2::new_unchecked(mean, Mat2::new(s1 * s1, c, c, s2 * s2));
        let p = mc.probability(&g, &sector);
        let expected = if mc.passes_gate(&g, &sector) { mc.count_in_sector(&g, &sector) as f64 / 128.0 } else { 0.0 };
        prop_assert_eq!(p, expected);
    }
}
