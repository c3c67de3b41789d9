//! Instructions per mission: the yardstick a loaded machine does not move.
//!
//! CPU time on a shared machine moves with the load (cache and memory
//! contention, a sibling hyper-thread), by 10–30 % at the loads this project
//! is developed at; the number of user-space instructions a mission executes
//! does not. Each scorer flies missions `0..N` of seed 1 on one thread
//! (`naps run -n N --scorers S`, `RAYON_NUM_THREADS=1`) under a counter:
//!
//! 1. `perf stat -e instructions:u` (the hardware counter) when the kernel
//!    and the CPU expose it;
//! 2. else callgrind (`valgrind --tool=callgrind`, its "Collected" count of
//!    executed instructions), the yardstick of docs/PERFORMANCE.md's tables;
//! 3. else the section says that neither is available.
//!
//! The count includes the process' start (reading the configuration,
//! drawing the Monte Carlo point set: about 1 M instructions) and is divided
//! by `N`, as PERFORMANCE.md's tables are.

use std::path::Path;
use std::process::Command;

/// Which counter measured a row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Counter {
    Perf,
    Callgrind,
}

impl Counter {
    pub(super) fn name(self) -> &'static str {
        match self {
            Counter::Perf => "perf stat -e instructions:u",
            Counter::Callgrind => "callgrind",
        }
    }
}

/// The user-space instructions of `naps run -n missions --scorers scorer`
/// on one thread, with the counter that measured them; `Err` names why no
/// counter could.
pub(super) fn count(naps: &Path, missions: u64, scorer: &str) -> Result<(u64, Counter), String> {
    let args = ["run", "-n", &missions.to_string(), "--scorers", scorer, "--json"].map(str::to_string);
    let perf = Command::new("perf")
        .args(["stat", "-x", ",", "-e", "instructions:u", "--"])
        .arg(naps)
        .args(&args)
        .env("RAYON_NUM_THREADS", "1")
        .output();
    let perf_err = match perf {
        Ok(out) if out.status.success() => match perf_count(&String::from_utf8_lossy(&out.stderr)) {
            Some(n) => return Ok((n, Counter::Perf)),
            None => "perf stat: instructions:u not supported here".to_string(),
        },
        Ok(out) => format!("perf stat failed ({})", out.status),
        Err(e) => format!("perf: {e}"),
    };
    let grind = Command::new("valgrind")
        .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
        .arg(naps)
        .args(&args)
        .env("RAYON_NUM_THREADS", "1")
        .output();
    match grind {
        Ok(out) if out.status.success() => callgrind_count(&String::from_utf8_lossy(&out.stderr))
            .map(|n| (n, Counter::Callgrind))
            .ok_or_else(|| format!("{perf_err}; callgrind printed no 'Collected' count")),
        Ok(out) => Err(format!("{perf_err}; valgrind failed ({})", out.status)),
        Err(e) => Err(format!("{perf_err}; valgrind: {e} (apt-get install valgrind)")),
    }
}

/// The count of `perf stat -x ,` output: the first field of the
/// `instructions:u` line, `None` when it is `<not supported>` or absent.
fn perf_count(stderr: &str) -> Option<u64> {
    stderr.lines().find(|l| l.contains("instructions")).and_then(|l| l.split(',').next()?.trim().parse().ok())
}

/// The number on callgrind's `==pid== Collected : N` line.
fn callgrind_count(stderr: &str) -> Option<u64> {
    stderr.lines().find_map(|l| l.split_once("Collected :").and_then(|(_, n)| n.trim().parse().ok()))
}

#[cfg(test)]
mod tests {
    use super::{callgrind_count, perf_count};

    #[test]
    fn the_counters_outputs_parse() {
        assert_eq!(perf_count("2345678901,,instructions:u,1000,100.00,,\n"), Some(2_345_678_901));
        assert_eq!(perf_count("<not supported>,,instructions:u,0,100.00,,\n"), None);
        assert_eq!(perf_count("nothing"), None);
        let grind = "==1358== Events    : Ir\n==1358== Collected : 2256694579\n==1358==\n";
        assert_eq!(callgrind_count(grind), Some(2_256_694_579));
        assert_eq!(callgrind_count("==1== I   refs: 12"), None);
    }
}
