//! Sweeps: the figure files, their validation, pairing, shards, merging,
//! checkpoints and thread-count independence.
#![allow(clippy::unwrap_used, clippy::panic)]

use naps_experiment::Estimator;
use naps_experiment::run::{RunPlan, fly_missions, summarize_series};
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use naps_scenario::{Config, Plan};
use naps_sweep::{
    MISSION_COLUMNS, SUMMARY_COLUMNS, Shard, ShardInput, Sweep, SweepError, XValue, merge, missions_csv,
    parse_missions_csv,
};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn figure(stem: &str) -> Sweep {
    Sweep::from_file(&root().join("fixtures/figures").join(format!("{stem}.toml"))).unwrap()
}

/// A cheap sweep: a 2 × 3 field, few hypotheses, two visibilities, two series.
const TINY: &str = r#"
figure = "Test"
title = "tiny (n={n})"
x_label = "v"
seed = 7
n = 6
quick_n = 2
error_bars = 2.0
reference = "POS"

[sweep]
paths = ["world.visibility"]
values = [0.5, 0.9]

[base]
world.rows = 2
world.cols = 3
estimator.max_hypotheses = 6

[[series]]
name = "POS"
scorer = "pos"

[[series]]
name = "NAPS (v_ap = v)"
scorer = "naps"
overrides = { negative_info.prior_visibility = "$x" }
"#;

fn tiny() -> Sweep {
    Sweep::from_toml_str(TINY, "tiny", "tiny.toml").unwrap()
}

fn numbers(s: &Sweep) -> Vec<f64> {
    s.points
        .iter()
        .map(|p| match p.x {
            XValue::Number(v) => v,
            XValue::Category(_) => f64::NAN,
        })
        .collect()
}

fn steps(lo: f64, step: f64, count: usize) -> Vec<f64> {
    (0..count).map(|i| lo + step * i as f64).collect()
}

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
}

/// (stem, swept path, values, series names, n, error-bar multiple).
type FigureCase = (&'static str, &'static str, Vec<f64>, &'static [&'static str], u64, f64);

#[test]
fn every_figure_file_has_the_thesis_values() {
    // (stem, path, values, series, n, error bars) as the thesis' §4.2–4.3, docs/RESULTS.md and the captions say.
    let cases: [FigureCase; 5] = [
        (
            "fig4-2",
            "world.visibility",
            steps(0.0, 0.1, 11),
            &["POS", "NAPS (v_ap = 0.9)", "NAPS (v_ap = v)"],
            5000,
            2.0,
        ),
        ("fig4-4", "world.offset", steps(0.0, 0.1, 7), &["POS", "NAPS"], 5000, 2.0),
        ("fig4-6", "robot.initial_sigma_scale", steps(0.0, 0.2, 12), &["POS", "NAPS"], 1000, 1.0),
        ("fig4-7", "estimator.match_weight", steps(0.0, 2.0, 13), &["POS", "NAPS"], 5000, 2.0),
        ("fig4-8", "world.feature_sigma_e", steps(0.0, 0.2, 11), &["POS", "NAPS"], 1000, 1.0),
    ];
    for (stem, path, values, series, n, k) in cases {
        let s = figure(stem);
        assert_eq!(s.name, stem);
        assert_eq!(s.paths[0], path, "{stem}");
        assert!(close(&numbers(&s), &values), "{stem}: {:?}", numbers(&s));
        assert_eq!(s.series.iter().map(|x| x.name.as_str()).collect::<Vec<_>>(), series, "{stem}");
        assert_eq!((s.n, s.error_bars), (n, k), "{stem}");
        assert_eq!(s.series[s.reference].scorer, Scorer::Pos, "{stem}");
        assert!(s.quick_n >= 1 && s.quick_n < s.n);
        assert!(s.title.contains("{n}"), "{stem}");
        for p in &s.points {
            let v = p.config.get_path(path).unwrap().as_float().unwrap();
            assert!((v - values[p.index]).abs() < 1e-12, "{stem} point {}", p.index);
        }
    }
    let s = figure("fig4-5");
    assert_eq!((s.n, s.error_bars), (1000, 1.0));
    assert!(s.is_categorical());
    let plans: Vec<Plan> = s.points.iter().map(|p| p.config.mission.plan).collect();
    assert_eq!(plans, Plan::ALL);
    for p in &s.points {
        assert!(p.series.iter().all(|c| c.mission.plan == p.config.mission.plan));
    }
    let t = figure("table4-1");
    assert_eq!(t.points.len(), 1);
    assert_eq!(t.n, 5000);
    assert_eq!(t.points[0].config, Config::baseline());
    assert_eq!(t.series.iter().map(|x| x.scorer).collect::<Vec<_>>(), Scorer::ALL);
}

