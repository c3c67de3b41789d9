//! Every command the documentation shows works: a documented command can
//! never break again without this test failing.
//!
//! The commands are extracted (tests/it/support/doc_commands.rs) from README.md
//! and docs/*.md — fenced shell blocks, inline code spans in prose and table
//! cells — and from the `--help` of `naps` and of every subcommand. Then:
//!
//! 1. **Every `naps …` line parses** with the binary's real clap `Command`
//!    (`naps_cli::command().try_get_matches_from`), no process started. A
//!    synopsis (`naps run [--missions N] [--ni monte_carlo|grid|exact]`) is
//!    parsed without its `[optional]` parts and with all of them, once per
//!    alternative; its placeholders (`N`, `FILE`, `K/N`, …) are replaced by
//!    values of their kind from [`sample`] — an unknown placeholder fails, so
//!    a new one is a conscious addition. A bare mention (`naps sweep`,
//!    `naps mrclam run` in prose) must name a real subcommand.
//! 2. **The cheap ones run end to end** against the real binary (snapbox),
//!    in one scratch directory and in documented order, and must exit 0; a
//!    `> FILE` redirection is honoured. The overrides, and only these: `naps
//!    run` gets `--missions 5` (the documented n takes seconds to minutes),
//!    `naps ablate` gets `--missions 1 --measure baseline`,
//!    `naps sweep` gets `--missions 2` per shard instead of `--quick` or its
//!    n (a sweep at its quick n takes tens of seconds). A line that differs
//!    from one already run only in its `--out DIR` is not flown again.
//!    Parse-checked only,
//!    with the reason printed: synopses and lines with placeholders (not
//!    runnable as written), lines with shell variables (Slurm job templates),
//!    and `naps merge` (it needs every shard of a finished sweep;
//!    tests/it/cli_sweep.rs merges real shards end to end).
//! 3. **`cargo …` lines name real things**: `-p PACKAGE` a workspace package,
//!    `--path DIR` a package directory, `--example`/`--bench` a file of that
//!    package. `cargo xtask …` lines are parsed by xtask's own parsers in
//!    xtask's test (`xtask/src/doc_commands.rs`).
//!
//! About a minute on 2 cores in the test profile, nearly all of it the end-to-end runs (65 s
//! before the `--out` rule above, on the idle machine).
#![allow(clippy::unwrap_used)]

#[path = "support/doc_commands.rs"]
mod extract;

use extract::{DocCommand, Program, doc_files, help_commands, markdown_commands};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// Every documented command: the Markdown files', then the help texts'.
fn documented() -> Vec<DocCommand> {
    let root = root();
    let mut all = Vec::new();
    for file in doc_files(&root) {
        let text = std::fs::read_to_string(&file).unwrap();
        let name = file.strip_prefix(&root).unwrap().display().to_string();
        all.extend(markdown_commands(&name, &text));
    }
    let mut top = naps_cli::command();
    all.extend(help_commands("naps --help", &top.render_long_help().to_string()));
    for sub in naps_cli::command().get_subcommands_mut() {
        let name = format!("naps {} --help", sub.get_name());
        all.extend(help_commands(&name, &sub.render_long_help().to_string()));
    }
    all
}

/// The subcommands of `naps`.
/// Every subcommand path: `sweep`, `mrclam`, `mrclam run`, …
fn subcommands() -> Vec<String> {
    fn walk(cmd: &clap::Command, prefix: &str, out: &mut Vec<String>) {
        for s in cmd.get_subcommands() {
            let path = if prefix.is_empty() { s.get_name().to_string() } else { format!("{prefix} {}", s.get_name()) };
            walk(s, &path, out);
            out.push(path);
        }
    }
    let mut out = Vec::new();
    walk(&naps_cli::command(), "", &mut out);
    out
}

/// Whether `word` is a placeholder of a synopsis (`N`, `OUT.json`, `K/N`, `DIR…`, `<command>`).
fn is_placeholder(word: &str) -> bool {
    word.contains('…')
        || word.contains("...")
        || word.starts_with('<')
        || word == "i,j"
        || (word.starts_with(|c: char| c.is_ascii_uppercase())
            && word.chars().all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || "_,/.-json".contains(c)))
}

