//! The active planner of `mission.plan = "active"` (docs/MODEL.md, "active planning"; thesis
//! §5.2.2, beyond its chapter 4).
//!
//! Every `planner.replan_every` exploring steps the robot chooses one of a few candidate legs
//! of `planner.leg_steps` steps: a turn by each of `planner.headings_deg` from the ML heading
//! then straight on, "toward the ML target", and "resume the survey". For each leg it predicts,
//! for every pair `(h*, h)` of the best live hypotheses, the **expected score gap**
//! `G_{h|h*}` that the tree's own scorer would add in favour of `h*` if `h*` were true, over
//! both predicted detections and predicted misses, with the scorer's own `P_f` (the tree's
//! per-scan method over the swept footprint), `v̂`, `λ` and `D` ([`gap`]). The value of a leg is
//! the expected posterior mass of the true **decision region**
//!
//! `P̂(a) = Σ_{h*} b_{h*} · Σ_{h ∈ R(h*)} w_h / Σ_h w_h`,  `w_h = b_h·exp(−G_{h|h*}(a))`,
//!
//! where `R(h*)` holds the hypotheses that put the target within `d_s`
//! (`mission.success_radius`) of where `h*` puts it, relative to the robot: they drive the robot
//! to the same place. The robot flies the best leg, and seeks once the belief puts the target within `d_s` of the ML's estimate
//! with probability `planner.stop_threshold` (each hypothesis' relative target Gaussian
//! integrated over that disc: [`Belief::region_mass`]), or once the exploring budget is spent.
//! `planner.objective = "pos"` removes every miss term and changes nothing else.
//!
//! The planner reads only a [`Belief`] (made from the tree) and a [`PlannerInput`] (the target's
//! index, the survey's remaining waypoints, the steps explored): neither can hold the world, so
//! the planner cannot see the truth (`tests/it/planner.rs` checks it by flying worlds that differ
//! only in the truth). [`reference`] is the slow reference it is validated against: it steps
//! clones of the tree on the scans each hypothesis predicts.

mod belief;
mod explore;
mod gap;
pub mod reference;

pub use belief::{Belief, FeatureView, HypothesisView, disc_probability};
pub use explore::{Explorer, Next};
use gap::pair_gap;
pub use gap::{Gap, Scene, SceneFeature};

use crate::tree_config::Prepared;
use naps_geometry::{Footprint, Mat3, Pose2, Sector, Vec2, wrap_angle};
use naps_hypotheses::{DistanceScale, MatchCount, NiMethod, SharedProbability, TreeConfig};
use naps_scenario::{PlannerConfig, PlannerObjective, RobotConfig, field_bounds};
use serde::Serialize;

/// A candidate leg.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Leg {
    /// The next waypoints of the scripted survey.
    Survey,
    /// Straight at the ML target.
    Target,
    /// Turn by `offset_deg` from the ML heading at the decision, then hold that heading.
    Heading {
        /// Degrees, counter-clockwise.
        offset_deg: f64,
        /// The world heading held, radians.
        heading: f64,
    },
}

/// What the planner may know besides the tree. It has no world in it, by construction.
#[derive(Debug, Clone, Copy)]
pub struct PlannerInput<'a> {
    /// The index of the target in the a-priori map (the mission's designation).
    pub target: usize,
    /// The survey's waypoints not yet flown.
    pub survey: &'a [Vec2],
    /// Exploring steps flown so far.
    pub explore_steps: usize,
}

/// One candidate leg's evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// The leg.
    pub leg: Leg,
    /// The ML positions the leg is predicted to pass, after each step.
    pub path: Vec<[f64; 2]>,
    /// `P̂(a)` under the planner's objective.
    pub value: f64,
    /// `P̂(a)` with detections and misses (the `naps` objective).
    pub value_naps: f64,
    /// `P̂(a)` with detections only (the `pos` objective).
    pub value_pos: f64,
    /// The detection part of the expected gap between hypotheses of different regions,
    /// `Σ_{h*} b_{h*} Σ_{h ∉ R(h*)} b_h·G^det_{h|h*}`, nats.
    pub detection: f64,
    /// Its miss part, `Σ_{h*} b_{h*} Σ_{h ∉ R(h*)} b_h·G^miss_{h|h*}`, nats.
    pub miss: f64,
}

/// Why the robot stopped exploring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SeekReason {
    /// The ML target's decision region reached `planner.stop_threshold`.
    Threshold,
    /// `planner.max_explore_steps` were flown (or no leg could be flown).
    Budget,
}