#[test]
fn swept_value_ties_series_overrides() {
    let s = figure("fig4-2");
    for p in &s.points {
        let XValue::Number(v) = p.x else { panic!("numeric") };
        // The world is the point's for every series.
        assert!(p.series.iter().all(|c| c.world == p.config.world && c.robot == p.config.robot));
        assert_eq!(p.config.world.visibility, v);
        assert_eq!(p.series[0], p.config, "POS has no overrides");
        assert_eq!(p.series[1].negative_info.prior_visibility, 0.9);
        assert_eq!(p.series[2].negative_info.prior_visibility, v, "v_ap = v");
    }
    // Two tied paths: σ_E and σ_N both take each value.
    let s = figure("fig4-8");
    for p in &s.points {
        assert_eq!(p.config.world.feature_sigma_e, p.config.world.feature_sigma_n);
        assert!((p.config.world.feature_sigma_e - 0.2 * p.index as f64).abs() < 1e-12);
    }
}

#[test]
fn points_of_a_figure_at_the_baseline_are_the_baseline() {
    // The baseline point of each sweep is the baseline configuration, so it
    // flies the same missions as `naps run` and as table4-1.
    let baseline = Config::baseline().fingerprint();
    for (stem, point) in [("fig4-2", 9), ("fig4-4", 0), ("fig4-5", 0), ("fig4-6", 5), ("fig4-7", 6), ("fig4-8", 5)] {
        let s = figure(stem);
        assert_eq!(s.points[point].config.fingerprint(), baseline, "{stem} point {point}");
        assert_eq!(s.seed, 1, "{stem}");
    }
}

