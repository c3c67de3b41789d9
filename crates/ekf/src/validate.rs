//! Checks of covariance inputs: finite entries, non-negative variances,
//! symmetry and positive semi-definiteness, each failure a typed error that
//! names the entry.
//!
//! ## Tolerances
//!
//! A covariance computed in double precision is symmetric and positive
//! semi-definite only to rounding: mirrored entries computed by different
//! sums of products differ by a few `n·ε` relative (`ε = 2.2·10⁻¹⁶`, `n` the
//! dimension), and an exactly singular covariance (a fully correlated pair, a
//! known quantity) has eigenvalues a few `n·ε` below zero. Both tolerances
//! are relative to the entries' own scale, so they do not depend on units
//! (m² beside rad²):
//!
//! * symmetry: `|P_ij − P_ji| ≤ SYMMETRY_TOLERANCE·√(P_ii·P_jj)`, the
//!   Cauchy–Schwarz bound of `|P_ij|` — 10⁻⁹ accepts the rounding of any
//!   computed covariance up to `n ≈ 10⁵` and ten significant digits of a
//!   printed one, and refuses a matrix that is not symmetric;
//! * semi-definiteness: with `D = diag(√P_ii)` (1 where `P_ii = 0`), the
//!   Cholesky factorisation of `D⁻¹PD⁻¹ + PSD_TOLERANCE·I` must succeed. For
//!   positive variances `D⁻¹PD⁻¹` is the correlation matrix, so this says its
//!   smallest eigenvalue is at least −10⁻⁹: a matrix that is PSD to rounding
//!   passes, one with a correlation beyond ±1 (`P_ij² > P_ii·P_jj`, say
//!   correlation 1 + 10⁻⁶) fails at the index that shows it.
//!
//! The stored covariance is then the exact symmetric part `(P + Pᵀ)/2`.

use crate::{EkfError, small};

/// Mirrored entries of a covariance input may differ by this times `√(P_ii·P_jj)`.
pub const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// The smallest eigenvalue a covariance input's correlation matrix may have is `−PSD_TOLERANCE`.
pub const PSD_TOLERANCE: f64 = 1e-9;

/// The rule named by a failing pivot.
const PIVOT_RULE: &str = "the Cholesky pivot of D⁻¹PD⁻¹ + 1e-9·I (D = √diag P)";

/// The symmetric part of a mirrored pair, exact when they are equal.
#[inline]
pub(crate) fn symmetric_part(a: f64, b: f64) -> f64 {
    if a == b { a } else { 0.5 * a + 0.5 * b }
}

/// Checks the `n × n` covariance input `at(i, j)` (see the module docs).
///
/// # Errors
/// [`EkfError::NonFiniteEntry`], [`EkfError::NotPositiveSemiDefinite`] (a
/// negative variance, or a failing pivot), [`EkfError::Asymmetric`].
pub(crate) fn check_covariance_input(
    what: &'static str,
    n: usize,
    at: impl Fn(usize, usize) -> f64,
) -> Result<(), EkfError> {
    for j in 0..n {
        for i in 0..n {
            let value = at(i, j);
            if !value.is_finite() {
                return Err(EkfError::NonFiniteEntry { what, row: i, col: j, value });
            }
        }
    }
    for i in 0..n {
        let value = at(i, i);
        if value < 0.0 {
            return Err(EkfError::NotPositiveSemiDefinite { what, index: i, value, rule: "the variance" });
        }
    }
    let sd: Vec<f64> = (0..n).map(|i| at(i, i).sqrt()).collect();
    for j in 0..n {
        for i in 0..j {
            let (upper, lower) = (at(i, j), at(j, i));
            let allowed = SYMMETRY_TOLERANCE * sd[i] * sd[j];
            // Entries are finite here; a difference that overflows is refused too.
            if (upper - lower).abs() > allowed {
                return Err(EkfError::Asymmetric { what, row: i, col: j, upper, lower, allowed });
            }
        }
    }
    // Cholesky of the scaled matrix plus the tolerance (row-major; the
    // factorisation reads the lower triangle).
    let inv: Vec<f64> = sd.iter().map(|&s| if s > 0.0 { 1.0 / s } else { 1.0 }).collect();
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            a[i * n + j] = symmetric_part(at(i, j), at(j, i)) * inv[i] * inv[j];
        }
        a[i * n + i] += PSD_TOLERANCE;
    }
    small::cholesky(&a, n).map(|_| ()).map_err(|(index, value)| EkfError::NotPositiveSemiDefinite {
        what,
        index,
        value,
        rule: PIVOT_RULE,
    })
}
