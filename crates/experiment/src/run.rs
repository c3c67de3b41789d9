//! Paired Monte Carlo runs: N missions per scorer on the same worlds, in
//! parallel, summarised deterministically.
//!
//! Mission `i` of a run with master seed `s` uses `MissionSeed { master: s,
//! mission: i }` and nothing else, so its outcome does not depend on which
//! thread flies it or on how the missions are split; records are collected in
//! mission order and summarised in that order, so the summary's bytes do not
//! either.

use crate::estimator::Estimator;
use crate::mission::{MissionRecord, fly_paired};
use crate::stats::{MeanVar, PairedComparison, Proportion, Z95};
use crate::tree_config::Prepared;
use naps_hypotheses::{Diagnostics, Scorer};
use naps_scenario::rng::MissionSeed;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicU64, Ordering};

/// Which missions to fly.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunPlan {
    /// Master seed.
    pub seed: u64,
    /// Mission indices `first .. first + count`.
    pub first: u64,
    /// Number of missions.
    pub count: u64,
    /// Estimators flown on every mission (paired).
    pub scorers: Vec<Estimator>,
}

/// Flies the missions of `plan` in parallel; `progress` is called with the
/// number of missions finished so far (from any thread). Records come back
/// in mission order, one inner vector per mission in `plan.scorers` order.
///
/// # Errors
/// The first mission error, in mission order.
pub fn fly_missions(
    prep: &Prepared,
    plan: &RunPlan,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<Vec<MissionRecord>>, crate::ExperimentError> {
    let done = AtomicU64::new(0);
    (plan.first..plan.first + plan.count)
        .into_par_iter()
        .map(|i| {
            let r = fly_paired(prep, &MissionSeed { master: plan.seed, mission: i }, &plan.scorers);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            r
        })
        .collect()
}

/// One scorer's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeriesSummary {
    /// The scorer.
    pub scorer: Estimator,
    /// Missions flown.
    pub n: u64,
    /// Missions won.
    pub successes: u64,
    /// Success rate.
    pub rate: f64,
    /// Its standard error.
    pub standard_error: f64,
    /// Wilson 95 % interval, low end.
    pub wilson_low: f64,
    /// Wilson 95 % interval, high end.
    pub wilson_high: f64,
    /// Mean final distance to the target, metres.
    pub mean_final_distance: f64,
    /// Fraction of missions where the true hypothesis survived to the end.
    pub true_survival_rate: f64,
    /// Fraction of missions where the true hypothesis was the final ML.
    pub true_ml_rate: f64,
    /// Fraction of missions where a consistent hypothesis (no wrong match) survived.
    pub consistent_survival_rate: f64,
    /// Fraction of missions where the final ML was consistent.
    pub consistent_ml_rate: f64,
    /// Mean steps per mission.
    pub mean_steps: f64,
    /// Mean of the per-mission maximum number of hypotheses.
    pub mean_max_hypotheses: f64,
    /// Survey steps with at least one detection, over all survey steps: a
    /// blind survey shows here.
    pub survey_seeing_rate: f64,
    /// Mean detections per mission while surveying.
    pub mean_survey_detections: f64,
    /// Mean detections per mission while seeking.
    pub mean_seek_detections: f64,
    /// The tree's counters, summed over the missions.
    pub diagnostics: Diagnostics,
}

/// A paired comparison of a series against the reference series.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairedSummary {
    /// The series.
    pub scorer: Estimator,
    /// The reference.
    pub reference: Estimator,
    /// The 2×2 table.
    pub table: PairedComparison,
    /// `rate(scorer) − rate(reference)`.
    pub difference: f64,
    /// Its standard error.
    pub standard_error: f64,
    /// 95 % interval, low end.
    pub interval_low: f64,
    /// 95 % interval, high end.
    pub interval_high: f64,
    /// McNemar's exact two-sided p-value.
    pub mcnemar_p: f64,
}

/// The summary of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Master seed.
    pub seed: u64,
    /// First mission index.
    pub first_mission: u64,
    /// Missions per scorer.
    pub missions: u64,
    /// Fingerprint of the configuration.
    pub config_fingerprint: String,
    /// NI method.
    pub ni_method: String,
    /// Per scorer.
    pub series: Vec<SeriesSummary>,
    /// Every non-reference series against the reference (POS when flown).
    pub paired: Vec<PairedSummary>,
}

