//! Every live hypothesis at every step, for a replay ([`fly_live`]).
//!
//! A [`Trace`] keeps, per step, what the ML hypothesis did; a replay that
//! lets a user click any hypothesis needs all of them: pose and covariance,
//! rank and score, the step's and the cumulative score terms, whether its
//! history is the true one, its associations of the step, its map, and the
//! per-feature terms of its negative information
//! ([`naps_hypotheses::HypothesisTree::explain_negative`]). That costs a copy
//! of the tree per step and one `P_f` per unmatched feature and hypothesis,
//! so it is gathered only here: [`super::fly`] and a run do none of it.
//!
//! A single-hypothesis filter (nn, jcbb) records its one estimate; a
//! particle filter its best particle (the particle count is in
//! [`LiveStep::alive`]).

use super::judge::{Judgement, judge_hypothesis};
use super::lineage::{TrueLost, why_lost};
use super::{Flight, FlightStep, MissionRecord, Trace, mat3_row_major};
use crate::estimator::Estimator;
use crate::tree_config::Prepared;
use naps_geometry::{Footprint, Gaussian2, Pose2};
use naps_hypotheses::{Association, FeatureEvidence, FeatureOrigin, Hypothesis, ScoreTerms, StepAssociations};
use naps_scenario::World;
use naps_scenario::rng::MissionSeed;

/// One estimate of a feature in a hypothesis' map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureEstimate {
    /// Where it came from.
    pub origin: FeatureOrigin,
    /// Its position and covariance (world frame, m and m²).
    pub gaussian: Gaussian2,
}

/// The negative information of one hypothesis at one step, feature by feature.
#[derive(Debug, Clone, PartialEq)]
pub enum Evidence {
    /// The terms of `C_neg,t` (features with `P_f > 0`), summing to `last.negative`.
    Terms(Vec<FeatureEvidence>),
    /// Why there are none to show (POS, the grid method, a baseline …).
    Unavailable(String),
}

/// One live hypothesis after a step.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveHypothesis {
    /// Rank (0 = ML).
    pub rank: usize,
    /// Rank of its parent at the previous step (the first step's: 0, the
    /// root; `None` for a single filter or a particle).
    pub parent: Option<usize>,
    /// Robot pose estimate.
    pub pose: Pose2,
    /// Its covariance, row-major 3×3 (a particle: the weighted spread of
    /// the cloud about the best particle).
    pub cov: [f64; 9],
    /// The score it is ranked by (the tree: `rank_score`; a single filter:
    /// `−ΣD + λ·ΣN_f`; a particle: the logarithm of its normalised weight).
    pub score: f64,
    /// This step's score terms.
    pub last: ScoreTerms,
    /// The cumulative score terms.
    pub total: ScoreTerms,
    /// Whether its association history is the true one.
    pub is_true: bool,
    /// What it associated each detection of the step with (empty: no detections).
    pub associations: Vec<Association>,
    /// Its map, by feature index.
    pub features: Vec<FeatureEstimate>,
    /// Its negative information of the step, feature by feature.
    pub evidence: Evidence,
}

/// Every live hypothesis after one step.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveStep {
    /// The step (1-based).
    pub step: u32,
    /// The area sensed during the step, in the robot's end-of-step frame.
    pub footprint: Footprint,
    /// Per detection of the step, the sweep of `footprint` that took it.
    pub detection_sweeps: Vec<usize>,
    /// Estimates alive: the tree's hypotheses, 1 for a single filter, the particles.
    pub alive: usize,
    /// The estimates recorded, best first: every hypothesis of a tree, the
    /// one state of a single filter, the best particle.
    pub hypotheses: Vec<LiveHypothesis>,
    /// A particle filter's every particle after the step (pose, normalised
    /// weight), by particle index; empty for the other estimators.
    pub particles: Vec<(Pose2, f64)>,
}

/// A trace with every live hypothesis of every step ([`fly_live`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LiveTrace {
    /// The trace of [`super::fly`], the same value.
    pub trace: Trace,
    /// Per step of `trace.steps`, every live hypothesis.
    pub live: Vec<LiveStep>,
    /// The a-priori map the mission started from (means and covariances).
    pub prior_map: Vec<Gaussian2>,
    /// Why the tree lost the true association history, at the step it did
    /// (`None`: it survived, or the estimator is not a tree).
    pub true_lost: Option<TrueLost>,
}

/// Flies one mission as [`super::fly`] does (the same record and trace) and
/// records every live hypothesis at every step.
///
/// # Errors
/// As [`super::fly`].
pub fn fly_live(
    prep: &Prepared,
    world: &World,
    seed: &MissionSeed,
    estimator: impl Into<Estimator>,
) -> Result<(MissionRecord, LiveTrace), crate::ExperimentError> {
    let mut flight = Flight::new(prep, world, seed, estimator)?;
    let mut steps = Vec::new();
    let mut live = Vec::new();
    // The tree before its first step: the parent of the first step's hypotheses.
    let previous = flight.tree().map(|t| t.hypotheses().to_vec()).unwrap_or_default();
    let mut recorder = Recorder { previous, previous_total: ScoreTerms::default() };
    let mut true_lost = None;
    loop {
        // While the true history lives, the tree before the step, to tell why it is lost.
        let before = match (&true_lost, flight.nav.rank_where(&flight.truth, Judgement::Exact)) {
            (None, Some(_)) => flight.tree().cloned(),
            _ => None,
        };
        let Some(s) = flight.step()? else { break };
        if let Some(before) = &before
            && flight.nav.rank_where(&flight.truth, Judgement::Exact).is_none()
        {
            true_lost = Some(why_lost(before, &s, &flight.truth, Judgement::Exact));
        }
        steps.push(flight.trace_step(&s));
        live.push(recorder.record(&flight, &s));
    }
    let record = flight.record();
    let trace = flight.trace(world, record.clone(), steps);
    Ok((record, LiveTrace { trace, live, prior_map: world.prior_map.clone(), true_lost }))
}

