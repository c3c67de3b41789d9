//! `naps mrclam`: the UTIAS MRCLAM datasets (real data) — calibrate the camera,
//! check its detection models, fly the estimators.
use super::Failure;
use super::common::{OutKind, check_outputs, write_atomic, write_json};
use naps_mrclam::{CalibrateOptions, DATASET6_PROFILE, Dataset, MrclamError, SensorProfile, calibrate};
use naps_realdata::{self as realdata, DetectionSet, MapChange, RealDataOptions, RealEstimator};
use std::path::PathBuf;

/// The help text after the subcommands of `naps mrclam`.
const AFTER_HELP: &str = "\
The UTIAS Multi-Robot Cooperative Localization and Mapping datasets (Leung, Halpern,
Barfoot, Liu, IJRR 30(8) 2011): any of the nine dataset directories, as distributed
(Barcodes.dat, Landmark_Groundtruth.dat, Robot{i}_{Groundtruth,Odometry,Measurement}.dat).
docs/REALDATA.md describes the reader's behaviours and the calibrated numbers.

`run` flies the estimators over a robot's log with the barcodes hidden: segments of
--horizon seconds every --segment-every seconds, each flown --seeds times from a perturbed
a-priori map (true tubes + N(0, map-sigma^2)) and an uncertain start (true pose +
N(0, P0)), every estimator on the same draw (paired). Association is scored against the
barcodes, pose against the Vicon truth (docs/REALDATA.md defines every column). The camera
is the --profile (default: the committed dataset-6 calibration, used unchanged on every
dataset). `known` reads the barcodes (the upper bound; its own --known-gate, 0.999, and
robust handling, --known-robust); with --detections landmarks the other robots are removed
by their barcode class (an oracle). --kidnap P,H makes the believed pose jump mid-segment.
--associations FILE writes every detection and what each estimator made of it (JSON lines,
docs/OUTPUT.md), so that anyone can rescore a run from it and the raw barcodes.

`reliability` checks the detection models against what the camera did: for every tube in
every clock frame inside the field of view (seen from the Vicon pose, occluded ones kept),
the P_D each model predicts (scalar: naps' prior v; table: the profile's P_D(r, b) with the
blind masks; two_state: naps_pd's chain) against whether the frame holds a detection of that
tube; bins, Brier score and log loss, and with --svg the diagram.

`calibrate` measures the camera against the Vicon ground truth: the field of view, per-robot
blind bearings, P_D by range and bearing on the camera clock (unlogged empty frames put
back), range and bearing noise by range, and P(detect | detected before) vs
P(detect | missed before). It writes the profile as commented TOML (to --out, else to
stdout).

A malformed file is reported with its name, line number, field and text (exit 2).

Examples:
  naps mrclam calibrate --data fixtures/mrclam/dataset6-excerpt --robots 1,2 --out out/excerpt-profile.toml
  naps mrclam run --data fixtures/mrclam/dataset6-excerpt --robots 2 --seeds 2 --horizon 30 --segment-every 10 --skip 5
  naps mrclam reliability --data fixtures/mrclam/dataset6-excerpt --svg out/reliability.svg";

/// Arguments of `naps mrclam` (help text in [`AFTER_HELP`]).
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub(crate) struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(Debug, clap::Subcommand)]
enum Sub {
    /// Calibrate the camera of a dataset against its ground truth; write the sensor profile (TOML).
    Calibrate(CalibrateArgs),
    /// Fly the estimators over the robots' logs with the barcodes hidden; score association and pose.
    Run(Box<RunArgs>),
    /// The detection models (scalar, table, two-state) against the detections: a reliability diagram.
    Reliability(ReliabilityArgs),
}

/// The recorded data a command reads: the dataset, its sensor profile, the robots.
#[derive(Debug, clap::Args)]
struct Recorded {
    /// The dataset directory.
    #[arg(long, value_name = "DIR")]
    data: PathBuf,

    /// The sensor profile (default: the committed dataset-6 calibration).
    #[arg(long, value_name = "FILE")]
    profile: Option<PathBuf>,

    /// The robots, comma-separated (default: all of the dataset's).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    robots: Option<Vec<u32>>,
}

