//! The sonar footprint: containment at its edges, construction errors, and the
//! Mahalanobis distance from a Gaussian to the sector against a brute force.

use naps_geometry::sensor::Sector;
use naps_geometry::{Gaussian2, GeometryError, Mat2, Pose2, Vec2, chi2_quantile};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_8, PI};

fn at(range: f64, bearing: f64) -> Vec2 {
    Vec2::new(range * bearing.cos(), range * bearing.sin())
}

/// The sectors the tests sweep: the spec's 20 m / π/8 sonar, a narrow one, a
/// right angle, and two wider than a half-plane (where `cos α < 0`).
const SECTORS: [(f64, f64); 5] = [(20.0, FRAC_PI_8), (5.0, 0.05), (12.0, PI / 2.0), (7.0, 2.0), (3.0, 3.0)];

#[test]
fn containment_at_the_edges() {
    for (r, a) in SECTORS {
        let s = Sector::new(r, a).unwrap();
        assert_eq!((s.range(), s.half_angle()), (r, a));
        assert!((s.area() - a * r * r).abs() < 1e-12 * r * r);
        // On the axis, just inside and just outside the arc (relative 1e-9 ≫
        // the 1e-16 rounding of a squared-norm comparison).
        assert!(s.contains_local(&Vec2::new(r * (1.0 - 1e-9), 0.0)), "R(1−1e-9) on the axis, sector {r}/{a}");
        assert!(!s.contains_local(&Vec2::new(r * (1.0 + 1e-9), 0.0)), "R(1+1e-9) on the axis, sector {r}/{a}");
        assert!(s.contains_local(&Vec2::new(r, 0.0)), "the arc itself is in the closed sector");
        // At the straight edges, half-way out. The angular test compares
        // ρ_x² with |ρ|² cos² α; cos² changes by 2 sin α cos α·δα, relative
        // ≥ ~1e-10 for δα = 1e-9·α ≥ 5e-11 rad, well above rounding; outside we
        // use 1e-6 as the spec asks.
        for sign in [1.0, -1.0] {
            assert!(s.contains_local(&at(r / 2.0, sign * a * (1.0 - 1e-9))), "bearing ±α(1−1e-9), sector {r}/{a}");
            assert!(!s.contains_local(&at(r / 2.0, sign * a * (1.0 + 1e-6))), "bearing ±α(1+1e-6), sector {r}/{a}");
            // Near the corner too.
            assert!(s.contains_local(&at(r * (1.0 - 1e-9), sign * a * (1.0 - 1e-9))));
            assert!(!s.contains_local(&at(r * (1.0 + 1e-9), sign * a * (1.0 - 1e-9))));
        }
        // The apex, directly behind, and a point far away.
        assert!(s.contains_local(&Vec2::zeros()), "apex");
        assert!(!s.contains_local(&Vec2::new(-1.0, 0.0)), "directly behind, sector {r}/{a}");
        assert!(!s.contains_local(&Vec2::new(-r / 2.0, 1e-3)), "behind, sector {r}/{a}");
        assert!(!s.contains_local(&Vec2::new(3.0 * r, 0.0)));
    }
}

#[test]
fn a_sector_wider_than_a_half_plane() {
    // α = 2.0 rad (cos α < 0): bearings up to ±114.6° are inside, including
    // points with ρ_x < 0; bearings beyond are not.
    let s = Sector::new(10.0, 2.0).unwrap();
    assert!(s.contains_local(&at(5.0, 1.9)) && s.contains_local(&at(5.0, -1.9)));
    assert!(s.contains_local(&at(5.0, PI / 2.0)) && s.contains_local(&at(5.0, -PI / 2.0)));
    assert!(!s.contains_local(&at(5.0, 2.1)) && !s.contains_local(&at(5.0, -2.1)));
    assert!(!s.contains_local(&at(5.0, PI)));
    assert!(s.contains_local(&at(5.0, 0.0)));
    // α = π/2 in f64 (cos α ≈ 6e-17 ≥ 0, i.e. 6e-17 rad short of the true
    // π/2): the half-plane ρ_x ≥ 0, up to that sliver — a point exactly on the
    // y axis is at bearing true π/2 > α and is legitimately outside.
    let s = Sector::new(10.0, PI / 2.0).unwrap();
    assert!(s.contains_local(&Vec2::new(1e-9, 5.0)) && s.contains_local(&Vec2::new(1e-9, -5.0)));
    assert!(!s.contains_local(&Vec2::new(-1e-9, 5.0)) && !s.contains_local(&Vec2::new(-1e-9, -5.0)));
}

