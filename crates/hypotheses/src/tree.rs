//! The step of the tree: predict, branch, score, prune, materialise.

use crate::TreeError;
use crate::config::{MatchCount, NiMethod, NiState, TreeConfig};
use crate::hypothesis::{Association, FeatureInfo, FeatureOrigin, Hypothesis, ScoreTerms};
use naps_ekf::{JointInnovation, Pairing, PosteriorView, PredictedMeasurement, SlamState};
use naps_geometry::gaussian::{bhattacharyya_with_log_dets, log_det_spd};
use naps_geometry::sensor::relative_gaussian;
use naps_geometry::{Gaussian2, GeometryError, Mat2, Mat3, Pose2, RangeBearing, chi2_quantile, pose_difference};
use naps_negative_info::grid::{ScanGrid, grid_feature_term, grid_visibility};
use naps_negative_info::visibility::VisibilityFilter;
use naps_negative_info::{FootprintProbability, ln_miss};
use serde::Serialize;
use std::sync::Arc;

/// The detections of one scan. A feature in the footprint that is *not*
/// here is the negative information: the absence is the data.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scan {
    /// The measurements, in the order the sensor reported them.
    pub measurements: Vec<RangeBearing>,
}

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

/// A child before it exists: everything needed to score and prune it, and
/// to build it if it survives.
struct ChildPlan {
    parent: usize,
    /// Per measurement: the feature it is matched to, or `None` (star).
    assignment: Box<[Option<usize>]>,
    ji: Option<JointInnovation>,
    terms: ScoreTerms,
    rank: f64,
    robot: Pose2,
    robot_cov: Mat3,
    /// Unmatched features predicted in view (their visibility filter sees y = 0).
    unseen_in_view: Vec<usize>,
    /// Grid method: the new NI term of each existing feature.
    grid_terms: Vec<f64>,
}

/// The individual-compatibility gate of one parent, with a cheap exact
/// test that rules a feature out before its innovation covariance is built.
///
/// For a 2×2 SPD `S`, `νᵀS⁻¹ν ≥ ν_r²/S_rr` and `≥ ν_b²/S_bb`. The range
/// row of `H` is a unit vector on the position difference, so
/// `S_rr ≤ (σ_p + σ_f)² + σ_r²`; the bearing row is that difference's normal
/// over `r` minus the heading, so `S_bb ≤ ((σ_p + σ_f)/r + σ_θ)² + σ_b²`
/// (σ's: root traces of the position blocks, the heading's standard
/// deviation; standard deviations of correlated terms add at most).
struct Gate {
    robot: Pose2,
    robot_cov: Mat3,
    sd_pos: f64,
    sd_theta: f64,
    var_r: f64,
    var_b: f64,
    level: f64,
}

impl Gate {
    fn new(state: &SlamState, r: &Mat2, level: f64) -> Self {
        let robot_cov = state.robot_cov();
        Gate {
            robot: state.robot(),
            sd_pos: (robot_cov[(0, 0)] + robot_cov[(1, 1)]).max(0.0).sqrt(),
            sd_theta: robot_cov[(2, 2)].max(0.0).sqrt(),
            robot_cov,
            var_r: r[(0, 0)].max(0.0),
            var_b: r[(1, 1)].max(0.0),
            level,
        }
    }

    /// True only when no measurement of the scan can pass feature `f`'s gate.
    fn certainly_incompatible(&self, state: &SlamState, f: usize, zs: &[RangeBearing]) -> bool {
        let (Ok(mean), Ok(cov)) = (state.feature(f), state.feature_cov(f)) else { return false };
        let z_hat = naps_geometry::sensor::observe(&self.robot, &mean);
        // Near the robot the bearing is ill-defined: leave it to the full gate.
        if z_hat.range.is_nan() || z_hat.range <= 1e-6 {
            return false;
        }
        let sd = self.sd_pos + (cov[(0, 0)] + cov[(1, 1)]).max(0.0).sqrt();
        let margin = 1.0 + 1e-9;
        let window_r = (self.level * (sd * sd + self.var_r)).sqrt() * margin;
        let sb = sd / z_hat.range + self.sd_theta;
        let window_b = (self.level * (sb * sb + self.var_b)).sqrt() * margin;
        zs.iter().all(|z| {
            (z.range - z_hat.range).abs() > window_r
                || naps_geometry::wrap_angle(z.bearing - z_hat.bearing).abs() > window_b
        })
    }
}

