//! The EKF's error type: every variant carries the values that caused it.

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