#[test]
fn sector_new_rejects_improper_sectors() {
    for (r, a) in [
        (0.0, 0.3),
        (-1.0, 0.3),
        (f64::NAN, 0.3),
        (f64::INFINITY, 0.3),
        (10.0, 0.0),
        (10.0, -0.1),
        (10.0, PI),
        (10.0, 4.0),
        (10.0, f64::NAN),
    ] {
        match Sector::new(r, a) {
            Err(GeometryError::InvalidSector { range, half_angle }) => {
                assert!(range.to_bits() == r.to_bits() && half_angle.to_bits() == a.to_bits());
            }
            other => panic!("Sector::new({r}, {a}) = {other:?}"),
        }
    }
    assert!(Sector::new(1e-6, PI - 1e-9).is_ok());
}

/// The reference containment test, with a square root and an `atan2`.
fn contains_reference(s: &Sector, p: &Vec2) -> bool {
    p.norm() <= s.range() && p[1].atan2(p[0]).abs() <= s.half_angle()
}

fn sector() -> impl Strategy<Value = Sector> {
    (0.5..30.0f64, 0.01..3.1f64).prop_map(|(r, a)| Sector::new(r, a).expect("valid test fixture"))
}

proptest! {
    // A fixed seed: a failure is reproducible from the log.
    #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0x731e4), failure_persistence: None, ..proptest::test_runner::Config::default() })]
    #[test]
    fn contains_agrees_with_the_atan2_reference(
        s in sector(),
        x in -50.0..50.0f64, y in -50.0..50.0f64, t in -PI..PI,
        px in -50.0..50.0f64, py in -50.0..50.0f64,
    ) {
        let pose = Pose2::new(x, y, t);
        let p = Vec2::new(px, py);
        let local = pose.to_local(&p);
        prop_assert_eq!(s.contains(&pose, &p), s.contains_local(&local));
        // Away from the boundary (relative 1e-9 in range, 1e-9 rad in bearing)
        // the two tests must agree; on it, rounding may legitimately differ.
        let (rho, b) = (local.norm(), local[1].atan2(local[0]).abs());
        prop_assume!((rho - s.range()).abs() > 1e-9 * s.range() && (b - s.half_angle()).abs() > 1e-9);
        prop_assert_eq!(s.contains_local(&local), contains_reference(&s, &local));
    }

    #[test]
    fn contains_local_on_a_polar_sweep(s in sector(), r in 0.0..1.5f64, b in -PI..PI) {
        let p = at(r * s.range(), b);
        prop_assume!((r - 1.0).abs() > 1e-9 && (b.abs() - s.half_angle()).abs() > 1e-9);
        prop_assert_eq!(s.contains_local(&p), r <= 1.0 && b.abs() <= s.half_angle());
    }
}

// ---------------------------------------------- Mahalanobis distance to a sector

/// Brute force: the minimum of the Mahalanobis distance over a polar grid
/// (`NR` radii × `NB` bearings, both including the sector's boundary).
const NR: usize = 240;
const NB: usize = 240;

