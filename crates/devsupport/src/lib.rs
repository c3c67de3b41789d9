//! # naps-devsupport — what the benchmarks and timing tools share
//!
//! Not a library for users (`publish = false`): the workspace's benchmarks
//! and the tool examples that write docs/PERFORMANCE.md's numbers depend on
//! it, so that each shared piece is written once and is a real dependency
//! rather than a file included with `#[path]` across crates.
//!
//! - [`cpu_clock`]: the calling thread's CPU time, the reproducible timing
//!   on a shared machine;
//! - [`criterion_cpu`]: a criterion measurement of that clock;
//! - [`ekf_state`]: the fixed EKF state that `naps-ekf`'s benchmark and
//!   timing example and the `covariance_options` tool all time;
//! - [`git`]: the source revision a timing report names;
//! - [`Allocator`]: the `naps` binary's global allocator (mimalloc), so that
//!   a timing measures what the binary runs.
//!
//! The tool examples (`scaling`, `covariance_options`, `stress`,
//! `mission_timings`, `particle_count`) live in `examples/` and run with
//! `cargo run --release -p naps-devsupport --example NAME -- …`.

pub mod cpu_clock;
pub mod criterion_cpu;
pub mod ekf_state;
pub mod git;

/// The allocator of the `naps` binary (crates/cli/src/main.rs):
/// `#[global_allocator] static GLOBAL: Allocator = Allocator;` in a bench or tool.
pub use mimalloc::MiMalloc as Allocator;

/// The criterion the benchmarks use, for [`naps_bench_main`].
pub use criterion;
