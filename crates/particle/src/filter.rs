//! The particle filter: particles, the step, the accessors.

use crate::draw::standard_normal;
use crate::resample::{effective_sample_size, systematic_resample};
use crate::{NegativeInfo, ParticleConfig, ParticleError, ParticleScan, Proposal, draw, feature};
use naps_geometry::{Gaussian2, Mat3, Pose2, Vec2};
use naps_negative_info::ln_miss;
use rand_pcg::Pcg64;

/// One particle: a robot pose sample and its map, one 2-D EKF per feature
/// (the a-priori features first, in map order, then those it created, in
/// creation order).
#[derive(Debug, Clone, PartialEq)]
pub struct Particle {
    robot: Pose2,
    features: Vec<Gaussian2>,
    matched: Vec<Option<usize>>,
}

impl Particle {
    /// A particle at `robot` whose map is `map` (all of it a priori).
    #[inline]
    pub fn new(robot: Pose2, map: Vec<Gaussian2>) -> Self {
        Particle { robot, features: map, matched: Vec::new() }
    }

    /// The robot pose.
    #[inline]
    pub fn robot(&self) -> Pose2 {
        self.robot
    }

    /// Every feature's EKF, by feature index.
    #[inline]
    pub fn features(&self) -> &[Gaussian2] {
        &self.features
    }

    /// Per measurement of the last step, the feature it was matched to
    /// (`None`: it made a new feature).
    #[inline]
    pub fn matched(&self) -> &[Option<usize>] {
        &self.matched
    }
}

/// What one step did, summed over the particles.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ParticleStepReport {
    /// Measurements matched to a feature, summed over the particles.
    pub matches: usize,
    /// Features created, summed over the particles.
    pub new_features: usize,
    /// 1 if the step resampled, else 0 (so that reports add up).
    pub resamplings: usize,
    /// `swept_probability` calls of the negative information.
    pub ni_evaluations: usize,
    /// Unmatched a-priori features skipped beyond `negligible_beyond`.
    pub ni_skipped: usize,
    /// Particles whose update failed numerically (their weight became 0).
    pub failed_particles: usize,
    /// The effective sample size `1/Σw²` before resampling.
    pub ess: f64,
}

/// The Rao-Blackwellised particle filter (crate docs).
#[derive(Debug, Clone)]
pub struct ParticleFilter {
    config: ParticleConfig,
    gate: f64,
    n_prior: usize,
    particles: Vec<Particle>,
    log_weights: Vec<f64>,
    weights: Vec<f64>,
    /// Per particle, the index it came from at the last step.
    parents: Vec<usize>,
    rng: Pcg64,
}

/// A particle after association and the updates of its matched features,
/// before its new features and negative information ([`ParticleFilter::finish`]).
pub(crate) struct Observed {
    pub(crate) robot: Pose2,
    pub(crate) features: Vec<Gaussian2>,
    /// Per measurement, the feature matched (`None`: new).
    pub(crate) matched: Vec<Option<usize>>,
    /// Per feature before this step, whether a measurement took it.
    pub(crate) taken: Vec<bool>,
    pub(crate) log_increment: f64,
    pub(crate) failed: bool,
    pub(crate) matches: usize,
}

/// One particle's step, before the weights are normalised.
pub(crate) struct Outcome {
    particle: Particle,
    log_increment: f64,
    matches: usize,
    new_features: usize,
    ni_evaluations: usize,
    ni_skipped: usize,
    failed: bool,
}

fn check_finite(what: &'static str, values: &[f64]) -> Result<(), ParticleError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(ParticleError::NonFinite { what, value }),
        None => Ok(()),
    }
}

