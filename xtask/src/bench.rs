//! `cargo xtask bench` — how fast NAPS flies missions on this machine, and
//! how long the full thesis reproduction would take.
//!
//! 1. The machine: cores, CPU model, load, commit, date.
//! 2. Builds the release `naps` binary and measures missions per second per
//!    scorer with `naps run` on one thread (`RAYON_NUM_THREADS=1`) and on
//!    all cores (wall time of the process).
//! 3. Counts the instructions per mission of each scorer on one thread
//!    (`bench/bench_instructions.rs`: `perf stat`, or callgrind where the
//!    hardware counter is not exposed), the measure the load does not move.
//! 4. Runs the example `mission_timings` (`crates/devsupport/examples/`),
//!    which times every mission alone on one thread: median, mean, p90, max
//!    per scorer over the baseline missions, and the mean cost per mission at
//!    every point and series of the six thesis sweeps (the thesis' §4.2–4.3, docs/RESULTS.md).
//! 5. The projection: per figure `Σ_points Σ_series n × mean ms`, divided by
//!    the parallel speedup measured in 2 (or by the core count), with a 95 %
//!    interval from the sampling error of the per-point means.
//!
//! `--criterion` instead prints criterion's stored results
//! (`target/criterion/`) as Markdown tables (`--run-criterion` runs the
//! workspace benchmarks first, with short measurement times).

// Helper modules of this task live in `bench/`, so that `main.rs` only knows `bench`.
mod bench_criterion;
mod bench_instructions;
mod bench_json;

use crate::util::{Failure, cargo, output_of, target_dir, workspace_root};
use bench_json::Json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

pub(crate) const HELP: &str = "\
cargo xtask bench — missions per second per scorer, and the projected full reproduction time

USAGE:
    cargo xtask bench [OPTIONS]

OPTIONS:
    --quick              Fewer samples (the quick counts below)
    --missions N         Missions per scorer for the timings (default 200; quick 50)
                         and for the `naps run` throughput runs (default 100; quick 20)
    --sweep-missions M   Missions timed per sweep point and series for the projection
                         (default 10; quick 3)
    --exact-missions N   Missions timed with the exact NI (default 20; quick 5)
    --repeat R           Fly each baseline mission R times and keep its fastest times
                         (filters out interference on a loaded machine; default 1)
    --no-runs            Skip the `naps run` throughput runs
    --no-projection      Skip the sweep timings and the projection
    --instructions N     Missions per scorer counted for instructions per mission (missions 0..N
                         of seed 1, one thread; default 10, as docs/PERFORMANCE.md's tables)
    --no-instructions    Skip the instruction counts (perf stat, else callgrind: ~2 min)
    --timings FILE       Format a saved `mission_timings` JSON instead of measuring
                         (e.g. one made at an older commit; skips the runs)
    --save-timings FILE  Keep the raw `mission_timings` JSON (for a later `--timings FILE`)
    --out FILE           Also write the report (Markdown) to FILE
    --criterion [PREFIX…] Print criterion's stored results as Markdown tables and stop
    --run-criterion      Run every workspace benchmark (short) first, then print them
    -h, --help           Print this help

Timings are the thread's CPU time (robust to other processes), except the `naps run`
throughput, which is wall time. Instructions per mission (perf stat -e instructions:u, or
callgrind where the hardware counter is not exposed) do not move with the load: judge a change
by them on a shared machine. The report starts with the load average.
";

pub(crate) struct Options {
    missions: u64,
    run_missions: u64,
    sweep_missions: u64,
    exact_missions: u64,
    repeat: u64,
    runs: bool,
    projection: bool,
    instructions: Option<u64>,
    out: Option<PathBuf>,
    timings: Option<PathBuf>,
    save_timings: Option<PathBuf>,
    criterion: Option<Vec<String>>,
    run_criterion: bool,
}

pub(crate) fn parse(args: &[String]) -> Result<Option<Options>, Failure> {
    let quick = args.iter().any(|a| a == "--quick");
    let mut o = Options {
        missions: if quick { 50 } else { 200 },
        run_missions: if quick { 20 } else { 100 },
        sweep_missions: if quick { 3 } else { 10 },
        exact_missions: if quick { 5 } else { 20 },
        repeat: 1,
        runs: true,
        projection: true,
        instructions: Some(10),
        out: None,
        timings: None,
        save_timings: None,
        criterion: None,
        run_criterion: false,
    };
    let mut it = args.iter();
    let number = |v: Option<&String>, flag: &str| -> Result<u64, Failure> {
        v.and_then(|s| s.parse().ok())
            .filter(|&n| n > 0)
            .ok_or_else(|| Failure::usage(format!("{flag} needs a positive integer")))
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "-h" | "--help" => {
                print!("{HELP}");
                return Ok(None);
            }
            "--quick" => {}
            "--missions" => {
                o.missions = number(it.next(), "--missions")?;
                o.run_missions = o.missions;
            }
            "--sweep-missions" => o.sweep_missions = number(it.next(), "--sweep-missions")?,
            "--exact-missions" => o.exact_missions = number(it.next(), "--exact-missions")?,
            "--repeat" => o.repeat = number(it.next(), "--repeat")?,
            "--no-runs" => o.runs = false,
            "--no-projection" => o.projection = false,
            "--instructions" => o.instructions = Some(number(it.next(), "--instructions")?),
            "--no-instructions" => o.instructions = None,
            "--out" => o.out = Some(it.next().ok_or_else(|| Failure::usage("--out needs a file"))?.into()),
            "--save-timings" => {
                o.save_timings = Some(it.next().ok_or_else(|| Failure::usage("--save-timings needs a file"))?.into());
            }
            "--timings" => {
                o.timings = Some(it.next().ok_or_else(|| Failure::usage("--timings needs a file"))?.into());
                o.runs = false;
                o.instructions = None;
            }
            "--criterion" => {
                let rest: Vec<String> = it.by_ref().cloned().collect();
                o.criterion = Some(rest);
            }
            "--run-criterion" => {
                o.run_criterion = true;
                o.criterion.get_or_insert_with(Vec::new);
            }
            other => return Err(Failure::usage(format!("unknown option '{other}'\n\n{HELP}"))),
        }
    }
    Ok(Some(o))
}

