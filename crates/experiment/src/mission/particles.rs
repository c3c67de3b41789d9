//! The particle filter inside a flight (`naps-particle`), with the
//! association history of every particle kept the way the tree keeps a
//! hypothesis': a persistent list that resampled children share.

use super::judge::{Judgement, Truth, judge};
use naps_geometry::{Footprint, Gaussian2, Mat3, Pose2, Sector, Vec2};
use naps_hypotheses::{Association, FeatureOrigin, Scan};
use naps_particle::{ParticleError, ParticleFilter, ParticleScan};
use std::sync::Arc;

/// One step of a particle's association history.
#[derive(Debug)]
struct Node {
    step: u32,
    associations: Vec<Association>,
    parent: Option<Arc<Node>>,
}

fn chain(node: &Option<Arc<Node>>) -> impl Iterator<Item = &Node> {
    std::iter::successors(node.as_deref(), |n| n.parent.as_deref())
}

/// What the particle filter did over a flight: how often it resampled and how
/// spread its weights were (the effective sample size before each step's
/// resampling decision, as a fraction of the particle count).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ParticleDiagnostics {
    /// Filter steps flown.
    pub steps: u32,
    /// Steps that resampled.
    pub resamplings: u32,
    /// Mean of `ESS / N` over the steps.
    pub mean_ess_fraction: f64,
    /// Smallest `ESS / N` of any step.
    pub min_ess_fraction: f64,
    /// Particle updates that failed numerically (their weight became 0).
    pub failed_particles: u64,
}

/// The filter, the sector of a one-sweep scan, each particle's history, and
/// the running diagnostics.
#[derive(Debug, Clone)]
pub struct Particles {
    filter: ParticleFilter,
    sector: Sector,
    histories: Vec<Option<Arc<Node>>>,
    diagnostics: ParticleDiagnostics,
}

impl Particles {
    pub(super) fn new(filter: ParticleFilter, sector: Sector) -> Self {
        let histories = vec![None; filter.len()];
        // Before any step the weights are uniform: ESS/N = 1.
        let diagnostics =
            ParticleDiagnostics { mean_ess_fraction: 1.0, min_ess_fraction: 1.0, ..ParticleDiagnostics::default() };
        Particles { filter, sector, histories, diagnostics }
    }

    /// The diagnostics so far.
    pub(super) fn diagnostics(&self) -> ParticleDiagnostics {
        self.diagnostics
    }

    /// One filter step; each particle's history follows its parent.
    pub(super) fn step(&mut self, step: u32, u: &Pose2, q: &Mat3, scan: &Scan) -> Result<(), ParticleError> {
        let footprint = scan.footprint.unwrap_or_else(|| Footprint::single(self.sector));
        let pscan = ParticleScan::from_sweeps(&scan.measurements, footprint, &scan.sweeps)?;
        let report = self.filter.step(u, q, &pscan)?;
        let fraction = report.ess / self.filter.len().max(1) as f64;
        let d = &mut self.diagnostics;
        d.steps += 1;
        d.resamplings += u32::from(report.resamplings > 0);
        // The running mean; the first step replaces the initial 1.
        d.mean_ess_fraction += (fraction - d.mean_ess_fraction) / f64::from(d.steps);
        d.min_ess_fraction = d.min_ess_fraction.min(fraction);
        d.failed_particles += report.failed_particles as u64;
        let parents = self.filter.parents().to_vec();
        let previous = std::mem::take(&mut self.histories);
        self.histories = (0..self.filter.len())
            .map(|i| {
                let parent = parents.get(i).and_then(|&p| previous.get(p).cloned()).flatten();
                if scan.measurements.is_empty() {
                    return parent;
                }
                // Features a particle creates are appended in measurement order.
                let matched = self.filter.matched_at_last_step(i);
                let created = matched.iter().filter(|m| m.is_none()).count();
                let mut next = self.filter.particle(i).map_or(0, |p| p.features().len()).saturating_sub(created);
                let associations = matched
                    .iter()
                    .map(|m| match m {
                        Some(f) => Association::Matched(*f),
                        None => {
                            next += 1;
                            Association::New(next - 1)
                        }
                    })
                    .collect();
                Some(Arc::new(Node { step, associations, parent }))
            })
            .collect();
        Ok(())
    }

