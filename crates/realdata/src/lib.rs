//! # naps-realdata — the estimators on recorded data (MRCLAM)
//!
//! Recorded data: the estimators of the mission loop on a real robot's log
//! (the UTIAS MRCLAM datasets, `naps-mrclam`), with the association scored
//! against the barcodes and the pose against the Vicon ground truth.
//!
//! ## The experiment
//!
//! A robot's log is cut into segments ([`setup::segments`]: every
//! `segment_every` s, `horizon` s long, kept when reliable detections of at
//! least two clusters fall inside). Each segment is flown `seeds` times; run
//! `r` draws, from `MissionSeed::new(master, r)`, the a-priori map (each
//! true tube plus `N(0, σ_m² I)`, and the map change if asked) and the believed start
//! (true pose + `N(0, P₀)`, covariance `P₀`) — one draw shared by every
//! estimator, so the comparisons are paired exactly.
//!
//! What each estimator is given is the leak-guarded
//! [`naps_mrclam::EstimatorInput`]: frames on the camera clock (the unlogged
//! empty ones put back), the odometry folded per frame, range and bearing of
//! each detection. The labels and the ground truth reach only the scorer
//! ([`score`]) — and the known-association EKF, which is named as reading
//! the barcodes. With [`DetectionSet::Landmarks`] the other robots'
//! detections are removed *by their label*: an oracle, labelled so.
//!
//! The tree and the single-filter baselines fly through the mission loop's
//! `Navigator` (one seam: the same estimators, configuration and step as the
//! simulator's missions); the sensor keys of their configuration come from
//! the calibrated profile ([`setup::config`]).
//!
//! ## Estimators
//!
//! | name | what | uses |
//! |---|---|---|
//! | `known` | EKF, each tube detection paired with its map tube by its barcode (gated) | **the barcodes** (upper bound) |
//! | `dr` | the odometry from the believed start | nothing |
//! | `nn`, `jcbb` | one EKF, nearest neighbour / JCBB | detections |
//! | `pos`, `ums`, `naps` | the tree, the thesis' scorers (scalar `v̂`, a symmetric sector bounding the field of view) | detections |
//! | `naps_pd` | the tree, NI from the calibrated `P_D(r, b)` with the robot's blind mask and two-state misses | detections + the profile |
pub mod associations;
pub mod fly;
pub mod pd;
pub mod picture;
pub mod reliability;
pub mod report;
pub mod score;
pub mod setup;

use naps_experiment::Estimator;
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::TreeConfig;
use naps_mrclam::{Dataset, FrameOptions, MrclamError, SensorProfile, split};
use naps_scenario::Config;
use naps_scenario::rng::MissionSeed;
use rayon::prelude::*;
use report::{Report, RunRow};
use serde::Serialize;
use std::str::FromStr;

/// What can go wrong in a recorded-data experiment.
#[derive(Debug, thiserror::Error)]
pub enum RealDataError {
    /// Reading or splitting the data failed.
    #[error(transparent)]
    Mrclam(#[from] MrclamError),
    /// An estimator failed (not numerically: a bug or a bad configuration).
    #[error(transparent)]
    Experiment(Box<naps_experiment::ExperimentError>),
    /// A robot asked for that the dataset does not have.
    #[error("robot {robot} is not in the dataset")]
    NoRobot {
        /// The robot.
        robot: u32,
    },
    /// An estimator whose model was not built.
    #[error("estimator {estimator}: its model was not built")]
    NoModel {
        /// The estimator.
        estimator: &'static str,
    },
    /// An option out of range.
    #[error("{what} = {value}: {rule}")]
    Invalid {
        /// The option.
        what: &'static str,
        /// Its value.
        value: String,
        /// The rule.
        rule: &'static str,
    },
}

impl From<naps_experiment::ExperimentError> for RealDataError {
    fn from(e: naps_experiment::ExperimentError) -> Self {
        RealDataError::Experiment(Box::new(e))
    }
}

/// An estimator of a recorded-data run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RealEstimator {
    /// Known association (reads the barcodes).
    Known,
    /// Dead reckoning.
    #[serde(rename = "dr")]
    DeadReckoning,
    /// Nearest neighbour.
    Nn,
    /// JCBB.
    Jcbb,
    /// The tree, positive-only.
    Pos,
    /// The tree, Unseen Match Scale.
    Ums,
    /// The tree, NAPS as in the thesis.
    Naps,
    /// The tree, NAPS with the calibrated detection model.
    NapsPd,
}

