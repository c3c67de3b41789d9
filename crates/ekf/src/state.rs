//! The EKF-SLAM state: mean, joint covariance (faer), construction,
//! accessors and marginals, the prediction step and the covariance check.

use crate::error::check_finite;
use crate::validate::{check_covariance_input, symmetric_part};
use crate::{EkfError, StateStamp, feature_offset};
use faer::Mat;
use nalgebra::{Matrix3x2, SMatrix, SVector};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, Vec2, wrap_angle};

/// The EKF-SLAM estimate of one hypothesis (see the crate docs).
#[derive(Debug)]
pub struct SlamState {
    pub(crate) mean: Vec<f64>,
    pub(crate) cov: Mat<f64>,
    /// Rows (= columns) the covariance's allocation can hold.
    pub(crate) capacity: usize,
    /// Which state this is and at which revision (kept by clones).
    pub(crate) stamp: StateStamp,
}

/// Rows and columns of headroom kept in the covariance's allocation, so that
/// augmenting a state (two rows and columns per new feature) rarely
/// reallocates and moves the whole matrix.
pub(crate) const HEADROOM: usize = 8;

impl Clone for SlamState {
    /// A copy with room for a few more features (see `HEADROOM`).
    fn clone(&self) -> Self {
        let n = self.dim();
        let mut cov = Mat::<f64>::with_capacity(n + HEADROOM, n + HEADROOM);
        cov.resize_with(n, n, |_, _| 0.0);
        for j in 0..n {
            cov.col_as_slice_mut(j).copy_from_slice(self.cov.col_as_slice(j));
        }
        let mut mean = Vec::with_capacity(n + HEADROOM);
        mean.extend_from_slice(&self.mean);
        Self { mean, cov, capacity: n + HEADROOM, stamp: self.stamp }
    }
}

impl SlamState {
    /// A state with only the robot, `N(robot, robot_cov)`; `robot` in metres
    /// and radians, `robot_cov` the covariance of `(x, y, θ)` in m², m², rad².
    ///
    /// # Errors
    /// [`EkfError::NonFinite`] for non-finite inputs;
    /// [`EkfError::Asymmetric`] or [`EkfError::NotPositiveSemiDefinite`] for
    /// a covariance that is not symmetric positive semi-definite (the
    /// tolerances of [`SlamState::from_joint`]).
    pub fn new(robot: Pose2, robot_cov: &Mat3) -> Result<Self, EkfError> {
        check_finite("robot pose", &[robot.x, robot.y, robot.theta])?;
        check_finite("robot covariance", robot_cov.as_slice())?;
        check_covariance_input("robot covariance", 3, |i, j| robot_cov[(i, j)])?;
        let mut cov = Mat::<f64>::zeros(3, 3);
        for i in 0..3 {
            for j in 0..3 {
                cov[(i, j)] = 0.5 * (robot_cov[(i, j)] + robot_cov[(j, i)]);
            }
        }
        Ok(Self { mean: vec![robot.x, robot.y, wrap_angle(robot.theta)], cov, capacity: 3, stamp: StateStamp::fresh() })
    }

