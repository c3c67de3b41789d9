//! `naps world`: sample one world, print its summary, optionally draw it.
use super::Failure;
use super::common::{OutKind, check_outputs, write_atomic};
use naps_plot::render::world_svg;
use naps_scenario::{Compass8, Config, Ingress, MissionSeed, World, sample_world, survey_length};
use std::path::PathBuf;

/// The help text after the options of `naps world`.
const AFTER_HELP: &str = "\
The picture is Figure 4-1 of the thesis: true features (red), a-priori means
with their 95% ellipses (blue), the planned survey (green), the target (circled
cross), the nominal start with the 95% ellipse of the initial position, and the
true start.

The world is a pure function of the configuration and of the seed pair
(--seed, --mission): the same pair gives the same a-priori map, true features,
target, start and survey on every machine and run (docs/REPRODUCIBILITY.md).

Example:
  naps world --seed 1 --svg docs/world.svg";

/// Arguments of `naps world` (help text in [`AFTER_HELP`]).
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
// Negative numbers reach the value parser, which names the flag and the value.
#[command(allow_negative_numbers = true)]
pub(crate) struct Args {
    /// A configuration file merged over the baseline (default: the baseline).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,

    /// The master seed of the experiment.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,

    /// The index of the mission within the experiment.
    #[arg(long, value_name = "K", default_value_t = 0)]
    mission: u64,

    /// Write the picture (true features, a-priori means with 95% ellipses,
    /// planned survey, target, start) as SVG to OUT (written to a temporary
    /// file, then renamed, so OUT is never half-written; a device such as
    /// /dev/stdout is written in place).
    #[arg(long, value_name = "OUT")]
    svg: Option<PathBuf>,
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    let (config, source) = match &args.config {
        Some(path) => (Config::from_file(path).map_err(Failure::config)?, path.display().to_string()),
        None => (Config::baseline(), "baseline".to_string()),
    };
    if let Some(out) = &args.svg {
        check_outputs(&[("--svg", out, OutKind::File)])?;
    }
    let seed = MissionSeed::new(args.seed, args.mission);
    let world = sample_world(&config, &seed);
    // Stdout after the picture is written: a failure prints nothing there.
    let mut text = summary(&world, &config, &seed, &source);
    if let Some(out) = &args.svg {
        let title = format!(
            "GROUND TRUTH with planned path, features: {} (seed {}, mission {})",
            world.n_features(),
            seed.master,
            seed.mission
        );
        write_atomic(out, world_svg(&world, &config, &title).as_bytes())?;
        text.push_str(&format!("svg:           {}\n", out.display()));
    }
    print!("{text}");
    Ok(())
}

fn summary(world: &World, config: &Config, seed: &MissionSeed, source: &str) -> String {
    let w = &config.world;
    let r = &config.robot;
    let mut s = String::new();
    let mut line = |text: String| {
        s.push_str(&text);
        s.push('\n');
    };
    line(format!("config:        {source} (fingerprint {})", config.fingerprint()));
    line(format!(
        "seeds:         master {}, mission {} (one PCG64 stream per purpose, docs/REPRODUCIBILITY.md)",
        seed.master, seed.mission
    ));
    line(format!(
        "field:         {} x {} features, spacing {} m, offset {} x spacing, feature sigma {} m E / {} m N",
        w.rows, w.cols, w.spacing, w.offset, w.feature_sigma_e, w.feature_sigma_n
    ));
    line(format!("visibility:    {} (clutter rate {} per scan)", w.visibility, w.clutter_rate));
    if let (Some(prior), Some(truth)) = (world.target_prior(), world.target_true()) {
        let cols = w.cols.max(1);
        line(format!(
            "target:        feature {} (row {}, column {}): true ({:.3}, {:.3}), a-priori ({:.3}, {:.3}), {:.3} m apart",
            world.target,
            world.target / cols,
            world.target % cols,
            truth[0],
            truth[1],
            prior.mean[0],
            prior.mean[1],
            (truth - prior.mean).norm()
        ));
    }
    let ns = world.nominal_start;
    let [se, sn, st] = r.initial_sigma;
    let k = r.initial_sigma_scale;
    line(format!(
        "nominal start: ({:.3}, {:.3}) heading {:.2} deg, sigma {} m E / {} m N / {} deg",
        ns.x,
        ns.y,
        ns.theta.to_degrees(),
        k * se,
        k * sn,
        k * st
    ));
    if config.mission.ingress == Ingress::Compass8 {
        let turn = world.ingress.turn;
        line(format!(
            "ingress:       heading {} (the plan turned by {} deg about ({}, {}); the start sigma along the turned axes)",
            Compass8::NORTH.turned_by(turn).name(),
            45 * turn.index(),
            world.ingress.centre[0],
            world.ingress.centre[1]
        ));
    }
    if let Some(a) = world.approach {
        line(format!(
            "approach:      from the {}: first to the point {} m {} of the target, then to the target",
            a.from.name(),
            a.distance,
            a.from.name()
        ));
    }
    let ts = world.true_start;
    line(format!(
        "true start:    ({:.3}, {:.3}) heading {:.2} deg, {:.3} m from nominal",
        ts.x,
        ts.y,
        ts.theta.to_degrees(),
        (ts.position() - ns.position()).norm()
    ));
    line(format!(
        "survey:        plan {}, {} waypoints every {} m, {:.1} m long",
        config.mission.plan.as_str(),
        world.survey.len(),
        config.mission.waypoint_spacing,
        survey_length(config)
    ));
    s
}
