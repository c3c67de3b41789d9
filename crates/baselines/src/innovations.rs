//! What an association strategy needs of a scan and a map: the individual
//! and the joint squared Mahalanobis distance of pairings. Two sources:
//! [`MatrixPrediction`] (predictions given as `h` and `HPHᵀ`, the form of the
//! reference implementation) and [`crate::StatePrediction`] (a `SlamState`).

use crate::{BaselineError, small};
use naps_geometry::{Mat2, RangeBearing};

/// The innovations of measurements `j = 0 … m−1` against features
/// `f = 0 … n−1`: `ν_jf = z_j − ẑ_jf` with covariance `S_jf`, and the
/// stacked innovation of a set of pairings with its joint covariance `S_J`.
pub trait Innovations {
    /// `m`, the number of measurements.
    fn n_measurements(&self) -> usize;

    /// `n`, the number of features.
    fn n_features(&self) -> usize;

    /// The individual statistic `ν_jfᵀ S_jf⁻¹ ν_jf`.
    ///
    /// # Errors
    /// An index out of range, or a prediction that cannot be made (`S_jf`
    /// not positive definite, a feature at the sensor).
    fn individual_sq(&self, j: usize, f: usize) -> Result<f64, BaselineError>;

    /// The joint statistic `νᵀS_J⁻¹ν` of the pairings `(j_a, f_a)`
    /// (distinct measurements, distinct features), `ν = [ν_{j_a f_a}]`
    /// stacked in the order given; `0` for no pairings.
    ///
    /// # Errors
    /// A duplicate or out-of-range index, or `S_J` not positive definite.
    fn joint_sq(&self, pairings: &[(usize, usize)]) -> Result<f64, BaselineError>;
}

impl<T: Innovations + ?Sized> Innovations for &T {
    fn n_measurements(&self) -> usize {
        (**self).n_measurements()
    }
    fn n_features(&self) -> usize {
        (**self).n_features()
    }
    fn individual_sq(&self, j: usize, f: usize) -> Result<f64, BaselineError> {
        (**self).individual_sq(j, f)
    }
    fn joint_sq(&self, pairings: &[(usize, usize)]) -> Result<f64, BaselineError> {
        (**self).joint_sq(pairings)
    }
}

/// Checks a set of pairings against `m` measurements and `n` features.
pub(crate) fn check_pairings(pairings: &[(usize, usize)], m: usize, n: usize) -> Result<(), BaselineError> {
    for (a, &(j, f)) in pairings.iter().enumerate() {
        if j >= m || f >= n {
            return Err(BaselineError::OutOfRange { measurement: j, feature: f, measurements: m, features: n });
        }
        if let Some(&(_, g)) = pairings[..a].iter().find(|&&(i, g)| i == j || g == f) {
            return Err(if g == f {
                BaselineError::Duplicate { what: "feature", index: f }
            } else {
                BaselineError::Duplicate { what: "measurement", index: j }
            });
        }
    }
    Ok(())
}

fn finite(what: &'static str, mut values: impl Iterator<Item = f64>) -> Result<(), BaselineError> {
    match values.find(|x| !x.is_finite()) {
        Some(value) => Err(BaselineError::NonFinite { what, value }),
        None => Ok(()),
    }
}

/// Predictions given as matrices, as the reference implementation takes
/// them: the predicted measurement `ẑ_f = h_f` of every feature, the
/// `2n × 2n` matrix `HPHᵀ` of the predictions' joint covariance, the
/// measurements `z_j` and their noise `R_j`. Then
/// `ν_jf = z_j − h_f` (bearing wrapped), `S_jf = [HPHᵀ]_ff + R_j` and, for
/// pairings `(j_a, f_a)`, `[S_J]_ab = [HPHᵀ]_{f_a f_b} + δ_ab R_{j_a}`.
///
/// All measurements share one sensor pose (one `h` per feature); a scan
/// taken from several mounts is a [`crate::StatePrediction`].
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixPrediction {
    h: Vec<RangeBearing>,
    /// `HPHᵀ`, row-major, exactly symmetric.
    hph: Vec<f64>,
    z: Vec<RangeBearing>,
    r: Vec<Mat2>,
}

