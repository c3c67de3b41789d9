//! # naps-geometry — poses, the sonar and Gaussians in the plane
//!
//! Everything NAPS computes happens in a flat world: an AUV with pose
//! `(x, y, θ)` (x East, y North, θ counter-clockwise from +x, metres and
//! radians) and point features. This crate holds the small, exact pieces of
//! math every other crate builds on, with their Jacobians:
//!
//! | thesis concept | here |
//! |---|---|
//! | pose compounding `x ⊕ u`, its Jacobians `J₁ = ∂(x⊕u)/∂x`, `J₂ = ∂(x⊕u)/∂u` | [`Pose2::compose`], [`Pose2::compose_jacobians`] |
//! | inverse pose `⊖x` | [`Pose2::inverse`] |
//! | angle wrapping to `(−π, π]` | [`wrap_angle`] |
//! | range–bearing measurement `z = h(x_r, f)` and `∂h/∂x_r`, `∂h/∂f` | [`sensor::observe`], [`sensor::observe_jacobians`] |
//! | inverse measurement `f = g(x_r, z)` and `∂g/∂x_r`, `∂g/∂z` | [`sensor::inverse_observe`], [`sensor::inverse_observe_jacobians`] |
//! | feature relative to the sensor `ρ = Rᵀ(θ)(f − t)` (the density `p_h(f)` of docs/MODEL.md lives in this frame) | [`sensor::relative_position`], [`sensor::relative_position_jacobians`] |
//! | sonar footprint `s_t`: a sector of range `R` and half-angle `α` | [`sensor::Sector`] |
//! | the area sensed during one measurement: the union of `k` sweeps' sectors along a step [3.3.1] | [`footprint::Footprint`] |
//! | "does the swept area meet the 95 % ellipse" [3.3.2] | [`sensor::Sector::ellipse_meets`], [`footprint::Footprint::ellipse_meets`] |
//! | 95 % ellipse of a 2-D Gaussian, Mahalanobis distance | [`gaussian::Gaussian2`] |
//! | Bhattacharyya distance `D_B` and coefficient `exp(−D_B)` of two pose Gaussians (angle-aware) [4.1.2] | [`gaussian::bhattacharyya_distance_pose`], [`gaussian::bhattacharyya_coefficient_pose`] |
//! | χ² quantiles for the gates | [`gaussian::chi2_quantile`] |
//! | unicycle arc `f(x, (v, ω), dt)`, `F = ∂f/∂x`, `G = ∂f/∂(v, ω)`, `P′ = FPFᵀ + GMGᵀ` | [`unicycle::step`], [`unicycle::step_jacobians`], [`unicycle::propagate`] |
//!
//! ## Design
//!
//! Poses, 2×3 Jacobians and 2×2 covariances are nalgebra *fixed-size* types:
//! they live on the stack, the compiler unrolls their loops, and their
//! dimensions are checked at compile time. The growing joint covariance of a
//! whole map is not here — it is the EKF crate's, in faer.
//!
//! Every function that can meet numerical trouble (a covariance that is not
//! positive definite, a sector with a non-positive range) returns a
//! [`GeometryError`] carrying the offending values; nothing here panics on
//! bad numbers.
//!
//! ## Features
//!
//! * `serde` (off by default): `Serialize`/`Deserialize` for [`Pose2`],
//!   [`RangeBearing`] and [`Sector`] (a sector is read back through
//!   [`Sector::new`], so it is validated). Without it the crate depends on
//!   nalgebra, statrs and thiserror only.
#![cfg_attr(docsrs, feature(doc_cfg))]

pub mod footprint;
pub mod gaussian;
mod noise;
mod pose;
pub mod sensor;
pub mod unicycle;

/// nalgebra, whose fixed-size types this crate's API takes and returns
/// (`naps_geometry::nalgebra::SMatrix`, …), so that a user needs no version
/// of their own.
pub use nalgebra;

/// The README's example, compiled and run as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

pub use footprint::Footprint;
pub use gaussian::{
    Ellipse, Gaussian2, bhattacharyya_coefficient, bhattacharyya_coefficient_pose, bhattacharyya_distance,
    bhattacharyya_distance_pose, chi2_quantile,
};
pub use pose::{Pose2, pose_difference, wrap_angle};
pub use sensor::{MeasurementNoise, RangeBearing, Sector};

/// 2-vector (a point or a displacement in the plane, metres).
pub type Vec2 = nalgebra::Vector2<f64>;
/// 3-vector, used for a pose as `(x, y, θ)`.
pub type Vec3 = nalgebra::Vector3<f64>;
/// 2×2 matrix (a planar covariance, a measurement Jacobian w.r.t. a feature).
pub type Mat2 = nalgebra::Matrix2<f64>;
/// 3×3 matrix (a pose covariance, a compounding Jacobian).
pub type Mat3 = nalgebra::Matrix3<f64>;
/// 2×3 matrix (a measurement Jacobian w.r.t. the robot pose).
pub type Mat2x3 = nalgebra::Matrix2x3<f64>;

/// What can go wrong in this crate; every variant carries the values that caused it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A covariance that must be positive definite is not.
    #[error("{what} is not positive definite (determinant {determinant:e}, entries {entries:?})")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
        /// Its determinant.
        determinant: f64,
        /// Its entries, row-major.
        entries: Vec<f64>,
    },
    /// A sensor footprint that is not a proper sector.
    #[error(
        "sensor footprint with range {range} and half-angle {half_angle} rad: range must be > 0 and half-angle within (0, π)"
    )]
    InvalidSector {
        /// Range, metres.
        range: f64,
        /// Half-angle, radians.
        half_angle: f64,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{what} is not finite: {value}")]
    NonFinite {
        /// Which value.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A probability or degrees-of-freedom argument out of range.
    #[error("{what} = {value}: {rule}")]
    OutOfRange {
        /// Which argument.
        what: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
}
