//! One mission: the simulated world, the robot's control loop, the tree.
//!
//! The loop of docs/MODEL.md, one iteration per step:
//!
//! 1. **Control** from the maximum-likelihood hypothesis: aim at the step's
//!    goal (the survey waypoint of this step, or the target's position in
//!    the ML map), turn `φ` clamped to the maximum turn, advance `δ` clamped
//!    to the maximum step (the seek step while seeking): `u = (δcosφ, δsinφ, φ)`.
//! 2. **Truth** moves by `u + w`, `w ~ N(0, Q(u))` (`Q` per step or per
//!    metre and per turn: [`naps_scenario::RobotConfig::odometry_cov`]).
//! 3. **Scan**: the footprint is `k` sweeps of the sector along the step
//!    ([`naps_geometry::Footprint::along_step`], `k = 1`: the end pose);
//!    every true feature in it is detected with probability `v` — once per
//!    measurement — and measured from the last sweep that saw it, with
//!    range–bearing noise; clutter (if any) is added in the end-of-step
//!    sector; detections are reported by sweep, then by bearing.
//! 4. **Tree step** with `u`, `Q(u)` and the scan.
//! 5. **Phase**: the survey ends after its last waypoint (or, for
//!    `greedy_if_see_target`, as soon as the ML hypothesis matches a
//!    detection to the target); seeking ends when the ML hypothesis puts the
//!    robot within the arrival radius of the target, or after the seek budget.
//!    With `mission.approach = "compass8"` the seek phase first steers to the
//!    world's approach point (the ML target plus its offset) until the ML
//!    robot is within the arrival radius of it, then to the target; those
//!    steps count against the same budget.
//!
//! Success: the true robot within `success_radius` of the true target.
//!
//! [`Flight`] is that loop one step at a time — the simulator ([`fly`]), the
//! benches and a replay of recorded data drive the same code. [`fly_live`]
//! flies it as [`fly`] does and also records every live hypothesis per step
//! (for `naps mission --html`, `naps_plot::replay`); [`fly`] records none of it.
//!
//! ## Paired draws
//!
//! Every random draw comes from a per-purpose stream of the mission seed, and
//! each step consumes a *fixed* number of draws from each stream (3 odometry
//! normals; one detection uniform and two noise normals per true feature,
//! whether it is in view or not; a Poisson count and its clutter points). So
//! two scorers flown on the same seed meet the same noise at the same step,
//! even though their trajectories differ: their outcomes are paired.

mod judge;
mod lineage;
mod live;
mod navigator;
pub use navigator::{Navigator, Single, StepFailure};
mod particles;

pub use lineage::{LostBy, TrueLost, fly_lineage};
pub use live::{Evidence, FeatureEstimate, LiveHypothesis, LiveStep, LiveTrace, fly_live};
pub use particles::{ParticleDiagnostics, Particles};

use crate::estimator::Estimator;
use crate::tree_config::Prepared;
use judge::Judgement;
use naps_geometry::sensor::observe;
use naps_geometry::{Footprint, Mat3, Pose2, RangeBearing, Vec2, wrap_angle};
use naps_hypotheses::{Association, Diagnostics, HypothesisTree, Scan, ScoreTerms, StepReport};
use naps_scenario::rng::{MissionSeed, Purpose, poisson, standard_normal, uniform01};
use naps_scenario::{GreedyTrigger, Plan, World, sample_world};
use serde::Serialize;

/// How a mission ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ending {
    /// The ML hypothesis put the robot at the target.
    Arrived,
    /// The seek budget ran out.
    Budget,
    /// The tree died (every surviving child failed numerically).
    Extinct,
}

