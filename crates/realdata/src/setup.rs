//! What one recorded run is made of: the segments of a robot's log, the
//! perturbed a-priori map and start drawn per seed, and the estimators'
//! configuration derived from the calibrated sensor profile.

use super::{DetectionSet, MapChange, RealDataError, RealDataOptions};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, Vec2};
use naps_mrclam::{Dataset, EstimatorInput, Frame, Labels, SensorProfile, Subject};
use naps_scenario::Config;
use naps_scenario::rng::{MissionSeed, Purpose, standard_normal, uniform_index, uniform01};

/// Tubes closer than this belong to one cluster (single linkage), metres.
pub const CLUSTER_LINK: f64 = 0.5;

/// A landmark detection is *reliable* when, under the ground truth, its
/// residual to the labelled tube is below these (range m, bearing rad).
pub const RELIABLE: (f64, f64) = (0.6, 0.05);

/// The tubes of a dataset: surveyed positions, subjects and clusters.
#[derive(Debug, Clone)]
pub struct Field {
    /// Subject number per tube, in the dataset's order.
    pub subjects: Vec<u32>,
    /// Surveyed positions.
    pub positions: Vec<Vec2>,
    /// Cluster index per tube.
    pub cluster: Vec<usize>,
}

impl Field {
    /// The dataset's tubes, clustered.
    pub fn of(dataset: &Dataset) -> Self {
        let subjects: Vec<u32> = dataset.landmarks.iter().map(|l| l.subject).collect();
        let positions: Vec<Vec2> = dataset.landmarks.iter().map(|l| Vec2::new(l.x, l.y)).collect();
        let n = positions.len();
        let mut cluster: Vec<usize> = (0..n).collect();
        // Single linkage by repeated relabelling (n is 15).
        let mut changed = true;
        while changed {
            changed = false;
            for i in 0..n {
                for j in 0..n {
                    if (positions[i] - positions[j]).norm() < CLUSTER_LINK && cluster[j] > cluster[i] {
                        cluster[j] = cluster[i];
                        changed = true;
                    }
                }
            }
        }
        let mut ids: Vec<usize> = cluster.clone();
        ids.sort_unstable();
        ids.dedup();
        let cluster = cluster.iter().map(|c| ids.binary_search(c).unwrap_or(0)).collect();
        Field { subjects, positions, cluster }
    }

    /// The index of tube `subject`.
    pub fn index(&self, subject: u32) -> Option<usize> {
        self.subjects.iter().position(|s| *s == subject)
    }
}

/// A window of one robot's log.
#[derive(Debug, Clone)]
pub struct Segment {
    /// The robot.
    pub robot: u32,
    /// Its index among the robot's kept segments.
    pub index: usize,
    /// The frame the estimators start at (its pose is the start; its detections are not used).
    pub start_frame: usize,
    /// The frames flown: `start_frame + 1 ..= end_frame`.
    pub end_frame: usize,
    /// The ground-truth pose at the start frame.
    pub start_truth: Pose2,
}

impl Segment {
    /// The start time, seconds.
    pub fn start_time(&self, input: &EstimatorInput) -> f64 {
        input.frames[self.start_frame].time
    }

    /// The frames flown.
    pub fn frames<'a>(&self, input: &'a EstimatorInput) -> &'a [Frame] {
        &input.frames[self.start_frame + 1..=self.end_frame]
    }
}

/// The label of a detection for scoring.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Truth {
    /// A tube, with a reliable label (index into [`Field`]).
    Tube(usize),
    /// A tube whose detection is too far from it under the ground truth (label noise or outlier).
    Unreliable(usize),
    /// Another robot (clutter).
    Robot,
    /// A barcode `Barcodes.dat` lacks.
    Unknown,
    /// No ground truth at the frame time.
    NoTruth,
}

