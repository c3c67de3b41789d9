//! The EKF's error type: every variant carries the values that caused it.

use crate::StateStamp;
use naps_geometry::GeometryError;

/// What can go wrong in the EKF; every variant carries the values that caused it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EkfError {
    /// A geometric computation failed (e.g. a feature at the robot's position).
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// A matrix that must be positive definite is not (e.g. an innovation covariance).
    #[error("{what} is not positive definite (pivot {pivot} = {value:e} at dimension {dim})")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
        /// The failing Cholesky pivot.
        pivot: usize,
        /// Its value.
        value: f64,
        /// The matrix' dimension.
        dim: usize,
    },
    /// A feature index beyond the map.
    #[error("feature {feature} does not exist (the state has {n_features} features)")]
    NoSuchFeature {
        /// The index asked for.
        feature: usize,
        /// How many features there are.
        n_features: usize,
    },
    /// The same feature paired twice in one joint innovation.
    #[error("feature {feature} is paired with two measurements")]
    DuplicateFeature {
        /// The feature.
        feature: usize,
    },
    /// An input or a result that must be finite is not.
    #[error("{what} is not finite: {value}")]
    NonFinite {
        /// Which value.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A predicted measurement or joint innovation used with a state other
    /// than the one it was computed from, or with that state after it
    /// changed (see [`StateStamp`]).
    #[error(
        "{what} was computed from {computed_from}, but this is {state}: it belongs to another state, or the state has changed since (predict, update, augment)"
    )]
    StaleInnovation {
        /// What was refused.
        what: &'static str,
        /// The stamp it carries.
        computed_from: StateStamp,
        /// The stamp of the state it was given to.
        state: StateStamp,
    },
    /// An input of the wrong shape.
    #[error("{what} is {rows} × {cols}: {rule}")]
    BadShape {
        /// Which input.
        what: &'static str,
        /// Its rows (its length for a vector).
        rows: usize,
        /// Its columns (1 for a vector).
        cols: usize,
        /// The rule it breaks.
        rule: String,
    },
    /// A matrix or vector input with a NaN or infinite entry.
    #[error("{what}[{row}, {col}] is not finite: {value}")]
    NonFiniteEntry {
        /// Which input.
        what: &'static str,
        /// Row (the index, for a vector).
        row: usize,
        /// Column (0 for a vector).
        col: usize,
        /// The entry.
        value: f64,
    },
    /// A covariance input whose mirrored entries differ by more than the
    /// tolerance [`crate::SYMMETRY_TOLERANCE`]`·√(P_ii·P_jj)`.
    #[error(
        "{what} is not symmetric: [{row}, {col}] = {upper:e} but [{col}, {row}] = {lower:e} (allowed difference {allowed:e})"
    )]
    Asymmetric {
        /// Which input.
        what: &'static str,
        /// Row of the entry above the diagonal.
        row: usize,
        /// Its column.
        col: usize,
        /// `P[row, col]`.
        upper: f64,
        /// `P[col, row]`.
        lower: f64,
        /// The difference allowed there.
        allowed: f64,
    },
    /// A covariance input that is not positive semi-definite: a negative
    /// variance, or a failing pivot of the Cholesky factorisation of the
    /// scaled matrix plus [`crate::PSD_TOLERANCE`] (see
    /// [`SlamState::from_joint`](crate::SlamState::from_joint)).
    #[error("{what} is not positive semi-definite: {rule} at index {index} is {value:e}")]
    NotPositiveSemiDefinite {
        /// Which input.
        what: &'static str,
        /// The state index (the variance's, or the failing pivot's).
        index: usize,
        /// The negative variance, or the failing pivot of the scaled matrix.
        value: f64,
        /// Which test failed.
        rule: &'static str,
    },
    /// A covariance lost symmetry or has a negative variance.
    #[error("covariance is not symmetric positive semi-definite: {detail}")]
    BadCovariance {
        /// What was found.
        detail: String,
    },
}

pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<(), EkfError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(EkfError::NonFinite { what, value }),
        None => Ok(()),
    }
}
