//! Scoring a flight against the labels and the ground truth — a step apart
//! from flying, joined by frame and detection index.
//!
//! | metric | definition |
//! |---|---|
//! | tube precision | correct / (detections labelled tube-reliable, robot or unknown that were matched to an a-priori map feature) |
//! | tube recall | correct / reliable tube detections whose tube is in the map |
//! | cluster precision | matched to a feature of the right cluster / the same denominator |
//! | clutter false assignment | robot detections matched to a map feature / robot detections given |
//! | ATE | RMS position error against the ground truth from `ATE_FROM` s after the start (frames with ground truth) |
//! | success | the end pose within `SUCCESS_POSITION` m and `SUCCESS_HEADING` rad of the known-association EKF's, and final-ML **cluster** precision ≥ `SUCCESS_PRECISION` over the last `SUCCESS_WINDOW` s with at least one match |
//! | success (tube) | the first round's: the same pose clause and final-ML **tube** precision ≥ `SUCCESS_PRECISION` over the window |
//! | success (raw GT) | the end pose within `SUCCESS_POSITION` m of the ground truth |

use super::fly::{Assigned, Flown};
use super::setup::{Draw, Field, Segment, Truth};
use naps_geometry::{Pose2, wrap_angle};
use naps_mrclam::{Dataset, EstimatorInput};
use serde::Serialize;

/// ATE is taken from this many seconds after the start (the start prior is still settling before).
pub const ATE_FROM: f64 = 20.0;
/// Success: end position within this of the known-association EKF's (and of the truth for the raw version), metres.
pub const SUCCESS_POSITION: f64 = 0.30;
/// Success: end heading within this of the known-association EKF's, radians.
pub const SUCCESS_HEADING: f64 = 0.15;
/// Success: tube precision over the last window at least this.
pub const SUCCESS_PRECISION: f64 = 0.9;
/// Success: the window, seconds.
pub const SUCCESS_WINDOW: f64 = 30.0;

/// Association counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    /// Reliable tube detections whose tube is in the map.
    pub reliable: u64,
    /// Detections (reliable tube, robot or unknown) matched to a map feature.
    pub matched: u64,
    /// Of which to the right tube.
    pub correct: u64,
    /// Of which to a tube of the right cluster.
    pub correct_cluster: u64,
    /// Robot detections given to the estimator.
    pub robot: u64,
    /// Of which matched to a map feature.
    pub robot_matched: u64,
}

impl Counts {
    /// Adds another's counts.
    pub fn add(&mut self, o: &Counts) {
        self.reliable += o.reliable;
        self.matched += o.matched;
        self.correct += o.correct;
        self.correct_cluster += o.correct_cluster;
        self.robot += o.robot;
        self.robot_matched += o.robot_matched;
    }

    fn ratio(a: u64, b: u64) -> Option<f64> {
        (b > 0).then(|| a as f64 / b as f64)
    }

    /// Tube precision.
    pub fn precision(&self) -> Option<f64> {
        Self::ratio(self.correct, self.matched)
    }

    /// Tube recall.
    pub fn recall(&self) -> Option<f64> {
        Self::ratio(self.correct, self.reliable)
    }

    /// Cluster precision.
    pub fn cluster_precision(&self) -> Option<f64> {
        Self::ratio(self.correct_cluster, self.matched)
    }

    /// Clutter false-assignment rate.
    pub fn clutter_rate(&self) -> Option<f64> {
        Self::ratio(self.robot_matched, self.robot)
    }
}

/// One estimator's score on one run.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RunScore {
    /// Associations of the final ML hypothesis' history.
    #[serde(rename = "final")]
    pub final_: Counts,
    /// Associations of the ML hypothesis at each frame.
    pub online: Counts,
    /// ATE, metres (`None`: no frame with ground truth after `ATE_FROM`).
    pub ate: Option<f64>,
    /// Success against the known-association EKF: its end pose and cluster
    /// precision over the last window (`None` when `known` was not flown).
    pub success: Option<bool>,
    /// The first round's success: its end pose and **tube** precision over the window.
    pub success_tube: Option<bool>,
    /// Success against the raw ground truth.
    pub success_gt: bool,
    /// Whether the estimator died.
    pub extinct: bool,
    /// Frames with ground truth and no tube in the field of view from it.
    pub unseen_frames: u64,
    /// Of which frames where the ML hypothesis switched lineage ([`Flown::ml_switched`]).
    pub unseen_switches: u64,
}