/// What the NI term of one child needs.
struct NiChild<'a, 'v> {
    parent: &'a Hypothesis,
    view: Option<&'v mut PosteriorView<'a>>,
    assignment: &'a [Option<usize>],
    robot: &'a Pose2,
    /// The robot the NI term is evaluated for (posterior or prior).
    frame: ChildFrame,
}

/// A parent's features, reduced to what bounds each child's NI gate: if
/// the disc that holds a child's posterior `k`-ellipse of a feature's
/// relative position misses the footprint, the feature contributes nothing
/// to that child and its posterior need not be computed.
///
/// The relative position is `ρ = Rᵀ(θ)·u` with `u = f − p`. For a child
/// whose joint innovation has Mahalanobis distance `s`, any linear
/// combination `eᵀx` of the state moves by at most `s·√(eᵀPe)` (the shift's
/// Mahalanobis length in the prior metric is at most `s`), so `u` moves by
/// at most `s·√tr C_u`, `C_u = P_ff − P_fp − P_pf + P_pp` its prior
/// covariance. With the child's posterior heading θ⁺ known exactly,
/// `ρ⁺` lies within `s·√tr C_u` of `ρ̃ = Rᵀ(θ⁺)·u_prior`. The posterior
/// relative covariance is `Cov(Rᵀδu + b·δθ)`, `|b| = |ρ⁺|`, whose standard
/// deviation along any direction is at most `√λ_max(C_u) + |ρ⁺|·σ_θ⁺`
/// (posterior blocks are below the prior's); so the `k`-ellipse lies within
/// `√k·(√λ_max(C_u) + |ρ⁺|·σ_θ⁺)` of `ρ⁺`. `C_u` is small for a feature
/// correlated with the robot (recently seen), which keeps the disc tight.
struct ParentBounds {
    sqrt_k: f64,
    features: Vec<FeatureBound>,
}

struct FeatureBound {
    /// `u = f − p` at the prior means.
    u: naps_geometry::Vec2,
    /// `√tr C_u`.
    sd_trace: f64,
    /// `√λ_max(C_u)`.
    sd_max: f64,
}

/// A child's robot heading, for [`ParentBounds`].
struct ChildFrame {
    sin: f64,
    cos: f64,
    sd_theta: f64,
    /// `√d²` of the joint innovation (0 without matches, or on the prior).
    shift: f64,
}

impl ChildFrame {
    fn new(pose: &Pose2, cov: &Mat3, shift: f64) -> Self {
        let (sin, cos) = pose.theta.sin_cos();
        ChildFrame { sin, cos, sd_theta: cov[(2, 2)].max(0.0).sqrt(), shift }
    }
}

impl ParentBounds {
    fn new(parent: &Hypothesis, k: f64) -> Self {
        let state = &parent.state;
        let robot = state.robot();
        let pc = state.robot_cov();
        let features = (0..state.n_features())
            .map(|f| {
                let (Ok(mean), Ok(cov), Ok(cross)) =
                    (state.feature(f), state.feature_cov(f), state.robot_feature_cov(f))
                else {
                    return FeatureBound {
                        u: naps_geometry::Vec2::zeros(),
                        sd_trace: f64::INFINITY,
                        sd_max: f64::INFINITY,
                    };
                };
                // C_u = P_ff − P_fp − P_pf + P_pp; cross = P_{r,f} (3×2), so P_pf = cross[0..2, ..].
                let cxx = cov[(0, 0)] - 2.0 * cross[(0, 0)] + pc[(0, 0)];
                let cyy = cov[(1, 1)] - 2.0 * cross[(1, 1)] + pc[(1, 1)];
                let cxy = cov[(0, 1)] - cross[(0, 1)] - cross[(1, 0)] + pc[(0, 1)];
                let half = 0.5 * (cxx + cyy);
                let lambda = half + (0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy).sqrt();
                FeatureBound {
                    u: mean - robot.position(),
                    sd_trace: (cxx + cyy).max(0.0).sqrt(),
                    sd_max: lambda.max(0.0).sqrt(),
                }
            })
            .collect();
        ParentBounds { sqrt_k: k.sqrt(), features }
    }

