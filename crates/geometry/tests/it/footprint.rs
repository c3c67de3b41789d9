//! The swept footprint as geometry: membership is "in any sweep's sector",
//! the measuring sweep is the last one that contains the point, the
//! distance is the minimum over the sweeps, `along_step` puts the sweeps
//! where the robot was during the step, `ellipse_meets` agrees with a dense
//! sampling of the ellipse, and one sweep at the robot is the sector itself,
//! bit for bit.
//!
//! Every reference here is independent of the code under test: containment
//! by `|d| ≤ R ∧ |atan2(d)| ≤ α`, distances by dense sampling of each
//! sector's boundary, the sweep poses by composing the step's motion.
#![allow(clippy::unwrap_used)]

use naps_geometry::footprint::{Footprint, MAX_SWEEPS};
use naps_geometry::{Gaussian2, GeometryError, Mat2, Pose2, Sector, Vec2};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::f64::consts::{PI, TAU};

fn fixed(cases: u32, seed: u64) -> Config {
    Config { cases, rng_seed: RngSeed::Fixed(seed), failure_persistence: None, ..Config::default() }
}

/// A sector of range 0.5–30 m and half-angle 0.01–3.1 rad (narrow, right-angled and wider than a half-plane).
fn sector() -> impl Strategy<Value = Sector> {
    (0.5..30.0f64, 0.01..3.1f64).prop_map(|(r, a)| Sector::new(r, a).unwrap())
}

/// 1–16 sweeps of one sector: either evenly along a step (`along_step`) or
/// at arbitrary apexes within ±R of the robot (overlapping and disjoint).
fn footprint() -> impl Strategy<Value = Footprint> {
    sector().prop_flat_map(|s| {
        let r = s.range();
        let along = (0.0..2.0 * r, 1..=MAX_SWEEPS).prop_map(move |(adv, k)| Footprint::along_step(s, adv, k));
        let free =
            proptest::collection::vec((-1.5 * r..0.5 * r, -0.5 * r..0.5 * r), 1..=MAX_SWEEPS).prop_map(move |a| {
                let apexes: Vec<Vec2> = a.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
                Footprint::swept(s, &apexes).unwrap()
            });
        prop_oneof![along, free]
    })
}

/// A footprint with a point in (and around) its bounding box.
fn footprint_and_point() -> impl Strategy<Value = (Footprint, Vec2)> {
    footprint().prop_flat_map(|fp| {
        let r = fp.sector().range();
        let (x_lo, x_hi) = extent(fp.apexes().iter().map(|a| a[0]));
        let (y_lo, y_hi) = extent(fp.apexes().iter().map(|a| a[1]));
        ((x_lo - 1.3 * r..x_hi + 1.3 * r), (y_lo - 1.3 * r..y_hi + 1.3 * r))
            .prop_map(move |(x, y)| (fp, Vec2::new(x, y)))
    })
}

fn extent(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
}

/// Reference containment in the sector at apex `a`, with a square root and an
/// `atan2`; `None` within 1e-9 (relative in range, radians in bearing) of the
/// boundary, where rounding may legitimately decide either way.
fn in_sector(s: &Sector, a: &Vec2, p: &Vec2) -> Option<bool> {
    let d = p - a;
    let (rho, b) = (d.norm(), d[1].atan2(d[0]).abs());
    if (rho - s.range()).abs() <= 1e-9 * s.range() || (rho > 0.0 && (b - s.half_angle()).abs() <= 1e-9) {
        return None;
    }
    Some(rho <= s.range() && b <= s.half_angle())
}

/// Brute-force distance from `p` to the closed sector at apex `a`: 0 if the
/// reference says inside, else the minimum over `n + 1` samples of each
/// straight edge and of the arc. Every boundary point is within
/// `δ = max(R, 2αR)/(2n)` of a sample, so the sampled minimum exceeds the
/// true distance by at most `δ`; it never undercuts it.
fn sampled_distance(s: &Sector, a: &Vec2, p: &Vec2, n: usize) -> (f64, f64) {
    let (r, alpha) = (s.range(), s.half_angle());
    let d = p - a;
    let mut best = f64::INFINITY;
    for i in 0..=n {
        let t = r * i as f64 / n as f64;
        for sign in [1.0, -1.0] {
            best = best.min((d - Vec2::new(t * alpha.cos(), sign * t * alpha.sin())).norm());
        }
        let b = -alpha + 2.0 * alpha * i as f64 / n as f64;
        best = best.min((d - Vec2::new(r * b.cos(), r * b.sin())).norm());
    }
    let delta = r.max(2.0 * alpha * r) / (2.0 * n as f64);
    (best, delta)
}