/// One decision of the planner.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Decision {
    /// The step about to be flown (1-based).
    pub step: u32,
    /// The ML robot position the candidate legs start from.
    pub origin: [f64; 2],
    /// `P̂₀`, the belief of the ML target's decision region.
    pub region_mass: f64,
    /// Hypotheses in the objective (`M`).
    pub hypotheses: usize,
    /// The candidates evaluated (none when the robot seeks).
    pub candidates: Vec<Candidate>,
    /// The chosen candidate's index (`None` when the robot seeks before evaluating any).
    pub chosen: Option<usize>,
    /// Why the robot seeks now, if it does.
    pub seek: Option<SeekReason>,
}

impl Decision {
    /// The chosen candidate's leg, if any.
    pub fn leg(&self) -> Option<Leg> {
        self.chosen.and_then(|i| self.candidates.get(i)).map(|c| c.leg)
    }
}

/// The planner: its settings and the tree's scoring model (never the world).
#[derive(Clone)]
pub struct Planner {
    settings: PlannerConfig,
    robot: RobotConfig,
    sector: Sector,
    sweeps: usize,
    region_radius: f64,
    /// Candidate poses stay in the mission region shrunk by the sensor range.
    bounds: (Vec2, Vec2),
    model: ScoreModel,
}

/// The tree scorer's terms the gaps use.
#[derive(Clone)]
pub(crate) struct ScoreModel {
    pub(crate) method: SharedProbability,
    pub(crate) match_weight: f64,
    pub(crate) count_created: bool,
    pub(crate) distance: DistanceScale,
    pub(crate) min_miss: f64,
    /// `χ²₂` gate of the pairing of predicted features (the tree's individual gate).
    pub(crate) gate: f64,
}

impl ScoreModel {
    fn new(tree: &TreeConfig) -> Result<Self, crate::ExperimentError> {
        let NiMethod::PerScan(method) = &tree.negative_info.method else {
            return Err(crate::ExperimentError::Unsupported {
                what: "mission.plan = \"active\" with negative_info.method = \"grid\"",
                why: "the planner predicts P_f with a per-scan method: use \"monte_carlo\" or \"exact\"",
            });
        };
        let gate = naps_geometry::chi2_quantile(2, tree.gate_probability).map_err(naps_hypotheses::TreeError::from)?;
        Ok(ScoreModel {
            method: method.clone(),
            match_weight: tree.match_weight,
            count_created: tree.match_count == MatchCount::All,
            distance: tree.distance,
            min_miss: tree.negative_info.min_miss_probability,
            gate,
        })
    }
}

impl std::fmt::Debug for Planner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Planner").field("settings", &self.settings).finish_non_exhaustive()
    }
}

