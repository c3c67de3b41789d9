//! The experiment's outputs: one row per (run, estimator), the summary per
//! estimator, and the paired comparisons — as a table for people and as
//! JSON. Timings are kept out of the JSON, so equal options give equal bytes.

use super::score::{Counts, RunScore};
use super::{DetectionSet, MapChange, RealDataOptions, RealEstimator};
use naps_experiment::stats::{MeanVar, PairedComparison, Proportion, Z95};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;

/// One estimator on one run.
#[derive(Debug, Clone, Serialize)]
pub struct RunRow {
    /// The robot.
    pub robot: u32,
    /// Its segment index.
    pub segment: usize,
    /// The draw within the segment.
    pub seed: u64,
    /// The run index (the mission index of its seed).
    pub run: u64,
    /// The segment's start, dataset seconds.
    pub start_time: f64,
    /// Frames flown.
    pub frames: usize,
    /// The estimator.
    pub estimator: RealEstimator,
    /// Its score.
    pub score: RunScore,
    /// Hypotheses alive at the end.
    pub hypotheses: usize,
    /// Per frame flown, a digest of the online ML associations (for the paired divergence time).
    #[serde(skip)]
    pub online: Vec<Vec<super::fly::Assigned>>,
    /// Frame times flown, seconds since the segment's start (not serialised).
    #[serde(skip)]
    pub times: Vec<f64>,
    /// The sensor's ceiling on this run's segment ([`super::score::ceiling`]).
    pub ceiling: Counts,
    /// The nearest tube from the known-association EKF's poses ([`super::score::nearest_tube`]; zero without `known`).
    pub ceiling_known: Counts,
    /// The sensor's ceiling in the run's given (perturbed) map ([`super::score::ceiling_given`]).
    pub ceiling_given: Counts,
    /// Wall time of the flight, seconds (not serialised).
    #[serde(skip)]
    pub seconds: f64,
}

/// One estimator over every run.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The estimator.
    pub estimator: RealEstimator,
    /// Runs.
    pub runs: u64,
    /// Final-ML association counts, pooled.
    #[serde(rename = "final")]
    pub final_: Counts,
    /// Online association counts, pooled.
    pub online: Counts,
    /// Successes against the known-association EKF (pose and cluster precision).
    pub success: Proportion,
    /// The first round's successes (pose and tube precision).
    pub success_tube: Proportion,
    /// Successes against the raw ground truth.
    pub success_gt: Proportion,
    /// Runs where it died.
    pub extinct: u64,
    /// Median ATE, metres.
    pub ate_median: Option<f64>,
    /// Median of ATE / the known-association EKF's ATE on the same run.
    pub ate_ratio_median: Option<f64>,
    /// 90th percentile of that ratio.
    pub ate_ratio_p90: Option<f64>,
    /// Frames with no tube in view from the truth, and in how many the ML switched lineage.
    pub unseen_switches: Proportion,
}

/// `a − b` of two estimators on the same runs.
#[derive(Debug, Clone, Serialize)]
pub struct Paired {
    /// The first estimator.
    pub a: RealEstimator,
    /// The second.
    pub b: RealEstimator,
    /// Success, paired.
    pub success: PairedComparison,
    /// The first round's (tube-level) success, paired.
    pub success_tube: PairedComparison,
    /// Mean over segments of the per-segment mean difference of final tube precision.
    pub precision_difference: f64,
    /// Its standard error over segments.
    pub precision_se: f64,
    /// The same for cluster precision.
    pub cluster_difference: f64,
    /// Its standard error over segments.
    pub cluster_se: f64,
    /// Segments with a precision for both.
    pub segments: u64,
    /// Median over runs of the time from the start to the first frame at
    /// which the two estimators' online ML associations differ, seconds
    /// (runs where they never differ count as the whole segment).
    pub divergence_median: Option<f64>,
}

/// Everything the experiment measured.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Map σ, start σ, detections, map change, seeds, λ.
    pub setting: Setting,
    /// Per estimator.
    pub summaries: Vec<Summary>,
    /// Paired comparisons.
    pub paired: Vec<Paired>,
    /// The sensor's ceiling, pooled over the runs (counted once per run).
    pub ceiling: Counts,
    /// The nearest tube from the known-association EKF's poses, pooled.
    pub ceiling_known: Counts,
    /// The sensor's ceiling in the given (perturbed) maps, pooled.
    pub ceiling_given: Counts,
    /// Every row.
    pub rows: Vec<RunRow>,
    /// `(file name, SVG)` of the runs drawn (not serialised).
    #[serde(skip)]
    pub pictures: Vec<(String, String)>,
    /// With [`super::RealDataOptions::associations`], the JSON lines of
    /// [`super::associations`], in run order (not serialised here).
    #[serde(skip)]
    pub associations: Vec<String>,
}