fn brute_force_min(s: &Sector, g: &Gaussian2) -> f64 {
    let info = g.cov.try_inverse().expect("valid test fixture");
    let mut best = f64::INFINITY;
    for i in 0..=NR {
        let r = s.range() * i as f64 / NR as f64;
        for j in 0..=NB {
            let b = -s.half_angle() + 2.0 * s.half_angle() * j as f64 / NB as f64;
            let d = at(r, b) - g.mean;
            best = best.min(d.dot(&(info * d)));
        }
    }
    best
}

/// The grid's resolution effect. Every sector point lies within
/// `δ = ½·√(Δr² + (R·Δb)²)` of a grid point, and for a quadratic
/// `f(x) = (x−μ)ᵀA(x−μ)`, `f(x+e) ≤ f(x) + 2√(f(x)·λ)|e| + λ|e|²` with
/// `λ = λ_max(A)`. Hence `brute ≤ true_min + 2√(brute·λ)δ + λδ²`.
fn grid_slack(s: &Sector, g: &Gaussian2, brute: f64) -> f64 {
    let dr = s.range() / NR as f64;
    let db = 2.0 * s.half_angle() / NB as f64;
    let delta = 0.5 * (dr * dr + (s.range() * db).powi(2)).sqrt();
    let lambda = 1.0 / g.min_eigenvalue();
    2.0 * (brute * lambda).sqrt() * delta + lambda * delta * delta
}

/// A Gaussian with eigenvalues in [0.05, 25] m² at any orientation.
fn gaussian(mean: impl Strategy<Value = Vec2>) -> impl Strategy<Value = Gaussian2> {
    (mean, 0.05f64.sqrt()..5.0f64, 0.05f64.sqrt()..5.0f64, -PI..PI).prop_map(|(m, s1, s2, phi)| {
        let r = nalgebra::Rotation2::new(phi).into_inner();
        let cov = r * Mat2::new(s1 * s1, 0.0, 0.0, s2 * s2) * r.transpose();
        Gaussian2::new(m, (cov + cov.transpose()) * 0.5).expect("valid test fixture")
    })
}

fn mean_near(extent: f64) -> impl Strategy<Value = Vec2> {
    (-extent..extent, -extent..extent).prop_map(|(x, y)| Vec2::new(x, y))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, rng_seed: proptest::test_runner::RngSeed::Fixed(0xbf61e0), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mahalanobis_to_sector_matches_brute_force(s in sector(), g in gaussian(mean_near(40.0))) {
        let m = s.mahalanobis_sq_to(&g);
        let brute = brute_force_min(&s, &g);
        // Upper side: the function minimises exactly over a superset of the
        // grid, so it cannot exceed the grid minimum beyond rounding (relative
        // 1e-9: the regularisation 1e-12·(1+trace) of Σ and the golden-section
        // stop at 1e-12 rad are both far below).
        prop_assert!(m <= brute * (1.0 + 1e-9) + 1e-9, "function {m} > brute force {brute}");
        // Lower side: it cannot undercut the true minimum, which is at least
        // brute − grid slack.
        let slack = grid_slack(&s, &g, brute);
        prop_assert!(m >= brute - slack - 1e-9, "function {m} < brute force {brute} − slack {slack}");
        prop_assert!(m >= 0.0);
        if s.contains_local(&g.mean) {
            prop_assert_eq!(m, 0.0);
        }
        // ellipse_meets is the threshold on the same quantity; skip values
        // within 1e-9 of the threshold, where rounding decides.
        for k in [1.0, chi2_quantile(2, 0.95).unwrap(), 20.0] {
            if (m - k).abs() > 1e-9 {
                prop_assert_eq!(s.ellipse_meets(&g, k), m <= k, "k = {}, d² = {}", k, m);
            }
            // And against the brute force directly, outside its uncertainty band.
            if brute < k - 1e-9 {
                prop_assert!(s.ellipse_meets(&g, k));
            }
            if brute - slack > k + 1e-9 {
                prop_assert!(!s.ellipse_meets(&g, k));
            }
        }
    }

    #[test]
    fn mean_inside_gives_zero(s in sector(), r in 0.0..1.0f64, b in -1.0..1.0f64, g in gaussian(Just(Vec2::zeros()))) {
        let g = Gaussian2::new_unchecked(at(r * s.range(), b * s.half_angle()), g.cov);
        prop_assume!(s.contains_local(&g.mean));
        prop_assert_eq!(s.mahalanobis_sq_to(&g), 0.0);
        prop_assert!(s.ellipse_meets(&g, 1e-6));
    }

    #[test]
    fn far_away_never_meets(s in sector(), dir in -PI..PI, g in gaussian(Just(Vec2::zeros()))) {
        // 100·σ_max beyond the arc: d² ≥ 10⁴ ≫ any gate.
        let sigma = g.max_eigenvalue().sqrt();
        let g = Gaussian2::new_unchecked(at(s.range() + 100.0 * sigma, dir), g.cov);
        let k = chi2_quantile(2, 0.95).unwrap();
        prop_assert!(!s.ellipse_meets(&g, k));
        prop_assert!(s.mahalanobis_sq_to(&g) >= 1e4 * (1.0 - 1e-9));
    }
}

