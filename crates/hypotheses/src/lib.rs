//! # naps-hypotheses — the tree of data-association hypotheses
//!
//! In a regular, sparse field a detection could come from any of several
//! features, and the robot's start is uncertain by more than a row. So the
//! robot keeps a tree of association histories; each leaf, a [`Hypothesis`],
//! carries a full EKF-SLAM estimate (`naps-ekf`) under its history. Every step
//! [`HypothesisTree::step`] runs the thesis' pipeline [4.1.2, docs/MODEL.md], one
//! component per role (after Stone Soup):
//!
//! | role | what it does | here |
//! |---|---|---|
//! | predictor | `x_r ← x_r ⊕ u` for every leaf | [`HypothesisTree::step`] → `SlamState::predict` |
//! | hypothesiser | features individually compatible with each measurement, `νᵀS⁻¹ν ≤ χ²₂(0.95)` | `tree/branch.rs` `hypothesise` |
//! | associator | every joint assignment of distinct features or the star (a new feature; with [`NewFeatureRule::IfIncompatible`] only where no feature is compatible), or the `k` best | `associate_all`, `associate_best` |
//! | joint gate | joint compatibility `χ²_{2k}(0.95)` | `joint_gate` |
//! | scorer | `score_t = −D + λ·N_f (+ C_neg)`, `D = ν_Jᵀ S_J⁻¹ ν_J` or its half ([`DistanceScale`]) | `plan_child`, [`Scorer::rank`] |
//! | negative information | `C_neg = Σ_{f unmatched} ln(1 − v̂_f·P_f)` (per measurement, or per sweep: [`NiFactors`]), or the grid's change of `Σ ln P(not confirmed)` | `negative_information` (uses `naps-negative-info`) |
//! | pruner | minimum score; rank; Bhattacharyya of robot poses against higher-ranked survivors `> χ_B`; cap `H` | `prune` |
//! | updater | Joseph-form update of the survivors, augmentation for stars | `materialise` |
//!
//! A missed detection is data, not a flag: a [`Scan`] holds only what was
//! detected, and every feature a hypothesis predicts in the footprint but
//! that is not matched is negative information against it.
//! [`HypothesisTree::explain_negative`] shows that evidence after a step:
//! for one live hypothesis, each unmatched feature's `P_f`, `v̂_f` and
//! `ln(1 − v̂_f·P_f)` ([`FeatureEvidence`]), recomputed off the hot path.
//!
//! ## Scorers
//!
//! [`Scorer::Pos`] ranks by `Σ(−D + λN_f)`, [`Scorer::Naps`] adds `ΣC_neg`,
//! [`Scorer::Ums`] adds the current step's `C_neg` only [4.4]. The terms are
//! kept apart in [`ScoreTerms`] so a mission can report what drove a ranking.
//!
//! ## Why children are planned before they are built
//!
//! A child's score needs only its parent's prediction and the joint
//! innovation of its matches: `D` from `ν_J, S_J`; its posterior robot pose
//! (for the Bhattacharyya test) and the posterior marginals of the features
//! (for `C_neg`) from `JointInnovation::posterior_marginal`, at a cost
//! independent of the map size. So every candidate is scored and pruned as
//! a plan, and only the `≤ H` survivors are copied and updated.
//!
//! ## Determinism
//!
//! The tree draws no random numbers. Candidates are generated in a fixed
//! order (parent rank, then measurement by measurement, features by index,
//! the star last) and sorted stably, so ties always break the same way.

mod config;
mod diagnostics;
mod hypothesis;
mod tree;

pub use config::{
    Children, DistanceScale, GridSettings, MatchCount, MatchReward, NewFeatureRule, NiFactors, NiFeatures, NiMethod,
    NiSettings, NiState, Scorer, SharedProbability, TreeConfig, Unmatched,
};
pub use diagnostics::{Diagnostics, StepReport};
pub use hypothesis::{Association, FeatureInfo, FeatureOrigin, Hypothesis, ScoreTerms, StepAssociations};
pub use tree::{ExplainError, FeatureEvidence, HypothesisTree, Pruning, Scan};

/// The README's example, compiled and run as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

/// What can go wrong in the tree; every variant carries the values that caused it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TreeError {
    /// A setting out of range.
    #[error("tree setting {field} = {value}: {rule}")]
    Config {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// An input that must be finite is not.
    #[error("{what} is not finite: {value}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// Every surviving child failed to build at this step.
    #[error("no hypothesis survived step {step}")]
    Extinct {
        /// The step.
        step: u32,
    },
    /// An EKF operation failed.
    #[error(transparent)]
    Ekf(#[from] naps_ekf::EkfError),
    /// A geometric computation failed.
    #[error(transparent)]
    Geometry(#[from] naps_geometry::GeometryError),
    /// The negative-information machinery failed.
    #[error(transparent)]
    NegativeInfo(#[from] naps_negative_info::NiError),
}
