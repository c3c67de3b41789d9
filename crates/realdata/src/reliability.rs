//! The detection models against what the camera did: a reliability diagram
//! of the predicted `P_D` of every tube in every clock frame, seen from the
//! ground-truth pose, against whether the frame holds a detection labelled
//! with that tube.
//!
//! | model | prediction for a tube at `(r, b)` | is the NI of |
//! |---|---|---|
//! | `scalar` | `v_ap` (the pooled in-view P_D) inside the symmetric sector bounding the field of view, 0 outside | `naps` at its prior `v̂` (its IIR filter then moves `v̂` per hypothesis) |
//! | `table` | `P_D(r, b)` of the profile's table ([`super::pd::table`], scale 1), the robot's blind bearings 0 | an independent-frames `naps_pd` |
//! | `two_state` | `v̂(state) · min(1, s·P_D(r, b))`, `v̂` = 1 after the tube was detected in the previous frame, `P(d∣m₋)/P(d∣d₋)` after a miss, the chain's start value when it was not in view; `s = P(d∣d₋)/P(d)` | `naps_pd` |
//! | `conditional` | the per-cell conditional table `P_D(r, b ∣ d₋)`, `P_D(r, b ∣ m₋)`, `P_D(r, b ∣ start)` ([`ConditionalTable`]) fitted on the same opportunities (in-sample) | — (the model the two-state diagram asks for) |
//! | `conditional_loro` | the same table fitted on the other robots' opportunities, each robot scored on its own (leave one robot out; only with two robots or more) | — |
//!
//! Opportunities are the calibration's ([`naps_mrclam::seen_from`]): every
//! tube inside the field of view's envelope from the true pose, frames
//! without ground truth left out; occluded tubes are kept ([`Occluded::Keep`]:
//! the estimator cannot know them) or dropped ([`Occluded::Drop`]: the
//! opportunities the table was fitted on). This is in-sample
//! on the calibration's own dataset: it checks the form of each model (is
//! the predicted rate the rate that happens?), not that it transfers.
//!
//! Per model: bins of the prediction with their observed rate (Wilson 95 %),
//! the Brier score `mean (p − y)²` and the log loss `−mean ln p(y)` (with
//! `p` clamped to `[1e-6, 1 − 1e-6]`).

use super::RealDataError;
use super::pd;
use super::setup::pooled_in_view;
use naps_experiment::stats::Proportion;
use naps_mrclam::{CalibrateOptions, Dataset, FrameOptions, SensorProfile, Subject, seen_from, split};
use serde::Serialize;
use std::fmt::Write as _;

/// Bins of the predicted P_D: `[k/10, (k+1)/10)`, the last closed.
pub const BINS: usize = 10;

/// One bin of a model's diagram.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Bin {
    /// Opportunities whose prediction fell in the bin, and how many were detected.
    pub observed: Proportion,
    /// The mean prediction in the bin.
    pub predicted: f64,
}

/// One model's diagram and scores.
#[derive(Debug, Clone, Serialize)]
pub struct ModelReliability {
    /// `scalar`, `table`, `two_state`, `conditional` or `conditional_loro`.
    pub model: &'static str,
    /// [`BINS`] bins of the prediction.
    pub bins: Vec<Bin>,
    /// The mean prediction over every opportunity.
    pub mean_predicted: f64,
    /// Mean squared error of the prediction.
    pub brier: f64,
    /// Mean negative log-likelihood, nats.
    pub log_loss: f64,
}

/// The diagram of every model, over the robots asked for.
#[derive(Debug, Clone, Serialize)]
pub struct Reliability {
    /// The robots.
    pub robots: Vec<u32>,
    /// Opportunities (tube × clock frame with ground truth, inside the envelope).
    pub opportunities: u64,
    /// Of which detected.
    pub detected: u64,
    /// Of which occluded.
    pub occluded: u64,
    /// Whether occluded tubes were counted.
    pub occlusion: Occluded,
    /// One entry per model.
    pub models: Vec<ModelReliability>,
}

#[derive(Default)]
struct Acc {
    bins: Vec<(Proportion, f64)>,
    n: u64,
    sum_p: f64,
    sq: f64,
    nll: f64,
}