/// The options that define the numbers.
#[derive(Debug, Clone, Serialize)]
pub struct Setting {
    /// σ_m.
    pub map_sigma: f64,
    /// σ of the start.
    pub start_sigma: [f64; 2],
    /// Detections given.
    pub detections: DetectionSet,
    /// Map change.
    pub map_change: MapChange,
    /// Draws per segment.
    pub seeds: u64,
    /// Master seed.
    pub master_seed: u64,
    /// λ.
    pub match_weight: f64,
    /// Segment spacing and length, seconds.
    pub segment_every: f64,
    /// Horizon.
    pub horizon: f64,
    /// `known`'s gate and robust handling.
    pub known: super::fly::KnownOptions,
    /// The kidnapped variant's jump σ (position m, heading rad), if any.
    pub kidnap: Option<[f64; 2]>,
}

fn quantile(v: &mut [f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[((v.len() - 1) as f64 * q).round() as usize])
}

/// The pairs compared, when both were flown.
const PAIRS: [(RealEstimator, RealEstimator); 6] = [
    (RealEstimator::Naps, RealEstimator::Pos),
    (RealEstimator::NapsPd, RealEstimator::Pos),
    (RealEstimator::NapsPd, RealEstimator::Naps),
    (RealEstimator::Ums, RealEstimator::Pos),
    (RealEstimator::Pos, RealEstimator::Jcbb),
    (RealEstimator::Pos, RealEstimator::Nn),
];

/// The columns of [`Report::table`], under it (docs/REALDATA.md defines them in full).
pub const LEGEND: &str = "\
prec%: tube precision of the final ML history (right tube / detections matched to any map feature);
/ceil: prec% as a fraction of the ceiling in the given map (below); recall%: right matches / reliable
tube detections whose tube is mapped; cluster%: matched to the right cluster; online%: tube precision
of the ML at each frame; clutter%: robot detections matched to a map feature; success%: end pose
within 0.30 m and 0.15 rad of known's and final cluster precision >= 0.9 over the last 30 s (Wilson
95%); succTube%: the first round's success (tube precision >= 0.9); succGT%: end pose within 0.30 m
of the truth; ATE m: median position RMSE against the truth from 20 s after the start; ATE/kn, p90:
median and 90th percentile of its ratio to known's on the same run.
— : undefined (success% and ATE/kn need `known` flown; a rate of no cases); ∞ : no ATE (a dead
estimator, or no ground truth 20 s after the start: a horizon <= 20 s). docs/REALDATA.md has them all.
";