/// A lower-triangular `L` with `L Lᵀ = Σ` for a symmetric positive
/// semi-definite `Σ` (zero pivots give zero columns).
pub(crate) fn cholesky3_psd(what: &'static str, m: &Mat3) -> Result<Mat3, ParticleError> {
    check_finite(what, m.as_slice())?;
    let scale = (0..3).map(|i| m[(i, i)].abs()).fold(0.0, f64::max);
    let tol = 1e-12 * scale;
    let fail = || ParticleError::NotPositiveSemiDefinite { what, entries: m.transpose().iter().copied().collect() };
    for i in 0..3 {
        for j in 0..i {
            if (m[(i, j)] - m[(j, i)]).abs() > 1e-9 * scale {
                return Err(fail());
            }
        }
    }
    let mut l = Mat3::zeros();
    for j in 0..3 {
        let d = m[(j, j)] - (0..j).map(|k| l[(j, k)] * l[(j, k)]).sum::<f64>();
        if d < -tol {
            return Err(fail());
        }
        let ljj = if d > tol { d.sqrt() } else { 0.0 };
        l[(j, j)] = ljj;
        for i in j + 1..3 {
            let a = 0.5 * (m[(i, j)] + m[(j, i)]) - (0..j).map(|k| l[(i, k)] * l[(j, k)]).sum::<f64>();
            if ljj > 0.0 {
                l[(i, j)] = a / ljj;
            } else if a.abs() > tol.max(f64::MIN_POSITIVE) * 1e3 {
                return Err(fail());
            }
        }
    }
    Ok(l)
}

impl ParticleFilter {
    /// `config.particles` particles with poses drawn from `N(start, start_cov)`
    /// (`start + L n`, `L Lᵀ = start_cov`, `n` three standard normals drawn
    /// x, y, θ, particle by particle; a zero covariance gives identical
    /// particles but draws all the same), each with the map `prior_map`.
    ///
    /// # Errors
    /// As [`ParticleConfig::validate`]; [`ParticleError::NonFinite`] for a
    /// non-finite start; [`ParticleError::NotPositiveSemiDefinite`] for a
    /// start covariance that is not symmetric PSD; [`ParticleError::Geometry`]
    /// for an a-priori feature that is not a valid Gaussian.
    pub fn new(
        config: ParticleConfig,
        start: Pose2,
        start_cov: &Mat3,
        prior_map: &[Gaussian2],
        mut rng: Pcg64,
    ) -> Result<Self, ParticleError> {
        config.validate()?;
        check_finite("start pose", &[start.x, start.y, start.theta])?;
        let l = cholesky3_psd("start covariance", start_cov)?;
        let map = checked_map(prior_map)?;
        let particles = (0..config.particles)
            .map(|_| {
                let n = naps_geometry::Vec3::new(
                    standard_normal(&mut rng),
                    standard_normal(&mut rng),
                    standard_normal(&mut rng),
                );
                let d = l * n;
                let robot = Pose2::new(start.x + d[0], start.y + d[1], naps_geometry::wrap_angle(start.theta + d[2]));
                Particle::new(robot, map.clone())
            })
            .collect();
        Self::assemble(config, particles, rng)
    }

    /// A filter over the given particles (`config.particles` of them, every
    /// map of the same length, all of it a priori), with uniform weights.
    ///
    /// # Errors
    /// As [`ParticleConfig::validate`]; [`ParticleError::Shape`] for the
    /// wrong number of particles or maps of different lengths;
    /// [`ParticleError::NonFinite`] or [`ParticleError::Geometry`] for a
    /// non-finite pose or an invalid feature Gaussian.
    pub fn from_particles(config: ParticleConfig, particles: Vec<Particle>, rng: Pcg64) -> Result<Self, ParticleError> {
        config.validate()?;
        if particles.len() != config.particles {
            return Err(ParticleError::Shape { what: "particles", got: particles.len(), expected: config.particles });
        }
        let n_prior = particles.first().map_or(0, |p| p.features.len());
        for p in &particles {
            if p.features.len() != n_prior {
                return Err(ParticleError::Shape {
                    what: "a particle's map",
                    got: p.features.len(),
                    expected: n_prior,
                });
            }
            check_finite("particle pose", &[p.robot.x, p.robot.y, p.robot.theta])?;
            checked_map(&p.features)?;
        }
        Self::assemble(config, particles, rng)
    }

