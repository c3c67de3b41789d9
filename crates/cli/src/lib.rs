//! # naps-cli — the `naps` command line
//!
//! The binary `naps` is a thin front end over the library crates: each
//! subcommand parses its arguments, calls one library function
//! (`naps_experiment::run::fly_missions`, `naps_sweep::Sweep::run_resumable`,
//! `naps_negative_info::exact::Exact`, …), prints the result and maps every
//! failure to one of four exit codes — 0 success, 1 runtime failure, 2 usage
//! or configuration error, 130 interrupted (Ctrl-C or SIGTERM; finished work
//! is kept). The codes and messages are documented in docs/CLI.md.
//!
//! It lives in its own package so that the facade `naps` stays a library:
//! the command line's own dependencies — clap, indicatif (progress bars),
//! ctrlc (interrupts) and mimalloc (the binary's allocator) — are compiled
//! only by whoever builds the tool, never by a crate that depends on `naps`.
//! `tests/it/facade_deps.rs` keeps it that way.
//!
//! The library target exists for the tests: [`command`] is the real
//! `clap::Command` of the binary, so that `tests/it/doc_commands.rs` can parse
//! every command line the documentation shows without starting a process.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod ablate;
mod common;
mod config_cmd;
mod merge;
mod mission;
mod mrclam;
mod ni;
mod regime;
mod run;
mod sweep;
mod world;

// Defined in common.rs; re-exported so that every subcommand's `super::Failure` still names it.
pub(crate) use common::Failure;

/// The README (its code blocks are shell commands: nothing to compile).
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

const AFTER_HELP: &str = "\
Exit codes: 0 success, 1 runtime failure, 2 usage or configuration error (the message names
the field, its value and the rule), 130 interrupted by Ctrl-C or SIGTERM (`naps sweep` and
`naps ablate` keep every finished point or cell and print how to resume).

With no --config, every command uses the embedded Table 4.1 baseline of the thesis
(print it with `naps config --print`).";

/// NAPS — negative and positive scoring for multi-hypothesis SLAM.
///
/// Simulates the thesis' AUV re-acquiring a mine in a regular field with a tree
/// of data-association hypotheses, ranked by positive-only scoring (POS), by NAPS
/// (which adds the evidence of features predicted in view but not seen), or by UMS.
#[derive(Debug, Parser)]
#[command(name = "naps", version, about, long_about, after_help = AFTER_HELP)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run paired Monte Carlo missions per scorer and compare them (the main job).
    Run(run::Args),
    /// Fly one mission and replay it (summary, SVG picture, JSON trace, interactive HTML replay).
    Mission(mission::Args),
    /// Compute P_f and the NI term of one feature Gaussian by hand.
    Ni(ni::Args),
    /// Sample one world and print its summary; optionally draw Figure 4-1 as SVG.
    World(world::Args),
    /// Print or check a configuration.
    Config(config_cmd::Args),
    /// Run one figure's parameter sweep (paired missions per point and series; CSV, SVG).
    Sweep(sweep::Args),
    /// Combine the shards of sweeps into the outputs of one unsharded run.
    Merge(merge::Args),
    /// Toggle modelling choices one at a time and measure what each moves (paired).
    Ablate(ablate::Args),
    /// Real data: read a UTIAS MRCLAM dataset and calibrate its camera against the ground truth.
    Mrclam(mrclam::Args),
    /// Where NI pays: regime maps, the compute-matched front and why missions fail, from sweeps' records.
    Regime(regime::Args),
}

/// The binary's `clap::Command`: every subcommand, flag and help text
/// (for tests and tools that check command lines without running them).
#[must_use]
pub fn command() -> clap::Command {
    <Cli as clap::CommandFactory>::command()
}

/// Parses the process' arguments, runs the command, maps failures to exit
/// codes (0, 1, 2 or 130; clap's own usage errors exit 2).
#[must_use]
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run::run(args),
        Command::Ablate(args) => ablate::run(args),
        Command::Mission(args) => mission::run(args),
        Command::Ni(args) => ni::run(args),
        Command::World(args) => world::run(args),
        Command::Config(args) => config_cmd::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Merge(args) => merge::run(args),
        Command::Mrclam(args) => mrclam::run(args),
        Command::Regime(args) => regime::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
