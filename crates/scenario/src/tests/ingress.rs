//! The compass ingress and approach (`mission.ingress`, `mission.approach`):
//! the turned plan, its draws, the mission region, validation.

use super::*;
use crate::config::Num;
use naps_geometry::Vec2;
use std::f64::consts::FRAC_PI_2;

fn compass() -> Config {
    base()
        .with_override("mission.ingress", Value::String("compass8".into()))
        .unwrap()
        .with_override("mission.approach", Value::String("compass8".into()))
        .unwrap()
}

/// The first mission of master seed `master` whose ingress draw is `k`.
fn mission_with_ingress(config: &Config, master: u64, k: usize) -> MissionSeed {
    (0..1000)
        .map(|m| MissionSeed::new(master, m))
        .find(|s| sample_world(config, s).ingress.turn.index() == k)
        .unwrap_or_else(|| panic!("no mission of the first 1000 has ingress {k}"))
}

#[test]
fn compass_directions_are_exact_on_the_axes_and_unit_on_the_diagonals() {
    assert_eq!(Compass8::ALL.map(Compass8::name), ["E", "NE", "N", "NW", "W", "SW", "S", "SE"]);
    for d in Compass8::ALL {
        let (c, s) = d.cos_sin();
        assert!((c - d.angle().cos()).abs() < 1e-15 && (s - d.angle().sin()).abs() < 1e-15, "{d:?}");
        assert!((d.unit().norm() - 1.0).abs() < 1e-15);
        assert_eq!(Compass8::new(d.index()), Some(d));
        assert_eq!(d.turned_by(Compass8::EAST), d);
    }
    assert_eq!(Compass8::new(8), None);
    assert_eq!(Compass8::NORTH.cos_sin(), (0.0, 1.0));
    assert_eq!(Compass8::new(4).unwrap().cos_sin(), (-1.0, 0.0));
    assert_eq!(Compass8::new(7).unwrap().turned_by(Compass8::NORTH), Compass8::new(1).unwrap());
}

#[test]
fn the_turned_plan_keeps_every_distance_from_the_field_centre() {
    let c = compass();
    let centre = field_centre(&c);
    assert_eq!((centre[0], centre[1]), (15.0, 15.0));
    let plan = survey_waypoints(&c);
    let start = nominal_start(&c);
    for k in Compass8::ALL {
        let r = plan_rotation(&c, k);
        assert_eq!(r.turn, k);
        for (p, q) in plan.iter().zip(plan.iter().map(|p| r.point(*p))) {
            assert!(((q - centre).norm() - (p - centre).norm()).abs() < 1e-9, "k = {k:?}: {p:?} → {q:?}");
            // The turn is k·45° about the centre.
            if (p - centre).norm() > 1e-9 {
                let turned = (q - centre)[1].atan2((q - centre)[0]) - (p - centre)[1].atan2((p - centre)[0]);
                assert!(naps_geometry::wrap_angle(turned - k.angle()).abs() < 1e-9, "k = {k:?}: {turned}");
            }
        }
        // Consecutive waypoints stay as far apart as planned.
        let turned: Vec<Vec2> = plan.iter().map(|p| r.point(*p)).collect();
        for (a, b) in plan.windows(2).zip(turned.windows(2)) {
            assert!(((b[1] - b[0]).norm() - (a[1] - a[0]).norm()).abs() < 1e-9);
        }
        let s = r.pose(start);
        assert!(((s.position() - centre).norm() - 30.0).abs() < 1e-9, "{s:?}");
        // The heading: north turned by k·45°, which is the direction Compass8::NORTH.turned_by(k).
        let heading = naps_geometry::wrap_angle(FRAC_PI_2 + k.angle());
        assert!(naps_geometry::wrap_angle(s.theta - heading).abs() < 1e-12, "k = {k:?}: {}", s.theta);
        assert!(naps_geometry::wrap_angle(s.theta - Compass8::NORTH.turned_by(k).angle()).abs() < 1e-12);
        // The start still looks at the field's centre.
        let to_centre = centre - s.position();
        assert!(naps_geometry::wrap_angle(to_centre[1].atan2(to_centre[0]) - s.theta).abs() < 1e-9);
    }
}