/// A value of the kind a placeholder stands for, by the flag before it (or
/// the subcommand, for a positional). `None`: unknown — add it here.
fn sample(sub: &str, flag: Option<&str>, word: &str) -> Option<&'static str> {
    Some(match (flag, word.trim_end_matches('…')) {
        (Some("--missions" | "-n"), _) => "5",
        (Some("--seed"), _) => "1",
        (Some("--mission"), _) => "0",
        (Some("--scorers" | "--scorer"), _) => "naps",
        (Some("--config" | "--check"), _) => "my.toml",
        (Some("--svg"), _) if sub == "mrclam" => "1",
        (Some("--svg"), _) => "out/doc.svg",
        (Some("--seeds"), _) => "2",
        (Some("--json"), _) => "out/doc.json",
        (Some("--associations"), _) => "out/doc.associations.jsonl",
        (Some("--kidnap"), _) => "1,0.3",
        (Some("--map-sigma"), _) => "0.1",
        (Some("--start-sigma"), _) => "1",
        (Some("--flight-cache"), _) => "out/flights",
        (Some("--trace"), _) => "out/trace.json",
        (Some("--html"), _) => "out/replay.html",
        (Some("--mean"), _) => "12,2",
        (Some("--cov"), _) => "1.2,0.3,0.8",
        (Some("--range"), _) => "20",
        (Some("--half-angle"), _) => "11.25",
        (Some("--method"), _) => "exact",
        (Some("--ni"), _) => "grid",
        (Some("--out"), _) => "out/doc",
        (Some("--shard"), _) => "1/2",
        (Some("--points"), _) => "0,1",
        (Some("--figure"), _) => "fig4-4",
        (Some("--measure"), _) => "baseline",
        (Some("--data"), _) => "fixtures/mrclam/dataset6-excerpt",
        (Some("--robots"), _) => "1,2",
        (None, _) if sub == "sweep" => "fixtures/figures/fig4-4.toml",
        (None, _) if sub == "ablate" => "fixtures/ablation.toml",
        (None, _) if sub == "merge" => "out/doc",
        _ => return None,
    })
}

/// `word` with the shell variables of the Slurm job lines (docs/CLUSTER.md,
/// scripts/slurm/) replaced by example values; `Err(name)` for another one.
fn shell_variables(word: &str) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = word;
    while let Some(at) = rest.find('$') {
        out.push_str(&rest[..at]);
        let after = &rest[at + 1..];
        let len = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
        let value = match &after[..len] {
            "SLURM_ARRAY_TASK_ID" | "K" => "3",
            "SHARDS" => "10",
            "OUT" => "out/cluster",
            other => return Err(other.to_string()),
        };
        out.push_str(value);
        rest = &after[len..];
    }
    out.push_str(rest);
    Ok(out)
}

/// The argument lists a documented command stands for (several for
/// `<command>`), and whether a placeholder was replaced.
fn concrete(c: &DocCommand) -> Result<(Vec<Vec<String>>, bool), String> {
    if c.args.first().is_some_and(|w| w == "<command>") {
        let lists = subcommands()
            .into_iter()
            .map(|s| [s.split(' ').map(String::from).collect::<Vec<_>>(), c.args[1..].to_vec()].concat())
            .collect();
        return Ok((lists, true));
    }
    let sub = c.args.first().cloned().unwrap_or_default();
    let mut args = Vec::new();
    let mut replaced = false;
    for (k, w) in c.args.iter().enumerate() {
        if w.contains('$') {
            args.push(
                shell_variables(w).map_err(|v| {
                    format!("{}: `{}`: shell variable ${v} is not in shell_variables()", c.origin, c.text)
                })?,
            );
            replaced = true;
        } else if k > 0 && is_placeholder(w) {
            let before = c.args[k - 1].as_str();
            let flag = before.starts_with('-').then_some(before);
            let value = sample(&sub, flag, w).ok_or_else(|| {
                format!("{}: `{}`: placeholder {w:?} after {before:?} is not in sample()", c.origin, c.text)
            })?;
            args.push(value.to_string());
            replaced = true;
        } else {
            args.push(w.clone());
        }
    }
    Ok((vec![args], replaced))
}

/// Parses `args` with the binary's clap `Command`; `--help`/`--version` count as parsed.
fn parses(args: &[String]) -> Result<(), String> {
    match naps_cli::command().try_get_matches_from(std::iter::once("naps".to_string()).chain(args.iter().cloned())) {
        Ok(_) => Ok(()),
        Err(e) if matches!(e.kind(), clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion) => {
            Ok(())
        }
        Err(e) => Err(e.to_string().lines().next().unwrap_or_default().to_string()),
    }
}