impl Acc {
    fn add(&mut self, p: f64, y: bool) {
        if self.bins.is_empty() {
            self.bins = vec![(Proportion::default(), 0.0); BINS];
        }
        let k = ((p * BINS as f64) as usize).min(BINS - 1);
        let (b, s) = &mut self.bins[k];
        b.n += 1;
        b.successes += u64::from(y);
        *s += p;
        self.n += 1;
        self.sum_p += p;
        let yv = f64::from(u8::from(y));
        self.sq += (p - yv) * (p - yv);
        let q = p.clamp(1e-6, 1.0 - 1e-6);
        self.nll -= if y { q.ln() } else { (1.0 - q).ln() };
    }

    fn finish(self, model: &'static str) -> ModelReliability {
        let n = self.n.max(1) as f64;
        let bins = if self.bins.is_empty() { vec![(Proportion::default(), 0.0); BINS] } else { self.bins };
        ModelReliability {
            model,
            bins: bins
                .into_iter()
                .map(|(observed, s)| Bin {
                    predicted: if observed.n > 0 { s / observed.n as f64 } else { 0.0 },
                    observed,
                })
                .collect(),
            mean_predicted: self.sum_p / n,
            brier: self.sq / n,
            log_loss: self.nll / n,
        }
    }
}

/// The state of a tube before an opportunity: not in view (or no ground
/// truth) in the previous frame, detected there, missed there.
const STATES: usize = 3;

/// One opportunity, kept for the conditional tables.
#[derive(Debug, Clone, Copy)]
struct Opportunity {
    robot: u32,
    range: f64,
    bearing: f64,
    /// 0: start (not in view before), 1: detected before, 2: missed before.
    state: usize,
    detected: bool,
}

/// The per-cell conditional detection table: for each previous state (start,
/// detected, missed) and cell of the profile's `(r, b)` grid, the rate of
/// detection. A cell with fewer than [`pd::MIN_CELL_N`] opportunities takes
/// its range row's rate in that state, a row with fewer its state's pooled
/// rate ([choice] docs/REALDATA.md: the rule `naps_pd`'s table uses for its
/// thin cells).
#[derive(Debug, Clone)]
pub struct ConditionalTable {
    range_edges: Vec<f64>,
    bearing_edges: Vec<f64>,
    /// `[state][row][column]`: (opportunities, detections).
    cells: Vec<Vec<Vec<(u64, u64)>>>,
}

impl ConditionalTable {
    fn fit<'a>(profile: &SensorProfile, opportunities: impl Iterator<Item = &'a Opportunity>) -> Self {
        let d = &profile.detection;
        let (rows, cols) = (d.range_edges.len().saturating_sub(1), d.bearing_edges.len().saturating_sub(1));
        let mut cells = vec![vec![vec![(0u64, 0u64); cols]; rows]; STATES];
        for o in opportunities {
            let bin = |e: &[f64], x| naps_mrclam::profile::DetectionTable::bin(e, x);
            if let (Some(i), Some(j)) = (bin(&d.range_edges, o.range), bin(&d.bearing_edges, o.bearing)) {
                let c = &mut cells[o.state][i][j];
                c.0 += 1;
                c.1 += u64::from(o.detected);
            }
        }
        ConditionalTable { range_edges: d.range_edges.clone(), bearing_edges: d.bearing_edges.clone(), cells }
    }

    /// `P_D` of a tube at `(range, bearing)` in `state` (0 start, 1 detected before, 2 missed before).
    pub fn p(&self, range: f64, bearing: f64, state: usize) -> f64 {
        let rate = |(n, k): (u64, u64)| (n >= pd::MIN_CELL_N).then(|| k as f64 / n as f64);
        let sum = |it: &mut dyn Iterator<Item = (u64, u64)>| it.fold((0, 0), |a, c| (a.0 + c.0, a.1 + c.1));
        let Some(t) = self.cells.get(state) else { return 0.0 };
        let bin = |e: &[f64], x| naps_mrclam::profile::DetectionTable::bin(e, x);
        let (Some(i), Some(j)) = (bin(&self.range_edges, range), bin(&self.bearing_edges, bearing)) else {
            return 0.0;
        };
        rate(t[i][j])
            .or_else(|| rate(sum(&mut t[i].iter().copied())))
            .or_else(|| rate(sum(&mut t.iter().flatten().copied())))
            .unwrap_or(0.0)
    }
}

/// Which opportunities a [`reliability`] diagram counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Occluded {
    /// Every tube in the envelope: what the estimator faces (it cannot know occlusion).
    Keep,
    /// Unoccluded tubes only: the opportunities the table was fitted on.
    Drop,
}

