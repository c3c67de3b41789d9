//! Branching one parent on a scan: the hypothesiser, the two associators
//! and the joint gate, each its own function.
//!
//! | stage | here | what it returns |
//! |---|---|---|
//! | hypothesiser | [`HypothesisTree::hypothesise`] | per measurement, the features individually compatible with it (χ²₂ gate), each with its prediction from the sweep that took the measurement |
//! | associator, every assignment | [`HypothesisTree::associate_all`] | every joint assignment of distinct features or the star, depth first, up to `max_assignments` |
//! | associator, the `k` best | [`HypothesisTree::associate_best`] | the `k` best jointly compatible assignments (`tree/kbest.rs`), each with the joint innovation its gate computed |
//! | joint gate | [`HypothesisTree::joint_gate`] | the joint innovation of an assignment, or `None` when it fails the χ²₂ₖ gate or cannot be formed |
//!
//! [`HypothesisTree::branch`] strings them together and scores each kept
//! assignment as a plan (`plan_child`). Under [`Children::Best`] the joint
//! innovation of a kept assignment is the one its gate computed inside the
//! search: it is not formed a second time.

use super::bounds::{Gate, ParentBounds};
use super::{ChildPlan, HypothesisTree, Scan};
use crate::TreeError;
use crate::config::{Children, NewFeatureRule};
use crate::diagnostics::Diagnostics;
use crate::hypothesis::Hypothesis;
use naps_ekf::{JointInnovation, Pairing, PredictedMeasurement};
use naps_geometry::Footprint;

/// Per measurement, its individually compatible features with their predictions.
pub(super) type Candidates = Vec<Vec<(usize, PredictedMeasurement)>>;

/// One joint assignment: per measurement, its feature or `None` (the star).
pub(super) type Assignment = Box<[Option<usize>]>;

impl HypothesisTree {
    /// Every gated joint assignment of `scan` under `parent` becomes a plan;
    /// returns the parent's NI prefilter data.
    pub(super) fn branch(
        &mut self,
        pi: usize,
        parent: &Hypothesis,
        scan: &Scan,
        groups: &[(usize, Vec<usize>)],
        plans: &mut Vec<ChildPlan>,
        diag: &mut Diagnostics,
    ) -> Result<Option<ParentBounds>, TreeError> {
        let candidates = self.hypothesise(parent, scan, groups, diag);
        let star_is_clutter = self.star_is_clutter(&candidates);
        let bounds = self.parent_bounds(parent);
        let footprint = scan.footprint.unwrap_or_else(|| Footprint::single(self.config.sector));
        let ni_floor = self.ni_floor(parent, &footprint);
        let mut plan = |tree: &Self, assignment: Assignment, ji: Option<JointInnovation>, diag: &mut Diagnostics| {
            let b = bounds.as_ref();
            match tree.plan_child(pi, parent, assignment, ji, b, &footprint, ni_floor, &star_is_clutter) {
                Some(p) => plans.push(p),
                None => diag.non_finite_scores += 1,
            }
        };
        match self.config.children {
            // Gated and scored one at a time (the joint innovations of up to
            // `max_assignments` assignments are never held at once).
            Children::All => {
                for assignment in self.associate_all(&candidates, diag) {
                    if let Some(ji) = self.joint_gate(parent, scan, &candidates, &assignment, diag)? {
                        plan(self, assignment, ji, diag);
                    }
                }
            }
            Children::Best(k) => {
                for (assignment, ji) in self.associate_best(k, parent, scan, &candidates, diag)? {
                    plan(self, assignment, ji, diag);
                }
            }
        }
        Ok(bounds)
    }