#[test]
fn mahalanobis_to_sector_known_cases() {
    let s = Sector::new(10.0, FRAC_PI_8).unwrap();
    // Isotropic unit Gaussian 2 m beyond the arc on the axis: d² = 4.
    let g = Gaussian2::new(Vec2::new(12.0, 0.0), Mat2::identity()).unwrap();
    assert!((s.mahalanobis_sq_to(&g) - 4.0).abs() < 1e-9);
    // Isotropic σ = 2 directly behind the apex, 3 m back: nearest point the apex, d² = 9/4.
    let g = Gaussian2::new(Vec2::new(-3.0, 0.0), Mat2::identity() * 4.0).unwrap();
    assert!((s.mahalanobis_sq_to(&g) - 2.25).abs() < 1e-9);
    // Perpendicular to the upper edge at its mid-point, 1 m out: d² = 1.
    let (c, sn) = (FRAC_PI_8.cos(), FRAC_PI_8.sin());
    let mu = Vec2::new(5.0 * c, 5.0 * sn) + Vec2::new(-sn, c);
    let g = Gaussian2::new(mu, Mat2::identity()).unwrap();
    assert!((s.mahalanobis_sq_to(&g) - 1.0).abs() < 1e-9);
    // A point-mass Gaussian (singular Σ) outside is infinitely far (regularised).
    let g = Gaussian2::new(Vec2::new(12.0, 0.0), Mat2::zeros()).unwrap();
    assert!(s.mahalanobis_sq_to(&g) > 1e9);
    assert!(!s.ellipse_meets(&g, 5.99));
    // … and inside it is at distance 0.
    let g = Gaussian2::new(Vec2::new(5.0, 0.0), Mat2::zeros()).unwrap();
    assert_eq!(s.mahalanobis_sq_to(&g), 0.0);
    assert!(s.ellipse_meets(&g, 5.99));
}

// ------------------------------------------------ the exact ellipse–sector test

/// A thin ellipse crossing the arc (found by the negative-information tests):
/// the arc-sampling search once reported "no intersection" (d² ≈ 39.3), but
/// the exact footprint probability is 0.151. Dense sampling of the arc finds
/// points well inside the 95 % ellipse.
#[test]
fn thin_ellipse_crossing_the_arc_meets() {
    let g = Gaussian2::new_unchecked(
        Vec2::new(0.19005062130815167, -1.262671782032361),
        Mat2::new(0.009629753604346971, 0.029051786497272365, 0.029051786497272365, 0.08766055399160674),
    );
    let s = Sector::new(1.0, 2.0965156765585036).unwrap();
    let k = chi2_quantile(2, 0.95).unwrap();
    assert!(s.ellipse_meets(&g, k));
    let m = s.mahalanobis_sq_to(&g);
    assert!(m < k, "d² = {m}");
    // The certificate: the arc point of smallest Mahalanobis distance on a 10⁵-point grid.
    let info = g.cov.try_inverse().unwrap();
    let best = (0..=100_000)
        .map(|i| {
            let b = -s.half_angle() + 2.0 * s.half_angle() * f64::from(i) / 1e5;
            let d = at(s.range(), b) - g.mean;
            d.dot(&(info * d))
        })
        .fold(f64::INFINITY, f64::min);
    assert!(best < k, "closest arc sample {best}");
    // The exact search agrees with that minimum (it is over the whole sector, so no larger).
    assert!(m <= best * (1.0 + 1e-9) && m > 0.9 * best, "d² = {m}, arc samples {best}");
    assert!(!s.ellipse_meets(&g, 0.99 * m) && s.ellipse_meets(&g, m));
}