proptest! {
    #![proptest_config(fixed(1024, 0xF007))]

    /// Membership is "in any sweep's sector" and the measuring sweep is the
    /// last sweep that contains the point (the reference decides each sweep
    /// by `atan2`; points within 1e-9 of any sweep's boundary are skipped).
    #[test]
    fn contains_is_any_sweep_and_the_measuring_sweep_is_the_last((fp, p) in footprint_and_point()) {
        let per_sweep: Option<Vec<bool>> = fp.apexes().iter().map(|a| in_sector(fp.sector(), a, &p)).collect();
        let Some(per_sweep) = per_sweep else { return Ok(()) };
        prop_assert_eq!(fp.contains_local(&p), per_sweep.iter().any(|&b| b));
        prop_assert_eq!(fp.sweep_containing(&p), per_sweep.iter().rposition(|&b| b));
        // The world-frame form is the local one after `Pose2::to_local`.
        let pose = Pose2::new(p[1] - 3.0, 0.5 * p[0], 0.7);
        let world = pose.to_global(&p);
        prop_assert_eq!(fp.contains(&pose, &world), fp.contains_local(&pose.to_local(&world)));
    }

    /// `distance_to` is the minimum over the sweeps of the Euclidean distance
    /// to each sector, against the sampled boundary: it is 0 exactly when the
    /// point is contained, and otherwise lies in `[sampled − δ, sampled]`
    /// (plus 1e-9·R for rounding; δ = max(R, 2αR)/(2n) from the sampling).
    #[test]
    fn distance_is_zero_iff_contained_and_the_minimum_over_sweeps((fp, p) in footprint_and_point()) {
        let d = fp.distance_to(&p);
        prop_assert!(d >= 0.0);
        prop_assert_eq!(d == 0.0, fp.contains_local(&p), "distance {} for a point contained: {}", d, fp.contains_local(&p));
        let s = fp.sector();
        let mut reference = f64::INFINITY;
        let mut slack = 0.0f64;
        let mut ambiguous = false;
        for a in fp.apexes() {
            match in_sector(s, a, &p) {
                Some(true) => reference = 0.0,
                Some(false) => {
                    let (dist, delta) = sampled_distance(s, a, &p, 400);
                    reference = reference.min(dist);
                    slack = slack.max(delta);
                }
                None => ambiguous = true,
            }
        }
        if ambiguous {
            // Within rounding of a sweep's boundary: the reference cannot decide.
            return Ok(());
        }
        let tol = 1e-9 * s.range();
        prop_assert!(d <= reference + tol && d >= reference - slack - tol,
            "distance {} vs sampled {} (δ {})", d, reference, slack);
    }

    /// `along_step`: sweep i of k (1-based) at `(−(1 − i/k)·δ, 0)`, the last
    /// at the robot; composed with the end-of-step pose, sweep i is the pose
    /// the robot had after turning and advancing `i/k` of the step (to
    /// rounding, 1e-12 relative to the poses' size). k is clamped to 1..=16.
    #[test]
    fn along_step_puts_the_sweeps_where_the_robot_was(
        s in sector(), advance in 0.0..10.0f64, k in 0usize..24,
        (x, y, t, phi) in (-50.0..50.0f64, -50.0..50.0f64, -PI..PI, -1.0..1.0f64),
    ) {
        let fp = Footprint::along_step(s, advance, k);
        let n = k.clamp(1, MAX_SWEEPS);
        prop_assert_eq!(fp.apexes().len(), n);
        prop_assert_eq!(fp.sector(), &s);
        prop_assert_eq!(fp.apexes()[n - 1], Vec2::zeros(), "the last sweep is the end pose itself");
        let start = Pose2::new(x, y, t);
        let end = start.compose(&Pose2::turn_then_advance(phi, advance));
        let turned = start.compose(&Pose2::new(0.0, 0.0, phi));
        let scale = 1.0 + x.abs() + y.abs() + advance;
        for (i, a) in fp.apexes().iter().enumerate() {
            let f = (i + 1) as f64 / n as f64;
            prop_assert!((a[0] + (1.0 - f) * advance).abs() <= 1e-12 * scale && a[1] == 0.0, "apex {i}: {a:?}");
            prop_assert_eq!(fp.mount(i), Pose2::new(a[0], a[1], 0.0));
            let sweep = end.compose(&fp.mount(i));
            let was = turned.compose(&Pose2::new(f * advance, 0.0, 0.0));
            prop_assert!((sweep.x - was.x).abs() <= 1e-12 * scale && (sweep.y - was.y).abs() <= 1e-12 * scale,
                "sweep {i}: {sweep:?} vs {was:?}");
            prop_assert!(naps_geometry::wrap_angle(sweep.theta - was.theta).abs() <= 1e-12);
            if i > 0 {
                let gap = a[0] - fp.apexes()[i - 1][0];
                prop_assert!((gap - advance / n as f64).abs() <= 1e-12 * scale, "evenly spaced");
            }
        }
        // An index past the last sweep reads the last sweep.
        prop_assert_eq!(fp.mount(n + 3), fp.mount(n - 1));
        prop_assert_eq!(fp.as_single().is_some(), n == 1);
    }
}

