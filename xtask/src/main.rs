//! `cargo xtask` — the project's own automation (rust-analyzer style: a plain
//! binary in the workspace, few dependencies, run with `cargo xtask <task>`).
//!
//! Each task lives in its own module; tasks that fly missions drive the
//! release `naps` binary (built on demand), so xtask itself needs one small
//! dependency beyond the standard library: `ctrlc`, to outlive a Ctrl-C long
//! enough to say how to resume.

use std::process::ExitCode;

mod bench;
#[cfg(test)]
mod doc_commands;
/// The documentation's command lines, shared with naps-cli's test.
#[cfg(test)]
#[path = "../../crates/cli/tests/it/support/doc_commands.rs"]
mod doc_extract;
/// The names in a sweep's output directory (naps-sweep's one copy; xtask
/// depends on no NAPS crate, so it compiles the dependency-free file).
#[allow(dead_code)]
#[path = "../../crates/sweep/src/layout.rs"]
mod layout;
mod package;
mod reproduce;
mod stress;
mod util;

pub(crate) const HELP: &str = "\
cargo xtask — NAPS project automation

USAGE:
    cargo xtask <TASK> [OPTIONS]

TASKS:
    reproduce   Regenerate every figure dataset of the thesis (CSV, SVG, manifest).
    bench       Missions per second per scorer, and the projected full reproduction time.
    stress      Many random-seed and extreme-config missions; counts every diagnostic.
    package     `cargo package` every publishable crate (verified), then build examples/standalone.
    standalone  Build and run examples/standalone, a user of naps-geometry, naps-ekf, naps-negative-info.
    help        Print this help.

Run `cargo xtask <TASK> --help` for a task's options.
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let rest = args.get(1..).unwrap_or(&[]).to_vec();
    let result = match args.first().map(String::as_str) {
        None | Some("help" | "--help" | "-h") => {
            print!("{HELP}");
            return ExitCode::SUCCESS;
        }
        Some("reproduce") => reproduce::main(&rest),
        Some("bench") => bench::main(&rest),
        Some("stress") => stress::main(&rest),
        Some("package") => package::main(&rest),
        Some("standalone") => package::standalone_main(&rest),
        Some(other) => {
            eprintln!("error: unknown task '{other}'\n\n{HELP}");
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}
