//! Per-mission timings on one thread: the distribution of the cost of one
//! baseline mission per scorer, and the cost per mission at every point of
//! the six thesis sweeps (the thesis' §4.2–4.3, docs/RESULTS.md) for the projection of a full
//! reproduction. Driven by `cargo xtask bench`, which formats the JSON.
//!
//! ```text
//! cargo run --release -p naps-devsupport --example mission_timings -- \
//!     [--missions N] [--exact-missions N] [--sweep-missions M] [--seed S] \
//!     [--scorers pos,naps,ums,naps_grid,naps_exact] [--config FILE] [--no-sweeps] [--repeat R]
//! ```
//!
//! Each mission is timed alone with `std::time::Instant`: world sampling plus
//! `mission::fly` (what `naps run` does per mission and scorer), sequentially
//! on the calling thread. Missions `0..N` of master seed `S` (default 1);
//! the scorers of one mission are flown back to back, so a change of machine
//! load hits every scorer alike. With `--repeat R` each baseline mission is
//! flown R times and its fastest wall and CPU times kept (filters out the
//! time the thread was descheduled on a shared machine).
//!
//! Output (stdout, JSON): `baseline` — per scorer the wall-time statistics
//! `n`, `median_ms`, `mean_ms`, `p90_ms`, `max_ms`, `min_ms`, `sd_ms`,
//! `missions_per_s` (= 1000 / mean), the same statistics of the thread's CPU
//! time under `cpu` (`CLOCK_THREAD_CPUTIME_ID`, `benches/support/cpu_clock.rs`:
//! it does not count the time spent waiting for a core, so on a loaded
//! machine it is the better estimate of the cost on an idle one), and
//! `mean_steps`, `ms_per_step`, `cpu_ms_per_step`; `sweeps` — per figure its
//! `n` (missions per series in the thesis), and per point and series the
//! same statistics over `M` missions. Progress goes to stderr.
//!
//! The commit recorded is `git rev-parse --short HEAD` (or `$NAPS_COMMIT`,
//! for a tree that is not a git checkout).
//!
//! The sweeps are hard-coded from the thesis' §4.2–4.3, docs/RESULTS.md (values evenly spaced over the
//! stated ranges): 4-2 visibility 0…1 (11 values; POS, NAPS v_ap = 0.9,
//! NAPS v_ap = v), 4-4 D_offset 0…0.6 (7), 4-5 plan (3), 4-6 initial-σ
//! coefficient 0…2.2 (12), 4-7 λ 0…24 (13), 4-8 feature σ 0…2 m (11); all
//! but 4-2 with POS and NAPS; plus Table 4.1 (the baseline, POS, NAPS, UMS,
//! n = 5000), which `cargo xtask reproduce` flies with the figures. The
//! values are those of `fixtures/figures/*.toml`.
#![allow(clippy::unwrap_used)]

/// The allocator of the `naps` binary, so that the timings measure what it runs.
#[global_allocator]
static GLOBAL: naps_devsupport::Allocator = naps_devsupport::Allocator;

use naps_experiment::mission::fly;
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use naps_scenario::{Config, MissionSeed, NiMethod, Plan, sample_world};
use serde_json::{Value, json};

use cpu_clock::thread_cpu_ns;
use naps_devsupport::cpu_clock;
use std::time::Instant;

/// A series: a scorer and a NI method.
#[derive(Clone, Copy)]
struct Variant {
    name: &'static str,
    scorer: Scorer,
    ni: NiMethod,
}

const VARIANTS: [Variant; 5] = [
    Variant { name: "pos", scorer: Scorer::Pos, ni: NiMethod::MonteCarlo },
    Variant { name: "naps", scorer: Scorer::Naps, ni: NiMethod::MonteCarlo },
    Variant { name: "ums", scorer: Scorer::Ums, ni: NiMethod::MonteCarlo },
    Variant { name: "naps_grid", scorer: Scorer::Naps, ni: NiMethod::Grid },
    Variant { name: "naps_exact", scorer: Scorer::Naps, ni: NiMethod::Exact },
];

