//! `naps ablate` end to end: an --out that is a file is refused before
//! anything flies; SIGTERM stops it with code 130, keeping the finished
//! cells, and `--resume` ends with the bytes of an uninterrupted run.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A cheap ablation (a 2 × 3 field, few hypotheses): 2 rows × 3 measures.
const TINY: &str = r#"
title = "tiny"
seed = 3
n = 4
scorers = ["pos", "naps"]
[[row]]
name = "baseline"
overrides = { world.rows = 2, world.cols = 3, estimator.max_hypotheses = 6 }
[[row]]
name = "one sweep"
overrides = { world.rows = 2, world.cols = 3, estimator.max_hypotheses = 6, sensor.sweeps = 1 }
[[measure]]
name = "v = 0.5"
overrides = { world.visibility = 0.5 }
[[measure]]
name = "v = 0.7"
overrides = { world.visibility = 0.7 }
[[measure]]
name = "v = 0.9"
overrides = { world.visibility = 0.9 }
"#;

const OUTPUTS: [&str; 3] = ["ablation.csv", "ablation.md", "ablation.svg"];

/// A fresh directory for one test, with the ablation file in it.
fn scratch(name: &str) -> (PathBuf, PathBuf) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_ablate").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("tiny.toml");
    std::fs::write(&file, TINY).unwrap();
    (dir, file)
}

fn naps(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_naps")).args(args).output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn an_out_that_is_a_file_is_refused_before_flying() {
    let (dir, file) = scratch("afile");
    let afile = dir.join("afile");
    std::fs::write(&afile, "keep me").unwrap();
    let started = Instant::now();
    let out = naps(&["ablate", s(&file), "--out", s(&afile), "--missions", "2000"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("error: --out {}: not a directory", afile.display())), "{err}");
    assert!(!err.contains("ablate: cell"), "a cell was flown: {err}");
    assert_eq!(std::fs::read_to_string(&afile).unwrap(), "keep me");
    // 2000 missions × 6 cells × 2 scorers would take minutes: nothing flew.
    assert!(started.elapsed() < Duration::from_secs(30));
}

/// SIGTERM for real, once the first cell is on disk: exit 130, a message
/// naming what was kept and the --resume command, no output file; the
/// resume takes the kept cells and writes the bytes of a clean run.
#[test]
fn sigterm_stops_cleanly_and_the_resume_gives_the_same_bytes() {
    let (dir, file) = scratch("sigterm");
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_naps"))
        .args(["ablate", s(&file), "--out", s(&out), "--missions", "120"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let cells = out.join(".cells");
    let waited = Instant::now();
    while std::fs::read_dir(&cells).map_or(0, Iterator::count) == 0 {
        assert!(child.try_wait().unwrap().is_none(), "the ablation ended before its first cell was kept");
        assert!(waited.elapsed().as_secs() < 120, "no first cell after 120 s");
        std::thread::sleep(Duration::from_millis(10));
    }
    let kill = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let result = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted:") && err.contains("cells finished and kept in"), "{err}");
    assert!(err.contains("--missions 120 --resume"), "{err}");
    for name in OUTPUTS {
        assert!(!out.join(name).exists(), "{name} written by an interrupted ablation");
    }
    let kept = std::fs::read_dir(&cells).unwrap().count();
    assert!((1..6).contains(&kept), "{kept} cells kept");

    let resumed = naps(&["ablate", s(&file), "--out", s(&out), "--missions", "120", "--resume"]);
    let err = String::from_utf8_lossy(&resumed.stderr);
    assert!(resumed.status.success(), "{err}");
    assert_eq!(err.matches(") resumed").count(), kept, "{err}");
    let clean = dir.join("clean");
    let fresh = naps(&["ablate", s(&file), "--out", s(&clean), "--missions", "120"]);
    assert!(fresh.status.success(), "{}", String::from_utf8_lossy(&fresh.stderr));
    for name in OUTPUTS {
        let (a, b) = (std::fs::read(clean.join(name)).unwrap(), std::fs::read(out.join(name)).unwrap());
        assert!(a == b, "{name} of the resumed run differs from a clean run's");
    }
}