#[test]
fn half_angle_sine_and_cosine_are_stored() {
    for (r, a) in SECTORS {
        let s = Sector::new(r, a).unwrap();
        assert_eq!((s.sin_half_angle(), s.cos_half_angle()), a.sin_cos());
    }
}

/// Singular, non-finite and degenerate inputs of the ellipse test and the distance.
#[test]
fn ellipse_test_edge_cases() {
    let s = Sector::new(10.0, FRAC_PI_8).unwrap();
    let k = chi2_quantile(2, 0.95).unwrap();
    // A line along x through (15, 0) with σ = 2: its 95 % segment reaches 15 − 4.9 = 10.1 > R, so it
    // misses; at k = 25/4 the segment reaches exactly 15 − 5 = 10 (d² = 25/4).
    let line = Gaussian2::new_unchecked(Vec2::new(15.0, 0.0), Mat2::new(4.0, 0.0, 0.0, 0.0));
    assert!(!s.ellipse_meets(&line, k));
    assert!(s.ellipse_meets(&line, 6.3));
    assert!((s.mahalanobis_sq_to(&line) - 6.25).abs() < 1e-9);
    // The same line displaced sideways, beside the arc's end, never meets: d² = ∞ or beyond any gate.
    let beside = Gaussian2::new_unchecked(Vec2::new(15.0, 9.0), Mat2::new(4.0, 0.0, 0.0, 0.0));
    assert!(!s.ellipse_meets(&beside, 1e6));
    assert!(s.mahalanobis_sq_to(&beside) > 1e6);
    // A line through the apex, behind the sensor: the apex is on it, so it meets once it reaches 0.
    let behind = Gaussian2::new_unchecked(Vec2::new(-3.0, 0.0), Mat2::new(1.0, 0.0, 0.0, 0.0));
    assert!(s.ellipse_meets(&behind, 9.0) && !s.ellipse_meets(&behind, 8.99));
    assert!((s.mahalanobis_sq_to(&behind) - 9.0).abs() < 1e-9);
    // The apex inside a huge ellipse covering the whole sector.
    let huge = Gaussian2::new_unchecked(Vec2::new(-5.0, 40.0), Mat2::identity() * 1e4);
    assert!(s.ellipse_meets(&huge, 1.0));
    // Non-finite Gaussians and invalid k.
    let nan = Gaussian2::new_unchecked(Vec2::new(f64::NAN, 0.0), Mat2::identity());
    assert!(!s.ellipse_meets(&nan, k) && s.mahalanobis_sq_to(&nan).is_nan());
    let inf = Gaussian2::new_unchecked(Vec2::new(5.0, 0.0), Mat2::new(f64::INFINITY, 0.0, 0.0, 1.0));
    assert!(!s.ellipse_meets(&inf, k));
    let g = Gaussian2::new_unchecked(Vec2::new(12.0, 0.0), Mat2::identity());
    assert!(!s.ellipse_meets(&g, -1.0) && !s.ellipse_meets(&g, f64::NAN));
    // k = 0 is the mean alone.
    assert!(!s.ellipse_meets(&g, 0.0));
    assert!(s.ellipse_meets(&Gaussian2::new_unchecked(Vec2::new(5.0, 0.0), Mat2::identity()), 0.0));
    // Circles tangent to the arc, an edge and a corner from outside, to 1e-9 relative in k.
    let (c, sn) = (FRAC_PI_8.cos(), FRAC_PI_8.sin());
    let corner = Vec2::new(10.0 * c, 10.0 * sn);
    for (mu, d2) in [
        (Vec2::new(13.0, 0.0), 9.0),
        (Vec2::new(5.0 * c, 5.0 * sn) + Vec2::new(-sn, c) * 2.0, 4.0),
        (corner + (corner / 10.0 + Vec2::new(-sn, c)) * 2.0 / 2f64.sqrt(), 4.0),
    ] {
        let g = Gaussian2::new_unchecked(mu, Mat2::identity());
        assert!(!s.ellipse_meets(&g, d2 * (1.0 - 1e-9)) && s.ellipse_meets(&g, d2 * (1.0 + 1e-9)), "{mu:?}");
        assert!((s.mahalanobis_sq_to(&g) - d2).abs() < 1e-10 * d2, "{mu:?}: {}", s.mahalanobis_sq_to(&g));
    }
}

