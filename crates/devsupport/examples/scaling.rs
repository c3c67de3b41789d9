//! How the cost of a mission scales with the size of the field and with the
//! cap H on live hypotheses, for POS and NAPS (Monte Carlo NI), one thread.
//!
//! ```text
//! cargo run --release -p naps-devsupport --example scaling -- [--missions N] [--seed S] [--repeat R] [--out DIR]
//! ```
//!
//! Two one-parameter sweeps around the baseline:
//! - field: `world.rows = world.cols ∈ {4, 6, 10}` (16, 36, 100 features) at H = 30;
//! - cap: `estimator.max_hypotheses ∈ {10, 30, 100}` on the 4 × 4 field.
//!
//! Each configuration flies missions `0..N` (default 50) of master seed `S`
//! (default 1) per scorer, each timed alone (world sampling + `mission::fly`;
//! with `--repeat R` the fastest of R flights), by the thread's CPU time
//! (`CLOCK_THREAD_CPUTIME_ID`, see `benches/support/cpu_clock.rs`) and by the
//! wall clock. The cases are interleaved — mission 0 of every case, then
//! mission 1, … — so that a change of load on a shared machine hits every
//! case alike; the 4 × 4, H = 30 baseline appears in both sweeps, and its two
//! rows measure the same computation (a check of the noise).
//!
//! A larger field also means a longer survey, so the table gives the cost
//! per *step* too (total CPU time / total steps), which isolates the
//! per-step complexity from the mission length.
//!
//! Writes `DIR/scaling.csv` and `DIR/scaling-field.svg`, `DIR/scaling-h.svg`
//! (default `DIR = docs/performance`): median CPU ms per mission with the
//! half-width of its distribution-free 95 % interval as error bar, and the
//! CPU ms per step. Prints a Markdown table to stdout.
#![allow(clippy::unwrap_used)]

/// The allocator of the `naps` binary, so that the timings measure what it runs.
#[global_allocator]
static GLOBAL: naps_devsupport::Allocator = naps_devsupport::Allocator;

use naps_experiment::mission::fly;
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use naps_plot::svg::{LineChart, Series, XAxis};
use naps_scenario::{Config, MissionSeed, sample_world};
use std::fmt::Write as _;
use std::time::Instant;

use cpu_clock::thread_cpu_ns;
use naps_devsupport::cpu_clock;

/// The median and a distribution-free 95 % interval for it (order statistics
/// at ranks n/2 ∓ 1.96·√n/2) of `values`.
fn median_ci(values: &[f64]) -> (f64, f64, f64) {
    let mut s = values.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let median = if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) };
    let half = 1.96 * (n as f64).sqrt() / 2.0;
    let lo = (n as f64 / 2.0 - half).floor().max(0.0) as usize;
    let hi = ((n as f64 / 2.0 + half).ceil() as usize).min(n - 1);
    (median, s[lo], s[hi])
}

