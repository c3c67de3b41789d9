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
    assert!(matches!(c.get_path("world").unwrap(), Value::Table(t) if t.len() == 8));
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

const GOLDEN_FINGERPRINT: &str = "af5f549b1cd29580";

// ---------------------------------------------------------------- world

#[test]
fn survey_geometry() {
    let c = base();
    let [p0, p1, p2, p3] = survey_corners(&c);
    assert_eq!((p0[0], p0[1]), (15.0, -15.0));
    assert_eq!((p1[0], p1[1]), (15.0, 45.0));
    assert_eq!((p2[0], p2[1]), (5.0, 45.0));
    assert_eq!((p3[0], p3[1]), (5.0, -15.0));
    assert_eq!(survey_length(&c), 130.0);
    let start = nominal_start(&c);
    assert_eq!((start.x, start.y, start.theta), (15.0, -15.0, std::f64::consts::FRAC_PI_2));
    let (lo, hi) = field_bounds(&c);
    assert_eq!((lo[0], lo[1], hi[0], hi[1]), (-35.0, -35.0, 65.0, 65.0));
}

#[test]
fn waypoints_are_evenly_spaced_and_end_at_p3() {
    let c = base();
    let wps = survey_waypoints(&c);
    // 130 m at 3 m: points at 3, 6, …, 129 (43 of them), then P3 at 130.
    assert_eq!(wps.len(), 44);
    assert!((wps[0] - naps_geometry::Vec2::new(15.0, -12.0)).norm() < 1e-12);
    assert_eq!(*wps.last().unwrap(), survey_corners(&c)[3]);
    let start = nominal_start(&c).position();
    let mut prev = start;
    let mut arc = 0.0;
    for (k, w) in wps.iter().enumerate() {
        let step = (w - prev).norm();
        // Straight-line distance is at most the 3 m of arc (less across a corner).
        assert!(step <= 3.0 + 1e-9, "waypoint {k}: step {step}");
        if k < wps.len() - 1 {
            assert!(step > 3.0 / std::f64::consts::SQRT_2 - 1e-9, "waypoint {k}: step {step}");
        }
        arc += step;
        prev = *w;
    }
    assert!((wps.last().unwrap() - wps[wps.len() - 2]).norm() <= 1.0 + 1e-9);
    assert!(arc <= 130.0 + 1e-9);
    // A spacing that divides the length exactly does not duplicate P3.
    let exact = c.with_override("mission.waypoint_spacing", f(2.0)).unwrap();
    let w2 = survey_waypoints(&exact);
    assert_eq!(w2.len(), 65);
    assert!((w2[63] - w2[64]).norm() > 1.9);
    // Points lie on the polyline: x is 15 (northbound), 5 (southbound) or y = 45 (west leg).
    for w in &wps {
        assert!((w[0] - 15.0).abs() < 1e-9 || (w[0] - 5.0).abs() < 1e-9 || (w[1] - 45.0).abs() < 1e-9, "{w:?}");
    }
}

#[test]
fn world_value_stability_golden() {
    // Golden values: the determinism contract for sample_world (master 1, mission 0).
    let w = sample_world(&base(), &MissionSeed { master: 1, mission: 0 });
    for (k, (x, y)) in GOLDEN_FEATURES.iter().enumerate() {
        assert!((w.true_features[k][0] - x).abs() < 1e-12, "feature {k} x");
        assert!((w.true_features[k][1] - y).abs() < 1e-12, "feature {k} y");
    }
    assert_eq!(w.target, GOLDEN_TARGET);
    let (x, y, t) = GOLDEN_START;
    assert!((w.true_start.x - x).abs() < 1e-12);
    assert!((w.true_start.y - y).abs() < 1e-12);
    assert!((w.true_start.theta - t).abs() < 1e-12);
}

const GOLDEN_FEATURES: [(f64, f64); 3] = [
    (-0.5214490819728351, -0.9716647692447699),
    (10.264701720466666, 1.276242924201793),
    (19.540045988469572, -0.3336610359046516),
];
const GOLDEN_TARGET: usize = 5;
const GOLDEN_START: (f64, f64, f64) = (14.596678637570479, -13.835543893877766, 1.6560581272789108);

