//! Malformed and hostile configurations through the real binary: every file
//! of `fixtures/bad-configs/` is refused by `naps config --check` and by
//! `naps run --config`, with exit code 2, its expected message, and no panic.
//!
//! Each corpus file opens with one or more lines `# expect: FRAGMENT`; every
//! fragment must appear on stderr. (The lines are comments, so they do not
//! change what the file means; the bytes after them are the test case, which
//! may be anything, including binary.) Inputs too big for the corpus — a
//! hundred thousand levels of nesting, a file beyond the size limit — are
//! generated here.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn naps(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_naps")).args(args).output().expect("the naps binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/bad-configs")
}

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("naps-bad-configs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The `# expect:` fragments at the top of a corpus file.
fn expectations(bytes: &[u8]) -> Vec<String> {
    bytes
        .split(|&b| b == b'\n')
        .map_while(|line| line.strip_prefix(b"# expect: ".as_slice()))
        .map(|f| String::from_utf8_lossy(f).into_owned())
        .collect()
}

/// What is wrong with a refusal: not exit code 2, a fragment missing, a
/// panic, a control character or an unbounded message on stderr.
fn refusal_problems(what: &str, o: &Output, fragments: &[String]) -> Vec<String> {
    let err = stderr(o);
    let mut problems = Vec::new();
    if o.status.code() != Some(2) {
        problems.push(format!("{what}: exit code {:?}, expected 2; stderr: {err}", o.status.code()));
    }
    for f in fragments {
        if !err.contains(f.as_str()) {
            problems.push(format!("{what}: stderr lacks '{f}': {err}"));
        }
    }
    if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
        problems.push(format!("{what}: panicked: {err}"));
    }
    if err.chars().any(|c| c.is_control() && c != '\n') {
        problems.push(format!("{what}: control characters on stderr: {err:?}"));
    }
    if err.len() > 4096 {
        problems.push(format!("{what}: {} bytes on stderr", err.len()));
    }
    if !o.stdout.is_empty() {
        problems.push(format!("{what}: wrote to stdout: {}", String::from_utf8_lossy(&o.stdout)));
    }
    if !err.starts_with("error: ") {
        problems.push(format!("{what}: stderr does not start with 'error: ': {err}"));
    }
    problems
}

/// Both commands that read a configuration refuse `path`.
fn refused_everywhere(path: &Path, fragments: &[String]) -> Vec<String> {
    let p = path.to_str().unwrap();
    let name = path.file_name().unwrap().to_string_lossy();
    let mut problems = refusal_problems(&format!("config --check {name}"), &naps(&["config", "--check", p]), fragments);
    let run = naps(&["run", "--config", p, "-n", "1", "--scorers", "pos"]);
    problems.extend(refusal_problems(&format!("run --config {name}"), &run, fragments));
    problems
}

#[test]
fn every_corpus_file_is_refused_with_its_message() {
    let mut files: Vec<PathBuf> =
        std::fs::read_dir(corpus_dir()).unwrap().map(|e| e.unwrap().path()).filter(|p| p.is_file()).collect();
    files.sort();
    assert!(files.len() >= 60, "the corpus has {} files", files.len());
    let mut problems = Vec::new();
    for path in &files {
        let bytes = std::fs::read(path).unwrap();
        let fragments = expectations(&bytes);
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if fragments.is_empty() {
            problems.push(format!("{name}: no '# expect: ' line"));
            continue;
        }
        assert!(name.ends_with(".toml"), "{name}");
        problems.extend(refused_everywhere(path, &fragments));
    }
    assert!(problems.is_empty(), "{} problems:\n{}", problems.len(), problems.join("\n"));
}