/// The instructions-per-mission table of every tree scorer, against the
/// targets of the second performance round (NAPS ≤ 65 M, POS ≤ 30 M).
fn instructions_section(naps: &Path, missions: u64) -> String {
    let mut t = format!(
        "## Instructions per mission, one thread (`naps run -n {missions}`, missions 0..{missions} of seed 1)\n\n\
         User-space instructions of the whole run divided by {missions} (the start, ≈ 1 M, included): \
         the yardstick of docs/PERFORMANCE.md, which the load does not move.\n\n\
         | scorer | M instructions/mission | counter | target |\n|---|---:|---|---|\n"
    );
    for (scorer, target) in [("pos", Some(30.0)), ("naps", Some(65.0)), ("ums", None)] {
        eprintln!("counting instructions: naps run -n {missions} --scorers {scorer} (one thread) …");
        match bench_instructions::count(naps, missions, scorer) {
            Ok((n, counter)) => {
                let m = n as f64 / missions as f64 / 1e6;
                let verdict = match target {
                    Some(x) if m <= x => format!("≤ {x:.0} M: met"),
                    Some(x) => format!("≤ {x:.0} M: not met"),
                    None => String::new(),
                };
                let _ = writeln!(t, "| {scorer} | {m:.1} | {} | {verdict} |", counter.name());
            }
            Err(e) => {
                let _ = writeln!(t, "| {scorer} | — | {e} | |");
            }
        }
    }
    t.push('\n');
    t
}

/// Runs `cmd` with stderr discarded; its trimmed stdout when it succeeds.
fn capture(cmd: &mut Command) -> Option<String> {
    output_of(cmd.stderr(Stdio::null()))
}

/// What the report says about the machine and the tree.
pub struct Machine {
    /// Cores seen by the process.
    pub cores: usize,
    /// `model name` of /proc/cpuinfo.
    pub cpu: String,
    /// The 1, 5, 15-minute load averages.
    pub load: String,
    /// `git rev-parse --short HEAD`, with `+dirty (diff HASH)` when tracked files changed.
    pub commit: String,
    /// UTC date and time.
    pub date: String,
}

/// Reads the machine's description.
pub fn machine(root: &Path) -> Machine {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let load = std::fs::read_to_string("/proc/loadavg")
        .map(|t| t.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into());
    let hash = capture(Command::new("git").current_dir(root).args(["rev-parse", "--short", "HEAD"]))
        .unwrap_or_else(|| "unknown".into());
    // A dirty tree is named by a hash of its diff, so two reports of the same
    // uncommitted state can be told apart from reports of different ones.
    let diff = capture(Command::new("git").current_dir(root).args(["diff", "HEAD"])).unwrap_or_default();
    let commit = if diff.is_empty() {
        hash
    } else {
        let fnv = diff.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
        format!("{hash}+dirty (diff {:08x})", fnv >> 32)
    };
    let date =
        capture(Command::new("date").args(["-u", "+%Y-%m-%d %H:%M UTC"])).unwrap_or_else(|| "unknown date".into());
    Machine { cores, cpu, load, commit, date }
}

