//! The Table 4.2 scenario (thesis §4.4): its configuration file, the paired
//! sweep that flies it (JCBB, UMS with the grid NI method, NAPS), short
//! missions of each, and the compass approach of the seek phase.
#![allow(clippy::unwrap_used, clippy::panic)]

use naps_experiment::Estimator;
use naps_experiment::mission::{Ending, fly};
use naps_experiment::tree_config::Prepared;
use naps_geometry::wrap_angle;
use naps_scenario::{Approach, Config, Ingress, MissionSeed, NiMethod, sample_world};
use naps_sweep::{Sweep, SweepError};
use std::path::{Path, PathBuf};
use toml::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario() -> Config {
    Config::from_file(&root().join("fixtures/scenarios/table4-2.toml")).unwrap()
}

fn sweep() -> Sweep {
    Sweep::from_file(&root().join("fixtures/sweeps/table4-2.toml")).unwrap()
}

#[test]
fn the_scenario_file_is_section_4_4_over_the_baseline() {
    let c = scenario();
    let mut expected = Config::baseline();
    expected.world.rows = 4;
    expected.world.cols = 4;
    expected.world.feature_sigma_e = 5.0;
    expected.world.feature_sigma_n = 5.0;
    expected.world.truth_sigma_scale = 0.2;
    expected.mission.ingress = Ingress::Compass8;
    expected.mission.approach = Approach::Compass8;
    expected.mission.seek_max_steps = 50;
    assert_eq!(c, expected);
    // The seek budget: the baseline's plus the approach point's detour, 2 × approach_distance.
    let base = Config::baseline().mission;
    let detour = 2.0 * c.mission.approach_distance / c.mission.seek_max_step;
    assert_eq!(c.mission.seek_max_steps as f64, base.seek_max_steps as f64 + detour);
    // It holds the planned seek path — from the end of the turned survey to the approach point
    // of the true target, then to the target — of every one of 2000 worlds.
    let budget = c.mission.seek_max_steps as f64 * c.mission.seek_max_step;
    let mut longest: f64 = 0.0;
    for m in 0..2000 {
        let w = sample_world(&c, &MissionSeed::new(1, m));
        let a = w.approach.unwrap();
        let t = w.true_features[w.target];
        longest = longest.max((t + a.offset() - w.survey.last().unwrap()).norm() + a.distance);
    }
    assert!(longest < budget, "a planned seek path of {longest:.1} m, budget {budget} m");
}

#[test]
fn the_sweep_is_the_scenario_with_three_paired_estimators() {
    let s = sweep();
    assert!(s.n >= 2000, "n = {}", s.n);
    assert_eq!(s.points.len(), 1);
    assert!(s.paths.is_empty());
    let point = &s.points[0];
    assert_eq!(point.config, scenario(), "[base] of the sweep and the scenario file disagree");
    let scorers: Vec<Estimator> = s.series.iter().map(|x| x.scorer).collect();
    assert_eq!(scorers, [Estimator::Jcbb, Estimator::Ums, Estimator::Naps]);
    assert_eq!(s.series[s.reference].scorer, Estimator::Jcbb);
    // UMS with the grid NI method, as Folkesson ran it; NAPS with the baseline's.
    assert_eq!(point.series[1].negative_info.method, NiMethod::Grid);
    assert_eq!(point.series[2].negative_info.method, Config::baseline().negative_info.method);
    let mut ums = point.series[1].clone();
    ums.negative_info.method = point.config.negative_info.method;
    assert_eq!(ums, point.config, "the UMS series changes the NI method only");
    assert_eq!(point.series[0], point.config);
    assert_eq!(point.series[2], point.config);
    for c in &point.series {
        Prepared::new(c.clone()).unwrap();
    }
}

#[test]
fn a_short_mission_of_each_estimator_flies() {
    let s = sweep();
    let missions = [0, 1, 2];
    let rows = s.run_point(0, &missions, &|_| {}).unwrap();
    assert_eq!(rows.len(), 3 * missions.len());
    let config = &s.points[0].config;
    let mut headings = Vec::new();
    for m in missions {
        let world = sample_world(config, &MissionSeed::new(s.seed, m));
        headings.push(world.ingress.turn);
        let bound = (world.survey.len() + config.mission.seek_max_steps) as u32;
        for row in rows.iter().filter(|r| r.record.mission == m) {
            let r = &row.record;
            assert!(r.final_distance.is_finite() && r.ml_terms.mahalanobis.is_finite(), "{row:?}");
            assert!(r.steps <= bound && r.seek_steps as usize <= config.mission.seek_max_steps, "{row:?}");
            assert!(r.survey_steps as usize <= world.survey.len(), "{row:?}");
            if r.scorer == Estimator::Jcbb {
                assert_eq!(r.max_hypotheses, 1);
            }
        }
    }
    headings.dedup();
    assert!(headings.len() > 1, "the three missions enter from one heading: {headings:?}");
}