/// The outcome of one mission under one scorer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionRecord {
    /// Mission index within its run.
    pub mission: u64,
    /// The estimator (the tree's scorer, or a baseline).
    pub scorer: Estimator,
    /// The true robot ended within the success radius of the true target.
    pub success: bool,
    /// Final distance from the true robot to the true target, metres.
    pub final_distance: f64,
    /// Steps flown in all.
    pub steps: u32,
    /// Steps flown while seeking.
    pub seek_steps: u32,
    /// How the mission ended.
    pub ending: Ending,
    /// Most hypotheses alive at once.
    pub max_hypotheses: usize,
    /// Hypotheses alive at the end.
    pub final_hypotheses: usize,
    /// Whether a hypothesis with the true association history was alive at the end.
    pub true_hypothesis_survived: bool,
    /// Its rank (0 = ML) if it survived.
    pub true_hypothesis_rank: Option<usize>,
    /// Rank of the best hypothesis that never matched a detection to a
    /// feature it did not come from (new features allowed), if any survived.
    /// Softer than the true history, which a single gate rejection of a true
    /// pairing (5 % per detection at the 95 % gate) rules out.
    pub consistent_hypothesis_rank: Option<usize>,
    /// Summed score terms of the final ML hypothesis.
    pub ml_terms: ScoreTerms,
    /// Detections seen in all.
    pub detections: u32,
    /// Detections seen while surveying (before the seek phase).
    pub survey_detections: u32,
    /// Detections seen while seeking the target.
    pub seek_detections: u32,
    /// Steps flown while surveying.
    pub survey_steps: u32,
    /// Survey steps with at least one detection: a blind survey shows here.
    pub survey_steps_seeing: u32,
    /// The tree's counters over the whole mission.
    pub diagnostics: Diagnostics,
}

/// One step of a recorded mission, for replay.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TraceStep {
    /// Step number (1-based).
    pub step: u32,
    /// True pose after the move.
    pub true_pose: Pose2,
    /// ML estimate after the update.
    pub ml_pose: Pose2,
    /// Its covariance, row-major 3×3.
    pub ml_cov: [f64; 9],
    /// Detections: measurement, world position seen from the true pose, true source (`None` = clutter).
    pub detections: Vec<TraceDetection>,
    /// Whether the robot was seeking during this step.
    pub seeking: bool,
    /// Hypotheses alive after the step.
    pub hypotheses: usize,
    /// What the ML hypothesis associated each detection with (`matched` to
    /// a feature index of its map, or `new`).
    pub ml_associations: Vec<Association>,
    /// Rank of the hypothesis with the true association history, if alive.
    pub true_rank: Option<usize>,
    /// Rank of the best hypothesis whose history is consistent with the
    /// truth so far (no detection matched to a feature it did not come from;
    /// new features allowed), if one is alive: `Some(0)` when the ML is.
    pub consistent_rank: Option<usize>,
    /// `mission.plan = "active"`: the planner's decision made before this step, if it made one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decision: Option<crate::planner::Decision>,
}

/// One detection of a trace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceDetection {
    /// The measurement.
    pub z: RangeBearing,
    /// Where it points, from the true pose.
    pub world: [f64; 2],
    /// The true feature that caused it (`None` = clutter).
    pub source: Option<usize>,
}

/// A final hypothesis of a trace.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TraceHypothesis {
    /// Rank (0 = ML).
    pub rank: usize,
    /// Robot pose estimate.
    pub pose: Pose2,
    /// Its covariance, row-major 3×3.
    pub cov: [f64; 9],
    /// Ranking score.
    pub score: f64,
    /// Score terms.
    pub terms: ScoreTerms,
    /// Whether its association history is the true one.
    pub is_true: bool,
}

/// A full replay of one mission.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trace {
    /// The outcome.
    pub record: MissionRecord,
    /// The world flown.
    pub world: TraceWorld,
    /// Every step.
    pub steps: Vec<TraceStep>,
    /// The hypotheses alive at the end, best first.
    pub final_hypotheses: Vec<TraceHypothesis>,
}

/// The world of a trace (serialisable).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TraceWorld {
    /// A-priori means.
    pub prior_means: Vec<[f64; 2]>,
    /// True features.
    pub true_features: Vec<[f64; 2]>,
    /// Target index.
    pub target: usize,
    /// True start.
    pub true_start: Pose2,
    /// Believed start.
    pub nominal_start: Pose2,
    /// Survey waypoints.
    pub survey: Vec<[f64; 2]>,
}

fn mat3_row_major(m: &Mat3) -> [f64; 9] {
    let mut out = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            out[3 * i + j] = m[(i, j)];
        }
    }
    out
}

/// The noise streams of one mission.
struct Streams {
    odometry: rand_pcg::Pcg64,
    detection: rand_pcg::Pcg64,
    noise: rand_pcg::Pcg64,
    clutter: rand_pcg::Pcg64,
}