impl Planner {
    /// The planner of `prep` (its `[planner]`, robot and sensor settings, and the scoring
    /// model of the tree its scorers build).
    ///
    /// # Errors
    /// [`crate::ExperimentError::Unsupported`] for the grid NI method.
    pub fn new(prep: &Prepared) -> Result<Self, crate::ExperimentError> {
        let cfg = &prep.config;
        let (lo, hi) = field_bounds(cfg);
        let r = cfg.sensor.range;
        let bounds = (Vec2::new(lo[0] + r, lo[1] + r), Vec2::new(hi[0] - r, hi[1] - r));
        Ok(Planner {
            settings: cfg.planner.clone(),
            robot: cfg.robot.clone(),
            sector: prep.sector,
            sweeps: cfg.sensor.sweeps,
            region_radius: cfg.mission.success_radius,
            bounds,
            model: ScoreModel::new(&prep.tree_config(naps_hypotheses::Scorer::Naps))?,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &PlannerConfig {
        &self.settings
    }

    /// The decision-region radius `d_s`.
    pub fn region_radius(&self) -> f64 {
        self.region_radius
    }

    /// The belief the planner plans on, from the tree.
    pub fn belief(&self, tree: &naps_hypotheses::HypothesisTree, target: usize) -> Belief {
        Belief::from_tree(tree, target, self.settings.max_hypotheses, self.settings.mass_cover)
    }

    /// The decision at step `step` (the step about to be flown) from the tree.
    pub fn decide(&self, tree: &naps_hypotheses::HypothesisTree, input: &PlannerInput<'_>, step: u32) -> Decision {
        self.decide_on(&self.belief(tree, input.target), input, step)
    }

    /// The decision from a belief (the planner's whole view of the mission).
    pub fn decide_on(&self, belief: &Belief, input: &PlannerInput<'_>, step: u32) -> Decision {
        let region_mass = belief.region_mass(self.region_radius, &*self.model.method);
        let mut decision = Decision {
            step,
            origin: belief.ml_pose().map_or([0.0, 0.0], |p| [p.x, p.y]),
            region_mass,
            hypotheses: belief.hypotheses.len(),
            candidates: Vec::new(),
            chosen: None,
            seek: None,
        };
        if input.explore_steps >= self.settings.max_explore_steps {
            decision.seek = Some(SeekReason::Budget);
            return decision;
        }
        if region_mass >= self.settings.stop_threshold {
            decision.seek = Some(SeekReason::Threshold);
            return decision;
        }
        let Some(ml) = belief.ml_pose() else {
            decision.seek = Some(SeekReason::Budget);
            return decision;
        };
        let regions = regions(belief, self.region_radius);
        for leg in self.legs(belief, input, &ml) {
            let controls = self.controls(&leg, belief, input, &ml);
            if controls.is_empty() {
                continue;
            }
            let path = ml_path(&ml, &controls);
            if matches!(leg, Leg::Heading { .. }) && !path.iter().all(|p| self.inside(p)) {
                continue;
            }
            decision.candidates.push(self.evaluate(belief, &regions, leg, &controls, path));
        }
        // The first best wins: survey, then target, then the headings in order (so a belief
        // no leg can inform flies the survey, and the plan nests `standard`).
        let mut best: Option<(usize, f64)> = None;
        for (i, c) in decision.candidates.iter().enumerate() {
            if best.is_none_or(|(_, v)| c.value > v + 1e-12) {
                best = Some((i, c.value));
            }
        }
        decision.chosen = best.map(|(i, _)| i);
        if decision.chosen.is_none() {
            decision.seek = Some(SeekReason::Budget);
        }
        decision
    }

    fn inside(&self, p: &[f64; 2]) -> bool {
        let (lo, hi) = &self.bounds;
        (lo[0]..=hi[0]).contains(&p[0]) && (lo[1]..=hi[1]).contains(&p[1])
    }

    /// The candidate legs, in tie-break order.
    fn legs(&self, belief: &Belief, input: &PlannerInput<'_>, ml: &Pose2) -> Vec<Leg> {
        let mut legs = Vec::with_capacity(self.settings.headings_deg.len() + 2);
        if !input.survey.is_empty() {
            legs.push(Leg::Survey);
        }
        // Toward the ML target, unless the leg would reach it (exploring does not arrive).
        let reach = self.settings.step_length * self.settings.leg_steps as f64;
        if belief.hypotheses.first().is_some_and(|h| h.target.is_some_and(|t| (t - ml.position()).norm() > reach)) {
            legs.push(Leg::Target);
        }
        for &d in &self.settings.headings_deg {
            legs.push(Leg::Heading { offset_deg: d, heading: wrap_angle(ml.theta + d.to_radians()) });
        }
        legs
    }

    /// The goal of step `k` (0-based) of `leg`, steered from the ML pose `pose`.
    pub(crate) fn goal(
        &self,
        leg: &Leg,
        target: Option<Vec2>,
        survey: &[Vec2],
        k: usize,
        pose: &Pose2,
    ) -> Option<(Vec2, f64)> {
        match leg {
            Leg::Survey => survey.get(k).map(|w| (*w, self.robot.max_step)),
            Leg::Target => target.map(|t| (t, self.settings.step_length)),
            Leg::Heading { heading, .. } => {
                let l = self.settings.step_length;
                Some((pose.position() + Vec2::new(l * heading.cos(), l * heading.sin()), l))
            }
        }
    }

    /// The controls of `leg` over the horizon, steered from the ML pose as the flight steers.
    fn controls(&self, leg: &Leg, belief: &Belief, input: &PlannerInput<'_>, ml: &Pose2) -> Vec<Pose2> {
        let target = belief.hypotheses.first().and_then(|h| h.target);
        let mut pose = *ml;
        let mut out = Vec::with_capacity(self.settings.leg_steps);
        for k in 0..self.settings.leg_steps {
            let Some((goal, max_step)) = self.goal(leg, target, input.survey, k, &pose) else { break };
            let u = pose.steer_toward(&goal, self.robot.max_turn(), max_step);
            pose = pose.compose(&u);
            out.push(u);
        }
        out
    }

    /// The scene every hypothesis predicts after each control, then the objective.
    fn evaluate(
        &self,
        belief: &Belief,
        regions: &[Vec<bool>],
        leg: Leg,
        controls: &[Pose2],
        path: Vec<[f64; 2]>,
    ) -> Candidate {
        let scenes: Vec<Vec<Scene>> = belief.hypotheses.iter().map(|h| self.scenes(h, controls)).collect();
        let n = belief.hypotheses.len();
        // gaps[s][h]: G_{h|s}, detection and miss parts, summed over the leg.
        let mut gaps = vec![vec![Gap::default(); n]; n];
        for (s, row) in gaps.iter_mut().enumerate() {
            for (h, g) in row.iter_mut().enumerate() {
                if s == h {
                    continue;
                }
                for (a, b) in scenes[s].iter().zip(&scenes[h]) {
                    let step = pair_gap(a, b, &self.model);
                    g.detection += step.detection;
                    g.miss += step.miss;
                }
            }
        }
        let b: Vec<f64> = belief.hypotheses.iter().map(|h| h.belief).collect();
        let value_with = |nu: f64| region_value(&b, regions, &gaps, nu);
        let (mut detection, mut miss) = (0.0, 0.0);
        for s in 0..n {
            for h in 0..n {
                if !regions[s][h] {
                    detection += b[s] * b[h] * gaps[s][h].detection;
                    miss += b[s] * b[h] * gaps[s][h].miss;
                }
            }
        }
        let value_naps = value_with(1.0);
        let value_pos = value_with(0.0);
        let value = match self.settings.objective {
            PlannerObjective::Naps => value_naps,
            PlannerObjective::Pos => value_pos,
        };
        Candidate { leg, path, value, value_naps, value_pos, detection, miss }
    }

    /// What `h` predicts in the footprint after each control of the leg.
    pub(crate) fn scenes(&self, h: &HypothesisView, controls: &[Pose2]) -> Vec<Scene> {
        let mut pose = h.pose;
        let mut p_rr = h.pose_cov;
        let mut a = Mat3::identity();
        let mut out = Vec::with_capacity(controls.len());
        for u in controls {
            let (j1, j2) = pose.compose_jacobians(u);
            let advance = u.x.hypot(u.y);
            let q = self.robot.odometry_cov(u.theta, advance);
            pose = pose.compose(u);
            p_rr = j1 * p_rr * j1.transpose() + j2 * q * j2.transpose();
            p_rr = 0.5 * (p_rr + p_rr.transpose());
            a = j1 * a;
            let footprint = Footprint::along_step(self.sector, advance, self.sweeps);
            out.push(gap::scene(&pose, &p_rr, &a, &h.features, &footprint, &self.model));
        }
        out
    }

    /// The scoring model (for the reference planner).
    pub(crate) fn model(&self) -> &ScoreModel {
        &self.model
    }

    /// The robot settings (for the reference planner).
    pub(crate) fn robot(&self) -> &RobotConfig {
        &self.robot
    }

    /// The sonar (for the reference planner).
    pub(crate) fn footprint(&self, advance: f64) -> Footprint {
        Footprint::along_step(self.sector, advance, self.sweeps)
    }

    /// The controls of every candidate leg of a decision (for the reference planner).
    pub fn candidate_controls(
        &self,
        belief: &Belief,
        input: &PlannerInput<'_>,
        decision: &Decision,
    ) -> Vec<Vec<Pose2>> {
        let Some(ml) = belief.ml_pose() else { return Vec::new() };
        decision.candidates.iter().map(|c| self.controls(&c.leg, belief, input, &ml)).collect()
    }
}

/// `regions[s][h]`: `h` puts the target within `radius` of where `s` does (robot-relative).
pub(crate) fn regions(belief: &Belief, radius: f64) -> Vec<Vec<bool>> {
    let t: Vec<Option<Vec2>> = belief.hypotheses.iter().map(HypothesisView::target_relative).collect();
    t.iter()
        .enumerate()
        .map(|(s, ts)| {
            t.iter()
                .enumerate()
                .map(|(h, th)| s == h || matches!((ts, th), (Some(a), Some(b)) if (a - b).norm() <= radius))
                .collect()
        })
        .collect()
}

/// `P̂ = Σ_s b_s Σ_{h∈R(s)} w_h / Σ_h w_h`, `w_h = b_h·exp(−G_{h|s})`, miss terms weighted `nu`.
fn region_value(b: &[f64], regions: &[Vec<bool>], gaps: &[Vec<Gap>], nu: f64) -> f64 {
    let n = b.len();
    let mut total = 0.0;
    for s in 0..n {
        // Shift by the smallest exponent so the largest weight is exp(0).
        let g: Vec<f64> = (0..n).map(|h| gaps[s][h].detection + nu * gaps[s][h].miss).collect();
        let lo = g.iter().copied().fold(f64::INFINITY, f64::min);
        let (mut inside, mut all) = (0.0, 0.0);
        for h in 0..n {
            let w = b[h] * (-(g[h] - lo)).exp();
            all += w;
            if regions[s][h] {
                inside += w;
            }
        }
        if all > 0.0 {
            total += b[s] * inside / all;
        }
    }
    total
}

/// The ML positions after each control.
fn ml_path(ml: &Pose2, controls: &[Pose2]) -> Vec<[f64; 2]> {
    let mut pose = *ml;
    controls
        .iter()
        .map(|u| {
            pose = pose.compose(u);
            [pose.x, pose.y]
        })
        .collect()
}
