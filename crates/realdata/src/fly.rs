//! Flying one estimator over one segment: the tree and the single-filter
//! baselines through the mission loop's [`Navigator`] (the same estimators,
//! the same step), the known-association EKF (which reads the labels, and is
//! labelled so) and dead reckoning.

use super::setup::{Draw, Segment, Truth, kept, odometry_cov};
use super::{RealDataError, RealEstimator};
use naps_ekf::{Pairing, SlamState};
use naps_experiment::mission::{Navigator, StepFailure};
use naps_experiment::tree_config::Prepared;
use naps_geometry::{Pose2, RangeBearing};
use naps_hypotheses::{Association, Scan, TreeConfig};
use naps_mrclam::{EstimatorInput, SensorProfile};
use naps_scenario::rng::MissionSeed;

/// What an estimator made of one detection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Assigned {
    /// Matched to a-priori map feature `k` (an index into [`Draw::map`]).
    Map(usize),
    /// Matched to a feature the estimator created earlier.
    Created,
    /// Made into a new feature.
    New,
    /// Left unused: the tree's clutter branch, a single filter's unpaired
    /// detection, or a detection the known-association EKF did not pair.
    Clutter,
    /// Not given to the estimator (the landmarks-only oracle removed it).
    Removed,
}

/// One estimator's flight over a segment.
#[derive(Debug, Clone, Default)]
pub struct Flown {
    /// The estimate after each frame flown (`None` after the estimator died).
    pub poses: Vec<Option<Pose2>>,
    /// Per frame and detection, the ML association at that frame.
    pub online: Vec<Vec<Assigned>>,
    /// Per frame and detection, the final ML hypothesis' association.
    pub final_: Vec<Vec<Assigned>>,
    /// Whether it died before the end.
    pub extinct: bool,
    /// Hypotheses alive at the end (1 for a single filter).
    pub hypotheses: usize,
    /// Per frame: the ML hypothesis' history of the earlier frames is not
    /// the previous ML's (a switch to another lineage; never for one filter).
    pub ml_switched: Vec<bool>,
}

/// The tree configuration of the calibrated-P_D estimator, when it runs.
pub struct Models<'a> {
    /// The scenario configuration prepared once.
    pub prep: &'a Prepared,
    /// The tree configuration of `naps_pd` for this robot (`None`: not flown).
    pub naps_pd: Option<TreeConfig>,
    /// The profile (odometry noise).
    pub profile: &'a SensorProfile,
    /// Detections given to the estimators.
    pub set: super::DetectionSet,
    /// Which joint assignments become children in the trees.
    pub children: naps_hypotheses::Children,
    /// What an unmatched detection becomes in the trees.
    pub unmatched: naps_hypotheses::Unmatched,
    /// How the known-association EKF treats its labelled pairs.
    pub known: KnownOptions,
}

/// How the known-association EKF (`known`) treats its labelled pairs.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct KnownOptions {
    /// The individual gate's probability: a labelled pair whose Mahalanobis
    /// distance² exceeds the χ²₂ quantile is dropped (label noise).
    pub gate: f64,
    /// The robust handling of the labelled pairs: Huber inflation of `R`
    /// beyond [`HUBER_PROBABILITY`] and the recovery of a drifted state
    /// ([`RECOVER_AFTER`], [`WIDEN_STEP`]). `false`: the plain gated EKF.
    pub robust: bool,
}

impl KnownOptions {
    /// The plain gated EKF of the first round (95 % gate, no robust handling).
    pub const FIRST_ROUND: KnownOptions = KnownOptions { gate: 0.95, robust: false };
}

impl Default for KnownOptions {
    /// [choice] docs/REALDATA.md "A sound `known`": a 99.9 % gate and the
    /// robust handling — its pairs are labelled, so the gate only has to drop
    /// gross misreads, and a drift must not lock it out.
    fn default() -> Self {
        KnownOptions { gate: 0.999, robust: true }
    }
}

/// [choice] docs/REALDATA.md: a labelled pair with a Mahalanobis distance²
/// beyond the χ²₂ quantile of this probability has its `R` inflated by
/// `d/k` (Huber's weight `k/d` on the normalised residual's norm), so a
/// heavy-tailed residual that passes the gate pulls with bounded force.
pub const HUBER_PROBABILITY: f64 = 0.95;

