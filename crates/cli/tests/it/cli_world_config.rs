//! `naps world` and `naps config`, through the real binary.

use naps_scenario::Config;
use std::path::PathBuf;
use std::process::{Command, Output};

fn naps(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_naps")).args(args).output().expect("the naps binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("naps-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

#[test]
fn config_print_parses_back_to_the_baseline() {
    let o = naps(&["config", "--print"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("[choice]"), "choices are visible");
    assert!(text.contains("half_angle_deg = 22.5"), "the baseline half-angle is printed");
    assert_eq!(Config::from_toml_str(&text, "stdout").expect("parses"), Config::baseline());
    assert_eq!(text, Config::baseline().to_toml_string());
}

#[test]
fn config_print_merges_a_file() {
    let dir = scratch("print");
    let file = dir.join("c.toml");
    std::fs::write(&file, "[world]\nvisibility = 0.5\n").unwrap();
    let o = naps(&["config", "--print", "--config", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let c = Config::from_toml_str(&stdout(&o), "stdout").unwrap();
    assert_eq!(c.world.visibility, 0.5);
    assert_eq!(c.world.rows, 4);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn config_check_accepts_good_and_rejects_bad_files_with_exit_2() {
    let dir = scratch("check");
    let good = dir.join("good.toml");
    std::fs::write(&good, "[estimator]\nmatch_weight = 8\n").unwrap();
    let o = naps(&["config", "--check", good.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).trim(), "ok");

    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[sensor]\nrange = -3\n").unwrap();
    let o = naps(&["config", "--check", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("sensor.range = -3: must be > 0"), "{}", stderr(&o));
    assert!(stderr(&o).contains("bad.toml"), "names the file: {}", stderr(&o));

    let typo = dir.join("typo.toml");
    std::fs::write(&typo, "[world]\nvisibilty = 0.5\n").unwrap();
    let o = naps(&["config", "--check", typo.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("unknown key 'world.visibilty'"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_config_files_exit_2_naming_the_file() {
    let o = naps(&["config", "--check", "no-such-config.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("cannot read config file 'no-such-config.toml'"), "{}", stderr(&o));
    let o = naps(&["world", "--config", "no-such-config.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no-such-config.toml"), "{}", stderr(&o));
}

#[test]
fn config_needs_an_action() {
    let o = naps(&["config"]);
    assert_eq!(o.status.code(), Some(2), "clap usage errors exit 2");
}

#[test]
fn world_prints_a_summary() {
    let o = naps(&["world"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for needle in [
        "master 1, mission 0",
        "4 x 4 features",
        "spacing 10 m",
        "visibility:    0.9",
        "target:",
        "survey:",
        "44 waypoints",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
    // The summary is a function of the seeds.
    assert_eq!(text, stdout(&naps(&["world", "--seed", "1", "--mission", "0"])));
    assert_ne!(text, stdout(&naps(&["world", "--seed", "1", "--mission", "1"])));
}

#[test]
fn world_svg_writes_the_picture() {
    let dir = scratch("svg");
    let out = dir.join("world.svg");
    let o = naps(&["world", "--seed", "1", "--svg", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(&out).expect("svg written");
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains("GROUND TRUTH with planned path, features: 16 (seed 1, mission 0)"));
    assert!(!dir.join("world.svg.tmp").exists(), "the temporary file is renamed away");
    // Into a directory that does not exist: a runtime failure (exit 1) naming the path.
    let o = naps(&["world", "--svg", dir.join("nope/world.svg").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("nope"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn world_rejects_bad_configs_with_exit_2() {
    let dir = scratch("worldbad");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[world]\nrows = 0\n").unwrap();
    let o = naps(&["world", "--config", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("world.rows = 0: must be >= 1"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn world_names_the_compass_ingress_and_approach_only_when_drawn() {
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/scenarios/table4-2.toml");
    let o = naps(&["world", "--config", scenario, "--seed", "1", "--mission", "0"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    // Mission 0 of seed 1: the plan turned by 6 × 45° (heading east), approach from the north-east.
    assert!(text.contains("ingress:       heading E (the plan turned by 270 deg about (15, 15);"), "{text}");
    assert!(text.contains("approach:      from the NE: first to the point 10 m NE of the target"), "{text}");
    assert!(text.contains("nominal start: (-15.000, 15.000) heading 0.00 deg"), "{text}");
    let o = naps(&["world", "--seed", "1", "--mission", "0"]);
    let text = stdout(&o);
    assert!(!text.contains("ingress:") && !text.contains("approach:"), "{text}");
    assert!(text.contains("nominal start: (15.000, -15.000) heading 90.00 deg"), "{text}");
}