    fn assemble(config: ParticleConfig, mut particles: Vec<Particle>, rng: Pcg64) -> Result<Self, ParticleError> {
        let gate = config.validate()?;
        let n = particles.len();
        let n_prior = particles.first().map_or(0, |p| p.features.len());
        for p in &mut particles {
            p.matched.clear();
        }
        Ok(ParticleFilter {
            config,
            gate,
            n_prior,
            particles,
            log_weights: vec![-(n as f64).ln(); n],
            weights: vec![1.0 / n as f64; n],
            parents: (0..n).collect(),
            rng,
        })
    }

    /// One step: propagate with `u` and noise `q`, associate, update, weigh,
    /// normalise, resample when `ESS < resample_below·N` (crate docs). On an
    /// error the filter (rng included) is unchanged.
    ///
    /// Only the diagonal of `q` is used: the three components of the
    /// odometry noise are independent, as in the simulator.
    ///
    /// # Errors
    /// [`ParticleError::NonFinite`] / [`ParticleError::Invalid`] for a
    /// non-finite control, a `q` with a non-finite entry or a negative
    /// variance, a non-finite or negative measurement;
    /// [`ParticleError::Extinct`] when every particle's weight is zero.
    pub fn step(&mut self, u: &Pose2, q: &Mat3, scan: &ParticleScan) -> Result<ParticleStepReport, ParticleError> {
        check_finite("control", &[u.x, u.y, u.theta])?;
        check_finite("odometry covariance", q.as_slice())?;
        for (i, what) in
            [(0, "odometry covariance q[0][0]"), (1, "odometry covariance q[1][1]"), (2, "odometry covariance q[2][2]")]
        {
            if q[(i, i)] < 0.0 {
                return Err(ParticleError::Invalid { what, value: q[(i, i)], rule: "a variance must be ≥ 0" });
            }
        }
        scan.validate()?;
        let sd = [q[(0, 0)].sqrt(), q[(1, 1)].sqrt(), q[(2, 2)].sqrt()];
        let mut rng = self.rng.clone();
        let mut report = ParticleStepReport::default();
        let mut next = Vec::with_capacity(self.particles.len());
        let mut log_w = self.log_weights.clone();
        for (p, lw) in self.particles.iter().zip(&mut log_w) {
            let n = [standard_normal(&mut rng), standard_normal(&mut rng), standard_normal(&mut rng)];
            let o = match self.config.proposal {
                Proposal::Motion => {
                    let w = [sd[0] * n[0], sd[1] * n[1], sd[2] * n[2]];
                    let robot = p.robot.compose(&Pose2::new(u.x + w[0], u.y + w[1], u.theta + w[2]));
                    self.observe(robot, p.features.clone(), scan)
                }
                Proposal::Measurement => self.observe_with_proposal(&p.robot, u, q, &n, p.features.clone(), scan),
            };
            report.matches += o.matches;
            report.new_features += o.new_features;
            report.ni_evaluations += o.ni_evaluations;
            report.ni_skipped += o.ni_skipped;
            report.failed_particles += usize::from(o.failed);
            *lw += if o.failed { f64::NEG_INFINITY } else { o.log_increment };
            if lw.is_nan() {
                *lw = f64::NEG_INFINITY;
            }
            next.push(o.particle);
        }
        let weights = normalise(&mut log_w).ok_or(ParticleError::Extinct { particles: next.len() })?;
        report.ess = effective_sample_size(&weights);
        let n = next.len();
        let (particles, log_weights, weights, parents) = if report.ess < self.config.resample_below * n as f64 {
            report.resamplings = 1;
            let parents = systematic_resample(&weights, draw::uniform01(&mut rng));
            let resampled = parents.iter().filter_map(|&i| next.get(i).cloned()).collect();
            (resampled, vec![-(n as f64).ln(); n], vec![1.0 / n as f64; n], parents)
        } else {
            (next, log_w, weights, (0..n).collect())
        };
        self.particles = particles;
        self.parents = parents;
        self.log_weights = log_weights;
        self.weights = weights;
        self.rng = rng;
        Ok(report)
    }

