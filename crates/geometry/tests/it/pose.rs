//! SE(2) compounding, the inverse pose, angle wrapping and frame changes.
//!
//! Tolerances: every identity below is exact in real arithmetic; in `f64` each
//! compounding costs a few roundings of magnitude `ε·|x|` (ε = 2.2e-16), with
//! `|x| ≤ 100 m` here, so positions are compared to `1e-12·(1 + scale)` (a
//! margin of ~50× over the worst rounding) and headings, which stay within a
//! few multiples of π, to `1e-12` after wrapping their difference.

use naps_geometry::{Pose2, Vec2, pose_difference, wrap_angle};
use proptest::prelude::*;
use std::f64::consts::PI;

/// Positions within ±50 m, headings within ±2π (unwrapped inputs on purpose:
/// compounding must wrap its output whatever its input).
fn pose() -> impl Strategy<Value = Pose2> {
    (-50.0..50.0f64, -50.0..50.0f64, -2.0 * PI..2.0 * PI).prop_map(|(x, y, t)| Pose2::new(x, y, t))
}

/// Positions and headings agree: `|Δx|, |Δy| ≤ tol·(1 + scale)`, `|wrap(Δθ)| ≤ 1e-12`.
fn assert_pose_close(a: &Pose2, b: &Pose2, scale: f64, what: &str) {
    let d = pose_difference(a, b);
    let tol = 1e-12 * (1.0 + scale);
    assert!(d[0].abs() <= tol && d[1].abs() <= tol && d[2].abs() <= 1e-12, "{what}: {a:?} vs {b:?} (diff {d:?})");
}

fn in_wrap_range(a: f64) -> bool {
    a > -PI && a <= PI
}

proptest! {
    // A fixed seed: a failure is reproducible from the log.
    #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0x9ed7b7), failure_persistence: None, ..proptest::test_runner::Config::default() })]
    #[test]
    fn identity_is_neutral(x in pose()) {
        let id = Pose2::identity();
        let scale = x.x.abs() + x.y.abs();
        assert_pose_close(&x.compose(&id), &x, scale, "x ⊕ 0");
        assert_pose_close(&id.compose(&x), &x, scale, "0 ⊕ x");
        // The output heading is wrapped even when the input was not.
        prop_assert!(in_wrap_range(x.compose(&id).theta));
        prop_assert!(in_wrap_range(id.compose(&x).theta));
    }

    #[test]
    fn inverse_cancels_on_both_sides(x in pose()) {
        let id = Pose2::identity();
        let scale = x.x.abs() + x.y.abs();
        assert_pose_close(&x.compose(&x.inverse()), &id, scale, "x ⊕ (⊖x)");
        assert_pose_close(&x.inverse().compose(&x), &id, scale, "(⊖x) ⊕ x");
        // ⊖(⊖x) = x.
        assert_pose_close(&x.inverse().inverse(), &x, scale, "⊖(⊖x)");
    }

    #[test]
    fn compounding_is_associative(a in pose(), b in pose(), c in pose()) {
        let left = a.compose(&b).compose(&c);
        let right = a.compose(&b.compose(&c));
        let scale = a.x.abs() + a.y.abs() + b.x.abs() + b.y.abs() + c.x.abs() + c.y.abs();
        assert_pose_close(&left, &right, scale, "(a⊕b)⊕c vs a⊕(b⊕c)");
    }

    #[test]
    fn compose_matches_its_definition(a in pose(), u in pose()) {
        // x ⊕ u = t + R(θ)·u_t, θ + u_θ: an independent rotation-matrix evaluation.
        let r = nalgebra::Rotation2::new(a.theta);
        let t = Vec2::new(a.x, a.y) + r * Vec2::new(u.x, u.y);
        let expected = Pose2::new(t[0], t[1], a.theta + u.theta);
        let scale = a.x.abs() + a.y.abs() + u.x.abs() + u.y.abs();
        assert_pose_close(&a.compose(&u), &expected, scale, "compose");
    }

    #[test]
    fn local_and_global_are_inverse(x in pose(), px in -100.0..100.0f64, py in -100.0..100.0f64) {
        let p = Vec2::new(px, py);
        let scale = 1e-12 * (1.0 + x.x.abs() + x.y.abs() + px.abs() + py.abs());
        let back = x.to_global(&x.to_local(&p));
        prop_assert!((back - p).norm() <= scale, "global(local(p)) = {back:?}, p = {p:?}");
        let back = x.to_local(&x.to_global(&p));
        prop_assert!((back - p).norm() <= scale, "local(global(p)) = {back:?}, p = {p:?}");
        // to_local agrees with compounding: p in x's frame is (⊖x) ⊕ p.
        let via_inverse = x.inverse().compose(&Pose2::new(px, py, 0.0));
        let local = x.to_local(&p);
        prop_assert!((local - via_inverse.position()).norm() <= scale);
        // Distances are preserved (a rigid motion).
        prop_assert!((x.to_local(&p).norm() - (p - x.position()).norm()).abs() <= scale);
    }

    #[test]
    fn wrap_is_in_range_idempotent_and_mod_two_pi(a in -1000.0..1000.0f64) {
        let w = wrap_angle(a);
        prop_assert!(in_wrap_range(w), "wrap({a}) = {w}");
        prop_assert_eq!(wrap_angle(w), w, "not idempotent at {}", a);
        // a − wrap(a) is a whole number of turns; the rounding of `a − w` is
        // ≤ ulp(1000) ≈ 1.1e-13, so 1e-12 is a safe bound on the turn count's
        // distance to an integer.
        let turns = (a - w) / (2.0 * PI);
        prop_assert!((turns - turns.round()).abs() < 1e-12, "wrap({a}) = {w}: {turns} turns");
        // Same direction.
        prop_assert!((a.cos() - w.cos()).abs() < 1e-12 && (a.sin() - w.sin()).abs() < 1e-12);
    }

    #[test]
    fn wrap_near_the_cut(k in -50i32..50, e in -1e-6..1e-6f64) {
        // Angles π + 2πk + e: just either side of the cut, many turns away.
        let a = PI + 2.0 * PI * f64::from(k) + e;
        let w = wrap_angle(a);
        prop_assert!(in_wrap_range(w), "wrap({a}) = {w}");
        prop_assert_eq!(wrap_angle(w), w);
        // The representation of `a` itself carries an error ≤ ulp(320) ≈ 5.7e-14.
        let expected = if e > 1e-12 { -PI + e } else if e < -1e-12 { PI + e } else { w };
        prop_assert!((w - expected).abs() < 1e-12, "wrap({a}) = {w}, expected {expected}");
    }
}

