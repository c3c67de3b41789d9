//! The estimator inside a [`super::Flight`]: what the control loop asks of
//! it (the ML robot pose, the target's position in the ML map, what the ML
//! associated this step) and the association history the truth is judged
//! against — one seam, whichever [`Estimator`] flies. The judging itself is
//! `judge.rs`, shared with the particle filter's histories.

use super::judge::{Judgement, Truth, judge, judge_hypothesis};
use super::particles::Particles;
use super::{TraceHypothesis, mat3_row_major};
use crate::estimator::Estimator;
use crate::tree_config::Prepared;
use naps_baselines::{Baseline, BaselineError, Measurement, Method};
use naps_ekf::SlamState;
use naps_geometry::{Gaussian2, Mat3, Pose2, Vec2};
use naps_hypotheses::{
    Association, Diagnostics, DistanceScale, FeatureOrigin, HypothesisTree, MatchCount, Scan, ScoreTerms, StepReport,
    TreeError,
};
use naps_particle::{ParticleError, ParticleFilter};
use naps_scenario::World;
use naps_scenario::rng::{MissionSeed, Purpose};

/// One EKF and one association per scan (`naps-baselines`), with the history
/// the tree would have recorded for it (opaque: reached through [`Navigator`]).
#[derive(Debug, Clone)]
pub struct Single {
    baseline: Baseline,
    state: SlamState,
    /// Per feature of `state`, where it came from.
    origins: Vec<FeatureOrigin>,
    /// Per step with measurements, what each was associated with.
    history: Vec<(u32, Vec<Association>)>,
    terms: ScoreTerms,
    /// Which matches count towards `N_f` (the tree's rule).
    match_count: MatchCount,
    /// The scale of `D` (the tree's rule).
    distance: DistanceScale,
    unpaired: naps_baselines::Unpaired,
}

impl Single {
    fn step(&mut self, step: u32, u: &Pose2, q: &Mat3, scan: &Scan) -> Result<(), BaselineError> {
        let measurements = Measurement::from_footprint(&scan.measurements, scan.footprint.as_ref(), &scan.sweeps)?;
        let outcome = self.baseline.step_with(&mut self.state, u, q, &measurements, self.unpaired)?;
        let mut associations = Vec::with_capacity(measurements.len());
        for (j, (a, &f)) in outcome.assignment.iter().zip(&outcome.features).enumerate() {
            match (a, f) {
                (Some(_), Some(f)) => {
                    let prior = matches!(self.origins.get(f), Some(FeatureOrigin::Prior(_)));
                    self.terms.matches += u32::from(prior || self.match_count == MatchCount::All);
                    associations.push(Association::Matched(f));
                }
                (None, Some(f)) => {
                    self.origins.push(FeatureOrigin::Created { step, measurement: j });
                    associations.push(Association::New(f));
                }
                (_, None) => associations.push(Association::Clutter),
            }
        }
        let d = outcome.mahalanobis_sq;
        self.terms.mahalanobis += self.distance.apply(d);
        if !associations.is_empty() {
            self.history.push((step, associations));
        }
        Ok(())
    }
}

/// The estimator of a flight: the documented estimator seam (an API
/// boundary). The mission loop ([`super::Flight`]) and the recorded-data
/// experiment (`naps-realdata`) step every estimator through it and ask it
/// only what a navigator knows (the ML robot, a feature's position, what the
/// ML associated); neither matches on its variants. A closed enum while the
/// set of estimators is closed: the compiler's exhaustiveness makes each
/// method's match a checklist when one is added.
#[derive(Debug, Clone)]
pub enum Navigator {
    /// The hypothesis tree under one scorer.
    Tree(Box<HypothesisTree>),
    /// A single-hypothesis filter.
    Single(Box<Single>),
    /// A particle filter.
    Particle(Box<Particles>),
}

