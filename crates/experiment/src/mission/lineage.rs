//! Where a lineage dies, and which rule of the tree killed it.
//!
//! A mission's record says *whether* a consistent hypothesis (one that never matched a
//! detection to a feature it did not come from) was alive at the end; the failure taxonomy
//! (`naps_sweep::regime::taxonomy`) counts the missions where none was, class (i). This module
//! says *why*, mission by mission ([`fly_lineage`]): the step at which the last consistent
//! hypothesis died, and the rule that removed it.
//!
//! ## How the rule is found
//!
//! Once no live hypothesis is consistent, none of their descendants can be (a history that
//! matched a wrong feature keeps that match), so a lineage dies once, at one step `L`. The
//! diagnosis steps copies of the tree as it was before `L` with the same control, odometry and
//! scan ([`naps_hypotheses::Pruning`]), switching the tree's pruning rules on one after another
//! in the order the tree applies them:
//!
//! | the copy's step | finds a consistent child? | the verdict |
//! |---|---|---|
//! | nothing pruned | no, not even with 64× the assignment cap | [`LostBy::Gated`]: never made |
//! | nothing pruned | no, yes with 64× the cap | [`LostBy::AssignmentCap`] |
//! | + the minimum score | no | [`LostBy::MinScore`] |
//! | + the Bhattacharyya test | no | [`LostBy::Bhattacharyya`] |
//! | + the cap `H` (= the tree's own step) | no | [`LostBy::HypothesisCap`] |
//! | the real step failed (extinct tree) | — | [`LostBy::Extinct`] |
//!
//! Each verdict names the first rule, in the tree's order, whose addition loses the lineage:
//! with the rules before it the lineage lives. The same procedure, judged by the exact history,
//! is the replay's "why the true history was lost" ([`super::fly_live`]).
//!
//! ## What it costs
//!
//! [`fly_lineage`] flies the mission once as [`super::fly`] does, judging the live hypotheses
//! at every step (the record is the same value); a mission whose consistent lineage died is
//! flown a second time up to the step before `L`, the tree copied there and stepped up to four
//! more times. No tree is copied on the way.

use super::judge::{Judgement, Truth, judge_hypothesis};
use super::{Ending, Flight, FlightStep, MissionRecord};
use crate::estimator::Estimator;
use crate::tree_config::Prepared;
use naps_hypotheses::{HypothesisTree, Pruning};
use naps_scenario::World;
use naps_scenario::rng::MissionSeed;

/// Which rule of the tree's step removed a lineage (the true association history, or the last
/// consistent one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LostBy {
    /// Its child was never made: a gate (individual or joint χ²) rejected a true pairing (for
    /// the consistent lineage: no child of a consistent parent was consistent, with every
    /// assignment enumerated).
    Gated,
    /// Its child was never made: the enumeration stopped at `estimator.max_assignments`.
    AssignmentCap,
    /// Its child scored below `estimator.min_score`.
    MinScore,
    /// Its child's pose was too like a higher-ranked survivor's (BC > χ_B).
    Bhattacharyya,
    /// Its child ranked beyond the cap `H` on live hypotheses.
    HypothesisCap,
    /// The step's pruning as a whole (no one rule alone).
    Pruning,
    /// The tree died at the step: every surviving child failed numerically.
    Extinct,
}

impl LostBy {
    /// Every rule, in the order a diagnosis tries them (the tree's own order).
    pub const ALL: [LostBy; 7] = [
        LostBy::Gated,
        LostBy::AssignmentCap,
        LostBy::MinScore,
        LostBy::Bhattacharyya,
        LostBy::HypothesisCap,
        LostBy::Pruning,
        LostBy::Extinct,
    ];

    /// The name a CSV column or JSON value uses.
    pub fn as_str(&self) -> &'static str {
        match self {
            LostBy::Gated => "gated",
            LostBy::AssignmentCap => "assignment_cap",
            LostBy::MinScore => "min_score",
            LostBy::Bhattacharyya => "bhattacharyya",
            LostBy::HypothesisCap => "hypothesis_cap",
            LostBy::Pruning => "pruning",
            LostBy::Extinct => "extinct",
        }
    }
}

/// The step at which a lineage was lost, and why (found by stepping
/// copies of the tree before that step with the pruning rules switched on
/// one after another, in the order the tree applies them).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrueLost {
    /// The step (1-based).
    pub step: u32,
    /// The rule.
    pub by: LostBy,
    /// The numbers behind it, in words (rank, score, coefficient …).
    pub detail: String,
}