    /// Associates, updates and weighs one propagated particle.
    fn observe(&self, robot: Pose2, mut features: Vec<Gaussian2>, scan: &ParticleScan) -> Outcome {
        let noise = &self.config.noise;
        let nf = features.len();
        let mut taken = vec![false; nf];
        let mut matched = Vec::with_capacity(scan.len());
        let mut pending = Vec::new();
        let mut log_increment = 0.0;
        for (z, mount) in &scan.measurements {
            let sensor = if *mount == Pose2::identity() { robot } else { robot.compose(mount) };
            let mut best: Option<(usize, f64, feature::FeaturePrediction)> = None;
            let mut nearest: Option<(f64, feature::FeaturePrediction)> = None;
            for (f, g) in features.iter().enumerate() {
                if taken[f] {
                    continue;
                }
                let r = noise.at((g.mean - sensor.position()).norm());
                let Ok(pred) = feature::predict(&sensor, g, &r) else { continue };
                let d2 = pred.mahalanobis_sq(z);
                if !d2.is_finite() {
                    continue;
                }
                if nearest.as_ref().is_none_or(|(d, _)| d2 < *d) {
                    nearest = Some((d2, pred));
                }
                if d2 <= self.gate {
                    let ln = pred.ln_density_at(d2);
                    if best.as_ref().is_none_or(|(_, b, _)| ln > *b) {
                        best = Some((f, ln, pred));
                    }
                }
            }
            match best {
                Some((f, ln, pred)) => {
                    taken[f] = true;
                    matched.push(Some(f));
                    log_increment += ln;
                    pending.push((f, pred, *z));
                }
                None => {
                    matched.push(None);
                    let s = match nearest {
                        Some((_, pred)) => Some(pred),
                        None => feature::noise_only(&noise.at(z.range)),
                    };
                    log_increment += s.map_or(0.0, |p| p.ln_density_at(self.gate));
                }
            }
        }
        let mut failed = false;
        for (f, pred, z) in &pending {
            match feature::update(&features[*f], pred, z) {
                Ok(g) => features[*f] = g,
                Err(_) => failed = true,
            }
        }
        let matches = pending.len();
        self.finish(Observed { robot, features, matched, taken, log_increment, failed, matches }, scan)
    }

    /// The end of a particle's step, whatever the proposal: new features
    /// from the unmatched measurements, then the negative information of
    /// the a-priori features not taken, both at the particle's (drawn) pose.
    pub(crate) fn finish(&self, o: Observed, scan: &ParticleScan) -> Outcome {
        let Observed { robot, mut features, matched, taken, mut log_increment, mut failed, matches } = o;
        let noise = &self.config.noise;
        let nf = taken.len();
        for ((z, mount), m) in scan.measurements.iter().zip(&matched) {
            if m.is_none() {
                let sensor = if *mount == Pose2::identity() { robot } else { robot.compose(mount) };
                let g = feature::initialise(&sensor, z, &noise.at(z.range));
                failed |= !g.is_finite();
                features.push(g);
            }
        }
        let (mut ni_evaluations, mut ni_skipped) = (0, 0);
        if let NegativeInfo::Explicit { method, prior_visibility } = &self.config.negative_info {
            let beyond = method.negligible_beyond();
            for f in (0..self.n_prior.min(nf)).filter(|&f| !taken[f]) {
                let local = feature::to_frame(&robot, &features[f]);
                if beyond.is_some_and(|k| !scan.footprint.ellipse_meets(&local, k)) {
                    ni_skipped += 1;
                    continue;
                }
                ni_evaluations += 1;
                log_increment +=
                    ln_miss(*prior_visibility, method.swept_probability(&local, &scan.footprint), f64::MIN_POSITIVE);
            }
        }
        Outcome {
            new_features: scan.len() - matches,
            particle: Particle { robot, features, matched },
            log_increment,
            matches,
            ni_evaluations,
            ni_skipped,
            failed,
        }
    }