    /// The hypothesiser: per measurement, the features of `parent` that pass
    /// the individual χ²₂ gate, predicted from the sweep that took it
    /// (measurements grouped by sweep, `groups`).
    pub(super) fn hypothesise(
        &self,
        parent: &Hypothesis,
        scan: &Scan,
        groups: &[(usize, Vec<usize>)],
        diag: &mut Diagnostics,
    ) -> Candidates {
        let cfg = &self.config;
        let m = scan.measurements.len();
        let mut candidates: Candidates = vec![Vec::new(); m];
        if m == 0 {
            return candidates;
        }
        let gate = Gate::new(&parent.state, &cfg.measurement_noise, cfg.range_noise_per_metre, self.ic_gate);
        let sites: Vec<_> = groups.iter().map(|(_, js)| gate.site(scan.mount(js[0]))).collect();
        for f in 0..parent.state.n_features() {
            for ((_, js), site) in groups.iter().zip(&sites) {
                let zs = js.iter().map(|&j| &scan.measurements[j]);
                if gate.certainly_incompatible(&parent.state, f, site, zs) {
                    continue;
                }
                let r = match cfg.range_noise_per_metre {
                    0.0 => cfg.measurement_noise,
                    _ => match parent.state.feature(f) {
                        Ok(mean) => cfg.noise_at((mean - site.pose.position()).norm()),
                        Err(_) => cfg.measurement_noise,
                    },
                };
                let pm =
                    match parent.state.predict_measurement_mounted(f, &r, &gate.robot, &gate.robot_cov, &site.mount) {
                        Ok(pm) => pm,
                        Err(_) => {
                            diag.gate_failures += 1;
                            continue;
                        }
                    };
                for &j in js {
                    match pm.mahalanobis_sq(&scan.measurements[j]) {
                        Ok(d2) if d2 <= self.ic_gate => candidates[j].push((f, pm)),
                        Ok(_) => {}
                        Err(_) => diag.gate_failures += 1,
                    }
                }
            }
        }
        candidates
    }

    /// The associator of [`Children::All`]: every joint assignment of
    /// distinct features or the star, depth first (each measurement takes
    /// each unused compatible feature in index order, then the star), at
    /// most `max_assignments` of them (a cap hit is counted).
    pub(super) fn associate_all(&self, candidates: &Candidates, diag: &mut Diagnostics) -> Vec<Assignment> {
        let mut assignments = Vec::new();
        let mut current = vec![None; candidates.len()];
        let mut capped = false;
        enumerate(candidates, 0, &mut current, &mut assignments, self.config.max_assignments, &mut capped);
        if capped {
            diag.assignment_cap_hits += 1;
        }
        assignments
    }

    /// The associator of [`Children::Best`]: the `k` best jointly compatible
    /// assignments by their additive individual score, each with the joint
    /// innovation its gate formed (the all-star assignment has none).
    pub(super) fn associate_best(
        &mut self,
        k: usize,
        parent: &Hypothesis,
        scan: &Scan,
        candidates: &Candidates,
        diag: &mut Diagnostics,
    ) -> Result<Vec<(Assignment, Option<JointInnovation>)>, TreeError> {
        let cfg = &self.config;
        let features: Vec<Vec<usize>> = candidates.iter().map(|c| c.iter().map(|(f, _)| *f).collect()).collect();
        let scores: Vec<Vec<f64>> = candidates
            .iter()
            .enumerate()
            .map(|(j, c)| {
                c.iter()
                    .map(|(f, pm)| {
                        let d2 = pm.mahalanobis_sq(&scan.measurements[j]).unwrap_or(f64::INFINITY);
                        let reward = if self.rewarded(parent, *f) { cfg.match_weight } else { 0.0 };
                        reward - cfg.distance.apply(d2)
                    })
                    .collect()
            })
            .collect();
        // Only jointly compatible assignments count towards the k (the
        // all-star one always is), so the k kept are children.
        let m = scan.measurements.len();
        if m > 0 {
            self.jc_gate(m)?;
        }
        let gates = &self.jc_gates;
        let mut rejected = 0u64;
        // The joint innovations of the accepted assignments, for the kept ones.
        let mut formed: Vec<(Assignment, JointInnovation)> = Vec::new();
        let compatible = |a: &[Option<usize>]| {
            let (pairings, predicted) = pairings_of(a, scan, candidates);
            if pairings.is_empty() {
                return true;
            }
            match parent.state.joint_innovation_from(predicted, &pairings) {
                Ok(ji) if ji.mahalanobis_sq() <= gates[pairings.len() - 1] => {
                    formed.push((a.into(), ji));
                    true
                }
                _ => {
                    rejected += 1;
                    false
                }
            }
        };
        let kept = super::kbest::best(&features, &scores, k, compatible);
        diag.joint_rejections += rejected;
        Ok(kept
            .into_iter()
            .map(|a| {
                let ji = formed.iter().position(|(b, _)| *b == a).map(|i| formed.swap_remove(i).1);
                (a, ji)
            })
            .collect())
    }

