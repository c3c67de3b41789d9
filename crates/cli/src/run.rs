//! `naps run`: the main job — paired Monte Carlo missions per estimator.

use super::common::Failure;
use super::common::{load_config, progress_bar};
use naps_experiment::Estimator;
use naps_experiment::mission::MissionRecord;
use naps_experiment::run::{RunPlan, RunSummary, fly_missions, summarize};
use naps_experiment::tree_config::Prepared;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `naps run`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Every estimator flies the same worlds: mission i of seed S has the same true map, start, odometry
noise, detections and measurement noise for each, so the NAPS − POS difference is a paired
comparison (interval from the paired standard error; McNemar's exact test).

Estimators: the hypothesis tree under a scorer — pos (positive-only), naps (positive and negative
information), ums (Unseen Match Scale) — or an estimator a user would pick instead: the
single-hypothesis EKFs nn (greedy nearest neighbour) and jcbb (joint compatibility branch and
bound), and the Rao-Blackwellised particle filters pf (no explicit negative information) and
pf_naps (with the factor Π(1 − v̂·P_f) in each particle's weight; `estimator.particles` sets the
count). Each is compared with POS; the others also with NAPS. Time per mission is measured per estimator (wall clock of its
own pass over the missions, times the threads, over the missions).

Results are the same bytes for any thread count (RAYON_NUM_THREADS) and any machine.

Examples:
  naps run                                  # baseline, default missions, all three scorers
  naps run --missions 5000 --scorers pos,naps --json > baseline.json
  naps run --missions 200 --scorers nn,jcbb,pos,naps
  naps run --missions 100 --scorers pos,pf,pf_naps
  naps run --config my.toml --ni grid")]
// Negative numbers reach the value parser, which names the flag and the value.
#[command(allow_negative_numbers = true)]
pub(crate) struct Args {
    /// Configuration file (TOML), merged over the embedded baseline.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Missions per estimator.
    #[arg(long, short = 'n', default_value_t = 1000)]
    missions: u64,
    /// Master seed; mission i uses (seed, i).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Index of the first mission (to continue or split a run).
    #[arg(long, default_value_t = 0)]
    first: u64,
    /// Comma-separated estimators: pos, naps, ums (the tree), nn, jcbb (single-hypothesis), pf, pf_naps (particle filters).
    #[arg(long, value_delimiter = ',', default_value = "pos,naps,ums", value_parser = parse_scorer)]
    scorers: Vec<Estimator>,
    /// Override the negative-information method of the configuration.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(naps_scenario::NiMethod::ALL.map(naps_scenario::NiMethod::as_str)))]
    ni: Option<String>,
    /// Print one JSON object (schema in docs/OUTPUT.md) instead of the table.
    #[arg(long)]
    json: bool,
}

fn parse_scorer(s: &str) -> Result<Estimator, String> {
    s.parse()
}

/// The most missions one command flies per estimator ([choice]: every record
/// of a run is held in memory, a few hundred bytes per mission and
/// estimator; 10⁹ missions are months of CPU already).
pub(crate) const MAX_MISSIONS: u64 = 1_000_000_000;

/// `--missions` within [1, [`MAX_MISSIONS`]], and the missions
/// `first .. first + missions` within the u64 indices.
pub(crate) fn check_missions(missions: u64, first: u64) -> Result<(), Failure> {
    if missions == 0 {
        return Err(Failure::config("--missions = 0: must be >= 1"));
    }
    if missions > MAX_MISSIONS {
        return Err(Failure::config(format!("--missions = {missions}: must be <= {MAX_MISSIONS}")));
    }
    if first.checked_add(missions).is_none() {
        return Err(Failure::config(format!(
            "--first = {first} with --missions = {missions}: --first + --missions must be <= {} (2^64 - 1)",
            u64::MAX
        )));
    }
    Ok(())
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    let mut config = load_config(args.config.as_deref())?;
    if let Some(ni) = &args.ni {
        config =
            config.with_override("negative_info.method", toml::Value::String(ni.clone())).map_err(Failure::config)?;
    }
    check_missions(args.missions, args.first)?;
    let mut scorers: Vec<Estimator> = Vec::new();
    for s in &args.scorers {
        if !scorers.contains(s) {
            scorers.push(*s);
        }
    }
    if scorers.is_empty() {
        return Err(Failure::config("--scorers is empty: name at least one of pos, naps, ums, nn, jcbb, pf, pf_naps"));
    }
    let prep = Prepared::new(config).map_err(Failure::config)?;
    let plan = RunPlan { seed: args.seed, first: args.first, count: args.missions, scorers };
    let bar = progress_bar(plan.count * plan.scorers.len() as u64, "missions");
    let started = Instant::now();
    // One pass per estimator, so each is timed alone; the records are the
    // same as one paired pass (a mission depends on its seed only).
    let threads = rayon::current_num_threads() as f64;
    let mut columns: Vec<Vec<MissionRecord>> = Vec::with_capacity(plan.scorers.len());
    let mut ms_per_mission = Vec::with_capacity(plan.scorers.len());
    for (k, &scorer) in plan.scorers.iter().enumerate() {
        let one = RunPlan { scorers: vec![scorer], ..plan.clone() };
        let offset = k as u64 * plan.count;
        let t = Instant::now();
        let rows = fly_missions(&prep, &one, &|done| bar.set_position(offset + done)).map_err(Failure::runtime)?;
        ms_per_mission.push(1e3 * t.elapsed().as_secs_f64() * threads / plan.count as f64);
        columns.push(rows.into_iter().flatten().collect());
    }
    let records: Vec<Vec<MissionRecord>> =
        (0..plan.count as usize).map(|i| columns.iter().map(|c| c[i].clone()).collect()).collect();
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let summary = summarize(&prep, &plan, &records);
    if args.json {
        let text = serde_json::to_string_pretty(&summary).map_err(Failure::runtime)?;
        println!("{text}");
    } else {
        print_table(&summary, args.config.is_some());
    }
    let per_sec = (plan.count as f64 * plan.scorers.len() as f64) / wall.max(1e-9);
    eprintln!("wall time {wall:.1} s on {} threads ({per_sec:.0} missions/s)", rayon::current_num_threads());
    let times: Vec<String> =
        plan.scorers.iter().zip(&ms_per_mission).map(|(s, ms)| format!("{} {ms:.2} ms", s.name())).collect();
    eprintln!("time per mission (wall × threads / missions): {}", times.join(", "));
    Ok(())
}

fn pct(x: f64) -> String {
    format!("{:.1}%", 100.0 * x)
}

fn print_table(s: &RunSummary, custom: bool) {
    println!(
        "NAPS run: {} missions per scorer (missions {}..{}), seed {}, {} config {}, NI {}",
        s.missions,
        s.first_mission,
        s.first_mission + s.missions,
        s.seed,
        if custom { "custom" } else { "baseline" },
        s.config_fingerprint,
        s.ni_method
    );
    println!();
    println!(
        "{:<6} {:>11} {:>7} {:>17} {:>10} {:>9} {:>8} {:>9} {:>8} {:>6}",
        "scorer",
        "successes",
        "rate",
        "95% Wilson",
        "mean dist",
        "true hyp",
        "true ML",
        "consist.",
        "cons. ML",
        "max H"
    );
    for r in &s.series {
        println!(
            "{:<6} {:>11} {:>7} {:>17} {:>8.2} m {:>9} {:>8} {:>9} {:>8} {:>6.1}",
            r.scorer.name(),
            format!("{}/{}", r.successes, r.n),
            pct(r.rate),
            format!("[{}, {}]", pct(r.wilson_low), pct(r.wilson_high)),
            r.mean_final_distance,
            pct(r.true_survival_rate),
            pct(r.true_ml_rate),
            pct(r.consistent_survival_rate),
            pct(r.consistent_ml_rate),
            r.mean_max_hypotheses
        );
    }
    println!();
    println!("{:<6} {:>20} {:>18} {:>16}", "scorer", "survey steps seeing", "survey detections", "seek detections");
    for r in &s.series {
        println!(
            "{:<6} {:>20} {:>18.1} {:>16.1}",
            r.scorer.name(),
            pct(r.survey_seeing_rate),
            r.mean_survey_detections,
            r.mean_seek_detections
        );
    }
    if !s.paired.is_empty() {
        println!();
        for p in &s.paired {
            println!(
                "{} − {}: {:+.1} points, 95% CI [{:+.1}, {:+.1}], McNemar p = {:.3e} ({} won only by {}, {} only by {})",
                p.scorer.name(),
                p.reference.name(),
                100.0 * p.difference,
                100.0 * p.interval_low,
                100.0 * p.interval_high,
                p.mcnemar_p,
                p.table.only_a,
                p.scorer.name(),
                p.table.only_b,
                p.reference.name()
            );
        }
    }
    println!();
    println!("true hyp: the true association history survived to the end; true ML: it was the final ML.");
    println!("consist.: a hypothesis that never matched a detection to a wrong feature survived (new features");
    println!("allowed); cons. ML: the final ML was such a hypothesis. max H: mean of the most hypotheses alive.");
    println!("survey steps seeing: survey steps with at least one detection; detections: mean per mission.");
}
