//! docs/OUTPUT.md promises "every file, field by field". For the three JSON
//! outputs without a fixed schema elsewhere — `naps mission --trace`,
//! `naps mrclam run --json` and `naps mrclam reliability --json` — this test
//! writes each one (a standard and an active-plan mission; the committed
//! MRCLAM excerpt) and requires every object key it contains to be named, as
//! `` `key` `` (or `` `key[]` `` for a list, `"key"` inside a JSON example), in that file's section of OUTPUT.md (the newcomer trial's
//! D16: the sections did not exist). A field added to one of the structs
//! without its line in OUTPUT.md fails here.
#![allow(clippy::unwrap_used, clippy::panic)]

use crate::excerpt_run;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// The text of OUTPUT.md's section whose heading starts with `heading`, up to the next `## `.
fn section(heading: &str) -> String {
    let doc = std::fs::read_to_string(root().join("docs/OUTPUT.md")).unwrap();
    let start = doc.find(&format!("\n## {heading}")).unwrap_or_else(|| panic!("OUTPUT.md has no section {heading}"));
    let rest = &doc[start + 4..];
    rest[..rest.find("\n## ").unwrap_or(rest.len())].to_string()
}

/// Every object key anywhere in `v`.
fn keys(v: &serde_json::Value, out: &mut BTreeSet<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                out.insert(k.clone());
                keys(x, out);
            }
        }
        serde_json::Value::Array(a) => a.iter().for_each(|x| keys(x, out)),
        _ => {}
    }
}

/// Runs `naps ARGS` in a scratch directory and parses the JSON file `file` it wrote.
fn write_json(args: &[&str], file: &str) -> serde_json::Value {
    let dir = std::env::temp_dir().join(format!("naps-output-fields-{}-{file}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_naps")).args(args).current_dir(&dir).output().unwrap();
    assert!(out.status.success(), "naps {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(dir.join(file)).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    serde_json::from_str(&text).unwrap()
}

fn assert_documented(heading: &str, values: &[serde_json::Value]) {
    let text = section(heading);
    let mut all = BTreeSet::new();
    values.iter().for_each(|v| keys(v, &mut all));
    let named =
        |k: &String| [format!("`{k}`"), format!("`{k}[]`"), format!("\"{k}\"")].iter().any(|f| text.contains(f));
    let missing: Vec<&String> = all.iter().filter(|k| !named(k)).collect();
    assert!(missing.is_empty(), "OUTPUT.md's section \"{heading}\" does not name {missing:?}");
    assert!(all.len() > 10, "{heading}: only {} keys: {all:?}", all.len());
}

#[test]
fn every_field_of_the_mission_trace_is_documented() {
    let standard = write_json(&["mission", "--trace", "t.json"], "t.json");
    let active_cfg = root().join("crates/cli/tests/it/support/active-mission.toml");
    let active = write_json(&["mission", "--config", active_cfg.to_str().unwrap(), "--trace", "a.json"], "a.json");
    let decisions = active["steps"].as_array().unwrap().iter().filter(|s| s.get("decision").is_some()).count();
    assert!(decisions > 0, "the active mission made a decision, so its fields are checked too");
    assert_documented("Mission trace", &[standard, active]);
}

#[test]
fn every_field_of_the_mrclam_reports_is_documented() {
    let data = root().join("fixtures/mrclam/dataset6-excerpt");
    let data = data.to_str().unwrap();
    let run = write_json(&excerpt_run::short_run(data, &["--json", "r.json"]), "r.json");
    let names: Vec<&str> =
        run["summaries"].as_array().unwrap().iter().map(|s| s["estimator"].as_str().unwrap()).collect();
    assert!(names.contains(&"dr"), "the JSON names an estimator as the command line does: {names:?}");
    assert_documented("Recorded-data report", &[run]);
    let rel = write_json(&["mrclam", "reliability", "--data", data, "--json", "rel.json"], "rel.json");
    assert_documented("Reliability diagram", &[rel]);
}