/// Why a navigator's step failed.
pub enum StepFailure {
    /// The estimator cannot go on (every hypothesis failed, or the single
    /// filter's update failed numerically): the mission ends `Extinct`.
    Extinct,
    /// A failure that is a bug or a bad configuration.
    Error(crate::ExperimentError),
}

impl Navigator {
    /// The estimator `estimator` at the mission's believed start.
    pub(super) fn new(
        prep: &Prepared,
        estimator: Estimator,
        world: &World,
        seed: &MissionSeed,
    ) -> Result<Self, crate::ExperimentError> {
        Self::at(prep, estimator, world.nominal_start, &world.initial_cov, &world.prior_map, seed)
    }

    /// The estimator `estimator` at a believed start `start` (covariance
    /// `start_cov`) with the a-priori map `prior_map`: the seam a driver of
    /// recorded data uses (`naps-realdata`), with the same estimators.
    pub fn at(
        prep: &Prepared,
        estimator: Estimator,
        start: Pose2,
        start_cov: &Mat3,
        prior_map: &[Gaussian2],
        seed: &MissionSeed,
    ) -> Result<Self, crate::ExperimentError> {
        if let Estimator::Pf | Estimator::PfNaps = estimator {
            let config = prep.particle_config(estimator == Estimator::PfNaps)?;
            let filter = ParticleFilter::new(config, start, start_cov, prior_map, seed.stream(Purpose::Particles))?;
            return Ok(Navigator::Particle(Box::new(Particles::new(filter, prep.sector))));
        }
        let method = match (estimator.scorer(), estimator) {
            (Some(scorer), _) => return Self::with_tree(prep.tree_config(scorer), start, start_cov, prior_map),
            (None, Estimator::Nn) => Method::NearestNeighbour,
            (None, _) => Method::Jcbb(naps_baselines::TieBreak::FirstFound),
        };
        let mut state = SlamState::new(start, start_cov).map_err(TreeError::from)?;
        for g in prior_map {
            state.add_prior_feature(g).map_err(TreeError::from)?;
        }
        Ok(Navigator::Single(Box::new(Single {
            baseline: prep.baseline(method),
            state,
            origins: (0..prior_map.len()).map(FeatureOrigin::Prior).collect(),
            history: Vec::new(),
            terms: ScoreTerms::default(),
            match_count: prep.match_count(),
            distance: prep.distance(),
            unpaired: naps_baselines::Unpaired::NewFeature,
        })))
    }

    /// A single filter that drops its unpaired measurements instead of
    /// mapping them (the counterpart of the tree's `Unmatched::Clutter`).
    pub fn discarding_unpaired(mut self) -> Self {
        if let Navigator::Single(s) = &mut self {
            s.unpaired = naps_baselines::Unpaired::Discard;
        }
        self
    }

    /// A tree of the given configuration (a scorer's, or one with its own
    /// negative-information model) at a believed start.
    pub fn with_tree(
        config: naps_hypotheses::TreeConfig,
        start: Pose2,
        start_cov: &Mat3,
        prior_map: &[Gaussian2],
    ) -> Result<Self, crate::ExperimentError> {
        Ok(Navigator::Tree(Box::new(HypothesisTree::new(config, start, start_cov, prior_map)?)))
    }

    /// The tree, if the estimator is one.
    pub fn tree(&self) -> Option<&HypothesisTree> {
        match self {
            Navigator::Tree(t) => Some(t),
            Navigator::Single(_) | Navigator::Particle(_) => None,
        }
    }