/// The sensor simulation: what the true robot at `pose` (end of the step)
/// detects over `footprint`; returns the scan and each detection's true source.
fn simulate_scan(
    prep: &Prepared,
    world: &World,
    pose: &Pose2,
    footprint: &Footprint,
    streams: &mut Streams,
) -> (Scan, Vec<Option<usize>>) {
    let cfg = &prep.config;
    let sector = footprint.sector();
    let sigma_r = cfg.sensor.sigma_range;
    let per_metre = cfg.sensor.sigma_range_per_metre;
    let sigma_b = cfg.sensor.sigma_bearing_deg.to_radians();
    let last = footprint.apexes().len() - 1;
    let mut found: Vec<(usize, RangeBearing, Option<usize>)> = Vec::new();
    for (k, f) in world.true_features.iter().enumerate() {
        // Fixed draws per feature and step, whether in view or not (pairing).
        let u = uniform01(&mut streams.detection);
        let nr = standard_normal(&mut streams.noise);
        let nb = standard_normal(&mut streams.noise);
        if u >= cfg.world.visibility {
            continue;
        }
        let Some(sweep) = footprint.sweep_containing(&pose.to_local(f)) else { continue };
        // One sector at the robot: the end pose itself (k = 1 keeps its former bytes).
        let z = if footprint.as_single().is_some() {
            observe(pose, f)
        } else {
            observe(&pose.compose(&footprint.mount(sweep)), f)
        };
        let sr = if per_metre == 0.0 { sigma_r } else { sigma_r.hypot(per_metre * z.range) };
        let z = RangeBearing::new((z.range + sr * nr).abs(), wrap_angle(z.bearing + sigma_b * nb));
        found.push((sweep, z, Some(k)));
    }
    if cfg.world.clutter_rate > 0.0 {
        let count = poisson(&mut streams.clutter, cfg.world.clutter_rate);
        for _ in 0..count {
            // Uniform over the end-of-step sector's area: r = R·√u₁, b uniform in [−α, α].
            let r = sector.range() * uniform01(&mut streams.clutter).sqrt();
            let b = sector.half_angle() * (2.0 * uniform01(&mut streams.clutter) - 1.0);
            found.push((last, RangeBearing::new(r, b), None));
        }
    }
    found.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.bearing.total_cmp(&b.1.bearing)).then(a.1.range.total_cmp(&b.1.range)));
    let sources = found.iter().map(|(_, _, s)| *s).collect();
    let measurements = found.iter().map(|(_, z, _)| *z).collect();
    let scan = if footprint.as_single().is_some() {
        Scan::new(measurements)
    } else {
        Scan::swept(measurements, *footprint, found.iter().map(|(s, _, _)| *s).collect())
    };
    (scan, sources)
}

/// What one step of a [`Flight`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightStep {
    /// The step number (1-based).
    pub step: u32,
    /// The commanded displacement `u` (from the ML hypothesis).
    pub control: Pose2,
    /// Its odometry covariance `Q(u)` (m², m², rad²).
    pub odometry_cov: Mat3,
    /// The true pose after the move.
    pub true_pose: Pose2,
    /// The measurement given to the tree.
    pub scan: Scan,
    /// The true source of each detection (`None` = clutter).
    pub sources: Vec<Option<usize>>,
    /// Whether the robot was seeking during this step.
    pub seeking: bool,
    /// What the tree did (`None` for a single-hypothesis baseline).
    pub report: Option<StepReport>,
    /// `mission.plan = "active"`: the planner's decision made before this step, if it made one.
    pub decision: Option<crate::planner::Decision>,
}

/// One mission in flight, advanced a step at a time by [`Flight::step`]:
/// the loop of the module docs, owned by the caller.
pub struct Flight<'a> {
    prep: &'a Prepared,
    world: &'a World,
    seed: MissionSeed,
    scorer: Estimator,
    nav: Navigator,
    streams: Streams,
    truth_pose: Pose2,
    truth: Vec<(u32, Vec<Option<usize>>)>,
    seeking: bool,
    /// The approach point still to pass, relative to the target (`None`: head for the target).
    approach: Option<Vec2>,
    survey_index: usize,
    seek_steps: u32,
    max_h: usize,
    survey_detections: u32,
    seek_detections: u32,
    survey_steps: u32,
    survey_steps_seeing: u32,
    ending: Option<Ending>,
    step: u32,
    /// `mission.plan = "active"`: the planner while exploring (`crate::planner`).
    explorer: Option<crate::planner::Explorer>,
}