/// The reliability of the three models on `robots` of `dataset` (all when `None`).
///
/// # Errors
/// [`RealDataError`] when a robot is missing, its log cannot be split, or the
/// profile does not make a valid table or chain.
pub fn reliability(
    dataset: &Dataset,
    profile: &SensorProfile,
    robots: Option<&[u32]>,
    occlusion: Occluded,
) -> Result<Reliability, RealDataError> {
    let robots: Vec<u32> = match robots {
        Some(r) => r.to_vec(),
        None => dataset.robots.iter().map(|r| r.id).collect(),
    };
    let fov = &profile.field_of_view;
    let half = fov.bearing_min.abs().max(fov.bearing_max.abs());
    let v_ap = pooled_in_view(profile);
    let chain = pd::two_state(profile)?;
    let scale = pd::burst_scale(profile, &chain);
    let options = CalibrateOptions::default();
    let (mut scalar, mut table, mut two) = (Acc::default(), Acc::default(), Acc::default());
    let (mut opportunities, mut detected, mut occluded) = (0u64, 0u64, 0u64);
    let mut kept: Vec<Opportunity> = Vec::new();
    for &robot in &robots {
        let log = dataset.robot(robot).ok_or(RealDataError::NoRobot { robot })?;
        let (input, labels) = split(dataset, robot, &FrameOptions::default())?;
        let plain = pd::table(profile, robot, 1.0)?;
        let scaled = pd::table(profile, robot, scale)?;
        // Per tube: whether it was detected in the previous frame, if in view.
        let mut previous: Vec<(u32, Option<bool>)> = Vec::new();
        for (frame, fl) in input.frames.iter().zip(&labels.frames) {
            let Some(pose) = log.groundtruth.pose_at(frame.time, options.max_groundtruth_gap) else {
                previous.clear();
                continue;
            };
            let subjects: Vec<u32> = fl
                .detections
                .iter()
                .filter_map(|l| match l.subject {
                    Subject::Landmark(s) => Some(s),
                    _ => None,
                })
                .collect();
            let mut now = Vec::new();
            for s in seen_from(dataset, robot, &pose, frame.time, &subjects, &options) {
                if !fov.contains(s.range, s.bearing) || (occlusion == Occluded::Drop && s.occluded) {
                    continue;
                }
                opportunities += 1;
                detected += u64::from(s.detected);
                occluded += u64::from(s.occluded);
                let inside = s.range <= fov.range_max && s.bearing.abs() <= half;
                scalar.add(if inside { v_ap } else { 0.0 }, s.detected);
                table.add(plain.p_detect(s.range, s.bearing), s.detected);
                let before = previous.iter().find(|p| p.0 == s.subject).and_then(|p| p.1);
                let v = match before {
                    Some(true) => chain.after_detection,
                    Some(false) => chain.after_miss,
                    None => chain.start,
                };
                let state = match before {
                    None => 0,
                    Some(true) => 1,
                    Some(false) => 2,
                };
                kept.push(Opportunity { robot, range: s.range, bearing: s.bearing, state, detected: s.detected });
                two.add((v * scaled.p_detect(s.range, s.bearing)).clamp(0.0, 1.0), s.detected);
                now.push((s.subject, Some(s.detected)));
            }
            previous = now;
        }
    }
    let mut models = vec![scalar.finish("scalar"), table.finish("table"), two.finish("two_state")];
    let fitted = ConditionalTable::fit(profile, kept.iter());
    let mut conditional = Acc::default();
    for o in &kept {
        conditional.add(fitted.p(o.range, o.bearing, o.state), o.detected);
    }
    models.push(conditional.finish("conditional"));
    if robots.len() >= 2 {
        let mut loro = Acc::default();
        for &r in &robots {
            let fitted = ConditionalTable::fit(profile, kept.iter().filter(|o| o.robot != r));
            for o in kept.iter().filter(|o| o.robot == r) {
                loro.add(fitted.p(o.range, o.bearing, o.state), o.detected);
            }
        }
        models.push(loro.finish("conditional_loro"));
    }
    Ok(Reliability { robots, opportunities, detected, occluded, occlusion, models })
}

