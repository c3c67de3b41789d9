//! The forward-looking sonar: its footprint and its range–bearing model.
//!
//! The sensor sits at the robot's origin looking along its heading. A feature
//! at world position `f`, seen from pose `x_r = (t, θ)`, with `d = f − t`,
//! `q = |d|²`:
//!
//! ```text
//! h(x_r, f) = ( r, b ) = ( √q,  wrap(atan2(d_y, d_x) − θ) )                      observe
//!
//! ∂h/∂x_r = | −d_x/r  −d_y/r   0 |        ∂h/∂f = |  d_x/r  d_y/r |                observe_jacobians
//!           |  d_y/q  −d_x/q  −1 |                | −d_y/q  d_x/q |
//!
//! g(x_r, z) = t + r·(cos(θ+b), sin(θ+b))                                          inverse_observe
//!
//! ∂g/∂x_r = | 1  0  −r·sin(θ+b) |          ∂g/∂z = | cos(θ+b)  −r·sin(θ+b) |       inverse_observe_jacobians
//!           | 0  1   r·cos(θ+b) |                  | sin(θ+b)   r·cos(θ+b) |
//!
//! ρ(x_r, f) = Rᵀ(θ)·d                                                             relative_position
//! ∂ρ/∂x_r = | −cos θ  −sin θ   ρ_y |       ∂ρ/∂f = Rᵀ(θ)                           relative_position_jacobians
//!           |  sin θ  −cos θ  −ρ_x |
//! ```
//!
//! The footprint `s_t` is the sector `{ρ : |ρ| ≤ R, |∠ρ| ≤ α}` in the sensor
//! frame ([`Sector`]).

use crate::gaussian::Gaussian2;
use crate::{GeometryError, Mat2, Mat2x3, Pose2, Vec2, wrap_angle};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A range–bearing measurement: `range` in metres, `bearing` in radians in
/// the robot frame, wrapped to `(−π, π]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RangeBearing {
    /// Range, metres.
    pub range: f64,
    /// Bearing, radians, counter-clockwise from the robot's heading.
    pub bearing: f64,
}

impl RangeBearing {
    /// A measurement from its two components.
    #[inline]
    pub const fn new(range: f64, bearing: f64) -> Self {
        Self { range, bearing }
    }

    /// The angle-aware difference `self − other` (the innovation `z − ẑ`).
    #[inline]
    pub fn difference(&self, other: &RangeBearing) -> Vec2 {
        Vec2::new(self.range - other.range, wrap_angle(self.bearing - other.bearing))
    }

    /// The measured point in the sensor frame.
    #[inline]
    pub fn to_local(&self) -> Vec2 {
        let (s, c) = self.bearing.sin_cos();
        Vec2::new(self.range * c, self.range * s)
    }
}

/// Below this range (metres) the measurement Jacobian is undefined.
pub const MIN_RANGE: f64 = 1e-9;

/// The measurement `h(x_r, f)` of feature `f` from pose `x_r`.
#[inline]
pub fn observe(pose: &Pose2, feature: &Vec2) -> RangeBearing {
    let dx = feature[0] - pose.x;
    let dy = feature[1] - pose.y;
    RangeBearing::new(dx.hypot(dy), wrap_angle(dy.atan2(dx) - pose.theta))
}

/// The Jacobians `(∂h/∂x_r, ∂h/∂f)` of [`observe`].
///
/// # Errors
/// [`GeometryError::OutOfRange`] when the feature is at the robot's position
/// (range below [`MIN_RANGE`]), where the bearing is undefined.
#[inline]
pub fn observe_jacobians(pose: &Pose2, feature: &Vec2) -> Result<(Mat2x3, Mat2), GeometryError> {
    let dx = feature[0] - pose.x;
    let dy = feature[1] - pose.y;
    let q = dx * dx + dy * dy;
    let r = q.sqrt();
    if !(r >= MIN_RANGE) {
        return Err(GeometryError::OutOfRange {
            what: "range from robot to feature",
            value: r,
            rule: "must be > 1e-9 m for the measurement Jacobian",
        });
    }
    let hr = Mat2x3::new(-dx / r, -dy / r, 0.0, dy / q, -dx / q, -1.0);
    let hf = Mat2::new(dx / r, dy / r, -dy / q, dx / q);
    Ok((hr, hf))
}

