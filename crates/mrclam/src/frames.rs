//! Frames on the camera's clock, odometry folded per frame, and the split of
//! a robot's log into what an estimator may see and what only a scorer may.

use crate::read::{MeasurementRecord, OdometryRecord};
use crate::{Dataset, MrclamError, Subject};
use naps_geometry::Pose2;
use naps_geometry::unicycle::{UnicycleInput, increment};

/// How detections become frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameOptions {
    /// Detections no more than this many seconds after a frame's first
    /// detection belong to that frame (one image's detections carry stamps
    /// up to ~2 ms apart). Default 0.02 s; 0 groups equal stamps only.
    pub merge_within: f64,
    /// The camera period in seconds; `None` estimates it ([`estimate_period`]).
    pub period: Option<f64>,
    /// Synthesise the unlogged empty frames between logged ones (default true).
    pub synthesize_empty: bool,
    /// A command held longer than this many seconds (the next one came late)
    /// is counted in [`EstimatorInput::long_holds`]. Default 0.5 s.
    pub long_hold: f64,
}

impl Default for FrameOptions {
    fn default() -> Self {
        Self { merge_within: 0.02, period: None, synthesize_empty: true, long_hold: 0.5 }
    }
}

impl FrameOptions {
    fn validate(&self) -> Result<(), MrclamError> {
        let bad =
            |what: &str, v: f64, rule| Err(MrclamError::Invalid { what: what.into(), value: v.to_string(), rule });
        if !(self.merge_within.is_finite() && self.merge_within >= 0.0) {
            return bad("merge_within", self.merge_within, "must be finite and >= 0");
        }
        if let Some(p) = self.period
            && !(p.is_finite() && p > self.merge_within)
        {
            return bad("period", p, "must be finite and > merge_within");
        }
        if !(self.long_hold.is_finite() && self.long_hold > 0.0) {
            return bad("long_hold", self.long_hold, "must be finite and > 0");
        }
        Ok(())
    }
}

/// One range–bearing detection as the estimator sees it: no barcode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Its own time stamp, seconds (within `merge_within` of the frame's).
    pub time: f64,
    /// Range, metres.
    pub range: f64,
    /// Bearing, radians.
    pub bearing: f64,
}

/// A held piece of one velocity command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometrySegment {
    /// The command.
    pub input: UnicycleInput,
    /// How long it held within the interval, seconds (> 0).
    pub dt: f64,
}

/// One camera frame: its detections and the motion since the previous frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The frame time: its first detection's stamp, or the synthesised slot.
    pub time: f64,
    /// True for an empty frame put on the clock, not logged.
    pub synthesized: bool,
    /// The detections, in file order.
    pub detections: Vec<Detection>,
    /// The commands held since the previous frame (since the input's start for
    /// the first), in order.
    pub odometry: Vec<OdometrySegment>,
    /// Their composition: the motion since the previous frame in that frame's
    /// body frame (exact unicycle arcs).
    pub increment: Pose2,
}

/// The camera clock of one robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanClock {
    /// Period, seconds.
    pub period: f64,
    /// Whether the period was estimated from the data (else given).
    pub estimated: bool,
    /// Frames logged (with ≥ 1 detection).
    pub logged: usize,
    /// Empty frames synthesised.
    pub synthesized: usize,
}

/// Everything an estimator of one robot receives. It has, by construction,
/// no barcode, no subject and no ground truth: only time stamps, ranges,
/// bearings and velocity commands.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorInput {
    /// The robot (which log; not a label of any detection).
    pub robot: u32,
    /// The time the first frame's odometry starts from (the first command's,
    /// or the first frame's if no command is earlier).
    pub start_time: f64,
    /// The camera clock.
    pub clock: ScanClock,
    /// The frames, by time.
    pub frames: Vec<Frame>,
    /// Commands held longer than [`FrameOptions::long_hold`] (odometry gaps).
    pub long_holds: usize,
}

/// The truth of one detection: joined to the estimator's by (frame time, index).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectionLabel {
    /// The barcode read.
    pub barcode: u32,
    /// What it stands for.
    pub subject: Subject,
}