/// Summary statistics of a sample of milliseconds.
fn summary(ms: &[f64]) -> Value {
    let mut s = ms.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n == 0 {
        return json!({ "n": 0 });
    }
    let q = |p: f64| s[((p * (n - 1) as f64).round() as usize).min(n - 1)];
    let median = if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) };
    let mean = s.iter().sum::<f64>() / n as f64;
    let var = if n > 1 { s.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64 } else { 0.0 };
    json!({
        "n": n,
        "median_ms": median,
        "mean_ms": mean,
        "p90_ms": q(0.9),
        "max_ms": s[n - 1],
        "min_ms": s[0],
        "sd_ms": var.sqrt(),
        "missions_per_s": 1000.0 / mean,
    })
}

/// One timed mission: the fastest wall time and the fastest thread CPU
/// time of `repeat` flights (ms), its steps.
struct Timed {
    wall_ms: f64,
    cpu_ms: f64,
    steps: u32,
}

fn time_one(prep: &Prepared, scorer: Scorer, seed: &MissionSeed, repeat: u32) -> Timed {
    let (mut wall, mut cpu) = (f64::INFINITY, f64::INFINITY);
    let mut steps = 0;
    for _ in 0..repeat.max(1) {
        let (t, c) = (Instant::now(), thread_cpu_ns());
        let world = sample_world(&prep.config, seed);
        let (rec, _) = fly(prep, &world, seed, scorer, false).unwrap();
        cpu = cpu.min(thread_cpu_ns().saturating_sub(c) as f64 / 1e6);
        wall = wall.min(t.elapsed().as_secs_f64() * 1e3);
        steps = rec.steps;
    }
    Timed { wall_ms: wall, cpu_ms: cpu, steps }
}

/// The summary of a set of timed missions: wall-time statistics at the top
/// level, the same of the CPU time under `cpu`, the steps.
fn summarize(timed: &[Timed]) -> Value {
    let wall: Vec<f64> = timed.iter().map(|t| t.wall_ms).collect();
    let cpu: Vec<f64> = timed.iter().map(|t| t.cpu_ms).collect();
    let mut s = summary(&wall);
    s["cpu"] = summary(&cpu);
    let total_steps: u64 = timed.iter().map(|t| u64::from(t.steps)).sum();
    s["mean_steps"] = json!(total_steps as f64 / timed.len().max(1) as f64);
    s["ms_per_step"] = json!(wall.iter().sum::<f64>() / total_steps.max(1) as f64);
    s["cpu_ms_per_step"] = json!(cpu.iter().sum::<f64>() / total_steps.max(1) as f64);
    s
}

fn with_ni(base: &Config, ni: NiMethod) -> Config {
    let mut c = base.clone();
    c.negative_info.method = ni;
    c
}

