//! Why a hypothesis lost score to negative information at the latest step:
//! the per-feature terms of its `C_neg,t`, recomputed on demand.
//!
//! The tree sums `C_neg,t = Σ_{f unmatched} ln(1 − v̂_f·P_f)` inside its step
//! and keeps only the sum (`Hypothesis::last().negative`): keeping every term
//! would cost the hot path an allocation per child. A replay that wants to
//! *show* the evidence — which feature the hypothesis expected in the
//! footprint and did not see, how surely — asks
//! [`HypothesisTree::explain_negative`] afterwards, once per live hypothesis.
//!
//! ## What is recomputed, and how it matches the tree
//!
//! | the tree, at the step (`ni.rs`) | the explanation, after it |
//! |---|---|
//! | features of the parent, those the child matched skipped | features of the hypothesis except the ones it created this step and the ones it matched this step (`associations_at`) |
//! | marginal of robot and feature from the child's posterior view of the joint innovation | the same marginal read from the updated state (`robot_feature_marginal`; equal to ~10⁻¹⁵ relative, exactly for a child without matches) |
//! | `P_f` by the method's `swept_probability` over the scan's footprint | the same call |
//! | `v̂_f` of the parent, *before* this step's visibility update | the hypothesis' `v̂_f` with that update undone by the visibility model's own `before_update`: the tree updates `v̂` (IIR: `v̂ ← (1 − a)·v̂`) for every unmatched feature whose relative mean is in the footprint, *after* it summed the term (`materialise`); the IIR filter is undone by dividing by `1 − a`, the two-state model cannot be undone ([`ExplainError::TwoStateForgets`]) |
//! | per sweep (`factors = "per_sweep"`): `Σ_i ln(1 − v̂·P_f(sweep i))` | the same sum (`ni::miss_terms`); `p_f` is still the union's mass |
//! | features left out of `C_neg` (`NiFeatures::APriori`) | left out |
//! | `ln_miss(v̂, P_f, floor)` when `P_f > 0` | the same call; features with `P_f = 0` are left out |
//!
//! The prefilter that lets the tree skip far features is not needed: a
//! method's `negligible_beyond` promise is that such a feature's `P_f` is 0.
//!
//! ## What it does not explain (a typed [`ExplainError`])
//!
//! * the **grid** method: its `C_neg,t` is the change of `Σ_f ln P(f not
//!   confirmed)` over the whole scan history, not a per-scan `P_f`; the
//!   per-feature grid terms before the step are overwritten by the step;
//! * `evaluate_on = "prior"`: the terms were evaluated on the parent's
//!   prediction, which the tree no longer holds;
//! * a scorer without negative information (POS): its `C_neg` is 0 and no
//!   visibility is tracked;
//! * `iir_gain = 1`: the filter then keeps nothing of the visibility the term
//!   used;
//! * the two-state visibility model with a feature in view: its `v̂` is the
//!   last frame's state, so the one the term used is gone;
//! * a tree that has not stepped yet (there is no latest step).

use super::HypothesisTree;
use super::ni::{counts_in_ni, miss_terms};
use crate::TreeError;
use crate::config::{NiMethod, NiState, Scorer};
use crate::hypothesis::{Association, FeatureOrigin};
use crate::tree::Scan;
use naps_geometry::Footprint;
use naps_geometry::sensor::relative_gaussian;
use naps_negative_info::ln_miss;
use serde::Serialize;

/// One feature's share of a hypothesis' `C_neg,t`: the hypothesis placed it
/// in the footprint with probability `p_f`, and it was not matched.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeatureEvidence {
    /// The feature's index in the hypothesis' map.
    pub feature: usize,
    /// Where the feature came from.
    pub origin: FeatureOrigin,
    /// `P_f`, the mass of its relative Gaussian in the swept footprint (> 0).
    pub p_f: f64,
    /// `v̂_f` the term used: the estimate before this step's visibility update.
    pub visibility: f64,
    /// `ln(1 − v̂_f·P_f)`, floored at `ln(min_miss_probability)` (≤ 0).
    pub term: f64,
    /// Whether its relative mean lies in the footprint (the step then
    /// lowered its visibility estimate).
    pub in_view: bool,
}

