//! `naps mission --html` end to end: the binary writes one self-contained
//! page whose embedded data is the mission's (the same steps, the same
//! hypotheses per step as the `--trace` written beside it), the same bytes
//! on a second run, and `--trace` alone is unchanged by the replay.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_replay").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn naps(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_naps")).args(args).output().unwrap()
}

/// The JSON the page embeds (its `<`, `>`, `&` escaped, which JSON reads back).
fn embedded(page: &str) -> serde_json::Value {
    let open = r#"<script type="application/json" id="replay-data">"#;
    let start = page.find(open).unwrap() + open.len();
    let len = page[start..].find("</script>").unwrap();
    serde_json::from_str(&page[start..start + len]).unwrap()
}

#[test]
fn mission_html_writes_the_missions_replay() {
    let dir = scratch("naps");
    let (html, trace, plain) = (dir.join("r.html"), dir.join("t.json"), dir.join("plain.json"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let args = ["mission", "--seed", "1", "--mission", "0", "--scorer", "naps"];
    let o = naps(&[&args[..], &["--html", &s(&html), "--trace", &s(&trace)]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains(&format!("replay written to {}", html.display())), "{out}");

    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>"));
    assert!(page.contains("function selftest()"), "the script is inline");
    let data = embedded(&page);
    let t: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    let steps = data["steps"].as_array().unwrap();
    let trace_steps = t["steps"].as_array().unwrap();
    assert_eq!(steps.len(), trace_steps.len());
    assert!(steps.len() > 10);
    for (s, ts) in steps.iter().zip(trace_steps) {
        assert_eq!(s["step"], ts["step"]);
        assert_eq!(s["hyps"].as_array().unwrap().len() as u64, ts["hypotheses"].as_u64().unwrap());
        assert_eq!(s["true_rank"], ts["true_rank"]);
    }
    assert_eq!(data["estimator"], "naps");
    assert_eq!(data["source"]["seed"], 1);
    assert_eq!(data["outcome"]["success"], t["record"]["success"]);

    // The same bytes again; and --trace without --html writes the same trace.
    let again = dir.join("again.html");
    assert!(naps(&[&args[..], &["--html", &s(&again)]].concat()).status.success());
    assert_eq!(std::fs::read(&again).unwrap(), page.as_bytes());
    assert!(naps(&[&args[..], &["--trace", &s(&plain)]].concat()).status.success());
    assert_eq!(std::fs::read(&plain).unwrap(), std::fs::read(&trace).unwrap());
}

#[test]
fn a_baseline_replay_draws_its_one_estimate() {
    let dir = scratch("nn");
    let html = dir.join("nn.html");
    let o = naps(&["mission", "--scorer", "nn", "--html", html.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let data = embedded(&std::fs::read_to_string(&html).unwrap());
    assert_eq!(data["kind"], "single");
    assert!(data["steps"].as_array().unwrap().iter().all(|s| s["hyps"].as_array().unwrap().len() == 1));
    assert!(data["evidence_unavailable"].as_str().unwrap().starts_with("nn:"));
}

#[test]
fn an_unwritable_replay_is_a_runtime_failure() {
    let dir = scratch("unwritable");
    let html = dir.join("no-such-dir").join("r.html");
    let o = naps(&["mission", "--scorer", "nn", "--html", html.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("r.html"));
}