/// Replaces `from` by `to` in the tiny sweep and returns the error message.
fn error_of(from: &str, to: &str) -> String {
    assert!(TINY.contains(from), "{from}");
    match Sweep::from_toml_str(&TINY.replacen(from, to, 1), "bad", "bad.toml") {
        Ok(_) => panic!("accepted: {from} -> {to}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn validation_errors_name_file_key_and_value() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "paths = [\"world.visibility\"]",
            "paths = [\"world.visiblity\"]",
            &["bad.toml", "sweep.paths[0]", "world.visiblity", "unknown key"],
        ),
        ("paths = [\"world.visibility\"]", "paths = [\"world\"]", &["sweep.paths[0]", "is a table"]),
        ("values = [0.5, 0.9]", "values = []", &["bad.toml", "sweep.values", "at least one"]),
        ("values = [0.5, 0.9]", "values = [0.5, 1.5]", &["sweep.values[1] = 1.5", "world.visibility = 1.5", "[0, 1]"]),
        ("values = [0.5, 0.9]", "values = [0.5, \"high\"]", &["sweep.values[1]", "mixes numbers and categories"]),
        ("values = [0.5, 0.9]", "values = [0.5, 0.5]", &["sweep.values[1]", "repeats sweep.values[0]"]),
        ("n = 6", "n = 0", &["bad.toml: n = 0: must be >= 1"]),
        ("quick_n = 2", "quick_n = 0", &["quick_n = 0"]),
        ("error_bars = 2.0", "error_bars = 0.0", &["error_bars = 0"]),
        ("scorer = \"pos\"", "scorer = \"best\"", &["series[0].scorer = \"best\"", "unknown estimator 'best'"]),
        ("reference = \"POS\"", "reference = \"JCBB\"", &["reference = \"JCBB\"", "names no series"]),
        (
            "overrides = { negative_info.prior_visibility = \"$x\" }",
            "overrides = { negative_info.prior_visibilty = \"$x\" }",
            &["series[1].overrides.negative_info.prior_visibilty = \"$x\"", "unknown key"],
        ),
        (
            "overrides = { negative_info.prior_visibility = \"$x\" }",
            "overrides = { world.visibility = 0.3 }",
            &["series[1].overrides.world.visibility = 0.3", "may not change the world"],
        ),
        (
            "overrides = { negative_info.prior_visibility = \"$x\" }",
            "overrides = { robot.initial_sigma_scale = 2.0 }",
            &["series[1].overrides.robot.initial_sigma_scale", "may not change"],
        ),
        (
            "overrides = { negative_info.prior_visibility = \"$x\" }",
            "overrides = { sensor.range = 10.0 }",
            &["series[1].overrides.sensor.range", "may not change"],
        ),
        (
            "overrides = { negative_info.prior_visibility = \"$x\" }",
            "overrides = { mission.waypoint_spacing = 2.0 }",
            &["series[1].overrides.mission.waypoint_spacing", "may not change"],
        ),
        (
            "overrides = { negative_info.prior_visibility = \"$x\" }",
            "overrides = { estimator.max_hypotheses = \"$x\" }",
            &["series[1].overrides.estimator.max_hypotheses", "at point 0 (x = 0.5)"],
        ),
        ("world.rows = 2", "world.rowz = 2", &["base.world.rowz = 2", "unknown key"]),
        ("world.rows = 2", "world.rows = \"$x\"", &["base.world.rows", "series overrides only"]),
        ("world.rows = 2", "world.rows = 0", &["base.world.rows = 0", "must be >= 1"]),
        ("x_label = \"v\"", "x_label = \"v\"\ncolour = 3", &["bad.toml", "colour"]),
        ("name = \"NAPS (v_ap = v)\"", "name = \"POS\"", &["series[1].name = \"POS\"", "repeats series[0].name"]),
        ("scorer = \"pos\"", "scorer = \"pos\"\nmarker = \"star\"", &["series[0].marker = \"star\"", "triangle"]),
    ];
    for (from, to, expect) in cases {
        let msg = error_of(from, to);
        for e in *expect {
            assert!(msg.contains(e), "{from} -> {to}: '{msg}' lacks '{e}'");
        }
    }
    // No swept path: "$x" has nothing to stand for; several values need a path.
    let none = TINY
        .replace("paths = [\"world.visibility\"]", "paths = []")
        .replace("values = [0.5, 0.9]", "values = [\"only\"]");
    let msg = Sweep::from_toml_str(&none, "bad", "bad.toml").unwrap_err().to_string();
    assert!(msg.contains("no swept value"), "{msg}");
    let two = TINY.replace("paths = [\"world.visibility\"]", "paths = []");
    let msg = Sweep::from_toml_str(&two, "bad", "bad.toml").unwrap_err().to_string();
    assert!(msg.contains("sweep.paths") && msg.contains("2 values"), "{msg}");
    let e = Sweep::from_file(Path::new("/nonexistent/fig.toml")).unwrap_err();
    assert!(matches!(e, SweepError::Read { .. }) && e.to_string().contains("/nonexistent/fig.toml"));
}

#[test]
fn shards_partition_the_missions() {
    for n in [0u64, 1, 5, 17, 100] {
        for count in 1..=7u64 {
            let mut seen = vec![0u32; n as usize];
            for index in 0..count {
                let shard = Shard { index, count };
                for m in shard.missions(n) {
                    assert!(shard.contains(m));
                    seen[m as usize] += 1;
                }
            }
            assert!(seen.iter().all(|&k| k == 1), "n = {n}, N = {count}: {seen:?}");
        }
    }
    assert_eq!("2/5".parse::<Shard>(), Ok(Shard { index: 2, count: 5 }));
    for bad in ["5/5", "1/0", "x/3", "3", "-1/3"] {
        assert!(bad.parse::<Shard>().is_err(), "{bad}");
    }
    assert_eq!(Shard { index: 1, count: 3 }.tag(), "shard-1-of-3");
}

#[test]
fn rows_round_trip_bit_for_bit() {
    let s = tiny();
    let rows = s.run_point(1, &[0, 1, 2], &|_| {}).unwrap();
    assert_eq!(rows.len(), 6);
    assert_eq!(rows.iter().map(|r| r.record.mission).collect::<Vec<_>>(), [0, 1, 2, 0, 1, 2]);
    assert_eq!(rows.iter().map(|r| r.record.scorer).collect::<Vec<_>>()[2..4], [Scorer::Pos, Scorer::Naps]);
    let text = missions_csv(&rows).unwrap();
    assert_eq!(text.lines().next().unwrap(), MISSION_COLUMNS.join(","));
    let back = parse_missions_csv(&text, "t").unwrap();
    assert_eq!(back, rows);
    for (r, line) in rows.iter().zip(text.lines().skip(1)) {
        assert_eq!(r.csv_line().unwrap(), line);
        assert_eq!(
            r.record.final_distance.to_bits(),
            back[rows.iter().position(|x| x == r).unwrap()].record.final_distance.to_bits()
        );
    }
    // Broken input is named by line, column and value.
    let broken = text.replacen(",arrived,", ",lost,", 1).replacen(",budget,", ",lost,", 1);
    let msg = parse_missions_csv(&broken, "broken.csv").unwrap_err().to_string();
    assert!(msg.contains("broken.csv") && msg.contains("ending = 'lost'"), "{msg}");
    let msg = parse_missions_csv("a,b\n1,2\n", "h.csv").unwrap_err().to_string();
    assert!(msg.contains("header"), "{msg}");
}

#[test]
fn sweep_points_fly_the_same_missions_as_a_run() {
    // Point 1 of the tiny sweep, POS, is `run::fly_missions` on its configuration.
    let s = tiny();
    let rows = s.run_point(1, &[0, 1, 2, 3], &|_| {}).unwrap();
    let prep = Prepared::new(s.points[1].series[0].clone()).unwrap();
    let plan = RunPlan { seed: s.seed, first: 0, count: 4, scorers: vec![Estimator::Pos] };
    let run = fly_missions(&prep, &plan, &|_| {}).unwrap();
    for (m, records) in run.iter().enumerate() {
        assert_eq!(rows[m].record, records[0], "mission {m}");
    }
    // And the sweep's summary is `summarize_series` of those records.
    let out = s.outputs(4, s.run(4, Shard::WHOLE, &|_| {}).unwrap()).unwrap();
    let refs: Vec<_> = run.iter().map(|r| &r[0]).collect();
    assert_eq!(out.points[1].series[0], summarize_series(Estimator::Pos, &refs));
    assert!(out.points[1].paired[0].is_none() && out.points[1].paired[1].is_some());
}

#[test]
fn outputs_do_not_depend_on_the_thread_count() {
    let s = tiny();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| s.outputs(s.n, s.run(s.n, Shard::WHOLE, &|_| {}).unwrap()).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.summary_csv, two.summary_csv);
    assert_eq!(one.missions_csv, two.missions_csv);
    assert_eq!(one.svg, two.svg);
    assert_eq!(one.info_json, two.info_json);
    // The summary has the documented header and one row per point and series.
    let lines: Vec<&str> = one.summary_csv.lines().collect();
    assert_eq!(lines[0], SUMMARY_COLUMNS.join(","));
    assert_eq!(lines.len(), 1 + 2 * 2);
    assert!(lines[1].starts_with("tiny,0,0.5,POS,pos,6,"));
    assert_eq!(one.missions_csv.lines().count(), 1 + 2 * 2 * 6);
    assert!(one.svg.contains("tiny (n=6)") && one.svg.contains("±2σ"));
}

