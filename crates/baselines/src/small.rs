//! The squared Mahalanobis distance `νᵀS⁻¹ν` of a small dense SPD system,
//! through `naps-ekf`'s own kernels (`naps_ekf::kernels`: Cholesky `S = LLᵀ`,
//! `w = L⁻¹ν`, `d² = |w|²`), so the baselines gate exactly as the tree does.

pub(crate) use naps_ekf::kernels::mahalanobis_sq_2x2 as mahalanobis_sq_2;
use naps_ekf::kernels::{cholesky, forward_substitute};

/// `νᵀS⁻¹ν` for the row-major `dim × dim` matrix `s` and `nu` (overwritten
/// by `L⁻¹ν`).
///
/// # Errors
/// `(pivot, value)` of the first non-positive (or non-finite) pivot.
pub(crate) fn mahalanobis_sq(s: &[f64], nu: &mut [f64], dim: usize) -> Result<f64, (usize, f64)> {
    debug_assert_eq!(s.len(), dim * dim);
    debug_assert_eq!(nu.len(), dim);
    let l = cholesky(s, dim)?;
    forward_substitute(&l, dim, nu);
    Ok(nu.iter().map(|w| w * w).sum())
}
