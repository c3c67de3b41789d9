//! Crate tests: configuration reading, writing, validation; world generation.

use crate::*;
use std::collections::BTreeSet;
use toml::Value;

fn base() -> Config {
    Config::baseline()
}

// ---------------------------------------------------------------- baseline

#[test]
fn baseline_fixture_parses_validates_and_matches_table_4_1() {
    let parsed: Config = toml::from_str(BASELINE_TOML).expect("fixture parses as a complete Config");
    assert_eq!(parsed, Config::table_4_1());
    assert_eq!(base(), parsed);
    base().validate().expect("baseline validates");
    // A few Table 4.1 values, spelled out.
    let c = base();
    assert_eq!((c.world.rows, c.world.cols, c.world.spacing), (4, 4, 10.0));
    assert_eq!(c.estimator.bhattacharyya_threshold, 0.729);
    assert_eq!(c.sensor.half_angle_deg, 22.5);
    assert_eq!(c.robot.initial_sigma, [4.0, 8.0, 2.0]);
}

#[test]
fn fixture_is_the_canonical_serialization() {
    // fixtures/baseline.toml is exactly what `naps config --print` writes for the
    // baseline; regenerate it with `naps config --print > fixtures/baseline.toml`.
    assert_eq!(BASELINE_TOML, base().to_toml_string());
}

#[test]
fn canonical_key_list_matches_serde() {
    let serde_tree = Value::try_from(base()).expect("serializes");
    assert_eq!(serde_tree, Value::Table(base().to_table()));
    let keys: Vec<String> = base().keys().iter().map(ConfigKey::path).collect();
    let unique: BTreeSet<&String> = keys.iter().collect();
    assert_eq!(unique.len(), keys.len(), "duplicate keys");
    for k in base().keys() {
        assert!(!k.comment.is_empty(), "{} has no comment", k.path());
        assert!(TABLES.iter().any(|(t, _)| *t == k.table));
    }
}

#[test]
fn every_choice_is_marked_and_every_comment_cites_a_source() {
    let text = base().to_toml_string();
    assert!(text.matches("[choice]").count() >= 15, "{text}");
    for k in base().keys() {
        assert!(
            k.comment.contains("Table 4.1")
                || k.comment.contains("[choice]")
                || k.comment.contains("base simulator")
                || k.comment.contains("thesis")
                || k.comment.contains("Fig."),
            "{} cites no source",
            k.path()
        );
    }
}

#[test]
fn baseline_round_trips_through_toml() {
    let text = base().to_toml_string();
    assert_eq!(Config::from_toml_str(&text, "canonical").unwrap(), base());
    // A configuration with awkward floats round-trips too.
    let c = base()
        .with_override("world.visibility", Value::Float(0.1 + 0.2))
        .unwrap()
        .with_override("negative_info.exact_tolerance", Value::Float(1.234_567_890_123e-7))
        .unwrap()
        .with_override("estimator.min_score", Value::Float(-1e300))
        .unwrap();
    assert_eq!(Config::from_toml_str(&c.to_toml_string(), "c").unwrap(), c);
}

