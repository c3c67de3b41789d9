//! Calibration of the camera against the ground truth: field of view, blind
//! masks, P_D(range, bearing), noise by range, burstiness.

use crate::frames::{EstimatorInput, FrameOptions, split};
use crate::profile::{
    Burst, Count, DetectionTable, FieldOfView, NoiseBin, NoiseStats, OdometryNoise, ProfileOptions, RobotProfile,
    SensorProfile,
};
use crate::{Dataset, MrclamError, Subject, Trajectory};
use naps_geometry::sensor::observe;
use naps_geometry::{Pose2, Vec2, pose_difference, wrap_angle};

/// What [`calibrate`] measures with.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrateOptions {
    /// The robots to use (`None`: every robot of the dataset).
    pub robots: Option<Vec<u32>>,
    /// Frame grouping and the clock.
    pub frames: FrameOptions,
    /// Ground truth is interpolated over gaps up to this many seconds (0.25 s);
    /// a frame in a longer gap is not used.
    pub max_groundtruth_gap: f64,
    /// Range bin edges of the P_D table, metres (0 to 9 m by 0.5 m).
    pub range_edges: Vec<f64>,
    /// Bearing bin edges of the P_D table, radians (−0.8 to 0.8 by 0.1).
    pub bearing_edges: Vec<f64>,
    /// Range bin edges of the noise table, metres (0, 1, …, 7, 9).
    pub noise_edges: Vec<f64>,
    /// A landmark detection with `|Δr|` above this (0.5 m) is gross.
    pub gross_range: f64,
    /// … or with `|Δb|` above this (0.15 rad).
    pub gross_bearing: f64,
    /// Tubes and robots occlude within this radius (0.12 m) of their centre.
    pub occluder_radius: f64,
    /// A robot's bearing bin is blind when its P_D is below this fraction (0.25)
    /// of the other robots' P_D in that bin …
    pub blind_ratio: f64,
    /// … both with at least this many opportunities (50).
    pub blind_min_n: u64,
    /// Odometry error windows last at least this many seconds (1 s).
    pub odometry_window: f64,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        let edges = |lo: f64, step: f64, n: usize| (0..=n).map(|k| lo + step * k as f64).collect::<Vec<_>>();
        let round = |v: Vec<f64>| v.into_iter().map(|x| (x * 1e9).round() / 1e9).collect();
        Self {
            robots: None,
            frames: FrameOptions::default(),
            max_groundtruth_gap: 0.25,
            range_edges: round(edges(0.0, 0.5, 18)),
            bearing_edges: round(edges(-0.8, 0.1, 16)),
            noise_edges: vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 9.0],
            gross_range: 0.5,
            gross_bearing: 0.15,
            occluder_radius: 0.12,
            blind_ratio: 0.25,
            blind_min_n: 50,
            odometry_window: 1.0,
        }
    }
}

fn invalid(what: &str, value: impl ToString, rule: &'static str) -> MrclamError {
    MrclamError::Invalid { what: what.into(), value: value.to_string(), rule }
}

fn check_edges(what: &str, e: &[f64]) -> Result<(), MrclamError> {
    if e.len() < 2 || e.iter().any(|x| !x.is_finite()) || e.windows(2).any(|w| w[1] <= w[0]) {
        return Err(invalid(what, format!("{e:?}"), "at least 2 finite, strictly increasing edges"));
    }
    Ok(())
}

/// One tube in one frame as the true pose sees it: a detection opportunity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen {
    /// The tube's subject.
    pub subject: u32,
    /// Range from the true pose, metres.
    pub range: f64,
    /// Bearing from the true pose, radians.
    pub bearing: f64,
    /// Another tube or robot nearer on the line of sight, within
    /// [`CalibrateOptions::occluder_radius`] of it.
    pub occluded: bool,
    /// The frame holds a detection labelled with this tube.
    pub detected: bool,
}