/// Counts of `assigned` (per frame, per detection) against `truth` from frame `from` on.
fn count(
    field: &Field,
    draw: &Draw,
    assigned: &[Vec<Assigned>],
    truth: &[Vec<Truth>],
    from: usize,
    times: &[f64],
    since: f64,
) -> Counts {
    let mut c = Counts::default();
    for (i, (a, t)) in assigned.iter().zip(&truth[from..]).enumerate() {
        if times[i] < since {
            continue;
        }
        for (a, t) in a.iter().zip(t) {
            if *a == Assigned::Removed {
                continue;
            }
            let tube_in_map = |k: usize| draw.map_tubes.contains(&Some(k));
            if let Truth::Tube(k) = t
                && tube_in_map(*k)
            {
                c.reliable += 1;
            }
            if *t == Truth::Robot {
                c.robot += 1;
            }
            let Assigned::Map(f) = a else { continue };
            match t {
                Truth::Tube(k) => {
                    c.matched += 1;
                    let got = draw.map_tubes[*f];
                    c.correct += u64::from(got == Some(*k));
                    c.correct_cluster += u64::from(got.is_some_and(|g| field.cluster[g] == field.cluster[*k]));
                }
                Truth::Robot => {
                    c.matched += 1;
                    c.robot_matched += 1;
                }
                Truth::Unknown => c.matched += 1,
                Truth::Unreliable(_) | Truth::NoTruth => {}
            }
        }
    }
    c
}

/// One run's recorded side: what a flight is joined against by the scorer
/// and the pictures (the segment of a robot's log, its truth, the draw).
#[derive(Debug, Clone, Copy)]
pub struct RunData<'a> {
    /// The dataset (ground truth of the robots).
    pub dataset: &'a Dataset,
    /// The tubes and their clusters.
    pub field: &'a Field,
    /// What the estimators were given.
    pub input: &'a EstimatorInput,
    /// The labels of every frame's detections, under the ground truth.
    pub truth: &'a [Vec<Truth>],
    /// The segment flown.
    pub segment: &'a Segment,
    /// The a-priori map and start of the run.
    pub draw: &'a Draw,
    /// Ground truth is interpolated over gaps up to this many seconds.
    pub max_gap: f64,
    /// The camera's field of view (for the frames with no tube in view).
    pub fov: &'a naps_mrclam::profile::FieldOfView,
}

/// Scores `flown` on the run's segment; `known` is the known-association EKF's flight on the same draw.
pub fn score(run: &RunData<'_>, flown: &Flown, known: Option<&Flown>) -> RunScore {
    let RunData { dataset, field, input, truth, segment, draw, max_gap, fov } = *run;
    let frames = segment.frames(input);
    let times: Vec<f64> = frames.iter().map(|f| f.time).collect();
    let t0 = input.frames[segment.start_frame].time;
    let t_end = times.last().copied().unwrap_or(t0);
    let from = segment.start_frame + 1;
    let final_ = count(field, draw, &flown.final_, truth, from, &times, f64::NEG_INFINITY);
    let online = count(field, draw, &flown.online, truth, from, &times, f64::NEG_INFINITY);
    let log = dataset.robot(input.robot);
    let gt = |t: f64| log.and_then(|l| l.groundtruth.pose_at(t, max_gap));
    let (mut sq, mut n) = (0.0, 0u64);
    for (t, p) in times.iter().zip(&flown.poses) {
        if *t < t0 + ATE_FROM {
            continue;
        }
        if let (Some(p), Some(g)) = (p, gt(*t)) {
            sq += (p.position() - g.position()).norm_squared();
            n += 1;
        }
    }
    let ate = if flown.extinct { None } else { (n > 0).then(|| (sq / n as f64).sqrt()) };
    let end = flown.poses.last().copied().flatten();
    let close = |a: &Pose2, b: &Pose2| {
        (a.position() - b.position()).norm() <= SUCCESS_POSITION
            && wrap_angle(a.theta - b.theta).abs() <= SUCCESS_HEADING
    };
    let window = count(field, draw, &flown.final_, truth, from, &times, t_end - SUCCESS_WINDOW);
    let at_least = |p: Option<f64>| window.matched > 0 && p.is_some_and(|p| p >= SUCCESS_PRECISION);
    let known_end = known.and_then(|k| k.poses.last().copied().flatten());
    let judged = |precise: bool| {
        known.map(|_| match (end, known_end) {
            (Some(e), Some(k)) => close(&e, &k) && precise,
            _ => false,
        })
    };
    let success = judged(at_least(window.cluster_precision()));
    let success_tube = judged(at_least(window.precision()));
    let success_gt = match (end, gt(t_end)) {
        (Some(e), Some(g)) => (e.position() - g.position()).norm() <= SUCCESS_POSITION,
        _ => false,
    };
    // Frames with no tube in view from the truth: there NI alone can move the ML.
    let (mut unseen_frames, mut unseen_switches) = (0u64, 0u64);
    for (i, &t) in times.iter().enumerate() {
        let Some(p) = gt(t) else { continue };
        let in_view = field.positions.iter().any(|m| {
            let z = naps_geometry::sensor::observe(&p, m);
            fov.contains(z.range, z.bearing)
        });
        if !in_view {
            unseen_frames += 1;
            unseen_switches += u64::from(flown.ml_switched.get(i).copied().unwrap_or(false));
        }
    }
    RunScore {
        final_,
        online,
        ate,
        success,
        success_tube,
        success_gt,
        extinct: flown.extinct,
        unseen_frames,
        unseen_switches,
    }
}