impl<'a> Flight<'a> {
    /// A mission on `world` flown by `estimator` (a tree scorer or a
    /// baseline), before its first step.
    ///
    /// # Errors
    /// [`crate::ExperimentError`] when the estimator cannot be built.
    pub fn new(
        prep: &'a Prepared,
        world: &'a World,
        seed: &MissionSeed,
        estimator: impl Into<Estimator>,
    ) -> Result<Self, crate::ExperimentError> {
        let scorer = estimator.into();
        let nav = Navigator::new(prep, scorer, world, seed)?;
        let explorer = match (prep.config.mission.plan, nav.tree()) {
            (Plan::Active, Some(_)) => Some(crate::planner::Explorer::new(crate::planner::Planner::new(prep)?)),
            (Plan::Active, None) => {
                return Err(crate::ExperimentError::Unsupported {
                    what: "mission.plan = \"active\" with a single-hypothesis estimator",
                    why: "the planner plans on the tree's hypotheses: use the scorers pos, naps or ums",
                });
            }
            _ => None,
        };
        Ok(Flight {
            prep,
            world,
            seed: *seed,
            scorer,
            nav,
            streams: Streams {
                odometry: seed.stream(Purpose::Odometry),
                detection: seed.stream(Purpose::Detection),
                noise: seed.stream(Purpose::MeasurementNoise),
                clutter: seed.stream(Purpose::Clutter),
            },
            truth_pose: world.true_start,
            truth: Vec::new(),
            seeking: matches!(prep.config.mission.plan, Plan::DirectGreedy),
            approach: world.approach.map(|a| a.offset()),
            survey_index: 0,
            seek_steps: 0,
            max_h: 1,
            survey_detections: 0,
            seek_detections: 0,
            survey_steps: 0,
            survey_steps_seeing: 0,
            ending: None,
            step: 0,
            explorer,
        })
    }

    /// The tree, when a tree scorer flies (`None` for a baseline).
    pub fn tree(&self) -> Option<&HypothesisTree> {
        self.nav.tree()
    }

    /// The true robot pose.
    pub fn true_pose(&self) -> Pose2 {
        self.truth_pose
    }

    /// The active planner's state (`mission.plan = "active"`), else `None`.
    pub fn explorer(&self) -> Option<&crate::planner::Explorer> {
        self.explorer.as_ref()
    }

    /// How the mission ended, once it has.
    pub fn ending(&self) -> Option<Ending> {
        self.ending
    }

    /// Rank (0 = ML) of the hypothesis with the true association history so
    /// far, if one is alive.
    pub fn true_rank(&self) -> Option<usize> {
        self.nav.rank_where(&self.truth, Judgement::Exact)
    }

    /// Rank (0 = ML) of the best hypothesis whose history is consistent
    /// with the truth so far, if one is alive.
    fn consistent_rank(&self) -> Option<usize> {
        self.nav.rank_where(&self.truth, Judgement::Consistent)
    }

    /// The particle filter's resampling and weight-spread counters so far
    /// (`None` for the tree and the single-hypothesis estimators).
    pub fn particle_diagnostics(&self) -> Option<ParticleDiagnostics> {
        self.nav.particle_diagnostics()
    }

