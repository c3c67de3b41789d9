//! The individual-compatibility table of a scan: every `d²_jf`, the gated
//! candidates of each measurement, and the gates the search uses.

use crate::{BaselineError, Gates, Innovations};

/// The individual compatibility of every measurement with every feature,
/// `d²_jf = ν_jfᵀS_jf⁻¹ν_jf ≤ χ²₂(p)`, over an [`Innovations`] source that
/// also answers the joint statistic. [`crate::nearest_neighbour`] and
/// [`crate::jcbb`] work on this alone.
#[derive(Debug, Clone)]
pub struct Compatibility<I> {
    innovations: I,
    gates: Gates,
    /// `d²_jf` at `j·n + f`; `None` where the prediction failed.
    d2: Vec<Option<f64>>,
    /// Per measurement, the individually compatible features in index order.
    candidates: Vec<Vec<usize>>,
    failures: usize,
}

impl<I: Innovations> Compatibility<I> {
    /// The table of `innovations` with the gates of probability `p` (joint
    /// gates for up to `min(m, n)` pairings).
    ///
    /// # Errors
    /// [`BaselineError::Geometry`] for `p` outside (0, 1).
    pub fn new(innovations: I, p: f64) -> Result<Self, BaselineError> {
        let k = innovations.n_measurements().min(innovations.n_features());
        let gates = Gates::new(p, k)?;
        Self::with_gates(innovations, gates)
    }

    /// The table of `innovations` with the given gates.
    ///
    /// # Errors
    /// [`BaselineError::Invalid`] when `gates` holds fewer than `min(m, n)`
    /// joint gates (the most pairings a scan can have).
    pub fn with_gates(innovations: I, gates: Gates) -> Result<Self, BaselineError> {
        let (m, n) = (innovations.n_measurements(), innovations.n_features());
        if gates.max_pairings() < m.min(n) {
            return Err(BaselineError::Invalid {
                what: "joint gates known",
                value: gates.max_pairings() as f64,
                rule: "must cover min(measurements, features) pairings",
            });
        }
        let gate = gates.individual();
        let mut d2 = Vec::with_capacity(m * n);
        let mut candidates = vec![Vec::new(); m];
        let mut failures = 0;
        for (j, cands) in candidates.iter_mut().enumerate() {
            for f in 0..n {
                // A prediction that cannot be made (or a NaN) pairs with nothing.
                let d = innovations.individual_sq(j, f).ok().filter(|d| !d.is_nan());
                match d {
                    Some(d) if d <= gate => cands.push(f),
                    Some(_) => {}
                    None => failures += 1,
                }
                d2.push(d);
            }
        }
        Ok(Compatibility { innovations, gates, d2, candidates, failures })
    }

    /// `m`, the number of measurements.
    #[inline]
    pub fn n_measurements(&self) -> usize {
        self.candidates.len()
    }

    /// `n`, the number of features.
    #[inline]
    pub fn n_features(&self) -> usize {
        self.innovations.n_features()
    }

    /// `d²_jf` (`None` where the prediction failed or `j`, `f` are out of range).
    #[inline]
    pub fn mahalanobis_sq(&self, j: usize, f: usize) -> Option<f64> {
        let n = self.n_features();
        if j >= self.n_measurements() || f >= n {
            return None;
        }
        self.d2[j * n + f]
    }

    /// True when `d²_jf ≤ χ²₂(p)`.
    #[inline]
    pub fn is_compatible(&self, j: usize, f: usize) -> bool {
        self.mahalanobis_sq(j, f).is_some_and(|d| d <= self.gates.individual())
    }

    /// The features individually compatible with measurement `j`, in index
    /// order (empty for `j` out of range).
    #[inline]
    pub fn candidates(&self, j: usize) -> &[usize] {
        self.candidates.get(j).map_or(&[], Vec::as_slice)
    }

    /// The gates.
    #[inline]
    pub fn gates(&self) -> &Gates {
        &self.gates
    }

    /// How many `(j, f)` predictions failed (they pair with nothing).
    #[inline]
    pub fn individual_failures(&self) -> usize {
        self.failures
    }

    /// The joint statistic `νᵀS_J⁻¹ν` of `pairings` (see [`Innovations::joint_sq`]).
    ///
    /// # Errors
    /// As [`Innovations::joint_sq`].
    #[inline]
    pub fn joint_mahalanobis_sq(&self, pairings: &[(usize, usize)]) -> Result<f64, BaselineError> {
        self.innovations.joint_sq(pairings)
    }

    /// The innovation source.
    #[inline]
    pub fn innovations(&self) -> &I {
        &self.innovations
    }

    /// The innovation source, giving up the table.
    #[inline]
    pub fn into_innovations(self) -> I {
        self.innovations
    }
}