/// Why a hypothesis' negative information cannot be explained term by term.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExplainError {
    /// The index names no live hypothesis.
    #[error("hypothesis {index} does not exist: {live} are alive")]
    NoSuchHypothesis {
        /// The index asked for.
        index: usize,
        /// Hypotheses alive.
        live: usize,
    },
    /// The tree has not taken a step.
    #[error("the tree has not stepped yet: there is no latest C_neg to explain")]
    NoStep,
    /// The scorer scores no negative information.
    #[error("scorer = {scorer}: it scores no negative information (C_neg = 0)")]
    NoNegativeInformation {
        /// The scorer.
        scorer: Scorer,
    },
    /// The grid method has no per-scan `P_f`.
    #[error(
        "negative_info.method = grid: its C_neg is the change of Σ_f ln P(f not confirmed) over the whole scan history, not a per-scan P_f"
    )]
    GridMethod,
    /// The terms were evaluated on the prediction, which is gone.
    #[error(
        "negative_info.evaluate_on = prior: the terms were evaluated on the parent's prediction, which the tree no longer holds"
    )]
    PriorState,
    /// A visibility gain of 1 leaves nothing of the visibility the term used.
    #[error("negative_info.iir_gain = {gain}: the visibility filter keeps nothing of the estimate the term used")]
    VisibilityForgotten {
        /// The gain.
        gain: f64,
    },
    /// The two-state visibility model sets `v̂` from the last frame alone: the
    /// `v̂` the term used, before this step's update, is not recoverable for a
    /// feature in view.
    #[error(
        "the two-state visibility model keeps nothing of the visibility the term used for a feature in view (v̂ is the last frame's state)"
    )]
    TwoStateForgets,
    /// The scan does not fit (its sweep indices), or a marginal failed.
    #[error(transparent)]
    Tree(#[from] TreeError),
}

impl HypothesisTree {
    /// The per-feature terms of `C_neg,t` of live hypothesis `index` at the
    /// latest step, `scan` that step's scan (see the module table for how
    /// each piece matches the tree's own computation). For the per-scan
    /// methods (exact, Monte Carlo, your own) with `evaluate_on =
    /// "posterior"`, the terms' sum equals `hypotheses()[index].last().negative`
    /// up to rounding (`naps-experiment/tests/explain_negative.rs`: 10⁻¹² over
    /// whole missions). Features with `P_f = 0` are left out; the order is
    /// the map's.
    ///
    /// Not on the hot path: a replay calls it after [`HypothesisTree::step`],
    /// at the cost of one `P_f` per unmatched feature.
    ///
    /// # Errors
    /// [`ExplainError`]: no such hypothesis, no step yet, POS, the grid
    /// method, `evaluate_on = "prior"`, `iir_gain = 1`; a scan whose sweep
    /// indices do not fit its footprint, or a marginal that fails, as
    /// [`ExplainError::Tree`].
    pub fn explain_negative(&self, index: usize, scan: &Scan) -> Result<Vec<FeatureEvidence>, ExplainError> {
        let live = self.hypotheses.len();
        let h = self.hypotheses.get(index).ok_or(ExplainError::NoSuchHypothesis { index, live })?;
        let cfg = &self.config;
        let ni = &cfg.negative_info;
        if !cfg.scorer.uses_negative_information() {
            return Err(ExplainError::NoNegativeInformation { scorer: cfg.scorer });
        }
        let NiMethod::PerScan(method) = &ni.method else { return Err(ExplainError::GridMethod) };
        if ni.evaluate_on == NiState::Prior {
            return Err(ExplainError::PriorState);
        }
        if self.step == 0 {
            return Err(ExplainError::NoStep);
        }
        // The IIR filter at gain 1 keeps nothing of v̂ for an unmatched feature in view.
        if ni.two_state.is_none() && self.filter.before_update(0.0, false).is_none() {
            return Err(ExplainError::VisibilityForgotten { gain: ni.iir_gain });
        }
        scan.check()?;
        let footprint = scan.footprint.unwrap_or_else(|| Footprint::single(cfg.sector));
        let step = self.step;
        let associations = h.associations_at(step).unwrap_or(&[]);
        let matched = |f: usize| associations.contains(&Association::Matched(f));
        let mut out = Vec::new();
        for (f, info) in h.features.iter().enumerate() {
            // A feature born this step was not in the parent's map.
            let born_now = matches!(info.origin, FeatureOrigin::Created { step: s, .. } if s == step);
            if born_now || matched(f) || !counts_in_ni(ni.features, info) {
                continue;
            }
            let (mean, cov) = h.state.robot_feature_marginal(f).map_err(TreeError::from)?;
            let rel = relative_gaussian(&mean, &cov);
            let p_f = method.swept_probability(&rel, &footprint);
            if p_f <= 0.0 {
                continue;
            }
            let in_view = footprint.contains_local(&rel.mean);
            let visibility = match in_view {
                true => self.filter.before_update(info.visibility, false).ok_or(ExplainError::TwoStateForgets)?,
                false => info.visibility,
            };
            let mut term = 0.0;
            let floor = ni.min_miss_probability;
            miss_terms(method.as_ref(), ni.factors, &rel, &footprint, |p| ln_miss(visibility, p, floor), &mut term);
            out.push(FeatureEvidence { feature: f, origin: info.origin, p_f, visibility, term, in_view });
        }
        Ok(out)
    }
}