fn shard_input(s: &Sweep, shard: Shard) -> ShardInput {
    let rows = s.run(s.n, shard, &|_| {}).unwrap();
    ShardInput {
        origin: format!("shard {shard}"),
        header: s.shard_header(s.n, shard, rows.len() as u64),
        missions_csv: missions_csv(&rows).unwrap(),
    }
}

#[test]
fn merged_shards_give_the_unsharded_bytes() {
    let s = tiny();
    let whole = s.outputs(s.n, s.run(s.n, Shard::WHOLE, &|_| {}).unwrap()).unwrap();
    let three: Vec<ShardInput> = (0..3).map(|k| shard_input(&s, Shard { index: k, count: 3 })).collect();
    let (_, n, merged) = merge(&three).unwrap();
    assert_eq!(n, s.n);
    assert_eq!(merged, whole);
    // Any exact cover will do, in any order: 1/4, 0/2 and 3/4.
    let mixed = vec![
        shard_input(&s, Shard { index: 1, count: 4 }),
        shard_input(&s, Shard { index: 0, count: 2 }),
        shard_input(&s, Shard { index: 3, count: 4 }),
    ];
    assert_eq!(merge(&mixed).unwrap().2, whole);

    // A missing shard, a repeated one, and shards of different sweeps are refused.
    let msg = merge(&three[..2]).unwrap_err().to_string();
    assert!(msg.contains("missing") && msg.contains("mission 2 of point 0"), "{msg}");
    let twice = vec![three[0].clone(), three[1].clone(), three[2].clone(), three[1].clone()];
    let msg = merge(&twice).unwrap_err().to_string();
    assert!(msg.contains("present twice"), "{msg}");
    let mut other = three.clone();
    other[2].header.sweep_hash = "0000000000000000".into();
    let msg = merge(&other).unwrap_err().to_string();
    assert!(msg.contains("sweep-file hash") && msg.contains("shard 2/3"), "{msg}");
    let mut other = three.clone();
    other[1].header.n = 7;
    assert!(merge(&other).unwrap_err().to_string().contains("n 6 and 7"));
    let mut other = three.clone();
    other[1].header.seed = 8;
    assert!(merge(&other).unwrap_err().to_string().contains("seed"));
    let mut other = three;
    other[0].header.rows += 1;
    assert!(merge(&other).unwrap_err().to_string().contains("truncated"));
    assert!(merge(&[]).is_err());
}

