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
    /// Made into a new feature (or, for the known-association EKF, not used).
    New,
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
}

fn to_assigned(a: &Association, n_map: usize) -> Assigned {
    match *a {
        Association::Matched(f) if f < n_map => Assigned::Map(f),
        Association::Matched(_) => Assigned::Created,
        Association::New(_) | Association::Clutter => Assigned::New,
    }
}

/// Spreads a frame's associations (over the kept detections) back onto all its detections.
fn spread(n: usize, kept: &[usize], assoc: Option<&[Association]>, n_map: usize) -> Vec<Assigned> {
    let mut out = vec![Assigned::Removed; n];
    for (i, &j) in kept.iter().enumerate() {
        out[j] = assoc.and_then(|a| a.get(i)).map_or(Assigned::New, |a| to_assigned(a, n_map));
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
        match nav.step(step, &frame.increment, &q, &Scan::new(zs)) {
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

/// The known-association EKF: the same map, start and noise, each detection
/// labelled tube paired with its map feature (the barcode read), pairs beyond
/// the tree's individual gate rejected (label noise).
fn fly_known(
    models: &Models<'_>,
    input: &EstimatorInput,
    truth: &[Vec<Truth>],
    segment: &Segment,
    draw: &Draw,
) -> Result<Flown, RealDataError> {
    let cfg = &models.prep.config;
    let mut state = SlamState::new(draw.start, &draw.start_cov).map_err(ekf)?;
    for g in &draw.map {
        state.add_prior_feature(g).map_err(ekf)?;
    }
    let p = cfg.estimator.gate_probability;
    let gate = naps_geometry::chi2_quantile(2, p).map_err(|_| RealDataError::Invalid {
        what: "estimator.gate_probability",
        value: p.to_string(),
        rule: "must be within (0, 1)",
    })?;
    let noise = models.prep.baseline(naps_baselines::Method::NearestNeighbour).noise;
    let frames = segment.frames(input);
    let first = segment.start_frame + 1;
    let mut out = Flown { hypotheses: 1, ..Flown::default() };
    for (i, frame) in frames.iter().enumerate() {
        let q = odometry_cov(models.profile, held(frame));
        state.predict(&frame.increment, &q).map_err(ekf)?;
        let mut assigned = vec![Assigned::New; frame.detections.len()];
        let mut pairings = Vec::new();
        for (j, (d, t)) in frame.detections.iter().zip(&truth[first + i]).enumerate() {
            let (Truth::Tube(k) | Truth::Unreliable(k)) = *t else { continue };
            let Some(f) = draw.map_tubes.iter().position(|m| *m == Some(k)) else { continue };
            let z = RangeBearing { range: d.range, bearing: d.bearing };
            let r = match state.feature(f) {
                Ok(m) => noise.at((m - state.robot().position()).norm()),
                Err(_) => continue,
            };
            let Ok(pm) = state.predict_measurement(f, &r) else { continue };
            if pm.mahalanobis_sq(&z).is_ok_and(|d2| d2 <= gate) {
                pairings.push((Pairing { feature: f, z }, r));
                assigned[j] = Assigned::Map(f);
            }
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

/// Dead reckoning: the odometry composed from the believed start.
fn dead_reckoning(input: &EstimatorInput, segment: &Segment, draw: &Draw) -> Flown {
    let mut pose = draw.start;
    let mut out = Flown { hypotheses: 1, ..Flown::default() };
    for frame in segment.frames(input) {
        pose = pose.compose(&frame.increment);
        out.poses.push(Some(pose));
        out.online.push(vec![Assigned::New; frame.detections.len()]);
        out.final_.push(vec![Assigned::New; frame.detections.len()]);
        out.ml_switched.push(false);
    }
    out
}

fn ekf(e: naps_ekf::EkfError) -> RealDataError {
    RealDataError::Experiment(Box::new(naps_experiment::ExperimentError::Tree(naps_hypotheses::TreeError::from(e))))
}