/// [choice] docs/REALDATA.md: the state is read as drifted (its covariance
/// too small for the labelled pairs) when every labelled pair fails the gate
/// in this many consecutive frames that have one: labelled tubes far out
/// frame after frame say the state is wrong, not the labels (a gross misread
/// rarely repeats; one frame with two was seen to trigger it on robot 5).
pub const RECOVER_AFTER: u32 = 5;

/// [choice] docs/REALDATA.md: a drifted state's robot covariance is widened
/// by `diag(a², a², b²)·4^k`, `(a, b)` these (m, rad), for the smallest
/// `k < WIDEN_STEPS` that brings a labelled pair back inside the gate.
pub const WIDEN_STEP: (f64, f64) = (0.05, 0.025);

/// The rungs of the widening ladder (the last adds σ 0.05·2⁷ = 6.4 m, 3.2 rad).
pub const WIDEN_STEPS: u32 = 8;

fn to_assigned(a: &Association, n_map: usize) -> Assigned {
    match *a {
        Association::Matched(f) if f < n_map => Assigned::Map(f),
        Association::Matched(_) => Assigned::Created,
        Association::New(_) => Assigned::New,
        Association::Clutter => Assigned::Clutter,
    }
}

impl Assigned {
    /// The same use of the detection up to the kind of non-use: a new feature
    /// and clutter are one (both leave the map untouched this frame) — the
    /// paired divergence time compares with this, as it did before the two
    /// were told apart.
    pub fn same_use(&self, other: &Assigned) -> bool {
        let norm = |a: &Assigned| if *a == Assigned::Clutter { Assigned::New } else { *a };
        norm(self) == norm(other)
    }
}

/// Spreads a frame's associations (over the kept detections) back onto all its detections.
fn spread(n: usize, kept: &[usize], assoc: Option<&[Association]>, n_map: usize) -> Vec<Assigned> {
    let mut out = vec![Assigned::Removed; n];
    for (i, &j) in kept.iter().enumerate() {
        out[j] = assoc.and_then(|a| a.get(i)).map_or(Assigned::Clutter, |a| to_assigned(a, n_map));
    }
    out
}

/// How long the commands folded into `frame` were held, seconds: the time
/// the odometry noise accrues over.
fn held(frame: &naps_mrclam::Frame) -> f64 {
    frame.odometry.iter().map(|s| s.dt).sum()
}

/// Flies `estimator` over `segment` from `draw`.
pub fn fly(
    estimator: RealEstimator,
    models: &Models<'_>,
    input: &EstimatorInput,
    truth: &[Vec<Truth>],
    segment: &Segment,
    draw: &Draw,
    seed: &MissionSeed,
) -> Result<Flown, RealDataError> {
    match estimator {
        RealEstimator::Known => fly_known(models, input, truth, segment, draw),
        RealEstimator::DeadReckoning => Ok(dead_reckoning(input, segment, draw)),
        _ => fly_navigator(estimator, models, input, truth, segment, draw, seed),
    }
}