impl RealEstimator {
    /// Every estimator, in report order.
    pub const ALL: [RealEstimator; 8] = [
        RealEstimator::Known,
        RealEstimator::DeadReckoning,
        RealEstimator::Nn,
        RealEstimator::Jcbb,
        RealEstimator::Pos,
        RealEstimator::Ums,
        RealEstimator::Naps,
        RealEstimator::NapsPd,
    ];

    /// The name used on the command line and in the outputs.
    pub fn name(&self) -> &'static str {
        match self {
            RealEstimator::Known => "known",
            RealEstimator::DeadReckoning => "dr",
            RealEstimator::Nn => "nn",
            RealEstimator::Jcbb => "jcbb",
            RealEstimator::Pos => "pos",
            RealEstimator::Ums => "ums",
            RealEstimator::Naps => "naps",
            RealEstimator::NapsPd => "naps_pd",
        }
    }

    /// The simulator's estimator of the same name, when there is one.
    pub fn simulated(&self) -> Option<Estimator> {
        match self {
            RealEstimator::Nn => Some(Estimator::Nn),
            RealEstimator::Jcbb => Some(Estimator::Jcbb),
            RealEstimator::Pos => Some(Estimator::Pos),
            RealEstimator::Ums => Some(Estimator::Ums),
            RealEstimator::Naps => Some(Estimator::Naps),
            RealEstimator::Known | RealEstimator::DeadReckoning | RealEstimator::NapsPd => None,
        }
    }
}

impl FromStr for RealEstimator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        RealEstimator::ALL.iter().copied().find(|e| e.name() == s).ok_or_else(|| {
            let names: Vec<&str> = RealEstimator::ALL.iter().map(RealEstimator::name).collect();
            format!("unknown estimator {s:?}: expected one of {}", names.join(", "))
        })
    }
}

/// Which detections the estimators are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DetectionSet {
    /// Every detection: the other robots are clutter.
    All,
    /// Tube detections only — removed by the barcode's class: an oracle.
    Landmarks,
}

/// A change of the a-priori map against the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MapChange {
    /// The map has every tube.
    None,
    /// One tube seen in the segment is missing from the map.
    Removed,
    /// A phantom tube 0.18 m from one seen in the segment.
    Phantom,
}

/// How a recorded-data experiment runs.
#[derive(Debug, Clone)]
pub struct RealDataOptions {
    /// The robots (`None`: all of the dataset's).
    pub robots: Option<Vec<u32>>,
    /// Draws per segment.
    pub seeds: u64,
    /// The master seed.
    pub master_seed: u64,
    /// σ_m of the a-priori map, metres.
    pub map_sigma: f64,
    /// σ of the start prior: position (m), heading (rad).
    pub start_sigma: [f64; 2],
    /// A segment starts every this many seconds …
    pub segment_every: f64,
    /// … lasts this long …
    pub horizon: f64,
    /// … the first this long after the robot's first frame (the stationary start).
    pub skip: f64,
    /// Ground truth is interpolated over gaps up to this, seconds.
    pub max_groundtruth_gap: f64,
    /// The estimators.
    pub estimators: Vec<RealEstimator>,
    /// The detections given.
    pub detections: DetectionSet,
    /// The map change.
    pub map_change: MapChange,
    /// λ of the tree (nats per match).
    pub match_weight: f64,
    /// Which joint assignments become children in the trees.
    pub children: naps_hypotheses::Children,
    /// What an unmatched detection becomes in the trees.
    pub unmatched: naps_hypotheses::Unmatched,
    /// How `known` treats its labelled pairs (gate, robust handling).
    pub known: fly::KnownOptions,
    /// The kidnapped variant: σ of the believed pose's jump mid-segment,
    /// position (m) and heading (rad); `None`: no jump.
    pub kidnap: Option<[f64; 2]>,
    /// Keep every run's per-detection associations ([`report::Report::associations`]).
    pub associations: bool,
    /// Draw an SVG of the first draw of this many segments per robot.
    pub pictures: usize,
    /// The estimator keys (`estimator.*`, `negative_info.*`); the sensor keys come from the profile.
    pub base: Config,
}

impl Default for RealDataOptions {
    fn default() -> Self {
        Self {
            robots: None,
            seeds: 4,
            master_seed: 1,
            map_sigma: 0.10,
            start_sigma: [1.0, 0.3],
            segment_every: 30.0,
            horizon: 120.0,
            skip: 30.0,
            max_groundtruth_gap: 0.25,
            estimators: RealEstimator::ALL.to_vec(),
            detections: DetectionSet::All,
            map_change: MapChange::None,
            match_weight: 6.0,
            children: naps_hypotheses::Children::Best(30),
            unmatched: naps_hypotheses::Unmatched::Clutter,
            known: fly::KnownOptions::default(),
            kidnap: None,
            associations: false,
            pictures: 0,
            base: Config::baseline(),
        }
    }
}