fn load_now() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|t| t.split_whitespace().next().unwrap_or("?").to_string())
        .unwrap_or_default()
}

/// Prints a section and keeps it for `--out`.
struct Report(String);

impl Report {
    fn say(&mut self, text: &str) {
        print!("{text}");
        self.0.push_str(text);
    }
}

fn run_status(cmd: &mut Command, what: &str) -> Result<(), Failure> {
    let status = cmd.status().map_err(|e| Failure::runtime(format!("{what}: {e}")))?;
    if status.success() { Ok(()) } else { Err(Failure::runtime(format!("{what} failed ({status})"))) }
}

/// One `naps run` throughput measurement.
struct RunTiming {
    name: &'static str,
    scorer: &'static str,
    ni: &'static str,
    one: f64,
    all: f64,
}

fn time_run(naps: &Path, missions: u64, scorer: &str, ni: &str, threads: Option<usize>) -> Result<f64, Failure> {
    let mut cmd = Command::new(naps);
    cmd.args(["run", "--missions", &missions.to_string(), "--scorers", scorer, "--ni", ni, "--json"]);
    match threads {
        Some(t) => cmd.env("RAYON_NUM_THREADS", t.to_string()),
        None => cmd.env_remove("RAYON_NUM_THREADS"),
    };
    let t = Instant::now();
    let out = cmd.stderr(Stdio::null()).output().map_err(|e| Failure::runtime(format!("{}: {e}", naps.display())))?;
    let wall = t.elapsed().as_secs_f64();
    if !out.status.success() {
        return Err(Failure::runtime(format!("naps run --scorers {scorer} --ni {ni} failed ({})", out.status)));
    }
    let json = Json::parse(&String::from_utf8_lossy(&out.stdout)).map_err(Failure::runtime)?;
    let flown = json.get("missions").num().unwrap_or(0.0);
    if flown as u64 != missions {
        return Err(Failure::runtime(format!("naps run reported {flown} missions, expected {missions}")));
    }
    Ok(wall)
}

/// The unit (divisor in ms, suffix) that suits a duration of `ms`.
fn unit(ms: f64) -> (f64, &'static str) {
    let s = ms / 1e3;
    if s < 120.0 {
        (1e3, "s")
    } else if s < 7200.0 {
        (60e3, "min")
    } else {
        (3600e3, "h")
    }
}

/// `value ± error` in one unit.
fn duration_pm(ms: f64, err_ms: f64) -> String {
    let (d, u) = unit(ms);
    format!("{:.1} ± {:.1} {u}", ms / d, err_ms / d)
}

/// `lo – hi` in the unit of `hi`.
fn interval(lo_ms: f64, hi_ms: f64) -> String {
    let (d, u) = unit(hi_ms);
    format!("{:.1} – {:.1} {u}", lo_ms.max(0.0) / d, hi_ms / d)
}