impl Recorded {
    /// The dataset and the profile, read.
    fn load(&self) -> Result<(Dataset, SensorProfile), Failure> {
        Ok((Dataset::from_dir(&self.data).map_err(failure)?, load_profile(self.profile.as_deref())?))
    }
}

/// Records of a file that came out of time order (the reader re-sorts them, stably).
#[derive(Debug, serde::Serialize)]
struct Reordered {
    /// The file.
    file: String,
    /// Records earlier than the record before them.
    out_of_order: usize,
}

/// Every file of `robots` (default: all) with records out of time order.
fn reordered(data: &Dataset, dir: &std::path::Path, robots: Option<&[u32]>) -> Vec<Reordered> {
    let mut out = Vec::new();
    for log in data.robots.iter().filter(|r| robots.is_none_or(|ids| ids.contains(&r.id))) {
        for (kind, report) in ["Groundtruth", "Odometry", "Measurement"].iter().zip(&log.reports) {
            if report.out_of_order > 0 {
                let file = dir.join(format!("Robot{}_{kind}.dat", log.id)).display().to_string();
                out.push(Reordered { file, out_of_order: report.out_of_order });
            }
        }
    }
    out
}

/// One line on what the reader re-sorted.
fn reordered_line(list: &[Reordered]) -> String {
    if list.is_empty() {
        return "input:    every record in time order\n".to_string();
    }
    let total: usize = list.iter().map(|r| r.out_of_order).sum();
    let files: Vec<String> = list.iter().map(|r| format!("{} {}", r.file, r.out_of_order)).collect();
    format!("input:    {total} record(s) out of time order, re-sorted by time: {}\n", files.join(", "))
}

/// The JSON of `naps mrclam run`: the report and what the reader re-sorted.
#[derive(serde::Serialize)]
struct RunJson<'a> {
    #[serde(flatten)]
    report: &'a realdata::report::Report,
    reordered: Vec<Reordered>,
}

#[derive(Debug, clap::Args)]
struct ReliabilityArgs {
    #[command(flatten)]
    recorded: Recorded,

    /// Occluded tubes: keep (what the estimator faces) or drop (what the table was fitted on).
    #[arg(long, default_value = "keep", value_parser = ["keep", "drop"])]
    occluded: String,

    /// Write the diagram as an SVG.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,

    /// Write the bins and scores as JSON.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

/// The defaults of `naps mrclam run`: the library's, written once
/// (`RealDataOptions::default()`).
static DEFAULTS: std::sync::LazyLock<RealDataOptions> = std::sync::LazyLock::new(RealDataOptions::default);

#[derive(Debug, clap::Args)]
// Negative numbers reach the value parser and the validation, which name the flag.
#[command(allow_negative_numbers = true)]
struct RunArgs {
    #[command(flatten)]
    recorded: Recorded,

    /// Draws (map and start) per segment.
    #[arg(long, default_value_t = DEFAULTS.seeds)]
    seeds: u64,

    /// The master seed.
    #[arg(long, default_value_t = DEFAULTS.master_seed)]
    seed: u64,

    /// σ of the a-priori map's tubes, metres.
    #[arg(long, default_value_t = DEFAULTS.map_sigma)]
    map_sigma: f64,

    /// σ of the start position, metres.
    #[arg(long, default_value_t = DEFAULTS.start_sigma[0])]
    start_sigma: f64,

    /// σ of the start heading, radians.
    #[arg(long, default_value_t = DEFAULTS.start_sigma[1])]
    start_heading_sigma: f64,

    /// The estimators, comma-separated: known, dr, nn, jcbb, pos, ums, naps, naps_pd (default: all).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    estimators: Option<Vec<RealEstimator>>,

    /// Detections given: all (other robots are clutter) or landmarks (robots removed by barcode: an oracle).
    #[arg(long, default_value = "all", value_parser = ["all", "landmarks"])]
    detections: String,

    /// Map change: none, removed (one tube seen in the segment left out of the map), phantom (one added 0.18 m from one).
    #[arg(long, default_value = "none", value_parser = ["none", "removed", "phantom"])]
    map_change: String,

    /// Segment length, seconds.
    #[arg(long, default_value_t = DEFAULTS.horizon)]
    horizon: f64,