    #[inline]
    fn certainly_out_of_view(&self, f: usize, child: &ChildFrame, sector: &naps_geometry::Sector) -> bool {
        let Some(b) = self.features.get(f) else { return false };
        let (ux, uy) = (b.u[0], b.u[1]);
        let rho = naps_geometry::Vec2::new(child.cos * ux + child.sin * uy, -child.sin * ux + child.cos * uy);
        self.disc_misses(b, &rho, child.shift * b.sd_trace, child, sector)
    }

    /// As [`ParentBounds::certainly_out_of_view`], knowing the child's exact
    /// relative mean `rho`.
    #[inline]
    fn certainly_out_of_view_at(
        &self,
        f: usize,
        rho: &naps_geometry::Vec2,
        child: &ChildFrame,
        sector: &naps_geometry::Sector,
    ) -> bool {
        let Some(b) = self.features.get(f) else { return false };
        self.disc_misses(b, rho, 0.0, child, sector)
    }

    /// Whether the disc that holds the child's `k`-ellipse misses the
    /// footprint: centred at `rho`, its radius is the mean's possible
    /// displacement `moved` plus the ellipse's reach
    /// `√k·(√λ_max(C_u) + (|ρ| + moved)·σ_θ⁺)`.
    #[inline]
    fn disc_misses(
        &self,
        b: &FeatureBound,
        rho: &naps_geometry::Vec2,
        moved: f64,
        child: &ChildFrame,
        sector: &naps_geometry::Sector,
    ) -> bool {
        let reach = self.sqrt_k * (b.sd_max + (rho.norm() + moved) * child.sd_theta);
        sector.distance_to(rho) > (moved + reach) * (1.0 + 1e-9) + 1e-9
    }
}

/// True when the Bhattacharyya coefficient of two pose Gaussians with mean
/// difference `diff` is certainly at most `exp(−far/8)`: the Mahalanobis
/// term `ΔᵀΣ̄⁻¹Δ` of `D_B` is at least that of any marginal, so at least the
/// position part's `Δ_pᵀΣ̄_pp⁻¹Δ_p` and the heading's `Δ_θ²/Σ̄_θθ` (cheap,
/// closed-form 2×2 and 1×1 inverses).
#[inline]
fn bhattacharyya_surely_below(diff: &naps_geometry::Vec3, c1: &Mat3, c2: &Mat3, far: f64) -> bool {
    let a = 0.5 * (c1[(0, 0)] + c2[(0, 0)]);
    let b = 0.25 * (c1[(0, 1)] + c2[(0, 1)] + c1[(1, 0)] + c2[(1, 0)]);
    let c = 0.5 * (c1[(1, 1)] + c2[(1, 1)]);
    let t = 0.5 * (c1[(2, 2)] + c2[(2, 2)]);
    let det = a * c - b * b;
    let (dx, dy, dt) = (diff[0], diff[1], diff[2]);
    let q_pos = if det > 0.0 { (c * dx * dx - 2.0 * b * dx * dy + a * dy * dy) / det } else { 0.0 };
    let q_theta = if t > 0.0 { dt * dt / t } else { 0.0 };
    // A relative margin for the rounding of the 2×2 inverse.
    q_pos.max(q_theta) * (1.0 - 1e-9) > far
}

const BC_COVARIANCE: &str = "robot covariance (Bhattacharyya test)";

/// The multi-hypothesis tree (see the crate docs).
#[derive(Debug, Clone)]
pub struct HypothesisTree {
    config: TreeConfig,
    hypotheses: Vec<Hypothesis>,
    step: u32,
    ic_gate: f64,
    jc_gates: Vec<f64>,
    ni_gate: f64,
    filter: VisibilityFilter,
    diagnostics: Diagnostics,
}

/// The χ² level beyond which the exact method treats a feature's mass in the
/// footprint as zero: `−2·ln(1e−12)`, so at most 1e−12 of it is neglected.
const EXACT_FAR_LEVEL: f64 = 55.262_042_231_857_1;

