//! The step of the tree: predict, branch, score, prune, materialise.

mod bounds;
mod branch;
mod counterfactual;
mod explain;
mod kbest;
mod lazy;
mod ni;
mod prune;

pub use counterfactual::Pruning;
pub use explain::{ExplainError, FeatureEvidence};

use crate::TreeError;
use crate::config::{MatchCount, MatchReward, NiMethod, NiState, TreeConfig, Unmatched};
use crate::diagnostics::{Diagnostics, StepReport};
use crate::hypothesis::{Association, FeatureInfo, FeatureOrigin, Hypothesis, ScoreTerms};
use bounds::{ChildFrame, ParentBounds};
use naps_ekf::{JointInnovation, SlamState};
use naps_geometry::{Footprint, Gaussian2, Mat3, Pose2, RangeBearing, chi2_quantile};
use naps_negative_info::grid::ScanGrid;
use naps_negative_info::visibility::{TwoStateVisibility, VisibilityFilter, VisibilityModel};
use ni::NiChild;
use std::sync::Arc;

/// The detections of one measurement and the area it sensed. A feature in
/// the footprint that is *not* here is the negative information: the
/// absence is the data.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scan {
    /// The measurements, in the order the sensor reported them.
    pub measurements: Vec<RangeBearing>,
    /// The area sensed during the measurement, in the robot's end-of-step
    /// frame; `None`: the configured sector at the robot (one sweep).
    pub footprint: Option<Footprint>,
    /// Per measurement, the sweep of `footprint` that took it (its range and
    /// bearing are from that sweep's apex); empty: the last sweep for all.
    pub sweeps: Vec<usize>,
}

impl Scan {
    /// Measurements of the configured sector at the robot.
    pub fn new(measurements: Vec<RangeBearing>) -> Self {
        Scan { measurements, footprint: None, sweeps: Vec::new() }
    }

    /// Measurements over a swept footprint, `sweeps[j]` the sweep of measurement `j`.
    pub fn swept(measurements: Vec<RangeBearing>, footprint: Footprint, sweeps: Vec<usize>) -> Self {
        Scan { measurements, footprint: Some(footprint), sweeps }
    }

    /// The sweep that took measurement `j`.
    #[inline]
    fn sweep_of(&self, j: usize) -> usize {
        let last = self.footprint.map_or(0, |f| f.apexes().len() - 1);
        self.sweeps.get(j).copied().unwrap_or(last)
    }

    /// The sensor mount of measurement `j`.
    #[inline]
    fn mount(&self, j: usize) -> Pose2 {
        self.footprint.map_or(Pose2::identity(), |f| f.mount(self.sweep_of(j)))
    }

    /// The measurements grouped by the sweep that took them, sweeps in order.
    fn sweep_groups(&self) -> Vec<(usize, Vec<usize>)> {
        let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
        for j in 0..self.measurements.len() {
            let s = self.sweep_of(j);
            match groups.iter_mut().find(|(g, _)| *g == s) {
                Some((_, js)) => js.push(j),
                None => groups.push((s, vec![j])),
            }
        }
        groups.sort_by_key(|(g, _)| *g);
        groups
    }

    /// Checks the sweep indices against the footprint.
    fn check(&self) -> Result<(), TreeError> {
        let n = self.footprint.map_or(1, |f| f.apexes().len());
        if !(self.sweeps.is_empty() || self.sweeps.len() == self.measurements.len()) {
            return Err(TreeError::Config {
                field: "scan.sweeps",
                value: self.sweeps.len() as f64,
                rule: "must be empty or one sweep index per measurement",
            });
        }
        match self.sweeps.iter().find(|&&s| s >= n) {
            Some(&s) => Err(TreeError::Config {
                field: "scan.sweeps",
                value: s as f64,
                rule: "must index a sweep of the scan's footprint",
            }),
            None => Ok(()),
        }
    }
}

/// A child before it exists: everything needed to score and prune it, and
/// to build it if it survives.
struct ChildPlan {
    parent: usize,
    /// Per measurement: the feature it is matched to, or `None` (star).
    assignment: Box<[Option<usize>]>,
    ji: Option<JointInnovation>,
    terms: ScoreTerms,
    /// The ranking score; while `pending`, its bound with `C_neg = 0`.
    rank: f64,
    /// While `pending`: a lower bound of the rank (every NI term at its floor).
    lower: f64,
    /// The NI term is not computed yet (`tree/lazy.rs`).
    pending: bool,
    robot: Pose2,
    robot_cov: Mat3,
    /// Unmatched features predicted in view (their visibility filter sees y = 0).
    unseen_in_view: Vec<usize>,
    /// Grid method: the new NI term of each existing feature.
    grid_terms: Vec<f64>,
    /// Per measurement, whether its star adds no feature
    /// ([`crate::NewFeatureRule::IfIncompatible`]); empty: every star adds one.
    star_is_clutter: Box<[bool]>,
}