    /// A segment starts every this many seconds.
    #[arg(long, default_value_t = DEFAULTS.segment_every)]
    segment_every: f64,

    /// The first segment starts this long after the robot's first frame.
    #[arg(long, default_value_t = DEFAULTS.skip)]
    skip: f64,

    /// λ of the tree, nats per match (docs/REALDATA.md derives 6 from P_D and the clutter density).
    #[arg(long, default_value_t = DEFAULTS.match_weight)]
    match_weight: f64,

    /// A scenario TOML whose estimator.* and negative_info.* keys override the baseline's.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,

    /// The gate of `known`'s labelled pairs, a probability (docs/REALDATA.md, "A sound `known`"; the first round's was 0.95).
    #[arg(long, default_value_t = DEFAULTS.known.gate)]
    known_gate: f64,

    /// `known`'s robust handling (Huber-weighted tail, recovery of a drifted state): on, or off (the plain gated EKF).
    #[arg(long, default_value = "on", value_parser = ["on", "off"])]
    known_robust: String,

    /// The kidnapped variant: the believed pose jumps mid-segment by an offset drawn from N(0, diag(P², P², H²)) (robot frame; P metres, H radians).
    #[arg(long, value_name = "P,H", value_delimiter = ',')]
    kidnap: Option<Vec<f64>>,

    /// Write the report (summary, paired comparisons, every run) as JSON.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,

    /// Write every run's per-detection associations as JSON lines (docs/OUTPUT.md): per run, estimator and frame with a detection, each detection's time, range, bearing and what the ML hypothesis made of it.
    #[arg(long, value_name = "FILE")]
    associations: Option<PathBuf>,

    /// Write an SVG of the first draw of the first N segments of each robot into --svg-dir.
    #[arg(long, value_name = "N", default_value_t = DEFAULTS.pictures)]
    svg: usize,

    /// Where the SVGs go.
    #[arg(long, value_name = "DIR", default_value = "out/mrclam")]
    svg_dir: PathBuf,

    /// Children per parent in the trees: N (the N best by individual score) or `all` (the thesis' tree; slow on real frames).
    #[arg(long, value_name = "N|all", default_value = "30")]
    children: String,

    /// What an unmatched detection becomes in the trees and the single filters: clutter (dropped) or feature (mapped, as in the thesis).
    #[arg(long, default_value = "clutter", value_parser = ["clutter", "feature"])]
    unmatched: String,
}

#[derive(Debug, clap::Args)]
struct CalibrateArgs {
    /// The dataset directory (e.g. MRCLAM_Dataset6, or fixtures/mrclam/dataset6-excerpt).
    #[arg(long, value_name = "DIR")]
    data: PathBuf,

    /// The robots to calibrate on, comma-separated subject numbers (default: every robot
    /// whose files are in DIR).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    robots: Option<Vec<u32>>,

    /// Write the profile to FILE (atomically) and print a summary; without it the profile
    /// goes to stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

fn failure(e: MrclamError) -> Failure {
    match e {
        MrclamError::Io { .. } => Failure::runtime(e),
        _ => Failure::config(e),
    }
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    match args.command {
        Sub::Calibrate(a) => run_calibrate(a),
        Sub::Run(a) => run_run(*a),
        Sub::Reliability(a) => run_reliability(a),
    }
}

fn load_profile(path: Option<&std::path::Path>) -> Result<SensorProfile, Failure> {
    match path {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).map_err(|e| Failure::config(format!("--profile {}: {e}", p.display())))?;
            SensorProfile::from_toml(&text, &p.display().to_string()).map_err(failure)
        }
        None => SensorProfile::from_toml(DATASET6_PROFILE, "the embedded dataset-6 profile").map_err(failure),
    }
}

