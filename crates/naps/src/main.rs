//! The `naps` command-line tool: see `naps --help`.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