/// The labels of one frame, in the order of its detections.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameLabels {
    /// The frame's time (equal to the estimator frame's).
    pub time: f64,
    /// One label per detection.
    pub detections: Vec<DetectionLabel>,
}

/// The scoring side of [`split`]: per frame and detection, the subject.
#[derive(Debug, Clone, PartialEq)]
pub struct Labels {
    /// The robot.
    pub robot: u32,
    /// One entry per estimator frame, same order and times.
    pub frames: Vec<FrameLabels>,
}

impl Labels {
    /// The label of detection `index` of the frame at `time` (exact time, as
    /// copied from the estimator's frame).
    pub fn get(&self, time: f64, index: usize) -> Option<&DetectionLabel> {
        let k = self.frames.partition_point(|f| f.time < time);
        self.frames.get(k).filter(|f| f.time == time)?.detections.get(index)
    }
}

/// The camera period estimated from logged frame times: `P₀` = the lower
/// quartile of the gaps between consecutive frames (more than half the gaps
/// are one period, the rest multiples), then twice `P ← Σgᵢ / Σkᵢ` over the
/// gaps with `kᵢ = round(gᵢ/P) ∈ [1, 20]` and `|gᵢ/P − kᵢ| ≤ 0.2` (least
/// squares of `gᵢ ≈ kᵢP` weighted by `kᵢ`). `None` with fewer than 2 gaps.
pub fn estimate_period(frame_times: &[f64]) -> Option<f64> {
    let mut gaps: Vec<f64> = frame_times.windows(2).map(|w| w[1] - w[0]).filter(|g| *g > 0.0).collect();
    if gaps.len() < 2 {
        return None;
    }
    gaps.sort_by(f64::total_cmp);
    let mut p = gaps[gaps.len() / 4];
    for _ in 0..2 {
        let (mut sg, mut sk) = (0.0, 0.0);
        for g in &gaps {
            let k = (g / p).round();
            if (1.0..=20.0).contains(&k) && (g / p - k).abs() <= 0.2 {
                sg += g;
                sk += k;
            }
        }
        if sk > 0.0 {
            p = sg / sk;
        }
    }
    Some(p)
}

/// Groups time-sorted records into frames: `(first time, records)`.
pub fn group_frames(records: &[MeasurementRecord], merge_within: f64) -> Vec<(f64, Vec<MeasurementRecord>)> {
    let mut out: Vec<(f64, Vec<MeasurementRecord>)> = Vec::new();
    for r in records {
        match out.last_mut() {
            Some((t0, members)) if r.time - *t0 <= merge_within => members.push(*r),
            _ => out.push((r.time, vec![*r])),
        }
    }
    out
}

/// The frame times with the empty slots added: between logged frames `a`, `b`
/// with `k = round((b − a)/P) ≥ 2`, `k − 1` synthesised times `a + j(b − a)/k`
/// (phase-locked to both neighbours; nothing before the first or after the
/// last logged frame). Returns `(time, logged index or None)`.
pub fn clock_times(logged: &[f64], period: f64) -> Vec<(f64, Option<usize>)> {
    let mut out = Vec::with_capacity(logged.len() * 2);
    for (i, t) in logged.iter().enumerate() {
        if i > 0 {
            let a = logged[i - 1];
            let k = ((t - a) / period).round();
            if (2.0..1e6).contains(&k) {
                let n = k as usize;
                for j in 1..n {
                    out.push((a + (t - a) * j as f64 / k, None));
                }
            }
        }
        out.push((*t, Some(i)));
    }
    out
}

/// The commands held on `[a, b]` (zero-order hold: a command holds until the
/// next; the last one holds on; nothing before the first), from index `*k` on;
/// advances `*k` for the next, later interval.
pub fn fold_odometry(odometry: &[OdometryRecord], k: &mut usize, a: f64, b: f64) -> Vec<OdometrySegment> {
    let mut out = Vec::new();
    while *k + 1 < odometry.len() && odometry[*k + 1].time <= a {
        *k += 1;
    }
    let mut i = *k;
    while i < odometry.len() && odometry[i].time < b {
        let start = odometry[i].time.max(a);
        let end = odometry.get(i + 1).map_or(b, |n| n.time.min(b));
        if end > start {
            out.push(OdometrySegment { input: UnicycleInput::new(odometry[i].v, odometry[i].omega), dt: end - start });
        }
        if odometry.get(i + 1).is_some_and(|n| n.time < b) {
            i += 1;
        } else {
            break;
        }
    }
    *k = i;
    out
}