fn realdata_failure(e: realdata::RealDataError) -> Failure {
    match e {
        realdata::RealDataError::Mrclam(e) => failure(e),
        realdata::RealDataError::Experiment(e) => Failure::runtime(e),
        // An option out of range is named by the flag that set it.
        realdata::RealDataError::Invalid { what, value, rule } => {
            let flag = match what {
                "start_sigma (position)" => "--start-sigma".to_string(),
                "start_sigma (heading)" => "--start-heading-sigma".to_string(),
                "kidnap (position)" | "kidnap (heading)" => "--kidnap".to_string(),
                "seeds" | "map_sigma" | "segment_every" | "horizon" | "skip" | "match_weight" | "estimators"
                | "known_gate" => {
                    format!("--{}", what.replace('_', "-"))
                }
                _ => return Failure::config(format!("{what} = {value}: {rule}")),
            };
            Failure::config(format!("{flag} {value}: {rule} ({what})"))
        }
        e => Failure::config(e),
    }
}

/// The `(flag, path)` pairs that are given, as files to check.
fn files<'a>(outputs: &[(&'static str, &'a Option<PathBuf>)]) -> Vec<(&'static str, &'a std::path::Path, OutKind)> {
    outputs.iter().filter_map(|(flag, p)| p.as_deref().map(|p| (*flag, p, OutKind::File))).collect()
}

fn run_reliability(a: ReliabilityArgs) -> Result<(), Failure> {
    check_outputs(&files(&[("--svg", &a.svg), ("--json", &a.json)]))?;
    let (data, profile) = a.recorded.load()?;
    let r = {
        use realdata::reliability::{Occluded, reliability};
        let occluded = if a.occluded == "drop" { Occluded::Drop } else { Occluded::Keep };
        reliability(&data, &profile, a.recorded.robots.as_deref(), occluded).map_err(realdata_failure)?
    };
    // Stdout after the files: a failure prints nothing there.
    let mut out = r.table();
    if let Some(path) = &a.svg {
        let robots = r.robots.iter().map(u32::to_string).collect::<Vec<_>>().join(",");
        let title = format!("{}, robots {robots}: predicted P_D against detections", data.name);
        write_atomic(path, r.svg(&title).as_bytes())?;
        out.push_str(&format!("diagram:  {}\n", path.display()));
    }
    if let Some(path) = &a.json {
        write_json(path, &r)?;
        out.push_str(&format!("report:   {}\n", path.display()));
    }
    print!("{out}");
    Ok(())
}