#[test]
fn a_turn_by_zero_is_the_plan_as_planned_bit_for_bit() {
    let c = compass();
    let r = plan_rotation(&c, Compass8::EAST);
    assert!(r.is_identity());
    // Points the arithmetic c + (p − c) would round differently are returned as they are.
    for p in [Vec2::new(0.1, 0.7), Vec2::new(1e-17, -3.3), Vec2::new(15.000000000000002, 1e300)] {
        assert_eq!(r.point(p), p);
    }
    let seed = mission_with_ingress(&c, 3, 0);
    let turned = sample_world(&c, &seed);
    let south = sample_world(&base(), &seed);
    assert_eq!(turned.survey, survey_waypoints(&c));
    assert_eq!(turned.survey, south.survey);
    assert_eq!(turned.nominal_start, south.nominal_start);
    assert_eq!(turned.initial_cov, south.initial_cov);
    assert_eq!(turned.true_start, south.true_start);
    // With ingress = "south" every draw is the identity.
    for m in 0..50 {
        let w = sample_world(&base(), &MissionSeed::new(9, m));
        assert!(w.ingress.is_identity());
        assert_eq!(w.approach, None);
        assert_eq!(w.survey, survey_waypoints(&base()));
    }
}

#[test]
fn the_start_its_covariance_and_its_error_turn_with_the_plan() {
    let c = compass();
    for k in [1, 2, 5] {
        let seed = mission_with_ingress(&c, 11, k);
        let turned = sample_world(&c, &seed);
        let south = sample_world(&base(), &seed);
        let r = turned.ingress;
        // The other streams are not moved: map, truth, target.
        assert_eq!(turned.prior_map, south.prior_map);
        assert_eq!(turned.true_features, south.true_features);
        assert_eq!(turned.target, south.target);
        // The true start's error is the south error, turned (the same three normals).
        let e_south = south.true_start.position() - south.nominal_start.position();
        let e_turned = turned.true_start.position() - turned.nominal_start.position();
        assert!((e_turned - r.vector(e_south)).norm() < 1e-9, "k = {k}");
        let dt = naps_geometry::wrap_angle(turned.true_start.theta - turned.nominal_start.theta);
        let dt_south = naps_geometry::wrap_angle(south.true_start.theta - south.nominal_start.theta);
        assert!((dt - dt_south).abs() < 1e-12);
        // The covariance: the same eigenvalues, 16 and 64 m², along the turned axes.
        let p = turned.initial_cov;
        assert_eq!(p, p.transpose());
        assert!((p[(0, 0)] + p[(1, 1)] - 80.0).abs() < 1e-9);
        assert!((p[(0, 0)] * p[(1, 1)] - p[(0, 1)] * p[(1, 0)] - 16.0 * 64.0).abs() < 1e-6);
        assert_eq!(p[(2, 2)], south.initial_cov[(2, 2)]);
        let along = r.vector(Vec2::new(0.0, 1.0));
        let variance_along = (along.transpose() * p.fixed_view::<2, 2>(0, 0).into_owned() * along)[(0, 0)];
        assert!((variance_along - 64.0).abs() < 1e-9, "k = {k}: {variance_along}");
        match k {
            2 => assert_eq!((p[(0, 0)], p[(1, 1)], p[(0, 1)]), (64.0, 16.0, 0.0)),
            1 | 5 => {
                assert!((p[(0, 0)] - 40.0).abs() < 1e-9 && (p[(1, 1)] - 40.0).abs() < 1e-9);
                assert!((p[(0, 1)] + 24.0).abs() < 1e-9, "{p}");
            }
            _ => {}
        }
    }
}