#[test]
fn along_step_treats_a_bad_advance_as_zero() {
    let s = Sector::new(20.0, PI / 8.0).unwrap();
    for bad in [-1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let fp = Footprint::along_step(s, bad, 4);
        assert_eq!(fp.apexes(), &[Vec2::zeros(); 4], "advance {bad}");
        // Four coincident sweeps: the same set as the sector, but not a single sweep.
        assert!(fp.as_single().is_none());
    }
    assert_eq!(Footprint::along_step(s, 3.0, 0).apexes(), &[Vec2::zeros()]);
    assert_eq!(Footprint::along_step(s, 3.0, 99).apexes().len(), MAX_SWEEPS);
}

#[test]
fn swept_rejects_no_apex_too_many_and_non_finite_apexes() {
    let s = Sector::new(20.0, PI / 8.0).unwrap();
    let err = |apexes: &[Vec2]| match Footprint::swept(s, apexes) {
        Err(GeometryError::OutOfRange { value, .. }) => value,
        other => panic!("{apexes:?}: {other:?}"),
    };
    assert_eq!(err(&[]), 0.0);
    assert_eq!(err(&[Vec2::zeros(); MAX_SWEEPS + 1]), (MAX_SWEEPS + 1) as f64);
    assert!(err(&[Vec2::zeros(), Vec2::new(f64::NAN, 0.0)]).is_nan());
    assert_eq!(err(&[Vec2::new(1.0, f64::INFINITY)]), f64::INFINITY);
    assert!(Footprint::swept(s, &[Vec2::zeros(); MAX_SWEEPS]).is_ok());
}

/// A Gaussian with standard deviations log-uniform in [10⁻³·R, R] (axis
/// ratio down to 10⁻³), any orientation, mean anywhere around the footprint.
fn footprint_and_gaussian() -> impl Strategy<Value = (Footprint, Gaussian2)> {
    footprint_and_point().prop_flat_map(|(fp, mean)| {
        let r = fp.sector().range();
        (-3.0..0.0f64, -3.0..0.0f64, 0.0..PI).prop_map(move |(l1, l2, theta)| {
            let (s1, s2) = (r * 10f64.powf(l1), r * 10f64.powf(l2));
            let (sn, cs) = theta.sin_cos();
            let rot = Mat2::new(cs, -sn, sn, cs);
            let cov = rot * Mat2::new(s1 * s1, 0.0, 0.0, s2 * s2) * rot.transpose();
            (fp, Gaussian2::new_unchecked(mean, (cov + cov.transpose()) * 0.5))
        })
    })
}

/// The boundary of the `k`-ellipse sampled at `n` equally spaced parameters
/// `t`: `x(t) = μ + √(kλ₁)·cos t·e₁ + √(kλ₂)·sin t·e₂` (eigen-decomposition
/// by nalgebra, independent of `Gaussian2::principal_axes`), and the bound
/// `L = √(kλ₁)` on `|x′(t)|`.
fn ellipse_boundary(g: &Gaussian2, k: f64, n: usize) -> (Vec<Vec2>, f64) {
    let eig = nalgebra::SymmetricEigen::new(g.cov);
    let (l1, l2) = (eig.eigenvalues[0].max(0.0), eig.eigenvalues[1].max(0.0));
    let (e1, e2) = (eig.eigenvectors.column(0).into_owned(), eig.eigenvectors.column(1).into_owned());
    let (a1, a2) = ((k * l1).sqrt(), (k * l2).sqrt());
    let pts = (0..n)
        .map(|i| {
            let t = TAU * i as f64 / n as f64;
            g.mean + e1 * (a1 * t.cos()) + e2 * (a2 * t.sin())
        })
        .collect();
    (pts, a1.max(a2))
}

/// `true` when `p` is inside sweep `a`'s sector by a margin (1e-9 relative in
/// range, 1e-9 rad in bearing), so that no rounding can put it outside.
fn surely_inside(s: &Sector, a: &Vec2, p: &Vec2) -> bool {
    let d = p - a;
    let (rho, b) = (d.norm(), d[1].atan2(d[0]).abs());
    rho <= s.range() * (1.0 - 1e-9) && b <= s.half_angle() - 1e-9
}