impl HypothesisTree {
    /// A tree with one root hypothesis: the robot `N(robot, robot_cov)` and
    /// the a-priori map, uncorrelated.
    ///
    /// # Errors
    /// [`TreeError::Config`] for inconsistent settings, [`TreeError::Ekf`]
    /// for non-finite inputs or a robot or feature covariance that is not
    /// symmetric positive semi-definite (`naps_ekf::SlamState::new`),
    /// [`TreeError::NegativeInfo`] when the scan grid cannot be built.
    pub fn new(config: TreeConfig, robot: Pose2, robot_cov: &Mat3, prior_map: &[Gaussian2]) -> Result<Self, TreeError> {
        if config.max_hypotheses == 0 {
            return Err(TreeError::Config { field: "max_hypotheses", value: 0.0, rule: "must be >= 1" });
        }
        if config.max_assignments == 0 {
            return Err(TreeError::Config { field: "max_assignments", value: 0.0, rule: "must be >= 1" });
        }
        let ic_gate = chi2_quantile(2, config.gate_probability)?;
        let ni_gate = chi2_quantile(2, config.negative_info.ellipse_probability)?;
        let filter = VisibilityFilter::new(config.negative_info.iir_gain)?;
        let mut state = SlamState::new(robot, robot_cov)?;
        let v_ap = config.negative_info.prior_visibility;
        let mut features = Vec::with_capacity(prior_map.len());
        for (k, g) in prior_map.iter().enumerate() {
            state.add_prior_feature(g)?;
            features.push(FeatureInfo {
                origin: FeatureOrigin::Prior(k),
                visibility: v_ap,
                detections: 0,
                grid_term: 0.0,
            });
        }
        let grid = match &config.negative_info.method {
            NiMethod::Grid(g) => Some(Arc::new(ScanGrid::new(g.min, g.max, g.cell)?)),
            _ => None,
        };
        let mut root = Hypothesis {
            state,
            features,
            total: ScoreTerms::default(),
            last: ScoreTerms::default(),
            rank_score: 0.0,
            history: None,
            grid,
        };
        root.rank_score = config.scorer.rank(&root.total, &root.last, config.match_weight);
        Ok(Self {
            config,
            hypotheses: vec![root],
            step: 0,
            ic_gate,
            jc_gates: vec![ic_gate],
            ni_gate,
            filter,
            diagnostics: Diagnostics::default(),
        })
    }

    /// The configuration.
    #[inline]
    pub fn config(&self) -> &TreeConfig {
        &self.config
    }

    /// The live hypotheses, best first.
    #[inline]
    pub fn hypotheses(&self) -> &[Hypothesis] {
        &self.hypotheses
    }

    /// The maximum-likelihood (top-ranked) hypothesis.
    #[inline]
    pub fn ml(&self) -> &Hypothesis {
        // The tree is never empty: `step` fails rather than leave it so.
        &self.hypotheses[0]
    }

    /// Steps done so far.
    #[inline]
    pub fn step_count(&self) -> u32 {
        self.step
    }

    /// Cumulative counters.
    #[inline]
    pub fn diagnostics(&self) -> &Diagnostics {
        &self.diagnostics
    }

    /// The belief over the live set: `softmax` of the ranking scores, in rank order.
    pub fn beliefs(&self) -> Vec<f64> {
        let best = self.hypotheses[0].rank_score;
        let w: Vec<f64> = self.hypotheses.iter().map(|h| (h.rank_score - best).exp()).collect();
        let sum: f64 = w.iter().sum();
        w.into_iter().map(|x| x / sum).collect()
    }

    fn jc_gate(&mut self, k: usize) -> Result<f64, TreeError> {
        while self.jc_gates.len() < k {
            let dof = 2 * (self.jc_gates.len() + 1);
            self.jc_gates.push(chi2_quantile(dof, self.config.gate_probability)?);
        }
        Ok(self.jc_gates[k - 1])
    }