impl Report {
    /// Summarises `rows` (in run order).
    pub fn new(rows: Vec<RunRow>, o: &RealDataOptions) -> Self {
        let by_run: BTreeMap<(u64, RealEstimator), &RunRow> = rows.iter().map(|r| ((r.run, r.estimator), r)).collect();
        let known_ate = |run: u64| by_run.get(&(run, RealEstimator::Known)).and_then(|r| r.score.ate);
        let mut summaries = Vec::new();
        for &e in &o.estimators {
            let mine: Vec<&RunRow> = rows.iter().filter(|r| r.estimator == e).collect();
            let mut s = Summary {
                estimator: e,
                runs: mine.len() as u64,
                final_: Counts::default(),
                online: Counts::default(),
                success: Proportion::default(),
                success_tube: Proportion::default(),
                success_gt: Proportion::default(),
                extinct: 0,
                ate_median: None,
                ate_ratio_median: None,
                ate_ratio_p90: None,
                unseen_switches: Proportion::default(),
            };
            let (mut ates, mut ratios) = (Vec::new(), Vec::new());
            for r in &mine {
                s.final_.add(&r.score.final_);
                s.online.add(&r.score.online);
                if let Some(ok) = r.score.success {
                    s.success.n += 1;
                    s.success.successes += u64::from(ok);
                }
                if let Some(ok) = r.score.success_tube {
                    s.success_tube.n += 1;
                    s.success_tube.successes += u64::from(ok);
                }
                s.success_gt.n += 1;
                s.success_gt.successes += u64::from(r.score.success_gt);
                s.extinct += u64::from(r.score.extinct);
                s.unseen_switches.n += r.score.unseen_frames;
                s.unseen_switches.successes += r.score.unseen_switches;
                // A dead estimator's ATE is infinite: it counts in the median as the worst.
                let ate = r.score.ate.unwrap_or(f64::INFINITY);
                ates.push(ate);
                if let Some(k) = known_ate(r.run).filter(|k| *k > 0.0) {
                    ratios.push(ate / k);
                }
            }
            s.ate_median = quantile(&mut ates, 0.5);
            s.ate_ratio_median = quantile(&mut ratios, 0.5);
            s.ate_ratio_p90 = quantile(&mut ratios, 0.9);
            summaries.push(s);
        }
        let mut paired = Vec::new();
        for (a, b) in PAIRS {
            if !(o.estimators.contains(&a) && o.estimators.contains(&b)) {
                continue;
            }
            let mut success = PairedComparison::default();
            let mut success_tube = PairedComparison::default();
            let mut per_segment: BTreeMap<(u32, usize), (MeanVar, MeanVar)> = BTreeMap::new();
            let mut divergence = Vec::new();
            for r in rows.iter().filter(|r| r.estimator == a) {
                let Some(rb) = by_run.get(&(r.run, b)) else { continue };
                if let (Some(a), Some(b)) = (r.score.success, rb.score.success) {
                    success.record(a, b);
                }
                if let (Some(a), Some(b)) = (r.score.success_tube, rb.score.success_tube) {
                    success_tube.record(a, b);
                }
                let (fa, fb) = (&r.score.final_, &rb.score.final_);
                if let (Some(pa), Some(pb), Some(ca), Some(cb)) =
                    (fa.precision(), fb.precision(), fa.cluster_precision(), fb.cluster_precision())
                {
                    let e = per_segment.entry((r.robot, r.segment)).or_default();
                    e.0.push(pa - pb);
                    e.1.push(ca - cb);
                }
                let first = r
                    .online
                    .iter()
                    .zip(&rb.online)
                    .position(|(x, y)| x.len() != y.len() || x.iter().zip(y).any(|(a, b)| !a.same_use(b)));
                let end = r.times.last().copied().unwrap_or(0.0);
                divergence.push(first.and_then(|i| r.times.get(i).copied()).unwrap_or(end));
            }
            let (mut over, mut over_c) = (MeanVar::default(), MeanVar::default());
            for (m, c) in per_segment.values() {
                over.push(m.mean());
                over_c.push(c.mean());
            }
            paired.push(Paired {
                a,
                b,
                success,
                success_tube,
                precision_difference: over.mean(),
                precision_se: over.standard_error(),
                cluster_difference: over_c.mean(),
                cluster_se: over_c.standard_error(),
                segments: per_segment.len() as u64,
                divergence_median: quantile(&mut divergence, 0.5),
            });
        }
        let setting = Setting {
            map_sigma: o.map_sigma,
            start_sigma: o.start_sigma,
            detections: o.detections,
            map_change: o.map_change,
            seeds: o.seeds,
            master_seed: o.master_seed,
            match_weight: o.match_weight,
            segment_every: o.segment_every,
            horizon: o.horizon,
            known: o.known,
            kidnap: o.kidnap,
        };
        let (mut ceiling, mut ceiling_known, mut ceiling_given) =
            (Counts::default(), Counts::default(), Counts::default());
        for r in rows.iter().filter(|r| Some(r.estimator) == o.estimators.first().copied()) {
            ceiling.add(&r.ceiling);
            ceiling_known.add(&r.ceiling_known);
            ceiling_given.add(&r.ceiling_given);
        }
        Report {
            setting,
            summaries,
            paired,
            ceiling,
            ceiling_known,
            ceiling_given,
            rows,
            pictures: Vec::new(),
            associations: Vec::new(),
        }
    }