#[test]
fn the_eight_ingress_headings_and_approach_bearings_are_equally_likely() {
    // n = 4000 missions: each count ~ Binomial(4000, 1/8), mean 500, standard
    // error √(4000·(1/8)·(7/8)) ≈ 20.9. Tolerance: 5 standard errors, [396, 604]
    // (a false alarm per count has probability below 1e-6).
    let c = compass();
    let n = 4000u64;
    let se = (n as f64 * (1.0 / 8.0) * (7.0 / 8.0)).sqrt();
    let (lo, hi) = (n as f64 / 8.0 - 5.0 * se, n as f64 / 8.0 + 5.0 * se);
    let mut ingress = [0u64; 8];
    let mut approach = [0u64; 8];
    for m in 0..n {
        let w = sample_world(&c, &MissionSeed::new(2011, m));
        ingress[w.ingress.turn.index()] += 1;
        let a = w.approach.expect("approach = compass8 gives an approach point");
        assert_eq!(a.distance, 10.0);
        assert!((a.offset().norm() - 10.0).abs() < 1e-12);
        approach[a.from.index()] += 1;
        // The heading the plan starts with is the drawn one.
        let heading = Compass8::NORTH.turned_by(w.ingress.turn).angle();
        assert!(naps_geometry::wrap_angle(w.nominal_start.theta - heading).abs() < 1e-12);
    }
    for counts in [ingress, approach] {
        assert_eq!(counts.iter().sum::<u64>(), n);
        assert!(counts.iter().all(|&k| (lo..=hi).contains(&(k as f64))), "{counts:?} outside [{lo:.0}, {hi:.0}]");
    }
    // The two draws come from different streams: they are not the same sequence.
    let same = (0..200)
        .map(|m| sample_world(&c, &MissionSeed::new(2011, m)))
        .filter(|w| w.approach.is_some_and(|a| a.from == w.ingress.turn))
        .count();
    assert!(same < 60, "{same} of 200 equal");
}

/// Every point of `pts` grown by `r` on both axes lies in `[lo, hi]`.
fn inside(pts: &[Vec2], r: f64, (lo, hi): (Vec2, Vec2)) -> Result<(), String> {
    for p in pts {
        if p[0] - r < lo[0] - 1e-9 || p[1] - r < lo[1] - 1e-9 || p[0] + r > hi[0] + 1e-9 || p[1] + r > hi[1] + 1e-9 {
            return Err(format!("{p:?} ± {r} outside [{lo:?}, {hi:?}]"));
        }
    }
    Ok(())
}

#[test]
fn the_mission_region_holds_everything_a_turned_mission_reaches() {
    let scenario = stated_sigma_5m(compass());
    let mut configs = vec![compass(), scenario];
    for (path, value) in [
        ("world.cols", i(7)),
        ("world.rows", i(1)),
        ("world.offset", f(0.4)),
        ("mission.survey_offset", f(-1.5)),
        ("mission.approach_distance", f(60.0)),
        ("mission.survey_overshoot", f(0.0)),
        ("sensor.range", f(3.0)),
    ] {
        configs.push(compass().with_override(path, value).unwrap());
    }
    for c in &configs {
        let bounds = field_bounds(c);
        let range = c.sensor.range;
        let d = c.world.spacing;
        // The region holds the one of the plan as planned.
        let south = c.with_override("mission.ingress", Value::String("south".into())).unwrap();
        let (slo, shi) = field_bounds(&south);
        inside(&[slo, shi], 0.0, bounds).unwrap();
        // Every turned survey waypoint, survey corner and nominal start, with the sonar's reach.
        for k in Compass8::ALL {
            let r = plan_rotation(c, k);
            let mut pts: Vec<Vec2> = survey_waypoints(c).into_iter().map(|p| r.point(p)).collect();
            pts.extend(survey_corners(c).map(|p| r.point(p)));
            pts.push(r.pose(nominal_start(c)).position());
            inside(&pts, range, bounds).unwrap_or_else(|e| panic!("k = {k:?}: {e}\n{}", c.to_toml_string()));
        }
        // Every a-priori node displaced by up to offset·d, and every approach point.
        let shift = c.world.offset * d;
        let mut pts = Vec::new();
        for k in 0..c.world.n_features() {
            let g = grid_node(c, k);
            pts.push(g);
            for a in Compass8::ALL {
                pts.push(g + a.unit() * shift + a.unit() * c.mission.approach_distance);
                pts.push(g + a.unit() * shift);
            }
        }
        inside(&pts, range, bounds).unwrap_or_else(|e| panic!("{e}\n{}", c.to_toml_string()));
    }
    // The Table 4.2 region: the ±50 m square about (15, 15) turned by 45°, √2·50 on each side.
    let (lo, hi) = field_bounds(&configs[1]);
    let h = 50.0 * std::f64::consts::SQRT_2;
    assert!((lo[0] - (15.0 - h)).abs() < 1e-9 && (hi[1] - (15.0 + h)).abs() < 1e-9, "{lo:?} {hi:?}");
    // The defaults leave the baseline region alone.
    let (lo, hi) = field_bounds(&base());
    assert_eq!((lo[0], lo[1], hi[0], hi[1]), (-35.0, -35.0, 65.0, 65.0));
}