/// The inverse measurement `g(x_r, z)`: where a feature measured as `z` from `x_r` lies.
#[inline]
pub fn inverse_observe(pose: &Pose2, z: &RangeBearing) -> Vec2 {
    let (s, c) = (pose.theta + z.bearing).sin_cos();
    Vec2::new(pose.x + z.range * c, pose.y + z.range * s)
}

/// The Jacobians `(∂g/∂x_r, ∂g/∂z)` of [`inverse_observe`].
#[inline]
pub fn inverse_observe_jacobians(pose: &Pose2, z: &RangeBearing) -> (Mat2x3, Mat2) {
    let (s, c) = (pose.theta + z.bearing).sin_cos();
    let r = z.range;
    let gr = Mat2x3::new(1.0, 0.0, -r * s, 0.0, 1.0, r * c);
    let gz = Mat2::new(c, -r * s, s, r * c);
    (gr, gz)
}

/// The feature's position in the sensor frame, `ρ = Rᵀ(θ)(f − t)`.
#[inline]
pub fn relative_position(pose: &Pose2, feature: &Vec2) -> Vec2 {
    pose.to_local(feature)
}

/// The Jacobians `(∂ρ/∂x_r, ∂ρ/∂f)` of [`relative_position`].
#[inline]
pub fn relative_position_jacobians(pose: &Pose2, feature: &Vec2) -> (Mat2x3, Mat2) {
    let (s, c) = pose.theta.sin_cos();
    let rho = pose.to_local(feature);
    let jr = Mat2x3::new(-c, -s, rho[1], s, -c, -rho[0]);
    let jf = Mat2::new(c, s, -s, c);
    (jr, jf)
}

/// The sonar footprint: a circular sector of radius `range` and half-angle
/// `half_angle`, apex at the sensor, centred on its heading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sector {
    range: f64,
    half_angle: f64,
    cos_half: f64,
    sin_half: f64,
}

impl Sector {
    /// A footprint of radius `range` (metres, > 0) and half-angle
    /// `half_angle` (radians, within (0, π)).
    ///
    /// # Errors
    /// [`GeometryError::InvalidSector`] naming both values otherwise.
    pub fn new(range: f64, half_angle: f64) -> Result<Self, GeometryError> {
        if !(range > 0.0 && range.is_finite() && half_angle > 0.0 && half_angle < PI) {
            return Err(GeometryError::InvalidSector { range, half_angle });
        }
        let (sin_half, cos_half) = half_angle.sin_cos();
        Ok(Self { range, half_angle, cos_half, sin_half })
    }

    /// Radius, metres.
    #[inline]
    pub fn range(&self) -> f64 {
        self.range
    }

    /// Half-angle, radians.
    #[inline]
    pub fn half_angle(&self) -> f64 {
        self.half_angle
    }

    /// Area `α·R²`, square metres.
    #[inline]
    pub fn area(&self) -> f64 {
        self.half_angle * self.range * self.range
    }

    /// Whether a point given in the sensor frame lies in the closed sector.
    ///
    /// The angular test is `∠ρ ≤ α ⇔ ρ_x ≥ |ρ|·cos α`, done without a square
    /// root or an `atan2` so that Monte Carlo loops can call it per point.
    #[inline]
    pub fn contains_local(&self, p: &Vec2) -> bool {
        let r2 = p[0] * p[0] + p[1] * p[1];
        if r2 > self.range * self.range {
            return false;
        }
        let c2 = self.cos_half * self.cos_half;
        if self.cos_half >= 0.0 { p[0] >= 0.0 && p[0] * p[0] >= r2 * c2 } else { p[0] >= 0.0 || p[0] * p[0] <= r2 * c2 }
    }

    /// Whether the world point `p` lies in the footprint of a sensor at `pose`.
    #[inline]
    pub fn contains(&self, pose: &Pose2, p: &Vec2) -> bool {
        self.contains_local(&pose.to_local(p))
    }