    /// One step: predict every hypothesis with the commanded displacement
    /// `control` (`(x, y, θ)` in the robot frame, metres and radians; noise
    /// `odometry_cov`, its covariance in m², m², rad²), branch on `scan`,
    /// score, prune.
    ///
    /// # Errors
    /// [`TreeError::NonFinite`] for a non-finite control, noise or
    /// measurement (the tree is unchanged); [`TreeError::Extinct`] when every
    /// surviving child failed to build (the tree then holds the predicted
    /// ML hypothesis alone).
    pub fn step(&mut self, control: &Pose2, odometry_cov: &Mat3, scan: &Scan) -> Result<StepReport, TreeError> {
        check_finite("control", &[control.x, control.y, control.theta])?;
        check_finite("odometry covariance", odometry_cov.as_slice())?;
        for z in &scan.measurements {
            check_finite("measurement", &[z.range, z.bearing])?;
        }
        let mut diag = Diagnostics::default();
        let step = self.step + 1;
        // 1. Predict, in place (inputs are checked, so this cannot fail).
        let mut parents = std::mem::take(&mut self.hypotheses);
        for p in &mut parents {
            p.state.predict(control, odometry_cov)?;
        }
        // If every survivor failed to materialise, the tree keeps the predicted ML.
        let fallback = parents[0].clone();
        // 2–3. Branch and score.
        let mut plans = Vec::new();
        for (pi, parent) in parents.iter().enumerate() {
            self.branch(pi, parent, scan, &mut plans, &mut diag)?;
        }
        diag.children = plans.len() as u64;
        let children = plans.len();
        // 4. Prune.
        let kept = self.prune(plans, &mut diag);
        // Materialise the survivors in rank order; a parent's last surviving
        // child takes the parent instead of a copy.
        let mut remaining = vec![0usize; parents.len()];
        for plan in &kept {
            remaining[plan.parent] += 1;
        }
        let mut parents: Vec<Option<Hypothesis>> = parents.into_iter().map(Some).collect();
        let mut next = Vec::with_capacity(kept.len());
        for plan in kept {
            remaining[plan.parent] -= 1;
            let parent =
                if remaining[plan.parent] == 0 { parents[plan.parent].take() } else { parents[plan.parent].clone() };
            let Some(parent) = parent else { continue };
            match self.materialise(parent, plan, scan, step) {
                Ok(h) => next.push(h),
                Err(_) => diag.update_failures += 1,
            }
        }
        self.diagnostics.accumulate(&diag);
        if next.is_empty() {
            self.hypotheses = vec![fallback];
            return Err(TreeError::Extinct { step });
        }
        self.hypotheses = next;
        self.step = step;
        Ok(StepReport { step, children, survivors: self.hypotheses.len(), diagnostics: diag })
    }

    /// Every gated joint assignment of `scan` under `parent` becomes a plan.
    fn branch(
        &mut self,
        pi: usize,
        parent: &Hypothesis,
        scan: &Scan,
        plans: &mut Vec<ChildPlan>,
        diag: &mut Diagnostics,
    ) -> Result<(), TreeError> {
        let r = self.config.measurement_noise;
        let m = scan.measurements.len();
        // Hypothesiser: individually compatible features of each measurement.
        let mut candidates: Vec<Vec<(usize, PredictedMeasurement)>> = vec![Vec::new(); m];
        if m > 0 {
            let gate = Gate::new(&parent.state, &r, self.ic_gate);
            for f in 0..parent.state.n_features() {
                if gate.certainly_incompatible(&parent.state, f, &scan.measurements) {
                    continue;
                }
                let pm = match parent.state.predict_measurement_with(f, &r, &gate.robot, &gate.robot_cov) {
                    Ok(pm) => pm,
                    Err(_) => {
                        diag.gate_failures += 1;
                        continue;
                    }
                };
                for (j, z) in scan.measurements.iter().enumerate() {
                    match pm.mahalanobis_sq(z) {
                        Ok(d2) if d2 <= self.ic_gate => candidates[j].push((f, pm)),
                        Ok(_) => {}
                        Err(_) => diag.gate_failures += 1,
                    }
                }
            }
        }
        // Associator: joint assignments of distinct features or the star.
        let mut assignments: Vec<Box<[Option<usize>]>> = Vec::new();
        let mut current = vec![None; m];
        let mut capped = false;
        enumerate(&candidates, 0, &mut current, &mut assignments, self.config.max_assignments, &mut capped);
        if capped {
            diag.assignment_cap_hits += 1;
        }
        let bounds = self.parent_bounds(parent);
        for assignment in assignments {
            let mut pairings = Vec::new();
            let mut predicted = Vec::new();
            for (j, a) in assignment.iter().enumerate() {
                if let Some(f) = *a {
                    pairings.push(Pairing { feature: f, z: scan.measurements[j] });
                    // The candidate list holds f's prediction.
                    if let Some((_, pm)) = candidates[j].iter().find(|(cf, _)| *cf == f) {
                        predicted.push(*pm);
                    }
                }
            }
            let k = pairings.len();
            let ji = if k == 0 {
                None
            } else {
                match parent.state.joint_innovation_from(predicted, &pairings) {
                    Ok(ji) => {
                        if ji.mahalanobis_sq() > self.jc_gate(k)? {
                            diag.joint_rejections += 1;
                            continue;
                        }
                        Some(ji)
                    }
                    Err(_) => {
                        diag.joint_failures += 1;
                        continue;
                    }
                }
            };
            match self.plan_child(pi, parent, assignment, ji, bounds.as_ref()) {
                Some(plan) => plans.push(plan),
                None => diag.non_finite_scores += 1,
            }
        }
        Ok(())
    }

