//! The world: survey geometry, waypoints, golden world values, determinism.

use super::*;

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
    let model = include_str!("../../../../docs/MODEL.md");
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

/// `world.truth_sigma_scale` scales the true features' deviation from the
/// a-priori means and nothing else: at 0 every feature is at its mean, at
/// `s` its deviation is `s` times the one at 1 (the same normals), and the
/// a-priori map, the target and the start do not move.
#[test]
fn the_truth_scale_scales_only_the_deviation_of_the_truth() {
    let stated = stated_sigma_5m(base());
    for mission in 0..20 {
        let seed = MissionSeed::new(4, mission);
        let one = sample_world(&stated, &seed);
        for s in [0.0, 0.2, 0.5, 3.0] {
            let scaled = sample_world(&stated.clone().with_override("world.truth_sigma_scale", f(s)).unwrap(), &seed);
            assert_eq!(scaled.prior_map, one.prior_map, "the stated map is the estimators' and does not move");
            assert_eq!((scaled.target, scaled.true_start), (one.target, one.true_start));
            for ((t, t1), g) in scaled.true_features.iter().zip(&one.true_features).zip(&one.prior_map) {
                let m = g.mean;
                let expected = (t1 - m) * s;
                assert!(
                    ((t - m) - expected).norm() <= 1e-12 * (1.0 + expected.norm()),
                    "s = {s}: {t} against {}",
                    m + expected
                );
            }
        }
    }
}
