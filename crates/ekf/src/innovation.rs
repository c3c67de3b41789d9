//! The joint innovation of a set of pairings: `ν`, `S_J`, its Cholesky
//! factor and `d² = νᵀS_J⁻¹ν`, computed once for the joint-compatibility
//! gate, the score and the update.

use crate::error::check_finite;
use crate::{EkfError, Pairing, PredictedMeasurement, SlamState, StateStamp, feature_offset, small};
use nalgebra::{Matrix3x2, SMatrix};
use naps_geometry::Mat2;

/// The joint innovation of a set of pairings: everything the score, the
/// joint-compatibility gate and the update need, computed once — for the
/// state, at the revision, it was computed from ([`JointInnovation::stamp`]).
#[derive(Debug, Clone)]
pub struct JointInnovation {
    pub(crate) pairings: Vec<PredictedMeasurement>,
    /// `ν`, length `2k`.
    pub(crate) nu: Vec<f64>,
    /// `S_J`, `2k × 2k`, row-major.
    pub(crate) s: Vec<f64>,
    /// The lower Cholesky factor of `S_J`, row-major.
    pub(crate) l: Vec<f64>,
    /// `L⁻¹ν`.
    pub(crate) whitened: Vec<f64>,
    pub(crate) mahalanobis_sq: f64,
    /// Dimension of the state this was computed against.
    pub(crate) dim: usize,
    /// The state and revision it was computed against.
    pub(crate) stamp: StateStamp,
}

impl JointInnovation {
    /// The squared Mahalanobis distance `νᵀS_J⁻¹ν` (0 for no pairings).
    #[inline]
    pub fn mahalanobis_sq(&self) -> f64 {
        self.mahalanobis_sq
    }

    /// Degrees of freedom `2k`.
    #[inline]
    pub fn dof(&self) -> usize {
        self.nu.len()
    }

    /// Number of pairings `k`.
    #[inline]
    pub fn len(&self) -> usize {
        self.pairings.len()
    }

    /// True when there are no pairings.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.pairings.is_empty()
    }

    /// The stacked innovation `ν`.
    #[inline]
    pub fn innovation(&self) -> &[f64] {
        &self.nu
    }

    /// `S_J`, row-major `2k × 2k`.
    #[inline]
    pub fn innovation_covariance(&self) -> &[f64] {
        &self.s
    }

    /// The pairings' predicted measurements, in order.
    #[inline]
    pub fn predicted(&self) -> &[PredictedMeasurement] {
        &self.pairings
    }

    /// Row `i` of `M = P·H_Jᵀ` (length `2k`); `P` is symmetric, so this reads
    /// column `i` of `P` at the robot and paired-feature rows only.
    pub(crate) fn m_row(&self, state: &SlamState, i: usize, out: &mut [f64]) {
        let col = state.cov.col_as_slice(i);
        for (a, pm) in self.pairings.iter().enumerate() {
            let fo = feature_offset(pm.feature);
            for r in 0..2 {
                let mut acc = 0.0;
                for c in 0..3 {
                    acc += col[c] * pm.h_robot[(r, c)];
                }
                acc += col[fo] * pm.h_feature[(r, 0)] + col[fo + 1] * pm.h_feature[(r, 1)];
                out[2 * a + r] = acc;
            }
        }
    }

    /// The state (and its revision) this was computed from; only that state
    /// (or a clone of it), unchanged since, accepts it.
    #[inline]
    pub fn stamp(&self) -> StateStamp {
        self.stamp
    }

    /// Refuses a state other than the one this was computed from, or that
    /// state after a change ([`EkfError::StaleInnovation`]).
    pub(crate) fn check_state(&self, state: &SlamState) -> Result<(), EkfError> {
        if self.stamp != state.stamp {
            return Err(EkfError::StaleInnovation {
                what: "joint innovation",
                computed_from: self.stamp,
                state: state.stamp,
            });
        }
        if state.dim() != self.dim {
            return Err(EkfError::BadCovariance {
                detail: format!("joint innovation computed for dimension {}, state has {}", self.dim, state.dim()),
            });
        }
        Ok(())
    }
}