/// Why `before`'s step `s` lost the last hypothesis judged `how` against `truth` (which
/// includes the step).
pub(super) fn why_lost(before: &HypothesisTree, s: &FlightStep, truth: &Truth, how: Judgement) -> TrueLost {
    let p = before.pruning();
    let run = |pruning: Pruning| {
        let mut t = before.with_pruning(pruning);
        t.step(&s.control, &s.odometry_cov, &s.scan).ok().map(|_| t)
    };
    let find = |t: &HypothesisTree| t.hypotheses().iter().position(|h| judge_hypothesis(h, truth, how));
    let lost = |by, detail: String| TrueLost { step: s.step, by, detail };
    let none = Pruning::none(p.max_assignments);
    let Some(all) = run(none) else { return lost(LostBy::Pruning, "the unpruned step failed".into()) };
    let Some(r) = find(&all) else {
        let wider = run(Pruning::none(p.max_assignments.saturating_mul(64)));
        if wider.as_ref().and_then(&find).is_some() {
            return lost(
                LostBy::AssignmentCap,
                format!("its child was never made: the enumeration stopped at {} joint assignments", p.max_assignments),
            );
        }
        let detail = match how {
            Judgement::Exact => "its child was never made: a gate rejected one of the true pairings",
            Judgement::Consistent => "no consistent parent had a consistent child, every assignment enumerated",
        };
        return lost(LostBy::Gated, detail.into());
    };
    let child = &all.hypotheses()[r];
    let with_min = Pruning { min_score: p.min_score, ..none };
    if run(with_min).as_ref().and_then(&find).is_none() {
        return lost(
            LostBy::MinScore,
            format!("its child scored {:.3}, below the minimum score {}", child.rank_score(), p.min_score),
        );
    }
    let with_bc = Pruning { bhattacharyya_threshold: p.bhattacharyya_threshold, ..with_min };
    match run(with_bc) {
        Some(t) if find(&t).is_none() => {
            // The survivor it was merged into: the best-ranked one above χ_B.
            let similar = t.hypotheses().iter().enumerate().find_map(|(k, h)| {
                let bc = naps_geometry::bhattacharyya_coefficient_pose(
                    &child.robot(),
                    &child.robot_cov(),
                    &h.robot(),
                    &h.robot_cov(),
                )
                .ok()?;
                (bc > p.bhattacharyya_threshold && h.rank_score() >= child.rank_score()).then_some((k, bc))
            });
            let detail = match similar {
                Some((k, bc)) => format!(
                    "its child (score {:.3}) was pruned by the Bhattacharyya test: its pose was too like that of the \
                     child ranked {k} before the cap (BC = {bc:.3} > χ_B = {})",
                    child.rank_score(),
                    p.bhattacharyya_threshold
                ),
                None => format!("its child was pruned by the Bhattacharyya test (χ_B = {})", p.bhattacharyya_threshold),
            };
            lost(LostBy::Bhattacharyya, detail)
        }
        Some(t) => {
            let rank = find(&t).unwrap_or(0);
            lost(
                LostBy::HypothesisCap,
                format!(
                    "its child ranked {rank} (score {:.3}) after the other rules, beyond the cap of {} hypotheses",
                    child.rank_score(),
                    p.max_hypotheses
                ),
            )
        }
        None => lost(LostBy::Pruning, "the step failed with the Bhattacharyya test alone".into()),
    }
}

/// Flies one mission as [`super::fly`] does (the same record) and, when its last consistent
/// hypothesis died, says at which step and by which rule (module docs). `None`: a consistent
/// hypothesis was alive at the end, or the estimator is not a tree.
///
/// # Errors
/// As [`super::fly`].
pub fn fly_lineage(
    prep: &Prepared,
    world: &World,
    seed: &MissionSeed,
    estimator: impl Into<Estimator>,
) -> Result<(MissionRecord, Option<TrueLost>), crate::ExperimentError> {
    let estimator = estimator.into();
    let mut flight = Flight::new(prep, world, seed, estimator)?;
    let is_tree = flight.tree().is_some();
    // The step after which no consistent hypothesis was alive (0: the tree's root).
    let mut lost_after = None;
    let mut steps = 0;
    while flight.step()?.is_some() {
        steps += 1;
        if lost_after.is_none() && flight.consistent_rank().is_none() {
            lost_after = Some(steps);
        }
    }
    let record = flight.record();
    if !is_tree {
        return Ok((record, None));
    }
    let lost = match lost_after {
        Some(at) => Some(diagnose(prep, world, seed, estimator, at)?),
        // The tree died at a step it could not take: the lineage with it.
        None if record.ending == Ending::Extinct => Some(TrueLost {
            step: steps + 1,
            by: LostBy::Extinct,
            detail: "every surviving child failed numerically".into(),
        }),
        None => None,
    };
    Ok((record, lost))
}

/// Flies the mission again to the step before `at`, then says why step `at` lost the last
/// consistent hypothesis.
fn diagnose(
    prep: &Prepared,
    world: &World,
    seed: &MissionSeed,
    estimator: Estimator,
    at: u32,
) -> Result<TrueLost, crate::ExperimentError> {
    let mut flight = Flight::new(prep, world, seed, estimator)?;
    for _ in 1..at {
        flight.step()?;
    }
    let before = flight.tree().cloned();
    let step = flight.step()?;
    let (Some(before), Some(s)) = (before, step) else {
        // The same flight, so the same steps: unreachable unless flying is not deterministic.
        return Ok(TrueLost { step: at, by: LostBy::Pruning, detail: "the step could not be flown again".into() });
    };
    Ok(why_lost(&before, &s, &flight.truth, Judgement::Consistent))
}
