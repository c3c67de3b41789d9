//! One feature's 2-D EKF with the robot pose known exactly (the
//! Rao-Blackwellised factor of a particle): prediction, gate statistic,
//! likelihood, Joseph update, initialisation from one measurement.
//!
//! With the pose known, the only Jacobian is the one with respect to the
//! feature, `H = ∂h/∂f` at the sensor pose `s = x_r ⊕ mount`:
//!
//! ```text
//! ẑ = h(s, μ),  ν = z − ẑ (bearing wrapped),  S = H P Hᵀ + R          predict
//! d² = νᵀ S⁻¹ ν                                                      FeaturePrediction::mahalanobis_sq
//! ln N(ν; 0, S) = −ln 2π − ½ ln det S − ½ d²                         FeaturePrediction::ln_density
//! K = P Hᵀ S⁻¹,  μ ← μ + K ν,  P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ    update (Joseph form, symmetrised)
//! μ = g(s, z),  P = G_z R G_zᵀ                                       initialise
//! ```

use crate::ParticleError;
use naps_geometry::sensor::{self, RangeBearing};
use naps_geometry::{Gaussian2, Mat2, Pose2, Vec2};

/// `ln 2π`.
const LN_TAU: f64 = 1.837_877_066_409_345_5;

/// A feature's predicted measurement from a known sensor pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeaturePrediction {
    /// `ẑ = h(s, μ)`.
    pub z_hat: RangeBearing,
    /// `H = ∂h/∂f` at `(s, μ)`.
    pub h: Mat2,
    /// `R`, the measurement noise used.
    pub r: Mat2,
    /// `S = H P Hᵀ + R`, exactly symmetric.
    pub s: Mat2,
    /// The lower Cholesky factor `L` of `S` (`L Lᵀ = S`).
    l: Mat2,
}

/// The lower Cholesky factor of a symmetric 2×2 matrix; `None` unless it is
/// positive definite with finite entries.
fn cholesky2(s: &Mat2) -> Option<Mat2> {
    let a = s[(0, 0)];
    if !(a > 0.0 && a.is_finite()) {
        return None;
    }
    let l11 = a.sqrt();
    let l21 = s[(1, 0)] / l11;
    let p = s[(1, 1)] - l21 * l21;
    if !(p > 0.0 && p.is_finite()) {
        return None;
    }
    Some(Mat2::new(l11, 0.0, l21, p.sqrt()))
}

/// `(M + Mᵀ)/2`.
#[inline]
pub(crate) fn symmetrise(m: &Mat2) -> Mat2 {
    let off = 0.5 * (m[(0, 1)] + m[(1, 0)]);
    Mat2::new(m[(0, 0)], off, off, m[(1, 1)])
}

fn not_pd(what: &'static str, m: &Mat2) -> ParticleError {
    ParticleError::NotPositiveDefinite { what, entries: [m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]] }
}

impl FeaturePrediction {
    /// `ν = z − ẑ`, the bearing wrapped to `(−π, π]`.
    #[inline]
    pub fn innovation(&self, z: &RangeBearing) -> Vec2 {
        z.difference(&self.z_hat)
    }

    /// `d² = νᵀ S⁻¹ ν`, through the Cholesky factor of `S`.
    #[inline]
    pub fn mahalanobis_sq(&self, z: &RangeBearing) -> f64 {
        self.mahalanobis_sq_of(&self.innovation(z))
    }

    /// `νᵀ S⁻¹ ν` of a given innovation `ν`.
    #[inline]
    pub fn mahalanobis_sq_of(&self, nu: &Vec2) -> f64 {
        let y0 = nu[0] / self.l[(0, 0)];
        let y1 = (nu[1] - self.l[(1, 0)] * y0) / self.l[(1, 1)];
        y0 * y0 + y1 * y1
    }

    /// `S⁻¹ = L⁻ᵀ L⁻¹` (`L⁻¹` lower triangular), symmetrised.
    #[inline]
    pub fn s_inverse(&self) -> Mat2 {
        let l = self.l;
        let li = Mat2::new(1.0 / l[(0, 0)], 0.0, -l[(1, 0)] / (l[(0, 0)] * l[(1, 1)]), 1.0 / l[(1, 1)]);
        symmetrise(&(li.transpose() * li))
    }

    /// The same prediction with the innovation covariance `s` instead (made
    /// exactly symmetric); `None` unless it is positive definite. The
    /// measurement proposal gates and weighs with `S + H_x Σ H_xᵀ`.
    pub(crate) fn with_innovation_cov(&self, s: &Mat2) -> Option<FeaturePrediction> {
        let s = symmetrise(s);
        let l = cholesky2(&s)?;
        Some(FeaturePrediction { s, l, ..*self })
    }