fn fly_navigator(
    estimator: RealEstimator,
    models: &Models<'_>,
    input: &EstimatorInput,
    truth: &[Vec<Truth>],
    segment: &Segment,
    draw: &Draw,
    seed: &MissionSeed,
) -> Result<Flown, RealDataError> {
    let scorer = estimator.simulated().and_then(|e| e.scorer());
    let mut nav = match (estimator.simulated(), &models.naps_pd, scorer) {
        (Some(_), _, Some(scorer)) => {
            let cfg = TreeConfig {
                children: models.children,
                unmatched: models.unmatched,
                ..models.prep.tree_config(scorer)
            };
            Navigator::with_tree(cfg, draw.start, &draw.start_cov, &draw.map)?
        }
        (Some(e), _, None) => {
            let nav = Navigator::at(models.prep, e, draw.start, &draw.start_cov, &draw.map, seed)?;
            match models.unmatched {
                naps_hypotheses::Unmatched::Clutter => nav.discarding_unpaired(),
                naps_hypotheses::Unmatched::NewFeature => nav,
            }
        }
        (None, Some(cfg), _) => Navigator::with_tree(cfg.clone(), draw.start, &draw.start_cov, &draw.map)?,
        (None, None, _) => return Err(RealDataError::NoModel { estimator: estimator.name() }),
    };
    let n_map = draw.map.len();
    let frames = segment.frames(input);
    let first = segment.start_frame + 1;
    let mut out = Flown { hypotheses: 0, ..Flown::default() };
    let mut previous: Vec<(u32, Vec<Association>)> = Vec::new();
    let mut steps: Vec<(u32, Vec<usize>)> = Vec::with_capacity(frames.len());
    for (i, frame) in frames.iter().enumerate() {
        let keep = kept(&truth[first + i], models.set);
        let step = i as u32 + 1;
        if out.extinct {
            out.poses.push(None);
            out.ml_switched.push(false);
            out.online.push(spread(frame.detections.len(), &keep, None, n_map));
            steps.push((step, keep));
            continue;
        }
        let zs: Vec<RangeBearing> = keep
            .iter()
            .map(|&j| RangeBearing { range: frame.detections[j].range, bearing: frame.detections[j].bearing })
            .collect();
        let q = odometry_cov(models.profile, held(frame));
        match nav.step(step, &increment(frame, i, draw), &q, &Scan::new(zs)) {
            Ok(_) => {}
            Err(StepFailure::Extinct) => out.extinct = true,
            Err(StepFailure::Error(e)) => return Err(RealDataError::Experiment(Box::new(e))),
        }
        out.poses.push((!out.extinct).then(|| nav.robot().0));
        // The ML's history before this frame against the previous ML's (a
        // single filter only appends to its one history: never a switch).
        if nav.tree().is_some() && !out.extinct {
            let history = nav.ml_history();
            let earlier = history.iter().take_while(|(s, _)| *s < step).count();
            out.ml_switched.push(i > 0 && history[..earlier] != previous[..]);
            previous = history;
        } else {
            out.ml_switched.push(false);
        }
        let assoc = if out.extinct { None } else { nav.associations_at(step) };
        out.online.push(spread(frame.detections.len(), &keep, assoc, n_map));
        steps.push((step, keep));
    }
    let history = nav.ml_history();
    for (i, (step, keep)) in steps.iter().enumerate() {
        let a = history.iter().find(|(s, _)| s == step).map(|(_, a)| a.as_slice());
        out.final_.push(spread(frames[i].detections.len(), keep, a, n_map));
    }
    out.hypotheses = nav.len();
    Ok(out)
}

/// The odometry increment of frame `i` of the segment: the log's, composed
/// with the draw's jump at its frame (the kidnapped variant; every estimator
/// gets the same — an odometry glitch that no covariance announces).
fn increment(frame: &naps_mrclam::Frame, i: usize, draw: &Draw) -> Pose2 {
    match draw.jump {
        Some(j) if j.frame == i => frame.increment.compose(&j.offset),
        _ => frame.increment,
    }
}

/// A labelled pair of a frame: detection `j`, map feature `f`, its
/// measurement, noise and Mahalanobis distance² from the predicted state.
struct Candidate {
    j: usize,
    f: usize,
    z: RangeBearing,
    r: naps_geometry::Mat2,
    d2: f64,
}

/// The labelled pairs of a frame: each detection labelled tube (reliable or
/// not: the EKF reads the barcode, not the truth) whose tube is in the map.
fn candidates(
    state: &SlamState,
    noise: &naps_geometry::MeasurementNoise,
    frame: &naps_mrclam::Frame,
    truth: &[Truth],
    draw: &Draw,
) -> Vec<Candidate> {
    let mut out = Vec::new();
    for (j, (d, t)) in frame.detections.iter().zip(truth).enumerate() {
        let (Truth::Tube(k) | Truth::Unreliable(k)) = *t else { continue };
        let Some(f) = draw.map_tubes.iter().position(|m| *m == Some(k)) else { continue };
        let z = RangeBearing { range: d.range, bearing: d.bearing };
        let r = match state.feature(f) {
            Ok(m) => noise.at((m - state.robot().position()).norm()),
            Err(_) => continue,
        };
        let Ok(pm) = state.predict_measurement(f, &r) else { continue };
        let Ok(d2) = pm.mahalanobis_sq(&z) else { continue };
        out.push(Candidate { j, f, z, r, d2 });
    }
    out
}