/// The composition of the held arcs (in the body frame at the interval's start).
pub fn compose_segments(segments: &[OdometrySegment]) -> Pose2 {
    segments.iter().fold(Pose2::identity(), |acc, s| acc.compose(&increment(&s.input, s.dt)))
}

/// Splits robot `robot`'s log into the estimator's input and the scoring
/// labels. Frames follow [`FrameOptions`]; the labels come from the barcodes
/// through `Barcodes.dat` ([`Dataset::subject_of`]).
pub fn split(dataset: &Dataset, robot: u32, options: &FrameOptions) -> Result<(EstimatorInput, Labels), MrclamError> {
    options.validate()?;
    let log = dataset.robot(robot).ok_or_else(|| MrclamError::Invalid {
        what: "robot".into(),
        value: robot.to_string(),
        rule: "no Robot{i}_*.dat files for this robot in the dataset",
    })?;
    let groups = group_frames(&log.measurements, options.merge_within);
    let logged: Vec<f64> = groups.iter().map(|g| g.0).collect();
    let (period, estimated) = match options.period {
        Some(p) => (p, false),
        None => (estimate_period(&logged).unwrap_or(f64::INFINITY), true),
    };
    let times = if options.synthesize_empty && period.is_finite() {
        clock_times(&logged, period)
    } else {
        logged.iter().enumerate().map(|(i, t)| (*t, Some(i))).collect()
    };
    let start_time = match (log.odometry.first(), logged.first()) {
        (Some(o), Some(f)) => o.time.min(*f),
        (Some(o), None) => o.time,
        (None, Some(f)) => *f,
        (None, None) => 0.0,
    };
    let long_holds = log.odometry.windows(2).filter(|w| w[1].time - w[0].time > options.long_hold).count();
    let mut frames = Vec::with_capacity(times.len());
    let mut labels = Vec::with_capacity(times.len());
    let (mut k, mut prev) = (0, start_time);
    for (t, idx) in &times {
        let odometry = fold_odometry(&log.odometry, &mut k, prev, *t);
        prev = *t;
        let members: &[MeasurementRecord] = idx.and_then(|i| groups.get(i)).map_or(&[], |g| g.1.as_slice());
        frames.push(Frame {
            time: *t,
            synthesized: idx.is_none(),
            detections: members
                .iter()
                .map(|m| Detection { time: m.time, range: m.range, bearing: m.bearing })
                .collect(),
            increment: compose_segments(&odometry),
            odometry,
        });
        labels.push(FrameLabels {
            time: *t,
            detections: members
                .iter()
                .map(|m| DetectionLabel { barcode: m.barcode, subject: dataset.subject_of(m.barcode) })
                .collect(),
        });
    }
    let clock = ScanClock { period, estimated, logged: logged.len(), synthesized: times.len() - logged.len() };
    Ok((EstimatorInput { robot, start_time, clock, frames, long_holds }, Labels { robot, frames: labels }))
}

/// Joins the two sides of [`split`] back into measurement records, by
/// (frame time, detection index); an estimator frame without its labels (or
/// with a different number of them) is a [`MrclamError::Invalid`].
pub fn rejoin(input: &EstimatorInput, labels: &Labels) -> Result<Vec<MeasurementRecord>, MrclamError> {
    let mut out = Vec::new();
    for f in &input.frames {
        for (i, d) in f.detections.iter().enumerate() {
            let l = labels.get(f.time, i).ok_or_else(|| MrclamError::Invalid {
                what: format!("labels of frame at {} s, detection {i}", f.time),
                value: "absent".into(),
                rule: "every estimator detection must have a label",
            })?;
            out.push(MeasurementRecord { time: d.time, barcode: l.barcode, range: d.range, bearing: d.bearing });
        }
    }
    Ok(out)
}