    /// The joint gate: `Some(None)` for the all-star assignment, `Some(ji)`
    /// when the assignment's joint innovation passes the χ²₂ₖ gate, `None`
    /// (counted) when it fails the gate or cannot be formed.
    pub(super) fn joint_gate(
        &mut self,
        parent: &Hypothesis,
        scan: &Scan,
        candidates: &Candidates,
        assignment: &[Option<usize>],
        diag: &mut Diagnostics,
    ) -> Result<Option<Option<JointInnovation>>, TreeError> {
        let (pairings, predicted) = pairings_of(assignment, scan, candidates);
        let k = pairings.len();
        if k == 0 {
            return Ok(Some(None));
        }
        match parent.state.joint_innovation_from(predicted, &pairings) {
            Ok(ji) => {
                if ji.mahalanobis_sq() > self.jc_gate(k)? {
                    diag.joint_rejections += 1;
                    return Ok(None);
                }
                Ok(Some(Some(ji)))
            }
            Err(_) => {
                diag.joint_failures += 1;
                Ok(None)
            }
        }
    }

    /// Per measurement, whether its star branch adds nothing (the base
    /// simulator's rule, [`NewFeatureRule::IfIncompatible`]: a new feature
    /// only where no existing feature is individually compatible); empty
    /// under [`NewFeatureRule::Always`].
    fn star_is_clutter(&self, candidates: &Candidates) -> Box<[bool]> {
        match self.config.new_feature {
            NewFeatureRule::Always => Box::new([]),
            NewFeatureRule::IfIncompatible => candidates.iter().map(|c| !c.is_empty()).collect(),
        }
    }
}

/// The pairings of an assignment's matched measurements, in measurement
/// order, with their predictions from the candidate lists.
fn pairings_of(
    assignment: &[Option<usize>],
    scan: &Scan,
    candidates: &Candidates,
) -> (Vec<Pairing>, Vec<PredictedMeasurement>) {
    let mut pairings = Vec::new();
    let mut predicted = Vec::new();
    for (j, f) in assignment.iter().enumerate() {
        let Some(f) = *f else { continue };
        pairings.push(Pairing { feature: f, z: scan.measurements[j] });
        // The candidate list holds f's prediction.
        if let Some((_, pm)) = candidates[j].iter().find(|(cf, _)| *cf == f) {
            predicted.push(*pm);
        }
    }
    (pairings, predicted)
}

/// Depth-first enumeration of joint assignments: measurement `j` takes each
/// unused compatible feature in index order, then the star.
fn enumerate(
    candidates: &Candidates,
    j: usize,
    current: &mut Vec<Option<usize>>,
    out: &mut Vec<Assignment>,
    cap: usize,
    capped: &mut bool,
) {
    if out.len() >= cap {
        *capped = true;
        return;
    }
    if j == candidates.len() {
        out.push(current.clone().into_boxed_slice());
        return;
    }
    for &(f, _) in &candidates[j] {
        if current[..j].contains(&Some(f)) {
            continue;
        }
        current[j] = Some(f);
        enumerate(candidates, j + 1, current, out, cap, capped);
    }
    current[j] = None;
    enumerate(candidates, j + 1, current, out, cap, capped);
}
