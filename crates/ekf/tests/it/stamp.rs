//! Staleness: an innovation (or a predicted measurement) is accepted only by
//! the state it was computed from, as it was then — or by a clone of it, as
//! the hypothesis tree uses them — and refused with a typed error otherwise,
//! leaving the state unchanged.
#![allow(clippy::unwrap_used, clippy::panic)]

use crate::common;
use common::dense_cov;
use naps_ekf::{EkfError, JointInnovation, Pairing, SlamState, StateStamp};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Vec2};

fn r() -> Mat2 {
    Mat2::new(0.03f64.powi(2), 0.0, 0.0, 0.125f64.to_radians().powi(2))
}

fn q() -> Mat3 {
    Mat3::from_diagonal(&nalgebra::Vector3::new(0.01, 0.01, 1e-4))
}

/// A robot with two a-priori features ahead.
fn state() -> SlamState {
    let mut s =
        SlamState::new(Pose2::new(0.0, 0.0, 0.1), &Mat3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, 0.01)))
            .unwrap();
    for (x, y) in [(15.0, 1.0), (20.0, -4.0)] {
        s.add_prior_feature(&Gaussian2::new(Vec2::new(x, y), Mat2::identity() * 4.0).unwrap()).unwrap();
    }
    s
}

fn innovation(s: &SlamState) -> JointInnovation {
    let pairs = [Pairing { feature: 0, z: RangeBearing::new(15.2, -0.03) }];
    s.joint_innovation(&pairs, &r()).unwrap()
}

fn is_stale(e: &EkfError, computed: StateStamp, state: StateStamp) -> bool {
    matches!(e, EkfError::StaleInnovation { computed_from, state: st, .. } if *computed_from == computed && *st == state)
}

#[test]
fn an_innovation_from_before_a_predict_is_refused() {
    let mut s = state();
    let ji = innovation(&s);
    s.predict(&Pose2::new(1.0, 0.0, 0.0), &q()).unwrap();
    let (mean, cov) = (s.mean().to_vec(), dense_cov(&s));
    let err = s.update(&ji).unwrap_err();
    assert!(is_stale(&err, ji.stamp(), s.stamp()), "{err}");
    assert!(err.to_string().contains("has changed since"), "{err}");
    assert_eq!((s.mean(), dense_cov(&s)), (&mean[..], cov), "refused: unchanged");
    // The same holds for the posterior marginals, which read the state.
    assert!(matches!(ji.posterior_marginal(&s, &[0, 1, 2]), Err(EkfError::StaleInnovation { .. })));
    assert!(matches!(ji.posterior_view(&s), Err(EkfError::StaleInnovation { .. })));
}

#[test]
fn an_innovation_from_another_state_of_the_same_dimension_is_refused() {
    // Two states built alike: the same numbers, but not the same estimate.
    let (a, mut b) = (state(), state());
    assert_eq!(a.dim(), b.dim());
    assert_ne!(a.stamp(), b.stamp());
    let ji = innovation(&a);
    assert!(is_stale(&b.update(&ji).unwrap_err(), a.stamp(), b.stamp()));
    // A predicted measurement from `a` is refused by `b` too.
    let pm = a.predict_measurement(0, &r()).unwrap();
    let pairs = [Pairing { feature: 0, z: RangeBearing::new(15.2, -0.03) }];
    match b.joint_innovation_from(vec![pm], &pairs) {
        Err(EkfError::StaleInnovation { what: "predicted measurement", .. }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn clones_accept_the_parents_innovation_as_the_tree_applies_it() {
    // The tree computes a child's innovation on the parent, then applies it
    // to a copy of the parent (or to the parent itself, for its last child).
    let parent = state();
    let ji = innovation(&parent);
    let mut first = parent.clone();
    let mut second = parent.clone();
    assert_eq!(first.stamp(), parent.stamp(), "a clone keeps id and revision");
    first.update(&ji).unwrap();
    second.update(&ji).unwrap();
    assert_eq!(first.mean(), second.mean());
    assert_eq!(dense_cov(&first), dense_cov(&second));
    let mut last = parent; // the parent itself
    last.update(&ji).unwrap();
    assert_eq!(last.mean(), first.mean());
    // Once updated, a state refuses the same innovation a second time.
    assert!(matches!(first.update(&ji), Err(EkfError::StaleInnovation { .. })));
}

#[test]
fn clones_that_change_differently_part_ways() {
    let parent = state();
    let (mut a, mut b) = (parent.clone(), parent.clone());
    a.update(&innovation(&parent)).unwrap();
    b.augment(&RangeBearing::new(8.0, 0.4), &r()).unwrap();
    // Same id, different revisions: neither takes the other's innovations.
    assert_eq!(a.stamp().id(), b.stamp().id());
    assert_ne!(a.stamp().revision(), b.stamp().revision());
    let ji_b = innovation(&b);
    assert!(matches!(a.update(&ji_b), Err(EkfError::StaleInnovation { .. })));
    // Every state-changing operation makes a new revision.
    let mut s = state();
    let mut seen = vec![s.stamp()];
    s.predict(&Pose2::new(1.0, 0.0, 0.0), &q()).unwrap();
    seen.push(s.stamp());
    s.update(&innovation(&s)).unwrap();
    seen.push(s.stamp());
    s.augment_mounted(&RangeBearing::new(8.0, 0.4), &r(), &Pose2::new(0.5, 0.0, 0.0)).unwrap();
    seen.push(s.stamp());
    s.add_prior_feature(&Gaussian2::new(Vec2::new(30.0, 0.0), Mat2::identity()).unwrap()).unwrap();
    seen.push(s.stamp());
    for (i, a) in seen.iter().enumerate() {
        assert_eq!(a.id(), seen[0].id());
        assert!(seen[..i].iter().all(|b| b != a), "revision {i} repeats: {seen:?}");
    }
}

#[test]
fn what_does_not_change_the_state_keeps_its_revision() {
    let mut s = state();
    let before = s.stamp();
    // An empty update, a refused predict, reads and innovations.
    s.update(&s.joint_innovation(&[], &r()).unwrap()).unwrap();
    assert!(s.predict(&Pose2::new(f64::NAN, 0.0, 0.0), &q()).is_err());
    let ji = innovation(&s);
    let _ = ji.posterior_marginal(&s, &[0, 1, 2]).unwrap();
    assert_eq!(s.stamp(), before);
    s.update(&ji).unwrap(); // still valid
}

#[test]
fn a_detached_prediction_is_refused_by_every_state() {
    let s = state();
    let mut pm = s.predict_measurement(0, &r()).unwrap();
    pm.stamp = StateStamp::DETACHED;
    assert!(StateStamp::DETACHED.is_detached() && !s.stamp().is_detached());
    let pairs = [Pairing { feature: 0, z: RangeBearing::new(15.2, -0.03) }];
    assert!(matches!(s.joint_innovation_from(vec![pm], &pairs), Err(EkfError::StaleInnovation { .. })));
    // Its gate still works.
    assert!(pm.mahalanobis_sq(&pairs[0].z).unwrap().is_finite());
}