#[test]
fn the_corpus_covers_every_kind_of_error() {
    let mut all = String::new();
    for e in std::fs::read_dir(corpus_dir()).unwrap() {
        all.push_str(&expectations(&std::fs::read(e.unwrap().path()).unwrap()).join("\n"));
        all.push('\n');
    }
    for kind in [
        "TOML parse error",
        "not UTF-8 text",
        "nested more than 32 deep",
        "cannot recurse further",
        "unknown key",
        "unknown variant",
        "invalid type",
        "invalid length",
        "invalid value",
        "duplicate key",
        "= NaN:",
        "= inf:",
        "= -inf:",
        "= -0:",
        "= 1e308:",
        "overflowed",
        "world.target = ",
        "max_hypotheses = 0",
        "half_angle_deg = 180",
        "GiB of covariance",
        "waypoints",
        "survey path",
        "scan-count grid",
    ] {
        assert!(all.contains(kind), "no corpus file expects '{kind}'");
    }
}

#[test]
fn an_empty_file_is_the_baseline() {
    let dir = scratch("empty");
    let empty = dir.join("empty.toml");
    std::fs::write(&empty, "").unwrap();
    let o = naps(&["config", "--check", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "ok");
    let o = naps(&["config", "--print", "--config", empty.to_str().unwrap()]);
    assert_eq!(String::from_utf8_lossy(&o.stdout), naps_scenario::Config::baseline().to_toml_string());
    let o = naps(&["run", "--config", empty.to_str().unwrap(), "-n", "1", "--scorers", "pos"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn huge_and_endless_inputs_are_refused_quickly() {
    let dir = scratch("huge");
    let depth = 100_000;
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "arrays.toml",
            format!("a = {}{}", "[".repeat(depth), "]".repeat(depth)).into_bytes(),
            "nested more than 32 deep",
        ),
        (
            "inline.toml",
            format!("a = {}1{}", "{b = ".repeat(depth), "}".repeat(depth)).into_bytes(),
            "nested more than 32 deep",
        ),
        ("headers.toml", format!("[{}]\n", vec!["a"; 10_000].join(".")).into_bytes(), "cannot recurse further"),
        ("dotted.toml", format!("{} = 1\n", vec!["a"; depth].join(".")).into_bytes(), "cannot recurse further"),
        (
            "long-line.toml",
            format!("[world]\nrows = {}\n", "9".repeat(200_000)).into_bytes(),
            "TOML parse error at line 2, column 8",
        ),
        ("big.toml", vec![b'#'; 2 << 20], "the configuration is 2097152 bytes; at most 1048576 are accepted"),
    ];
    let mut problems = Vec::new();
    for (name, bytes, fragment) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        problems.extend(refused_everywhere(&path, &[fragment.to_string()]));
    }
    if Path::new("/dev/zero").exists() {
        problems.extend(refused_everywhere(Path::new("/dev/zero"), &["at most 1048576 are accepted".to_string()]));
    }
    problems.extend(refused_everywhere(&dir, &["cannot read config file".to_string()]));
    problems.extend(refused_everywhere(&dir.join("missing.toml"), &["No such file or directory".to_string()]));
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(problems.is_empty(), "{} problems:\n{}", problems.len(), problems.join("\n"));
}

#[test]
fn a_fixed_target_reaches_the_world_and_the_mission() {
    let dir = scratch("target");
    let path = dir.join("target.toml");
    std::fs::write(&path, "[world]\ntarget = 10\n").unwrap();
    let p = path.to_str().unwrap();
    let o = naps(&["world", "--config", p, "--seed", "3", "--mission", "4"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("feature 10 (row 2, column 2)"), "{text}");
    let o = naps(&["run", "--config", p, "-n", "2", "--scorers", "pos,naps"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = naps(&["config", "--print", "--config", p]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("\ntarget = 10\n"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn exit_codes_are_documented_in_the_help() {
    let o = naps(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("Exit codes: 0 success, 1 runtime failure, 2 usage or configuration error"), "{text}");
    assert!(text.contains("130 interrupted by Ctrl-C or SIGTERM"), "{text}");
    let o = naps(&["run", "--missions", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = naps(&["run", "--no-such-flag"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}
