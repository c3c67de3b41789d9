//! The χ² gates: `χ²₂(p)` for one pairing, `χ²_{2k}(p)` for `k` pairings.

use crate::BaselineError;
use naps_geometry::chi2_quantile;

/// The gates of one gate probability `p`: the individual gate `χ²₂(p)` and
/// the joint gate `χ²_{2k}(p)` of `k = 1 ..= max_pairings` pairings, as the
/// tree computes them (`naps_geometry::chi2_quantile`). The joint gate of one
/// pairing is the individual gate.
#[derive(Debug, Clone, PartialEq)]
pub struct Gates {
    probability: f64,
    /// `joint[k − 1] = χ²_{2k}(p)`.
    joint: Vec<f64>,
}

impl Gates {
    /// The gates of probability `p` for up to `max_pairings` pairings (at
    /// least one: the individual gate).
    ///
    /// # Errors
    /// [`BaselineError::Geometry`] for `p` outside (0, 1).
    pub fn new(p: f64, max_pairings: usize) -> Result<Self, BaselineError> {
        let joint = (1..=max_pairings.max(1)).map(|k| chi2_quantile(2 * k, p)).collect::<Result<Vec<_>, _>>()?;
        Ok(Gates { probability: p, joint })
    }

    /// Gates from a table of quantiles computed elsewhere (`joint[k − 1]` the
    /// gate of `k` pairings), to reproduce another implementation bit for bit
    /// (the golden test uses the reference's own table).
    ///
    /// # Errors
    /// [`BaselineError::Invalid`] for an empty table or a quantile that is
    /// not finite and positive.
    pub fn from_quantiles(p: f64, joint: Vec<f64>) -> Result<Self, BaselineError> {
        if joint.is_empty() {
            return Err(BaselineError::Invalid { what: "gate table length", value: 0.0, rule: "must be >= 1" });
        }
        if let Some(&bad) = joint.iter().find(|g| !(g.is_finite() && **g > 0.0)) {
            return Err(BaselineError::Invalid { what: "gate quantile", value: bad, rule: "must be finite and > 0" });
        }
        Ok(Gates { probability: p, joint })
    }

    /// The gate probability `p`.
    #[inline]
    pub fn probability(&self) -> f64 {
        self.probability
    }

    /// The individual gate `χ²₂(p)`.
    #[inline]
    pub fn individual(&self) -> f64 {
        self.joint[0]
    }

    /// The joint gate `χ²_{2k}(p)` of `k` pairings (`None` for `k = 0` or
    /// beyond [`Gates::max_pairings`]).
    #[inline]
    pub fn joint(&self, k: usize) -> Option<f64> {
        k.checked_sub(1).and_then(|i| self.joint.get(i)).copied()
    }

    /// The most pairings a joint gate is known for.
    #[inline]
    pub fn max_pairings(&self) -> usize {
        self.joint.len()
    }
}
