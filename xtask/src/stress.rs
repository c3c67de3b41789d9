//! `cargo xtask stress` — many random-seed baseline missions and many
//! missions with extreme but valid configurations; checks that every number
//! of every mission record is finite and counts every diagnostic of the tree.
//!
//! xtask uses only the standard library, so the mission loop lives in the
//! example `crates/devsupport/examples/stress.rs` (rayon-parallel); this task
//! builds it in release mode, runs it with the options given, streams its
//! report, and passes on its verdict (exit code 1 when any mission panicked,
//! failed or produced a non-finite number).

use crate::util::Failure;
use std::process::Command;
use std::time::Instant;

pub(crate) const HELP: &str = "\
cargo xtask stress — random-seed and extreme-configuration missions; counts every diagnostic

USAGE:
    cargo xtask stress [OPTIONS]

OPTIONS:
    --missions N       Baseline missions with random seeds (default 100000)
    --extreme N        Missions with a random extreme but valid configuration each (default 10000)
    --seed S           Master seed (default 1)
    --scorers LIST     Comma-separated scorers flown on every mission (default pos,naps)
    --quick            Shorthand for --missions 2000 --extreme 200
    --print-config I   Print the configuration of extreme mission I (for `naps mission --config`)
    -h, --help         Print this help

Checks: no panic, no mission error, every number of every record finite; for the extreme
missions also every pose, covariance (symmetric, non-negative variances) and score of the
replay. Reports per scorer the successes, how missions ended (arrived, budget, extinct), the
most hypotheses alive, every diagnostic counter of the tree summed, and the wall time.
The defaults fly 110 000 missions per scorer: tens of minutes on two cores (docs/PERFORMANCE.md
gives the measured cost of a baseline mission).
";

/// The arguments of the `stress` example, or `None` after printing the help.
pub(crate) fn parse(args: &[String]) -> Result<Option<Vec<String>>, Failure> {
    let mut forwarded: Vec<String> = Vec::new();
    let (mut missions, mut extreme) = ("100000".to_string(), "10000".to_string());
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().cloned().ok_or_else(|| Failure::usage(format!("{a} needs a value")));
        match a.as_str() {
            "-h" | "--help" => {
                print!("{HELP}");
                return Ok(None);
            }
            "--missions" => missions = number(a, value()?)?,
            "--extreme" => extreme = number(a, value()?)?,
            "--quick" => (missions, extreme) = ("2000".into(), "200".into()),
            "--seed" | "--print-config" => {
                let v = number(a, value()?)?;
                forwarded.extend([a.clone(), v]);
            }
            "--scorers" => {
                let v = value()?;
                if v.split(',').any(|s| !matches!(s, "pos" | "naps" | "ums")) {
                    return Err(Failure::usage(format!("--scorers {v}: name pos, naps or ums, comma-separated")));
                }
                forwarded.extend([a.clone(), v]);
            }
            other => return Err(Failure::usage(format!("unknown option '{other}'\n\n{HELP}"))),
        }
    }
    forwarded.extend(["--missions".to_string(), missions, "--extreme".to_string(), extreme]);
    Ok(Some(forwarded))
}

/// Runs the task.
pub fn main(args: &[String]) -> Result<(), Failure> {
    let Some(forwarded) = parse(args)? else { return Ok(()) };
    let root = crate::util::workspace_root();
    let started = Instant::now();
    // The build first, with cargo's own progress on stderr: on a fresh
    // checkout it takes minutes, and `run --quiet` alone showed nothing.
    eprintln!("stress: building the release stress example (minutes the first time) …");
    let built = Command::new(crate::util::cargo())
        .args(["build", "--release", "-p", "naps-experiment", "--example", "stress"])
        .current_dir(&root)
        .status()
        .map_err(|e| Failure::runtime(format!("cannot run cargo: {e}")))?;
    if !built.success() {
        return Err(Failure::runtime(format!("stress: the example failed to build ({built})")));
    }
    eprintln!("stress: built after {:.0} s; flying", started.elapsed().as_secs_f64());
    let status = Command::new(crate::util::cargo())
        .args(["run", "--quiet", "--release", "-p", "naps-devsupport", "--example", "stress", "--"])
        .args(&forwarded)
        .current_dir(&root)
        .status()
        .map_err(|e| Failure::runtime(format!("cannot run cargo: {e}")))?;
    let wall = started.elapsed().as_secs_f64();
    match status.code() {
        Some(0) => {
            eprintln!("stress: done in {wall:.0} s (build included)");
            Ok(())
        }
        Some(1) => Err(Failure::runtime("stress: problems found (see the report above)")),
        Some(2) => Err(Failure::usage("stress: the example refused its options")),
        _ => Err(Failure::runtime(format!("stress: the example failed to build or run ({status})"))),
    }
}

/// A non-negative integer option, checked here so that a typo is a usage error.
fn number(flag: &str, v: String) -> Result<String, Failure> {
    match v.parse::<u64>() {
        Ok(_) => Ok(v),
        Err(_) => Err(Failure::usage(format!("{flag} = {v}: not a non-negative integer"))),
    }
}
