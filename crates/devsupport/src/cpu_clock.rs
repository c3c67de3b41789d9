//! The CPU time of the calling thread, for timing on a shared machine.
//!
//! Wall time measures what a user waits for, but on a machine shared with
//! other builds it also counts the time the thread spent waiting for a core
//! (at a load average of 8 on 2 cores, a 30 ms computation can take 130 ms).
//! `CLOCK_THREAD_CPUTIME_ID` counts only the time the thread ran: on an idle
//! machine the two agree; on a loaded one the CPU time is the reproducible
//! number (cache and memory-bandwidth contention still inflate it somewhat).
//!
//! Used by the benchmarks and timing examples of several crates (one copy
//! of the code, through the `naps-devsupport` dev-dependency).

use rustix::time::{ClockId, clock_gettime};

/// Nanoseconds of CPU time used by the calling thread so far.
#[inline]
pub fn thread_cpu_ns() -> u64 {
    let t = clock_gettime(ClockId::ThreadCPUTime);
    (t.tv_sec as u64).wrapping_mul(1_000_000_000).wrapping_add(t.tv_nsec as u64)
}

/// Which clock a timing uses: `NAPS_BENCH_CLOCK=wall` or `=cpu` (the default).
pub fn use_wall_clock() -> bool {
    std::env::var("NAPS_BENCH_CLOCK").is_ok_and(|v| v.eq_ignore_ascii_case("wall"))
}

/// The name of the clock [`use_wall_clock`] selects, for reports.
pub fn clock_name() -> &'static str {
    if use_wall_clock() { "wall" } else { "thread CPU" }
}