/// A thin Gaussian (axis ratio down to 10⁻³) placed across a point of the
/// sector's boundary — the arc, an edge, a corner or the apex — so that the
/// ellipse crosses it in about half the cases, with `k` and its parameters.
fn thin_case() -> impl Strategy<Value = (Sector, Gaussian2, f64, (f64, f64, f64))> {
    (0.5..30.0f64, 0.05..3.0f64, 0usize..4, -1.0..1.0f64, prop::bool::ANY).prop_flat_map(|(r, a, kind, u, upper)| {
        let s = Sector::new(r, a).expect("valid test fixture");
        let side = if upper { 1.0 } else { -1.0 };
        let anchor = match kind {
            0 => at(r, u * a),
            1 => at(r * 0.5 * (u + 1.0), side * a),
            2 => at(r, side * a),
            _ => Vec2::zeros(),
        };
        (-2.0..0.0f64, -3.0..0.0f64, 0.0..PI, -2.5..2.5f64, -2.5..2.5f64, 1.0..20.0f64).prop_map(
            move |(l1, ratio, phi, along, across, k)| {
                let s1 = r * 10f64.powf(l1);
                let s2 = s1 * 10f64.powf(ratio);
                let (sp, cp) = phi.sin_cos();
                let (e1, e2) = (Vec2::new(cp, sp), Vec2::new(-sp, cp));
                let mean = anchor + e1 * (along * k.sqrt() * s1) + e2 * (across * k.sqrt() * s2);
                let rot = Mat2::new(cp, -sp, sp, cp);
                let cov = rot * Mat2::new(s1 * s1, 0.0, 0.0, s2 * s2) * rot.transpose();
                (s, Gaussian2::new_unchecked(mean, (cov + cov.transpose()) * 0.5), k, (s1, s2, phi))
            },
        )
    })
}

/// Dense samples of the ellipse `{q ≤ k}` of the construction `(σ₁, σ₂, φ)`:
/// its boundary (4000 points, at `1 − 10⁻⁹` of the way out) and its interior
/// (48 radii × 512 bearings of the unit disc mapped onto the ellipse) plus the
/// centre. The boundary is pulled in by 10⁻⁹ so that each sample lies inside
/// the ellipse of the *stored* covariance, which differs from the construction
/// by rounding — a relative `~κ·ε ≈ 10⁶·10⁻¹⁶` in `λ₂` at axis ratio 10⁻³.
fn ellipse_samples(g: &Gaussian2, k: f64, (s1, s2, phi): (f64, f64, f64)) -> impl Iterator<Item = Vec2> + '_ {
    let (sp, cp) = phi.sin_cos();
    let (u, v) = (Vec2::new(cp, sp) * (k.sqrt() * s1), Vec2::new(-sp, cp) * (k.sqrt() * s2));
    let boundary = (0..4000).map(move |i| (1.0 - 1e-9, 2.0 * PI * f64::from(i) / 4000.0));
    let interior = (1..=48).flat_map(|i| (0..512).map(move |j| (f64::from(i) / 49.0, 2.0 * PI * f64::from(j) / 512.0)));
    std::iter::once((0.0, 0.0))
        .chain(boundary)
        .chain(interior)
        .map(move |(rho, t)| g.mean + (u * t.cos() + v * t.sin()) * rho)
}

