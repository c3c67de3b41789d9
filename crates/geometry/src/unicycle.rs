//! The unicycle motion model: a velocity command `(v, ω)` held for `dt`.
//!
//! Wheeled robots driven by velocity commands (the UTIAS MRCLAM robots log
//! theirs at ~67 Hz) move on a circular arc while a command holds. With the
//! heading change `φ = ω·dt` the exact arc is a chord of length
//! `s = v·dt·S(φ/2)`, `S(a) = sin a / a`, along the mid-arc heading
//! `α = θ + φ/2`:
//!
//! ```text
//! f(x, u) = ( x + s·cos α,  y + s·sin α,  wrap(θ + φ) )
//!
//! F = ∂f/∂x = | 1  0  −s·sin α |     G = ∂f/∂(v, ω) = | dt·S·cos α   s_ω·cos α − s·sin α·dt/2 |
//!             | 0  1   s·cos α |                      | dt·S·sin α   s_ω·sin α + s·cos α·dt/2 |
//!             | 0  0   1       |                      | 0            dt                      |
//!
//! s_ω = ∂s/∂ω = v·dt·S′(φ/2)·dt/2,   S′(a) = (a·cos a − sin a)/a²
//!
//! P′ = F·P·Fᵀ + G·M·Gᵀ   (M: covariance of the command (v, ω))
//! ```
//!
//! This one formula covers the straight line (`ω = 0`, `S = 1`) without a
//! division by `ω`: for `|a| < 10⁻²`, `S` and `S′` are their Taylor series
//! (truncation below 10⁻²⁰), beyond it the closed forms. Holding a command
//! for `dt₁` and then for `dt₂` lands exactly where holding it for
//! `dt₁ + dt₂` does (the arc is a one-parameter group), which the tests use.
//!
//! Like the rest of this crate these are pure functions of their arguments;
//! they do not validate (a non-finite input gives a non-finite output, a
//! negative `dt` drives the arc backwards). [`propagate`] returns an exactly
//! symmetric covariance, positive semi-definite whenever `P` and `M` are.

use crate::{Mat2, Mat3, Pose2, wrap_angle};

/// 3×2 matrix: the Jacobian of a pose with respect to a `(v, ω)` command.
pub type Mat3x2 = nalgebra::Matrix3x2<f64>;

/// A velocity command: forward speed `v` (m/s) and turn rate `omega` (rad/s,
/// counter-clockwise positive).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UnicycleInput {
    /// Forward speed, m/s.
    pub v: f64,
    /// Turn rate, rad/s.
    pub omega: f64,
}

impl UnicycleInput {
    /// A command from its two components.
    #[inline]
    pub const fn new(v: f64, omega: f64) -> Self {
        Self { v, omega }
    }
}

/// Below this `|a| = |ω·dt/2|` the sinc and its derivative are Taylor series.
const SERIES_BELOW: f64 = 1e-2;

/// `S(a) = sin a / a` (1 at 0).
#[inline]
fn sinc(a: f64) -> f64 {
    if a.abs() < SERIES_BELOW {
        let a2 = a * a;
        1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0))
    } else {
        a.sin() / a
    }
}

/// `S′(a) = (a·cos a − sin a)/a²` (0 at 0).
#[inline]
fn sinc_derivative(a: f64) -> f64 {
    if a.abs() < SERIES_BELOW {
        let a2 = a * a;
        -a / 3.0 * (1.0 - a2 / 10.0 * (1.0 - a2 / 28.0 * (1.0 - a2 / 54.0)))
    } else {
        (a * a.cos() - a.sin()) / (a * a)
    }
}

/// The pose reached from `pose` by holding `input` for `dt` seconds (exact arc).
#[inline]
pub fn step(pose: &Pose2, input: &UnicycleInput, dt: f64) -> Pose2 {
    let half = 0.5 * input.omega * dt;
    let s = input.v * dt * sinc(half);
    let (sa, ca) = (pose.theta + half).sin_cos();
    Pose2::new(pose.x + s * ca, pose.y + s * sa, wrap_angle(pose.theta + 2.0 * half))
}

/// The displacement of one held command in the robot's own frame:
/// `step(identity, input, dt)`, so that `step(x, u, dt) = x ⊕ increment(u, dt)`.
#[inline]
pub fn increment(input: &UnicycleInput, dt: f64) -> Pose2 {
    step(&Pose2::identity(), input, dt)
}

/// The Jacobians `(F, G)` of [`step`] with respect to the pose and to the
/// command `(v, ω)`.
#[inline]
pub fn step_jacobians(pose: &Pose2, input: &UnicycleInput, dt: f64) -> (Mat3, Mat3x2) {
    let half = 0.5 * input.omega * dt;
    let sinc_half = sinc(half);
    let s = input.v * dt * sinc_half;
    let s_omega = input.v * dt * sinc_derivative(half) * 0.5 * dt;
    let (sa, ca) = (pose.theta + half).sin_cos();
    let f = Mat3::new(1.0, 0.0, -s * sa, 0.0, 1.0, s * ca, 0.0, 0.0, 1.0);
    let g = Mat3x2::new(
        dt * sinc_half * ca,
        s_omega * ca - s * sa * 0.5 * dt,
        dt * sinc_half * sa,
        s_omega * sa + s * ca * 0.5 * dt,
        0.0,
        dt,
    );
    (f, g)
}

/// One prediction of an EKF on the unicycle: the new mean [`step`] and the
/// covariance `F·P·Fᵀ + G·M·Gᵀ`, symmetrised (`(A + Aᵀ)/2`) so that it is
/// exactly symmetric. `input_cov` is the covariance `M` of `(v, ω)`.
pub fn propagate(pose: &Pose2, cov: &Mat3, input: &UnicycleInput, input_cov: &Mat2, dt: f64) -> (Pose2, Mat3) {
    let (f, g) = step_jacobians(pose, input, dt);
    let p = f * cov * f.transpose() + g * input_cov * g.transpose();
    (step(pose, input, dt), 0.5 * (p + p.transpose()))
}