/// Every tube of `dataset` seen from `pose` at `time` by `robot`, with the
/// tubes whose labelled detections the frame holds marked `detected` (the
/// calibration's opportunities; the same rule for [`calibrate`] and for any
/// check of a model against the data).
pub fn seen_from(
    dataset: &Dataset,
    robot: u32,
    pose: &Pose2,
    time: f64,
    detected: &[u32],
    options: &CalibrateOptions,
) -> Vec<Seen> {
    let gap = options.max_groundtruth_gap;
    let landmarks = dataset.landmarks.iter().map(|l| (l.subject, Vec2::new(l.x, l.y)));
    let others: Vec<Vec2> = dataset
        .robots
        .iter()
        .filter(|r| r.id != robot)
        .filter_map(|r| r.groundtruth.pose_at(time, gap))
        .map(|o| o.position())
        .collect();
    let occluders: Vec<(f64, f64)> =
        landmarks.clone().map(|l| l.1).chain(others).map(|m| observe(pose, &m)).map(|z| (z.range, z.bearing)).collect();
    landmarks
        .map(|(subject, m)| {
            let z = observe(pose, &m);
            let occluded = occluders.iter().any(|(r, b)| {
                *r < z.range - 1e-9 && wrap_angle(b - z.bearing).abs() < (options.occluder_radius / r.max(1e-6)).atan()
            });
            Seen { subject, range: z.range, bearing: z.bearing, occluded, detected: detected.contains(&subject) }
        })
        .collect()
}