    /// The prefilter data of a parent for the per-scan NI methods (`None`
    /// when they are not used).
    fn parent_bounds(&self, parent: &Hypothesis) -> Option<ParentBounds> {
        let ni = &self.config.negative_info;
        let k = match &ni.method {
            _ if !self.config.scorer.uses_negative_information() => return None,
            NiMethod::MonteCarlo(mc) => mc.gate(),
            NiMethod::Exact(_) => EXACT_FAR_LEVEL,
            NiMethod::Grid(_) => return None,
        };
        Some(ParentBounds::new(parent, k))
    }

    /// Scores one joint assignment without building the child.
    fn plan_child(
        &self,
        pi: usize,
        parent: &Hypothesis,
        assignment: Box<[Option<usize>]>,
        ji: Option<JointInnovation>,
        bounds: Option<&ParentBounds>,
    ) -> Option<ChildPlan> {
        let cfg = &self.config;
        let d = ji.as_ref().map_or(0.0, |j| 0.5 * j.mahalanobis_sq());
        let matches = assignment
            .iter()
            .flatten()
            .filter(|&&f| match cfg.match_count {
                MatchCount::APriori => matches!(parent.features[f].origin, FeatureOrigin::Prior(_)),
                MatchCount::All => true,
            })
            .count() as u32;
        let mut view = match &ji {
            Some(j) => Some(j.posterior_view(&parent.state).ok()?),
            None => None,
        };
        let (robot, robot_cov) = match &view {
            Some(v) => {
                let (pose, cov) = v.robot();
                (Pose2::new(pose.x, pose.y, naps_geometry::wrap_angle(pose.theta)), cov)
            }
            None => (parent.state.robot(), parent.state.robot_cov()),
        };
        let mut unseen_in_view = Vec::new();
        let mut grid_terms = Vec::new();
        let negative = if cfg.scorer.uses_negative_information() {
            let frame = match (cfg.negative_info.evaluate_on, &ji) {
                (NiState::Posterior, Some(j)) => {
                    ChildFrame::new(&robot, &robot_cov, j.mahalanobis_sq().max(0.0).sqrt())
                }
                _ => ChildFrame::new(&parent.state.robot(), &parent.state.robot_cov(), 0.0),
            };
            let mut ctx = NiChild { parent, view: view.as_mut(), assignment: &assignment, robot: &robot, frame };
            self.negative_information(&mut ctx, bounds, &mut unseen_in_view, &mut grid_terms)?
        } else {
            0.0
        };
        drop(view);
        let terms = ScoreTerms { mahalanobis: d, matches, negative };
        let total = parent.total.plus(&terms);
        let rank = cfg.scorer.rank(&total, &terms, cfg.match_weight);
        if !(rank.is_finite() && d.is_finite() && negative.is_finite()) {
            return None;
        }
        Some(ChildPlan { parent: pi, assignment, ji, terms, rank, robot, robot_cov, unseen_in_view, grid_terms })
    }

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