    /// A state from an arbitrary mean `[x, y, θ, f₁ₓ, f₁ᵧ, …]` (length
    /// `3 + 2n`; metres and radians, θ wrapped to `(−π, π]`) and joint
    /// covariance (`(3 + 2n) × (3 + 2n)`, in the same order and squared
    /// units) — e.g. an estimate saved from [`SlamState::mean`] and
    /// [`SlamState::covariance`], or made by another filter.
    ///
    /// The covariance must be finite, symmetric to
    /// [`SYMMETRY_TOLERANCE`](crate::SYMMETRY_TOLERANCE)`·√(P_ii·P_jj)` and
    /// positive semi-definite: non-negative variances, and the Cholesky
    /// factorisation of `D⁻¹PD⁻¹ + `[`PSD_TOLERANCE`](crate::PSD_TOLERANCE)`·I`
    /// (`D = diag(√P_ii)`, 1 where `P_ii = 0`) succeeds — for positive
    /// variances, the correlation matrix has no eigenvalue below −10⁻⁹. Both
    /// tolerances are relative, so units do not matter (the reasoning is in
    /// the crate docs). The state keeps the exact symmetric part
    /// `(P + Pᵀ)/2`, so a covariance that is already symmetric (every
    /// `SlamState`'s) round-trips bit for bit. Cost `O(n³)` for the check.
    ///
    /// # Errors
    /// [`EkfError::BadShape`] for a mean whose length is not `3 + 2n` or a
    /// covariance of another size; [`EkfError::NonFiniteEntry`];
    /// [`EkfError::Asymmetric`]; [`EkfError::NotPositiveSemiDefinite`] —
    /// each naming the offending entry and value.
    pub fn from_joint(mean: &[f64], cov: faer::MatRef<'_, f64>) -> Result<Self, EkfError> {
        let n = mean.len();
        if n < 3 || !(n - 3).is_multiple_of(2) {
            return Err(EkfError::BadShape {
                what: "state mean",
                rows: n,
                cols: 1,
                rule: "must have 3 + 2n entries: x, y, θ of the robot, then x, y of each of n features".into(),
            });
        }
        if cov.nrows() != n || cov.ncols() != n {
            return Err(EkfError::BadShape {
                what: "joint covariance",
                rows: cov.nrows(),
                cols: cov.ncols(),
                rule: format!("must be {n} × {n}, the length of the mean"),
            });
        }
        if let Some((i, &value)) = mean.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(EkfError::NonFiniteEntry { what: "state mean", row: i, col: 0, value });
        }
        check_covariance_input("joint covariance", n, |i, j| cov[(i, j)])?;
        let mut p = Mat::<f64>::with_capacity(n + HEADROOM, n + HEADROOM);
        p.resize_with(n, n, |i, j| symmetric_part(cov[(i, j)], cov[(j, i)]));
        let mut m = Vec::with_capacity(n + HEADROOM);
        m.extend_from_slice(mean);
        m[2] = wrap_angle(m[2]);
        Ok(Self { mean: m, cov: p, capacity: n + HEADROOM, stamp: StateStamp::fresh() })
    }

    /// Adds a feature known a priori, `N(m, Σ)` (metres, m²), uncorrelated
    /// with everything else; returns its index.
    ///
    /// # Errors
    /// [`EkfError::NonFinite`] for non-finite inputs;
    /// [`EkfError::Asymmetric`] or [`EkfError::NotPositiveSemiDefinite`] for
    /// a covariance that is not symmetric positive semi-definite (the
    /// tolerances of [`SlamState::from_joint`]); the state is then unchanged.
    pub fn add_prior_feature(&mut self, feature: &Gaussian2) -> Result<usize, EkfError> {
        check_finite("a-priori feature mean", feature.mean.as_slice())?;
        check_finite("a-priori feature covariance", feature.cov.as_slice())?;
        check_covariance_input("a-priori feature covariance", 2, |i, j| feature.cov[(i, j)])?;
        let n = self.dim();
        self.grow(n + 2);
        self.mean.extend_from_slice(&[feature.mean[0], feature.mean[1]]);
        for i in 0..2 {
            for j in 0..2 {
                self.cov[(n + i, n + j)] = 0.5 * (feature.cov[(i, j)] + feature.cov[(j, i)]);
            }
        }
        self.stamp.bump();
        Ok(self.n_features() - 1)
    }

    /// Which state this is, at which revision (see [`StateStamp`]): what a
    /// [`PredictedMeasurement`](crate::PredictedMeasurement) or
    /// [`JointInnovation`](crate::JointInnovation) computed now carries.
    #[inline]
    pub fn stamp(&self) -> StateStamp {
        self.stamp
    }

    pub(crate) fn grow(&mut self, new_dim: usize) {
        if self.capacity < new_dim {
            self.capacity = new_dim + HEADROOM;
            self.cov.reserve(self.capacity, self.capacity);
        }
        self.cov.resize_with(new_dim, new_dim, |_, _| 0.0);
    }

    /// State dimension `3 + 2n`.
    #[inline]
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Number of features `n`.
    #[inline]
    pub fn n_features(&self) -> usize {
        (self.mean.len() - 3) / 2
    }

    /// The state mean.
    #[inline]
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The joint covariance (a view).
    #[inline]
    pub fn covariance(&self) -> faer::MatRef<'_, f64> {
        self.cov.as_ref()
    }

    /// The robot pose estimate.
    #[inline]
    pub fn robot(&self) -> Pose2 {
        Pose2::new(self.mean[0], self.mean[1], self.mean[2])
    }

    /// The robot pose covariance.
    #[inline]
    pub fn robot_cov(&self) -> Mat3 {
        Mat3::from_fn(|i, j| self.cov[(i, j)])
    }

    pub(crate) fn check_feature(&self, i: usize) -> Result<usize, EkfError> {
        if i < self.n_features() {
            Ok(feature_offset(i))
        } else {
            Err(EkfError::NoSuchFeature { feature: i, n_features: self.n_features() })
        }
    }

    /// Feature `i`'s mean.
    ///
    /// # Errors
    /// [`EkfError::NoSuchFeature`].
    #[inline]
    pub fn feature(&self, i: usize) -> Result<Vec2, EkfError> {
        let o = self.check_feature(i)?;
        Ok(Vec2::new(self.mean[o], self.mean[o + 1]))
    }

    /// Feature `i`'s marginal covariance.
    ///
    /// # Errors
    /// [`EkfError::NoSuchFeature`].
    #[inline]
    pub fn feature_cov(&self, i: usize) -> Result<Mat2, EkfError> {
        let o = self.check_feature(i)?;
        Ok(Mat2::from_fn(|r, c| self.cov[(o + r, o + c)]))
    }

    /// The robot–feature cross-covariance `P_{r,f_i}` (3×2).
    ///
    /// # Errors
    /// [`EkfError::NoSuchFeature`].
    #[inline]
    pub fn robot_feature_cov(&self, i: usize) -> Result<Matrix3x2<f64>, EkfError> {
        let o = self.check_feature(i)?;
        Ok(Matrix3x2::from_fn(|r, c| self.cov[(r, o + c)]))
    }

    /// The joint marginal of robot and feature `i`: mean `(x, y, θ, f_x, f_y)`
    /// and its 5×5 covariance.
    ///
    /// # Errors
    /// [`EkfError::NoSuchFeature`].
    pub fn robot_feature_marginal(&self, i: usize) -> Result<(SVector<f64, 5>, SMatrix<f64, 5, 5>), EkfError> {
        let o = self.check_feature(i)?;
        let idx = [0, 1, 2, o, o + 1];
        Ok((
            SVector::<f64, 5>::from_fn(|r, _| self.mean[idx[r]]),
            SMatrix::<f64, 5, 5>::from_fn(|r, c| self.cov[(idx[r], idx[c])]),
        ))
    }

    /// Prediction by compounding with the commanded displacement `u` and its
    /// noise covariance `q` (in the robot frame): `x_r ← x_r ⊕ u`,
    /// `P_rr ← J₁P_rrJ₁ᵀ + J₂QJ₂ᵀ`, `P_rf ← J₁P_rf`.
    ///
    /// `u = (x, y, θ)` in metres and radians (forward, left, turn); `q` is
    /// the covariance of `u`'s error in that order, `(x, y, θ)` in m², m²,
    /// rad². A new revision of the state: innovations computed before it are
    /// refused afterwards ([`StateStamp`]).
    ///
    /// # Errors
    /// [`EkfError::NonFinite`] for a non-finite `u` or `q` (the state is unchanged).
    pub fn predict(&mut self, u: &Pose2, q: &Mat3) -> Result<(), EkfError> {
        check_finite("control", &[u.x, u.y, u.theta])?;
        check_finite("odometry covariance", q.as_slice())?;
        let robot = self.robot();
        let (j1, j2) = robot.compose_jacobians(u);
        let next = robot.compose(u);
        self.mean[0] = next.x;
        self.mean[1] = next.y;
        self.mean[2] = next.theta;
        let prr = self.robot_cov();
        let new_rr = j1 * prr * j1.transpose() + j2 * q * j2.transpose();
        for i in 0..3 {
            for j in 0..3 {
                self.cov[(i, j)] = 0.5 * (new_rr[(i, j)] + new_rr[(j, i)]);
            }
            // `J₁PJ₁ᵀ` of a (nearly) singular block can round a few ulps
            // below zero; a variance is never negative.
            if self.cov[(i, i)] < 0.0 {
                self.cov[(i, i)] = 0.0;
            }
        }
        let n = self.dim();
        for j in 3..n {
            let col = self.cov.col_as_slice_mut(j);
            let old = [col[0], col[1], col[2]];
            for r in 0..3 {
                col[r] = j1[(r, 0)] * old[0] + j1[(r, 1)] * old[1] + j1[(r, 2)] * old[2];
            }
        }
        // Mirror the robot rows into the robot columns.
        let mut cols =
            self.cov.col_iter_mut().filter_map(|c| c.try_as_col_major_mut().map(faer::col::ColMut::as_slice_mut));
        if let (Some(c0), Some(c1), Some(c2)) = (cols.next(), cols.next(), cols.next()) {
            for (j, col) in cols.enumerate() {
                c0[j + 3] = col[0];
                c1[j + 3] = col[1];
                c2[j + 3] = col[2];
            }
        }
        self.stamp.bump();
        Ok(())
    }

    /// Checks that the covariance is exactly symmetric with finite,
    /// non-negative variances.
    ///
    /// # Errors
    /// [`EkfError::BadCovariance`] naming the first offending entry.
    pub fn check_covariance(&self) -> Result<(), EkfError> {
        let n = self.dim();
        for j in 0..n {
            let v = self.cov[(j, j)];
            if !(v >= 0.0 && v.is_finite()) {
                return Err(EkfError::BadCovariance { detail: format!("variance P[{j},{j}] = {v}") });
            }
            for i in j + 1..n {
                if self.cov[(i, j)] != self.cov[(j, i)] {
                    return Err(EkfError::BadCovariance {
                        detail: format!("P[{i},{j}] = {} but P[{j},{i}] = {}", self.cov[(i, j)], self.cov[(j, i)]),
                    });
                }
            }
        }
        Ok(())
    }
}