impl MatrixPrediction {
    /// Predictions `h` (one per feature), their joint covariance `hph`
    /// (`2n × 2n`, row-major, symmetric to `1e-12` of its largest entry;
    /// it is symmetrised), measurements `z` with noise `r` (one per
    /// measurement).
    ///
    /// # Errors
    /// [`BaselineError::Shape`] for inconsistent lengths,
    /// [`BaselineError::NonFinite`] for a non-finite input,
    /// [`BaselineError::Invalid`] for an asymmetric `hph` or `R_j`.
    pub fn new(h: Vec<RangeBearing>, hph: Vec<f64>, z: Vec<RangeBearing>, r: Vec<Mat2>) -> Result<Self, BaselineError> {
        let d = 2 * h.len();
        if hph.len() != d * d {
            return Err(BaselineError::Shape { what: "HPHᵀ (2n × 2n)", got: hph.len(), expected: d * d });
        }
        if r.len() != z.len() {
            return Err(BaselineError::Shape {
                what: "measurement noises (one per measurement)",
                got: r.len(),
                expected: z.len(),
            });
        }
        finite("predicted measurement", h.iter().flat_map(|p| [p.range, p.bearing]))?;
        finite("measurement", z.iter().flat_map(|p| [p.range, p.bearing]))?;
        finite("HPHᵀ", hph.iter().copied())?;
        finite("measurement noise", r.iter().flat_map(|m| m.iter().copied().collect::<Vec<_>>()))?;
        let scale = hph.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let mut hph = hph;
        for i in 0..d {
            for k in 0..i {
                let (a, b) = (hph[i * d + k], hph[k * d + i]);
                if (a - b).abs() > 1e-12 * scale {
                    return Err(BaselineError::Invalid {
                        what: "HPHᵀ asymmetry",
                        value: a - b,
                        rule: "must be symmetric",
                    });
                }
                let mean = 0.5 * (a + b);
                hph[i * d + k] = mean;
                hph[k * d + i] = mean;
            }
        }
        if let Some(m) = r.iter().find(|m| m[(0, 1)] != m[(1, 0)]) {
            return Err(BaselineError::Invalid {
                what: "measurement noise asymmetry",
                value: m[(0, 1)] - m[(1, 0)],
                rule: "must be symmetric",
            });
        }
        Ok(MatrixPrediction { h, hph, z, r })
    }

    /// The predicted measurements `h_f`.
    #[inline]
    pub fn predictions(&self) -> &[RangeBearing] {
        &self.h
    }

    /// The measurements `z_j`.
    #[inline]
    pub fn measurements(&self) -> &[RangeBearing] {
        &self.z
    }

    #[inline]
    fn hph(&self, f: usize, g: usize, r: usize, c: usize) -> f64 {
        self.hph[(2 * f + r) * 2 * self.h.len() + 2 * g + c]
    }
}

impl Innovations for MatrixPrediction {
    fn n_measurements(&self) -> usize {
        self.z.len()
    }

    fn n_features(&self) -> usize {
        self.h.len()
    }

    fn individual_sq(&self, j: usize, f: usize) -> Result<f64, BaselineError> {
        check_pairings(&[(j, f)], self.z.len(), self.h.len())?;
        let nu = self.z[j].difference(&self.h[f]);
        let r = &self.r[j];
        let (a, b, c) =
            (self.hph(f, f, 0, 0) + r[(0, 0)], self.hph(f, f, 0, 1) + r[(0, 1)], self.hph(f, f, 1, 1) + r[(1, 1)]);
        small::mahalanobis_sq_2(a, b, c, [nu[0], nu[1]]).map_err(|(pivot, value)| BaselineError::NotPositiveDefinite {
            what: "innovation covariance S",
            pivot,
            value,
            dim: 2,
        })
    }

    fn joint_sq(&self, pairings: &[(usize, usize)]) -> Result<f64, BaselineError> {
        check_pairings(pairings, self.z.len(), self.h.len())?;
        let k2 = 2 * pairings.len();
        let mut nu = vec![0.0; k2];
        let mut s = vec![0.0; k2 * k2];
        for (a, &(j, f)) in pairings.iter().enumerate() {
            let v = self.z[j].difference(&self.h[f]);
            nu[2 * a] = v[0];
            nu[2 * a + 1] = v[1];
            for (b, &(_, g)) in pairings.iter().enumerate() {
                for r in 0..2 {
                    for c in 0..2 {
                        let noise = if a == b { self.r[j][(r, c)] } else { 0.0 };
                        s[(2 * a + r) * k2 + 2 * b + c] = self.hph(f, g, r, c) + noise;
                    }
                }
            }
        }
        small::mahalanobis_sq(&s, &mut nu, k2).map_err(|(pivot, value)| BaselineError::NotPositiveDefinite {
            what: "joint innovation covariance S_J",
            pivot,
            value,
            dim: k2,
        })
    }
}