    /// Per particle, the index (before the last step) of the particle it
    /// descends from: itself unless the last step resampled. A caller that
    /// keeps per-particle data (an association history) follows it.
    pub fn parents(&self) -> &[usize] {
        &self.parents
    }

    /// The index of the particle of highest weight (the lowest index of equal weights).
    pub fn best(&self) -> usize {
        let mut best = 0;
        for (i, w) in self.weights.iter().enumerate() {
            if *w > self.weights[best] {
                best = i;
            }
        }
        best
    }

    /// Particle `i`, `None` beyond [`ParticleFilter::len`].
    #[inline]
    pub fn particle(&self, i: usize) -> Option<&Particle> {
        self.particles.get(i)
    }

    /// Every particle, by index.
    #[inline]
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// The robot pose of particle `i`.
    ///
    /// # Panics
    /// When `i ≥ len()`, as a slice index does ([`ParticleFilter::particle`]
    /// is the checked form).
    #[inline]
    pub fn robot(&self, i: usize) -> Pose2 {
        self.particles[i].robot
    }

    /// The mean of feature `feature` in particle `i` (indices below
    /// [`ParticleFilter::n_prior`] are the a-priori map's; above, the
    /// features the particle created); `None` for either index out of range.
    #[inline]
    pub fn feature_position(&self, i: usize, feature: usize) -> Option<Vec2> {
        self.particles.get(i)?.features.get(feature).map(|g| g.mean)
    }

    /// Per measurement of the last step, the feature particle `i` matched it
    /// to (`None`: a new feature). Empty before the first step.
    ///
    /// # Panics
    /// When `i ≥ len()` ([`Particle::matched`] through
    /// [`ParticleFilter::particle`] is the checked form).
    #[inline]
    pub fn matched_at_last_step(&self, i: usize) -> &[Option<usize>] {
        &self.particles[i].matched
    }

    /// The normalised weights (summing to 1), by particle.
    #[inline]
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The logarithms of [`ParticleFilter::weights`] (`−∞` for a dead particle).
    #[inline]
    pub fn log_weights(&self) -> &[f64] {
        &self.log_weights
    }

    /// The effective sample size `1/Σw²` of the current weights (`N` after a resampling).
    #[inline]
    pub fn ess(&self) -> f64 {
        effective_sample_size(&self.weights)
    }

    /// The number of particles, `N`.
    #[inline]
    pub fn len(&self) -> usize {
        self.particles.len()
    }

    /// Always false: a filter has at least one particle.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }

    /// The number of a-priori features.
    #[inline]
    pub fn n_prior(&self) -> usize {
        self.n_prior
    }

    /// The configuration.
    #[inline]
    pub fn config(&self) -> &ParticleConfig {
        &self.config
    }

    /// The gate `χ²₂(p)`.
    #[inline]
    pub fn gate(&self) -> f64 {
        self.gate
    }
}

fn checked_map(map: &[Gaussian2]) -> Result<Vec<Gaussian2>, ParticleError> {
    map.iter().map(|g| Ok(Gaussian2::new(g.mean, g.cov)?)).collect()
}

/// Normalises log-weights in place (log-sum-exp) and returns the weights;
/// `None` when none is finite.
fn normalise(log_w: &mut [f64]) -> Option<Vec<f64>> {
    let m = log_w.iter().copied().filter(|x| x.is_finite()).fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return None;
    }
    let sum: f64 = log_w.iter().map(|x| (x - m).exp()).sum();
    let ln_sum = m + sum.ln();
    for x in log_w.iter_mut() {
        *x -= ln_sum;
    }
    Some(log_w.iter().map(|x| x.exp()).collect())
}