    /// `C_neg,t` of a child [SPEC §7].
    fn negative_information(
        &self,
        ctx: &mut NiChild<'_, '_>,
        bounds: Option<&ParentBounds>,
        unseen_in_view: &mut Vec<usize>,
        grid_terms: &mut Vec<f64>,
    ) -> Option<f64> {
        let ni = &self.config.negative_info;
        let sector = &self.config.sector;
        let parent = ctx.parent;
        let assignment = ctx.assignment;
        let matched = |f: usize| assignment.contains(&Some(f));
        let mut c_neg = 0.0;
        match &ni.method {
            NiMethod::Grid(g) => {
                let grid = parent.grid.as_deref()?;
                let pose = match ni.evaluate_on {
                    NiState::Posterior => *ctx.robot,
                    NiState::Prior => parent.state.robot(),
                };
                for (f, info) in parent.features.iter().enumerate() {
                    let (mean, cov) = self.marginal(ctx, f)?;
                    let feature = Gaussian2::new_unchecked(
                        naps_geometry::Vec2::new(mean[3], mean[4]),
                        Mat2::new(cov[(3, 3)], cov[(3, 4)], cov[(4, 3)], cov[(4, 4)]),
                    );
                    let detections = info.detections + u32::from(matched(f));
                    let s_hat = grid.weighted_scan_count_with_scan(&feature, self.ni_gate, &pose, sector);
                    let v = grid_visibility(detections, s_hat, ni.prior_visibility, g.prior_scans);
                    let term = grid_feature_term(s_hat, detections, v, g.confirm_detections, ni.min_miss_probability);
                    c_neg += term - info.grid_term;
                    grid_terms.push(term);
                }
            }
            method => {
                for (f, info) in parent.features.iter().enumerate() {
                    if matched(f) {
                        continue;
                    }
                    if let Some(b) = bounds {
                        if b.certainly_out_of_view(f, &ctx.frame, sector) {
                            continue;
                        }
                        // With the exact posterior mean, only the spread is bounded.
                        if let (NiState::Posterior, Some(v)) = (ni.evaluate_on, ctx.view.as_deref_mut()) {
                            let rho = ctx.robot.to_local(&v.feature_mean(f).ok()?);
                            if b.certainly_out_of_view_at(f, &rho, &ctx.frame, sector) {
                                continue;
                            }
                        }
                    }
                    let (mean, cov) = self.marginal(ctx, f)?;
                    let rel = relative_gaussian(&mean, &cov);
                    let p = match method {
                        NiMethod::MonteCarlo(mc) => mc.probability(&rel, sector),
                        NiMethod::Exact(ex) => {
                            if sector.ellipse_meets(&rel, EXACT_FAR_LEVEL) {
                                ex.probability(&rel, sector)
                            } else {
                                0.0
                            }
                        }
                        NiMethod::Grid(_) => 0.0,
                    };
                    if sector.contains_local(&rel.mean) {
                        unseen_in_view.push(f);
                    }
                    if p > 0.0 {
                        c_neg += ln_miss(info.visibility, p, ni.min_miss_probability);
                    }
                }
            }
        }
        Some(c_neg)
    }