/// What a step's record needs of the step before.
struct Recorder {
    /// The tree's hypotheses after the previous step (they keep its history
    /// nodes alive, so a child's parent is found by identity).
    previous: Vec<Hypothesis>,
    /// A single filter's or the best particle's cumulative terms after the previous step.
    previous_total: ScoreTerms,
}

/// The newest node of a hypothesis' history (`None`: no detection yet).
fn head(h: &Hypothesis) -> Option<&StepAssociations> {
    h.history().next()
}

fn same(a: Option<&StepAssociations>, b: Option<&StepAssociations>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => std::ptr::eq(a, b),
        (None, None) => true,
        _ => false,
    }
}

fn difference(a: &ScoreTerms, b: &ScoreTerms) -> ScoreTerms {
    ScoreTerms {
        mahalanobis: a.mahalanobis - b.mahalanobis,
        matches: a.matches.saturating_sub(b.matches),
        negative: a.negative - b.negative,
    }
}

impl Recorder {
    fn record(&mut self, flight: &Flight<'_>, s: &FlightStep) -> LiveStep {
        let truth = &flight.truth;
        let match_weight = flight.prep.config.estimator.match_weight;
        let hypotheses = match flight.nav.tree() {
            Some(tree) => {
                let measured = !s.scan.measurements.is_empty();
                let live = tree
                    .hypotheses()
                    .iter()
                    .enumerate()
                    .map(|(rank, h)| {
                        // A child's history is its parent's with this step's
                        // node in front when the step had detections, and the
                        // parent's itself when it had none (one child each).
                        let parent_head = if measured { h.history().nth(1) } else { head(h) };
                        let parent = self.previous.iter().position(|p| same(head(p), parent_head));
                        let features = (0..h.state().n_features())
                            .filter_map(|f| {
                                let g = Gaussian2::new_unchecked(
                                    h.state().feature(f).ok()?,
                                    h.state().feature_cov(f).ok()?,
                                );
                                Some(FeatureEstimate { origin: h.features()[f].origin, gaussian: g })
                            })
                            .collect();
                        let evidence = match tree.explain_negative(rank, &s.scan) {
                            Ok(terms) => Evidence::Terms(terms),
                            Err(e) => Evidence::Unavailable(e.to_string()),
                        };
                        LiveHypothesis {
                            rank,
                            parent,
                            pose: h.robot(),
                            cov: mat3_row_major(&h.robot_cov()),
                            score: h.rank_score(),
                            last: *h.last(),
                            total: *h.total(),
                            is_true: judge_hypothesis(h, truth, Judgement::Exact),
                            associations: h.associations_at(s.step).map(<[Association]>::to_vec).unwrap_or_default(),
                            features,
                            evidence,
                        }
                    })
                    .collect();
                self.previous = tree.hypotheses().to_vec();
                live
            }
            None => {
                let (pose, cov) = flight.nav.robot();
                let (map, score) = flight.nav.single_estimate(match_weight).unwrap_or_default();
                let total = flight.nav.ml_terms();
                let last = difference(&total, &self.previous_total);
                self.previous_total = total;
                let why = match flight.scorer {
                    Estimator::Pf | Estimator::PfNaps => {
                        "a particle filter: its negative information is in the particles' weights, not explained per feature"
                    }
                    _ => "a single-hypothesis filter scores no negative information",
                };
                vec![LiveHypothesis {
                    rank: 0,
                    parent: None,
                    pose,
                    cov: mat3_row_major(&cov),
                    score,
                    last,
                    total,
                    is_true: flight.nav.rank_where(truth, Judgement::Exact) == Some(0),
                    associations: flight.nav.associations_at(s.step).map(<[Association]>::to_vec).unwrap_or_default(),
                    features: map.into_iter().map(|(origin, gaussian)| FeatureEstimate { origin, gaussian }).collect(),
                    evidence: Evidence::Unavailable(format!("{}: {why}", flight.scorer)),
                }]
            }
        };
        let footprint = s.scan.footprint.unwrap_or_else(|| Footprint::single(flight.prep.sector));
        let last = footprint.apexes().len() - 1;
        let detection_sweeps =
            (0..s.scan.measurements.len()).map(|j| s.scan.sweeps.get(j).copied().unwrap_or(last)).collect();
        let particles = flight.nav.particle_cloud();
        LiveStep { step: s.step, footprint, detection_sweeps, alive: flight.nav.len(), hypotheses, particles }
    }
}
