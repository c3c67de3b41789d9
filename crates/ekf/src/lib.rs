//! # naps-ekf — the EKF-SLAM estimate of one hypothesis
//!
//! Each leaf of the NAPS hypothesis tree carries one full EKF-SLAM estimate:
//! the robot pose and every feature it knows, with their joint Gaussian.
//! [`SlamState`] is that estimate. It knows the motion model (pose
//! compounding), the range–bearing measurement model and how to grow the map;
//! it knows nothing of data association, hypotheses or scores — a caller
//! says which feature a measurement belongs to, and the EKF does the algebra.
//!
//! ## State and covariance
//!
//! `x = [x, y, θ, f₁ₓ, f₁ᵧ, …, fₙₓ, fₙᵧ]`, dimension `3 + 2n`; feature `i`
//! lives at offset [`feature_offset`]`(i) = 3 + 2i`. The covariance `P` is a
//! dense column-major faer matrix, kept exactly symmetric after each step.
//!
//! ## The math, term by term
//!
//! | step | equation | function |
//! |---|---|---|
//! | predict | `x_r ← x_r ⊕ u`; `P_rr ← J₁P_rrJ₁ᵀ + J₂QJ₂ᵀ`; `P_rf ← J₁P_rf` | [`SlamState::predict`] |
//! | predicted measurement | `ẑ = h(x_r, f_i)`, `H = [H_r 0 … H_f … 0]`, `S = HPHᵀ + R` | [`SlamState::predict_measurement`] |
//! | joint innovation of pairings `(i₁,z₁)…(i_k,z_k)` | `ν = [z_a − ẑ_a]`, `S_J = H_J P H_Jᵀ + R_J`, `d² = νᵀS_J⁻¹ν` | [`SlamState::joint_innovation`] |
//! | update (Joseph form) | `K = PH_JᵀS_J⁻¹`; `x ← x + Kν`; `P ← (I−KH)P(I−KH)ᵀ + KRKᵀ` | [`SlamState::update`]; into a new state, in one pass: [`SlamState::updated_copy`] |
//! | augment with a new feature | `f = g(x_r, z)`; `P_ff = G_rP_rrG_rᵀ + G_zRG_zᵀ`; `P_f· = G_rP_r·` | [`SlamState::augment`] |
//! | posterior marginal without updating | `x_I + K_Iν`, `P_II − K_I S_J K_Iᵀ` | [`JointInnovation::posterior_marginal`] |
//!
//! ### Why the Joseph form is evaluated expanded
//!
//! `H` touches only the robot and the paired features, so `M = PHᵀ` costs
//! `O(n·k)`. Expanding the Joseph form with `M`,
//! `(I−KH)P(I−KH)ᵀ + KRKᵀ = P − KMᵀ − MKᵀ + K·S·Kᵀ`,
//! keeps its defining property — for *any* gain `K = K* + E` the result is
//! the optimal posterior plus the PSD term `E·S·Eᵀ`, so rounding in `K`
//! cannot make `P` indefinite to first order — at `O(n²k)` instead of the
//! `O(n³)` of forming `I − KH`. The result is symmetrised exactly.
//! Second-order rounding remains: where an update or a prediction removes
//! (almost) all of a variance, it can land a few ulps below zero; `update`
//! and `predict` clamp such a diagonal entry at 0 and change nothing else
//! (the case that found it is in `docs/CHANGELOG.md`).
//!
//! ### What the update does not touch
//!
//! An a-priori feature that no update has correlated with the robot has
//! exactly zero covariance with every other entry, and its rows of `M`, `K`
//! and `E` are exact zeros: its columns of `P` take only zero products. The
//! update skips such a column (the work is `O(n·n_a·k)` for `n_a` entries
//! in play instead of `O(n²k)`: on a 10 × 10 field about 74 of 230), and
//! leaves every entry as subtracting those zeros would — the sign of an
//! entry that is `−0.0` aside (docs/REPRODUCIBILITY.md).
//!
//! ## Where each part lives
//!
//! | module | what |
//! |---|---|
//! | `state` | [`SlamState`]: construction, accessors and marginals, [`SlamState::predict`], [`SlamState::check_covariance`] |
//! | `measurement` | [`PredictedMeasurement`], [`Pairing`], [`SlamState::predict_measurement`] (also from a mounted sensor) |
//! | `innovation` | [`JointInnovation`], [`SlamState::joint_innovation`] |
//! | `posterior` | [`JointInnovation::posterior_marginal`], [`PosteriorView`] |
//! | `update` | [`SlamState::update`], [`SlamState::updated_copy`], [`SlamState::augment`] |
//! | `stamp` | [`StateStamp`]: which state, at which revision, an innovation belongs to |
//! | `validate` | the checks of covariance inputs ([`SlamState::from_joint`], [`SlamState::new`], [`SlamState::add_prior_feature`]) and their tolerances |
//!
//! ## Errors, not panics
//!
//! A singular innovation covariance, a feature index out of range or a
//! non-finite input is an [`EkfError`] value carrying the numbers; the state
//! is left unchanged when an operation fails.

mod error;
mod innovation;
mod measurement;
mod posterior;
mod small;
pub mod stamp;
mod state;
mod update;
mod validate;

pub use error::EkfError;
pub use innovation::JointInnovation;
pub use measurement::{Pairing, PredictedMeasurement};
pub use posterior::PosteriorView;
pub use stamp::StateStamp;
pub use state::SlamState;
pub use validate::{PSD_TOLERANCE, SYMMETRY_TOLERANCE};

/// The dense kernels of the innovation tests — Cholesky factor, forward
/// substitution, the closed-form 2×2 distance — public so that another
/// estimator gates with the same floating-point operations as the tree
/// (`naps-baselines` does) instead of a copy of them.
pub mod kernels {
    pub use crate::small::{cholesky, forward_substitute, mahalanobis_sq_2x2};
}

/// faer, whose `MatRef` is the joint covariance ([`SlamState::covariance`],
/// [`SlamState::from_joint`]).
pub use faer;
/// nalgebra, whose fixed-size matrices are this crate's small blocks
/// (`SVector`, `SMatrix`, `Matrix3x2` in the marginals).
pub use nalgebra;
/// The geometry crate, whose `Pose2`, `RangeBearing`, `Gaussian2`, `Mat2`,
/// `Mat3` this crate's API takes.
pub use naps_geometry;

/// Offset of feature `i` in the state vector.
#[inline]
pub const fn feature_offset(i: usize) -> usize {
    3 + 2 * i
}

/// The README's example, compiled and run as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