/// The sensor's own ceiling on tube precision: each reliable tube detection
/// of the segment assigned, from the **true** pose, to the tube whose
/// predicted `(r, b)` is nearest in the Mahalanobis metric of the estimators'
/// noise `R(r)`. No estimator without barcodes can expect to beat the
/// resulting precision on average; it measures how far apart the tubes of a
/// cluster are for this camera.
pub fn ceiling(
    dataset: &Dataset,
    field: &Field,
    input: &EstimatorInput,
    truth: &[Vec<Truth>],
    segment: &Segment,
    noise: &naps_geometry::MeasurementNoise,
    max_gap: f64,
) -> Counts {
    let Some(poses) = true_poses(dataset, input, segment, max_gap) else { return Counts::default() };
    nearest_tube(field, input, truth, segment, noise, &poses)
}

/// The ground-truth pose at each frame of `segment` (`None` where the truth
/// has a gap longer than `max_gap`); `None` when the robot has no log.
fn true_poses(
    dataset: &Dataset,
    input: &EstimatorInput,
    segment: &Segment,
    max_gap: f64,
) -> Option<Vec<Option<Pose2>>> {
    let log = dataset.robot(input.robot)?;
    Some(segment.frames(input).iter().map(|f| log.groundtruth.pose_at(f.time, max_gap)).collect())
}

/// The same from the poses `poses` (one per frame flown) instead of the
/// truth — from the known-association EKF's, it says how much of an
/// estimator's loss the pose error alone explains.
pub fn nearest_tube(
    field: &Field,
    input: &EstimatorInput,
    truth: &[Vec<Truth>],
    segment: &Segment,
    noise: &naps_geometry::MeasurementNoise,
    poses: &[Option<Pose2>],
) -> Counts {
    let tubes: Vec<Option<usize>> = (0..field.positions.len()).map(Some).collect();
    nearest_feature(field, input, truth, segment, noise, poses, (&field.positions, &tubes))
}

/// The sensor's ceiling in the **given** map: each reliable tube detection
/// assigned, from the true pose, to the Mahalanobis-nearest feature of the
/// run's a-priori map (the perturbed means, phantoms included), right when
/// that feature stands for the detection's tube. With σ_m of the order of the
/// tube spacing this is what an estimator that knew its pose exactly could
/// reach on this map.
pub fn ceiling_given(run: &RunData<'_>, noise: &naps_geometry::MeasurementNoise) -> Counts {
    let RunData { dataset, field, input, truth, segment, draw, max_gap, .. } = *run;
    let Some(poses) = true_poses(dataset, input, segment, max_gap) else { return Counts::default() };
    let means: Vec<naps_geometry::Vec2> = draw.map.iter().map(|g| g.mean).collect();
    nearest_feature(field, input, truth, segment, noise, &poses, (&means, &draw.map_tubes))
}

/// Nearest of `features` (positions, and the tube each stands for) per
/// reliable tube detection, from `poses`.
fn nearest_feature(
    field: &Field,
    input: &EstimatorInput,
    truth: &[Vec<Truth>],
    segment: &Segment,
    noise: &naps_geometry::MeasurementNoise,
    poses: &[Option<Pose2>],
    (positions, tube_of): (&[naps_geometry::Vec2], &[Option<usize>]),
) -> Counts {
    let mut c = Counts::default();
    for (i, (frame, pose)) in segment.frames(input).iter().zip(poses).enumerate() {
        let Some(pose) = *pose else { continue };
        for (d, t) in frame.detections.iter().zip(&truth[segment.start_frame + 1 + i]) {
            let Truth::Tube(k) = *t else { continue };
            c.reliable += 1;
            let nearest = (0..positions.len()).min_by(|&a, &b| {
                let m = |q: usize| {
                    let z = naps_geometry::sensor::observe(&pose, &positions[q]);
                    let r = noise.at(z.range);
                    let (dr, db) = (d.range - z.range, wrap_angle(d.bearing - z.bearing));
                    dr * dr / r[(0, 0)] + db * db / r[(1, 1)]
                };
                m(a).total_cmp(&m(b))
            });
            let tube = nearest.and_then(|n| tube_of[n]);
            c.matched += 1;
            c.correct += u64::from(tube == Some(k));
            c.correct_cluster += u64::from(tube.is_some_and(|n| field.cluster[n] == field.cluster[k]));
        }
    }
    c
}

#[cfg(test)]
#[path = "score_tests.rs"]
mod tests;