/// `ellipse_meets` against dense sampling of thin ellipses across the arc,
/// the edges, the corners and the apex, for half-angles up to 3 rad. A sample
/// inside both the ellipse and the sector is a certificate that they meet, so
/// the function must say "meets" whenever the sampling finds one; when it
/// says "meets" and the sampling finds none, the ellipse must still come
/// within the sampling resolution of the sector. Both outcomes must be common.
#[test]
fn ellipse_meets_agrees_with_dense_sampling_of_thin_ellipses() {
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: 768,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x7417),
        failure_persistence: None,
        ..ProptestConfig::default()
    });
    let counts = std::cell::Cell::new((0usize, 0usize, 0usize));
    runner
        .run(&thin_case(), |(s, g, k, axes)| {
            let meets = s.ellipse_meets(&g, k);
            let certificate = ellipse_samples(&g, k, axes).find(|p| s.contains_local(p));
            if let Some(p) = certificate {
                prop_assert!(meets, "sample {p:?} is in both, but ellipse_meets says no: {g:?} k {k} {s:?}");
            }
            if meets && certificate.is_none() {
                // The boundary samples are at most √k·σ₁·2π/4000 apart.
                let resolution = k.sqrt() * axes.0 * 2.0 * PI / 4000.0;
                let closest = ellipse_samples(&g, k, axes).map(|p| distance_to(&s, &p)).fold(f64::INFINITY, f64::min);
                prop_assert!(
                    closest <= resolution * (1.0 + 1e-9) + 1e-12,
                    "meets, but the closest sample is {closest} away (resolution {resolution}): {g:?} k {k} {s:?}"
                );
            }
            let (a, b, c) = counts.get();
            counts.set(if certificate.is_some() {
                (a + 1, b, c)
            } else if meets {
                (a, b + 1, c)
            } else {
                (a, b, c + 1)
            });
            Ok(())
        })
        .unwrap();
    let (certified, uncertified, missed) = counts.get();
    println!("meets with a sampled certificate {certified}, meets without {uncertified}, misses {missed}");
    assert!(certified > 200 && missed > 150, "{certified} / {uncertified} / {missed}");
}

