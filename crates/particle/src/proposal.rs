//! FastSLAM 2.0's proposal (Montemerlo, Thrun, Koller, Wegbreit, IJCAI 2003;
//! Thrun, Burgard, Fox, *Probabilistic Robotics*, §13.3): the pose of each
//! particle drawn from the motion model conditioned on the scan's matched
//! measurements, linearised, and the weight that this proposal implies.
//!
//! The motion model is exactly Gaussian in the world frame: `x ⊕ (u + w)` is
//! linear in `w ~ N(0, Q)`, so the predicted pose is `N(x ⊕ u, J Q Jᵀ)`, `J =
//! ∂(x ⊕ v)/∂v` ([`motion_prior`]). Each matched measurement `z` of feature
//! `f` then conditions it ([`condition`]), linearised at the current mean
//! `μ`: `ν = z − h(μ ⊕ mount, m_f)`, `H_x = ∂h/∂x`, `Q_z = H_m Σ_f H_mᵀ + R`,
//!
//! ```text
//! T = H_x Σ H_xᵀ + Q_z,   K = Σ H_xᵀ T⁻¹
//! μ ← μ + K ν,            Σ ← (I − K H_x) Σ (I − K H_x)ᵀ + K Q_z Kᵀ
//! ln w += ln N(ν; 0, T)
//! ```
//!
//! which is the information form `Σ ← (H_xᵀ Q_z⁻¹ H_x + Σ⁻¹)⁻¹`, `μ ← μ + Σ
//! H_xᵀ Q_z⁻¹ ν` by the matrix-inversion lemma (`Σ_new H_xᵀ Q_z⁻¹ = K`), but
//! needs no `Σ⁻¹`: a zero odometry variance gives a singular `Σ`, and then
//! the proposal is the prior (tests/it/proposal.rs checks the two forms agree).

use crate::feature::{self, FeaturePrediction};
use crate::filter::{Observed, Outcome, cholesky3_psd};
use crate::{ParticleFilter, ParticleScan};
use naps_geometry::sensor;
use naps_geometry::{Gaussian2, Mat2, Mat2x3, Mat3, Pose2, Vec2, Vec3, wrap_angle};

/// A Gaussian over the robot pose `(x, y, θ)`, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseGaussian {
    /// `μ`, the heading within `(−π, π]`.
    pub mean: Vec3,
    /// `Σ`, symmetric positive semi-definite.
    pub cov: Mat3,
}

impl PoseGaussian {
    /// The mean as a pose.
    #[inline]
    pub fn pose(&self) -> Pose2 {
        Pose2::new(self.mean[0], self.mean[1], self.mean[2])
    }
}

/// The predicted pose `N(x ⊕ u, J diag(q) Jᵀ)`, `J = ∂(x ⊕ v)/∂v` (the
/// rotation by `x.θ`; `x ⊕ v` is linear in `v`, so this is the motion
/// model's distribution exactly). Only `q`'s diagonal is used, as by the
/// motion proposal.
pub fn motion_prior(x: &Pose2, u: &Pose2, q: &Mat3) -> PoseGaussian {
    let mean = x.compose(u);
    let (_, j) = x.compose_jacobians(u);
    let qd = Mat3::from_diagonal(&Vec3::new(q[(0, 0)], q[(1, 1)], q[(2, 2)]));
    PoseGaussian { mean: Vec3::new(mean.x, mean.y, mean.theta), cov: sym3(&(j * qd * j.transpose())) }
}