    /// The summary and the comparisons as a plain-text table.
    pub fn table(&self) -> String {
        let pct = |x: Option<f64>| x.map_or("—".into(), |v| format!("{:.1}", 100.0 * v));
        let num = |x: Option<f64>| x.map_or("—".into(), |v| if v.is_finite() { format!("{v:.2}") } else { "∞".into() });
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:<8} {:>5} {:>7} {:>6} {:>7} {:>8} {:>7} {:>7} {:>16} {:>9} {:>7} {:>7} {:>7} {:>6}",
            "estim.",
            "runs",
            "prec%",
            "/ceil",
            "recall%",
            "cluster%",
            "online%",
            "clutter%",
            "success% [95%]",
            "succTube%",
            "succGT%",
            "ATE m",
            "ATE/kn",
            "p90"
        );
        let given = self.ceiling_given.precision();
        for m in &self.summaries {
            // Success is judged against `known`: without it, no number.
            let success = if m.success.n == 0 {
                format!("{:>5} {:>11}", "—", "")
            } else {
                let (lo, hi) = m.success.wilson(Z95);
                format!("{:>5.1} [{:>4.1},{:>4.1}]", 100.0 * m.success.rate(), 100.0 * lo, 100.0 * hi)
            };
            let of_ceiling = match (m.final_.precision(), given) {
                (Some(p), Some(c)) if c > 0.0 => format!("{:.2}", p / c),
                _ => "—".into(),
            };
            let tube =
                if m.success_tube.n == 0 { "—".into() } else { format!("{:.1}", 100.0 * m.success_tube.rate()) };
            let _ = writeln!(
                s,
                "{:<8} {:>5} {:>7} {:>6} {:>7} {:>8} {:>7} {:>7} {} {:>9} {:>7.1} {:>7} {:>7} {:>6}",
                m.estimator.name(),
                m.runs,
                pct(m.final_.precision()),
                of_ceiling,
                pct(m.final_.recall()),
                pct(m.final_.cluster_precision()),
                pct(m.online.precision()),
                pct(m.final_.clutter_rate()),
                success,
                tube,
                100.0 * m.success_gt.rate(),
                num(m.ate_median),
                num(m.ate_ratio_median),
                num(m.ate_ratio_p90),
            );
        }
        s.push_str(LEGEND);
        let _ = writeln!(
            s,
            "sensor ceiling (nearest tube from the true pose): tube {}%, cluster {}% of {} reliable detections",
            pct(self.ceiling.precision()),
            pct(self.ceiling.cluster_precision()),
            self.ceiling.reliable
        );
        let _ = writeln!(
            s,
            "ceiling in the given map (nearest feature of the perturbed map from the true pose; /ceil above): tube {}%, cluster {}%",
            pct(self.ceiling_given.precision()),
            pct(self.ceiling_given.cluster_precision()),
        );
        if self.ceiling_known.reliable > 0 {
            let _ = writeln!(
                s,
                "nearest tube from the known-association EKF's pose: tube {}%, cluster {}%",
                pct(self.ceiling_known.precision()),
                pct(self.ceiling_known.cluster_precision())
            );
        }
        let switching: Vec<String> = self
            .summaries
            .iter()
            .filter(|m| m.unseen_switches.n > 0 && m.runs > 0 && m.final_.matched > 0)
            .map(|m| format!("{} {:.1}%", m.estimator.name(), 100.0 * m.unseen_switches.rate()))
            .collect();
        if let Some(n) = self.summaries.iter().map(|m| m.unseen_switches.n).find(|n| *n > 0) {
            let _ = writeln!(
                s,
                "ML switches lineage in frames with no tube in view (from the truth; {} frames per estimator): {}",
                n,
                switching.join(", ")
            );
        }
        for p in &self.paired {
            let success = if p.success.n() == 0 {
                "success — (needs known)".to_string()
            } else {
                let (lo, hi) = p.success.interval(Z95);
                let (tlo, thi) = p.success_tube.interval(Z95);
                format!(
                    "success {:+.1} points [{:+.1}, {:+.1}], McNemar p = {:.3} (n {}), tube-level {:+.1} [{:+.1}, {:+.1}]",
                    100.0 * p.success.difference(),
                    100.0 * lo,
                    100.0 * hi,
                    p.success.mcnemar_p_value(),
                    p.success.n(),
                    100.0 * p.success_tube.difference(),
                    100.0 * tlo,
                    100.0 * thi,
                )
            };
            let _ = writeln!(
                s,
                "{} − {}: {success}; final tube precision {:+.1} ± {:.1}, cluster {:+.1} ± {:.1} points (1.96 SE over {} segments); ML associations first differ after {} s (median)",
                p.a.name(),
                p.b.name(),
                100.0 * p.precision_difference,
                100.0 * Z95 * p.precision_se,
                100.0 * p.cluster_difference,
                100.0 * Z95 * p.cluster_se,
                p.segments,
                num(p.divergence_median)
            );
        }
        s
    }

    /// Mean wall time per run of each estimator, and the longest, seconds.
    pub fn timing(&self) -> Vec<(RealEstimator, f64, f64, f64)> {
        self.summaries
            .iter()
            .map(|m| {
                let t: Vec<&RunRow> = self.rows.iter().filter(|r| r.estimator == m.estimator).collect();
                let total: f64 = t.iter().map(|r| r.seconds).sum();
                let frames: usize = t.iter().map(|r| r.frames).sum();
                let max = t.iter().map(|r| r.seconds).fold(0.0, f64::max);
                (m.estimator, total / t.len().max(1) as f64, max, 1e3 * total / frames.max(1) as f64)
            })
            .collect()
    }
}