/// Every detection's truth, per frame of the input.
pub fn truths(
    dataset: &Dataset,
    field: &Field,
    input: &EstimatorInput,
    labels: &Labels,
    max_gap: f64,
) -> Result<Vec<Vec<Truth>>, RealDataError> {
    let log = dataset.robot(input.robot).ok_or(RealDataError::NoRobot { robot: input.robot })?;
    Ok(input
        .frames
        .iter()
        .zip(&labels.frames)
        .map(|(frame, fl)| {
            let pose = log.groundtruth.pose_at(frame.time, max_gap);
            frame
                .detections
                .iter()
                .zip(&fl.detections)
                .map(|(d, l)| match (l.subject, pose) {
                    (Subject::Robot(_), _) => Truth::Robot,
                    (Subject::Unknown { .. }, _) => Truth::Unknown,
                    (Subject::Landmark(s), Some(pose)) => match field.index(s) {
                        Some(k) => {
                            let z = naps_geometry::sensor::observe(&pose, &field.positions[k]);
                            let db = naps_geometry::wrap_angle(d.bearing - z.bearing);
                            if (d.range - z.range).abs() < RELIABLE.0 && db.abs() < RELIABLE.1 {
                                Truth::Tube(k)
                            } else {
                                Truth::Unreliable(k)
                            }
                        }
                        None => Truth::Unknown,
                    },
                    (Subject::Landmark(_), None) => Truth::NoTruth,
                })
                .collect()
        })
        .collect())
}

/// The segments of one robot: starts every `options.segment_every` seconds
/// from `options.skip` after the first frame, each `options.horizon` long (or
/// to the last frame, if at least half of it — or of the whole log after the
/// skip, for a horizon longer than that — remains), kept when the start has
/// ground truth and reliable detections of at least two clusters fall inside it.
pub fn segments(
    dataset: &Dataset,
    field: &Field,
    input: &EstimatorInput,
    truth: &[Vec<Truth>],
    options: &RealDataOptions,
) -> Vec<Segment> {
    let Some(log) = dataset.robot(input.robot) else { return Vec::new() };
    let (Some(first), Some(last)) = (input.frames.first(), input.frames.last()) else { return Vec::new() };
    let mut out = Vec::new();
    let mut t = first.time + options.skip;
    // A segment must hold at least half its horizon, or half the log after the skip when the horizon is longer.
    let least = 0.5 * options.horizon.min(last.time - t);
    while least > 0.0 && t + least <= last.time {
        let start = input.frames.partition_point(|f| f.time < t);
        let end_time = t + options.horizon;
        let end = input.frames.partition_point(|f| f.time <= end_time).saturating_sub(1);
        if start < end
            && let Some(start_truth) = log.groundtruth.pose_at(input.frames[start].time, options.max_groundtruth_gap)
        {
            let mut clusters: Vec<usize> = truth[start + 1..=end]
                .iter()
                .flatten()
                .filter_map(|t| if let Truth::Tube(k) = t { Some(field.cluster[*k]) } else { None })
                .collect();
            clusters.sort_unstable();
            clusters.dedup();
            if clusters.len() >= 2 {
                out.push(Segment {
                    robot: input.robot,
                    index: out.len(),
                    start_frame: start,
                    end_frame: end,
                    start_truth,
                });
            }
        }
        t += options.segment_every;
    }
    out
}

/// One paired draw: the a-priori map and the believed start, shared by every estimator.
#[derive(Debug, Clone)]
pub struct Draw {
    /// The a-priori map (means and covariances), in map order.
    pub map: Vec<Gaussian2>,
    /// Per map feature, the tube it stands for (`None`: a phantom).
    pub map_tubes: Vec<Option<usize>>,
    /// The believed start.
    pub start: Pose2,
    /// Its covariance.
    pub start_cov: Mat3,
    /// The kidnapped variant's jump (`None`: no jump).
    pub jump: Option<Jump>,
}