impl Reliability {
    /// The diagram as a table: per model, the bins with opportunities.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} opportunities (tube × clock frame in the field of view, from the true pose), {} detected ({:.1} %), {} occluded",
            self.opportunities,
            self.detected,
            100.0 * self.detected as f64 / self.opportunities.max(1) as f64,
            self.occluded
        );
        for m in &self.models {
            let _ = writeln!(
                s,
                "{:<9} mean predicted {:.3}, Brier {:.4}, log loss {:.4} nats",
                m.model, m.mean_predicted, m.brier, m.log_loss
            );
            for (k, b) in m.bins.iter().enumerate().filter(|(_, b)| b.observed.n > 0) {
                let (lo, hi) = b.observed.wilson(naps_experiment::stats::Z95);
                let _ = writeln!(
                    s,
                    "  [{:.1}, {:.1})  n {:>8}  predicted {:.3}  observed {:.3} [{:.3}, {:.3}]",
                    k as f64 / BINS as f64,
                    (k + 1) as f64 / BINS as f64,
                    b.observed.n,
                    b.predicted,
                    b.observed.rate(),
                    lo,
                    hi
                );
            }
        }
        s
    }
}

impl Reliability {
    /// The diagram: observed detection rate against the mean prediction per
    /// bin (Wilson 95 % bars), one line per model, the diagonal for a
    /// calibrated model.
    pub fn svg(&self, title: &str) -> String {
        use naps_plot::svg::{LineChart, Marker, Series, XAxis};
        let mut series = vec![Series {
            name: "calibrated (observed = predicted)".into(),
            color: Some("#999999".into()),
            marker: None,
            points: vec![(0.0, 0.0, 0.0), (1.0, 1.0, 0.0)],
        }];
        for (m, marker) in
            self.models.iter().zip([Marker::Square, Marker::Ring, Marker::Dot, Marker::Cross, Marker::CircledCross])
        {
            let points = m
                .bins
                .iter()
                .filter(|b| b.observed.n > 0)
                .map(|b| {
                    let (lo, hi) = b.observed.wilson(naps_experiment::stats::Z95);
                    (b.predicted, b.observed.rate(), 0.5 * (hi - lo))
                })
                .collect();
            series.push(Series {
                name: format!("{} (Brier {:.4})", m.model, m.brier),
                color: None,
                marker: Some(marker),
                points,
            });
        }
        LineChart {
            title: title.into(),
            x_label: "predicted P_D (bin mean)".into(),
            y_label: "observed detection rate".into(),
            x_axis: XAxis::Numeric,
            y_range: Some((0.0, 1.0)),
            y_bounds: None,
            bars: false,
            notes: vec![format!(
                "{} opportunities (tube × clock frame in the field of view, from the Vicon pose; {} occluded{}), {} detected. In-sample (the profile was calibrated on these frames) but conditional_loro (fitted on the other robots).",
                self.opportunities,
                self.occluded,
                if self.occlusion == Occluded::Keep { ", kept" } else { "" },
                self.detected
            )],
            series,
        }
        .render(720.0, 520.0)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn the_conditional_table_is_the_counts_ratio_with_the_thin_cell_rule() {
        let p = SensorProfile::from_toml(naps_mrclam::DATASET6_PROFILE, "embedded").unwrap();
        let d = &p.detection;
        // Two cells of one range row, at their centres.
        let r = 0.5 * (d.range_edges[2] + d.range_edges[3]);
        let (b0, b1) =
            (0.5 * (d.bearing_edges[2] + d.bearing_edges[3]), 0.5 * (d.bearing_edges[4] + d.bearing_edges[5]));
        let o = |bearing, state, detected| Opportunity { robot: 1, range: r, bearing, state, detected };
        let mut v = Vec::new();
        // After a detection, cell b0: 40 opportunities, 30 detected.
        v.extend((0..40).map(|k| o(b0, 1, k < 30)));
        // After a miss: b0 thin (10, 1 detected), b1 thin (25, 5): the row has 35, 6.
        v.extend((0..10).map(|k| o(b0, 2, k < 1)));
        v.extend((0..25).map(|k| o(b1, 2, k < 5)));
        let t = ConditionalTable::fit(&p, v.iter());
        assert_eq!(t.p(r, b0, 1), 0.75);
        // The thin cell takes its row's rate in its state.
        assert_eq!(t.p(r, b0, 2), 6.0 / 35.0);
        assert_eq!(t.p(r, b1, 2), 6.0 / 35.0);
        // After a detection, b1 has no opportunity: the row (40, 30).
        assert_eq!(t.p(r, b1, 1), 0.75);
        // The start state has none anywhere: 0. Outside the grid: 0.
        assert_eq!(t.p(r, b0, 0), 0.0);
        assert_eq!(t.p(100.0, b0, 1), 0.0);
    }
}