    /// One step; the tree's report, or `None` for a single filter.
    pub fn step(&mut self, step: u32, u: &Pose2, q: &Mat3, scan: &Scan) -> Result<Option<StepReport>, StepFailure> {
        match self {
            Navigator::Tree(tree) => match tree.step(u, q, scan) {
                Ok(report) => Ok(Some(report)),
                Err(TreeError::Extinct { .. }) => Err(StepFailure::Extinct),
                Err(e) => Err(StepFailure::Error(e.into())),
            },
            Navigator::Single(s) => match s.step(step, u, q, scan) {
                Ok(()) => Ok(None),
                // A numerical failure of the one filter ends it, as the
                // failure of every child ends a tree.
                Err(BaselineError::Ekf(_) | BaselineError::NotPositiveDefinite { .. }) => Err(StepFailure::Extinct),
                Err(e) => Err(StepFailure::Error(crate::ExperimentError::Baseline(e))),
            },
            Navigator::Particle(p) => match p.step(step, u, q, scan) {
                Ok(()) => Ok(None),
                Err(ParticleError::Extinct { .. }) => Err(StepFailure::Extinct),
                Err(e) => Err(StepFailure::Error(crate::ExperimentError::Particle(e))),
            },
        }
    }

    /// The ML robot pose and its covariance.
    pub fn robot(&self) -> (Pose2, Mat3) {
        match self {
            Navigator::Tree(t) => (t.ml().robot(), t.ml().robot_cov()),
            Navigator::Single(s) => (s.state.robot(), s.state.robot_cov()),
            Navigator::Particle(p) => p.robot(),
        }
    }

    /// The position of a-priori feature `k` in the ML map.
    pub fn feature_position(&self, k: usize) -> Option<Vec2> {
        match self {
            Navigator::Tree(t) => t.ml().feature_position(k),
            Navigator::Single(s) => s.state.feature(k).ok(),
            Navigator::Particle(p) => p.feature_position(k),
        }
    }

    /// What the ML hypothesis associated at `step` (if it had measurements).
    pub fn associations_at(&self, step: u32) -> Option<&[Association]> {
        match self {
            Navigator::Tree(t) => t.ml().associations_at(step),
            Navigator::Single(s) => s.history.last().filter(|(k, _)| *k == step).map(|(_, a)| a.as_slice()),
            Navigator::Particle(p) => p.associations_at(step),
        }
    }

    /// The ML hypothesis' whole association history, `(step, associations)`
    /// for the steps with measurements, oldest first.
    pub fn ml_history(&self) -> Vec<(u32, Vec<Association>)> {
        let mut out: Vec<(u32, Vec<Association>)> = match self {
            Navigator::Tree(t) => t.ml().history().map(|r| (r.step, r.associations.to_vec())).collect(),
            Navigator::Single(s) => s.history.iter().rev().cloned().collect(),
            Navigator::Particle(p) => p.best_history(),
        };
        out.reverse();
        out
    }

    /// A particle filter's particles (pose and normalised weight); empty for
    /// the other estimators.
    pub(crate) fn particle_cloud(&self) -> Vec<(Pose2, f64)> {
        match self {
            Navigator::Particle(p) => p.cloud(),
            Navigator::Tree(_) | Navigator::Single(_) => Vec::new(),
        }
    }

    /// Hypotheses alive.
    pub fn len(&self) -> usize {
        match self {
            Navigator::Tree(t) => t.hypotheses().len(),
            Navigator::Single(_) => 1,
            Navigator::Particle(p) => p.len(),
        }
    }

    /// Whether no hypothesis is alive (never, while the estimator can step).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Rank of the first hypothesis whose history passes `how`.
    pub(super) fn rank_where(&self, truth: &Truth, how: Judgement) -> Option<usize> {
        match self {
            Navigator::Tree(t) => t.hypotheses().iter().position(|h| judge_hypothesis(h, truth, how)),
            Navigator::Single(s) => {
                let history = s.history.iter().rev().map(|(k, a)| (*k, a.as_slice()));
                judge(history, |f| s.origins.get(f).copied(), truth, how).then_some(0)
            }
            Navigator::Particle(p) => p.rank_where(truth, how),
        }
    }

