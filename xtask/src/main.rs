//! `cargo xtask` — the project's own automation (rust-analyzer style: a plain
//! binary in the workspace, few dependencies, run with `cargo xtask <task>`).

use std::process::ExitCode;

const HELP: &str = "\
cargo xtask — NAPS project automation

USAGE:
    cargo xtask <TASK> [OPTIONS]

TASKS:
    help        Print this help.

Tasks are added by the issues that need them (reproduce, bench, stress); each
prints its own help with `cargo xtask <TASK> --help`.
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("help" | "--help" | "-h") => {
            print!("{HELP}");
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("error: unknown task '{other}'\n\n{HELP}");
            ExitCode::from(2)
        }
    }
}