proptest! {
    #![proptest_config(fixed(512, 0xE11))]

    /// `ellipse_meets` against a dense sampling of the ellipse's boundary
    /// (n = 4096 points). The ellipse `E` meets the footprint iff it meets
    /// some sweep's sector `S_i`, and (the sector being star-shaped about its
    /// apex) that happens iff the mean is in `S_i`, or the apex is in `E`, or
    /// the boundary curve enters `S_i`. So:
    /// * a sample surely inside a sweep, the mean inside, or an apex inside
    ///   `E` by a margin (`q ≤ k(1 − 1e-9)`) ⇒ it must meet;
    /// * if it meets and neither the mean nor an apex (`q ≤ k(1 + 1e-9)`)
    ///   explains it, the curve enters the footprint, and every curve point is
    ///   within `L·π/n` of a sample (`|x′| ≤ L`): some sample must be that close.
    #[test]
    fn ellipse_meets_agrees_with_a_dense_sampling(
        (fp, g) in footprint_and_gaussian(),
        k in prop_oneof![Just(1.0), Just(5.991_464_547_107_979), Just(20.0)],
    ) {
        let n = 4096;
        let (boundary, speed) = ellipse_boundary(&g, k, n);
        let s = fp.sector();
        let info = g.cov.try_inverse().unwrap();
        let q = |p: &Vec2| (p - g.mean).dot(&(info * (p - g.mean)));
        let meets = fp.ellipse_meets(&g, k);
        let sample_inside = boundary.iter().any(|p| fp.apexes().iter().any(|a| surely_inside(s, a, p)));
        let mean_inside = fp.contains_local(&g.mean);
        if sample_inside || mean_inside || fp.apexes().iter().any(|a| q(a) <= k * (1.0 - 1e-9)) {
            prop_assert!(meets, "a sample, the mean or an apex is inside, yet no meeting: {g:?} k {k} {fp:?}");
        }
        if meets && !mean_inside && !fp.apexes().iter().any(|a| q(a) <= k * (1.0 + 1e-9)) {
            let nearest = boundary.iter().map(|p| fp.distance_to(p)).fold(f64::INFINITY, f64::min);
            let reach = speed * PI / n as f64 * (1.0 + 1e-6) + 1e-9 * (s.range() + g.mean.norm());
            prop_assert!(nearest <= reach, "meets, but the nearest sample is {nearest} > {reach} away: {g:?} k {k} {fp:?}");
        }
        // The footprint's answer is the "any sweep" of the sector's own test.
        let any = fp.apexes().iter().any(|a| s.ellipse_meets(&Gaussian2::new_unchecked(g.mean - a, g.cov), k));
        prop_assert_eq!(meets, any);
    }

    /// One sweep at the robot is the sector, bit for bit, however it is built.
    #[test]
    fn one_sweep_at_the_robot_is_the_sector((fp, g) in footprint_and_gaussian(), advance in 0.0..5.0f64) {
        let s = *fp.sector();
        let p = g.mean;
        let builds = [
            Footprint::single(s),
            Footprint::from(s),
            Footprint::swept(s, &[Vec2::zeros()]).unwrap(),
            Footprint::along_step(s, advance, 1),
        ];
        for one in builds {
            prop_assert_eq!(one.as_single(), Some(&s));
            prop_assert_eq!(one.apexes(), &[Vec2::zeros()]);
            prop_assert_eq!(one.mount(0), Pose2::identity());
            prop_assert_eq!(one.contains_local(&p), s.contains_local(&p));
            prop_assert_eq!(one.sweep_containing(&p), s.contains_local(&p).then_some(0));
            prop_assert_eq!(one.distance_to(&p).to_bits(), s.distance_to(&p).to_bits());
            for k in [1.0, 5.991_464_547_107_979, 20.0] {
                prop_assert_eq!(one.ellipse_meets(&g, k), s.ellipse_meets(&g, k));
            }
        }
        // Coincident sweeps cover the same set (but are not "single").
        let stacked = Footprint::swept(s, &[Vec2::zeros(); 5]).unwrap();
        prop_assert!(stacked.as_single().is_none());
        prop_assert_eq!(stacked.contains_local(&p), s.contains_local(&p));
        prop_assert_eq!(stacked.sweep_containing(&p), s.contains_local(&p).then_some(4));
        prop_assert_eq!(stacked.distance_to(&p).to_bits(), s.distance_to(&p).to_bits());
    }
}