#[test]
fn a_series_may_not_change_the_ingress_or_the_approach() {
    let text = std::fs::read_to_string(root().join("fixtures/sweeps/table4-2.toml")).unwrap();
    for (key, value) in
        [("mission.ingress", "\"south\""), ("mission.approach", "\"direct\""), ("mission.approach_distance", "5.0")]
    {
        let bad = text.replace(
            "overrides = { negative_info.method = \"grid\" }",
            &format!("overrides = {{ negative_info.method = \"grid\", {key} = {value} }}"),
        );
        let e = Sweep::from_toml_str(&bad, "table4-2", "bad.toml").unwrap_err();
        assert!(
            matches!(&e, SweepError::Invalid { key: k, .. } if *k == format!("series[1].overrides.{key}")),
            "{key}: {e}"
        );
        assert!(e.to_string().contains("may not change the world"), "{e}");
    }
}

/// The scenario with next to no noise: the ML estimate is the truth within centimetres.
fn quiet() -> Config {
    let mut c = scenario();
    c.world.feature_sigma_e = 0.01;
    c.world.feature_sigma_n = 0.01;
    c.robot.initial_sigma_scale = 0.01;
    c.robot.odometry_sigma_per_metre = [0.001, 0.001, 0.01];
    c.robot.odometry_sigma_per_turn = [0.001, 0.001, 0.01];
    c.estimator.max_hypotheses = 3;
    c
}

#[test]
fn the_seek_phase_passes_the_approach_point_then_arrives_from_its_bearing() {
    let c = quiet();
    let prep = Prepared::new(c.clone()).unwrap();
    let mut bearings = Vec::new();
    let mut detours = 0;
    for m in 0..6 {
        let seed = MissionSeed::new(5, m);
        let world = sample_world(&c, &seed);
        let a = world.approach.unwrap();
        bearings.push(a.from);
        let target = world.true_features[world.target];
        let point = target + a.offset();
        let (record, trace) = fly(&prep, &world, &seed, Estimator::Jcbb, true).unwrap();
        let steps = trace.unwrap().steps;
        assert_eq!(record.ending, Ending::Arrived, "mission {m}: {record:?}");
        assert!(record.success, "mission {m}: {record:?}");
        // The first seek step at the approach point, within the arrival radius (and the noise).
        let at = steps
            .iter()
            .position(|s| s.seeking && (s.true_pose.position() - point).norm() <= c.mission.arrive_radius + 0.05)
            .unwrap_or_else(|| panic!("mission {m} never passed its approach point {point:?} ({:?})", a.from));
        let last = steps.last().unwrap().true_pose;
        // The last leg runs from the approach point to the target: about 10 m at 2 m a step, and
        // the robot ends heading from the approach point's bearing toward the target.
        assert!(steps.len() - at > 5 && steps.len() - at < 12, "mission {m}: {} steps after", steps.len() - at);
        let heading = (a.from.angle() + std::f64::consts::PI) - last.theta;
        assert!(wrap_angle(heading).abs() < 0.35, "mission {m}: heading {} vs {:?}", last.theta, a.from);
        // With approach = "direct" the same mission seeks straight at the target, in no more
        // steps (as many when the approach point lies on the way).
        let direct = c.with_override("mission.approach", Value::String("direct".into())).unwrap();
        let direct_world = sample_world(&direct, &seed);
        assert_eq!(direct_world.approach, None);
        assert_eq!(direct_world.survey, world.survey);
        let (d, _) = fly(&Prepared::new(direct).unwrap(), &direct_world, &seed, Estimator::Jcbb, false).unwrap();
        assert!(d.success && d.seek_steps <= record.seek_steps, "mission {m}: direct {d:?}, approach {record:?}");
        detours += u32::from(d.seek_steps < record.seek_steps);
    }
    assert!(detours >= 3, "only {detours} of 6 approaches made a detour");
    bearings.sort();
    bearings.dedup();
    assert!(bearings.len() > 1, "{bearings:?}");
}