impl SlamState {
    /// The joint innovation of a set of pairings (distinct features) with
    /// per-measurement noise `r` (the 2×2 covariance of `(range, bearing)`
    /// in m², rad²). An empty set gives `d² = 0`.
    ///
    /// # Errors
    /// [`EkfError::DuplicateFeature`], [`EkfError::NoSuchFeature`],
    /// [`EkfError::NotPositiveDefinite`] when `S_J` cannot be factored.
    pub fn joint_innovation(&self, pairings: &[Pairing], r: &Mat2) -> Result<JointInnovation, EkfError> {
        for (a, p) in pairings.iter().enumerate() {
            if pairings[..a].iter().any(|q| q.feature == p.feature) {
                return Err(EkfError::DuplicateFeature { feature: p.feature });
            }
            check_finite("measurement", &[p.z.range, p.z.bearing])?;
        }
        let predicted =
            pairings.iter().map(|p| self.predict_measurement(p.feature, r)).collect::<Result<Vec<_>, _>>()?;
        self.joint_innovation_from(predicted, pairings)
    }

    /// As [`SlamState::joint_innovation`], reusing predicted measurements
    /// already computed for the individual gates (`predicted[a]` must be the
    /// prediction of `pairings[a].feature` against this state).
    ///
    /// # Errors
    /// As [`SlamState::joint_innovation`]; [`EkfError::BadCovariance`] when
    /// `predicted` and `pairings` differ in length or in their features;
    /// [`EkfError::StaleInnovation`] when a prediction was made from another
    /// state, or from this one before it changed.
    pub fn joint_innovation_from(
        &self,
        predicted: Vec<PredictedMeasurement>,
        pairings: &[Pairing],
    ) -> Result<JointInnovation, EkfError> {
        let k = pairings.len();
        if predicted.len() != k {
            return Err(EkfError::BadCovariance {
                detail: format!("{} predicted measurements for {k} pairings", predicted.len()),
            });
        }
        for (a, pm) in predicted.iter().enumerate() {
            if pm.stamp != self.stamp {
                return Err(EkfError::StaleInnovation {
                    what: "predicted measurement",
                    computed_from: pm.stamp,
                    state: self.stamp,
                });
            }
            self.check_feature(pm.feature)?;
            if predicted[..a].iter().any(|q| q.feature == pm.feature) {
                return Err(EkfError::DuplicateFeature { feature: pm.feature });
            }
        }
        let k2 = 2 * k;
        let mut nu = vec![0.0; k2];
        let mut s = vec![0.0; k2 * k2];
        for (a, (pm, p)) in predicted.iter().zip(pairings).enumerate() {
            if pm.feature != p.feature {
                return Err(EkfError::BadCovariance {
                    detail: format!("prediction {a} is of feature {}, pairing of feature {}", pm.feature, p.feature),
                });
            }
            let v = pm.innovation(&p.z);
            nu[2 * a] = v[0];
            nu[2 * a + 1] = v[1];
            for r in 0..2 {
                for c in 0..2 {
                    s[(2 * a + r) * k2 + 2 * a + c] = pm.s[(r, c)];
                }
            }
        }
        // Off-diagonal blocks: S_ab = H_a P H_bᵀ over the robot and both features.
        let prr = self.robot_cov();
        for a in 0..k {
            for b in 0..a {
                let (pa, pb) = (&predicted[a], &predicted[b]);
                let (oa, ob) = (feature_offset(pa.feature), feature_offset(pb.feature));
                let p_r_fb = Matrix3x2::from_fn(|i, j| self.cov[(i, ob + j)]);
                let p_fa_r = SMatrix::<f64, 2, 3>::from_fn(|i, j| self.cov[(oa + i, j)]);
                let p_fa_fb = Mat2::from_fn(|i, j| self.cov[(oa + i, ob + j)]);
                let block = pa.h_robot * prr * pb.h_robot.transpose()
                    + pa.h_robot * p_r_fb * pb.h_feature.transpose()
                    + pa.h_feature * p_fa_r * pb.h_robot.transpose()
                    + pa.h_feature * p_fa_fb * pb.h_feature.transpose();
                for r in 0..2 {
                    for c in 0..2 {
                        s[(2 * a + r) * k2 + 2 * b + c] = block[(r, c)];
                        s[(2 * b + c) * k2 + 2 * a + r] = block[(r, c)];
                    }
                }
            }
        }
        let l = small::cholesky(&s, k2).map_err(|(pivot, value)| EkfError::NotPositiveDefinite {
            what: "joint innovation covariance S_J",
            pivot,
            value,
            dim: k2,
        })?;
        let mut whitened = nu.clone();
        small::forward_substitute(&l, k2, &mut whitened);
        let mahalanobis_sq = whitened.iter().map(|v| v * v).sum();
        check_finite("joint Mahalanobis distance", &[mahalanobis_sq])?;
        Ok(JointInnovation {
            pairings: predicted,
            nu,
            s,
            l,
            whitened,
            mahalanobis_sq,
            dim: self.dim(),
            stamp: self.stamp,
        })
    }
}
