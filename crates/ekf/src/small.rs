//! Dense kernels for the small innovation matrices (`2k × 2k`, `k` ≤ a few),
//! row-major in plain slices: cheaper than a general library at this size.

/// The lower Cholesky factor of the symmetric positive-definite `a`
/// (`n × n`, row-major), or the failing pivot and its value.
pub fn cholesky(a: &[f64], n: usize) -> Result<Vec<f64>, (usize, f64)> {
    let mut l = vec![0.0; n * n];
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err((j, d));
        }
        let djj = d.sqrt();
        l[j * n + j] = djj;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s / djj;
        }
    }
    Ok(l)
}

/// Solves `L y = b` in place (`L` lower triangular, row-major).
pub fn forward_substitute(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Solves `Lᵀ x = y` in place.
pub(crate) fn backward_substitute(l: &[f64], n: usize, y: &mut [f64]) {
    for i in (0..n).rev() {
        let mut s = y[i];
        for k in i + 1..n {
            s -= l[k * n + i] * y[k];
        }
        y[i] = s / l[i * n + i];
    }
}

/// Solves `L Lᵀ x = b` in place.
pub(crate) fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    forward_substitute(l, n, b);
    backward_substitute(l, n, b);
}

/// The inverse of `L Lᵀ` (row-major `n × n`), column by column.
pub(crate) fn cholesky_inverse(l: &[f64], n: usize) -> Vec<f64> {
    let mut inv = vec![0.0; n * n];
    let mut e = vec![0.0; n];
    for c in 0..n {
        e.iter_mut().for_each(|x| *x = 0.0);
        e[c] = 1.0;
        cholesky_solve(l, n, &mut e);
        for r in 0..n {
            inv[r * n + c] = e[r];
        }
    }
    // Exactly symmetric, as the inverse of a symmetric matrix is.
    for r in 0..n {
        for c in r + 1..n {
            let v = 0.5 * (inv[r * n + c] + inv[c * n + r]);
            inv[r * n + c] = v;
            inv[c * n + r] = v;
        }
    }
    inv
}

/// `νᵀS⁻¹ν` of a 2×2 symmetric `S = [[a, b], [b, c]]` in closed form, or the
/// failing pivot and its value (`(0, a)` or `(1, det)`) when `S` is not
/// positive definite.
#[inline]
pub fn mahalanobis_sq_2x2(a: f64, b: f64, c: f64, nu: [f64; 2]) -> Result<f64, (usize, f64)> {
    let det = a * c - b * b;
    if !(a > 0.0 && det > 0.0) {
        return Err(if a > 0.0 { (1, det) } else { (0, a) });
    }
    Ok((c * nu[0] * nu[0] - 2.0 * b * nu[0] * nu[1] + a * nu[1] * nu[1]) / det)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_known_system() {
        // A = [[4, 2], [2, 3]], b = A·(1, −2) = (0, −4).
        let a = [4.0, 2.0, 2.0, 3.0];
        let l = cholesky(&a, 2).unwrap();
        assert!((l[0] - 2.0).abs() < 1e-15 && (l[2] - 1.0).abs() < 1e-15 && (l[3] - 2f64.sqrt()).abs() < 1e-15);
        let mut b = [0.0, -4.0];
        cholesky_solve(&l, 2, &mut b);
        assert!((b[0] - 1.0).abs() < 1e-14 && (b[1] + 2.0).abs() < 1e-14);
    }

    #[test]
    fn inverse_of_a_known_matrix() {
        // [[4, 2], [2, 3]]⁻¹ = [[3, −2], [−2, 4]] / 8.
        let l = cholesky(&[4.0, 2.0, 2.0, 3.0], 2).unwrap();
        let inv = cholesky_inverse(&l, 2);
        for (x, y) in inv.iter().zip([0.375, -0.25, -0.25, 0.5]) {
            assert!((x - y).abs() < 1e-15, "{inv:?}");
        }
    }

    #[test]
    fn reports_the_failing_pivot() {
        let a = [1.0, 2.0, 2.0, 1.0];
        assert_eq!(cholesky(&a, 2).unwrap_err().0, 1);
    }
}