#[test]
fn derived_quantities() {
    let c = base();
    // Per distance (the base simulator's form): a 4 m advance after a 45° turn
    // adds 4 × (0.01 m, 0.01 m, 2°)² and ½ × (0.03 m, 0.03 m, 2.5°)².
    let q = c.robot.odometry_cov(std::f64::consts::FRAC_PI_4, 4.0);
    let var_xy = 4.0 * 0.01f64.powi(2) + 0.5 * 0.03f64.powi(2);
    let var_t = 4.0 * 2f64.to_radians().powi(2) + 0.5 * 2.5f64.to_radians().powi(2);
    assert!((q[(0, 0)] - var_xy).abs() < 1e-17 && (q[(1, 1)] - var_xy).abs() < 1e-17);
    assert!((q[(2, 2)] - var_t).abs() < 1e-17);
    assert_eq!(c.robot.odometry_cov(0.0, 0.0), naps_geometry::Mat3::zeros());
    // Per step: the same Q whatever the step.
    let per_step = c.with_override("robot.odometry_model", Value::String("per_step".into())).unwrap();
    let q = per_step.robot.odometry_cov(1.0, 0.5);
    assert!((q[(0, 0)] - 0.01).abs() < 1e-15 && (q[(1, 1)] - 0.01).abs() < 1e-15);
    assert!((q[(2, 2)] - (1f64.to_radians()).powi(2)).abs() < 1e-18);
    assert_eq!(per_step.robot.odometry_cov(0.0, 4.0), q);
    let p = c.robot.initial_cov();
    assert_eq!((p[(0, 0)], p[(1, 1)]), (16.0, 64.0));
    assert!((p[(2, 2)] - (2f64.to_radians()).powi(2)).abs() < 1e-18);
    assert_eq!(p[(0, 1)], 0.0);
    let scaled = c.with_override("robot.initial_sigma_scale", Value::Float(2.0)).unwrap();
    assert_eq!(scaled.robot.initial_cov()[(1, 1)], 256.0);
    assert!((c.robot.max_turn() - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    let sector = c.sensor.sector().unwrap();
    assert!((sector.half_angle() - std::f64::consts::PI / 8.0).abs() < 1e-15);
    assert_eq!(sector.range(), 20.0);
    let r = c.sensor.noise_cov();
    assert!((r[(0, 0)] - 0.0009).abs() < 1e-15);
    assert!((r[(1, 1)] - 0.125f64.to_radians().powi(2)).abs() < 1e-20);
    assert_eq!(c.world.feature_cov(), naps_geometry::Mat2::identity());
    assert_eq!(c.world.n_features(), 16);
    let mut bad = c.sensor.clone();
    bad.range = -1.0;
    assert_eq!(bad.sector().unwrap_err().to_string(), "sensor.range = -1: must be > 0");
}

// ---------------------------------------------------------------- validation

/// `c` with the Table 4.2 scenario's stated feature σ of 5 m on both axes.
fn stated_sigma_5m(c: Config) -> Config {
    c.with_override("world.feature_sigma_e", f(5.0)).unwrap().with_override("world.feature_sigma_n", f(5.0)).unwrap()
}

fn f(v: f64) -> Value {
    Value::Float(v)
}

fn i(v: i64) -> Value {
    Value::Integer(v)
}

fn fa(v: [f64; 3]) -> Value {
    Value::Array(v.iter().map(|x| Value::Float(*x)).collect())
}

#[test]
fn every_rule_gives_its_exact_message() {
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    let cases: Vec<(&str, Value, &str)> = vec![
        ("world.rows", i(0), "world.rows = 0: must be >= 1"),
        ("world.cols", i(0), "world.cols = 0: must be >= 1"),
        ("world.cols", i(20_000), "world.cols = 20000: rows * cols must be <= 10000 (is 80000)"),
        ("world.spacing", f(0.0), "world.spacing = 0: must be > 0"),
        ("world.spacing", f(-1.0), "world.spacing = -1: must be > 0"),
        ("world.spacing", f(inf), "world.spacing = inf: must be finite and > 0"),
        ("world.spacing", f(nan), "world.spacing = NaN: must be finite and > 0"),
        ("world.offset", f(1.5), "world.offset = 1.5: must be within [0, 1]"),
        ("world.offset", f(-0.1), "world.offset = -0.1: must be within [0, 1]"),
        ("world.feature_sigma_e", f(-1.0), "world.feature_sigma_e = -1: must be finite and >= 0"),
        ("world.feature_sigma_n", f(nan), "world.feature_sigma_n = NaN: must be finite and >= 0"),
        ("world.truth_sigma_scale", f(-0.1), "world.truth_sigma_scale = -0.1: must be within [0, 10]"),
        ("world.truth_sigma_scale", f(nan), "world.truth_sigma_scale = NaN: must be within [0, 10]"),
        ("world.truth_sigma_scale", f(11.0), "world.truth_sigma_scale = 11: must be within [0, 10]"),
        ("world.visibility", f(1.7), "world.visibility = 1.7: must be within [0, 1]"),
        ("world.visibility", f(nan), "world.visibility = NaN: must be within [0, 1]"),
        ("world.clutter_rate", f(-1.0), "world.clutter_rate = -1: must be finite and >= 0"),
        ("world.clutter_rate", f(101.0), "world.clutter_rate = 101: must be within [0, 100]"),
        ("robot.max_step", f(0.0), "robot.max_step = 0: must be > 0"),
        ("robot.max_turn_deg", f(0.0), "robot.max_turn_deg = 0: must be within (0, 180]"),
        ("robot.max_turn_deg", f(181.0), "robot.max_turn_deg = 181: must be within (0, 180]"),
        ("robot.odometry_sigma", fa([0.1, 0.1, nan]), "robot.odometry_sigma[2] = NaN: must be finite and >= 0"),
        ("robot.odometry_sigma[1]", f(-0.1), "robot.odometry_sigma[1] = -0.1: must be finite and >= 0"),
        ("robot.initial_sigma", fa([-1.0, 8.0, 2.0]), "robot.initial_sigma[0] = -1: must be finite and >= 0"),
        ("robot.initial_sigma[2]", f(inf), "robot.initial_sigma[2] = inf: must be finite and >= 0"),
        ("robot.initial_sigma_scale", f(-0.5), "robot.initial_sigma_scale = -0.5: must be finite and >= 0"),
        ("robot.initial_sigma_scale", f(150.0), "robot.initial_sigma_scale = 150: must be within [0, 100]"),
        ("sensor.range", f(-3.0), "sensor.range = -3: must be > 0"),
        ("sensor.range", f(inf), "sensor.range = inf: must be finite and > 0"),
        ("sensor.half_angle_deg", f(180.0), "sensor.half_angle_deg = 180: must be within (0, 180)"),
        ("sensor.half_angle_deg", f(0.0), "sensor.half_angle_deg = 0: must be within (0, 180)"),
        ("sensor.sigma_range", f(0.0), "sensor.sigma_range = 0: must be > 0"),
        ("sensor.sigma_bearing_deg", f(0.0), "sensor.sigma_bearing_deg = 0: must be > 0"),
        ("estimator.max_hypotheses", i(0), "estimator.max_hypotheses = 0: must be within [1, 10000]"),
        ("estimator.max_hypotheses", i(10_001), "estimator.max_hypotheses = 10001: must be within [1, 10000]"),
        ("estimator.bhattacharyya_threshold", f(0.0), "estimator.bhattacharyya_threshold = 0: must be within (0, 1]"),
        ("estimator.bhattacharyya_threshold", f(1.5), "estimator.bhattacharyya_threshold = 1.5: must be within (0, 1]"),
        ("estimator.match_weight", f(-1.0), "estimator.match_weight = -1: must be finite and >= 0"),
        ("estimator.match_weight", f(inf), "estimator.match_weight = inf: must be finite and >= 0"),
        ("estimator.gate_probability", f(1.0), "estimator.gate_probability = 1: must be within (0, 1)"),
        ("estimator.gate_probability", f(0.0), "estimator.gate_probability = 0: must be within (0, 1)"),
        ("estimator.min_score", f(-inf), "estimator.min_score = -inf: must be finite"),
        ("negative_info.prior_visibility", f(2.0), "negative_info.prior_visibility = 2: must be within [0, 1]"),
        ("negative_info.iir_gain", f(-0.1), "negative_info.iir_gain = -0.1: must be within [0, 1]"),
        ("negative_info.ellipse_probability", f(0.0), "negative_info.ellipse_probability = 0: must be within (0, 1)"),
        ("negative_info.mc_points", i(0), "negative_info.mc_points = 0: must be within [1, 1000000]"),
        ("negative_info.mc_points", i(1_000_001), "negative_info.mc_points = 1000001: must be within [1, 1000000]"),
        ("negative_info.exact_tolerance", f(0.0), "negative_info.exact_tolerance = 0: must be within [1e-13, 0.1]"),
        (
            "negative_info.exact_tolerance",
            f(1e-14),
            "negative_info.exact_tolerance = 1e-14: must be within [1e-13, 0.1]",
        ),
        ("negative_info.exact_tolerance", f(0.5), "negative_info.exact_tolerance = 0.5: must be within [1e-13, 0.1]"),
        ("negative_info.grid_cell", f(0.0), "negative_info.grid_cell = 0: must be > 0"),
        ("negative_info.grid_cell", f(2e6), "negative_info.grid_cell = 2000000: must be <= 1000000"),
        ("negative_info.grid_confirm_detections", i(0), "negative_info.grid_confirm_detections = 0: must be >= 1"),
        ("negative_info.grid_prior_scans", f(-1.0), "negative_info.grid_prior_scans = -1: must be finite and >= 0"),
        ("negative_info.min_miss_probability", f(0.0), "negative_info.min_miss_probability = 0: must be within (0, 1)"),
        ("mission.waypoint_spacing", f(0.0), "mission.waypoint_spacing = 0: must be > 0"),
        (
            "mission.waypoint_spacing",
            f(1e-4),
            "mission.waypoint_spacing = 0.0001: the 130 m survey would have 1300000 waypoints (must be <= 1000000)",
        ),
        ("mission.survey_overshoot", f(-1.0), "mission.survey_overshoot = -1: must be finite and >= 0"),
        ("mission.seek_max_step", f(0.0), "mission.seek_max_step = 0: must be > 0"),
        ("mission.seek_max_steps", i(100_001), "mission.seek_max_steps = 100001: must be <= 100000"),
        ("mission.arrive_radius", f(0.0), "mission.arrive_radius = 0: must be > 0"),
        ("mission.success_radius", f(-1.0), "mission.success_radius = -1: must be > 0"),
        // Negative zero is not > 0; magnitudes beyond a thousand kilometres are refused.
        ("sensor.range", f(-0.0), "sensor.range = -0: must be > 0"),
        ("sensor.range", f(1e308), "sensor.range = 1e308: must be <= 1000000"),
        ("world.spacing", f(2e6), "world.spacing = 2000000: must be <= 1000000"),
        ("world.feature_sigma_n", f(1e200), "world.feature_sigma_n = 1e200: must be <= 1000000"),
        ("robot.max_step", f(1e7), "robot.max_step = 10000000: must be <= 1000000"),
        ("robot.odometry_sigma[0]", f(1e200), "robot.odometry_sigma[0] = 1e200: must be <= 1000000"),
        ("robot.initial_sigma[2]", f(1e200), "robot.initial_sigma[2] = 1e200: must be <= 1000000"),
        ("sensor.sigma_range", f(1e200), "sensor.sigma_range = 1e200: must be <= 1000000"),
        ("sensor.sigma_bearing_deg", f(1e200), "sensor.sigma_bearing_deg = 1e200: must be <= 1000000"),
        ("estimator.match_weight", f(1e300), "estimator.match_weight = 1e300: must be <= 1000000"),
        ("negative_info.grid_prior_scans", f(1e300), "negative_info.grid_prior_scans = 1e300: must be <= 1000000"),
        ("mission.waypoint_spacing", f(1e300), "mission.waypoint_spacing = 1e300: must be <= 1000000"),
        ("mission.seek_max_step", f(1e300), "mission.seek_max_step = 1e300: must be <= 1000000"),
        ("mission.arrive_radius", f(1e300), "mission.arrive_radius = 1e300: must be <= 1000000"),
        ("mission.success_radius", f(1e300), "mission.success_radius = 1e300: must be <= 1000000"),
        ("world.target", i(16), "world.target = 16: must be < 16 (rows × cols)"),
        ("world.target", i(17), "world.target = 17: must be < 16 (rows × cols)"),
        (
            "mission.survey_overshoot",
            f(1e306),
            "mission.survey_overshoot = 1e306: the survey path must have a finite, positive length (is inf m)",
        ),
    ];
    for (path, value, expected) in cases {
        let err = base().with_override(path, value.clone()).expect_err(path);
        assert!(matches!(err, ConfigError::Invalid { .. }), "{path}: {err:?}");
        assert_eq!(err.to_string(), expected, "{path} = {value}");
    }
}

#[test]
fn rules_without_a_toml_spelling_are_checked_too() {
    let mut c = base();
    c.negative_info.mc_seed = u64::MAX;
    assert_eq!(
        c.validate().unwrap_err().to_string(),
        "negative_info.mc_seed = 18446744073709551615: must be <= 9223372036854775807"
    );
    let mut c = base();
    c.world.rows = usize::MAX;
    c.world.cols = 2;
    assert_eq!(
        c.validate().unwrap_err().to_string(),
        "world.cols = 2: rows * cols must be <= 10000 (is more than usize::MAX)"
    );
    let mut c = base();
    c.world.spacing = 1e300;
    let e = c.validate().unwrap_err();
    assert_eq!(e.to_string(), "world.spacing = 1e300: must be <= 1000000");
    // A target outside a smaller field.
    let mut c = base();
    c.world.rows = 1;
    c.world.cols = 1;
    c.world.target = Some(1);
    assert_eq!(c.validate().unwrap_err().to_string(), "world.target = 1: must be < 1 (rows × cols)");
    c.world.target = Some(0);
    c.validate().unwrap();
}

#[test]
fn cross_field_rules() {
    // The scan-count grid is limited only when the grid method is used; the
    // count is the grid's own, (⌊w/c⌋ + 1)·(⌊h/c⌋ + 1): 0.05 m over 100 m is 2001², not 2000².
    let fine = base().with_override("negative_info.grid_cell", f(0.05)).unwrap();
    let mut t = toml::Table::new();
    t.insert("method".into(), Value::String("grid".into()));
    let e = fine.with_override("negative_info", Value::Table(t)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "negative_info.grid_cell = 0.05: the scan-count grid over the 100.0 m x 100.0 m mission region \
         would have 4004001 cells (must be <= 4000000)"
    );
    let coarse = base().with_override("negative_info.grid_cell", f(0.0501)).unwrap();
    coarse.with_override("negative_info.method", Value::String("grid".into())).unwrap();
    // The covariance memory of H hypotheses over the a-priori map.
    let big = base().with_override("world.cols", i(2500)).unwrap_err();
    assert_eq!(
        big.to_string(),
        "estimator.max_hypotheses = 30: 30 hypotheses of 10000 a-priori features would need about 178.9 GiB \
         of covariance (2·H·(3 + 2·rows·cols)²·8 bytes must be <= 4 GiB)"
    );
    let mut c = base();
    c.world.cols = 2000;
    c.estimator.max_hypotheses = 1;
    c.validate().unwrap();
    c.estimator.max_hypotheses = 2;
    assert_eq!(c.validate().unwrap_err().key_path(), Some("estimator.max_hypotheses"));
    // A waypoint spacing longer than the whole survey is fine: the survey is P3 alone.
    let long = base().with_override("mission.waypoint_spacing", f(1000.0)).unwrap();
    assert_eq!(survey_waypoints(&long), vec![survey_corners(&long)[3]]);
    // The smallest field, no overshoot: the survey still has a length (one spacing).
    let mut t = toml::Table::new();
    t.insert("rows".into(), i(1));
    t.insert("cols".into(), i(1));
    let tiny = base().with_override("world", Value::Table(t)).unwrap();
    let tiny = tiny.with_override("mission.survey_overshoot", f(0.0)).unwrap();
    assert_eq!(survey_length(&tiny), 10.0);
}

#[test]
fn boundary_values_are_accepted() {
    let ok: Vec<(&str, Value)> = vec![
        ("world.offset", f(1.0)),
        ("world.visibility", f(0.0)),
        ("world.feature_sigma_e", f(0.0)),
        ("robot.max_turn_deg", f(180.0)),
        ("robot.initial_sigma_scale", f(0.0)),
        ("robot.odometry_sigma", fa([0.0, 0.0, 0.0])),
        ("estimator.bhattacharyya_threshold", f(1.0)),
        ("estimator.match_weight", f(0.0)),
        ("estimator.max_hypotheses", i(1)),
        ("negative_info.exact_tolerance", f(0.1)),
        ("negative_info.mc_points", i(1_000_000)),
        ("mission.seek_max_steps", i(0)),
        ("mission.survey_overshoot", f(0.0)),
        ("world.rows", i(1)),
        ("world.cols", i(100)),
        ("world.target", i(0)),
        ("world.target", i(15)),
        ("sensor.range", f(1e6)),
        ("sensor.half_angle_deg", f(179.999_999_999_999_97)),
        ("sensor.half_angle_deg", f(179.9)),
        ("sensor.half_angle_deg", f(1e-300)),
        ("negative_info.exact_tolerance", f(1e-13)),
        ("estimator.match_weight", f(1e6)),
        ("negative_info.grid_cell", f(0.01)),
    ];
    for (path, value) in ok {
        base().with_override(path, value.clone()).unwrap_or_else(|e| panic!("{path} = {value}: {e}"));
    }
}

// ---------------------------------------------------------------- reading files

#[test]
fn partial_files_merge_over_the_baseline() {
    let c = Config::from_toml_str("[world]\nvisibility = 0.5\n", "p.toml").unwrap();
    let mut expected = base();
    expected.world.visibility = 0.5;
    assert_eq!(c, expected);

    let text = "[world]\nspacing = 12 # an integer for a float key\n[negative_info]\nmethod = \"grid\"\n\
                [mission]\nplan = \"direct_greedy\"\n";
    let c = Config::from_toml_str(text, "p.toml").unwrap();
    assert_eq!(c.world.spacing, 12.0);
    assert_eq!(c.world.rows, 4);
    assert_eq!(c.negative_info.method, NiMethod::Grid);
    assert_eq!(c.negative_info.mc_points, 128);
    assert_eq!(c.mission.plan, Plan::DirectGreedy);
    // Dotted keys and an empty file.
    let c = Config::from_toml_str("robot.odometry_sigma = [0.2, 0.2, 2.0]", "p.toml").unwrap();
    assert_eq!(c.robot.odometry_sigma, [0.2, 0.2, 2.0]);
    let ints = Config::from_toml_str("[robot]\ninitial_sigma = [5, 10, 3]", "p.toml").unwrap();
    assert_eq!(ints.robot.initial_sigma, [5.0, 10.0, 3.0]);
    assert_eq!(Config::from_toml_str("", "empty.toml").unwrap(), base());
    // Layering: merge over something else than the baseline.
    let layered = c.merge_toml_str("[world]\nrows = 5", "layer.toml").unwrap();
    assert_eq!((layered.world.rows, layered.robot.odometry_sigma), (5, [0.2, 0.2, 2.0]));
}

#[test]
fn unknown_keys_are_named_with_their_full_path_and_place() {
    let e = Config::from_toml_str("[world]\nvisibilty = 0.5\n", "c.toml").unwrap_err();
    assert!(matches!(&e, ConfigError::UnknownKey { path, .. } if path == "world.visibilty"), "{e:?}");
    let msg = e.to_string();
    assert!(msg.starts_with("c.toml: unknown key 'world.visibilty' at line 2, column 1"), "{msg}");
    assert!(msg.contains("visibility"), "lists the known keys: {msg}");

    let e = Config::from_toml_str("[wrold]\nrows = 3\n", "c.toml").unwrap_err();
    assert!(e.to_string().starts_with("c.toml: unknown key 'wrold' at line 1, column 2"), "{e}");
    assert!(e.to_string().contains("world, robot, sensor, estimator, negative_info, mission"), "{e}");

    let e = Config::from_toml_str("top = 1\n", "c.toml").unwrap_err();
    assert!(e.to_string().contains("unknown key 'top'"), "{e}");
}

#[test]
fn wrong_types_show_line_and_column() {
    let e = Config::from_toml_str("# c\n[world]\nrows = \"four\"\n", "c.toml").unwrap_err();
    let msg = e.to_string();
    assert!(matches!(&e, ConfigError::WrongType { path, .. } if path == "world.rows"), "{e:?}");
    assert!(msg.starts_with("c.toml: TOML parse error at line 3, column 8: world.rows: "), "{msg}");
    assert!(msg.contains("string"), "{msg}");

    let e = Config::from_toml_str("[world]\nrows = -2\n", "c.toml").unwrap_err();
    assert!(e.to_string().contains("line 2, column 8: world.rows"), "{e}");
    let e = Config::from_toml_str("[world]\nrows = 4.5\n", "c.toml").unwrap_err();
    assert!(e.to_string().contains("world.rows"), "{e}");
    let e = Config::from_toml_str("[negative_info]\nmethod = \"magic\"\n", "c.toml").unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("line 2, column 10: negative_info.method") && msg.contains("monte_carlo"), "{msg}");
    let e = Config::from_toml_str("[robot]\nodometry_sigma = [1.0, 2.0]\n", "c.toml").unwrap_err();
    assert!(e.to_string().contains("robot.odometry_sigma"), "{e}");
    let e = Config::from_toml_str("world = 3\n", "c.toml").unwrap_err();
    assert!(e.to_string().contains("line 1, column 9: world: invalid type: integer, expected a table"), "{e}");
    let e = Config::from_toml_str("[world.rows]\n", "c.toml").unwrap_err();
    assert_eq!(e.key_path(), Some("world.rows"), "{e}");
}

#[test]
fn syntax_errors_show_origin_line_and_column() {
    let e = Config::from_toml_str("[world]\nrows = 4\nspacing = = 3\n", "config.toml").unwrap_err();
    assert!(matches!(e, ConfigError::Syntax { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.starts_with("config.toml: TOML parse error at line 3, column"), "{msg}");
    let e = Config::from_toml_str("[world]\nrows = 4\nrows = 5\n", "config.toml").unwrap_err();
    assert!(e.to_string().contains("line 3"), "duplicate key: {e}");
}

#[test]
fn invalid_values_in_files_name_the_file_and_field() {
    let e = Config::from_toml_str("[sensor]\nrange = -3\n", "config.toml").unwrap_err();
    assert_eq!(e.to_string(), "config.toml: sensor.range = -3: must be > 0");
    let e = Config::from_toml_str("[world]\nvisibility = nan\n", "config.toml").unwrap_err();
    assert_eq!(e.to_string(), "config.toml: world.visibility = NaN: must be within [0, 1]");
}

#[test]
fn files_are_read_and_missing_files_named() {
    let dir = std::env::temp_dir().join(format!("naps-scenario-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("c.toml");
    std::fs::write(&path, "[estimator]\nmatch_weight = 6\n").unwrap();
    assert_eq!(Config::from_file(&path).unwrap().estimator.match_weight, 6.0);
    std::fs::write(&path, "[estimator]\nmatch_weight = -6\n").unwrap();
    let e = Config::from_file(&path).unwrap_err();
    assert_eq!(e.to_string(), format!("{}: estimator.match_weight = -6: must be finite and >= 0", path.display()));
    std::fs::remove_dir_all(&dir).unwrap();

    let e = Config::from_file(std::path::Path::new("x.toml")).unwrap_err();
    assert_eq!(e.to_string(), "cannot read config file 'x.toml': No such file or directory");
}

// ---------------------------------------------------------------- paths and overrides

#[test]
fn get_path_reads_leaves_tables_and_elements() {
    let c = base();
    assert_eq!(c.get_path("world.visibility").unwrap(), f(0.9));
    assert_eq!(c.get_path("estimator.max_hypotheses").unwrap(), i(30));
    assert_eq!(c.get_path("negative_info.method").unwrap(), Value::String("monte_carlo".into()));
    assert_eq!(c.get_path("robot.initial_sigma[1]").unwrap(), f(8.0));
    assert!(matches!(c.get_path("world").unwrap(), Value::Table(t) if t.len() == 9));
    for bad in ["world.visibilty", "nowhere", "world.rows.x", "robot.initial_sigma[3]", "", "world.", "world.rows[0]"] {
        let e = c.get_path(bad).unwrap_err();
        assert!(e.to_string().contains(&format!("unknown key '{bad}'")), "{bad}: {e}");
    }
}

#[test]
fn overrides_set_one_key_and_reject_unknown_paths_and_wrong_types() {
    let c = base().with_override("world.visibility", f(0.3)).unwrap();
    assert_eq!(c.world.visibility, 0.3);
    assert_eq!(c.get_path("world.visibility").unwrap(), f(0.3));
    let mut expected = base();
    expected.world.visibility = 0.3;
    assert_eq!(c, expected);
    // An integer for a float key, an enum by name, an array element, a table.
    assert_eq!(base().with_override("estimator.match_weight", i(24)).unwrap().estimator.match_weight, 24.0);
    assert_eq!(
        base().with_override("mission.plan", Value::String("greedy_if_see_target".into())).unwrap().mission.plan,
        Plan::GreedyIfSeeTarget
    );
    assert_eq!(base().with_override("robot.initial_sigma[0]", f(5.0)).unwrap().robot.initial_sigma, [5.0, 8.0, 2.0]);
    let mut t = toml::Table::new();
    t.insert("feature_sigma_e".into(), f(2.0));
    t.insert("feature_sigma_n".into(), f(2.0));
    let both = base().with_override("world", Value::Table(t)).unwrap();
    assert_eq!((both.world.feature_sigma_e, both.world.feature_sigma_n, both.world.rows), (2.0, 2.0, 4));

    let e = base().with_override("world.visibilty", f(0.3)).unwrap_err();
    assert!(matches!(&e, ConfigError::UnknownKey { path, .. } if path == "world.visibilty"));
    assert!(e.to_string().starts_with("unknown key 'world.visibilty'"), "{e}");
    let e = base().with_override("world.rows", Value::String("4".into())).unwrap_err();
    assert!(matches!(&e, ConfigError::WrongType { path, .. } if path == "world.rows"), "{e:?}");
    let e = base().with_override("world.visibility", Value::Boolean(true)).unwrap_err();
    assert!(e.to_string().starts_with("world.visibility: invalid type"), "{e}");
    let e = base().with_override("world.visibility", f(7.0)).unwrap_err();
    assert_eq!(e.to_string(), "world.visibility = 7: must be within [0, 1]");
}

#[test]
fn fingerprint_is_stable_and_sensitive() {
    let fp = base().fingerprint();
    assert_eq!(fp.len(), 16);
    assert!(fp.chars().all(|c| c.is_ascii_hexdigit()));
    assert_eq!(fp, base().fingerprint());
    assert_eq!(fp, GOLDEN_FINGERPRINT, "the baseline's fingerprint changed");
    let changed = base().with_override("world.visibility", f(0.8)).unwrap();
    assert_ne!(changed.fingerprint(), fp);
    let back = changed.with_override("world.visibility", f(0.9)).unwrap();
    assert_eq!(back.fingerprint(), fp);
    let tiny = base().with_override("sensor.sigma_range", f(0.03 + 1e-17)).unwrap();
    assert_eq!(tiny == base(), tiny.fingerprint() == fp);
}

const GOLDEN_FINGERPRINT: &str = "57f100c9d0ab0b4d";

/// The optional keys of the thesis' open readings: absent at their default
/// (the fingerprint stays the golden one), written, read back and
/// fingerprinted when set, and validated.
#[test]
fn the_reading_keys_are_absent_at_their_default_and_checked_when_set() {
    let s = |x: &str| Value::String(x.to_string());
    let set = [
        ("estimator.new_feature", s("if_incompatible"), s("always")),
        ("negative_info.factors", s("per_sweep"), s("per_measurement")),
        ("negative_info.created_features", s("excluded"), s("included")),
        ("mission.greedy_trigger", s("belief"), s("matched")),
        ("mission.greedy_belief", f(0.5), f(0.9)),
    ];
    for (path, value, default) in set {
        assert_eq!(base().get_path(path).unwrap(), default, "{path}");
        let c = base().with_override(path, value.clone()).unwrap();
        assert_ne!(c.fingerprint(), GOLDEN_FINGERPRINT, "{path}");
        assert_eq!(c.get_path(path).unwrap(), value, "{path}");
        assert_eq!(Config::from_toml_str(&c.to_toml_string(), "canonical").unwrap(), c, "{path}");
        let back = c.with_override(path, default).unwrap();
        assert_eq!((back.fingerprint(), back == base()), (GOLDEN_FINGERPRINT.to_string(), true), "{path}");
    }
    let e = base().with_override("mission.greedy_belief", f(0.0)).unwrap_err();
    assert_eq!(e.to_string(), "mission.greedy_belief = 0: must be within (0, 1]");
    let e = base().with_override("negative_info.factors", s("per_scan")).unwrap_err();
    assert!(e.to_string().contains("negative_info.factors"), "{e}");
    let grid = base().with_override("negative_info.method", s("grid")).unwrap();
    let e = grid.with_override("negative_info.factors", s("per_sweep")).unwrap_err();
    assert!(e.to_string().starts_with("negative_info.factors = \"per_sweep\": "), "{e}");
    // 0 lifts the assignment cap.
    let c = base().with_override("estimator.max_assignments", Value::Integer(0)).unwrap();
    assert_eq!(c.estimator.max_assignments, 0);
    assert!(base().with_override("estimator.max_assignments", Value::Integer(1_000_001)).is_err());
}

mod ingress;
mod world;