#[test]
fn every_documented_naps_command_parses() {
    let all = documented();
    let naps: Vec<&DocCommand> = all.iter().filter(|c| c.program == Program::Naps).collect();
    // The extraction is not vacuous: the lines that matter most are found.
    for (origin, line) in [
        ("README.md:4", "naps run"),
        ("naps ni --help", "naps ni --mean 12,2 --cov 1.2,0.3,0.8 --half-angle 5"),
        ("README.md", "naps world --seed 1 --svg docs/world.svg"),
        ("naps config --help", "naps config --print"),
    ] {
        assert!(
            naps.iter().any(|c| c.origin.starts_with(origin) && c.display() == line),
            "`{line}` ({origin}) was not extracted; found {} naps commands",
            naps.len()
        );
    }
    assert!(naps.len() > 60, "only {} naps commands found", naps.len());
    let subs = subcommands();
    let mut failures = Vec::new();
    for c in &naps {
        let (lists, _) = match concrete(c) {
            Ok(x) => x,
            Err(e) => {
                failures.push(e);
                continue;
            }
        };
        for args in lists {
            if let Err(e) = parses(&args) {
                // A bare mention in prose (`naps sweep` keeps …, `naps mrclam run`
                // flies …) names a subcommand.
                let mention = !c.synopsis && subs.contains(&args.join(" "));
                if !mention {
                    failures.push(format!("{}: `{}` → naps {}: {e}", c.origin, c.text, args.join(" ")));
                }
            }
        }
    }
    assert!(failures.is_empty(), "documented commands that do not parse:\n{}", failures.join("\n"));
}

/// How a parsed command is checked further.
enum Plan {
    Run(Vec<String>, Option<String>, Option<&'static str>),
    ParseOnly(&'static str),
}

fn plan(c: &DocCommand) -> Plan {
    let Ok((lists, replaced)) = concrete(c) else { return Plan::ParseOnly("an unknown placeholder (fails above)") };
    if c.args.iter().any(|w| w.contains('$')) {
        return Plan::ParseOnly("a Slurm job line: its shell variables are set by the job");
    }
    if c.synopsis || replaced {
        return Plan::ParseOnly("a synopsis or a line with placeholders: not runnable as written");
    }
    let mut args = lists.into_iter().next().unwrap_or_default();
    if args.iter().any(|w| w.contains('*')) || args.first().is_some_and(|s| s == "merge") {
        return Plan::ParseOnly(
            "naps merge needs every shard of a finished sweep (tests/it/cli_sweep.rs merges real ones)",
        );
    }
    if args.first().is_some_and(|s| s == "regime") {
        return Plan::ParseOnly(
            "naps regime computes from finished sweeps' records, or (lost) flies a sweep again (naps-sweep's tests: regime from hand-built records, tests/it/lineage.rs one point flown)",
        );
    }
    if args.first().is_some_and(|s| s == "ablate") && args.iter().any(|a| a == "--replot") {
        return Plan::ParseOnly(
            "naps ablate --replot redraws a finished ablation's CSV (tests/ablation.rs of naps-experiment redraws one)",
        );
    }
    if parses(&args).is_err() {
        return Plan::ParseOnly(if args.len() == 1 {
            "a mention of a subcommand in prose (`naps sweep` keeps …)"
        } else {
            "it does not parse: every_documented_naps_command_parses reports it"
        });
    }
    let note = match args.first().map(String::as_str) {
        Some("run") => {
            set_flag(&mut args, &["--missions", "-n"], "5", &[]);
            Some("--missions 5")
        }
        Some("ablate") => {
            set_flag(&mut args, &["--missions", "-n"], "1", &[]);
            set_flag(&mut args, &["--measure"], "baseline", &[]);
            Some("--missions 1 --measure baseline")
        }
        Some("sweep") => {
            let shards = flag_value(&args, "--shard").and_then(|s| s.split_once('/')?.1.parse::<u64>().ok());
            let n = (2 * shards.unwrap_or(1)).to_string();
            set_flag(&mut args, &["--missions", "-n"], &n, &["--quick"]);
            Some("--missions 2 per shard")
        }
        _ => None,
    };
    Plan::Run(args, c.stdout_to.clone(), note)
}

/// `args` without `--out DIR`.
fn without_out(args: &[String]) -> Vec<String> {
    let mut out = Vec::with_capacity(args.len());
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--out" {
            it.next();
        } else {
            out.push(a.clone());
        }
    }
    out
}

