//! `C_neg,t` of one child (docs/MODEL.md, "negative information"):
//!
//! | method | term | here |
//! |---|---|---|
//! | per scan (exact, Monte Carlo, your own) | `Σ_{f unmatched} ln(1 − v̂_f·P_f)`, `P_f` the mass of f's relative Gaussian in the swept footprint | [`HypothesisTree::negative_information`] → `naps_negative_info::FootprintProbability::swept_probability` |
//! | grid | change of `Σ_f ln P(f not confirmed)` after recording this measurement's footprint | [`grid_term`] |
//!
//! The per-scan loop skips a feature only when the parent's bounds prove
//! that its `k`-ellipse misses the footprint, `k` the method's own
//! [`naps_negative_info::FootprintProbability::negligible_beyond`] (so the answer is the one the
//! method would give: `tests/shortcut.rs`).

use super::HypothesisTree;
use super::bounds::{ChildFrame, ParentBounds};
use crate::config::{NiFactors, NiFeatures, NiMethod, NiState};
use crate::hypothesis::{FeatureInfo, FeatureOrigin, Hypothesis};
use naps_ekf::PosteriorView;
use naps_geometry::sensor::relative_gaussian;
use naps_geometry::{Footprint, Gaussian2, Mat2, Pose2, Vec2};
use naps_negative_info::grid::{ScanGrid, grid_feature_term, grid_visibility};
use naps_negative_info::{FootprintProbability, ln_miss};

/// What the NI term of one child needs.
pub(super) struct NiChild<'a, 'v> {
    pub(super) parent: &'a Hypothesis,
    pub(super) view: Option<&'v mut PosteriorView<'a>>,
    pub(super) assignment: &'a [Option<usize>],
    pub(super) robot: &'a Pose2,
    /// The robot the NI term is evaluated for (posterior or prior).
    pub(super) frame: ChildFrame,
    /// The area sensed during this measurement (robot frame).
    pub(super) footprint: &'a Footprint,
}

/// Adds to `acc` the miss terms of one unmatched feature, `rel` its Gaussian in the
/// robot's end-of-step frame, `term(P)` the term of a mass `P` (`P = 0`
/// contributes nothing):
///
/// * [`NiFactors::PerMeasurement`]: `term(P_f)`, `P_f` the mass of the union
///   of the sweeps' sectors (`swept_probability`);
/// * [`NiFactors::PerSweep`]: `Σ_i term(P_f(sweep i))`, `P_f(sweep i)` the
///   mass of sweep `i`'s sector, i.e. the method's `probability` of the
///   Gaussian seen from that sweep's apex (the sweeps share the robot's
///   heading). With one sweep this is the same call as per measurement.
///
/// The prefilter stays exact: a `k`-ellipse that misses the union misses
/// every sweep's sector, so each sweep's mass is 0 by the method's
/// `negligible_beyond` promise.
pub(crate) fn miss_terms<P: FootprintProbability + ?Sized>(
    method: &P,
    factors: NiFactors,
    rel: &Gaussian2,
    footprint: &Footprint,
    term: impl Fn(f64) -> f64,
    acc: &mut f64,
) {
    let mut at = |p: f64| {
        if p > 0.0 {
            *acc += term(p);
        }
    };
    match (factors, footprint.apexes()) {
        (NiFactors::PerSweep, apexes) if apexes.len() > 1 => {
            for a in apexes {
                at(method.probability(&Gaussian2::new_unchecked(rel.mean - a, rel.cov), footprint.sector()));
            }
        }
        _ => at(method.swept_probability(rel, footprint)),
    }
}

/// Whether a feature contributes miss terms under `features`.
#[inline]
pub(crate) fn counts_in_ni(features: NiFeatures, info: &FeatureInfo) -> bool {
    features == NiFeatures::All || matches!(info.origin, FeatureOrigin::Prior(_))
}

/// The grid method's NI term of one feature: `ln P(not confirmed)` after
/// `ŝ_f` weighted scans with `detections` detections (3.16–3.18).
pub(crate) fn grid_term(tree: &HypothesisTree, s_hat: f64, detections: u32) -> f64 {
    let ni = &tree.config.negative_info;
    let NiMethod::Grid(g) = &ni.method else { return 0.0 };
    let v = grid_visibility(detections, s_hat, ni.prior_visibility, g.prior_scans);
    grid_feature_term(s_hat, detections, v, g.confirm_detections, ni.min_miss_probability)
}