/// The multi-hypothesis tree (see the crate docs).
#[derive(Debug, Clone)]
pub struct HypothesisTree {
    config: TreeConfig,
    hypotheses: Vec<Hypothesis>,
    step: u32,
    ic_gate: f64,
    jc_gates: Vec<f64>,
    ni_gate: f64,
    filter: VisibilityModel,
    diagnostics: Diagnostics,
    /// For each live hypothesis, the index of its parent among the previous
    /// step's hypotheses ([`HypothesisTree::parents`]).
    parents: Vec<usize>,
    /// Compute every child's NI term at once (the reference the lazy
    /// pruning is tested against: [`HypothesisTree::eager_negative_information`]).
    eager_ni: bool,
}

impl HypothesisTree {
    /// A tree with one root hypothesis: the robot `N(robot, robot_cov)` and
    /// the a-priori map, uncorrelated.
    ///
    /// # Errors
    /// [`TreeError::Config`] for inconsistent settings, [`TreeError::Ekf`]
    /// for non-finite inputs or a robot or feature covariance that is not
    /// symmetric positive semi-definite (`naps_ekf::SlamState::new`),
    /// [`TreeError::NegativeInfo`] when the scan grid cannot be built,
    /// [`TreeError::Geometry`] for a measurement noise that breaks
    /// `MeasurementNoise::validate`.
    pub fn new(config: TreeConfig, robot: Pose2, robot_cov: &Mat3, prior_map: &[Gaussian2]) -> Result<Self, TreeError> {
        if config.max_hypotheses == 0 {
            return Err(TreeError::Config { field: "max_hypotheses", value: 0.0, rule: "must be >= 1" });
        }
        if config.max_assignments == 0 {
            return Err(TreeError::Config { field: "max_assignments", value: 0.0, rule: "must be >= 1" });
        }
        naps_geometry::MeasurementNoise { r: config.measurement_noise, range_per_metre: config.range_noise_per_metre }
            .validate()?;
        let ic_gate = chi2_quantile(2, config.gate_probability)?;
        let ni_gate = chi2_quantile(2, config.negative_info.ellipse_probability)?;
        let filter = match config.negative_info.two_state {
            None => VisibilityModel::Iir(VisibilityFilter::new(config.negative_info.iir_gain)?),
            Some(t) => {
                let t = TwoStateVisibility::new(t.after_detection, t.after_miss, t.start)?;
                VisibilityModel::TwoState(t)
            }
        };
        let mut state = SlamState::new(robot, robot_cov)?;
        let v_ap = filter.start(config.negative_info.prior_visibility);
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
            parents: vec![0],
            eager_ni: false,
        })
    }

    /// The same tree, computing every child's NI term before the pruning
    /// instead of only those that can survive it (same results, slower; for
    /// the test that proves it: `tests/it/lazy_ni.rs`).
    #[doc(hidden)]
    pub fn eager_negative_information(mut self) -> Self {
        self.eager_ni = true;
        self
    }

    /// The lineage of the last step: entry `i` is the index, among the
    /// hypotheses before that step, of the parent of `hypotheses()[i]`
    /// (before the first step, the root's own index, `[0]`). After a failed
    /// step the tree keeps its hypotheses, each its own parent. With it a
    /// caller can follow each hypothesis back through the steps: which
    /// lineages survive, and for how long (`examples/covariance_options.rs`
    /// in naps-experiment measures what sharing a parent's covariance could
    /// save with it).
    #[inline]
    pub fn parents(&self) -> &[usize] {
        &self.parents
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

    /// The ML hypothesis' share of the belief, `beliefs()[0]`, without the vector.
    pub fn ml_belief(&self) -> f64 {
        let best = self.hypotheses[0].rank_score;
        1.0 / self.hypotheses.iter().map(|h| (h.rank_score - best).exp()).sum::<f64>()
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
        scan.check()?;
        let mut diag = Diagnostics::default();
        let step = self.step + 1;
        // 1. Predict, in place (inputs are checked, so this cannot fail).
        // On an error below, the tree keeps the predicted hypotheses (never
        // an empty tree) and the step does not count.
        let mut parents = std::mem::take(&mut self.hypotheses);
        if let Err(e) = parents.iter_mut().try_for_each(|p| p.state.predict(control, odometry_cov)) {
            self.keep(parents);
            return Err(e.into());
        }
        // If every survivor failed to materialise, the tree keeps the predicted ML.
        let fallback = parents[0].clone();
        // 2–3. Branch and score (room for a few children per parent: the
        // plans are large, and growing the vector moves them all).
        let mut plans = Vec::with_capacity(parents.len() * (1 + 2 * scan.measurements.len()));
        let groups = scan.sweep_groups();
        let mut bounds = Vec::with_capacity(parents.len());
        for pi in 0..parents.len() {
            match self.branch(pi, &parents[pi], scan, &groups, &mut plans, &mut diag) {
                Ok(b) => bounds.push(b),
                Err(e) => {
                    self.keep(parents);
                    return Err(e);
                }
            }
        }
        // 4. Prune (a child whose NI term was deferred is scored only if the pruning reaches it).
        let footprint = scan.footprint.unwrap_or_else(|| Footprint::single(self.config.sector));
        let late = prune::Deferred { parents: &parents, bounds: &bounds, footprint: &footprint };
        let kept = self.prune(plans, &late, &mut diag);
        let children = diag.children as usize;
        // Materialise the survivors in rank order; a parent's last surviving
        // child takes the parent instead of a copy.
        let mut remaining = vec![0usize; parents.len()];
        for plan in &kept {
            remaining[plan.parent] += 1;
        }
        let mut parents: Vec<Option<Hypothesis>> = parents.into_iter().map(Some).collect();
        let mut next = Vec::with_capacity(kept.len());
        let mut lineage = Vec::with_capacity(kept.len());
        for plan in kept {
            remaining[plan.parent] -= 1;
            let pi = plan.parent;
            // The last surviving child of a parent takes it and is updated in
            // place; the others are built updated, in one pass (bit for bit
            // the same: naps_ekf::SlamState::updated_copy).
            let built = if remaining[pi] == 0 {
                parents[pi].take().map(|p| take_for_child(p, &plan))
            } else {
                parents[pi].as_ref().map(|p| copy_for_child(p, &plan))
            };
            let Some(built) = built else { continue };
            match built.and_then(|h| self.materialise(h, plan, scan, step)) {
                Ok(h) => {
                    next.push(h);
                    lineage.push(pi);
                }
                Err(_) => diag.update_failures += 1,
            }
        }
        self.diagnostics.accumulate(&diag);
        if next.is_empty() {
            self.hypotheses = vec![fallback];
            self.parents = vec![0];
            return Err(TreeError::Extinct { step });
        }
        self.hypotheses = next;
        self.parents = lineage;
        self.step = step;
        Ok(StepReport { step, children, survivors: self.hypotheses.len(), diagnostics: diag })
    }

    /// After a failed step: the (predicted) hypotheses stay, each its own parent.
    fn keep(&mut self, hypotheses: Vec<Hypothesis>) {
        self.parents = (0..hypotheses.len()).collect();
        self.hypotheses = hypotheses;
    }

    /// Whether a match of feature `f` of `parent` earns the reward `λ` (`N_f` counts it).
    fn rewarded(&self, parent: &Hypothesis, f: usize) -> bool {
        let cfg = &self.config;
        let info = &parent.features[f];
        let counted = match cfg.match_count {
            MatchCount::APriori => matches!(info.origin, FeatureOrigin::Prior(_)),
            MatchCount::All => true,
        };
        // Per feature: only a feature's first match is rewarded (a
        // created feature comes with the detection that made it).
        let first = match info.origin {
            FeatureOrigin::Prior(_) => info.detections == 0,
            FeatureOrigin::Created { .. } => info.detections <= 1,
        };
        counted && (cfg.match_reward == MatchReward::PerMatch || first)
    }

    /// Scores one joint assignment without building the child. With
    /// `ni_floor` (a lower bound of the child's `C_neg`, `tree/lazy.rs`) the
    /// NI term is left pending when both bounds of the rank are finite.
    #[allow(clippy::too_many_arguments)]
    fn plan_child(
        &self,
        pi: usize,
        parent: &Hypothesis,
        assignment: Box<[Option<usize>]>,
        ji: Option<JointInnovation>,
        bounds: Option<&ParentBounds>,
        footprint: &Footprint,
        ni_floor: Option<f64>,
        star_is_clutter: &[bool],
    ) -> Option<ChildPlan> {
        let cfg = &self.config;
        let d = ji.as_ref().map_or(0.0, |j| cfg.distance.apply(j.mahalanobis_sq()));
        let matches = assignment.iter().flatten().filter(|&&f| self.rewarded(parent, f)).count() as u32;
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
        if let Some(floor) = ni_floor {
            let bound = |negative: f64| {
                let terms = ScoreTerms { mahalanobis: d, matches, negative };
                cfg.scorer.rank(&parent.total.plus(&terms), &terms, cfg.match_weight)
            };
            let (rank, lower) = (bound(0.0), bound(floor));
            // Both finite: so is the rank with any C_neg in [floor, 0].
            if rank.is_finite() && lower.is_finite() && d.is_finite() {
                let terms = ScoreTerms { mahalanobis: d, matches, negative: 0.0 };
                return Some(ChildPlan {
                    parent: pi,
                    assignment,
                    ji,
                    terms,
                    rank,
                    lower,
                    pending: true,
                    robot,
                    robot_cov,
                    unseen_in_view,
                    grid_terms,
                    star_is_clutter: star_is_clutter.into(),
                });
            }
        }
        let negative = if cfg.scorer.uses_negative_information() {
            let frame = self.child_frame(parent, ji.as_ref(), &robot, &robot_cov);
            let mut ctx =
                NiChild { parent, view: view.as_mut(), assignment: &assignment, robot: &robot, frame, footprint };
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
        Some(ChildPlan {
            parent: pi,
            assignment,
            ji,
            terms,
            rank,
            lower: rank,
            pending: false,
            robot,
            robot_cov,
            unseen_in_view,
            grid_terms,
            star_is_clutter: star_is_clutter.into(),
        })
    }

    /// The robot frame a child's NI term is evaluated in (posterior or prior).
    fn child_frame(&self, parent: &Hypothesis, ji: Option<&JointInnovation>, robot: &Pose2, cov: &Mat3) -> ChildFrame {
        match (self.config.negative_info.evaluate_on, ji) {
            (NiState::Posterior, Some(j)) => ChildFrame::new(robot, cov, j.mahalanobis_sq().max(0.0).sqrt()),
            _ => ChildFrame::new(&parent.state.robot(), &parent.state.robot_cov(), 0.0),
        }
    }

    /// Builds a surviving child from its parent (or a copy of it) with the
    /// plan's EKF update already applied.
    fn materialise(&self, mut h: Hypothesis, plan: ChildPlan, scan: &Scan, step: u32) -> Result<Hypothesis, TreeError> {
        let cfg = &self.config;
        let ni = &cfg.negative_info;
        let per_scan = matches!(ni.method, NiMethod::PerScan(_));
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
                None if cfg.unmatched == Unmatched::Clutter || plan.star_is_clutter.get(j) == Some(&true) => {
                    associations.push(Association::Clutter)
                }
                None => {
                    let z = &scan.measurements[j];
                    let idx = h.state.augment_mounted(z, &cfg.noise_at(z.range), &scan.mount(j))?;
                    h.features.push(FeatureInfo {
                        origin: FeatureOrigin::Created { step, measurement: j },
                        visibility: self.filter.start(ni.prior_visibility),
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
        if let (NiMethod::Grid(_), Some(grid)) = (&ni.method, h.grid.as_mut()) {
            let pose = h.state.robot();
            let footprint = scan.footprint.unwrap_or_else(|| Footprint::single(cfg.sector));
            Arc::make_mut(grid).record_swept(&pose, &footprint);
            for (info, term) in h.features.iter_mut().zip(&plan.grid_terms) {
                info.grid_term = *term;
            }
            // Features created this step start from their current term.
            let n_old = plan.grid_terms.len();
            for f in n_old..h.features.len() {
                let feature = Gaussian2::new_unchecked(h.state.feature(f)?, h.state.feature_cov(f)?);
                h.features[f].grid_term = ni::grid_term_of(self, grid, &feature, &h.features[f]);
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

/// `parent` itself for its last surviving child `plan`, with the plan's EKF
/// update applied in place.
fn take_for_child(mut parent: Hypothesis, plan: &ChildPlan) -> Result<Hypothesis, TreeError> {
    if let Some(ji) = &plan.ji {
        parent.state.update(ji)?;
    }
    Ok(parent)
}

/// A copy of `parent` for the child `plan`, with the plan's EKF update
/// applied as it is copied, and room in the feature list for the features
/// the child adds (a plain clone has none, and the first `push` would move
/// the list).
fn copy_for_child(parent: &Hypothesis, plan: &ChildPlan) -> Result<Hypothesis, TreeError> {
    let new_features = plan.assignment.iter().filter(|a| a.is_none()).count();
    let mut features = Vec::with_capacity(parent.features.len() + new_features);
    features.extend_from_slice(&parent.features);
    let state = match &plan.ji {
        Some(ji) => parent.state.updated_copy(ji)?,
        None => parent.state.clone(),
    };
    Ok(Hypothesis {
        state,
        features,
        total: parent.total,
        last: parent.last,
        rank_score: parent.rank_score,
        history: parent.history.clone(),
        grid: parent.grid.clone(),
    })
}

fn check_finite(what: &'static str, values: &[f64]) -> Result<(), TreeError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(TreeError::NonFinite { what, value }),
        None => Ok(()),
    }
}