#[test]
fn checkpoints_are_reused_only_when_they_match() {
    let s = tiny();
    let shard = Shard { index: 1, count: 2 };
    let rows = s.run_point(0, &shard.missions(s.n), &|_| {}).unwrap();
    let text = s.point_file(0, s.n, shard, &rows).unwrap();
    assert!(text.starts_with("# {\"format\":\"naps-sweep-point/1\""));
    assert_eq!(s.read_point_file(0, s.n, shard, &text).unwrap(), rows);
    // Another n, shard, point or configuration: fly again.
    assert!(s.read_point_file(0, s.n + 1, shard, &text).unwrap_err().contains("n is"));
    assert!(s.read_point_file(0, s.n, Shard::WHOLE, &text).is_err());
    assert!(s.read_point_file(1, s.n, shard, &text).is_err());
    let changed = Sweep::from_toml_str(&TINY.replace("max_hypotheses = 6", "max_hypotheses = 7"), "tiny", "t").unwrap();
    assert!(changed.read_point_file(0, s.n, shard, &text).unwrap_err().contains("configurations changed"));
    // A title change does not invalidate finished points.
    let retitled = Sweep::from_toml_str(&TINY.replace("tiny (n={n})", "other"), "tiny", "t").unwrap();
    assert_ne!(retitled.hash, s.hash);
    assert!(retitled.read_point_file(0, s.n, shard, &text).is_ok());
    // A truncated file is not reused.
    let cut: String = text.lines().take(3).map(|l| format!("{l}\n")).collect();
    assert!(s.read_point_file(0, s.n, shard, &cut).unwrap_err().contains("rows"));
}

#[test]
fn csv_columns_are_documented() {
    let doc = std::fs::read_to_string(root().join("docs/OUTPUT.md")).unwrap();
    for column in MISSION_COLUMNS.iter().chain(SUMMARY_COLUMNS.iter()) {
        assert!(doc.contains(&format!("| `{column}` |")), "docs/OUTPUT.md does not document the column `{column}`");
    }
}

