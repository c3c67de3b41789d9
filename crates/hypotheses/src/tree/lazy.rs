//! Lazy negative information: a child's NI term is computed only if the
//! child can survive the pruning (issue 11).
//!
//! Under NAPS and UMS the rank grows with `C_neg`, and a per-scan method's
//! `C_neg = Σ_f ln(1 − v̂_f·P_f)` has every term in `[ln m, 0]`
//! (`naps_negative_info::ln_miss` clamps `v̂` and `P_f` to `[0, 1]`, NaN to
//! 0, and floors `1 − v̂·P_f` at `m`, the clamped `min_miss_probability`).
//! With `factors = PerSweep` a feature has one such term per sweep of the
//! footprint, `k` in all, so the floor is `k·ln m` per feature; features left
//! out of `C_neg` (`NiFeatures::APriori`) only raise the sum. So a child's
//! rank lies between its rank with `C_neg = 0` (the upper bound) and with
//! every term at the floor (the lower bound).
//! Once the cap's worth of survivors is known, a child whose upper bound is
//! below the last survivor's rank is pruned whatever its NI term: it is a
//! cap prune when its lower bound reaches the minimum score, a minimum-score
//! prune when its upper bound does not — either way without the term.
//!
//! The answer is the eager one, bit for bit (`tests/it/lazy_ni.rs`): a deferred
//! term is computed later by the same code on the same inputs; the term is
//! always finite and never fails (it fails only for a feature the state does
//! not hold, and a parent whose feature list and state disagree is scored
//! eagerly), and a child is deferred only when both bounds of its rank are
//! finite, so no skipped child would have been a non-finite score. The grid
//! method (whose terms may be positive) and POS are always eager.

use super::bounds::ParentBounds;
use super::ni::NiChild;
use super::{ChildPlan, HypothesisTree};
use crate::config::{NiFactors, NiMethod, Scorer};
use crate::hypothesis::Hypothesis;
use naps_geometry::Footprint;

impl HypothesisTree {
    /// A lower bound of `C_neg` for every child of `parent` (every feature's
    /// term at the floor `ln m`, with a margin for the rounding of the
    /// terms and of their sum), or `None` when its NI term is not deferred.
    pub(super) fn ni_floor(&self, parent: &Hypothesis, footprint: &Footprint) -> Option<f64> {
        let cfg = &self.config;
        let per_scan = matches!(cfg.negative_info.method, NiMethod::PerScan(_));
        let grows_with_c_neg = matches!(cfg.scorer, Scorer::Naps | Scorer::Ums);
        if self.eager_ni || !per_scan || !grows_with_c_neg || parent.features.len() != parent.state.n_features() {
            return None;
        }
        // As `ln_miss` clamps it.
        let m = cfg.negative_info.min_miss_probability;
        let m = if m.is_nan() { f64::MIN_POSITIVE } else { m.clamp(f64::MIN_POSITIVE, 1.0) };
        // Per sweep, each feature has one term per sweep.
        let per_feature = match cfg.negative_info.factors {
            NiFactors::PerMeasurement => 1,
            NiFactors::PerSweep => footprint.apexes().len(),
        };
        Some((parent.features.len() * per_feature) as f64 * m.ln() * (1.0 + 1e-6) - 1e-6)
    }

    /// Computes a pending child's NI term and rank, as `plan_child` would
    /// have; `false` when that fails or is not finite (which the bounds rule out).
    pub(super) fn score_deferred(
        &self,
        plan: &mut ChildPlan,
        parent: &Hypothesis,
        bounds: Option<&ParentBounds>,
        footprint: &Footprint,
    ) -> bool {
        let cfg = &self.config;
        let mut view = match &plan.ji {
            Some(j) => match j.posterior_view(&parent.state) {
                Ok(v) => Some(v),
                Err(_) => return false,
            },
            None => None,
        };
        let frame = self.child_frame(parent, plan.ji.as_ref(), &plan.robot, &plan.robot_cov);
        let mut ctx =
            NiChild { parent, view: view.as_mut(), assignment: &plan.assignment, robot: &plan.robot, frame, footprint };
        let negative = self.negative_information(&mut ctx, bounds, &mut plan.unseen_in_view, &mut plan.grid_terms);
        drop(view);
        let Some(negative) = negative else { return false };
        plan.terms.negative = negative;
        plan.rank = cfg.scorer.rank(&parent.total.plus(&plan.terms), &plan.terms, cfg.match_weight);
        plan.lower = plan.rank;
        plan.pending = false;
        plan.rank.is_finite() && negative.is_finite()
    }
}
