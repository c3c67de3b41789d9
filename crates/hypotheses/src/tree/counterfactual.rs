//! The same tree under other pruning settings, for diagnosis only: why a
//! history was lost is answered by stepping copies of the tree before the
//! step with one pruning rule after another switched on (the replay's
//! "why was the true history lost?"). Never used by a mission's own flight.

use super::HypothesisTree;

/// The pruning settings a diagnosis varies; the rest of the configuration
/// (gates, scorer, NI, noise) stays the tree's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pruning {
    /// `H`, the cap on live hypotheses.
    pub max_hypotheses: usize,
    /// `χ_B` (1: no Bhattacharyya pruning).
    pub bhattacharyya_threshold: f64,
    /// The minimum score (`-inf`: none).
    pub min_score: f64,
    /// The cap on joint assignments per hypothesis and step.
    pub max_assignments: usize,
}

impl Pruning {
    /// Nothing pruned, every assignment enumerated up to `max_assignments`.
    pub fn none(max_assignments: usize) -> Self {
        Self { max_hypotheses: usize::MAX, bhattacharyya_threshold: 1.0, min_score: f64::NEG_INFINITY, max_assignments }
    }
}

impl HypothesisTree {
    /// The tree's pruning settings.
    pub fn pruning(&self) -> Pruning {
        let c = &self.config;
        Pruning {
            max_hypotheses: c.max_hypotheses,
            bhattacharyya_threshold: c.bhattacharyya_threshold,
            min_score: c.min_score,
            max_assignments: c.max_assignments,
        }
    }

    /// A copy of the tree that prunes by `pruning` from its next step on
    /// (`max_hypotheses` and `max_assignments` at least 1).
    #[must_use]
    pub fn with_pruning(&self, pruning: Pruning) -> Self {
        let mut t = self.clone();
        t.config.max_hypotheses = pruning.max_hypotheses.max(1);
        t.config.bhattacharyya_threshold = pruning.bhattacharyya_threshold;
        t.config.min_score = pruning.min_score;
        t.config.max_assignments = pruning.max_assignments.max(1);
        t
    }
}
