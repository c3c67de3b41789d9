//! One feature's predicted measurement `ẑ = h(x_r, f)`, its Jacobian blocks
//! and innovation covariance `S = HPHᵀ + R`, and the individual gate
//! `νᵀS⁻¹ν` (also for a sensor mounted off the robot's origin).

use crate::{EkfError, SlamState, StateStamp, feature_offset};
use nalgebra::Matrix3x2;
use naps_geometry::sensor::{self, RangeBearing};
use naps_geometry::{Mat2, Mat2x3, Mat3, Pose2, Vec2};

/// A predicted measurement of one feature: `ẑ`, the two non-zero blocks of
/// `H` and `S = HPHᵀ + R` (range in metres, bearing in radians; `S` in m²,
/// m·rad, rad²), and the stamp of the state it was predicted from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictedMeasurement {
    /// The feature.
    pub feature: usize,
    /// `ẑ = h(x_r, f)`.
    pub z_hat: RangeBearing,
    /// `∂h/∂x_r`.
    pub h_robot: Mat2x3,
    /// `∂h/∂f`.
    pub h_feature: Mat2,
    /// `S = HPHᵀ + R`.
    pub s: Mat2,
    /// The state (and its revision) this was predicted from:
    /// [`SlamState::joint_innovation_from`] refuses a prediction from another
    /// state or revision. [`StateStamp::DETACHED`] for one built by hand.
    pub stamp: StateStamp,
}

impl PredictedMeasurement {
    /// The innovation `ν = z − ẑ` (bearing wrapped).
    #[inline]
    pub fn innovation(&self, z: &RangeBearing) -> Vec2 {
        z.difference(&self.z_hat)
    }

    /// The squared Mahalanobis distance `νᵀS⁻¹ν` of measurement `z`
    /// (the individual-compatibility statistic).
    ///
    /// # Errors
    /// [`EkfError::NotPositiveDefinite`] when `S` is singular.
    #[inline]
    pub fn mahalanobis_sq(&self, z: &RangeBearing) -> Result<f64, EkfError> {
        let nu = self.innovation(z);
        let (a, b, c) = (self.s[(0, 0)], self.s[(0, 1)], self.s[(1, 1)]);
        crate::small::mahalanobis_sq_2x2(a, b, c, [nu[0], nu[1]]).map_err(|(pivot, value)| {
            EkfError::NotPositiveDefinite { what: "innovation covariance S", pivot, value, dim: 2 }
        })
    }
}

/// A pairing of a measurement (range in metres, bearing in radians from the
/// robot's heading) with a feature of the state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pairing {
    /// The feature index.
    pub feature: usize,
    /// The measurement.
    pub z: RangeBearing,
}

impl SlamState {
    /// The predicted measurement of feature `i` with measurement noise `r`:
    /// the 2×2 covariance of `(range, bearing)` in m², rad² (Table 4.1:
    /// `diag(0.03², (0.125°)²)`).
    ///
    /// # Errors
    /// [`EkfError::NoSuchFeature`]; [`EkfError::Geometry`] when the feature
    /// sits at the robot's position.
    pub fn predict_measurement(&self, i: usize, r: &Mat2) -> Result<PredictedMeasurement, EkfError> {
        self.predict_measurement_with(i, r, &self.robot(), &self.robot_cov())
    }

    /// As [`SlamState::predict_measurement`], with the robot's pose and
    /// covariance given (callers predicting many features compute them once).
    #[inline]
    pub fn predict_measurement_with(
        &self,
        i: usize,
        r: &Mat2,
        robot: &Pose2,
        prr: &Mat3,
    ) -> Result<PredictedMeasurement, EkfError> {
        let o = self.check_feature(i)?;
        let f = Vec2::new(self.mean[o], self.mean[o + 1]);
        let (hr, hf) = sensor::observe_jacobians(robot, &f)?;
        Ok(self.assemble_prediction(i, sensor::observe(robot, &f), hr, hf, r, prr))
    }

    /// As [`SlamState::predict_measurement_with`], for a sensor mounted at
    /// `mount` in the robot frame (`(x, y, θ)`: metres forward and left,
    /// radians): the sensor's pose is `s = x_r ⊕ mount`,
    /// `ẑ = h(s, f)` and `∂h/∂x_r = ∂h/∂s · J₁(x_r, mount)` (pose compounding).
    /// A swept footprint measures each feature from the sweep that saw it,
    /// a pose behind the end of the step (docs/MODEL.md, "swept footprint").
    /// The identity mount is exactly [`SlamState::predict_measurement_with`].
    ///
    /// # Errors
    /// As [`SlamState::predict_measurement`], the range measured from the sensor.
    #[inline]
    pub fn predict_measurement_mounted(
        &self,
        i: usize,
        r: &Mat2,
        robot: &Pose2,
        prr: &Mat3,
        mount: &Pose2,
    ) -> Result<PredictedMeasurement, EkfError> {
        if *mount == Pose2::identity() {
            return self.predict_measurement_with(i, r, robot, prr);
        }
        let o = self.check_feature(i)?;
        let f = Vec2::new(self.mean[o], self.mean[o + 1]);
        let sensor_pose = robot.compose(mount);
        let (j1, _) = robot.compose_jacobians(mount);
        let (hs, hf) = sensor::observe_jacobians(&sensor_pose, &f)?;
        Ok(self.assemble_prediction(i, sensor::observe(&sensor_pose, &f), hs * j1, hf, r, prr))
    }

    /// `S = H_r P_rr H_rᵀ + H_r P_rf H_fᵀ + (·)ᵀ + H_f P_ff H_fᵀ + R`, symmetrised.
    #[inline]
    fn assemble_prediction(
        &self,
        i: usize,
        z_hat: RangeBearing,
        hr: Mat2x3,
        hf: Mat2,
        r: &Mat2,
        prr: &Mat3,
    ) -> PredictedMeasurement {
        let o = feature_offset(i);
        let (c0, c1) = (self.cov.col_as_slice(o), self.cov.col_as_slice(o + 1));
        // P is symmetric: P[a, o+b] = column o+b at row a.
        let prf = Matrix3x2::new(c0[0], c1[0], c0[1], c1[1], c0[2], c1[2]);
        let pff = Mat2::new(c0[o], c1[o], c0[o + 1], c1[o + 1]);
        let hprf = hr * prf * hf.transpose();
        let s = hr * prr * hr.transpose() + hprf + hprf.transpose() + hf * pff * hf.transpose() + r;
        let s = (s + s.transpose()) * 0.5;
        PredictedMeasurement { feature: i, z_hat, h_robot: hr, h_feature: hf, s, stamp: self.stamp }
    }
}