/// Conditions the pose Gaussian `prior` on one linearised measurement of
/// innovation `nu`, pose Jacobian `h_x` and (pose-known) innovation
/// covariance `q_z` (module docs); returns the conditioned Gaussian and `ln
/// N(ν; 0, T)`, `T = H_x Σ H_xᵀ + Q_z`. `None` unless `T` is positive
/// definite and the result finite.
pub fn condition(prior: &PoseGaussian, nu: &Vec2, h_x: &Mat2x3, q_z: &Mat2) -> Option<(PoseGaussian, f64)> {
    let t = h_x * prior.cov * h_x.transpose() + q_z;
    let density = feature::noise_only(&t)?;
    let ln = density.ln_density_at(density.mahalanobis_sq_of(nu));
    let k = prior.cov * h_x.transpose() * density.s_inverse();
    let mut mean = prior.mean + k * nu;
    mean[2] = wrap_angle(mean[2]);
    let a = Mat3::identity() - k * h_x;
    let cov = sym3(&(a * prior.cov * a.transpose() + k * q_z * k.transpose()));
    let finite = mean.iter().chain(cov.iter()).all(|v| v.is_finite()) && ln.is_finite();
    finite.then_some((PoseGaussian { mean, cov }, ln))
}

/// A draw `μ + L n` from `g` (`L Lᵀ = Σ`, `n` three standard normals); `None`
/// when `Σ` is not positive semi-definite (numerically).
pub fn sample(g: &PoseGaussian, n: &[f64; 3]) -> Option<Pose2> {
    let l = cholesky3_psd("proposal covariance", &g.cov).ok()?;
    let d = l * Vec3::new(n[0], n[1], n[2]);
    Some(Pose2::new(g.mean[0] + d[0], g.mean[1] + d[1], wrap_angle(g.mean[2] + d[2])))
}

/// `(M + Mᵀ)/2` for 3×3.
fn sym3(m: &Mat3) -> Mat3 {
    (m + m.transpose()) * 0.5
}

/// One candidate feature's linearised measurement at the proposal's mean.
struct Linearised {
    /// With `S = T = H_x Σ H_xᵀ + H_m Σ_f H_mᵀ + R`.
    full: FeaturePrediction,
    /// `H_x = ∂h/∂x` (through the mount).
    h_x: Mat2x3,
    /// `Q_z = H_m Σ_f H_mᵀ + R`.
    q_z: Mat2,
}

fn linearise(robot: &Pose2, mount: &Pose2, g: &Gaussian2, r: &Mat2, cov: &Mat3) -> Option<Linearised> {
    let identity = *mount == Pose2::identity();
    let sensor = if identity { *robot } else { robot.compose(mount) };
    let pred = feature::predict(&sensor, g, r).ok()?;
    let (h_s, _) = sensor::observe_jacobians(&sensor, &g.mean).ok()?;
    let h_x = if identity { h_s } else { h_s * robot.compose_jacobians(mount).0 };
    let full = pred.with_innovation_cov(&(h_x * cov * h_x.transpose() + pred.s))?;
    Some(Linearised { full, h_x, q_z: pred.s })
}

/// A particle's measurement proposal for one step, before its pose is drawn
/// ([`ParticleFilter::proposal`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Proposed {
    /// The proposal `N(μ, Σ)` the pose is drawn from.
    pub gaussian: PoseGaussian,
    /// Per measurement, the feature it was associated with (`None`: new).
    pub matched: Vec<Option<usize>>,
    /// The weight's increment without the negative information: `Σ ln N(ν_j;
    /// 0, T_j)` over the matches, each `T_j` at the proposal conditioned on
    /// the matches before it, plus `ln p_new` per new feature.
    pub log_increment: f64,
    /// Per feature before the step, whether a measurement took it.
    taken: Vec<bool>,
    /// A conditioning failed numerically (the particle's weight becomes 0).
    failed: bool,
}

impl ParticleFilter {
    /// The measurement proposal of particle `i` for the control `u`, the
    /// odometry covariance `q` (its diagonal) and `scan`, without drawing;
    /// `None` when `i ≥ len()`. What [`ParticleFilter::step`] draws from with
    /// [`crate::Proposal::Measurement`] (inputs are not validated here: the
    /// step does that).
    pub fn proposal(&self, i: usize, u: &Pose2, q: &Mat3, scan: &ParticleScan) -> Option<Proposed> {
        let p = self.particle(i)?;
        Some(self.propose(&p.robot(), u, q, p.features(), scan))
    }

