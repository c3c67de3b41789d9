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

/// `validate`, the one check of the noise: each rule refuses the entry that
/// breaks it by name and value, and the edge cases it must accept pass
/// (`R = 0`, a singular `R`, `c = 0`).
#[test]
fn validate_names_the_entry_that_breaks_each_rule() {
    use naps_geometry::GeometryError::{NonFinite, OutOfRange};
    let ok = |r: Mat2, c: f64| MeasurementNoise { r, range_per_metre: c }.validate();
    assert_eq!(ok(r(), 0.0), Ok(()));
    assert_eq!(ok(Mat2::zeros(), 0.0), Ok(()));
    assert_eq!(ok(Mat2::new(1.0, 1.0, 1.0, 1.0), 0.01), Ok(()), "singular R is positive semi-definite");
    let what = |e: Result<(), naps_geometry::GeometryError>| match e {
        Err(NonFinite { what, value }) | Err(OutOfRange { what, value, .. }) => (what, value),
        other => panic!("{other:?}"),
    };
    assert_eq!(what(ok(Mat2::new(f64::NAN, 0.0, 0.0, 1.0), 0.0)).0, "noise.r");
    assert_eq!(what(ok(Mat2::new(1.0, 0.1, 0.0, 1.0), 0.0)), ("noise.r asymmetry (r[0][1] − r[1][0])", 0.1));
    assert_eq!(what(ok(Mat2::new(-1.0, 0.0, 0.0, 1.0), 0.0)), ("noise.r[0][0]", -1.0));
    assert_eq!(what(ok(Mat2::new(1.0, 0.0, 0.0, -2.0), 0.0)), ("noise.r[1][1]", -2.0));
    assert_eq!(what(ok(Mat2::new(1.0, 2.0, 2.0, 1.0), 0.0)), ("noise.r determinant", -3.0));
    assert_eq!(what(ok(r(), f64::INFINITY)), ("noise.range_per_metre", f64::INFINITY));
    assert_eq!(what(ok(r(), -0.5)), ("noise.range_per_metre", -0.5));
}