/// Summarises one scorer's records.
pub fn summarize_series(scorer: Estimator, records: &[&MissionRecord]) -> SeriesSummary {
    let mut p = Proportion::default();
    let mut dist = MeanVar::default();
    let mut steps = MeanVar::default();
    let mut max_h = MeanVar::default();
    let mut survived = 0u64;
    let mut true_ml = 0u64;
    let mut consistent = 0u64;
    let mut consistent_ml = 0u64;
    let (mut survey_steps, mut seeing) = (0u64, 0u64);
    let (mut survey_det, mut seek_det) = (MeanVar::default(), MeanVar::default());
    let mut diagnostics = Diagnostics::default();
    for r in records {
        p.n += 1;
        p.successes += u64::from(r.success);
        dist.push(r.final_distance);
        steps.push(f64::from(r.steps));
        max_h.push(r.max_hypotheses as f64);
        survived += u64::from(r.true_hypothesis_survived);
        true_ml += u64::from(r.true_hypothesis_rank == Some(0));
        consistent += u64::from(r.consistent_hypothesis_rank.is_some());
        consistent_ml += u64::from(r.consistent_hypothesis_rank == Some(0));
        survey_steps += u64::from(r.survey_steps);
        seeing += u64::from(r.survey_steps_seeing);
        survey_det.push(f64::from(r.survey_detections));
        seek_det.push(f64::from(r.seek_detections));
        diagnostics.accumulate(&r.diagnostics);
    }
    let (wl, wh) = p.wilson(Z95);
    let frac = |k: u64| if p.n == 0 { 0.0 } else { k as f64 / p.n as f64 };
    SeriesSummary {
        scorer,
        n: p.n,
        successes: p.successes,
        rate: p.rate(),
        standard_error: p.standard_error(),
        wilson_low: wl,
        wilson_high: wh,
        mean_final_distance: dist.mean(),
        true_survival_rate: frac(survived),
        true_ml_rate: frac(true_ml),
        consistent_survival_rate: frac(consistent),
        consistent_ml_rate: frac(consistent_ml),
        mean_steps: steps.mean(),
        mean_max_hypotheses: max_h.mean(),
        survey_seeing_rate: if survey_steps == 0 { 0.0 } else { seeing as f64 / survey_steps as f64 },
        mean_survey_detections: survey_det.mean(),
        mean_seek_detections: seek_det.mean(),
        diagnostics,
    }
}

/// The paired comparison of series `a` against `reference` (parallel slices of the same missions).
pub fn compare(scorer: Estimator, a: &[&MissionRecord], reference: Estimator, b: &[&MissionRecord]) -> PairedSummary {
    let mut table = PairedComparison::default();
    for (x, y) in a.iter().zip(b) {
        table.record(x.success, y.success);
    }
    let (lo, hi) = table.interval(Z95);
    PairedSummary {
        scorer,
        reference,
        table,
        difference: table.difference(),
        standard_error: table.standard_error(),
        interval_low: lo,
        interval_high: hi,
        mcnemar_p: table.mcnemar_p_value(),
    }
}

/// Summarises the records of [`fly_missions`].
pub fn summarize(prep: &Prepared, plan: &RunPlan, records: &[Vec<MissionRecord>]) -> RunSummary {
    let column = |s: usize| records.iter().map(|m| &m[s]).collect::<Vec<_>>();
    let series: Vec<SeriesSummary> =
        plan.scorers.iter().enumerate().map(|(s, &scorer)| summarize_series(scorer, &column(s))).collect();
    // Every estimator against POS; the baselines also against NAPS.
    let mut paired = Vec::new();
    for (reference, against) in [(Estimator::Pos, false), (Estimator::Naps, true)] {
        let Some(r) = plan.scorers.iter().position(|&s| s == reference) else { continue };
        for (s, &scorer) in plan.scorers.iter().enumerate() {
            if s != r && (!against || scorer.scorer().is_none()) {
                paired.push(compare(scorer, &column(s), reference, &column(r)));
            }
        }
    }
    RunSummary {
        seed: plan.seed,
        first_mission: plan.first,
        missions: plan.count,
        config_fingerprint: prep.config.fingerprint(),
        ni_method: prep.tree_config(Scorer::Naps).negative_info.method.name().to_string(),
        series,
        paired,
    }
}
