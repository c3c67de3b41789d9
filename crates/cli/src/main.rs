//! The `naps` command-line tool: see `naps --help`.

fn main() -> std::process::ExitCode {
    naps_cli::main()
}

/// mimalloc: the hypothesis tree allocates many small, short-lived buffers
/// per step, where it is measurably faster than the system allocator
/// (docs/PERFORMANCE.md). It does not change any result.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