fn flag_value<'a>(args: &'a [String], flag: &str) -> Option<&'a str> {
    args.iter().position(|a| a == flag).and_then(|k| args.get(k + 1)).map(String::as_str)
}

/// Sets the value of the first of `flags` (adding it if absent) and removes `drop`.
fn set_flag(args: &mut Vec<String>, flags: &[&str], value: &str, drop: &[&str]) {
    args.retain(|a| !drop.contains(&a.as_str()));
    match args.iter().position(|a| flags.contains(&a.as_str())) {
        Some(k) if k + 1 < args.len() => args[k + 1] = value.to_string(),
        _ => args.extend([flags[0].to_string(), value.to_string()]),
    }
}

/// The scratch directory of the end-to-end runs: the sweep files, `docs/`
/// and `out/` for outputs, and `my.toml` as `naps config --help` writes it.
fn scratch() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("doc_commands");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("fixtures/figures")).unwrap();
    for sub in ["docs", "out"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    for entry in std::fs::read_dir(root().join("fixtures/figures")).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join("fixtures/figures").join(path.file_name().unwrap())).unwrap();
    }
    // Every ablation file (fixtures/ablation*.toml).
    for entry in std::fs::read_dir(root().join("fixtures")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("ablation") && name.ends_with(".toml") {
            std::fs::copy(&path, dir.join("fixtures").join(&name)).unwrap();
        }
    }
    for sub in [
        "fixtures/profiles",
        "fixtures/scenarios",
        "fixtures/sweeps",
        "fixtures/comparisons",
        "fixtures/active",
        "fixtures/regime",
    ] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
        for entry in std::fs::read_dir(root().join(sub)).unwrap() {
            let path = entry.unwrap().path();
            std::fs::copy(&path, dir.join(sub).join(path.file_name().unwrap())).unwrap();
        }
    }
    let excerpt = "fixtures/mrclam/dataset6-excerpt";
    std::fs::create_dir_all(dir.join(excerpt)).unwrap();
    for entry in std::fs::read_dir(root().join(excerpt)).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join(excerpt).join(path.file_name().unwrap())).unwrap();
    }
    std::fs::write(dir.join("my.toml"), "[world]\nvisibility = 0.5\n").unwrap();
    dir
}

/// One command line to run, with every place that documents it.
struct Run {
    /// The index of its first documentation, for the order of the runs.
    first: usize,
    origins: Vec<String>,
    stdout_to: Option<String>,
    note: Option<&'static str>,
}

#[test]
fn cheap_documented_naps_commands_run() {
    let dir = scratch();
    let mut runs: BTreeMap<Vec<String>, Run> = BTreeMap::new();
    let mut parse_only: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for (k, c) in documented().iter().filter(|c| c.program == Program::Naps).enumerate() {
        match plan(c) {
            Plan::Run(args, stdout_to, note) => {
                let run = runs.entry(args).or_insert_with(|| Run { first: k, origins: Vec::new(), stdout_to, note });
                run.origins.push(c.origin.clone());
            }
            Plan::ParseOnly(why) => parse_only.entry(why).or_default().push(format!("{} `{}`", c.origin, c.text)),
        }
    }
    for (why, list) in &parse_only {
        eprintln!("parse-checked only, {why}:\n  {}", list.join("\n  "));
    }
    // In documented order: `naps config --print > my.toml` before the lines that read it.
    let mut ordered: Vec<(Vec<String>, Run)> = runs.into_iter().collect();
    ordered.sort_by_key(|(_, run)| run.first);
    assert!(ordered.len() >= 15, "only {} runnable commands", ordered.len());
    // A command that differs from one already run only in its output directory flies the same
    // missions through the same code into another directory: it is parse-checked (above), not
    // flown again (the seven documented `naps ablate … --out DIR` lines were half of this test).
    let mut flown: BTreeMap<Vec<String>, Vec<String>> = BTreeMap::new();
    for (args, run) in &ordered {
        if run.stdout_to.is_none() {
            let mut same = without_out(args);
            same.sort();
            if let Some(first) = flown.get(&same) {
                eprintln!(
                    "not flown again: naps {} (the run of naps {} but for --out)",
                    args.join(" "),
                    first.join(" ")
                );
                continue;
            }
            flown.insert(same, args.clone());
        }
        let started = std::time::Instant::now();
        let assert = snapbox::cmd::Command::new(env!("CARGO_BIN_EXE_naps"))
            .args(args)
            .current_dir(&dir)
            .env("RAYON_NUM_THREADS", "2")
            .assert();
        let out = assert.get_output();
        assert!(
            out.status.success(),
            "naps {} (from {}{}) exited {:?}:\n{}",
            args.join(" "),
            run.origins.join(", "),
            run.note.map(|n| format!(", with {n}")).unwrap_or_default(),
            out.status.code(),
            String::from_utf8_lossy(&out.stderr)
        );
        if let Some(file) = &run.stdout_to {
            std::fs::write(dir.join(file), &out.stdout).unwrap();
        }
        eprintln!("ran naps {} in {:.2} s", args.join(" "), started.elapsed().as_secs_f64());
    }
    // The README's picture is what its documented command draws.
    let drawn = std::fs::read(dir.join("docs/world.svg")).expect("naps world --svg docs/world.svg ran");
    assert!(
        drawn == std::fs::read(root().join("docs/world.svg")).unwrap(),
        "docs/world.svg is stale: rerun its command"
    );
}