/// The believed pose's jump of the kidnapped variant: at frame `frame` of
/// the segment (0 = the first flown) the odometry increment is composed with
/// `offset` (robot frame), for every estimator, with no covariance to say so.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jump {
    /// The frame, counted from the first flown.
    pub frame: usize,
    /// The offset composed onto the increment.
    pub offset: Pose2,
}

/// The draw of run `seed`: map `f_k + N(0, σ_m² I)` per tube (covariance
/// `σ_m² I`), the map change, start `x_GT + δ`, `δ ~ N(0, P₀)`.
pub fn draw(
    field: &Field,
    segment: &Segment,
    seed: &MissionSeed,
    options: &RealDataOptions,
    detected: &[usize],
) -> Draw {
    let s = options.map_sigma;
    let mut rng = seed.stream(Purpose::Map);
    let cov = Mat2::new(s * s, 0.0, 0.0, s * s);
    let mut map = Vec::new();
    let mut map_tubes = Vec::new();
    for (k, p) in field.positions.iter().enumerate() {
        let e = Vec2::new(standard_normal(&mut rng), standard_normal(&mut rng)) * s;
        map.push(Gaussian2::new_unchecked(p + e, cov));
        map_tubes.push(Some(k));
    }
    let mut change = seed.stream(Purpose::Features);
    if !detected.is_empty() {
        let k = detected[uniform_index(&mut change, detected.len())];
        match options.map_change {
            MapChange::None => {}
            MapChange::Removed => {
                if let Some(i) = map_tubes.iter().position(|t| *t == Some(k)) {
                    map.remove(i);
                    map_tubes.remove(i);
                }
            }
            MapChange::Phantom => {
                let a = std::f64::consts::TAU * uniform01(&mut change);
                let p = field.positions[k] + Vec2::new(a.cos(), a.sin()) * 0.18;
                map.push(Gaussian2::new_unchecked(p, cov));
                map_tubes.push(None);
            }
        }
    }
    let [sp, sh] = options.start_sigma;
    let mut rng = seed.stream(Purpose::Start);
    let t = segment.start_truth;
    let start = Pose2::new(
        t.x + sp * standard_normal(&mut rng),
        t.y + sp * standard_normal(&mut rng),
        naps_geometry::wrap_angle(t.theta + sh * standard_normal(&mut rng)),
    );
    // The kidnap's own stream (a substream of the start's): without it, every other draw is unchanged.
    let jump = options.kidnap.map(|[kp, kh]| {
        let mut rng = seed.substream(Purpose::Start, 1);
        let offset = Pose2::new(
            kp * standard_normal(&mut rng),
            kp * standard_normal(&mut rng),
            naps_geometry::wrap_angle(kh * standard_normal(&mut rng)),
        );
        Jump { frame: (segment.end_frame - segment.start_frame) / 2, offset }
    });
    Draw {
        map,
        map_tubes,
        start,
        start_cov: Mat3::from_diagonal(&naps_geometry::Vec3::new(sp * sp, sp * sp, sh * sh)),
        jump,
    }
}

/// The tubes reliably detected in a segment (the candidates of a map change).
pub fn detected_tubes(segment: &Segment, truth: &[Vec<Truth>]) -> Vec<usize> {
    let mut k: Vec<usize> = truth[segment.start_frame + 1..=segment.end_frame]
        .iter()
        .flatten()
        .filter_map(|t| if let Truth::Tube(k) = t { Some(*k) } else { None })
        .collect();
    k.sort_unstable();
    k.dedup();
    k
}

/// The detections an estimator is given under `set`: all, or (the oracle)
/// only those labelled tube — the index list into the frame's detections.
pub fn kept(truth: &[Truth], set: DetectionSet) -> Vec<usize> {
    (0..truth.len())
        .filter(|&j| match set {
            DetectionSet::All => true,
            DetectionSet::Landmarks => matches!(truth[j], Truth::Tube(_) | Truth::Unreliable(_) | Truth::NoTruth),
        })
        .collect()
}

