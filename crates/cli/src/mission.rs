//! `naps mission`: fly and replay one mission.

use super::Failure;
use super::common::{OutKind, check_outputs, load_config, write_atomic};
use naps_experiment::Estimator;
use naps_experiment::mission::{fly, fly_live};
use naps_experiment::tree_config::Prepared;
use naps_plot::replay::{ReplayData, ReplayOptions};
use naps_scenario::rng::MissionSeed;
use naps_scenario::sample_world;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `naps mission`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Mission K of seed S is the same world and noise as mission K of `naps run --seed S`, so a
mission that a run counted as a failure can be replayed and looked at.

Examples:
  naps mission --seed 1 --mission 7 --scorer pos --svg pos7.svg
  naps mission --scorer naps --trace trace.json
  naps mission --seed 1 --mission 0 --scorer naps --html replay.html

--html writes one self-contained page (no network: inline script and style,
the data embedded): a step slider and play/pause, every live hypothesis per
step coloured by rank, the footprint, the detections and what the selected
hypothesis assigned them to; click a hypothesis for its score terms and the
features behind its negative information. Open it in any browser.")]
// Negative numbers reach the value parser, which names the flag and the value.
#[command(allow_negative_numbers = true)]
pub(crate) struct Args {
    /// Configuration file (TOML), merged over the embedded baseline.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Mission index within the seed.
    #[arg(long, default_value_t = 0)]
    mission: u64,
    /// Estimator: pos, naps, ums (the tree), nn, jcbb (single-hypothesis) or pf, pf_naps (particle filters).
    #[arg(long, default_value = "naps", value_parser = |s: &str| s.parse::<Estimator>())]
    scorer: Estimator,
    /// Override the negative-information method.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(naps_scenario::NiMethod::ALL.map(naps_scenario::NiMethod::as_str)))]
    ni: Option<String>,
    /// Draw the mission (true path, ML path, detections, final hypotheses) as SVG.
    #[arg(long, value_name = "OUT")]
    svg: Option<PathBuf>,
    /// Write the full step-by-step trace as JSON.
    #[arg(long, value_name = "OUT.json")]
    trace: Option<PathBuf>,
    /// Write an interactive replay: one self-contained HTML page.
    #[arg(long, value_name = "OUT.html")]
    html: Option<PathBuf>,
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    let mut config = load_config(args.config.as_deref())?;
    if let Some(ni) = &args.ni {
        config =
            config.with_override("negative_info.method", toml::Value::String(ni.clone())).map_err(Failure::config)?;
    }
    let prep = Prepared::new(config).map_err(Failure::config)?;
    let outputs: Vec<(&str, &std::path::Path, OutKind)> =
        [("--svg", &args.svg), ("--trace", &args.trace), ("--html", &args.html)]
            .into_iter()
            .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p, OutKind::File)))
            .collect();
    check_outputs(&outputs)?;
    // Stdout is written once every file is: a failure prints nothing there.
    let mut out = String::new();
    let seed = MissionSeed { master: args.seed, mission: args.mission };
    let world = sample_world(&prep.config, &seed);
    // A replay records every live hypothesis at every step; the trace is the same either way.
    let (record, trace, live) = if args.html.is_some() {
        let (record, live) = fly_live(&prep, &world, &seed, args.scorer).map_err(Failure::runtime)?;
        (record, live.trace.clone(), Some(live))
    } else {
        let (record, trace) = fly(&prep, &world, &seed, args.scorer, true).map_err(Failure::runtime)?;
        let Some(trace) = trace else { return Err(Failure::runtime("the mission returned no trace")) };
        (record, trace, None)
    };
    let _ = writeln!(
        out,
        "mission {} of seed {} with {}: {} — final distance {:.2} m (success radius {} m)",
        args.mission,
        args.seed,
        args.scorer,
        if record.success { "SUCCESS" } else { "FAILURE" },
        record.final_distance,
        prep.config.mission.success_radius
    );
    let _ = writeln!(
        out,
        "  target feature {} at ({:.2}, {:.2}); {} steps ({} seeking), ended by {:?}",
        world.target,
        world.true_features[world.target][0],
        world.true_features[world.target][1],
        record.steps,
        record.seek_steps,
        record.ending
    );
    let _ = writeln!(
        out,
        "  hypotheses: max {}, final {}; true association history {}",
        record.max_hypotheses,
        record.final_hypotheses,
        match record.true_hypothesis_rank {
            Some(0) => "survived as the ML hypothesis".to_string(),
            Some(r) => format!("survived at rank {r}"),
            None => "did not survive".to_string(),
        }
    );
    let _ = writeln!(
        out,
        "  ML score terms: ΣD = {:.3}, ΣN_f = {}, ΣC_neg = {:.3}; {} detections",
        record.ml_terms.mahalanobis, record.ml_terms.matches, record.ml_terms.negative, record.detections
    );
    // Every output is made before the first is written, so that a failure
    // while making one leaves no other behind.
    let mut files: Vec<(&std::path::Path, Vec<u8>, String)> = Vec::new();
    if let Some(path) = &args.trace {
        let text = serde_json::to_string_pretty(&trace).map_err(Failure::runtime)?;
        files.push((path, text.into_bytes(), format!("  trace written to {}", path.display())));
    }
    // One title for the picture and the replay.
    let title = format!(
        "mission {} of seed {} — {} — {}",
        args.mission,
        args.seed,
        args.scorer,
        if record.success { "success" } else { "failure" }
    );
    if let Some(path) = &args.svg {
        let svg = naps_plot::render::mission_svg(&trace, &prep.config, &title);
        files.push((path, svg.into_bytes(), format!("  picture written to {}", path.display())));
    }
    if let (Some(path), Some(live)) = (&args.html, &live) {
        let title = format!("NAPS replay: {title}");
        let data =
            ReplayData::simulated(live, &prep.config, (args.seed, args.mission), &title, ReplayOptions::default())
                .map_err(Failure::runtime)?;
        let page = naps_plot::replay::page::html(&data).map_err(Failure::runtime)?;
        let line = format!("  replay written to {} ({} kB)", path.display(), page.len().div_ceil(1000));
        files.push((path, page.into_bytes(), line));
    }
    for (path, bytes, line) in files {
        write_atomic(path, &bytes)?;
        let _ = writeln!(out, "{line}");
    }
    print!("{out}");
    Ok(())
}