    /// The predicted pose `N(x ⊕ u, J Q Jᵀ)`, conditioned on each
    /// measurement's maximum-likelihood compatible feature (gate and
    /// likelihood with `T`), in measurement order.
    fn propose(&self, previous: &Pose2, u: &Pose2, q: &Mat3, features: &[Gaussian2], scan: &ParticleScan) -> Proposed {
        let noise = &self.config().noise;
        let gate = self.gate();
        let mut taken = vec![false; features.len()];
        let mut matched = Vec::with_capacity(scan.len());
        let mut log_increment = 0.0;
        let mut failed = false;
        let mut g = motion_prior(previous, u, q);
        for (z, mount) in &scan.measurements {
            let robot = g.pose();
            let sensor_at = if *mount == Pose2::identity() { robot } else { robot.compose(mount) };
            let mut best: Option<(usize, f64, Linearised)> = None;
            let mut nearest: Option<(f64, FeaturePrediction)> = None;
            for (f, feat) in features.iter().enumerate() {
                if taken[f] {
                    continue;
                }
                let r = noise.at((feat.mean - sensor_at.position()).norm());
                let Some(lin) = linearise(&robot, mount, feat, &r, &g.cov) else { continue };
                let d2 = lin.full.mahalanobis_sq(z);
                if !d2.is_finite() {
                    continue;
                }
                if nearest.as_ref().is_none_or(|(d, _)| d2 < *d) {
                    nearest = Some((d2, lin.full));
                }
                if d2 <= gate {
                    let ln = lin.full.ln_density_at(d2);
                    if best.as_ref().is_none_or(|(_, b, _)| ln > *b) {
                        best = Some((f, ln, lin));
                    }
                }
            }
            match best {
                Some((f, _, lin)) => {
                    taken[f] = true;
                    matched.push(Some(f));
                    match condition(&g, &lin.full.innovation(z), &lin.h_x, &lin.q_z) {
                        Some((next, ln)) => {
                            g = next;
                            log_increment += ln;
                        }
                        None => failed = true,
                    }
                }
                None => {
                    matched.push(None);
                    let s = match nearest {
                        Some((_, pred)) => Some(pred),
                        None => feature::noise_only(&noise.at(z.range)),
                    };
                    log_increment += s.map_or(0.0, |p| p.ln_density_at(gate));
                }
            }
        }
        Proposed { gaussian: g, matched, log_increment, taken, failed }
    }

    /// One particle's step with the measurement proposal (crate docs): the
    /// proposal ([`ParticleFilter::proposal`]); the pose drawn as `μ + L n`;
    /// the matched features updated, and new ones made, at the drawn pose.
    pub(crate) fn observe_with_proposal(
        &self,
        previous: &Pose2,
        u: &Pose2,
        q: &Mat3,
        n: &[f64; 3],
        mut features: Vec<Gaussian2>,
        scan: &ParticleScan,
    ) -> Outcome {
        let Proposed { gaussian: g, matched, log_increment, taken, mut failed } =
            self.propose(previous, u, q, &features, scan);
        let noise = &self.config().noise;
        let robot = match sample(&g, n) {
            Some(x) => x,
            None => {
                failed = true;
                g.pose()
            }
        };
        let mut matches = 0;
        for ((z, mount), m) in scan.measurements.iter().zip(&matched) {
            let Some(f) = *m else { continue };
            matches += 1;
            let sensor_at = if *mount == Pose2::identity() { robot } else { robot.compose(mount) };
            let r = noise.at((features[f].mean - sensor_at.position()).norm());
            match feature::predict(&sensor_at, &features[f], &r).and_then(|p| feature::update(&features[f], &p, z)) {
                Ok(updated) => features[f] = updated,
                Err(_) => failed = true,
            }
        }
        self.finish(Observed { robot, features, matched, taken, log_increment, failed, matches }, scan)
    }
}
