//! The measurement noise of a range–bearing sensor and its one check.

use crate::{GeometryError, Mat2};

/// The measurement noise of a range–bearing sensor: `R`, with the range
/// variance growing with range, `σ_r(ρ)² = R_rr + (c·ρ)²`. The one place of
/// this formula: the tree (`TreeConfig::noise_at`), the single-hypothesis
/// baselines and the particle filter all evaluate it here. For gating, `ρ` is
/// the distance from the sensor to the feature's mean; for a new feature, the
/// measured range. [`MeasurementNoise::validate`] is its one check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasurementNoise {
    /// `R` at range 0: the covariance of `(range, bearing)`, m², rad².
    pub r: Mat2,
    /// `c`, metres of range σ per metre of range (0: constant `R`).
    pub range_per_metre: f64,
}

impl MeasurementNoise {
    /// A constant `R`.
    #[inline]
    pub const fn constant(r: Mat2) -> Self {
        MeasurementNoise { r, range_per_metre: 0.0 }
    }

    /// Checks the noise: `R` finite, exactly symmetric and positive
    /// semi-definite (non-negative variances and determinant, to rounding);
    /// `c` finite and non-negative. The one check of it: the tree
    /// (`HypothesisTree::new`), the single-hypothesis baselines and the
    /// particle filter call it.
    ///
    /// # Errors
    /// [`GeometryError::NonFinite`] or [`GeometryError::OutOfRange`] naming
    /// the entry (`noise.r…`, `noise.range_per_metre`) and its value.
    pub fn validate(&self) -> Result<(), GeometryError> {
        if let Some(&value) = self.r.iter().find(|v| !v.is_finite()) {
            return Err(GeometryError::NonFinite { what: "noise.r", value });
        }
        let (a, b, c) = (self.r[(0, 0)], self.r[(0, 1)], self.r[(1, 1)]);
        if b != self.r[(1, 0)] {
            return Err(GeometryError::OutOfRange {
                what: "noise.r asymmetry (r[0][1] − r[1][0])",
                value: b - self.r[(1, 0)],
                rule: "must be 0 (R symmetric)",
            });
        }
        for (what, v) in [("noise.r[0][0]", a), ("noise.r[1][1]", c)] {
            if v < 0.0 {
                return Err(GeometryError::OutOfRange { what, value: v, rule: "a variance must be ≥ 0" });
            }
        }
        let det = a * c - b * b;
        if det < -1e-12 * (a * c).max(f64::MIN_POSITIVE) {
            return Err(GeometryError::OutOfRange {
                what: "noise.r determinant",
                value: det,
                rule: "must be ≥ 0 (R positive semi-definite)",
            });
        }
        let g = self.range_per_metre;
        if !g.is_finite() {
            return Err(GeometryError::NonFinite { what: "noise.range_per_metre", value: g });
        }
        if g < 0.0 {
            return Err(GeometryError::OutOfRange { what: "noise.range_per_metre", value: g, rule: "must be ≥ 0" });
        }
        Ok(())
    }

    /// `R` at range `range`: `R` with `(c·range)²` added to the range variance
    /// (exactly `R` when `c = 0`).
    #[inline]
    pub fn at(&self, range: f64) -> Mat2 {
        let c = self.range_per_metre;
        if c == 0.0 {
            return self.r;
        }
        let mut r = self.r;
        r[(0, 0)] += (c * range) * (c * range);
        r
    }
}
