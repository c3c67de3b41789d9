//! Every `cargo xtask …` line of README.md, docs/*.md and of xtask's own
//! help texts parses with the task's own parser (`reproduce::parse`,
//! `bench::parse`, `stress::parse`, `package::parse`): a documented task or flag that is
//! renamed or removed fails here. Nothing is run — the tasks take minutes.
//! The `naps …` lines are checked, and the cheap ones run, by
//! crates/cli/tests/it/doc_commands.rs; both use the extractor
//! crates/cli/tests/it/support/doc_commands.rs.
#![allow(clippy::unwrap_used)]

use crate::doc_extract::{DocCommand, Program, doc_files, help_commands, markdown_commands};
use crate::util::{Failure, workspace_root};

/// A value for a placeholder (`N`, `FILE`, `PREFIX…`) after `flag`.
fn sample(flag: &str) -> &'static str {
    match flag {
        "--out" | "--timings" | "--save-timings" => "out/x",
        "--figure" => "4-4",
        "--scorers" => "pos,naps",
        _ => "5",
    }
}

fn is_placeholder(word: &str) -> bool {
    word.contains('…') || (word.starts_with(|c: char| c.is_ascii_uppercase()) && !word.contains(char::is_lowercase))
}

/// The tasks, for a usage line's `<TASK>`.
const TASKS: [&str; 6] = ["help", "reproduce", "bench", "stress", "package", "standalone"];

/// Parses one documented command line with the task's parser (a usage
/// line's `<TASK>` once per task, its `[OPTIONS]` as none).
fn parse(c: &DocCommand) -> Result<(), String> {
    if c.args.first().is_some_and(|w| w == "<TASK>") {
        for task in TASKS {
            let args = std::iter::once(task.to_string()).chain(c.args[1..].iter().cloned()).collect();
            parse(&DocCommand { args, ..c.clone() })?;
        }
        return Ok(());
    }
    let mut args: Vec<String> = Vec::new();
    for (k, w) in c.args.iter().enumerate() {
        if w == "OPTIONS" {
            continue;
        }
        if k > 0 && is_placeholder(w) {
            args.push(sample(&c.args[k - 1]).to_string());
        } else {
            args.push(w.clone());
        }
    }
    let rest = args.get(1..).unwrap_or(&[]);
    let parsed: Result<(), Failure> = match args.first().map(String::as_str) {
        None | Some("help" | "--help" | "-h") => Ok(()),
        Some("reproduce") => crate::reproduce::parse(rest).map(drop),
        Some("bench") => crate::bench::parse(rest).map(drop),
        Some("stress") => crate::stress::parse(rest).map(drop),
        Some("package") => crate::package::parse(rest).map(drop),
        Some("standalone") => crate::package::parse_standalone(rest).map(drop),
        Some(other) => Err(Failure::usage(format!("unknown task '{other}'"))),
    };
    parsed.map_err(|e| e.message.lines().next().unwrap_or_default().to_string())
}

#[test]
fn every_documented_xtask_command_parses() {
    let root = workspace_root();
    let mut all = Vec::new();
    for file in doc_files(&root) {
        let name = file.strip_prefix(&root).unwrap().display().to_string();
        all.extend(markdown_commands(&name, &std::fs::read_to_string(&file).unwrap()));
    }
    for (name, help) in [
        ("cargo xtask --help", crate::HELP),
        ("cargo xtask reproduce --help", crate::reproduce::HELP),
        ("cargo xtask bench --help", crate::bench::HELP),
        ("cargo xtask stress --help", crate::stress::HELP),
        ("cargo xtask package --help", crate::package::HELP),
    ] {
        all.extend(help_commands(name, help));
    }
    let xtask: Vec<&DocCommand> = all.iter().filter(|c| c.program == Program::Xtask).collect();
    for line in ["cargo xtask reproduce --quick --out docs/figures", "cargo xtask reproduce --out out/reproduce"] {
        assert!(xtask.iter().any(|c| c.display() == line), "`{line}` was not extracted");
    }
    assert!(xtask.len() >= 15, "only {} cargo xtask commands found", xtask.len());
    let failures: Vec<String> = xtask
        .iter()
        .filter_map(|c| parse(c).err().map(|e| format!("{}: `{}` → {}: {e}", c.origin, c.text, c.display())))
        .collect();
    assert!(failures.is_empty(), "documented cargo xtask commands that do not parse:\n{}", failures.join("\n"));
}

#[test]
fn a_renamed_flag_is_caught() {
    // The check can fail: a flag no task knows, and a task that does not exist.
    let bad = |args: &[&str]| DocCommand {
        origin: "test".into(),
        program: Program::Xtask,
        args: args.iter().map(ToString::to_string).collect(),
        stdout_to: None,
        synopsis: false,
        text: args.join(" "),
    };
    assert!(parse(&bad(&["reproduce", "--quik"])).is_err());
    assert!(parse(&bad(&["bench", "--missions", "0"])).is_err());
    assert!(parse(&bad(&["stress", "--scorers", "bogus"])).is_err());
    assert!(parse(&bad(&["reproduce-all"])).is_err());
    assert!(parse(&bad(&["package", "--no-verfy"])).is_err());
    assert!(parse(&bad(&["standalone", "--quick"])).is_err());
    assert!(parse(&bad(&["package", "--no-verify", "--skip-standalone"])).is_ok());
    assert!(parse(&bad(&["reproduce", "--quick", "--figure", "4-4"])).is_ok());
}