/// Euclidean distance from `p` to the closed sector (brute force over the
/// arc and the two edges; 0 inside).
fn distance_to(s: &Sector, p: &Vec2) -> f64 {
    if s.contains_local(p) {
        return 0.0;
    }
    let (r, a) = (s.range(), s.half_angle());
    let mut best = f64::INFINITY;
    for sign in [1.0, -1.0] {
        let e = Vec2::new(a.cos(), sign * a.sin());
        let t = p.dot(&e).clamp(0.0, r);
        best = best.min((p - e * t).norm());
    }
    let b = p[1].atan2(p[0]).clamp(-a, a);
    best.min((p - at(r, b)).norm())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, rng_seed: proptest::test_runner::RngSeed::Fixed(0x282eb8), failure_persistence: None, ..ProptestConfig::default() })]

    /// The exact ellipse test against a brute force on the boundary of
    /// Gaussians of any size and shape (standard deviations 10⁻³…20 m) around
    /// sectors of any width: 4000 points of the ellipse's boundary, its
    /// centre and the apex. "Miss" must mean that none of them is in the
    /// sector; "meets" must mean that one of them is within the sampling
    /// resolution of the sector — consecutive boundary samples are at most
    /// `√(kλ₁)·2π/4000` apart, so if the boundary enters the sector some
    /// sample lies within that distance of it — or the apex is in the ellipse.
    #[test]
    fn ellipse_test_agrees_with_boundary_sampling(
        (r, a) in (1.0..50.0f64, 0.05..3.0f64), (rho, bearing) in (0.0..2.0f64, -PI..PI),
        (l1, l2, theta) in (-3.0..1.301f64, -3.0..1.301f64, 0.0..PI),
    ) {
        let s = Sector::new(r, a).unwrap();
        let (s1, s2) = (10f64.powf(l1), 10f64.powf(l2));
        let (sp, cp) = theta.sin_cos();
        let rot = Mat2::new(cp, -sp, sp, cp);
        let cov = rot * Mat2::new(s1 * s1, 0.0, 0.0, s2 * s2) * rot.transpose();
        let g = Gaussian2::new_unchecked(at(rho * r, bearing), (cov + cov.transpose()) * 0.5);
        let k = chi2_quantile(2, 0.95).unwrap();
        let meets = s.ellipse_meets(&g, k);
        let l = g.cholesky_psd();
        let n = 4000;
        let mut min_dist = f64::INFINITY;
        let mut any_inside = s.contains_local(&g.mean);
        for i in 0..n {
            let t = 2.0 * PI * f64::from(i) / f64::from(n);
            let p = g.mean + l * Vec2::new(t.cos(), t.sin()) * k.sqrt();
            any_inside |= s.contains_local(&p);
            min_dist = min_dist.min(distance_to(&s, &p));
        }
        let info = g.information_regularized();
        let apex_in = g.mean.dot(&(info * g.mean)) <= k;
        if meets {
            let resolution = (k * g.max_eigenvalue().max(0.0)).sqrt() * 2.0 * PI / f64::from(n);
            prop_assert!(any_inside || apex_in || min_dist <= resolution + 1e-9,
                "meets, but the closest sample is {min_dist} away (resolution {resolution})");
        } else {
            prop_assert!(!any_inside && !apex_in, "miss, but a sample is inside");
        }
    }

    /// For thin Gaussians the distance is the threshold of the test: the
    /// ellipse at `(1 + 10⁻⁹)·d²` meets the sector, the one at `(1 − 10⁻⁶)·d²`
    /// does not, and no sampled point of the sector is closer.
    #[test]
    fn mahalanobis_sq_to_is_the_threshold_for_thin_gaussians((s, g, _, (s1, s2, phi)) in thin_case()) {
        let m = s.mahalanobis_sq_to(&g);
        prop_assert!(m >= 0.0 && m.is_finite());
        prop_assert_eq!(m == 0.0, s.contains_local(&g.mean));
        if m > 0.0 {
            prop_assert!(s.ellipse_meets(&g, m * (1.0 + 1e-9)) && !s.ellipse_meets(&g, m * (1.0 - 1e-6)), "d² = {}", m);
        }
        // q from the construction (σ₁, σ₂, φ): no grid point of the sector may be closer than m
        // (to 1e-9 relative: the stored covariance differs from the construction by rounding).
        let (sp, cp) = phi.sin_cos();
        let q = |p: Vec2| {
            let d = p - g.mean;
            ((cp * d[0] + sp * d[1]) / s1).powi(2) + ((-sp * d[0] + cp * d[1]) / s2).powi(2)
        };
        let (r, a) = (s.range(), s.half_angle());
        for i in 0..=200 {
            for j in 0..=200 {
                let p = at(r * f64::from(i) / 200.0, -a + 2.0 * a * f64::from(j) / 200.0);
                prop_assert!(m <= q(p) * (1.0 + 1e-9) + 1e-12, "d² = {} but q = {} at {:?}", m, q(p), p);
            }
        }
    }
}
