//! `naps run`: the main job — paired Monte Carlo missions per scorer.

use super::Failure;
use super::common::{load_config, progress_bar};
use naps_experiment::run::{RunPlan, RunSummary, fly_missions, summarize};
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `naps run`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Every scorer flies the same worlds: mission i of seed S has the same true map, start, odometry
noise, detections and measurement noise for POS, NAPS and UMS, so the NAPS − POS difference is a
paired comparison (interval from the paired standard error; McNemar's exact test).

Results are the same bytes for any thread count (RAYON_NUM_THREADS) and any machine.

Examples:
  naps run                                  # baseline, default missions, all three scorers
  naps run --missions 5000 --scorers pos,naps --json > baseline.json
  naps run --config my.toml --ni grid")]
// Negative numbers reach the value parser, which names the flag and the value.
#[command(allow_negative_numbers = true)]
pub(crate) struct Args {
    /// Configuration file (TOML), merged over the embedded baseline.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Missions per scorer.
    #[arg(long, short = 'n', default_value_t = 1000)]
    missions: u64,
    /// Master seed; mission i uses (seed, i).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Index of the first mission (to continue or split a run).
    #[arg(long, default_value_t = 0)]
    first: u64,
    /// Comma-separated scorers: pos, naps, ums.
    #[arg(long, value_delimiter = ',', default_value = "pos,naps,ums", value_parser = parse_scorer)]
    scorers: Vec<Scorer>,
    /// Override the negative-information method of the configuration.
    #[arg(long, value_parser = ["exact", "monte_carlo", "grid"])]
    ni: Option<String>,
    /// Print one JSON object (schema in docs/OUTPUT.md) instead of the table.
    #[arg(long)]
    json: bool,
}

fn parse_scorer(s: &str) -> Result<Scorer, String> {
    s.parse()
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    let mut config = load_config(args.config.as_deref())?;
    if let Some(ni) = &args.ni {
        config =
            config.with_override("negative_info.method", toml::Value::String(ni.clone())).map_err(Failure::config)?;
    }
    if args.missions == 0 {
        return Err(Failure::config("--missions = 0: must be >= 1"));
    }
    let mut scorers = args.scorers.clone();
    scorers.dedup();
    if scorers.is_empty() {
        return Err(Failure::config("--scorers is empty: name at least one of pos, naps, ums"));
    }
    let prep = Prepared::new(config).map_err(Failure::config)?;
    let plan = RunPlan { seed: args.seed, first: args.first, count: args.missions, scorers };
    let bar = progress_bar(plan.count, "missions");
    let started = Instant::now();
    let records = fly_missions(&prep, &plan, &|done| bar.set_position(done)).map_err(Failure::runtime)?;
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