/// One robot's frames: logged flag and the opportunities (None: no ground truth).
struct RobotFrames {
    logged: Vec<bool>,
    seen: Vec<Option<Vec<Seen>>>,
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Bias, robust σ and sd of residual pairs `(Δr, Δb)`.
fn noise_stats(res: &[(f64, f64)]) -> NoiseStats {
    let one = |mut v: Vec<f64>| -> (f64, f64, f64, f64) {
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n.max(1.0);
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
        let med = median(&mut v);
        let mut dev: Vec<f64> = v.iter().map(|x| (x - med).abs()).collect();
        (med, 1.4826 * median(&mut dev), sd, mean)
    };
    let (rb, rs, rsd, rm) = one(res.iter().map(|r| r.0).collect());
    let (bb, bs, bsd, bm) = one(res.iter().map(|r| r.1).collect());
    NoiseStats {
        n: res.len() as u64,
        range_bias: rb,
        range_sigma: rs,
        range_sd: rsd,
        range_mean: rm,
        bearing_bias: bb,
        bearing_sigma: bs,
        bearing_sd: bsd,
        bearing_mean: bm,
    }
}

/// Calibrates the sensor of `dataset` against its ground truth (docs/REALDATA.md):
///
/// 1. frames per robot by [`split`] (empty frames synthesised); the robot's
///    pose at each frame time interpolated from its ground truth;
/// 2. noise: residuals `z − h(x_GT, m_k)` of landmark-labelled detections,
///    gross ones counted and set aside, by true range;
/// 3. field of view: the envelope of the non-gross detections' measured
///    bearings and ranges (so it contains every detection used);
/// 4. opportunities: every landmark whose true `(r, b)` falls in the P_D
///    table's domain at a frame, occluded if a nearer tube or robot lies
///    within `atan(radius / r′)` of its bearing, detected if a detection of
///    the frame carries its barcode;
/// 5. blind masks: bearing bins (ranges inside the envelope's core) where a
///    robot's P_D is below `blind_ratio` of the other robots' pooled P_D;
/// 6. P_D table over the unoccluded opportunities outside the blind masks;
///    burstiness over consecutive frames with the landmark in view.
pub fn calibrate(dataset: &Dataset, options: &CalibrateOptions) -> Result<SensorProfile, MrclamError> {
    check_edges("range_edges", &options.range_edges)?;
    check_edges("bearing_edges", &options.bearing_edges)?;
    check_edges("noise_edges", &options.noise_edges)?;
    for (what, v) in [
        ("max_groundtruth_gap", options.max_groundtruth_gap),
        ("gross_range", options.gross_range),
        ("gross_bearing", options.gross_bearing),
        ("occluder_radius", options.occluder_radius),
        ("blind_ratio", options.blind_ratio),
        ("odometry_window", options.odometry_window),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(what, v, "must be finite and >= 0"));
        }
    }
    let ids: Vec<u32> = match &options.robots {
        Some(ids) if ids.is_empty() => return Err(invalid("robots", "[]", "name at least one robot")),
        Some(ids) => ids.clone(),
        None => dataset.robots.iter().map(|r| r.id).collect(),
    };
    let gap = options.max_groundtruth_gap;
    let landmarks: Vec<(u32, Vec2)> = dataset.landmarks.iter().map(|l| (l.subject, Vec2::new(l.x, l.y))).collect();
    let mut profiles = Vec::new();
    let mut frames_of = Vec::new();
    let mut residuals: Vec<(f64, (f64, f64))> = Vec::new();
    let (mut bearings, mut ranges) = (Vec::new(), Vec::new());
    let mut odometry = OdometryAccumulator::default();
    for &id in &ids {
        // An empty measurement file has no camera clock: its period would be
        // inf and every noise 0, a profile that calibrates nothing.
        if dataset.robot(id).is_some_and(|log| log.measurements.is_empty()) {
            return Err(invalid(
                &format!("Robot{id}_Measurement.dat: records"),
                0,
                "a calibrated robot needs camera measurements (is the file empty?)",
            ));
        }
        let (input, labels) = split(dataset, id, &options.frames)?;
        let log = dataset.robot(id).ok_or_else(|| invalid("robot", id, "not in the dataset"))?;
        odometry.add_robot(&input, &log.groundtruth, gap, options.odometry_window);
        let mut rp = RobotProfile {
            id,
            period: input.clock.period,
            frames_logged: input.clock.logged as u64,
            frames_synthesized: input.clock.synthesized as u64,
            ..RobotProfile::default()
        };
        let mut own = Vec::new();
        let mut rf = RobotFrames { logged: Vec::new(), seen: Vec::new() };
        for (frame, fl) in input.frames.iter().zip(&labels.frames) {
            rf.logged.push(!frame.synthesized);
            let Some(pose) = log.groundtruth.pose_at(frame.time, gap) else {
                rp.frames_without_groundtruth += 1;
                rf.seen.push(None);
                continue;
            };
            let mut detected_subjects = Vec::new();
            for (d, l) in frame.detections.iter().zip(&fl.detections) {
                match l.subject {
                    Subject::Robot(_) => rp.robot_detections += 1,
                    Subject::Unknown { .. } => rp.unknown_detections += 1,
                    Subject::Landmark(s) => {
                        rp.landmark_detections += 1;
                        detected_subjects.push(s);
                        let Some(&(_, m)) = landmarks.iter().find(|l| l.0 == s) else { continue };
                        let truth = observe(&pose, &m);
                        let (dr, db) = (d.range - truth.range, wrap_angle(d.bearing - truth.bearing));
                        if dr.abs() > options.gross_range || db.abs() > options.gross_bearing {
                            rp.gross += 1;
                        } else {
                            own.push((dr, db));
                            residuals.push((truth.range, (dr, db)));
                            bearings.push(d.bearing);
                            ranges.push(d.range);
                        }
                    }
                }
            }
            rf.seen.push(Some(seen_from(dataset, id, &pose, frame.time, &detected_subjects, options)));
        }
        rp.noise = noise_stats(&own);
        profiles.push(rp);
        frames_of.push(rf);
    }
    let field_of_view = envelope(&mut bearings, &mut ranges);
    let noise = options
        .noise_edges
        .windows(2)
        .filter_map(|w| {
            let bin: Vec<(f64, f64)> = residuals.iter().filter(|r| r.0 >= w[0] && r.0 < w[1]).map(|r| r.1).collect();
            (!bin.is_empty()).then(|| NoiseBin { range_lo: w[0], range_hi: w[1], stats: noise_stats(&bin) })
        })
        .collect();
    let masks = blind_masks(&frames_of, &field_of_view, options);
    let mut detection = DetectionTable {
        range_edges: options.range_edges.clone(),
        bearing_edges: options.bearing_edges.clone(),
        n: vec![vec![0; options.bearing_edges.len() - 1]; options.range_edges.len() - 1],
        detected: vec![vec![0; options.bearing_edges.len() - 1]; options.range_edges.len() - 1],
    };
    let (mut occluded, mut burst, mut burst_logged) = (Count::default(), Burst::default(), Burst::default());
    for ((rf, rp), mask) in frames_of.iter().zip(profiles.iter_mut()).zip(&masks) {
        rp.blind = mask.clone();
        let in_view = |s: &Seen| {
            field_of_view.contains(s.range, s.bearing) && !mask.iter().any(|b| (b[0]..b[1]).contains(&s.bearing))
        };
        for (k, frame) in rf.seen.iter().enumerate() {
            let Some(seen) = frame else { continue };
            for (j, s) in seen.iter().enumerate() {
                let masked = mask.iter().any(|b| (b[0]..b[1]).contains(&s.bearing));
                if s.occluded {
                    if in_view(s) {
                        occluded.add(s.detected);
                    }
                    continue;
                }
                if !masked
                    && let (Some(i), Some(c)) = (
                        DetectionTable::bin(&detection.range_edges, s.range),
                        DetectionTable::bin(&detection.bearing_edges, s.bearing),
                    )
                {
                    detection.n[i][c] += 1;
                    detection.detected[i][c] += u64::from(s.detected);
                }
                if !in_view(s) {
                    continue;
                }
                rp.in_view.add(s.detected);
                if rf.logged[k] {
                    rp.in_view_logged.add(s.detected);
                }
                let prev = k.checked_sub(1).and_then(|p| rf.seen[p].as_ref()).and_then(|v| v.get(j));
                if let Some(p) = prev.filter(|p| !p.occluded && in_view(p)) {
                    let cell = if p.detected { &mut rp.burst.after_detect } else { &mut rp.burst.after_miss };
                    cell.add(s.detected);
                    if rf.logged[k] && rf.logged[k - 1] {
                        let cell =
                            if p.detected { &mut burst_logged.after_detect } else { &mut burst_logged.after_miss };
                        cell.add(s.detected);
                    }
                }
            }
        }
        for (dst, src) in
            [(&mut burst.after_detect, rp.burst.after_detect), (&mut burst.after_miss, rp.burst.after_miss)]
        {
            dst.n += src.n;
            dst.detected += src.detected;
        }
    }
    Ok(SensorProfile {
        dataset: dataset.name.clone(),
        robots: ids,
        options: ProfileOptions {
            merge_within: options.frames.merge_within,
            max_groundtruth_gap: gap,
            gross_range: options.gross_range,
            gross_bearing: options.gross_bearing,
            occluder_radius: options.occluder_radius,
            blind_ratio: options.blind_ratio,
            blind_min_n: options.blind_min_n,
        },
        field_of_view,
        detection,
        occluded,
        burst,
        burst_logged,
        noise,
        odometry: odometry.finish(options.odometry_window),
        robot: profiles,
    })
}

