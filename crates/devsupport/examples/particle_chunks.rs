//! Resumable particle-filter runs for docs/RESULTS.md: per particle count and
//! estimator, missions flown in chunks, one JSON file per chunk (per-mission
//! success bits, the particle diagnostics and the time), files already
//! written skipped; then a summary over the chunks found, with every
//! estimator's success paired against POS and NAPS on the same missions.
//!
//! ```text
//! cargo run --release -p naps-devsupport --example particle_chunks -- fly \
//!     --out DIR --config FILE --counts 200,1000 --estimators pos,naps,pf,pf_naps \
//!     --missions 1000 --chunk 100 [--seed 1] [--from 0]
//! cargo run --release -p naps-devsupport --example particle_chunks -- summary --out DIR [--svg FILE]
//! ```
//!
//! `fly` goes chunk by chunk (missions `k·chunk … (k+1)·chunk − 1`), for
//! each chunk every count and estimator, so that a run stopped early leaves
//! the same missions for every series. The tree estimators (`pos`, `naps`)
//! do not depend on the particle count and are flown once per chunk.
//! `--from F` starts the chunks at mission F instead of 0 (to fill the rest
//! of a shorter chunk: `--from 50 --missions 100 --chunk 50` writes the
//! files `…-000050.json`, missions 50 … 99). Time
//! per mission: wall × threads / missions of the chunk's pass, on a machine
//! shared with other work (an upper bound). `summary` pairs on the missions
//! that every file of a count holds (the common chunks) and prints one JSON
//! object.
#![allow(clippy::unwrap_used)]

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use naps_experiment::Estimator;
use naps_experiment::mission::Flight;
use naps_experiment::stats::{PairedComparison, Proportion};
use naps_experiment::tree_config::Prepared;
use naps_scenario::{Config, MissionSeed, sample_world};
use rayon::prelude::*;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

const Z: f64 = 1.959_963_984_540_054;

fn flag(args: &[String], name: &str) -> Option<String> {
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1).cloned())
}

fn file(out: &Path, count: i64, estimator: Estimator, first: u64) -> PathBuf {
    let label = if estimator.scorer().is_some() { "tree".to_string() } else { format!("p{count:05}") };
    out.join(format!("{label}-{}-{first:06}.json", estimator.name()))
}

fn fly(args: &[String]) {
    let out = PathBuf::from(flag(args, "--out").expect("--out DIR"));
    std::fs::create_dir_all(&out).unwrap();
    let base = match flag(args, "--config") {
        Some(path) => Config::from_toml_str(&std::fs::read_to_string(&path).unwrap(), &path).unwrap(),
        None => Config::baseline(),
    };
    let counts: Vec<i64> =
        flag(args, "--counts").unwrap_or("200".into()).split(',').map(|c| c.trim().parse().unwrap()).collect();
    let estimators: Vec<Estimator> = flag(args, "--estimators")
        .unwrap_or("pf,pf_naps".into())
        .split(',')
        .map(|e| e.trim().parse().unwrap())
        .collect();
    let missions: u64 = flag(args, "--missions").unwrap_or("1000".into()).parse().unwrap();
    let chunk: u64 = flag(args, "--chunk").unwrap_or("100".into()).parse().unwrap();
    let seed: u64 = flag(args, "--seed").unwrap_or("1".into()).parse().unwrap();
    let threads = rayon::current_num_threads() as f64;
    // One prepared configuration per count, for every chunk.
    let preps: Vec<(i64, Prepared)> = counts
        .iter()
        .map(|&count| {
            let config = base.clone().with_override("estimator.particles", toml::Value::Integer(count)).unwrap();
            (count, Prepared::new(config).unwrap())
        })
        .collect();
    let mut first: u64 = flag(args, "--from").unwrap_or("0".into()).parse().unwrap();
    while first < missions {
        let end = (first + chunk).min(missions);
        for (count, prep) in &preps {
            let count = *count;
            for &estimator in &estimators {
                let path = file(&out, count, estimator, first);
                if path.exists() {
                    continue;
                }
                let t = Instant::now();
                let flown: Vec<_> = (first..end)
                    .into_par_iter()
                    .map(|mission| {
                        let seed = MissionSeed { master: seed, mission };
                        let world = sample_world(&prep.config, &seed);
                        let mut flight = Flight::new(prep, &world, &seed, estimator).unwrap();
                        while flight.step().unwrap().is_some() {}
                        (flight.record().success, flight.particle_diagnostics())
                    })
                    .collect();
                let ms = 1e3 * t.elapsed().as_secs_f64() * threads / (end - first) as f64;
                let bits: String = flown.iter().map(|(s, _)| if *s { '1' } else { '0' }).collect();
                let d: Vec<_> = flown.iter().filter_map(|(_, d)| *d).collect();
                let row = json!({
                    "particles": count,
                    "estimator": estimator.name(),
                    "seed": seed,
                    "first": first,
                    "missions": end - first,
                    "config_fingerprint": prep.config.fingerprint(),
                    "success": bits,
                    "steps": d.iter().map(|d| u64::from(d.steps)).sum::<u64>(),
                    "resamplings": d.iter().map(|d| u64::from(d.resamplings)).sum::<u64>(),
                    "ess_fraction_sum": d.iter().map(|d| d.mean_ess_fraction * f64::from(d.steps)).sum::<f64>(),
                    "min_ess_fraction": d.iter().map(|d| d.min_ess_fraction).fold(1.0, f64::min),
                    "failed_particles": d.iter().map(|d| d.failed_particles).sum::<u64>(),
                    "ms_per_mission": ms,
                    "threads": threads,
                });
                let tmp = path.with_extension("tmp");
                std::fs::write(&tmp, serde_json::to_string_pretty(&row).unwrap()).unwrap();
                std::fs::rename(&tmp, &path).unwrap();
                eprintln!("{} {:.1} ms/mission", path.display(), ms);
            }
        }
        first = end;
    }
}

