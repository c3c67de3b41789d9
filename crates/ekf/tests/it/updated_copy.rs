//! `SlamState::updated_copy` is `clone()` then `update()`, bit for bit: the
//! tree builds its surviving children with it (one pass over the parent's
//! covariance instead of a copy and an update), and every output of the
//! workspace depends on the two being the same numbers.

use crate::common;

use common::*;
use naps_ekf::{EkfError, SlamState};
use naps_geometry::{Pose2, RangeBearing};
use proptest::prelude::*;

/// Every mean and covariance entry of `a` and `b` as bits (so that `-0.0`
/// against `0.0`, or two NaNs, would count as a difference).
fn bits(s: &SlamState) -> (Vec<u64>, Vec<u64>) {
    let p = s.covariance();
    let cov = (0..s.dim()).flat_map(|j| (0..s.dim()).map(move |i| p[(i, j)].to_bits())).collect();
    (s.mean().iter().map(|v| v.to_bits()).collect(), cov)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(0xf9e1f4), failure_persistence: None, ..ProptestConfig::default() })]

    /// Any state, any pairings (1 to 4, so both the fixed-size and the
    /// general correction run): the same bits, the source untouched, and the
    /// copy behaves as the clone does afterwards (an augmentation, then a
    /// further update, still agree bit for bit).
    #[test]
    fn updated_copy_is_clone_then_update_bit_for_bit(
        sc in scenario(),
        picks in prop::collection::vec((0..1000usize, -0.3..0.3f64, -0.05..0.05f64), 1..=4),
        (sr, sb, rho) in noise(),
    ) {
        let state = sc.build();
        let r = meas_noise(sr, sb, rho);
        let pairs = pairings(&state, &picks);
        let ji = state.joint_innovation(&pairs, &r).unwrap();
        let before = bits(&state);
        let mut reference = state.clone();
        reference.update(&ji).unwrap();
        let mut copy = state.updated_copy(&ji).unwrap();
        prop_assert_eq!(bits(&copy), bits(&reference));
        prop_assert_eq!(bits(&state), before);
        // The copy is a revision of its own: an innovation of the source is stale for it.
        let stale = matches!(copy.update(&ji), Err(EkfError::StaleInnovation { .. }));
        prop_assert!(stale, "the source's innovation must be stale for the copy");
        let z = RangeBearing::new(7.5, 0.2);
        reference.augment(&z, &r).unwrap();
        copy.augment(&z, &r).unwrap();
        let again = pairings(&reference, &picks);
        let (ja, jb) = (reference.joint_innovation(&again, &r).unwrap(), copy.joint_innovation(&again, &r).unwrap());
        reference.update(&ja).unwrap();
        copy.update(&jb).unwrap();
        prop_assert_eq!(bits(&copy), bits(&reference));
    }
}

/// An innovation of another state (or of an earlier revision) is refused,
/// as `update` refuses it; an innovation without pairings gives a plain copy.
#[test]
fn stale_and_empty_innovations() {
    let r = meas_noise(0.05, 0.01, 0.0);
    let mut s = SlamState::new(Pose2::identity(), &spd3(&[0.5, 0.0, 0.4, 0.0, 0.0, 0.1], [1.0; 3], [0.01; 3])).unwrap();
    s.augment(&RangeBearing::new(6.0, 0.1), &r).unwrap();
    let ji = s.joint_innovation(&pairings(&s, &[(0, 0.05, 0.01)]), &r).unwrap();
    let empty = s.joint_innovation(&[], &r).unwrap();
    assert_eq!(bits(&s.updated_copy(&empty).unwrap()), bits(&s));
    s.predict(&Pose2::new(1.0, 0.0, 0.0), &spd3(&[0.1, 0.0, 0.1, 0.0, 0.0, 0.01], [1.0; 3], [0.0; 3])).unwrap();
    assert!(matches!(s.updated_copy(&ji), Err(EkfError::StaleInnovation { .. })));
}