/// Sums of squared odometry errors over windows (see [`OdometryNoise`]).
#[derive(Default)]
struct OdometryAccumulator {
    windows: u64,
    seconds: f64,
    sq: [f64; 3],
}

impl OdometryAccumulator {
    /// Windows of at least `window` seconds between frames with ground truth;
    /// a frame without ground truth restarts the window.
    fn add_robot(&mut self, input: &EstimatorInput, truth: &Trajectory, gap: f64, window: f64) {
        let mut anchor: Option<(f64, Pose2, Pose2)> = None;
        for frame in &input.frames {
            let Some(gt) = truth.pose_at(frame.time, gap) else {
                anchor = None;
                continue;
            };
            match anchor.as_mut() {
                None => anchor = Some((frame.time, gt, Pose2::new(0.0, 0.0, 0.0))),
                Some((t0, gt0, odo)) => {
                    *odo = odo.compose(&frame.increment);
                    if frame.time - *t0 >= window {
                        let e = pose_difference(&gt0.inverse().compose(&gt), odo);
                        for (s, x) in self.sq.iter_mut().zip(e.iter()) {
                            *s += x * x;
                        }
                        self.windows += 1;
                        self.seconds += frame.time - *t0;
                        anchor = Some((frame.time, gt, Pose2::new(0.0, 0.0, 0.0)));
                    }
                }
            }
        }
    }