/// Per mission index, success, from a series' chunk files.
fn successes(rows: &BTreeMap<u64, &Value>) -> BTreeMap<u64, bool> {
    rows.iter()
        .flat_map(|(first, r)| {
            r["success"].as_str().unwrap().chars().enumerate().map(move |(k, b)| (first + k as u64, b == '1'))
        })
        .collect()
}

/// The chunks wholly inside the missions `common`.
fn chunks_inside<'a>(r: &BTreeMap<u64, &'a Value>, common: &BTreeMap<u64, bool>) -> Vec<&'a Value> {
    r.values()
        .filter(|v| {
            let f = v["first"].as_u64().unwrap();
            (f..f + v["missions"].as_u64().unwrap()).all(|m| common.contains_key(&m))
        })
        .copied()
        .collect()
}

fn summary(args: &[String]) {
    let out = PathBuf::from(flag(args, "--out").expect("--out DIR"));
    let mut files: Vec<Value> = Vec::new();
    let mut paths: Vec<_> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().path()).collect();
    paths.sort();
    for p in paths.iter().filter(|p| p.extension().is_some_and(|e| e == "json")) {
        files.push(serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap());
    }
    // (count, estimator) → first → row; the tree's rows under count 0.
    let key = |count: i64, e: &str| if e == "pos" || e == "naps" { (0, e.to_string()) } else { (count, e.to_string()) };
    let mut by: BTreeMap<(i64, String), BTreeMap<u64, &Value>> = BTreeMap::new();
    for f in &files {
        let k = key(f["particles"].as_i64().unwrap(), f["estimator"].as_str().unwrap());
        by.entry(k).or_default().insert(f["first"].as_u64().unwrap(), f);
    }
    // One series is one configuration and one seed: chunks flown under another are not pooled.
    for ((count, e), rows) in &by {
        let mut ids: Vec<_> =
            rows.values().map(|r| (r["config_fingerprint"].as_str().unwrap_or(""), r["seed"].as_u64())).collect();
        ids.sort_unstable();
        ids.dedup();
        if ids.len() > 1 {
            eprintln!("{}: {e} at {count} particles mixes configurations or seeds {ids:?}", out.display());
            std::process::exit(1);
        }
    }
    let counts: std::collections::BTreeSet<i64> = by.keys().map(|(c, _)| *c).filter(|c| *c > 0).collect();
    let mut rows = Vec::new();
    for count in counts {
        for e in ["pf", "pf_naps"] {
            let Some(mine) = by.get(&key(count, e)) else { continue };
            // The missions every series of this count (and the tree) holds.
            let mut common = successes(mine);
            for other in ["pos", "naps", "pf", "pf_naps"] {
                if let Some(o) = by.get(&key(count, other)) {
                    let o = successes(o);
                    common.retain(|m, _| o.contains_key(m));
                }
            }
            let s: Vec<bool> = common.values().copied().collect();
            let n = s.len() as u64;
            let successes_n = s.iter().filter(|b| **b).count() as u64;
            let (lo, hi) = Proportion { n, successes: successes_n }.wilson(Z);
            let mut paired = serde_json::Map::new();
            for other in ["pos", "naps", "pf"] {
                let Some(o) = by.get(&key(count, other)).filter(|_| other != e) else { continue };
                let o = successes(o);
                let mut pc = PairedComparison::default();
                for (m, a) in &common {
                    pc.record(*a, o[m]);
                }
                let (dl, dh) = pc.interval(Z);
                paired.insert(
                    format!("minus_{other}"),
                    json!({
                        "reference_successes": pc.both + pc.only_b,
                        "difference": pc.difference(), "low": dl, "high": dh,
                        "mcnemar_p": pc.mcnemar_p_value(), "only_this": pc.only_a, "only_reference": pc.only_b,
                    }),
                );
            }
            // Diagnostics and time over the chunks wholly inside the common missions.
            let mine_in = chunks_inside(mine, &common);
            let sum = |k: &str| mine_in.iter().map(|v| v[k].as_f64().unwrap()).sum::<f64>();
            let steps = sum("steps");
            let ms_of = |rows: &[&Value]| {
                let m: f64 = rows.iter().map(|v| v["missions"].as_f64().unwrap()).sum();
                rows.iter()
                    .map(|v| v["ms_per_mission"].as_f64().unwrap() * v["missions"].as_f64().unwrap())
                    .sum::<f64>()
                    / m.max(1.0)
            };
            let tree_ms = |t: &str| by.get(&key(0, t)).map(|r| ms_of(&chunks_inside(r, &common)));
            rows.push(json!({
                "particles": count, "estimator": e, "missions": n,
                "first_mission": common.keys().next(), "last_mission": common.keys().last(),
                "successes": successes_n, "rate": successes_n as f64 / n.max(1) as f64, "wilson_low": lo, "wilson_high": hi,
                "paired": paired,
                "diagnostics_missions": sum("missions"),
                "resampled_fraction": sum("resamplings") / steps.max(1.0),
                "mean_ess_fraction": sum("ess_fraction_sum") / steps.max(1.0),
                "min_ess_fraction": mine_in.iter().map(|v| v["min_ess_fraction"].as_f64().unwrap()).fold(1.0, f64::min),
                "failed_particles": sum("failed_particles"),
                "ms_per_mission": ms_of(&mine_in), "pos_ms_per_mission": tree_ms("pos"), "naps_ms_per_mission": tree_ms("naps"),
            }));
        }
    }
    if let Some(svg) = flag(args, "--svg") {
        std::fs::write(svg, count_chart(&rows)).unwrap();
    }
    println!("{}", serde_json::to_string_pretty(&json!({ "rows": rows })).unwrap());
}