impl RealDataOptions {
    fn validate(&self) -> Result<(), RealDataError> {
        let bad = |what: &'static str, v: f64, rule| Err(RealDataError::Invalid { what, value: v.to_string(), rule });
        if self.seeds == 0 {
            return bad("seeds", 0.0, "must be at least 1");
        }
        // [choice] a bound, so that a mistyped count is refused rather than
        // flown for ever (a run per segment and seed; 10⁶ is years of CPU).
        if self.seeds > 1_000_000 {
            return Err(RealDataError::Invalid {
                what: "seeds",
                value: self.seeds.to_string(),
                rule: "must be at most 1000000",
            });
        }
        if !(self.map_sigma.is_finite() && self.map_sigma >= 0.0) {
            return bad("map_sigma", self.map_sigma, "must be finite and >= 0");
        }
        if !(self.known.gate > 0.0 && self.known.gate < 1.0) {
            return bad("known_gate", self.known.gate, "must be within (0, 1)");
        }
        if let Some([p, h]) = self.kidnap {
            for (what, v) in [("kidnap (position)", p), ("kidnap (heading)", h)] {
                if !(v.is_finite() && v >= 0.0) {
                    return bad(what, v, "must be finite and >= 0");
                }
            }
        }
        for (what, v) in
            [("start_sigma (position)", self.start_sigma[0]), ("start_sigma (heading)", self.start_sigma[1])]
        {
            if !(v.is_finite() && v > 0.0) {
                return bad(what, v, "must be finite and > 0");
            }
        }
        for (what, v) in [("segment_every", self.segment_every), ("horizon", self.horizon)] {
            if !(v.is_finite() && v > 1.0) {
                return bad(what, v, "must be finite and > 1 s");
            }
        }
        if !(self.skip.is_finite() && self.skip >= 0.0) {
            return bad("skip", self.skip, "must be finite and >= 0");
        }
        if !(self.match_weight.is_finite() && self.match_weight >= 0.0) {
            return bad("match_weight", self.match_weight, "must be finite and >= 0");
        }
        if self.estimators.is_empty() {
            return Err(RealDataError::Invalid { what: "estimators", value: "[]".into(), rule: "name at least one" });
        }
        Ok(())
    }
}

/// Which run a flight belongs to.
#[derive(Debug, Clone, Copy)]
pub struct RunIdentity {
    /// The run index.
    pub run: u64,
    /// The robot.
    pub robot: u32,
    /// Its segment.
    pub segment: usize,
    /// The draw within the segment.
    pub seed: u64,
}

/// Builds the `naps_pd` tree configuration of one robot (the detection
/// model), given the thesis tree's configuration. Kept behind a function so
/// the experiment does not depend on how the model is built.
pub type PdModel = dyn Fn(&Prepared, &SensorProfile, u32) -> Result<TreeConfig, RealDataError> + Sync;