    /// `mission.greedy_trigger = "belief"`: whether the ML hypothesis has
    /// earned a match reward (`N_f > 0`) and holds at least `belief` of the
    /// belief over the live hypotheses (the softmax of the ranking scores);
    /// a single filter or a particle filter holds all of its own belief.
    pub(super) fn sure(&self, belief: f64) -> bool {
        let held = match self {
            Navigator::Tree(t) => t.ml_belief(),
            Navigator::Single(_) | Navigator::Particle(_) => 1.0,
        };
        self.ml_terms().matches > 0 && held >= belief
    }

    /// The ML hypothesis' summed score terms (a single filter: its joint
    /// distances on the configured scale and its matches; a particle filter:
    /// the best particle's a-priori matches; no NI term).
    pub(super) fn ml_terms(&self) -> ScoreTerms {
        match self {
            Navigator::Tree(t) => *t.ml().total(),
            Navigator::Single(s) => s.terms,
            Navigator::Particle(p) => ScoreTerms { matches: p.prior_matches(), ..ScoreTerms::default() },
        }
    }

    /// The hypotheses alive, best first, for a trace (a single filter: its
    /// one state, scored `−ΣD + λ·ΣN_f`).
    pub(super) fn final_hypotheses(&self, truth: &Truth, match_weight: f64) -> Vec<TraceHypothesis> {
        match self {
            Navigator::Tree(t) => t
                .hypotheses()
                .iter()
                .enumerate()
                .map(|(rank, h)| TraceHypothesis {
                    rank,
                    pose: h.robot(),
                    cov: mat3_row_major(&h.robot_cov()),
                    score: h.rank_score(),
                    terms: *h.total(),
                    is_true: judge_hypothesis(h, truth, Judgement::Exact),
                })
                .collect(),
            Navigator::Single(s) => vec![TraceHypothesis {
                rank: 0,
                pose: s.state.robot(),
                cov: mat3_row_major(&s.state.robot_cov()),
                score: s.terms.positive(match_weight),
                terms: s.terms,
                is_true: self.rank_where(truth, Judgement::Exact).is_some(),
            }],
            Navigator::Particle(p) => {
                let (pose, cov) = p.robot();
                vec![TraceHypothesis {
                    rank: 0,
                    pose,
                    cov: mat3_row_major(&cov),
                    score: 0.0,
                    terms: self.ml_terms(),
                    is_true: p.rank_where(truth, Judgement::Exact) == Some(0),
                }]
            }
        }
    }

    /// The one estimate of a single filter or the best particle, for a
    /// replay: its map (origin, position and covariance of every feature)
    /// and its score (a single filter: `−ΣD + λ·ΣN_f`; a particle: the
    /// logarithm of its normalised weight). `None` for the tree, whose
    /// hypotheses are read directly.
    pub(super) fn single_estimate(&self, match_weight: f64) -> Option<(Vec<(FeatureOrigin, Gaussian2)>, f64)> {
        match self {
            Navigator::Tree(_) => None,
            Navigator::Single(s) => {
                let map = (0..s.state.n_features())
                    .filter_map(|f| {
                        let g = Gaussian2::new_unchecked(s.state.feature(f).ok()?, s.state.feature_cov(f).ok()?);
                        Some((s.origins.get(f).copied()?, g))
                    })
                    .collect();
                Some((map, s.terms.positive(match_weight)))
            }
            Navigator::Particle(p) => Some(p.best_estimate()),
        }
    }

    /// The particle filter's counters (`None` for the tree and a single filter).
    pub(super) fn particle_diagnostics(&self) -> Option<super::ParticleDiagnostics> {
        match self {
            Navigator::Particle(p) => Some(p.diagnostics()),
            Navigator::Tree(_) | Navigator::Single(_) => None,
        }
    }

    /// The tree's counters (zero for a single filter and a particle filter).
    pub fn diagnostics(&self) -> Diagnostics {
        match self {
            Navigator::Tree(t) => *t.diagnostics(),
            Navigator::Single(_) | Navigator::Particle(_) => Diagnostics::default(),
        }
    }
}