/// The workspace's packages: name → directory.
fn packages() -> BTreeMap<String, PathBuf> {
    let root = root();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root.join("crates")).unwrap().map(|e| e.unwrap().path()).collect();
    dirs.push(root.join("xtask"));
    let mut out = BTreeMap::new();
    for dir in dirs {
        let Ok(text) = std::fs::read_to_string(dir.join("Cargo.toml")) else { continue };
        let name = text.lines().find_map(|l| l.strip_prefix("name = ")).map(|n| n.trim_matches('"').to_string());
        out.insert(name.unwrap(), dir);
    }
    out
}

#[test]
fn documented_cargo_commands_name_real_packages_and_targets() {
    let packages = packages();
    assert!(packages.contains_key("naps-cli") && packages.contains_key("naps"), "{packages:?}");
    let root = root();
    let cargo: Vec<DocCommand> = documented().into_iter().filter(|c| c.program == Program::Cargo).collect();
    assert!(cargo.iter().any(|c| c.display() == "cargo test --workspace"), "README's test command not extracted");
    let mut failures = Vec::new();
    for c in &cargo {
        let a = &c.args;
        let value = |flag: &str| a.iter().position(|w| w == flag).and_then(|k| a.get(k + 1));
        let package = value("-p").or_else(|| value("--package")).filter(|p| !is_placeholder(p));
        if let Some(p) = package
            && !packages.contains_key(p)
        {
            failures.push(format!("{}: `{}`: no package {p}", c.origin, c.text));
        }
        if let Some(path) = value("--path")
            && !root.join(path).join("Cargo.toml").exists()
        {
            failures.push(format!("{}: `{}`: no package at {path}", c.origin, c.text));
        }
        // `cargo run -p P` / `cargo install --path D` need a binary there.
        let runs_binary =
            matches!(a.first().map(String::as_str), Some("run" | "install")) && value("--example").is_none();
        let target = package.and_then(|p| packages.get(p)).cloned().or_else(|| value("--path").map(|p| root.join(p)));
        if runs_binary && let Some(dir) = &target {
            let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap_or_default();
            if !dir.join("src/main.rs").exists() && !manifest.contains("[[bin]]") {
                failures.push(format!("{}: `{}`: {} has no binary", c.origin, c.text, dir.display()));
            }
        }
        for (flag, dir) in [("--example", "examples"), ("--bench", "benches")] {
            if let (Some(target), Some(pdir)) = (value(flag), package.and_then(|p| packages.get(p))) {
                let exists =
                    pdir.join(dir).join(format!("{target}.rs")).exists() || pdir.join(dir).join(target).is_dir();
                if !exists {
                    failures.push(format!("{}: `{}`: {} has no {flag} {target}", c.origin, c.text, package.unwrap()));
                }
            }
        }
    }
    assert!(failures.is_empty(), "documented cargo commands naming what does not exist:\n{}", failures.join("\n"));
}