    /// The smallest squared Mahalanobis distance, under the Gaussian `g`
    /// (in the sensor frame), from `g`'s mean to any point of the sector; 0
    /// when the mean is inside.
    ///
    /// The minimum of a convex quadratic over a closed set whose interior
    /// does not hold the quadratic's minimiser lies on the boundary: the two
    /// straight edges (closed form) and the arc (dense bracketing then golden
    /// section in bearing). A singular covariance is regularised by
    /// `1e-12·(1 + trace)` on the diagonal, so a point mass behaves as the
    /// limit of narrow Gaussians.
    pub fn mahalanobis_sq_to(&self, g: &Gaussian2) -> f64 {
        let mu = g.mean;
        if self.contains_local(&mu) {
            return 0.0;
        }
        let a = g.information_regularized();
        let quad = |p: &Vec2| {
            let d = p - mu;
            d.dot(&(a * d))
        };
        let mut best = f64::INFINITY;
        // Straight edges from the apex to R·(cos ±α, sin ±α).
        for sign in [1.0, -1.0] {
            let e = Vec2::new(self.range * self.cos_half, sign * self.range * self.sin_half);
            let eae = e.dot(&(a * e));
            let t = if eae > 0.0 { (e.dot(&(a * mu)) / eae).clamp(0.0, 1.0) } else { 0.0 };
            best = best.min(quad(&(e * t)));
        }
        // The arc: bracket on a grid of bearings, refine by golden section.
        let arc = |b: f64| {
            let (s, c) = b.sin_cos();
            quad(&Vec2::new(self.range * c, self.range * s))
        };
        const SAMPLES: usize = 33;
        let step = 2.0 * self.half_angle / (SAMPLES - 1) as f64;
        let mut best_i = 0;
        let mut best_arc = f64::INFINITY;
        for i in 0..SAMPLES {
            let v = arc(-self.half_angle + step * i as f64);
            if v < best_arc {
                best_arc = v;
                best_i = i;
            }
        }
        let mut lo = -self.half_angle + step * (best_i.saturating_sub(1)) as f64;
        let mut hi = (-self.half_angle + step * (best_i + 1) as f64).min(self.half_angle);
        let golden = 0.5 * (5f64.sqrt() - 1.0);
        let mut x1 = hi - golden * (hi - lo);
        let mut x2 = lo + golden * (hi - lo);
        let (mut f1, mut f2) = (arc(x1), arc(x2));
        for _ in 0..60 {
            if f1 < f2 {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - golden * (hi - lo);
                f1 = arc(x1);
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + golden * (hi - lo);
                f2 = arc(x2);
            }
            if hi - lo < 1e-12 {
                break;
            }
        }
        best.min(best_arc).min(f1).min(f2)
    }

    /// Whether the ellipse `{ρ : (ρ−μ)ᵀΣ⁻¹(ρ−μ) ≤ k}` of the Gaussian `g`
    /// (sensor frame) meets the footprint; `k = χ²₂(0.95) ≈ 5.991` gives the
    /// thesis' "95 % ellipse" test [3.3.2].
    pub fn ellipse_meets(&self, g: &Gaussian2, k: f64) -> bool {
        // Cheap rejection: the ellipse lies within √(k·λ_max) of its centre.
        let reach = (k * g.max_eigenvalue().max(0.0)).sqrt();
        if g.mean.norm() - reach > self.range {
            return false;
        }
        self.mahalanobis_sq_to(g) <= k
    }
}

/// The linearised Gaussian of a feature's position relative to the sensor,
/// `ρ ~ N(Rᵀ(θ)(f̄ − t̄), J·Σ·Jᵀ)` with `J = [∂ρ/∂x_r  ∂ρ/∂f]`, from the
/// joint marginal of robot and feature: `mean = (x, y, θ, f_x, f_y)` and its
/// 5×5 covariance `cov` (SPEC §7: the density `p_h(f)` relative to the
/// sensor, robot uncertainty included).
pub fn relative_gaussian(mean: &nalgebra::SVector<f64, 5>, cov: &nalgebra::SMatrix<f64, 5, 5>) -> Gaussian2 {
    let pose = Pose2::new(mean[0], mean[1], mean[2]);
    let f = Vec2::new(mean[3], mean[4]);
    let (jr, jf) = relative_position_jacobians(&pose, &f);
    let mut j = nalgebra::SMatrix::<f64, 2, 5>::zeros();
    j.fixed_view_mut::<2, 3>(0, 0).copy_from(&jr);
    j.fixed_view_mut::<2, 2>(0, 3).copy_from(&jf);
    let c = j * cov * j.transpose();
    Gaussian2::new_unchecked(relative_position(&pose, &f), (c + c.transpose()) * 0.5)
}
