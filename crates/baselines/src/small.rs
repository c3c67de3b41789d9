//! The squared Mahalanobis distance `νᵀS⁻¹ν` of a small dense SPD system by
//! Cholesky factorisation and forward substitution (`S = LLᵀ`, `w = L⁻¹ν`,
//! `d² = |w|²`), the way `naps-ekf` computes a joint innovation's.

/// `νᵀS⁻¹ν` for the row-major `dim × dim` matrix `s` (overwritten by its
/// lower Cholesky factor) and `nu` (overwritten by `L⁻¹ν`).
///
/// # Errors
/// `(pivot, value)` of the first non-positive (or non-finite) pivot.
pub(crate) fn mahalanobis_sq(s: &mut [f64], nu: &mut [f64], dim: usize) -> Result<f64, (usize, f64)> {
    debug_assert_eq!(s.len(), dim * dim);
    debug_assert_eq!(nu.len(), dim);
    for j in 0..dim {
        let mut d = s[j * dim + j];
        for k in 0..j {
            d -= s[j * dim + k] * s[j * dim + k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err((j, d));
        }
        let d = d.sqrt();
        s[j * dim + j] = d;
        for i in j + 1..dim {
            let mut v = s[i * dim + j];
            for k in 0..j {
                v -= s[i * dim + k] * s[j * dim + k];
            }
            s[i * dim + j] = v / d;
        }
    }
    for i in 0..dim {
        let mut v = nu[i];
        for k in 0..i {
            v -= s[i * dim + k] * nu[k];
        }
        nu[i] = v / s[i * dim + i];
    }
    Ok(nu.iter().map(|w| w * w).sum())
}

/// `νᵀS⁻¹ν` of a 2×2 SPD `S = [[a, b], [b, c]]` in closed form, as
/// `naps_ekf::PredictedMeasurement::mahalanobis_sq` computes it.
///
/// # Errors
/// `(pivot, value)` as [`mahalanobis_sq`] when `S` is not positive definite.
pub(crate) fn mahalanobis_sq_2(a: f64, b: f64, c: f64, nu: [f64; 2]) -> Result<f64, (usize, f64)> {
    let det = a * c - b * b;
    if !(a > 0.0 && det > 0.0) {
        return Err(if a > 0.0 { (1, det) } else { (0, a) });
    }
    Ok((c * nu[0] * nu[0] - 2.0 * b * nu[0] * nu[1] + a * nu[1] * nu[1]) / det)
}
