//! The particle filters against their particle count: success, how often
//! they resample and how spread their weights are, and the cost per mission,
//! for `pf` and `pf_naps` on the same worlds (docs/RESULTS.md, "the estimators
//! a user would pick instead").
//!
//! ```text
//! cargo run --release -p naps-devsupport --example particle_count -- \
//!     [--missions N] [--seed S] [--counts 50,100,200,500,1000] [--config FILE]
//! ```
//!
//! Missions `0..N` of master seed `S` (defaults 200 and 1) are flown for
//! every count and both filters, in parallel over the missions (rayon), each
//! pass timed alone (wall × threads / missions, as `naps run` reports it).
//! Per pass: successes, the rate with its Wilson 95 % interval, the fraction
//! of steps that resampled, the mean and the smallest `ESS / N` (before each
//! step's resampling decision), failed particle updates, and the time.
//! Output: one JSON object on stdout; progress on stderr.
#![allow(clippy::unwrap_used)]

#[global_allocator]
static GLOBAL: naps_devsupport::Allocator = naps_devsupport::Allocator;

use naps_experiment::Estimator;
use naps_experiment::mission::Flight;
use naps_experiment::stats::Proportion;
use naps_experiment::tree_config::Prepared;
use naps_scenario::{Config, MissionSeed, sample_world};
use rayon::prelude::*;
use serde_json::json;
use std::time::Instant;

struct Args {
    missions: u64,
    seed: u64,
    counts: Vec<i64>,
    config: Option<String>,
}

fn args() -> Result<Args, String> {
    let mut a = Args { missions: 200, seed: 1, counts: vec![50, 100, 200, 500, 1000], config: None };
    let mut it = std::env::args().skip(1);
    let number = |flag: &str, v: &str| v.trim().parse::<u64>().map_err(|e| format!("{flag} {v}: {e}"));
    while let Some(flag) = it.next() {
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--missions" => a.missions = number(&flag, &value)?,
            "--seed" => a.seed = number(&flag, &value)?,
            "--counts" => {
                a.counts = value
                    .split(',')
                    .map(|c| c.trim().parse::<i64>().map_err(|e| format!("--counts {value}: '{c}': {e}")))
                    .collect::<Result<_, _>>()?;
            }
            "--config" => a.config = Some(value),
            other => return Err(format!("unknown flag {other} (expected --missions, --seed, --counts, --config)")),
        }
    }
    if a.missions == 0 {
        return Err("--missions 0: must be >= 1".into());
    }
    Ok(a)
}

fn main() {
    let a = args().unwrap_or_else(|e| {
        eprintln!("particle_count: {e}");
        std::process::exit(2)
    });
    let base = match &a.config {
        Some(path) => Config::from_toml_str(&std::fs::read_to_string(path).unwrap(), path).unwrap(),
        None => Config::baseline(),
    };
    let threads = rayon::current_num_threads() as f64;
    let mut rows = Vec::new();
    for &count in &a.counts {
        let config = base.clone().with_override("estimator.particles", toml::Value::Integer(count)).unwrap();
        let prep = Prepared::new(config).unwrap();
        for estimator in [Estimator::Pf, Estimator::PfNaps] {
            let t = Instant::now();
            let flown: Vec<_> = (0..a.missions)
                .into_par_iter()
                .map(|mission| {
                    let seed = MissionSeed { master: a.seed, mission };
                    let world = sample_world(&prep.config, &seed);
                    let mut flight = Flight::new(&prep, &world, &seed, estimator).unwrap();
                    while flight.step().unwrap().is_some() {}
                    (flight.record().success, flight.particle_diagnostics().unwrap())
                })
                .collect();
            let ms = 1e3 * t.elapsed().as_secs_f64() * threads / a.missions as f64;
            let successes = flown.iter().filter(|(s, _)| *s).count() as u64;
            let steps: u64 = flown.iter().map(|(_, d)| u64::from(d.steps)).sum();
            let resamplings: u64 = flown.iter().map(|(_, d)| u64::from(d.resamplings)).sum();
            let mean_ess =
                flown.iter().map(|(_, d)| d.mean_ess_fraction * f64::from(d.steps)).sum::<f64>() / steps.max(1) as f64;
            let min_ess = flown.iter().map(|(_, d)| d.min_ess_fraction).fold(1.0, f64::min);
            let failed: u64 = flown.iter().map(|(_, d)| d.failed_particles).sum();
            let (lo, hi) = Proportion { n: a.missions, successes }.wilson(1.959_963_984_540_054);
            eprintln!(
                "particles {count:>5} {:<8} success {successes:>4}/{} resampled {:>5.1} % of steps, \
                 mean ESS/N {mean_ess:.3}, {ms:.1} ms per mission",
                estimator.name(),
                a.missions,
                100.0 * resamplings as f64 / steps.max(1) as f64
            );
            rows.push(json!({
                "particles": count,
                "estimator": estimator.name(),
                "missions": a.missions,
                "successes": successes,
                "rate": successes as f64 / a.missions as f64,
                "wilson_low": lo,
                "wilson_high": hi,
                "steps": steps,
                "resampled_fraction": resamplings as f64 / steps.max(1) as f64,
                "mean_ess_fraction": mean_ess,
                "min_ess_fraction": min_ess,
                "failed_particles": failed,
                "ms_per_mission": ms,
            }));
        }
    }
    let out = json!({ "seed": a.seed, "threads": threads, "rows": rows });
    println!("{}", serde_json::to_string_pretty(&out).unwrap());
}
