//! Output paths are checked before any work, and a failure leaves nothing:
//! no line on stdout, no file (docs/CLI.md). Before, `naps mission --svg
//! ok.svg --html nodir/r.html` flew the mission, printed its summary, kept
//! `ok.svg` and only then failed; `naps merge` left an empty `--out`. Also
//! the small messages of the newcomer trial (D6–D9, D14, D22, D26).
#![allow(clippy::unwrap_used)]

use crate::excerpt_run;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_outputs").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn naps_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_naps")).args(args).current_dir(dir).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn excerpt() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/mrclam/dataset6-excerpt").display().to_string()
}

/// Every entry of `dir`, sorted.
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// A failure before any work: `code`, `fragment` on stderr, nothing on stdout,
/// and the directory as it was (`before`).
fn fails_cleanly(dir: &Path, args: &[&str], code: i32, fragment: &str) {
    let before = entries(dir);
    let o = naps_in(dir, args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "naps {}: {err}", args.join(" "));
    assert!(err.contains(fragment), "naps {}: stderr lacks {fragment:?}: {err}", args.join(" "));
    assert!(o.stdout.is_empty(), "naps {}: stdout {:?}", args.join(" "), String::from_utf8_lossy(&o.stdout));
    assert_eq!(entries(dir), before, "naps {}: files left", args.join(" "));
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn mission_and_world_check_every_output_before_flying() {
    let dir = scratch("mission");
    std::fs::create_dir(dir.join("adir")).unwrap();
    std::fs::write(dir.join("afile"), "x").unwrap();
    let m = ["mission", "--scorer", "pos"];
    let with = |extra: &[&'static str]| m.iter().chain(extra).copied().collect::<Vec<&str>>();
    fails_cleanly(&dir, &with(&["--svg", "ok.svg", "--html", "nodir/r.html"]), 1, "--html nodir/r.html");
    fails_cleanly(&dir, &with(&["--svg", "adir"]), 1, "--svg adir: is a directory");
    fails_cleanly(&dir, &with(&["--trace", "afile/x.json"]), 1, "'afile' is not a directory");
    fails_cleanly(&dir, &with(&["--svg", "same.svg", "--html", "same.svg"]), 2, "names the same path");
    fails_cleanly(&dir, &["world", "--svg", "adir"], 1, "--svg adir: is a directory");
    fails_cleanly(&dir, &["world", "--svg", "nodir/w.svg"], 1, "its directory 'nodir'");
    // Good outputs still work, and a device is written in place.
    let o = naps_in(&dir, &with(&["--svg", "ok.svg", "--trace", "/dev/null"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("ok.svg").is_file());
    assert!(String::from_utf8_lossy(&o.stdout).contains("picture written to ok.svg"));
}

#[test]
fn mrclam_checks_its_outputs_before_reading_or_flying() {
    let dir = scratch("mrclam");
    std::fs::create_dir(dir.join("adir")).unwrap();
    std::fs::write(dir.join("afile"), "x").unwrap();
    let data = excerpt();
    let run = ["mrclam", "run", "--data", &data, "--robots", "2", "--seeds", "1", "--horizon", "30", "--skip", "5"];
    let with = |extra: &[&'static str]| run.iter().copied().chain(extra.iter().copied()).collect::<Vec<&str>>();
    fails_cleanly(&dir, &with(&["--json", "nodir/r.json"]), 1, "--json nodir/r.json");
    fails_cleanly(&dir, &with(&["--svg", "1", "--svg-dir", "afile"]), 1, "--svg-dir afile");
    fails_cleanly(&dir, &with(&["--svg", "1", "--svg-dir", "afile/sub"]), 1, "'afile' is not a directory");
    fails_cleanly(&dir, &["mrclam", "reliability", "--data", &data, "--svg", "adir"], 1, "--svg adir: is a directory");
    fails_cleanly(&dir, &["mrclam", "calibrate", "--data", &data, "--out", "adir"], 1, "--out adir: is a directory");
}

#[test]
fn a_failed_merge_creates_nothing_and_names_the_csv_of_a_bad_record() {
    let dir = scratch("merge");
    let sweep = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/figures/fig4-4.toml");
    for k in 0..2 {
        let shard = format!("{k}/2");
        let out = format!("sh/{k}");
        let o = naps_in(&dir, &["sweep", sweep.to_str().unwrap(), "--missions", "2", "--shard", &shard, "--out", &out]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // One shard of two: refused, and no `m/` left behind.
    fails_cleanly(&dir, &["merge", "sh/0", "--out", "m"], 2, "missing");
    // A shard CSV with a bad field: the message names the CSV, not its JSON header.
    let csv = dir.join("sh/1/fig4-4.shard-1-of-2.missions.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let column = lines[0].split(',').position(|c| c == "assignment_cap_hits").unwrap();
    let fields: Vec<&str> = lines[1].split(',').collect();
    let bad = fields.iter().enumerate().map(|(i, f)| if i == column { "banana" } else { f }).collect::<Vec<_>>();
    lines[1] = bad.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    fails_cleanly(&dir, &["merge", "sh/0", "sh/1", "--out", "m"], 2, "fig4-4.shard-1-of-2.missions.csv");
}

#[test]
fn mrclam_data_errors_exit_2_and_name_the_directory() {
    let dir = scratch("data");
    std::fs::write(dir.join("afile"), "x").unwrap();
    let o = naps_in(&dir, &["mrclam", "run", "--data", "afile"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("afile: missing (not a directory"), "{}", stderr(&o));
    let o = naps_in(&dir, &["mrclam", "calibrate", "--data", "nowhere"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // A copy of the excerpt with a bad line: the message names the file with its directory.
    let copy = dir.join("copy");
    std::fs::create_dir(&copy).unwrap();
    for entry in std::fs::read_dir(excerpt()).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, copy.join(path.file_name().unwrap())).unwrap();
    }
    let odo = copy.join("Robot1_Odometry.dat");
    let text = std::fs::read_to_string(&odo).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[99] = "1248444836.286 \t abc \t -0.007";
    std::fs::write(&odo, lines.join("\n")).unwrap();
    let o = naps_in(&dir, &["mrclam", "calibrate", "--data", "copy"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("copy/Robot1_Odometry.dat:100: forward_velocity"), "{}", stderr(&o));
}

#[test]
fn an_empty_measurement_file_and_a_degenerate_profile_are_refused() {
    let dir = scratch("empty");
    let copy = dir.join("copy");
    std::fs::create_dir(&copy).unwrap();
    for entry in std::fs::read_dir(excerpt()).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, copy.join(path.file_name().unwrap())).unwrap();
    }
    std::fs::write(copy.join("Robot2_Measurement.dat"), "").unwrap();
    let o = naps_in(&dir, &["mrclam", "calibrate", "--data", "copy", "--robots", "1,2", "--out", "p.toml"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("Robot2_Measurement.dat: records = 0"), "{}", stderr(&o));
    assert!(!dir.join("p.toml").exists());
    // A profile as the former calibration wrote it for that file: period = inf.
    let good = naps_in(&dir, &["mrclam", "calibrate", "--data", &excerpt(), "--robots", "1,2"]);
    assert!(good.status.success());
    let text = String::from_utf8_lossy(&good.stdout).into_owned();
    let start = text.find("[[robot]]\nid = 2\nperiod = ").unwrap() + "[[robot]]\nid = 2\nperiod = ".len();
    let end = start + text[start..].find('\n').unwrap();
    std::fs::write(dir.join("inf.toml"), format!("{}inf{}", &text[..start], &text[end..])).unwrap();
    let o = naps_in(&dir, &["mrclam", "run", "--data", &excerpt(), "--profile", "inf.toml", "--robots", "2"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("robot 2: period = inf: must be finite and > 0"), "{}", stderr(&o));
}

#[test]
fn records_out_of_time_order_are_counted_where_a_user_sees_them() {
    let dir = scratch("order");
    let copy = dir.join("copy");
    std::fs::create_dir(&copy).unwrap();
    for entry in std::fs::read_dir(excerpt()).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, copy.join(path.file_name().unwrap())).unwrap();
    }
    // Two ground-truth records of robot 2 swapped: one record out of order.
    let gt = copy.join("Robot2_Groundtruth.dat");
    let text = std::fs::read_to_string(&gt).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.swap(100, 101);
    std::fs::write(&gt, lines.join("\n") + "\n").unwrap();
    let o = naps_in(&dir, &["mrclam", "calibrate", "--data", "copy", "--robots", "2", "--out", "p.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("input:    1 record(s) out of time order, re-sorted by time: copy/Robot2_Groundtruth.dat 1"),
        "{out}"
    );
    let o = naps_in(&dir, &excerpt_run::short_run("copy", &["--estimators", "dr", "--json", "r.json"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 record(s) out of time order"), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("r.json")).unwrap()).unwrap();
    assert_eq!(json["reordered"][0]["out_of_order"], 1);
    assert!(json["summaries"].is_array(), "the report's own fields are still there");
    // The table has its legend; --svg with no estimator that is drawn says so.
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("prec%: tube precision") && table.contains("— : undefined"), "{table}");
    let o = naps_in(&dir, &excerpt_run::short_run("copy", &["--estimators", "dr", "--svg", "1", "--svg-dir", "pics"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("--svg 1 drew nothing"), "{}", stderr(&o));
    // A negative value reaches the validation, which names the flag.
    let o = naps_in(&dir, &["mrclam", "run", "--data", "copy", "--match-weight", "-5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--match-weight -5: must be finite and >= 0"), "{}", stderr(&o));
}

#[test]
fn run_and_sweep_report_progress_on_a_stderr_that_is_not_a_terminal() {
    // A Slurm log or nohup saw nothing until the end.
    let dir = scratch("progress");
    let o = naps_in(&dir, &["run", "--missions", "10", "--scorers", "pos"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    // A line per tenth (the missions finish in parallel, so a tenth overtaken
    // by a later one is not repeated): the last always, several in all.
    assert!(err.contains("missions: 10/10 (100%)"), "{err}");
    assert!(err.matches("missions: ").count() >= 3, "{err}");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!out.contains("missions: "), "stdout unchanged: {out}");
    let sweep = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/figures/fig4-4.toml");
    let o = naps_in(&dir, &["sweep", sweep.to_str().unwrap(), "--missions", "1", "--out", "sw"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("fig4-4: point 1/7 (x = ") && stderr(&o).contains("fig4-4: point 7/7"),
        "{}",
        stderr(&o)
    );
}
