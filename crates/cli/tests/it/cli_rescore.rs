//! Anyone can rescore a run: `naps mrclam run --associations FILE` on the
//! committed excerpt, then a scorer written here from that file, the raw
//! measurement file's barcodes and the Vicon ground truth — not from the
//! report's scorer — gets every run's (matched, correct, robot matched) counts
//! of the report exactly.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn excerpt() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/mrclam/dataset6-excerpt")
}

/// Parses the numbers of a `.dat` file's non-comment lines.
fn records(name: &str) -> Vec<Vec<f64>> {
    std::fs::read_to_string(excerpt().join(name))
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn a_run_rescored_from_the_associations_file_and_the_raw_barcodes() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_rescore");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (json, assoc) = (dir.join("r.json"), dir.join("a.jsonl"));
    let o = Command::new(env!("CARGO_BIN_EXE_naps"))
        .args(["mrclam", "run", "--data", excerpt().to_str().unwrap(), "--robots", "2", "--seeds", "2"])
        .args(["--horizon", "30", "--segment-every", "10", "--skip", "5", "--estimators", "known,jcbb,pos,naps"])
        .args(["--json", json.to_str().unwrap(), "--associations", assoc.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // The raw side: barcode → subject, tube positions, the robot's Vicon track, the detections' barcodes.
    let subject: HashMap<u32, u32> = records("Barcodes.dat").iter().map(|r| (r[1] as u32, r[0] as u32)).collect();
    let tubes: HashMap<u32, (f64, f64)> =
        records("Landmark_Groundtruth.dat").iter().map(|r| (r[0] as u32, (r[1], r[2]))).collect();
    let truth = naps_mrclam::Dataset::from_dir(excerpt()).unwrap();
    let track = &truth.robot(2).unwrap().groundtruth;
    // (time, range, bearing) bits → barcodes (a multiset: equal triples are possible in principle).
    let mut barcode: HashMap<(u64, u64, u64), Vec<u32>> = HashMap::new();
    for r in records("Robot2_Measurement.dat") {
        barcode.entry((r[0].to_bits(), r[2].to_bits(), r[3].to_bits())).or_default().push(r[1] as u32);
    }

    // Rescore: per (run, estimator), the final associations.
    #[derive(Default, Debug, PartialEq)]
    struct C {
        matched: u64,
        correct: u64,
        robot_matched: u64,
    }
    let mut got: HashMap<(u64, String), C> = HashMap::new();
    let mut lines = 0;
    for line in std::fs::read_to_string(&assoc).unwrap().lines() {
        lines += 1;
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let key = (v["run"].as_u64().unwrap(), v["estimator"].as_str().unwrap().to_string());
        let c = got.entry(key).or_default();
        let pose = track.pose_at(v["time"].as_f64().unwrap(), 0.25);
        for d in v["detections"].as_array().unwrap() {
            let (t, r, b) = (d["time"].as_f64().unwrap(), d["range"].as_f64().unwrap(), d["bearing"].as_f64().unwrap());
            let codes = &barcode[&(t.to_bits(), r.to_bits(), b.to_bits())];
            assert_eq!(codes.len(), 1, "one record per detection");
            let a = &d["final"];
            if a["kind"] != "map" {
                continue;
            }
            match subject.get(&codes[0]) {
                // A barcode Barcodes.dat lacks: matched, wrong.
                None => c.matched += 1,
                Some(s) => match tubes.get(s) {
                    // Another robot: clutter matched.
                    None => {
                        c.matched += 1;
                        c.robot_matched += 1;
                    }
                    // A tube: counted when its label is reliable under the truth (0.6 m, 0.05 rad).
                    Some(&(x, y)) => {
                        let Some(p) = pose else { continue };
                        let (dx, dy) = (x - p.x, y - p.y);
                        let (er, mut eb) = ((dx * dx + dy * dy).sqrt() - r, dy.atan2(dx) - p.theta - b);
                        eb = eb.sin().atan2(eb.cos());
                        if er.abs() < 0.6 && eb.abs() < 0.05 {
                            c.matched += 1;
                            c.correct += u64::from(a["tube"].as_u64() == Some(u64::from(*s)));
                        }
                    }
                },
            }
        }
    }
    assert!(lines > 0);
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = report["rows"].as_array().unwrap();
    assert!(rows.len() >= 8, "{} rows", rows.len());
    let mut nonzero = 0;
    for row in rows {
        let key = (row["run"].as_u64().unwrap(), row["estimator"].as_str().unwrap().to_string());
        let f = &row["score"]["final"];
        let want = C {
            matched: f["matched"].as_u64().unwrap(),
            correct: f["correct"].as_u64().unwrap(),
            robot_matched: f["robot_matched"].as_u64().unwrap(),
        };
        nonzero += usize::from(want.matched > want.correct);
        assert_eq!(got.remove(&key).unwrap_or_default(), want, "{key:?}");
    }
    assert!(got.is_empty(), "runs in the file but not the report: {:?}", got.keys());
    assert!(nonzero > 0, "some run has wrong matches, so `correct` is tested apart from `matched`");
}

#[test]
fn the_associations_path_is_checked_before_anything_flies() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_rescore_bad");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("r.json");
    let o = Command::new(env!("CARGO_BIN_EXE_naps"))
        .args(["mrclam", "run", "--data", excerpt().to_str().unwrap(), "--robots", "2", "--seeds", "1"])
        .args(["--horizon", "30", "--segment-every", "10", "--skip", "5", "--estimators", "dr"])
        .args(["--json", json.to_str().unwrap(), "--associations", "/nonexistent-dir/a.jsonl"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("--associations /nonexistent-dir/a.jsonl"), "{err}");
    assert!(!json.exists(), "nothing was written");
    // The same path for --json and --associations is refused.
    let o = Command::new(env!("CARGO_BIN_EXE_naps"))
        .args(["mrclam", "run", "--data", excerpt().to_str().unwrap(), "--estimators", "dr"])
        .args(["--json", json.to_str().unwrap(), "--associations", json.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("names the same path"));
}