    /// One step; `None` once the mission has ended (arrival, budget, or an
    /// extinct tree).
    ///
    /// # Errors
    /// [`crate::ExperimentError`] for a tree failure other than extinction.
    pub fn step(&mut self) -> Result<Option<FlightStep>, crate::ExperimentError> {
        if self.ending.is_some() {
            return Ok(None);
        }
        let cfg = &self.prep.config;
        // 1. Control from the ML hypothesis.
        let (ml_pose, _) = self.nav.robot();
        let seeking = self.seeking;
        let (goal, max_step) = if seeking {
            let Some(mut t) = self.nav.feature_position(self.world.target) else {
                self.ending = Some(Ending::Budget);
                return Ok(None);
            };
            // `mission.approach = "compass8"`: first the approach point, then the target.
            if let Some(offset) = self.approach {
                if (t + offset - ml_pose.position()).norm() <= cfg.mission.arrive_radius {
                    self.approach = None;
                } else {
                    t += offset;
                }
            }
            if self.approach.is_none() && (t - ml_pose.position()).norm() <= cfg.mission.arrive_radius {
                self.ending = Some(Ending::Arrived);
                return Ok(None);
            }
            if self.seek_steps as usize >= cfg.mission.seek_max_steps {
                self.ending = Some(Ending::Budget);
                return Ok(None);
            }
            self.seek_steps += 1;
            (t, cfg.mission.seek_max_step)
        } else if let (Some(explorer), Some(tree)) = (self.explorer.as_mut(), self.nav.tree()) {
            match explorer.next(tree, &ml_pose, self.world.target, &self.world.survey, self.step + 1) {
                crate::planner::Next::Goal { goal, max_step } => (goal, max_step),
                crate::planner::Next::Seek => {
                    self.seeking = true;
                    return self.step();
                }
            }
        } else {
            (self.world.survey[self.survey_index], cfg.robot.max_step)
        };
        let u = ml_pose.steer_toward(&goal, cfg.robot.max_turn(), max_step);
        let advance = u.x.hypot(u.y);
        let q = cfg.robot.odometry_cov(u.theta, advance);
        // 2. Truth moves by u + w.
        let odometry = &mut self.streams.odometry;
        let w = [
            q[(0, 0)].sqrt() * standard_normal(odometry),
            q[(1, 1)].sqrt() * standard_normal(odometry),
            q[(2, 2)].sqrt() * standard_normal(odometry),
        ];
        self.truth_pose = self.truth_pose.compose(&Pose2::new(u.x + w[0], u.y + w[1], u.theta + w[2]));
        self.step += 1;
        let step = self.step;
        // 3. Scan over the swept footprint.
        let footprint = Footprint::along_step(self.prep.sector, advance, cfg.sensor.sweeps);
        let (scan, sources) = simulate_scan(self.prep, self.world, &self.truth_pose, &footprint, &mut self.streams);
        let seen = scan.measurements.len() as u32;
        if seeking {
            self.seek_detections += seen;
        } else {
            self.survey_detections += seen;
            self.survey_steps += 1;
            self.survey_steps_seeing += u32::from(seen > 0);
        }
        // 4. Estimator step.
        let report = match self.nav.step(step, &u, &q, &scan) {
            Ok(report) => report,
            Err(StepFailure::Extinct) => {
                self.ending = Some(Ending::Extinct);
                return Ok(None);
            }
            Err(StepFailure::Error(e)) => return Err(e),
        };
        if !scan.measurements.is_empty() {
            self.truth.push((step, sources.clone()));
        }
        self.max_h = self.max_h.max(self.nav.len());
        // 5. Phase (the active plan's exploring ends in its planner).
        if !self.seeking && self.explorer.is_none() {
            let target = self.world.target;
            let greedy = matches!(cfg.mission.plan, Plan::GreedyIfSeeTarget);
            let trigger = greedy
                && match cfg.mission.greedy_trigger {
                    GreedyTrigger::Matched => {
                        self.nav.associations_at(step).is_some_and(|a| a.contains(&Association::Matched(target)))
                    }
                    GreedyTrigger::Belief => self.nav.sure(cfg.mission.greedy_belief),
                };
            self.survey_index += 1;
            if self.survey_index >= self.world.survey.len() || trigger {
                self.seeking = true;
            }
        }
        Ok(Some(FlightStep {
            step,
            control: u,
            odometry_cov: q,
            true_pose: self.truth_pose,
            scan,
            sources,
            seeking,
            report,
            decision: self.explorer.as_ref().and_then(|e| e.last_decision()).filter(|d| d.step == step).cloned(),
        }))
    }

