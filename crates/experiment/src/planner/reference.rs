//! The slow reference planner the fast objective is validated against (docs/MODEL.md, "active
//! planning"): for each candidate leg and each hypothesis `h*` of the objective, clone the tree
//! and step it on the scans `h*` predicts along the leg — a detection at the predicted position
//! of each feature `h*` expects to see (`v̂·P_f ≥ 1/2`, noise-free), none of the others — with
//! the tree's own branching, scoring (POS or NAPS: misses count exactly as the scorer counts
//! them), pruning and update. The leg's value is the mass the stepped tree gives to `h*`'s
//! decision region, averaged over `h*` with its belief: the quantity the fast objective
//! approximates with expected score gaps.

use super::{Belief, Decision, Planner, PlannerInput};
use naps_geometry::sensor::observe;
use naps_geometry::{Pose2, RangeBearing};
use naps_hypotheses::{HypothesisTree, Scan};

/// The reference value of every candidate of `decision` (same order); `decision` must have been
/// made by `planner` on `tree` with `input`.
pub fn values(planner: &Planner, tree: &HypothesisTree, input: &PlannerInput<'_>, decision: &Decision) -> Vec<f64> {
    let belief = planner.belief(tree, input.target);
    let controls = planner.candidate_controls(&belief, input, decision);
    controls.iter().map(|c| value(planner, tree, &belief, input.target, c)).collect()
}

fn value(planner: &Planner, tree: &HypothesisTree, belief: &Belief, target: usize, controls: &[Pose2]) -> f64 {
    let radius = planner.region_radius();
    let mut total = 0.0;
    for (s, h) in belief.hypotheses.iter().enumerate() {
        let scenes_pose = end_poses(&h.pose, controls);
        let Some(t_end) = h.target.map(|t| scenes_pose.last().unwrap_or(&h.pose).to_local(&t)) else { continue };
        let mut child = tree.clone();
        let mut alive = true;
        for (k, u) in controls.iter().enumerate() {
            let advance = u.x.hypot(u.y);
            let q = planner.robot().odometry_cov(u.theta, advance);
            let scan = expected_scan(planner, h, &scenes_pose[k], advance);
            if child.step(u, &q, &scan).is_err() {
                alive = false;
                break;
            }
        }
        if !alive {
            continue;
        }
        // The mass the stepped tree gives to h*'s region (robot-relative target within d_s).
        let after = Belief::from_tree(&child, target, 0, 0.0);
        let mass: f64 = after
            .all
            .iter()
            .filter(|(_, t)| t.is_some_and(|t| (t.mean - t_end).norm() <= radius))
            .map(|(b, _)| b)
            .sum();
        total += belief.hypotheses[s].belief * mass;
    }
    total
}

fn end_poses(start: &Pose2, controls: &[Pose2]) -> Vec<Pose2> {
    let mut pose = *start;
    controls
        .iter()
        .map(|u| {
            pose = pose.compose(u);
            pose
        })
        .collect()
}

/// The scan `h` predicts at `pose` (its mean) after a step of `advance` metres.
fn expected_scan(planner: &Planner, h: &super::HypothesisView, pose: &Pose2, advance: f64) -> Scan {
    let footprint = planner.footprint(advance);
    let mut found: Vec<(usize, RangeBearing)> = Vec::new();
    for f in &h.features {
        let rho = pose.to_local(&f.mean);
        let Some(sweep) = footprint.sweep_containing(&rho) else { continue };
        let p =
            planner.model().method.swept_probability(&naps_geometry::Gaussian2::new_unchecked(rho, f.cov), &footprint);
        if f.visibility * p < 0.5 {
            continue;
        }
        let z = if footprint.as_single().is_some() {
            observe(&Pose2::identity(), &rho)
        } else {
            observe(&footprint.mount(sweep), &rho)
        };
        found.push((sweep, z));
    }
    found.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.bearing.total_cmp(&b.1.bearing)).then(a.1.range.total_cmp(&b.1.range)));
    if footprint.as_single().is_some() {
        Scan::new(found.into_iter().map(|(_, z)| z).collect())
    } else {
        let sweeps = found.iter().map(|(s, _)| *s).collect();
        Scan::swept(found.into_iter().map(|(_, z)| z).collect(), footprint, sweeps)
    }
}

/// Kendall's `τ_b` of two equally long score lists (ties counted as such); `None` when either
/// list is constant or they have fewer than two entries.
pub fn kendall_tau_b(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len().min(b.len());
    let (mut concordant, mut discordant, mut ties_a, mut ties_b) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    for i in 0..n {
        for j in i + 1..n {
            let da = (a[i] - a[j]).signum() * f64::from(u8::from((a[i] - a[j]).abs() > 1e-12));
            let db = (b[i] - b[j]).signum() * f64::from(u8::from((b[i] - b[j]).abs() > 1e-12));
            match (da == 0.0, db == 0.0) {
                (true, true) => {}
                (true, false) => ties_a += 1.0,
                (false, true) => ties_b += 1.0,
                (false, false) if da == db => concordant += 1.0,
                (false, false) => discordant += 1.0,
            }
        }
    }
    let denom = ((concordant + discordant + ties_a) * (concordant + discordant + ties_b)).sqrt();
    (denom > 0.0).then(|| (concordant - discordant) / denom)
}

/// The index of the largest entry (the first of equals).
pub fn argmax(v: &[f64]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, &x) in v.iter().enumerate() {
        if best.is_none_or(|(_, b)| x > b + 1e-12) {
            best = Some((i, x));
        }
    }
    best.map(|(i, _)| i)
}