/// One point of a sweep: its label, and per series (name, scorer, config).
type Point = (String, f64, Vec<(&'static str, Scorer, Config)>);

/// The six sweeps of the thesis' §4.2–4.3, docs/RESULTS.md: (figure, swept, thesis missions per series, points).
fn sweeps(base: &Config) -> Vec<(&'static str, &'static str, u64, Vec<Point>)> {
    let range = |lo: f64, hi: f64, n: usize| (0..n).map(move |i| lo + (hi - lo) * i as f64 / (n - 1) as f64);
    let two = |c: Config| vec![("pos", Scorer::Pos, c.clone()), ("naps", Scorer::Naps, c)];
    let mut out = Vec::new();
    // Table 4.1: the baseline itself, three series (`fixtures/figures/table4-1.toml`,
    // flown by `cargo xtask reproduce` with the figures).
    out.push((
        "T4.1",
        "baseline",
        5000,
        vec![(
            "baseline".to_string(),
            0.0,
            vec![
                ("pos", Scorer::Pos, base.clone()),
                ("naps", Scorer::Naps, base.clone()),
                ("ums", Scorer::Ums, base.clone()),
            ],
        )],
    ));
    out.push((
        "4-2",
        "world.visibility",
        5000,
        range(0.0, 1.0, 11)
            .map(|v| {
                let mut c = base.clone();
                c.world.visibility = v;
                let mut fixed = c.clone();
                fixed.negative_info.prior_visibility = 0.9;
                let mut matched = c.clone();
                matched.negative_info.prior_visibility = v;
                (
                    format!("{v:.1}"),
                    v,
                    vec![
                        ("pos", Scorer::Pos, c),
                        ("naps_vap_0.9", Scorer::Naps, fixed),
                        ("naps_vap_v", Scorer::Naps, matched),
                    ],
                )
            })
            .collect::<Vec<Point>>(),
    ));
    out.push((
        "4-4",
        "world.offset",
        5000,
        range(0.0, 0.6, 7)
            .map(|v| {
                let mut c = base.clone();
                c.world.offset = v;
                (format!("{v:.1}"), v, two(c))
            })
            .collect(),
    ));
    out.push((
        "4-5",
        "mission.plan",
        1000,
        [Plan::Standard, Plan::GreedyIfSeeTarget, Plan::DirectGreedy]
            .into_iter()
            .enumerate()
            .map(|(i, p)| {
                let mut c = base.clone();
                c.mission.plan = p;
                (format!("{p:?}"), i as f64, two(c))
            })
            .collect(),
    ));
    out.push((
        "4-6",
        "robot.initial_sigma_scale",
        1000,
        range(0.0, 2.2, 12)
            .map(|v| {
                let mut c = base.clone();
                c.robot.initial_sigma_scale = v;
                (format!("{v:.1}"), v, two(c))
            })
            .collect(),
    ));
    out.push((
        "4-7",
        "estimator.match_weight",
        5000,
        range(0.0, 24.0, 13)
            .map(|v| {
                let mut c = base.clone();
                c.estimator.match_weight = v;
                (format!("{v:.0}"), v, two(c))
            })
            .collect(),
    ));
    out.push((
        "4-8",
        "world.feature_sigma",
        1000,
        range(0.0, 2.0, 11)
            .map(|v| {
                let mut c = base.clone();
                c.world.feature_sigma_e = v;
                c.world.feature_sigma_n = v;
                (format!("{v:.1}"), v, two(c))
            })
            .collect(),
    ));
    out
}

use naps_devsupport::git;

/// `NAPS_COMMIT` when set (a report of an exported tree), else the checkout's commit.
fn git_commit() -> String {
    std::env::var("NAPS_COMMIT").unwrap_or_else(|_| git::git_commit())
}

fn usage() -> ! {
    eprintln!(
        "usage: mission_timings [--missions N] [--exact-missions N] [--sweep-missions M] [--seed S]\n\
         \x20                      [--scorers pos,naps,ums,naps_grid,naps_exact] [--config FILE] [--no-sweeps] [--repeat R]"
    );
    std::process::exit(2)
}

fn main() {
    let mut missions = 200u64;
    let mut exact_missions = 20u64;
    let mut sweep_missions = 10u64;
    let mut seed = 1u64;
    let mut names: Vec<String> = VARIANTS.iter().map(|v| v.name.to_string()).collect();
    let mut base = Config::baseline();
    let mut do_sweeps = true;
    let mut repeat = 1u32;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| usage());
        match a.as_str() {
            "--missions" => missions = val().parse().unwrap_or_else(|_| usage()),
            "--exact-missions" => exact_missions = val().parse().unwrap_or_else(|_| usage()),
            "--sweep-missions" => sweep_missions = val().parse().unwrap_or_else(|_| usage()),
            "--seed" => seed = val().parse().unwrap_or_else(|_| usage()),
            "--scorers" => names = val().split(',').map(|s| s.trim().to_string()).collect(),
            "--config" => {
                base = Config::from_file(std::path::Path::new(&val())).unwrap_or_else(|e| {
                    eprintln!("error: {e}");
                    std::process::exit(2)
                })
            }
            "--no-sweeps" => do_sweeps = false,
            "--repeat" => repeat = val().parse().unwrap_or_else(|_| usage()),
            "-h" | "--help" => usage(),
            _ => usage(),
        }
    }
    let variants: Vec<Variant> = names
        .iter()
        .map(|n| {
            *VARIANTS.iter().find(|v| v.name == n).unwrap_or_else(|| {
                eprintln!("error: unknown scorer '{n}' (pos, naps, ums, naps_grid, naps_exact)");
                std::process::exit(2)
            })
        })
        .collect();

    // Baseline distribution, scorers interleaved per mission.
    let preps: Vec<Prepared> = variants.iter().map(|v| Prepared::new(with_ni(&base, v.ni)).unwrap()).collect();
    let mut timed: Vec<Vec<Timed>> = variants.iter().map(|_| Vec::new()).collect();
    // One untimed flight per series first: page faults and cold caches of the
    // process' first missions are not a mission's cost.
    for (k, v) in variants.iter().enumerate() {
        time_one(&preps[k], v.scorer, &MissionSeed { master: seed, mission: 0 }, 1);
    }
    let started = Instant::now();
    for i in 0..missions {
        for (k, v) in variants.iter().enumerate() {
            let budget = if v.ni == NiMethod::Exact { exact_missions } else { missions };
            if i >= budget {
                continue;
            }
            timed[k].push(time_one(&preps[k], v.scorer, &MissionSeed { master: seed, mission: i }, repeat));
        }
        if (i + 1) % 50 == 0 {
            eprintln!("baseline: {} / {missions} missions ({:.0} s)", i + 1, started.elapsed().as_secs_f64());
        }
    }
    let baseline: Vec<Value> = variants
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let mut s = summarize(&timed[k]);
            s["name"] = json!(v.name);
            s["scorer"] = json!(v.scorer.name());
            s["ni"] = json!(v.ni.as_str());
            s
        })
        .collect();

    // The sweeps.
    let mut sweep_out = Vec::new();
    if do_sweeps && sweep_missions > 0 {
        for (figure, swept, n, points) in sweeps(&base) {
            let t = Instant::now();
            let pts: Vec<Value> = points
                .into_iter()
                .map(|(label, value, series)| {
                    let series: Vec<Value> = series
                        .into_iter()
                        .map(|(name, scorer, config)| {
                            let prep = Prepared::new(config).unwrap();
                            let timed: Vec<Timed> = (0..sweep_missions)
                                .map(|i| time_one(&prep, scorer, &MissionSeed { master: seed, mission: i }, 1))
                                .collect();
                            let mut s = summarize(&timed);
                            s["name"] = json!(name);
                            s
                        })
                        .collect();
                    json!({ "label": label, "value": value, "series": series })
                })
                .collect();
            eprintln!("sweep {figure}: {} points timed ({:.0} s)", pts.len(), t.elapsed().as_secs_f64());
            sweep_out.push(json!({ "figure": figure, "swept": swept, "n": n, "points": pts }));
        }
    }

    let out = json!({
        "commit": git_commit(),
        "config_fingerprint": base.fingerprint(),
        "seed": seed,
        "threads": 1,
        "missions": missions,
        "exact_missions": exact_missions,
        "sweep_missions": if do_sweeps { sweep_missions } else { 0 },
        "repeat": repeat,
        "cpu_clock": "CLOCK_THREAD_CPUTIME_ID",
        "baseline": baseline,
        "sweeps": sweep_out,
    });
    println!("{}", serde_json::to_string_pretty(&out).unwrap());
}
