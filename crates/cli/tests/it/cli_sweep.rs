//! `naps sweep` and `naps merge` end to end: shards merge into the unsharded
//! bytes, an interrupted run resumes into the same bytes, the thread count
//! does not matter, bad input exits 2 with a message that names it.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A cheap sweep (a 2 × 3 field, few hypotheses): 2 points × 2 series × 6 missions.
const TINY: &str = r#"
figure = "Test"
title = "tiny (n={n})"
x_label = "D_offset"
seed = 3
n = 6
quick_n = 2
error_bars = 1.0
reference = "POS"

[sweep]
paths = ["world.offset"]
values = [0.0, 0.3]

[base]
world.rows = 2
world.cols = 3
estimator.max_hypotheses = 6

[[series]]
name = "POS"
scorer = "pos"

[[series]]
name = "NAPS"
scorer = "naps"
"#;

const OUTPUTS: [&str; 4] = ["tiny.csv", "tiny.svg", "tiny.missions.csv", "tiny.json"];

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_sweep").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn sweep_file(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn naps(args: &[&str], threads: Option<&str>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_naps"));
    cmd.args(args);
    if let Some(t) = threads {
        cmd.env("RAYON_NUM_THREADS", t);
    }
    cmd.output().unwrap()
}

fn ok(args: &[&str]) -> Output {
    let out = naps(args, None);
    assert!(out.status.success(), "naps {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn assert_same_outputs(a: &Path, b: &Path) {
    for name in OUTPUTS {
        let (x, y) = (std::fs::read(a.join(name)).unwrap(), std::fs::read(b.join(name)).unwrap());
        assert!(x == y, "{name} differs between {} and {}", a.display(), b.display());
    }
}

#[test]
fn three_shards_merge_into_the_unsharded_bytes() {
    let dir = scratch("merge");
    let file = sweep_file(&dir, TINY);
    let whole = dir.join("whole");
    ok(&["sweep", s(&file), "--out", s(&whole)]);
    let mut shard_dirs = Vec::new();
    for k in 0..3 {
        let d = dir.join(format!("shard{k}"));
        let out = ok(&["sweep", s(&file), "--out", s(&d), "--shard", &format!("{k}/3")]);
        assert!(String::from_utf8_lossy(&out.stdout).contains(&format!("shard {k}/3")));
        assert!(d.join(format!("tiny.shard-{k}-of-3.json")).exists());
        assert!(d.join(format!("tiny.shard-{k}-of-3.missions.csv")).exists());
        assert!(!d.join("tiny.csv").exists(), "a shard writes no summary");
        shard_dirs.push(d);
    }
    let merged = dir.join("merged");
    let mut args = vec!["merge".to_string()];
    args.extend(shard_dirs.iter().map(|d| s(d).to_string()));
    args.extend(["--out".to_string(), s(&merged).to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = ok(&args);
    assert!(String::from_utf8_lossy(&out.stdout).contains("merged 3 shards"));
    assert_same_outputs(&whole, &merged);

    // Two of three shards: refused, naming what is missing.
    let out = naps(&["merge", s(&shard_dirs[0]), s(&shard_dirs[2]), "--out", s(&dir.join("partial"))], None);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("missing") && err.contains("point 0"), "{err}");
    // Nothing to merge.
    let out = naps(&["merge", s(&whole), "--out", s(&dir.join("none"))], None);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no shard headers"));
}

#[test]
fn an_interrupted_sweep_resumes_into_the_same_bytes() {
    let dir = scratch("resume");
    let file = sweep_file(&dir, TINY);
    let clean = dir.join("clean");
    ok(&["sweep", s(&file), "--out", s(&clean)]);

    // Only point 0 (as if killed after it): its checkpoint, no outputs.
    let partial = dir.join("partial");
    let out = ok(&["sweep", s(&file), "--out", s(&partial), "--points", "0"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("--resume"));
    let point0 = partial.join(".points/tiny/point-00.missions.csv");
    assert!(point0.exists());
    assert!(!partial.join(".points/tiny/point-01.missions.csv").exists());
    assert!(!partial.join("tiny.csv").exists());
    let header = std::fs::read_to_string(&point0).unwrap();
    let first = header.lines().next().unwrap();
    for key in ["\"sweep_hash\"", "\"fingerprints\"", "\"n\":6", "\"seed\":3"] {
        assert!(first.contains(key), "{first}");
    }
    // Resume the whole sweep: point 0 is reused, the bytes are a clean run's.
    let out = ok(&["sweep", s(&file), "--out", s(&partial), "--resume"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("1 points resumed"));
    assert_same_outputs(&clean, &partial);
    // Another n into a directory holding the n = 6 results: refused, naming
    // both runs, and nothing is touched.
    let before = std::fs::read(partial.join("tiny.csv")).unwrap();
    let refused = naps(&["sweep", s(&file), "--out", s(&partial), "--resume", "--missions", "4"], None);
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("holds the results of a different run") && err.contains("n = 6") && err.contains("n = 4"),
        "{err}"
    );
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read(partial.join("tiny.csv")).unwrap(), before);
    // With --force: a checkpoint of another n is not reused, and the result is still right.
    let again = ok(&["sweep", s(&file), "--out", s(&partial), "--resume", "--missions", "4", "--force"]);
    assert!(String::from_utf8_lossy(&again.stderr).contains("flying point 0 again: n is 6, now 4"));
    let four = dir.join("four");
    ok(&["sweep", s(&file), "--out", s(&four), "--missions", "4"]);
    assert_same_outputs(&four, &partial);
}

/// Ctrl-C for real: SIGINT once the first point is on disk. The sweep stops
/// with code 130, says what it kept and how to resume, leaves no output and
/// no half-written file, and the resume ends with a clean run's bytes.
#[test]
fn ctrl_c_stops_cleanly_and_the_resume_gives_the_same_bytes() {
    let dir = scratch("sigint");
    // Six points, so that the signal lands while points are still to fly.
    let file = sweep_file(&dir, &TINY.replace("values = [0.0, 0.3]", "values = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]"));
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_naps"))
        .args(["sweep", s(&file), "--out", s(&out), "--missions", "150"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let point0 = out.join(".points/tiny/point-00.missions.csv");
    let waited = std::time::Instant::now();
    while !point0.exists() {
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended before its first point was kept");
        assert!(waited.elapsed().as_secs() < 120, "no first point after 120 s");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let result = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted:") && err.contains("kept in") && err.contains("points 0"), "{err}");
    assert!(err.contains("--missions 150 --resume"), "{err}");
    for name in OUTPUTS {
        assert!(!out.join(name).exists(), "{name} written by an interrupted sweep");
    }
    let points = out.join(".points/tiny");
    let kept: Vec<String> =
        std::fs::read_dir(&points).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(kept.iter().all(|n| n.starts_with("point-") && n.ends_with(".missions.csv")), "{kept:?}");
    assert!(kept.len() < 6, "every point finished despite the interrupt: {kept:?}");

    let resumed = ok(&["sweep", s(&file), "--out", s(&out), "--missions", "150", "--resume"]);
    assert!(String::from_utf8_lossy(&resumed.stderr).contains(&format!("{} points resumed", kept.len())));
    let clean = dir.join("clean");
    ok(&["sweep", s(&file), "--out", s(&clean), "--missions", "150"]);
    assert_same_outputs(&clean, &out);
}

#[test]
fn the_thread_count_does_not_change_the_bytes() {
    let dir = scratch("threads");
    let file = sweep_file(&dir, TINY);
    let (one, two) = (dir.join("one"), dir.join("two"));
    for (d, t) in [(&one, "1"), (&two, "2")] {
        let out = naps(&["sweep", s(&file), "--out", s(d)], Some(t));
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stderr).contains(&format!("on {t} threads")));
    }
    assert_same_outputs(&one, &two);
    let csv = std::fs::read_to_string(one.join("tiny.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 2);
}

#[test]
fn bad_input_exits_2_naming_file_key_and_value() {
    let dir = scratch("bad");
    let file = sweep_file(&dir, &TINY.replace("values = [0.0, 0.3]", "values = [0.0, 3.0]"));
    let out = naps(&["sweep", s(&file), "--out", s(&dir)], None);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("tiny.toml") && err.contains("sweep.values[1] = 3.0") && err.contains("world.offset"),
        "{err}"
    );

    let file = sweep_file(&dir, TINY);
    for (args, expect) in [
        (vec!["--missions", "0"], "--missions = 0"),
        (vec!["--points", "5"], "--points 5"),
        (vec!["--shard", "3/3"], "shard '3/3'"),
    ] {
        let mut all = vec!["sweep", s(&file), "--out", s(&dir)];
        all.extend(args);
        let out = naps(&all, None);
        assert_eq!(out.status.code(), Some(2), "{all:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(expect), "{all:?}");
    }
    let out = ok(&["sweep", s(&file), "--dry-run", "--shard", "1/4"]);
    // Shard 1/4 of 6 missions is missions 1 and 5: 2 points × 2 series × 2.
    assert!(String::from_utf8_lossy(&out.stdout).lines().any(|l| l == "missions 8"));
}