/// Success [%] against the particle count (categorical x), PF and PF + NI
/// with ±1.96·SE bars, and POS on the same missions as a reference line.
fn count_chart(rows: &[Value]) -> String {
    use naps_plot::svg::{LineChart, Series, XAxis};
    let counts: Vec<i64> = rows
        .iter()
        .map(|r| r["particles"].as_i64().unwrap())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let point = |r: &Value| {
        let (p, n) = (r["rate"].as_f64().unwrap(), r["missions"].as_f64().unwrap());
        (100.0 * p, 100.0 * Z * (p * (1.0 - p) / n.max(1.0)).sqrt())
    };
    let mut series = Vec::new();
    for (e, name, color) in [("pf", "PF (2.0)", "#9467bd"), ("pf_naps", "PF (2.0) + NI", "#ff7f0e")] {
        let points = counts
            .iter()
            .enumerate()
            .filter_map(|(i, c)| {
                let r = rows.iter().find(|r| r["estimator"] == e && r["particles"].as_i64() == Some(*c))?;
                let (y, err) = point(r);
                Some((i as f64, y, err))
            })
            .collect();
        series.push(Series { name: name.into(), color: Some(color.into()), marker: None, points });
    }
    let pos = counts
        .iter()
        .enumerate()
        .filter_map(|(i, c)| {
            let r = rows.iter().find(|r| r["estimator"] == "pf" && r["particles"].as_i64() == Some(*c))?;
            let m = &r["paired"]["minus_pos"];
            let y = 100.0 * m["reference_successes"].as_f64()? / r["missions"].as_f64()?;
            Some((i as f64, y, 0.0))
        })
        .collect();
    series.push(Series {
        name: "POS (same missions)".into(),
        color: Some("#1f77b4".into()),
        marker: None,
        points: pos,
    });
    let n: Vec<String> = counts
        .iter()
        .filter_map(|c| {
            rows.iter().find(|r| r["particles"].as_i64() == Some(*c)).map(|r| format!("{c}: n = {}", r["missions"]))
        })
        .collect();
    LineChart {
        title: "PF with FastSLAM 2.0's proposal against its particle count".into(),
        x_label: "particles".into(),
        y_label: "Success Percent [%]".into(),
        x_axis: XAxis::Categorical(counts.iter().map(|c| c.to_string()).collect()),
        y_range: None,
        y_bounds: Some((0.0, 100.0)),
        bars: false,
        notes: vec![format!(
            "estimator.particle_proposal = \"measurement\"; missions from 0 of seed 1, paired; bars ±1.96·SE; {}",
            n.join(", ")
        )],
        series,
    }
    .render(720.0, 460.0)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("fly") => fly(&args),
        Some("summary") => summary(&args),
        _ => {
            eprintln!("usage: particle_chunks fly|summary --out DIR …");
            std::process::exit(2)
        }
    }
}
