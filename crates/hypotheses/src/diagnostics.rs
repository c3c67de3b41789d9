//! What the tree counts: every rejected or uncomputable branch, per step and in all.

use serde::Serialize;

/// Counters of everything the tree rejected or could not compute; a
/// numerical failure is a counted, rejected branch — never a NaN score.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Diagnostics {
    /// Children generated (joint assignments that passed the gates).
    pub children: u64,
    /// Features the individual gate could not test: their measurement has no
    /// Jacobian (the feature at the robot's position, range < 1e-9 m — at the
    /// baseline the only cause seen, 78 times in 300 POS missions; presumably
    /// the seek phase, which steers the robot exactly onto its target's
    /// estimate), or a pairing's innovation covariance was not positive
    /// definite. Either way the pairing is not made.
    pub gate_failures: u64,
    /// Joint assignments rejected because `S_J` could not be factored.
    pub joint_failures: u64,
    /// Joint assignments rejected by the joint-compatibility gate.
    pub joint_rejections: u64,
    /// Times the enumeration of joint assignments hit the safety cap.
    pub assignment_cap_hits: u64,
    /// Children whose score was not finite (rejected).
    pub non_finite_scores: u64,
    /// Children pruned by the minimum score.
    pub min_score_prunes: u64,
    /// Children pruned by the Bhattacharyya test.
    pub bhattacharyya_prunes: u64,
    /// Bhattacharyya coefficients that could not be computed (pair kept).
    pub bhattacharyya_failures: u64,
    /// Children pruned by the cap `H`.
    pub cap_prunes: u64,
    /// Survivors dropped because their EKF update or augmentation failed.
    pub update_failures: u64,
}

impl Diagnostics {
    /// Adds another set of counters to this one.
    pub fn accumulate(&mut self, o: &Diagnostics) {
        self.children += o.children;
        self.gate_failures += o.gate_failures;
        self.joint_failures += o.joint_failures;
        self.joint_rejections += o.joint_rejections;
        self.assignment_cap_hits += o.assignment_cap_hits;
        self.non_finite_scores += o.non_finite_scores;
        self.min_score_prunes += o.min_score_prunes;
        self.bhattacharyya_prunes += o.bhattacharyya_prunes;
        self.bhattacharyya_failures += o.bhattacharyya_failures;
        self.cap_prunes += o.cap_prunes;
        self.update_failures += o.update_failures;
    }

    /// The counters as (name, value) pairs, for reports.
    pub fn entries(&self) -> [(&'static str, u64); 11] {
        [
            ("children", self.children),
            ("gate_failures", self.gate_failures),
            ("joint_failures", self.joint_failures),
            ("joint_rejections", self.joint_rejections),
            ("assignment_cap_hits", self.assignment_cap_hits),
            ("non_finite_scores", self.non_finite_scores),
            ("min_score_prunes", self.min_score_prunes),
            ("bhattacharyya_prunes", self.bhattacharyya_prunes),
            ("bhattacharyya_failures", self.bhattacharyya_failures),
            ("cap_prunes", self.cap_prunes),
            ("update_failures", self.update_failures),
        ]
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct StepReport {
    /// The step number (1 for the first step).
    pub step: u32,
    /// Children that passed the gates.
    pub children: usize,
    /// Hypotheses alive after pruning.
    pub survivors: usize,
    /// This step's counters.
    pub diagnostics: Diagnostics,
}