    /// The outcome (call after [`Flight::step`] returned `None`; before, it
    /// is the outcome as if the mission ended now, its ending `Budget`).
    pub fn record(&self) -> MissionRecord {
        let cfg = &self.prep.config;
        let target = self.world.target;
        let final_distance = (self.truth_pose.position() - self.world.true_features[target]).norm();
        let true_rank = self.true_rank();
        MissionRecord {
            mission: self.seed.mission,
            scorer: self.scorer,
            success: final_distance <= cfg.mission.success_radius,
            final_distance,
            steps: self.step,
            seek_steps: self.seek_steps,
            ending: self.ending.unwrap_or(Ending::Budget),
            max_hypotheses: self.max_h,
            final_hypotheses: self.nav.len(),
            true_hypothesis_survived: true_rank.is_some(),
            true_hypothesis_rank: true_rank,
            consistent_hypothesis_rank: self.consistent_rank(),
            ml_terms: self.nav.ml_terms(),
            detections: self.survey_detections + self.seek_detections,
            survey_detections: self.survey_detections,
            seek_detections: self.seek_detections,
            survey_steps: self.survey_steps,
            survey_steps_seeing: self.survey_steps_seeing,
            diagnostics: self.nav.diagnostics(),
        }
    }

    /// The trace of the mission flown on `world`, its outcome `record` and its steps.
    fn trace(&self, world: &World, record: MissionRecord, steps: Vec<TraceStep>) -> Trace {
        Trace {
            record,
            world: TraceWorld {
                prior_means: world.prior_map.iter().map(|g| [g.mean[0], g.mean[1]]).collect(),
                true_features: world.true_features.iter().map(|f| [f[0], f[1]]).collect(),
                target: world.target,
                true_start: world.true_start,
                nominal_start: world.nominal_start,
                survey: world.survey.iter().map(|p| [p[0], p[1]]).collect(),
            },
            steps,
            final_hypotheses: self.nav.final_hypotheses(&self.truth, self.prep.config.estimator.match_weight),
        }
    }

    /// The trace entry of the step just flown.
    fn trace_step(&self, s: &FlightStep) -> TraceStep {
        let (ml_pose, ml_cov) = self.nav.robot();
        let footprint = s.scan.footprint;
        TraceStep {
            step: s.step,
            true_pose: s.true_pose,
            ml_pose,
            ml_cov: mat3_row_major(&ml_cov),
            detections: s
                .scan
                .measurements
                .iter()
                .zip(&s.sources)
                .enumerate()
                .map(|(j, (z, src))| {
                    let sensor = match (footprint, s.scan.sweeps.get(j)) {
                        (Some(f), Some(&i)) => s.true_pose.compose(&f.mount(i)),
                        _ => s.true_pose,
                    };
                    let p = naps_geometry::sensor::inverse_observe(&sensor, z);
                    TraceDetection { z: *z, world: [p[0], p[1]], source: *src }
                })
                .collect(),
            seeking: s.seeking,
            hypotheses: self.nav.len(),
            ml_associations: self.nav.associations_at(s.step).map(<[Association]>::to_vec).unwrap_or_default(),
            true_rank: self.true_rank(),
            consistent_rank: self.consistent_rank(),
            decision: s.decision.clone(),
        }
    }
}

/// Flies one mission on `world` with `scorer`; `trace` asks for a replay.
///
/// # Errors
/// [`crate::ExperimentError`] when the tree cannot be built (a config that
/// passed validation should never do this).
pub fn fly(
    prep: &Prepared,
    world: &World,
    seed: &MissionSeed,
    scorer: impl Into<Estimator>,
    trace: bool,
) -> Result<(MissionRecord, Option<Trace>), crate::ExperimentError> {
    let mut flight = Flight::new(prep, world, seed, scorer)?;
    let mut steps_trace = Vec::new();
    while let Some(s) = flight.step()? {
        if trace {
            steps_trace.push(flight.trace_step(&s));
        }
    }
    let record = flight.record();
    let trace = trace.then(|| flight.trace(world, record.clone(), steps_trace));
    Ok((record, trace))
}

/// Samples the world of mission `seed` and flies it with every scorer in
/// `scorers` (paired: the same world and noise for each).
///
/// # Errors
/// As [`fly`].
pub fn fly_paired(
    prep: &Prepared,
    seed: &MissionSeed,
    scorers: &[Estimator],
) -> Result<Vec<MissionRecord>, crate::ExperimentError> {
    let world = sample_world(&prep.config, seed);
    scorers.iter().map(|&s| fly(prep, &world, seed, s, false).map(|(r, _)| r)).collect()
}