/// A feature's current grid term, for a feature created this step.
pub(crate) fn grid_term_of(tree: &HypothesisTree, grid: &ScanGrid, feature: &Gaussian2, info: &FeatureInfo) -> f64 {
    grid_term(tree, grid.weighted_scan_count(feature, tree.ni_gate), info.detections)
}

impl HypothesisTree {
    /// The marginal of robot and feature `f` under the child (posterior) or the parent (prior).
    fn marginal(
        &self,
        ctx: &mut NiChild<'_, '_>,
        f: usize,
    ) -> Option<(nalgebra::SVector<f64, 5>, nalgebra::SMatrix<f64, 5, 5>)> {
        match (self.config.negative_info.evaluate_on, ctx.view.as_deref_mut()) {
            (NiState::Posterior, Some(v)) => v.robot_feature(f).ok(),
            _ => ctx.parent.state.robot_feature_marginal(f).ok(),
        }
    }

    /// `C_neg,t` of a child; fills the features its visibility filter sees
    /// unmatched in view (per-scan methods) or the new grid terms (grid).
    pub(super) fn negative_information(
        &self,
        ctx: &mut NiChild<'_, '_>,
        bounds: Option<&ParentBounds>,
        unseen_in_view: &mut Vec<usize>,
        grid_terms: &mut Vec<f64>,
    ) -> Option<f64> {
        let ni = &self.config.negative_info;
        let footprint = ctx.footprint;
        let parent = ctx.parent;
        let assignment = ctx.assignment;
        let matched = |f: usize| assignment.contains(&Some(f));
        let mut c_neg = 0.0;
        match &ni.method {
            NiMethod::Grid(_) => {
                let grid = parent.grid.as_deref()?;
                let pose = match ni.evaluate_on {
                    NiState::Posterior => *ctx.robot,
                    NiState::Prior => parent.state.robot(),
                };
                for (f, info) in parent.features.iter().enumerate() {
                    let (mean, cov) = self.marginal(ctx, f)?;
                    let feature = Gaussian2::new_unchecked(
                        Vec2::new(mean[3], mean[4]),
                        Mat2::new(cov[(3, 3)], cov[(3, 4)], cov[(4, 3)], cov[(4, 4)]),
                    );
                    let detections = info.detections + u32::from(matched(f));
                    let s_hat = grid.weighted_scan_count_with_swept(&feature, self.ni_gate, &pose, footprint);
                    let term = grid_term(self, s_hat, detections);
                    c_neg += term - info.grid_term;
                    grid_terms.push(term);
                }
            }
            NiMethod::PerScan(method) => {
                for (f, info) in parent.features.iter().enumerate() {
                    if matched(f) || !counts_in_ni(ni.features, info) {
                        continue;
                    }
                    if let Some(b) = bounds {
                        if b.certainly_out_of_view(f, &ctx.frame, footprint) {
                            continue;
                        }
                        // With the exact posterior mean, only the spread is bounded.
                        if let (NiState::Posterior, Some(v)) = (ni.evaluate_on, ctx.view.as_deref_mut()) {
                            let rho = ctx.robot.to_local(&v.feature_mean(f).ok()?);
                            if b.certainly_out_of_view_at(f, &rho, &ctx.frame, footprint) {
                                continue;
                            }
                        }
                    }
                    let (mean, cov) = self.marginal(ctx, f)?;
                    let rel = relative_gaussian(&mean, &cov);
                    if footprint.contains_local(&rel.mean) {
                        unseen_in_view.push(f);
                    }
                    let term = |p| ln_miss(info.visibility, p, ni.min_miss_probability);
                    miss_terms(method.as_ref(), ni.factors, &rel, footprint, term, &mut c_neg);
                }
            }
        }
        Some(c_neg)
    }

    /// The prefilter data of a parent for the per-scan NI methods (`None`
    /// when they are not used, or the method makes no promise).
    pub(super) fn parent_bounds(&self, parent: &Hypothesis) -> Option<ParentBounds> {
        if !self.config.scorer.uses_negative_information() {
            return None;
        }
        match &self.config.negative_info.method {
            NiMethod::PerScan(method) => method.negligible_beyond().map(|k| ParentBounds::new(parent, k)),
            NiMethod::Grid(_) => None,
        }
    }
}