/// Runs the task.
pub fn main(args: &[String]) -> Result<(), Failure> {
    let Some(opt) = parse(args)? else { return Ok(()) };
    let root = workspace_root();
    let target = target_dir(&root);
    let m = machine(&root);
    let mut rep = Report(String::new());
    rep.say(&format!(
        "# NAPS benchmark\n\nmachine: {} core(s), {}; load average {} (1, 5, 15 min)\ncommit {}, {}\n\n",
        m.cores, m.cpu, m.load, m.commit, m.date
    ));

    if let Some(filters) = &opt.criterion {
        if opt.run_criterion {
            eprintln!("running every workspace benchmark (warm-up 1 s, measurement 2 s each)…");
            run_status(
                Command::new(cargo()).current_dir(&root).args([
                    "bench",
                    "--workspace",
                    "--",
                    "--warm-up-time",
                    "1",
                    "--measurement-time",
                    "2",
                ]),
                "cargo bench",
            )?;
            rep.say(&format!("load average after the benchmarks: {}\n\n", machine(&root).load));
        }
        let t = bench_criterion::tables(&target, filters).map_err(Failure::runtime)?;
        rep.say(&t);
        return write_out(&opt, &rep);
    }

    let mut speedup = None;
    let text = if let Some(path) = &opt.timings {
        let text = std::fs::read_to_string(path).map_err(|e| Failure::runtime(format!("{}: {e}", path.display())))?;
        rep.say(&format!("(timings read from {}, measured at commit {})\n\n", path.display(), {
            Json::parse(&text)
                .ok()
                .and_then(|j| j.get("commit").str().map(str::to_string))
                .unwrap_or_else(|| "?".into())
        }));
        text
    } else {
        eprintln!("building the release binary…");
        run_status(
            Command::new(cargo())
                .current_dir(&root)
                .args(["build", "--release", "-q"])
                .args(["-p", "naps-cli", "--bin", "naps"]),
            "cargo build",
        )?;
        let naps = target.join("release").join(format!("naps{}", std::env::consts::EXE_SUFFIX));

        // 2. Throughput with `naps run`.
        if opt.runs {
            let variants: [(&str, &str, &str); 4] = [
                ("pos", "pos", "monte_carlo"),
                ("naps", "naps", "monte_carlo"),
                ("ums", "ums", "monte_carlo"),
                ("naps_grid", "naps", "grid"),
            ];
            let mut rows = Vec::new();
            for (name, scorer, ni) in variants {
                eprintln!(
                    "naps run --scorers {scorer} --ni {ni}: {} missions on 1 thread and on {} …",
                    opt.run_missions, m.cores
                );
                let one = time_run(&naps, opt.run_missions, scorer, ni, Some(1))?;
                let all = time_run(&naps, opt.run_missions, scorer, ni, None)?;
                rows.push(RunTiming { name, scorer, ni, one, all });
            }
            let n = opt.run_missions as f64;
            let mut t = format!(
                "## Throughput: `naps run -n {}` (wall time of the process)\n\n\
             | series | scorer | NI | 1 thread: s | missions/s | {c} cores: s | missions/s | speedup |\n\
             |---|---|---|---:|---:|---:|---:|---:|\n",
                opt.run_missions,
                c = m.cores
            );
            for r in &rows {
                let _ = writeln!(
                    t,
                    "| {} | {} | {} | {:.2} | {:.1} | {:.2} | {:.1} | {:.2}× |",
                    r.name,
                    r.scorer,
                    r.ni,
                    r.one,
                    n / r.one,
                    r.all,
                    n / r.all,
                    r.one / r.all
                );
            }
            let _ = writeln!(t, "\nload average after the runs: {}\n", load_now());
            rep.say(&t);
            speedup = rows.iter().find(|r| r.name == "naps").map(|r| r.one / r.all);
        }

        // 3. Instructions per mission.
        if let Some(n) = opt.instructions {
            rep.say(&instructions_section(&naps, n));
        }

        // 4. Per-mission timings.
        eprintln!("timing missions one by one (example mission_timings)…");
        let mut cmd = Command::new(cargo());
        cmd.current_dir(&root).args([
            "run",
            "--release",
            "-q",
            "-p",
            "naps-devsupport",
            "--example",
            "mission_timings",
            "--",
        ]);
        cmd.args(["--missions", &opt.missions.to_string(), "--exact-missions", &opt.exact_missions.to_string()]);
        cmd.args(["--repeat", &opt.repeat.to_string()]);
        if opt.projection {
            cmd.args(["--sweep-missions", &opt.sweep_missions.to_string()]);
        } else {
            cmd.arg("--no-sweeps");
        }
        let out = cmd.stderr(Stdio::inherit()).output().map_err(|e| Failure::runtime(format!("cargo run: {e}")))?;
        if !out.status.success() {
            return Err(Failure::runtime(format!("mission_timings failed ({})", out.status)));
        }
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    if let Some(path) = &opt.save_timings {
        crate::util::write_atomic(path, text.as_bytes())?;
        eprintln!("timings written to {}", path.display());
    }
    let j = Json::parse(&text).map_err(Failure::runtime)?;
    let mut t = format!(
        "## Cost per mission, one thread (each mission timed alone; baseline, seed {}, missions 0..N{})\n\n\
         The thread's CPU time per mission (`CLOCK_THREAD_CPUTIME_ID`: what the wall time is on an idle \
         machine; on a loaded one it leaves out the time spent waiting for a core) and, for comparison, the \
         wall time. missions/s = 1000 / CPU mean. The targets apply to the CPU median.\n\n\
         | series | NI | N | CPU median ms | CPU mean ms | CPU p90 ms | CPU max ms | missions/s | wall median ms | wall mean ms | steps | CPU ms/step | target |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
        j.f("seed"),
        if j.f("repeat") > 1.0 { format!("; fastest of {} flights each", j.f("repeat")) } else { String::new() }
    );
    for s in j.get("baseline").arr() {
        let name = s.get("name").str().unwrap_or("?");
        let cpu = s.get("cpu");
        let median = cpu.f("median_ms");
        let target = match (name, median) {
            ("naps", m) if m <= 3.0 => "≤ 3 ms: met",
            ("naps", _) => "≤ 3 ms: not met",
            ("pos", m) if m <= 2.0 => "≤ 2 ms: met",
            ("pos", _) => "≤ 2 ms: not met",
            _ => "",
        };
        let _ = writeln!(
            t,
            "| {name} | {} | {} | {:.2} | {:.2} | {:.2} | {:.1} | {:.1} | {:.2} | {:.2} | {:.1} | {:.3} | {target} |",
            s.get("ni").str().unwrap_or("?"),
            s.f("n"),
            median,
            cpu.f("mean_ms"),
            cpu.f("p90_ms"),
            cpu.f("max_ms"),
            cpu.f("missions_per_s"),
            s.f("median_ms"),
            s.f("mean_ms"),
            s.f("mean_steps"),
            s.f("cpu_ms_per_step"),
        );
    }
    let _ = writeln!(t, "\nload average after the timings: {}\n", load_now());
    rep.say(&t);

    // 4. Projection.
    if opt.projection {
        let cores = m.cores as f64;
        let mut t = format!(
            "## Projected full reproduction (thesis n; {k} missions timed per point and series)\n\n\
             Per point and series: the mean one-thread CPU time of missions 0..{k} at that point's \
             configuration, times the thesis' n; summed per figure; the wall time divides the CPU time by the {c} cores \
             (ideal scaling). ± is the 95 % sampling interval of the per-point means (mission-to-mission \
             variation only, not machine load).\n\n\
             | figure | swept | points × series × n | missions | mean ms/mission | CPU time (1 thread) | wall on {c} cores |\n\
             |---|---|---|---:|---:|---:|---:|\n",
            k = j.f("sweep_missions"),
            c = m.cores
        );
        let (mut tot_ms, mut tot_var, mut tot_missions) = (0.0, 0.0, 0.0);
        for f in j.get("sweeps").arr() {
            let n = f.f("n");
            let points = f.get("points").arr();
            let series = points.first().map_or(0, |p| p.get("series").arr().len());
            let (mut cpu, mut var, mut count) = (0.0, 0.0, 0.0);
            for p in points {
                for s in p.get("series").arr() {
                    let k = s.f("n").max(1.0);
                    let sd = s.get("cpu").f("sd_ms");
                    cpu += n * s.get("cpu").f("mean_ms");
                    var += if sd.is_finite() { (n * sd).powi(2) / k } else { 0.0 };
                    count += n;
                }
            }
            tot_ms += cpu;
            tot_var += var;
            tot_missions += count;
            let e = 1.96 * var.sqrt();
            let _ = writeln!(
                t,
                "| {} | {} | {} × {} × {} | {:.0} | {:.2} | {} | {} |",
                f.get("figure").str().unwrap_or("?"),
                f.get("swept").str().unwrap_or("?"),
                points.len(),
                series,
                n,
                count,
                cpu / count.max(1.0),
                duration_pm(cpu, e),
                duration_pm(cpu / cores, e / cores)
            );
        }
        let e = 1.96 * tot_var.sqrt();
        let wall = tot_ms / cores;
        let _ = writeln!(
            t,
            "| **all** | | | **{:.0}** | {:.2} | {} | **{}** |\n\n\
             Projected wall time of the full reproduction on this machine: **{}** (95 %: {}); target ≤ 15 min: {}.",
            tot_missions,
            tot_ms / tot_missions.max(1.0),
            duration_pm(tot_ms, e),
            duration_pm(wall, e / cores),
            duration_pm(wall, e / cores),
            interval(wall - e / cores, wall + e / cores),
            if wall <= 15.0 * 60e3 { "met" } else { "not met" }
        );
        if let Some(s) = speedup {
            let _ = writeln!(
                t,
                "With the wall-clock speedup measured above for `naps run --scorers naps` ({s:.2}× on {} cores) \
                 it would be {}; that speedup is only meaningful on an idle machine (load average now {}).",
                m.cores,
                duration_pm(tot_ms / s, e / s),
                load_now()
            );
        }
        t.push('\n');
        rep.say(&t);
    }
    write_out(&opt, &rep)
}

fn write_out(opt: &Options, rep: &Report) -> Result<(), Failure> {
    if let Some(path) = &opt.out {
        crate::util::write_atomic(path, rep.0.as_bytes())?;
        eprintln!("report written to {}", path.display());
    }
    Ok(())
}