fn p90(values: &[f64]) -> f64 {
    let mut s = values.to_vec();
    s.sort_by(f64::total_cmp);
    s[((0.9 * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)]
}

/// One configuration and scorer to time, and its timings so far.
struct Case {
    sweep: &'static str,
    x: f64,
    prep: Prepared,
    scorer: Scorer,
    cpu: Vec<f64>,
    wall: Vec<f64>,
    steps: u64,
    max_h: usize,
}

impl Case {
    /// Times mission `i`: the fastest CPU and wall times of `repeat` flights.
    fn time(&mut self, seed: u64, i: u64, repeat: u32) {
        let s = MissionSeed { master: seed, mission: i };
        let (mut cpu, mut wall) = (f64::INFINITY, f64::INFINITY);
        let mut last = None;
        for _ in 0..repeat.max(1) {
            let (t, c) = (Instant::now(), thread_cpu_ns());
            let world = sample_world(&self.prep.config, &s);
            let (rec, _) = fly(&self.prep, &world, &s, self.scorer, false).unwrap();
            cpu = cpu.min(thread_cpu_ns().saturating_sub(c) as f64 / 1e6);
            wall = wall.min(t.elapsed().as_secs_f64() * 1e3);
            last = Some(rec);
        }
        // Every repeat flies the same mission: its record is the same.
        if let Some(rec) = last {
            self.steps += u64::from(rec.steps);
            self.max_h += rec.max_hypotheses;
        }
        self.cpu.push(cpu);
        self.wall.push(wall);
    }

    fn rows(&self) -> usize {
        self.prep.config.world.rows
    }

    fn h(&self) -> usize {
        self.prep.config.estimator.max_hypotheses
    }

    fn n(&self) -> f64 {
        self.cpu.len() as f64
    }

    fn cpu_mean(&self) -> f64 {
        self.cpu.iter().sum::<f64>() / self.n()
    }

    fn cpu_per_step(&self) -> f64 {
        self.cpu.iter().sum::<f64>() / self.steps.max(1) as f64
    }
}

fn chart(cases: &[Case], sweep: &str, title: &str, x_label: &str, note: &str) -> String {
    let mut series = Vec::new();
    for (i, s) in [Scorer::Pos, Scorer::Naps].into_iter().enumerate() {
        let of = || cases.iter().filter(move |c| c.sweep == sweep && c.scorer == s);
        series.push(Series {
            name: format!("{}: median CPU ms per mission", s.name().to_uppercase()),
            color: Some(naps_plot::svg::PALETTE[i].to_string()),
            marker: None,
            points: of()
                .map(|c| {
                    let (m, lo, hi) = median_ci(&c.cpu);
                    (c.x, m, 0.5 * (hi - lo))
                })
                .collect(),
        });
        series.push(Series {
            name: format!("{}: CPU ms per step × 100", s.name().to_uppercase()),
            color: Some(naps_plot::svg::PALETTE[i].to_string()),
            marker: Some(naps_plot::svg::Marker::Ring),
            points: of().map(|c| (c.x, 100.0 * c.cpu_per_step(), 0.0)).collect(),
        });
    }
    LineChart {
        title: title.to_string(),
        x_label: x_label.to_string(),
        y_label: "CPU ms (one thread)".to_string(),
        x_axis: XAxis::Numeric,
        y_range: None,
        y_bounds: Some((0.0, f64::INFINITY)),
        bars: false,
        notes: vec![note.to_string()],
        series,
    }
    .render(760.0, 460.0)
}

use git::git_commit;
use naps_devsupport::git;

fn main() {
    let mut missions = 50u64;
    let mut seed = 1u64;
    let mut repeat = 1u32;
    let mut out = std::path::PathBuf::from("docs/performance");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--missions" => missions = args.next().and_then(|v| v.parse().ok()).expect("--missions N"),
            "--seed" => seed = args.next().and_then(|v| v.parse().ok()).expect("--seed S"),
            "--repeat" => repeat = args.next().and_then(|v| v.parse().ok()).expect("--repeat R"),
            "--out" => out = args.next().expect("--out DIR").into(),
            _ => {
                eprintln!("usage: scaling [--missions N] [--seed S] [--repeat R] [--out DIR]");
                std::process::exit(2);
            }
        }
    }
    let started = Instant::now();
    let mut cases = Vec::new();
    let mut add = |sweep: &'static str, x: f64, c: Config| {
        for scorer in [Scorer::Pos, Scorer::Naps] {
            let prep = Prepared::new(c.clone()).unwrap();
            cases.push(Case { sweep, x, prep, scorer, cpu: Vec::new(), wall: Vec::new(), steps: 0, max_h: 0 });
        }
    };
    for side in [4usize, 6, 10] {
        let mut c = Config::baseline();
        c.world.rows = side;
        c.world.cols = side;
        add("field", (side * side) as f64, c);
    }
    for h in [10usize, 30, 100] {
        let mut c = Config::baseline();
        c.estimator.max_hypotheses = h;
        add("cap", h as f64, c);
    }
    // One untimed flight per case first (page faults, cold caches).
    for case in &mut cases {
        let s = MissionSeed { master: seed, mission: 0 };
        let world = sample_world(&case.prep.config, &s);
        fly(&case.prep, &world, &s, case.scorer, false).unwrap();
    }
    // Interleaved: mission i of every case, then mission i + 1.
    for i in 0..missions {
        for case in &mut cases {
            case.time(seed, i, repeat);
        }
        if (i + 1) % 10 == 0 {
            eprintln!(
                "{} / {missions} missions of {} cases ({:.0} s)",
                i + 1,
                cases.len(),
                started.elapsed().as_secs_f64()
            );
        }
    }
    std::fs::create_dir_all(&out).unwrap();
    let mut csv = String::from(
        "sweep,features,rows,cols,max_hypotheses,scorer,missions,cpu_median_ms,cpu_median_ci_low_ms,\
         cpu_median_ci_high_ms,cpu_mean_ms,cpu_p90_ms,wall_median_ms,wall_mean_ms,mean_steps,cpu_ms_per_step,\
         mean_max_hypotheses\n",
    );
    let mut md = String::from(
        "| sweep | field | H | scorer | CPU median ms (95 % CI) | CPU mean ms | CPU p90 ms | wall median ms | steps | CPU ms/step | mean max H |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in &cases {
        let (m, lo, hi) = median_ci(&c.cpu);
        let (wm, _, _) = median_ci(&c.wall);
        let wall_mean = c.wall.iter().sum::<f64>() / c.n();
        let (steps, max_h) = (c.steps as f64 / c.n(), c.max_h as f64 / c.n());
        let rows = c.rows();
        writeln!(
            csv,
            "{},{},{rows},{rows},{},{},{},{m:.3},{lo:.3},{hi:.3},{:.3},{:.3},{wm:.3},{wall_mean:.3},{steps:.1},{:.4},{max_h:.1}",
            c.sweep,
            rows * rows,
            c.h(),
            c.scorer,
            c.cpu.len(),
            c.cpu_mean(),
            p90(&c.cpu),
            c.cpu_per_step(),
        )
        .unwrap();
        writeln!(
            md,
            "| {} | {rows}×{rows} | {} | {} | {m:.1} ({lo:.1}–{hi:.1}) | {:.1} | {:.1} | {wm:.1} | {steps:.1} | {:.3} | {max_h:.1} |",
            c.sweep,
            c.h(),
            c.scorer,
            c.cpu_mean(),
            p90(&c.cpu),
            c.cpu_per_step(),
        )
        .unwrap();
    }
    std::fs::write(out.join("scaling.csv"), csv).unwrap();
    let note = format!(
        "One thread, release build, missions 0..{missions} of seed {seed} per point (interleaved), NAPS with the Monte \
         Carlo NI; thread CPU time. Error bars: half-width of the distribution-free 95 % interval of the median. \
         Rings: CPU ms per step × 100. Commit {}.",
        git_commit()
    );
    let field_title = format!("Cost per mission vs field size (H = 30, N = {missions})");
    let field_x = "features (rows × cols; the survey grows with the rows)";
    std::fs::write(out.join("scaling-field.svg"), chart(&cases, "field", &field_title, field_x, &note)).unwrap();
    let h_title = format!("Cost per mission vs cap H (4 × 4 field, N = {missions})");
    std::fs::write(out.join("scaling-h.svg"), chart(&cases, "cap", &h_title, "H (max hypotheses)", &note)).unwrap();
    print!("{md}");
    eprintln!(
        "wrote {} (scaling.csv, scaling-field.svg, scaling-h.svg) in {:.0} s",
        out.display(),
        started.elapsed().as_secs_f64()
    );
}