#[test]
fn the_compass_keys_parse_print_and_validate() {
    assert_eq!(base().mission.ingress, Ingress::South);
    assert_eq!(base().mission.approach, Approach::Direct);
    let c = Config::from_toml_str("[mission]\ningress = \"compass8\"\napproach = \"compass8\"\n", "c.toml").unwrap();
    assert_eq!((c.mission.ingress, c.mission.approach), (Ingress::Compass8, Approach::Compass8));
    assert_eq!(Config::from_toml_str(&c.to_toml_string(), "printed").unwrap(), c);
    assert_ne!(c.fingerprint(), base().fingerprint());
    let text = base().to_toml_string();
    for line in ["ingress = \"south\"", "approach = \"direct\"", "approach_distance = 10.0"] {
        assert!(text.lines().any(|l| l == line), "{line}");
    }
    let e = Config::from_toml_str("[mission]\ningress = \"north\"\n", "c.toml").unwrap_err();
    assert_eq!(e.key_path(), Some("mission.ingress"), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("line 2, column 11: mission.ingress: unknown variant `north`"), "{msg}");
    assert!(msg.contains("expected `south` or `compass8`"), "{msg}");
    let e = Config::from_toml_str("[mission]\napproach = \"sideways\"\n", "c.toml").unwrap_err();
    assert_eq!(e.key_path(), Some("mission.approach"), "{e}");
    for (v, rule) in [(0.0, "must be > 0"), (-3.0, "must be > 0"), (f64::NAN, "must be finite and > 0")] {
        let e = base().with_override("mission.approach_distance", f(v)).unwrap_err();
        assert_eq!(e.to_string(), format!("mission.approach_distance = {}: {rule}", Num(v)));
    }
    let e = base().with_override("mission.approach_distance", f(2e6)).unwrap_err();
    assert_eq!(e.to_string(), "mission.approach_distance = 2000000: must be <= 1000000");
    // Under the grid method, the larger region of a compass ingress counts against the cell limit.
    let grid = compass().with_override("negative_info.method", Value::String("grid".into())).unwrap();
    let e = grid.with_override("negative_info.grid_cell", f(0.07)).unwrap_err();
    assert_eq!(e.key_path(), Some("negative_info.grid_cell"), "{e}");
    base()
        .with_override("negative_info.method", Value::String("grid".into()))
        .unwrap()
        .with_override("negative_info.grid_cell", f(0.07))
        .unwrap();
}

#[test]
fn the_compass_draws_are_pinned() {
    // Golden values of the determinism contract (master 1, missions 0 … 7; docs/REPRODUCIBILITY.md):
    // the ingress turn k (k·45°) and the approach bearing k.
    let c = compass();
    let drawn: Vec<(usize, usize)> = (0..8)
        .map(|m| sample_world(&c, &MissionSeed::new(1, m)))
        .map(|w| (w.ingress.turn.index(), w.approach.unwrap().from.index()))
        .collect();
    assert_eq!(drawn, [(6, 1), (7, 0), (5, 0), (3, 0), (6, 6), (5, 1), (1, 3), (7, 4)]);
}