    /// `ln det S`.
    #[inline]
    pub fn ln_det_s(&self) -> f64 {
        2.0 * (self.l[(0, 0)] * self.l[(1, 1)]).ln()
    }

    /// `ln N(ν; 0, S)` for a measurement at squared Mahalanobis distance
    /// `d2`: `−ln 2π − ½ ln det S − ½ d²`. At `d2 = χ²₂(p)` it is the density
    /// on the gate's boundary.
    #[inline]
    pub fn ln_density_at(&self, d2: f64) -> f64 {
        -LN_TAU - 0.5 * self.ln_det_s() - 0.5 * d2
    }

    /// `ln N(ν; 0, S)` of the measurement `z`.
    #[inline]
    pub fn ln_density(&self, z: &RangeBearing) -> f64 {
        self.ln_density_at(self.mahalanobis_sq(z))
    }
}

/// The prediction of `feature` (world frame) measured from the sensor pose
/// `sensor` (world frame) with noise `r`.
///
/// # Errors
/// [`ParticleError::Geometry`] when the feature's mean is at the sensor (no
/// bearing); [`ParticleError::NotPositiveDefinite`] when `S` is not
/// positive definite (or not finite).
pub fn predict(sensor: &Pose2, feature: &Gaussian2, r: &Mat2) -> Result<FeaturePrediction, ParticleError> {
    let (_, h) = sensor::observe_jacobians(sensor, &feature.mean)?;
    let z_hat = sensor::observe(sensor, &feature.mean);
    let s = symmetrise(&(h * feature.cov * h.transpose() + r));
    let l = cholesky2(&s).ok_or_else(|| not_pd("innovation covariance S", &s))?;
    Ok(FeaturePrediction { z_hat, h, r: *r, s, l })
}

/// The Joseph-form EKF update of `feature` with the measurement `z`, whose
/// prediction (from the same feature) is `prediction`. The covariance is
/// symmetrised.
///
/// # Errors
/// [`ParticleError::NonFinite`] when the result is not finite.
pub fn update(
    feature: &Gaussian2,
    prediction: &FeaturePrediction,
    z: &RangeBearing,
) -> Result<Gaussian2, ParticleError> {
    let p = feature.cov;
    let h = prediction.h;
    let s_inv = prediction.s_inverse();
    let k = p * h.transpose() * s_inv;
    let mean = feature.mean + k * prediction.innovation(z);
    let a = Mat2::identity() - k * h;
    let cov = symmetrise(&(a * p * a.transpose() + k * prediction.r * k.transpose()));
    if let Some(&value) = mean.iter().chain(cov.iter()).find(|v| !v.is_finite()) {
        return Err(ParticleError::NonFinite { what: "updated feature", value });
    }
    Ok(Gaussian2::new_unchecked(mean, cov))
}

/// A new feature from the measurement `z` taken from the sensor pose
/// `sensor` with noise `r`: `μ = g(s, z)`, `P = G_z R G_zᵀ` (symmetrised).
pub fn initialise(sensor: &Pose2, z: &RangeBearing, r: &Mat2) -> Gaussian2 {
    let (_, gz) = sensor::inverse_observe_jacobians(sensor, z);
    Gaussian2::new_unchecked(sensor::inverse_observe(sensor, z), symmetrise(&(gz * r * gz.transpose())))
}

/// A world-frame Gaussian expressed in the frame of `pose` (known exactly):
/// `μ' = Rᵀ(θ)(μ − t)`, `Σ' = Rᵀ(θ) Σ R(θ)`.
pub fn to_frame(pose: &Pose2, g: &Gaussian2) -> Gaussian2 {
    let (s, c) = pose.theta.sin_cos();
    let rt = Mat2::new(c, s, -s, c);
    Gaussian2::new_unchecked(pose.to_local(&g.mean), symmetrise(&(rt * g.cov * rt.transpose())))
}

/// The "prediction" of a feature known exactly: `S = R` (no `H`, no `ẑ`);
/// `None` unless `R` is positive definite. Used only for the density at the
/// gate's boundary of a measurement that no feature could be predicted for.
pub(crate) fn noise_only(r: &Mat2) -> Option<FeaturePrediction> {
    let s = symmetrise(r);
    let l = cholesky2(&s)?;
    Some(FeaturePrediction { z_hat: RangeBearing::new(0.0, 0.0), h: Mat2::zeros(), r: *r, s, l })
}