/// Runs the experiment: every robot's segments × seeds × estimators.
///
/// # Errors
/// A [`RealDataError`] for bad options, a robot not in the data, or a
/// failing estimator (numerical deaths are outcomes, not errors).
pub fn run(
    dataset: &Dataset,
    profile: &SensorProfile,
    options: &RealDataOptions,
    pd_model: Option<&PdModel>,
) -> Result<Report, RealDataError> {
    options.validate()?;
    if profile.odometry.windows == 0 {
        return Err(RealDataError::Invalid {
            what: "profile odometry.windows",
            value: "0".into(),
            rule: "the profile has no odometry calibration: recalibrate with `naps mrclam calibrate`",
        });
    }
    let config = setup::config(&options.base, profile, options.match_weight);
    let prep = Prepared::new(config)?;
    let field = setup::Field::of(dataset);
    let robots: Vec<u32> = match &options.robots {
        Some(r) => r.clone(),
        None => dataset.robots.iter().map(|r| r.id).collect(),
    };
    let mut rows = Vec::new();
    let mut pictures = Vec::new();
    let mut lines = Vec::new();
    let mut run_index = 0u64;
    for &robot in &robots {
        let (input, labels) = split(dataset, robot, &FrameOptions::default())?;
        let truth = setup::truths(dataset, &field, &input, &labels, options.max_groundtruth_gap)?;
        let segments = setup::segments(dataset, &field, &input, &truth, options);
        let naps_pd = match (options.estimators.contains(&RealEstimator::NapsPd), pd_model) {
            (true, Some(m)) => Some(m(&prep, profile, robot)?),
            (true, None) => return Err(RealDataError::NoModel { estimator: "naps_pd" }),
            (false, _) => None,
        };
        let naps_pd = naps_pd.map(|c| TreeConfig { children: options.children, unmatched: options.unmatched, ..c });
        let models = fly::Models {
            prep: &prep,
            naps_pd,
            profile,
            set: options.detections,
            children: options.children,
            unmatched: options.unmatched,
            known: options.known,
        };
        let jobs: Vec<(usize, u64, u64)> = (0..segments.len())
            .flat_map(|s| (0..options.seeds).map(move |k| (s, k)))
            .map(|(s, k)| {
                let r = run_index;
                run_index += 1;
                (s, k, r)
            })
            .collect();
        let drawn = [RealEstimator::NapsPd, RealEstimator::Naps, RealEstimator::Pos]
            .into_iter()
            .find(|e| options.estimators.contains(e));
        type Job = (Vec<RunRow>, Option<(String, String)>, Vec<String>);
        let out: Result<Vec<Job>, RealDataError> = jobs
            .par_iter()
            .map(|&(s, k, r)| {
                let segment = &segments[s];
                let seed = MissionSeed::new(options.master_seed, r);
                let detected = setup::detected_tubes(segment, &truth);
                let draw = setup::draw(&field, segment, &seed, options, &detected);
                let mut flown = Vec::new();
                for &e in &options.estimators {
                    let t = std::time::Instant::now();
                    let f = fly::fly(e, &models, &input, &truth, segment, &draw, &seed)?;
                    flown.push((e, f, t.elapsed().as_secs_f64()));
                }
                let known = flown.iter().find(|(e, _, _)| *e == RealEstimator::Known).map(|(_, f, _)| f);
                let ceiling = score::ceiling(
                    dataset,
                    &field,
                    &input,
                    &truth,
                    segment,
                    &prep.baseline(naps_baselines::Method::NearestNeighbour).noise,
                    options.max_groundtruth_gap,
                );
                let noise = prep.baseline(naps_baselines::Method::NearestNeighbour).noise;
                let from_known = known
                    .map(|k| score::nearest_tube(&field, &input, &truth, segment, &noise, &k.poses))
                    .unwrap_or_default();
                let run = score::RunData {
                    dataset,
                    field: &field,
                    input: &input,
                    truth: &truth,
                    segment,
                    draw: &draw,
                    max_gap: options.max_groundtruth_gap,
                    fov: &profile.field_of_view,
                };
                let picture = match drawn.and_then(|d| flown.iter().find(|(e, _, _)| *e == d)) {
                    Some((e, f, _)) if k == 0 && s < options.pictures => Some((
                        format!("robot{robot}-segment{s:02}-{}.svg", e.name()),
                        picture::run_svg(&run, f, e.name(), known),
                    )),
                    _ => None,
                };
                let ceiling_given = score::ceiling_given(&run, &noise);
                let id = RunIdentity { run: r, robot, segment: s, seed: k };
                let lines = if options.associations {
                    flown
                        .iter()
                        .flat_map(|(e, f, _)| associations::lines(&id, *e, f, &input, segment, &draw, &field))
                        .collect()
                } else {
                    Vec::new()
                };
                let rows = flown
                    .iter()
                    .map(|(e, f, secs)| RunRow {
                        robot,
                        segment: s,
                        seed: k,
                        run: r,
                        start_time: segment.start_time(&input),
                        frames: segment.end_frame - segment.start_frame,
                        estimator: *e,
                        score: score::score(&run, f, known),
                        hypotheses: f.hypotheses,
                        online: f.online.clone(),
                        times: segment.frames(&input).iter().map(|fr| fr.time - segment.start_time(&input)).collect(),
                        ceiling,
                        ceiling_known: from_known,
                        ceiling_given,
                        seconds: *secs,
                    })
                    .collect();
                Ok((rows, picture, lines))
            })
            .collect();
        for (r, p, l) in out? {
            rows.extend(r);
            pictures.extend(p);
            lines.extend(l);
        }
    }
    if rows.is_empty() {
        return Err(RealDataError::Invalid {
            what: "segments",
            value: "0".into(),
            rule: "no segment was kept: each needs ground truth at its start and reliable detections of two clusters (shorten --skip or --horizon)",
        });
    }
    let mut report = Report::new(rows, options);
    report.pictures = pictures;
    report.associations = lines;
    Ok(report)
}