#[test]
fn baseline_world_has_the_expected_shape() {
    let c = base();
    let w = sample_world(&c, &MissionSeed::new(1, 0));
    assert_eq!(w.n_features(), 16);
    assert_eq!(w.true_features.len(), 16);
    assert!(w.target < 16);
    // Offset 0: the a-priori means are the grid nodes.
    for (k, g) in w.prior_map.iter().enumerate() {
        assert!((g.mean - grid_node(&c, k)).norm() < 1e-12);
        assert_eq!(g.cov, c.world.feature_cov());
    }
    assert_eq!(grid_node(&c, 5), naps_geometry::Vec2::new(10.0, 10.0));
    assert_eq!(grid_node(&c, 3), naps_geometry::Vec2::new(30.0, 0.0));
    assert_eq!(w.nominal_start, nominal_start(&c));
    assert_eq!(w.initial_cov, c.robot.initial_cov());
    assert_eq!(w.survey, survey_waypoints(&c));
    assert_eq!(w.target_prior().unwrap().mean, w.prior_map[w.target].mean);
    assert_eq!(w.target_true().unwrap(), w.true_features[w.target]);
}

#[test]
fn worlds_are_deterministic_and_differ_between_missions() {
    let c = base();
    let a = sample_world(&c, &MissionSeed::new(7, 3));
    assert_eq!(a, sample_world(&c, &MissionSeed::new(7, 3)));
    assert_ne!(a.true_features, sample_world(&c, &MissionSeed::new(7, 4)).true_features);
    assert_ne!(a.true_features, sample_world(&c, &MissionSeed::new(8, 3)).true_features);
}

#[test]
fn changing_one_purpose_leaves_the_others_alone() {
    let c = base();
    let seed = MissionSeed::new(3, 11);
    let a = sample_world(&c, &seed);
    // A displaced map (offset > 0) moves the means, but the feature noise, the
    // target and the start stay the same.
    let shifted = c.with_override("world.offset", f(0.3)).unwrap();
    let b = sample_world(&shifted, &seed);
    for k in 0..16 {
        let da = a.true_features[k] - a.prior_map[k].mean;
        let db = b.true_features[k] - b.prior_map[k].mean;
        assert!((da - db).norm() < 1e-12);
        assert!(((b.prior_map[k].mean - grid_node(&c, k)).norm() - 3.0).abs() < 1e-9);
    }
    assert_eq!(a.target, b.target);
    assert_eq!(a.true_start, b.true_start);
    // More features (more draws from Map and Features): the start does not move.
    let bigger = c.with_override("world.cols", i(6)).unwrap();
    let d = sample_world(&bigger, &seed);
    let start_shift = nominal_start(&bigger).position() - nominal_start(&c).position();
    assert!((d.true_start.position() - a.true_start.position() - start_shift).norm() < 1e-12);
    assert_eq!(d.true_start.theta, a.true_start.theta);
    // The first features' noise is the same too (same stream, same order).
    let da = a.true_features[0] - a.prior_map[0].mean;
    let dd = d.true_features[0] - d.prior_map[0].mean;
    assert!((da - dd).norm() < 1e-12);
}

