//! The pruning of a step's children: the minimum score, the rank, the
//! Bhattacharyya test against higher-ranked survivors, the cap `H` — with
//! a pending child's NI term computed only when the pruning reaches it
//! (`tree/lazy.rs`).

use super::bounds::{ParentBounds, bhattacharyya_surely_below};
use super::{ChildPlan, HypothesisTree};
use crate::diagnostics::Diagnostics;
use crate::hypothesis::Hypothesis;
use naps_geometry::gaussian::{bhattacharyya_with_log_dets, log_det_spd};
use naps_geometry::{Footprint, GeometryError, pose_difference};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

const BC_COVARIANCE: &str = "robot covariance (Bhattacharyya test)";

/// A child in the pruning's queue by its rank (a pending child's: the upper
/// bound), best first; equal ranks in generation order (parent rank, then
/// assignment order), as a stable sort of the ranks would have them.
#[derive(Debug, Clone, Copy)]
struct Queued {
    rank: f64,
    index: usize,
}

impl Ord for Queued {
    fn cmp(&self, other: &Self) -> Ordering {
        self.rank.total_cmp(&other.rank).then_with(|| other.index.cmp(&self.index))
    }
}

impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Queued {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Queued {}

/// What a pending child's NI term needs: the parents, their prefilter data, the footprint.
pub(super) struct Deferred<'a> {
    pub(super) parents: &'a [Hypothesis],
    pub(super) bounds: &'a [Option<ParentBounds>],
    pub(super) footprint: &'a Footprint,
}

impl HypothesisTree {
    /// Minimum score, rank, Bhattacharyya against higher-ranked survivors,
    /// cap; the survivors in rank order. Counts the children (less any whose
    /// late NI term failed, as if `plan_child` had rejected it) and the prunes.
    ///
    /// The children are taken best first (ranks sorted, equal ones in
    /// generation order); a pending child comes at its upper bound and is
    /// scored and queued again at its rank, so a scored child is taken only
    /// when no other can outrank it: the order of a stable sort of every
    /// child's rank, and the pruning of that order. A pending child the
    /// pruning does not reach is never scored: it is a minimum-score prune
    /// when its upper bound is below the minimum (and the best child is
    /// known), a cap prune when its lower bound is not; only one whose bounds
    /// straddle the minimum is scored to tell.
    pub(super) fn prune(
        &self,
        mut plans: Vec<ChildPlan>,
        late: &Deferred<'_>,
        diag: &mut Diagnostics,
    ) -> Vec<ChildPlan> {
        let cap = self.config.max_hypotheses;
        let min_score = self.config.min_score;
        let threshold = self.config.bhattacharyya_threshold;
        // BC ≤ exp(−⅛·ΔᵀΣ̄⁻¹Δ) (the determinant term of D_B is ≥ 0), so a
        // pair whose Mahalanobis term exceeds 8·ln(1/χ_B) cannot be similar.
        let far = 8.0 * (1.0 / threshold).ln() * (1.0 + 1e-9);
        // Sorted best first; a pending child scored on the way is queued again.
        let mut order: Vec<Queued> =
            plans.iter().enumerate().map(|(index, p)| Queued { rank: p.rank, index }).collect();
        order.sort_unstable_by(|a, b| b.cmp(a));
        let mut requeued: BinaryHeap<Queued> = BinaryHeap::new();
        let mut next = 0usize;
        let mut kept: Vec<(usize, Result<f64, GeometryError>)> = Vec::with_capacity(cap.min(plans.len()));
        let mut failed = 0u64;
        let score = |plan: &mut ChildPlan, failed: &mut u64| {
            let parent = &late.parents[plan.parent];
            let ok = self.score_deferred(plan, parent, late.bounds[plan.parent].as_ref(), late.footprint);
            *failed += u64::from(!ok);
            ok
        };
        loop {
            let i = match (order.get(next), requeued.peek()) {
                (Some(a), Some(b)) if b > a => requeued.pop().map(|q| q.index),
                (Some(a), _) => {
                    next += 1;
                    Some(a.index)
                }
                (None, _) => requeued.pop().map(|q| q.index),
            };
            let Some(i) = i else { break };
            // The best child (the first out) is never pruned by the minimum score.
            let below = !kept.is_empty() && plans[i].rank < min_score;
            if plans[i].pending && !below {
                if score(&mut plans[i], &mut failed) {
                    requeued.push(Queued { rank: plans[i].rank, index: i });
                }
                continue;
            }
            if below {
                diag.min_score_prunes += 1;
                continue;
            }
            let plan = &plans[i];
            let mut similar = false;
            let mut own_log_det = None;
            for (k, k_log_det) in &kept {
                let k = &plans[*k];
                let diff = pose_difference(&plan.robot, &k.robot);
                if bhattacharyya_surely_below(&diff, &plan.robot_cov, &k.robot_cov, far) {
                    continue;
                }
                let ld = own_log_det.get_or_insert_with(|| log_det_spd(&plan.robot_cov, BC_COVARIANCE));
                let bc = match (&*ld, k_log_det) {
                    (Ok(a), Ok(b)) => bhattacharyya_with_log_dets(&diff, &plan.robot_cov, *a, &k.robot_cov, *b),
                    (Err(e), _) | (_, Err(e)) => Err(e.clone()),
                };
                match bc {
                    Ok(bc) if bc > threshold => {
                        similar = true;
                        break;
                    }
                    Ok(_) => {}
                    Err(_) => diag.bhattacharyya_failures += 1,
                }
            }
            if similar {
                diag.bhattacharyya_prunes += 1;
                continue;
            }
            let ld = own_log_det.unwrap_or_else(|| log_det_spd(&plan.robot_cov, BC_COVARIANCE));
            kept.push((i, ld));
            if kept.len() == cap {
                break;
            }
        }
        // The rest ranks below the last survivor: each is pruned by the cap
        // or, below it, by the minimum score.
        for &Queued { index: i, .. } in order[next..].iter().chain(requeued.iter()) {
            let p = &mut plans[i];
            if p.pending && p.lower < min_score && p.rank >= min_score && !score(p, &mut failed) {
                continue;
            }
            if p.rank < min_score {
                diag.min_score_prunes += 1;
            } else {
                diag.cap_prunes += 1;
            }
        }
        diag.children = plans.len() as u64 - failed;
        diag.non_finite_scores += failed;
        let mut slots: Vec<Option<ChildPlan>> = plans.into_iter().map(Some).collect();
        kept.into_iter().filter_map(|(i, _)| slots[i].take()).collect()
    }
}
