//! `naps mrclam calibrate` end to end: the profile it writes, and errors that
//! name the file, the line and the field with exit code 2.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn naps(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_naps")).args(args).output().unwrap()
}

fn excerpt() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/mrclam/dataset6-excerpt")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_mrclam").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn calibrate_writes_a_profile_that_reads_back() {
    let out = scratch("ok").join("profile.toml");
    let data = excerpt();
    let o = naps(&[
        "mrclam",
        "calibrate",
        "--data",
        data.to_str().unwrap(),
        "--robots",
        "2,1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("dataset:  dataset6-excerpt (robots 2,1)") && stdout.contains("robot 1:"), "{stdout}");
    let text = std::fs::read_to_string(&out).unwrap();
    let p = naps_mrclam::SensorProfile::from_toml(&text, "profile.toml").unwrap();
    assert_eq!(p.robots, [2, 1]);
    // Without --out the profile goes to stdout.
    let o = naps(&["mrclam", "calibrate", "--data", data.to_str().unwrap(), "--robots", "2,1"]);
    assert!(o.status.success());
    assert_eq!(String::from_utf8_lossy(&o.stdout), text);
}

#[test]
fn a_malformed_file_is_named_with_its_line_and_field() {
    let dir = scratch("bad");
    for entry in std::fs::read_dir(excerpt()).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
    }
    let file = dir.join("Robot2_Measurement.dat");
    let text = std::fs::read_to_string(&file).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[9] = "1248444836.000 \t 61 \t 2.5m \t 0.1";
    std::fs::write(&file, lines.join("\n")).unwrap();
    let o = naps(&["mrclam", "calibrate", "--data", dir.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("Robot2_Measurement.dat:10: range: \"2.5m\" is not a number"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_missing_directory_or_robot_exits_2() {
    let o = naps(&["mrclam", "calibrate", "--data", "/nonexistent/mrclam"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    // The reader names the missing dataset directory itself (not a file inside it).
    assert!(err.contains("/nonexistent/mrclam") && err.contains("missing"), "{err}");
    let data = excerpt();
    let o = naps(&["mrclam", "calibrate", "--data", data.to_str().unwrap(), "--robots", "3"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("robot = 3"), "{err}");
}