#[test]
fn sampled_worlds_follow_their_distributions() {
    // Over 4000 missions: the start error over σ and the feature error over σ
    // have mean ≈ 0 (standard error 1/√n ≈ 0.016; allow 5) and variance ≈ 1
    // (standard error √(2/n) ≈ 0.022; allow 5); every target index occurs.
    let c = base();
    let n = 4000;
    let mut zs = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    let mut targets = [0usize; 16];
    for m in 0..n {
        let w = sample_world(&c, &MissionSeed::new(99, m));
        zs[0].push((w.true_start.x - w.nominal_start.x) / 4.0);
        zs[1].push((w.true_start.y - w.nominal_start.y) / 8.0);
        zs[2].push((w.true_start.theta - w.nominal_start.theta) / 2f64.to_radians());
        zs[3].push(w.true_features[5][0] - w.prior_map[5].mean[0]);
        targets[w.target] += 1;
    }
    for z in &zs {
        let mean = z.iter().sum::<f64>() / n as f64;
        let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!(mean.abs() < 5.0 / (n as f64).sqrt(), "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * (2.0 / n as f64).sqrt(), "variance {var}");
    }
    assert!(targets.iter().all(|&t| t > 150), "{targets:?}");
}

#[test]
fn zero_initial_sigma_starts_at_the_nominal_pose() {
    let c = base().with_override("robot.initial_sigma_scale", f(0.0)).unwrap();
    let w = sample_world(&c, &MissionSeed::new(5, 5));
    assert_eq!(w.true_start, w.nominal_start);
    let c = base().with_override("world", {
        let mut t = toml::Table::new();
        t.insert("feature_sigma_e".into(), f(0.0));
        t.insert("feature_sigma_n".into(), f(0.0));
        Value::Table(t)
    });
    let w = sample_world(&c.unwrap(), &MissionSeed::new(5, 5));
    for k in 0..16 {
        assert_eq!(w.true_features[k], w.prior_map[k].mean);
    }
}

#[test]
fn docs_list_every_choice_with_its_value() {
    let model = include_str!("../../../docs/MODEL.md");
    for k in base().keys().iter().filter(|k| k.comment.contains("[choice]")) {
        let key = format!("`{}`", k.path());
        let row = model.lines().find(|l| l.starts_with('|') && l.contains(&key));
        let row = row.unwrap_or_else(|| panic!("docs/MODEL.md has no table row for {key}"));
        let value = match &k.value {
            Value::Array(_) => String::new(),
            Value::String(s) => format!("\"{s}\""),
            other => crate::toml_tree::format_value(other),
        };
        assert!(row.contains(&value), "docs/MODEL.md's row for {key} does not show {value}: {row}");
    }
}

// ---------------------------------------------------------------- world.target (optional key)

#[test]
fn a_fixed_target_parses_prints_and_round_trips() {
    assert_eq!(base().world.target, None);
    let c = Config::from_toml_str("[world]\ntarget = 7\n", "t.toml").unwrap();
    assert_eq!(c.world.target, Some(7));
    assert_eq!(c.get_path("world.target").unwrap(), i(7));
    let text = c.to_toml_string();
    assert!(text.contains("\ntarget = 7\n"), "{text}");
    assert!(!text.contains("# target ="), "{text}");
    assert_eq!(Config::from_toml_str(&text, "printed").unwrap(), c);
    assert_ne!(c.fingerprint(), base().fingerprint());
    // Absent: a commented line says what it would be and what its absence means.
    let text = base().to_toml_string();
    let line = text.lines().position(|l| l == "# target = 5").expect("a commented target line");
    assert!(text.lines().nth(line - 1).unwrap().contains("drawn uniformly per mission"), "{text}");
    assert_eq!(Config::from_toml_str(&text.replace("# target = 5", "target = 5"), "c").unwrap().world.target, Some(5));
    let e = base().get_path("world.target").unwrap_err();
    assert!(matches!(&e, ConfigError::Unset { path } if path == "world.target"), "{e:?}");
    assert_eq!(e.key_path(), Some("world.target"));
    // Overrides set it whether or not it is present; values are checked.
    let c = base().with_override("world.target", i(3)).unwrap();
    assert_eq!(c.world.target, Some(3));
    assert_eq!(c.with_override("world.target", i(9)).unwrap().world.target, Some(9));
    let e = base().with_override("world.target", i(16)).unwrap_err();
    assert_eq!(e.to_string(), "world.target = 16: must be < 16 (rows × cols)");
    let e = Config::from_toml_str("[world]\ntarget = 17\n", "t.toml").unwrap_err();
    assert_eq!(e.to_string(), "t.toml: world.target = 17: must be < 16 (rows × cols)");
    let e = Config::from_toml_str("[world]\ntarget = -1\n", "t.toml").unwrap_err();
    assert!(e.to_string().contains("line 2, column 10: world.target: invalid value: integer `-1`"), "{e}");
    let e = Config::from_toml_str("[world]\ntarget = \"5\"\n", "t.toml").unwrap_err();
    assert_eq!(e.key_path(), Some("world.target"), "{e}");
    assert!(base().with_override("world.target[0]", i(1)).is_err());
    // A misspelt key lists the optional key among the known ones.
    let e = Config::from_toml_str("[world]\ntarget_index = 3\n", "t.toml").unwrap_err();
    assert!(e.to_string().contains("clutter_rate, target)"), "{e}");
    // Layering keeps it.
    let layered = c.merge_toml_str("[world]\nvisibility = 0.5\n", "layer").unwrap();
    assert_eq!(layered.world.target, Some(3));
}

#[test]
fn a_fixed_target_changes_no_other_draw() {
    let seed = MissionSeed { master: 1, mission: 0 };
    let free = sample_world(&base(), &seed);
    assert_eq!(free.target, GOLDEN_TARGET);
    for t in [0, GOLDEN_TARGET, 15] {
        let fixed = sample_world(&base().with_override("world.target", i(t as i64)).unwrap(), &seed);
        assert_eq!(fixed.target, t);
        assert_eq!(World { target: free.target, ..fixed }, free);
    }
}

// ---------------------------------------------------------------- hostile text

#[test]
fn oversized_and_deeply_nested_text_is_refused_cleanly() {
    let big = format!("# {}\n", "x".repeat(MAX_CONFIG_BYTES));
    let e = Config::from_toml_str(&big, "big.toml").unwrap_err();
    assert!(matches!(e, ConfigError::TooLarge { .. }), "{e:?}");
    assert_eq!(
        e.to_string(),
        format!("big.toml: the configuration is {} bytes; at most 1048576 are accepted", MAX_CONFIG_BYTES + 3)
    );
    // Nesting a hundred thousand deep, in every form TOML has, on a small stack.
    let depth = 100_000;
    let inputs = [
        format!("a = {}{}", "[".repeat(depth), "]".repeat(depth)),
        format!("a = {}1{}", "{b = ".repeat(depth), "}".repeat(depth)),
        format!("[{}]\n", vec!["a"; 10_000].join(".")),
        format!("{} = 1\n", vec!["a"; depth].join(".")),
        format!("[world]\nrows = {}4{}", "[".repeat(depth), "]".repeat(depth)),
    ];
    let outcome = std::thread::Builder::new()
        .stack_size(256 * 1024)
        .spawn(move || inputs.iter().map(|t| Config::from_toml_str(t, "deep.toml").map(|_| ())).collect::<Vec<_>>())
        .unwrap()
        .join()
        .expect("no stack overflow, no panic");
    for (n, r) in outcome.iter().enumerate() {
        let e = r.as_ref().expect_err("refused");
        let msg = e.to_string();
        assert!(matches!(e, ConfigError::Syntax { .. }), "input {n}: {e:?}");
        assert!(msg.starts_with("deep.toml: TOML parse error at line "), "input {n}: {msg}");
        assert!(msg.len() < 500, "input {n}: a short message, not the whole line: {msg}");
    }
    assert!(outcome[0].as_ref().unwrap_err().to_string().contains("nested more than 32 deep"));
}

#[test]
fn files_that_are_not_text_are_refused_with_their_place() {
    let dir = std::env::temp_dir().join(format!("naps-scenario-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bin.toml");
    std::fs::write(&path, b"[world]\nrows = 4\n\xc3\x28").unwrap();
    let e = Config::from_file(&path).unwrap_err();
    assert!(matches!(e, ConfigError::Syntax { .. }), "{e:?}");
    assert!(e.to_string().ends_with("not UTF-8 text: byte 0xC3 at line 3, column 1 (byte offset 17) is not valid UTF-8; a TOML file must be UTF-8"), "{e}");
    // Control characters are not echoed back.
    std::fs::write(&path, b"\x1b[2J\x00\x07 = 1").unwrap();
    let e = Config::from_file(&path).unwrap_err();
    assert!(!e.to_string().chars().any(|c| c.is_control() && c != '\n'), "{e:?}");
    // A file larger than the limit is not read to its end.
    std::fs::write(&path, vec![b'#'; MAX_CONFIG_BYTES + 10]).unwrap();
    let e = Config::from_file(&path).unwrap_err();
    assert!(matches!(e, ConfigError::TooLarge { bytes, .. } if bytes == (MAX_CONFIG_BYTES + 10) as u64), "{e:?}");
    // Neither is an endless one.
    if std::path::Path::new("/dev/zero").exists() {
        let e = Config::from_file(std::path::Path::new("/dev/zero")).unwrap_err();
        assert!(matches!(e, ConfigError::TooLarge { .. }), "{e:?}");
    }
    let e = Config::from_file(&dir).unwrap_err();
    assert!(matches!(e, ConfigError::Read { .. }), "a directory: {e:?}");
    std::fs::remove_dir_all(&dir).unwrap();
    // An empty text is the baseline.
    assert_eq!(Config::from_toml_str("", "empty").unwrap(), base());
    assert_eq!(Config::from_toml_str("\n# nothing\n\n", "empty").unwrap(), base());
}