    fn finish(&self, window: f64) -> OdometryNoise {
        let s = |k: usize| if self.seconds > 0.0 { (self.sq[k] / self.seconds).sqrt() } else { 0.0 };
        OdometryNoise { windows: self.windows, window, seconds: self.seconds, along: s(0), across: s(1), heading: s(2) }
    }
}

fn envelope(bearings: &mut [f64], ranges: &mut [f64]) -> FieldOfView {
    bearings.sort_by(f64::total_cmp);
    ranges.sort_by(f64::total_cmp);
    FieldOfView {
        bearing_min: bearings.first().copied().unwrap_or(0.0),
        bearing_max: bearings.last().copied().unwrap_or(0.0),
        range_min: ranges.first().copied().unwrap_or(0.0),
        range_max: ranges.last().copied().unwrap_or(0.0),
        bearing_core: [quantile(bearings, 0.005), quantile(bearings, 0.995)],
        range_core: [quantile(ranges, 0.005), quantile(ranges, 0.995)],
        n: bearings.len() as u64,
    }
}

/// Per robot, the blind bearing intervals (merged adjacent bins of the P_D
/// table's bearing edges, clipped to the field of view).
fn blind_masks(frames: &[RobotFrames], fov: &FieldOfView, o: &CalibrateOptions) -> Vec<Vec<[f64; 2]>> {
    let nb = o.bearing_edges.len() - 1;
    let counts: Vec<Vec<Count>> = frames
        .iter()
        .map(|rf| {
            let mut c = vec![Count::default(); nb];
            for s in rf.seen.iter().flatten().flatten() {
                let core = (fov.range_core[0]..=fov.range_core[1]).contains(&s.range);
                if let Some(j) = DetectionTable::bin(&o.bearing_edges, s.bearing).filter(|_| core && !s.occluded) {
                    c[j].add(s.detected);
                }
            }
            c
        })
        .collect();
    (0..frames.len())
        .map(|r| {
            let mut out: Vec<[f64; 2]> = Vec::new();
            for j in 0..nb {
                let (lo, hi) = (o.bearing_edges[j], o.bearing_edges[j + 1]);
                if hi <= fov.bearing_min || lo >= fov.bearing_max {
                    continue;
                }
                let mut rest = Count::default();
                for (_, c) in counts.iter().enumerate().filter(|(q, _)| *q != r) {
                    rest.n += c[j].n;
                    rest.detected += c[j].detected;
                }
                let own = counts[r][j];
                let blind = own.n >= o.blind_min_n
                    && rest.n >= o.blind_min_n
                    && rest.p() >= 0.1
                    && own.p() < o.blind_ratio * rest.p();
                if blind {
                    let (lo, hi) = (lo.max(fov.bearing_min), hi.min(fov.bearing_max));
                    match out.last_mut() {
                        Some(last) if last[1] >= lo => last[1] = hi,
                        _ => out.push([lo, hi]),
                    }
                }
            }
            out
        })
        .collect()
}