#[test]
fn wrap_at_and_around_pi() {
    assert_eq!(wrap_angle(PI), PI, "π stays π");
    assert_eq!(wrap_angle(-PI), PI, "−π maps to π");
    assert_eq!(wrap_angle(3.0 * PI), PI, "3π maps to π");
    assert_eq!(wrap_angle(-3.0 * PI), PI, "−3π maps to π");
    assert_eq!(wrap_angle(0.0), 0.0);
    assert_eq!(wrap_angle(2.0 * PI), 0.0);
    assert_eq!(wrap_angle(-2.0 * PI), 0.0);
    // One ulp either side of ±π.
    let above = f64::from_bits(PI.to_bits() + 1);
    let below = f64::from_bits(PI.to_bits() - 1);
    assert_eq!(wrap_angle(below), below, "just inside π is untouched");
    assert_eq!(wrap_angle(-below), -below, "just inside −π is untouched");
    let w = wrap_angle(above);
    assert!(in_wrap_range(w) && (w + PI).abs() < 1e-15, "just above π wraps to just above −π: {w}");
    let w = wrap_angle(-above);
    assert!(in_wrap_range(w) && (w - PI).abs() < 1e-15, "just below −π wraps to just below π: {w}");
    // Interior values pass through bit for bit.
    for a in [-3.0, -1.0, -1e-300, 1e-300, 0.5, 3.1] {
        assert_eq!(wrap_angle(a), a);
    }
    assert!((wrap_angle(7.0) - (7.0 - 2.0 * PI)).abs() < 1e-15);
    assert!((wrap_angle(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-15);
}

#[test]
fn wrap_every_exact_multiple_of_pi() {
    // Odd multiples of π (as f64) land on π (never −π); even ones on ≈ 0.
    for k in -200i32..=200 {
        let a = f64::from(k) * PI;
        let w = wrap_angle(a);
        assert!(in_wrap_range(w), "wrap({k}π) = {w}");
        if k % 2 != 0 {
            // `k·π` in f64 is within ulp(200π) ≈ 1.1e-13 of the true odd multiple.
            assert!((w - PI).abs() < 1e-12 || (w + PI).abs() < 1e-12, "wrap({k}π) = {w}");
        } else {
            assert!(w.abs() < 1e-12, "wrap({k}π) = {w}");
        }
    }
}

#[test]
fn turn_then_advance_is_the_spec_displacement() {
    // docs/MODEL.md: u = (δ cos φ, δ sin φ, φ); from the origin heading north, turning
    // left 90° and advancing 2 m ends at (−2, 0) heading west.
    let start = Pose2::new(0.0, 0.0, PI / 2.0);
    let end = start.compose(&Pose2::turn_then_advance(PI / 2.0, 2.0));
    assert!((end.x + 2.0).abs() < 1e-15 && end.y.abs() < 1e-15 && (end.theta - PI).abs() < 1e-15, "{end:?}");
    let u = Pose2::turn_then_advance(0.3, 1.5);
    assert_eq!(u.theta, 0.3);
    assert!((u.position().norm() - 1.5).abs() < 1e-15);
}

#[test]
fn vector_round_trip_and_pose_difference() {
    let p = Pose2::new(1.0, -2.0, 0.5);
    assert_eq!(Pose2::from_vector(&p.to_vector()), p);
    let a = Pose2::new(1.0, 2.0, PI - 0.1);
    let b = Pose2::new(0.5, 3.0, -PI + 0.1);
    let d = pose_difference(&a, &b);
    assert!((d[0] - 0.5).abs() < 1e-15 && (d[1] + 1.0).abs() < 1e-15 && (d[2] + 0.2).abs() < 1e-12, "{d:?}");
    assert!(p.is_finite());
    assert!(!Pose2::new(f64::NAN, 0.0, 0.0).is_finite());
    assert!(!Pose2::new(0.0, 0.0, f64::INFINITY).is_finite());
}