fn run_run(a: RunArgs) -> Result<(), Failure> {
    let mut outputs = files(&[("--json", &a.json), ("--associations", &a.associations)]);
    if a.svg > 0 {
        outputs.push(("--svg-dir", &a.svg_dir, OutKind::Dir));
    }
    check_outputs(&outputs)?;
    let (data, profile) = a.recorded.load()?;
    let reordered = reordered(&data, &a.recorded.data, a.recorded.robots.as_deref());
    let options = RealDataOptions {
        robots: a.recorded.robots,
        seeds: a.seeds,
        master_seed: a.seed,
        map_sigma: a.map_sigma,
        start_sigma: [a.start_sigma, a.start_heading_sigma],
        segment_every: a.segment_every,
        horizon: a.horizon,
        skip: a.skip,
        estimators: a.estimators.unwrap_or_else(|| RealEstimator::ALL.to_vec()),
        detections: if a.detections == "landmarks" { DetectionSet::Landmarks } else { DetectionSet::All },
        map_change: match a.map_change.as_str() {
            "removed" => MapChange::Removed,
            "phantom" => MapChange::Phantom,
            _ => MapChange::None,
        },
        match_weight: a.match_weight,
        children: match a.children.as_str() {
            "all" => naps_hypotheses::Children::All,
            n => match n.parse::<usize>() {
                Ok(k) if k >= 1 => naps_hypotheses::Children::Best(k),
                _ => return Err(Failure::config(format!("--children {n:?}: expected a count >= 1 or \"all\""))),
            },
        },
        unmatched: if a.unmatched == "feature" {
            naps_hypotheses::Unmatched::NewFeature
        } else {
            naps_hypotheses::Unmatched::Clutter
        },
        known: realdata::fly::KnownOptions { gate: a.known_gate, robust: a.known_robust == "on" },
        kidnap: match a.kidnap.as_deref() {
            None => None,
            Some([p, h]) => Some([*p, *h]),
            Some(v) => return Err(Failure::config(format!("--kidnap {v:?}: expected two numbers P,H"))),
        },
        associations: a.associations.is_some(),
        pictures: a.svg,
        base: super::common::load_config(a.config.as_deref())?,
        ..RealDataOptions::default()
    };
    let t = std::time::Instant::now();
    let report = realdata::run(&data, &profile, &options, Some(&naps_realdata::pd::model)).map_err(realdata_failure)?;
    let wall = t.elapsed().as_secs_f64();
    // Stdout after the files: a failure prints nothing there.
    let mut out = report.table();
    let runs = report.rows.iter().map(|r| r.run).max().map_or(0, |m| m + 1);
    eprintln!(
        "{runs} runs × {} estimators in {wall:.1} s on {} threads",
        options.estimators.len(),
        rayon::current_num_threads()
    );
    for (e, mean, max, per_frame) in report.timing() {
        eprintln!("  {:<8} {:.3} s per run (max {:.3} s), {:.3} ms per frame", e.name(), mean, max, per_frame);
    }
    eprint!("{}", reordered_line(&reordered));
    if a.svg > 0 && report.pictures.is_empty() {
        eprintln!(
            "note: --svg {} drew nothing: the pictures show naps_pd, naps or pos (the first flown of them), \
             and --estimators named none of them",
            a.svg
        );
    }
    if !report.pictures.is_empty() {
        std::fs::create_dir_all(&a.svg_dir)
            .map_err(|e| Failure::runtime(format!("--svg-dir {}: {e}", a.svg_dir.display())))?;
        for (name, svg) in &report.pictures {
            write_atomic(&a.svg_dir.join(name), svg.as_bytes())?;
        }
        out.push_str(&format!("pictures: {} in {}\n", report.pictures.len(), a.svg_dir.display()));
    }
    if let Some(path) = &a.json {
        write_json(path, &RunJson { report: &report, reordered })?;
        out.push_str(&format!("report:   {}\n", path.display()));
    }
    if let Some(path) = &a.associations {
        let mut text = report.associations.join("\n");
        if !text.is_empty() {
            text.push('\n');
        }
        write_atomic(path, text.as_bytes())?;
        out.push_str(&format!("associations: {} ({} lines)\n", path.display(), report.associations.len()));
    }
    print!("{out}");
    Ok(())
}

fn run_calibrate(a: CalibrateArgs) -> Result<(), Failure> {
    check_outputs(&files(&[("--out", &a.out)]))?;
    let data = Dataset::from_dir(&a.data).map_err(failure)?;
    let reordered = reordered_line(&reordered(&data, &a.data, a.robots.as_deref()));
    let options = CalibrateOptions { robots: a.robots, ..CalibrateOptions::default() };
    let profile = calibrate(&data, &options).map_err(failure)?;
    let text = profile.to_toml();
    match &a.out {
        // The profile on stdout; what the reader re-sorted on stderr.
        None => {
            print!("{text}");
            eprint!("{reordered}");
        }
        Some(out) => {
            write_atomic(out, text.as_bytes())?;
            print!("{}{reordered}", summary(&profile));
            println!("profile:  {}", out.display());
        }
    }
    Ok(())
}

fn summary(p: &SensorProfile) -> String {
    let f = &p.field_of_view;
    let mut s = format!(
        "dataset:  {} (robots {})\nfov:      bearing [{:.3}, {:.3}] rad, range [{:.2}, {:.2}] m ({} detections)\n",
        p.dataset,
        p.robots.iter().map(u32::to_string).collect::<Vec<_>>().join(","),
        f.bearing_min,
        f.bearing_max,
        f.range_min,
        f.range_max,
        f.n
    );
    for r in &p.robot {
        s.push_str(&format!(
            "robot {}:  period {:.4} s, P_D in view {:.3} (n {}), blind {:?}, range sigma {:.3} m, bearing sigma {:.4} rad\n",
            r.id,
            r.period,
            r.in_view.p(),
            r.in_view.n,
            r.blind,
            r.noise.range_sigma,
            r.noise.bearing_sigma
        ));
    }
    s.push_str(&format!(
        "burst:    P(d | d before) {:.3}, P(d | missed before) {:.3}\n",
        p.burst.after_detect.p(),
        p.burst.after_miss.p()
    ));
    s
}