/// The scenario configuration of the tree and the baselines on this camera:
/// `base` with the sensor keys replaced by the profile's (a sector bounding
/// the field of view, `σ_r(r)² = σ₀² + (c·r)²` fitted to the robust σ by
/// range, the pooled robust bearing σ), one sweep per frame, the match weight
/// and `v_ap` = the pooled in-view P_D on the clock.
pub fn config(base: &Config, profile: &SensorProfile, match_weight: f64) -> Config {
    let mut c = base.clone();
    let f = &profile.field_of_view;
    c.sensor.range = f.range_max;
    c.sensor.half_angle_deg = f.bearing_min.abs().max(f.bearing_max.abs()).to_degrees();
    let (s0, per_metre) = range_noise(profile);
    c.sensor.sigma_range = s0;
    c.sensor.sigma_range_per_metre = per_metre;
    c.sensor.sigma_bearing_deg = bearing_noise(profile).to_degrees();
    c.sensor.sweeps = 1;
    c.estimator.match_weight = match_weight;
    c.estimator.match_reward = naps_scenario::MatchReward::PerMatch;
    c.estimator.count_created_matches = true;
    c.negative_info.prior_visibility = pooled_in_view(profile);
    c
}

/// `(σ₀, c)` of `σ_r(r)² = σ₀² + (c·r)²`: least squares of the robust σ² of
/// the noise bins with `n ≥ 100` on `[1, r̄²]`, `r̄` the bin's centre, weighted by `n`.
pub fn range_noise(profile: &SensorProfile) -> (f64, f64) {
    let bins: Vec<(f64, f64, f64)> = profile
        .noise
        .iter()
        .filter(|b| b.stats.n >= 100)
        .map(|b| (0.5 * (b.range_lo + b.range_hi), b.stats.range_sd.powi(2), b.stats.n as f64))
        .collect();
    let (mut s11, mut s12, mut s22, mut t1, mut t2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (r, y, w) in &bins {
        let x = r * r;
        s11 += w;
        s12 += w * x;
        s22 += w * x * x;
        t1 += w * y;
        t2 += w * x * y;
    }
    let det = s11 * s22 - s12 * s12;
    if bins.len() < 2 || det.abs() < 1e-300 {
        return (0.1, 0.0);
    }
    let a = (s22 * t1 - s12 * t2) / det;
    let b = (s11 * t2 - s12 * t1) / det;
    (a.max(1e-4).sqrt(), b.max(0.0).sqrt())
}

/// The pooled robust bearing σ: the `n`-weighted RMS of the bins' robust σ.
pub fn bearing_noise(profile: &SensorProfile) -> f64 {
    let (mut s, mut n) = (0.0, 0.0);
    for b in profile.noise.iter().filter(|b| b.stats.n >= 100) {
        s += b.stats.n as f64 * b.stats.bearing_sd.powi(2);
        n += b.stats.n as f64;
    }
    if n > 0.0 { (s / n).sqrt() } else { 0.01 }
}

/// P_D of an unoccluded tube in view on the clock, pooled over the robots.
pub fn pooled_in_view(profile: &SensorProfile) -> f64 {
    let (n, d) = profile.robot.iter().fold((0u64, 0u64), |(n, d), r| (n + r.in_view.n, d + r.in_view.detected));
    if n == 0 { 0.3 } else { d as f64 / n as f64 }
}

/// The odometry noise of one frame: `diag(σ_a², σ_c², σ_h²)·Δt` from the profile.
pub fn odometry_cov(profile: &SensorProfile, dt: f64) -> Mat3 {
    let o = &profile.odometry;
    let dt = dt.max(1e-3);
    let floor = 1e-8;
    Mat3::from_diagonal(&naps_geometry::Vec3::new(
        o.along * o.along * dt + floor,
        o.across * o.across * dt + floor,
        o.heading * o.heading * dt + floor,
    ))
}
