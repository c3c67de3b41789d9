//! SE(2) poses and their compounding.
//!
//! With `x = (x, y, θ)` and a relative displacement `u = (u_x, u_y, u_θ)`
//! expressed in the frame of `x`:
//!
//! ```text
//! x ⊕ u = ( x + cos θ·u_x − sin θ·u_y,
//!           y + sin θ·u_x + cos θ·u_y,
//!           wrap(θ + u_θ) )
//!
//! J₁ = ∂(x⊕u)/∂x = | 1  0  −sin θ·u_x − cos θ·u_y |      J₂ = ∂(x⊕u)/∂u = | cos θ  −sin θ  0 |
//!                  | 0  1   cos θ·u_x − sin θ·u_y |                        | sin θ   cos θ  0 |
//!                  | 0  0   1                     |                        |   0       0    1 |
//!
//! ⊖x = ( −cos θ·x − sin θ·y,  sin θ·x − cos θ·y,  −θ )
//! ```

use crate::{Mat3, Vec2, Vec3};
use std::f64::consts::PI;

/// Wraps an angle to `(−π, π]`.
///
/// A non-finite input gives NaN; callers validate their inputs.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    if (-PI..=PI).contains(&a) && a != -PI {
        return a;
    }
    let two_pi = 2.0 * PI;
    let r = a - two_pi * ((a - PI) / two_pi).ceil();
    // Rounding (of the quotient or of the product) can land on or just past
    // either end: −π itself must map to π, and a result a few ulps above π
    // (e.g. for a = −157π) must come back into (−π, π].
    if r <= -PI {
        r + two_pi
    } else if r > PI {
        r - two_pi
    } else {
        r
    }
}

/// A pose in the plane: position `(x, y)` in metres, heading `theta` in radians
/// (counter-clockwise from +x, East).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pose2 {
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Heading, radians, counter-clockwise from East.
    pub theta: f64,
}

impl Pose2 {
    /// A pose from its three components (the heading is stored as given).
    #[inline]
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// The identity pose (origin, heading East).
    #[inline]
    pub const fn identity() -> Self {
        Self::new(0.0, 0.0, 0.0)
    }

    /// The relative displacement of one robot step [docs/MODEL.md]: turn by `phi`,
    /// then advance `delta` along the new heading, i.e.
    /// `u = (δ·cos φ, δ·sin φ, φ)`.
    #[inline]
    pub fn turn_then_advance(phi: f64, delta: f64) -> Self {
        Self::new(delta * phi.cos(), delta * phi.sin(), phi)
    }

    /// The step that steers this pose toward `goal`: turn toward it, by at
    /// most `max_turn`, then advance by the distance to it, at most
    /// `max_step` ([`Pose2::turn_then_advance`]); the identity at the goal.
    /// The mission loop steers its ML pose with it, and the active planner
    /// predicts its legs with the same call.
    pub fn steer_toward(&self, goal: &Vec2, max_turn: f64, max_step: f64) -> Self {
        let d = goal - self.position();
        let dist = d.norm();
        if dist == 0.0 {
            return Self::identity();
        }
        let phi = wrap_angle(d[1].atan2(d[0]) - self.theta).clamp(-max_turn, max_turn);
        Self::turn_then_advance(phi, dist.min(max_step))
    }

    /// The pose as a vector `(x, y, θ)`.
    #[inline]
    pub fn to_vector(&self) -> Vec3 {
        Vec3::new(self.x, self.y, self.theta)
    }

    /// A pose from a vector `(x, y, θ)`.
    #[inline]
    pub fn from_vector(v: &Vec3) -> Self {
        Self::new(v[0], v[1], v[2])
    }

    /// The position `(x, y)`.
    #[inline]
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// Compounding `self ⊕ u`: the pose reached by applying the displacement
    /// `u`, expressed in `self`'s frame. The heading is wrapped.
    #[inline]
    pub fn compose(&self, u: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(self.x + c * u.x - s * u.y, self.y + s * u.x + c * u.y, wrap_angle(self.theta + u.theta))
    }

    /// The Jacobians `(J₁, J₂)` of `self ⊕ u` with respect to `self` and to `u`.
    #[inline]
    pub fn compose_jacobians(&self, u: &Pose2) -> (Mat3, Mat3) {
        let (s, c) = self.theta.sin_cos();
        let j1 = Mat3::new(1.0, 0.0, -s * u.x - c * u.y, 0.0, 1.0, c * u.x - s * u.y, 0.0, 0.0, 1.0);
        let j2 = Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        (j1, j2)
    }

    /// The inverse pose `⊖self`, so that `self ⊕ (⊖self)` is the identity.
    #[inline]
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(-c * self.x - s * self.y, s * self.x - c * self.y, wrap_angle(-self.theta))
    }

    /// A world point expressed in this pose's frame: `Rᵀ(θ)(p − t)`.
    #[inline]
    pub fn to_local(&self, p: &Vec2) -> Vec2 {
        let (s, c) = self.theta.sin_cos();
        let dx = p[0] - self.x;
        let dy = p[1] - self.y;
        Vec2::new(c * dx + s * dy, -s * dx + c * dy)
    }

    /// A point given in this pose's frame expressed in the world: `t + R(θ)·q`.
    #[inline]
    pub fn to_global(&self, q: &Vec2) -> Vec2 {
        let (s, c) = self.theta.sin_cos();
        Vec2::new(self.x + c * q[0] - s * q[1], self.y + s * q[0] + c * q[1])
    }

    /// True when all three components are finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

/// The angle-aware difference `a − b` of two poses: `(a.x − b.x, a.y − b.y, wrap(a.θ − b.θ))`.
#[inline]
pub fn pose_difference(a: &Pose2, b: &Pose2) -> Vec3 {
    Vec3::new(a.x - b.x, a.y - b.y, wrap_angle(a.theta - b.theta))
}
