//! The per-detection associations of every run, as JSON lines
//! (`naps mrclam run --associations FILE`; the format is docs/OUTPUT.md's):
//! what an outside scorer needs, with the raw barcodes, to rescore a run
//! without this crate — one line per (run, estimator, frame with a detection).

use super::fly::{Assigned, Flown};
use super::setup::{Draw, Field, Segment};
use super::{RealEstimator, RunIdentity};
use naps_mrclam::EstimatorInput;
use serde::Serialize;

/// What an estimator made of one detection, as written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Assignment {
    /// `map` (an a-priori map feature), `created` (a feature the estimator
    /// made earlier), `new` (made a new feature), `clutter` (left unused),
    /// `removed` (not given to it: the landmarks-only oracle).
    pub kind: &'static str,
    /// The map feature's index (`kind = map`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<usize>,
    /// The subject number of the tube that feature stands for (`kind = map`;
    /// absent for a phantom).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tube: Option<u32>,
}

impl Assignment {
    /// The written form of `a` under the run's map.
    pub fn of(a: Assigned, draw: &Draw, field: &Field) -> Self {
        let plain = |kind| Assignment { kind, map: None, tube: None };
        match a {
            Assigned::Map(f) => Assignment {
                kind: "map",
                map: Some(f),
                tube: draw.map_tubes.get(f).copied().flatten().map(|k| field.subjects[k]),
            },
            Assigned::Created => plain("created"),
            Assigned::New => plain("new"),
            Assigned::Clutter => plain("clutter"),
            Assigned::Removed => plain("removed"),
        }
    }
}

/// One detection as the estimator received it, and what it made of it.
#[derive(Debug, Clone, Serialize)]
pub struct DetectionLine {
    /// The detection's own stamp, seconds (the log's).
    pub time: f64,
    /// Range, metres.
    pub range: f64,
    /// Bearing, radians.
    pub bearing: f64,
    /// The final ML hypothesis' association (the one `prec%` and the counts score).
    #[serde(rename = "final")]
    pub final_: Assignment,
    /// The ML hypothesis' association at this frame (`online%`).
    pub online: Assignment,
}

/// One line: a frame of one run and estimator.
#[derive(Debug, Clone, Serialize)]
pub struct FrameLine {
    /// The run (as in the report's rows).
    pub run: u64,
    /// The robot.
    pub robot: u32,
    /// Its segment.
    pub segment: usize,
    /// The draw within the segment.
    pub seed: u64,
    /// The estimator.
    pub estimator: RealEstimator,
    /// The frame, counted from the segment's first flown frame.
    pub frame: usize,
    /// The frame time, seconds (the ground truth is looked up at it).
    pub time: f64,
    /// Its detections, in file order.
    pub detections: Vec<DetectionLine>,
}

/// The lines of one estimator's flight on one run (frames without a detection omitted).
pub fn lines(
    id: &RunIdentity,
    estimator: RealEstimator,
    flown: &Flown,
    input: &EstimatorInput,
    segment: &Segment,
    draw: &Draw,
    field: &Field,
) -> Vec<String> {
    let mut out = Vec::new();
    for (i, frame) in segment.frames(input).iter().enumerate() {
        if frame.detections.is_empty() {
            continue;
        }
        let at = |v: &[Vec<Assigned>], j: usize| v.get(i).and_then(|a| a.get(j)).copied().unwrap_or(Assigned::Clutter);
        let detections = frame
            .detections
            .iter()
            .enumerate()
            .map(|(j, d)| DetectionLine {
                time: d.time,
                range: d.range,
                bearing: d.bearing,
                final_: Assignment::of(at(&flown.final_, j), draw, field),
                online: Assignment::of(at(&flown.online, j), draw, field),
            })
            .collect();
        let line = FrameLine {
            run: id.run,
            robot: id.robot,
            segment: id.segment,
            seed: id.seed,
            estimator,
            frame: i,
            time: frame.time,
            detections,
        };
        // A struct of numbers and strings always serialises.
        if let Ok(s) = serde_json::to_string(&line) {
            out.push(s);
        }
    }
    out
}