    /// Minimum score, rank, Bhattacharyya against higher-ranked survivors, cap.
    fn prune(&self, mut plans: Vec<ChildPlan>, diag: &mut Diagnostics) -> Vec<ChildPlan> {
        let before = plans.len();
        plans.retain(|p| p.rank >= self.config.min_score);
        diag.min_score_prunes += (before - plans.len()) as u64;
        // Stable: ties keep the generation order (parent rank, then assignment
        // order). Sort the ranks, not the (large) plans.
        let mut order: Vec<(f64, usize)> = plans.iter().enumerate().map(|(i, p)| (p.rank, i)).collect();
        order.sort_by(|a, b| b.0.total_cmp(&a.0));
        let n_plans = plans.len();
        let mut slots: Vec<Option<ChildPlan>> = plans.into_iter().map(Some).collect();
        let plans = order.into_iter().filter_map(|(_, i)| slots[i].take());
        let cap = self.config.max_hypotheses;
        let threshold = self.config.bhattacharyya_threshold;
        // BC ≤ exp(−⅛·ΔᵀΣ̄⁻¹Δ) (the determinant term of D_B is ≥ 0), so a
        // pair whose Mahalanobis term exceeds 8·ln(1/χ_B) cannot be similar.
        let far = 8.0 * (1.0 / threshold).ln() * (1.0 + 1e-9);
        let mut kept: Vec<(ChildPlan, Result<f64, GeometryError>)> = Vec::with_capacity(cap.min(n_plans));
        let mut iter = plans;
        for plan in iter.by_ref() {
            let mut similar = false;
            let mut own_log_det = None;
            for (k, k_log_det) in &kept {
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
            kept.push((plan, ld));
            if kept.len() == cap {
                break;
            }
        }
        diag.cap_prunes += iter.count() as u64;
        kept.into_iter().map(|(p, _)| p).collect()
    }

    /// Builds a surviving child from (a copy of) its parent.
    fn materialise(&self, mut h: Hypothesis, plan: ChildPlan, scan: &Scan, step: u32) -> Result<Hypothesis, TreeError> {
        let cfg = &self.config;
        let ni = &cfg.negative_info;
        if let Some(ji) = &plan.ji {
            h.state.update(ji)?;
        }
        let per_scan = !matches!(ni.method, NiMethod::Grid(_));
        let track_visibility = per_scan && cfg.scorer.uses_negative_information();
        let mut associations = Vec::with_capacity(plan.assignment.len());
        for (j, a) in plan.assignment.iter().enumerate() {
            match *a {
                Some(f) => {
                    let info = &mut h.features[f];
                    info.detections += 1;
                    if track_visibility {
                        info.visibility = self.filter.update(info.visibility, true);
                    }
                    associations.push(Association::Matched(f));
                }
                None => {
                    let idx = h.state.augment(&scan.measurements[j], &cfg.measurement_noise)?;
                    h.features.push(FeatureInfo {
                        origin: FeatureOrigin::Created { step, measurement: j },
                        visibility: ni.prior_visibility,
                        detections: 1,
                        grid_term: 0.0,
                    });
                    associations.push(Association::New(idx));
                }
            }
        }
        if track_visibility {
            for &f in &plan.unseen_in_view {
                let info = &mut h.features[f];
                info.visibility = self.filter.update(info.visibility, false);
            }
        }
        if let (NiMethod::Grid(g), Some(grid)) = (&ni.method, h.grid.as_mut()) {
            let pose = h.state.robot();
            Arc::make_mut(grid).record_scan(&pose, &cfg.sector);
            for (info, term) in h.features.iter_mut().zip(&plan.grid_terms) {
                info.grid_term = *term;
            }
            // Features created this step start from their current term.
            let n_old = plan.grid_terms.len();
            for f in n_old..h.features.len() {
                let (mean, cov) = (h.state.feature(f)?, h.state.feature_cov(f)?);
                let s_hat = grid.weighted_scan_count(&Gaussian2::new_unchecked(mean, cov), self.ni_gate);
                let d = h.features[f].detections;
                let v = grid_visibility(d, s_hat, ni.prior_visibility, g.prior_scans);
                h.features[f].grid_term = grid_feature_term(s_hat, d, v, g.confirm_detections, ni.min_miss_probability);
            }
        }
        h.total = h.total.plus(&plan.terms);
        h.last = plan.terms;
        h.rank_score = plan.rank;
        if !associations.is_empty() {
            h.push_history(step, associations.into_boxed_slice());
        }
        Ok(h)
    }
}

/// Depth-first enumeration of joint assignments: measurement `j` takes each
/// unused compatible feature in index order, then the star.
fn enumerate(
    candidates: &[Vec<(usize, PredictedMeasurement)>],
    j: usize,
    current: &mut Vec<Option<usize>>,
    out: &mut Vec<Box<[Option<usize>]>>,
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

fn check_finite(what: &'static str, values: &[f64]) -> Result<(), TreeError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(TreeError::NonFinite { what, value }),
        None => Ok(()),
    }
}