    /// The best particle (highest weight).
    fn best(&self) -> usize {
        self.filter.best()
    }

    /// The best particle's pose, and the weighted covariance of the particle
    /// poses about it (the cloud's spread, for a trace).
    pub(super) fn robot(&self) -> (Pose2, Mat3) {
        let best = self.filter.robot(self.best());
        let mut cov = Mat3::zeros();
        for (i, w) in self.filter.weights().iter().enumerate() {
            let p = self.filter.robot(i);
            let d =
                naps_geometry::Vec3::new(p.x - best.x, p.y - best.y, naps_geometry::wrap_angle(p.theta - best.theta));
            cov += d * d.transpose() * *w;
        }
        (best, cov)
    }

    /// A-priori feature `k` in the best particle's map.
    pub(super) fn feature_position(&self, k: usize) -> Option<Vec2> {
        self.filter.feature_position(self.best(), k)
    }

    /// What the best particle associated at `step`.
    pub(super) fn associations_at(&self, step: u32) -> Option<&[Association]> {
        self.histories
            .get(self.best())
            .and_then(|h| h.as_deref())
            .filter(|n| n.step == step)
            .map(|n| n.associations.as_slice())
    }

    /// The best particle's association history, newest step first.
    pub(super) fn best_history(&self) -> Vec<(u32, Vec<Association>)> {
        self.histories
            .get(self.best())
            .map(|h| chain(h).map(|n| (n.step, n.associations.to_vec())).collect())
            .unwrap_or_default()
    }

    /// Every particle's pose and normalised weight, by particle index (the
    /// cloud, for a replay).
    pub(super) fn cloud(&self) -> Vec<(Pose2, f64)> {
        self.filter.particles().iter().map(|p| p.robot()).zip(self.filter.weights().iter().copied()).collect()
    }

    /// Particles alive.
    pub(super) fn len(&self) -> usize {
        self.filter.len()
    }

    /// Particles ranked by weight (best first, ties by index).
    fn ranked(&self) -> Vec<usize> {
        let w = self.filter.weights();
        let mut order: Vec<usize> = (0..w.len()).collect();
        order.sort_by(|&a, &b| w[b].total_cmp(&w[a]).then(a.cmp(&b)));
        order
    }

    /// Where feature `f` of particle `i`'s map came from.
    fn origin(&self, i: usize, f: usize) -> Option<FeatureOrigin> {
        if f < self.filter.n_prior() {
            return Some(FeatureOrigin::Prior(f));
        }
        chain(self.histories.get(i)?).find_map(|n| {
            let j = n.associations.iter().position(|a| *a == Association::New(f))?;
            Some(FeatureOrigin::Created { step: n.step, measurement: j })
        })
    }

    /// Rank (by weight) of the first particle whose history passes `how`.
    pub(super) fn rank_where(&self, truth: &Truth, how: Judgement) -> Option<usize> {
        self.ranked().iter().position(|&i| {
            let history = &self.histories[i];
            let origin = |f: usize| self.origin(i, f);
            judge(chain(history).map(|n| (n.step, n.associations.as_slice())), origin, truth, how)
        })
    }

    /// The best particle's map (origin and Gaussian of every feature) and
    /// the logarithm of its normalised weight, for a replay.
    pub(super) fn best_estimate(&self) -> (Vec<(FeatureOrigin, Gaussian2)>, f64) {
        let best = self.best();
        let map = self.filter.particle(best).map_or_else(Vec::new, |p| {
            p.features().iter().enumerate().filter_map(|(f, g)| Some((self.origin(best, f)?, *g))).collect()
        });
        (map, self.filter.log_weights().get(best).copied().unwrap_or(f64::NEG_INFINITY))
    }

    /// Matches to a-priori features along the best particle's history.
    pub(super) fn prior_matches(&self) -> u32 {
        let n_prior = self.filter.n_prior();
        let history = self.histories.get(self.best()).cloned().flatten();
        let count = chain(&history)
            .flat_map(|n| n.associations.iter())
            .filter(|a| matches!(a, Association::Matched(f) if *f < n_prior))
            .count();
        u32::try_from(count).unwrap_or(u32::MAX)
    }
}