/// The known-association EKF: the same map, start and noise, each detection
/// labelled tube paired with its map feature (the barcode read), pairs beyond
/// the individual gate of [`KnownOptions::gate`] rejected (label noise). With
/// [`KnownOptions::robust`], the heavy tail is Huber-weighted and a drifted
/// state (every labelled pair out of the gate) has its robot covariance
/// widened until the pairs come back (docs/REALDATA.md, "A sound `known`").
fn fly_known(
    models: &Models<'_>,
    input: &EstimatorInput,
    truth: &[Vec<Truth>],
    segment: &Segment,
    draw: &Draw,
) -> Result<Flown, RealDataError> {
    let mut state = SlamState::new(draw.start, &draw.start_cov).map_err(ekf)?;
    for g in &draw.map {
        state.add_prior_feature(g).map_err(ekf)?;
    }
    let p = models.known.gate;
    let quantile = |p: f64| {
        naps_geometry::chi2_quantile(2, p).map_err(|_| RealDataError::Invalid {
            what: "known_gate",
            value: p.to_string(),
            rule: "must be within (0, 1)",
        })
    };
    let gate = quantile(p)?;
    let huber = quantile(HUBER_PROBABILITY)?;
    let robust = models.known.robust;
    let noise = models.prep.baseline(naps_baselines::Method::NearestNeighbour).noise;
    let frames = segment.frames(input);
    let first = segment.start_frame + 1;
    let mut out = Flown { hypotheses: 1, ..Flown::default() };
    let mut stale = 0u32;
    for (i, frame) in frames.iter().enumerate() {
        let q = odometry_cov(models.profile, held(frame));
        state.predict(&increment(frame, i, draw), &q).map_err(ekf)?;
        let mut assigned = vec![Assigned::Clutter; frame.detections.len()];
        let mut found = candidates(&state, &noise, frame, &truth[first + i], draw);
        // Frames without a labelled pair say nothing either way.
        if robust && !found.is_empty() {
            if found.iter().all(|c| c.d2 > gate) {
                stale += 1;
                if stale >= RECOVER_AFTER {
                    found = widen(&mut state, &noise, frame, &truth[first + i], draw, gate)?;
                    stale = 0;
                }
            } else {
                stale = 0;
            }
        }
        let mut pairings = Vec::new();
        for c in found.iter().filter(|c| c.d2 <= gate) {
            // Huber: beyond k the residual's weight is k/d, i.e. R·d/k.
            let r = if robust && c.d2 > huber { c.r * (c.d2 / huber).sqrt() } else { c.r };
            pairings.push((Pairing { feature: c.f, z: c.z }, r));
            assigned[c.j] = Assigned::Map(c.f);
        }
        for (p, r) in &pairings {
            if let Ok(ji) = state.joint_innovation(std::slice::from_ref(p), r) {
                state.update(&ji).map_err(ekf)?;
            }
        }
        out.poses.push(Some(state.robot()));
        out.online.push(assigned.clone());
        out.final_.push(assigned);
        out.ml_switched.push(false);
    }
    Ok(out)
}

/// Widens the robot covariance of a drifted state: adds `diag(a², a², b²)·4^k`
/// (no motion) for `k = 0, 1, …` until a labelled pair of the frame is inside
/// the gate or the ladder ends; the frame's pairs from the widened state.
/// Adding to `P_rr` keeps the joint covariance PSD (a PSD matrix plus a PSD block).
fn widen(
    state: &mut SlamState,
    noise: &naps_geometry::MeasurementNoise,
    frame: &naps_mrclam::Frame,
    truth: &[Truth],
    draw: &Draw,
    gate: f64,
) -> Result<Vec<Candidate>, RealDataError> {
    let (a, b) = WIDEN_STEP;
    let mut found = Vec::new();
    for k in 0..WIDEN_STEPS {
        let s = 4f64.powi(k as i32);
        let q = naps_geometry::Mat3::from_diagonal(&naps_geometry::Vec3::new(a * a * s, a * a * s, b * b * s));
        state.predict(&Pose2::identity(), &q).map_err(ekf)?;
        found = candidates(state, noise, frame, truth, draw);
        if found.iter().any(|c| c.d2 <= gate) {
            break;
        }
    }
    Ok(found)
}

/// Dead reckoning: the odometry composed from the believed start.
fn dead_reckoning(input: &EstimatorInput, segment: &Segment, draw: &Draw) -> Flown {
    let mut pose = draw.start;
    let mut out = Flown { hypotheses: 1, ..Flown::default() };
    for (i, frame) in segment.frames(input).iter().enumerate() {
        pose = pose.compose(&increment(frame, i, draw));
        out.poses.push(Some(pose));
        out.online.push(vec![Assigned::Clutter; frame.detections.len()]);
        out.final_.push(vec![Assigned::Clutter; frame.detections.len()]);
        out.ml_switched.push(false);
    }
    out
}

fn ekf(e: naps_ekf::EkfError) -> RealDataError {
    RealDataError::Experiment(Box::new(naps_experiment::ExperimentError::Tree(naps_hypotheses::TreeError::from(e))))
}