#[test]
fn a_sweep_series_can_be_any_estimator() {
    // The baselines are series like the tree's scorers: paired with the
    // reference on the same missions, and through the CSV round trip.
    let text = TINY.replacen("scorer = \"naps\"", "scorer = \"jcbb\"", 1).replacen(
        "[[series]]\nname = \"POS\"",
        "[[series]]\nname = \"PF\"\nscorer = \"pf\"\noverrides = { estimator.particles = 20 }\n\n[[series]]\nname = \"POS\"",
        1,
    );
    let s = Sweep::from_toml_str(&text, "estimators", "estimators.toml").unwrap();
    let rows = s.run_point(0, &[0, 1], &|_| {}).unwrap();
    let names: Vec<_> = rows.iter().map(|r| r.record.scorer).collect();
    assert_eq!(names, [Estimator::Pf, Estimator::Pf, Estimator::Pos, Estimator::Pos, Estimator::Jcbb, Estimator::Jcbb]);
    assert_eq!(parse_missions_csv(&missions_csv(&rows).unwrap(), "e").unwrap(), rows);
    assert!(rows.iter().filter(|r| r.record.scorer == Estimator::Pf).all(|r| r.record.max_hypotheses == 20));
    let msg = Sweep::from_toml_str(&TINY.replacen("scorer = \"naps\"", "scorer = \"fastslam\"", 1), "bad", "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("series[1].scorer") && msg.contains("fastslam") && msg.contains("pf_naps"), "{msg}");
}

/// The directory protocol has one spelling: every path of a sweep's
/// directory comes from `SweepDir`, as `naps sweep`, `naps merge` and
/// `cargo xtask reproduce` read and write them (docs/OUTPUT.md).
#[test]
fn the_sweep_directory_names_every_file() {
    use naps_sweep::{SweepDir, is_shard_header};
    let out = Path::new("out/x");
    let whole = SweepDir::new(out, &tiny(), Shard::WHOLE);
    let names: Vec<String> = whole.outputs().iter().map(|p| p.display().to_string()).collect();
    assert_eq!(names, ["out/x/tiny.csv", "out/x/tiny.svg", "out/x/tiny.missions.csv", "out/x/tiny.json"]);
    assert_eq!(whole.manifest(), out.join("tiny.json"));
    assert_eq!(whole.checkpoint(3), out.join(".points/tiny/point-03.missions.csv"));
    assert_eq!(whole.outputs_pattern(), "out/x/tiny.{csv,svg,missions.csv,json}");
    let shard = SweepDir::new(out, &tiny(), "1/3".parse().unwrap());
    assert_eq!(shard.manifest(), out.join("tiny.shard-1-of-3.json"));
    assert_eq!(shard.shard_missions_csv(), out.join("tiny.shard-1-of-3.missions.csv"));
    assert_eq!(shard.checkpoint(12), out.join(".points/tiny/point-12.shard-1-of-3.missions.csv"));
    assert!(is_shard_header("tiny.shard-1-of-3.json"));
    assert!(!is_shard_header("tiny.json") && !is_shard_header("tiny.shard-x-of-3.json"));
}

/// The per-mission CSV names the tree's counters where `DIAGNOSTICS_FROM`
/// says, in `Diagnostics::NAMES` order: the writer and the parser take the
/// counters as one block from there, so a counter added to the tree must
/// be added to the columns at that place.
#[test]
fn the_mission_columns_hold_the_tree_counters_as_one_block() {
    use naps_hypotheses::Diagnostics;
    let from = naps_sweep::DIAGNOSTICS_FROM;
    assert_eq!(&naps_sweep::MISSION_COLUMNS[from..from + Diagnostics::COUNT], &Diagnostics::NAMES[..]);
    let d = Diagnostics::from_values(std::array::from_fn(|k| 10 + k as u64));
    assert_eq!(d.values(), std::array::from_fn(|k| 10 + k as u64));
    assert_eq!(d.entries().map(|(n, _)| n), Diagnostics::NAMES);
    let mut sum = d;
    sum.accumulate(&d);
    assert_eq!(sum.values(), d.values().map(|v| 2 * v));
}
