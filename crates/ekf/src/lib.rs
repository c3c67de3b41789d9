//! # naps-ekf — the EKF-SLAM estimate of one hypothesis
//!
//! Each leaf of the NAPS hypothesis tree carries one full EKF-SLAM estimate:
//! the robot pose and every feature it knows, with their joint Gaussian.
//! [`SlamState`] is that estimate. It knows the motion model (pose
//! compounding), the range–bearing measurement model and how to grow the map;
//! it knows nothing of data association, hypotheses or scores — a caller
//! says which feature a measurement belongs to, and the EKF does the algebra.
//!
//! ## State and covariance
//!
//! `x = [x, y, θ, f₁ₓ, f₁ᵧ, …, fₙₓ, fₙᵧ]`, dimension `3 + 2n`; feature `i`
//! lives at offset [`feature_offset`]`(i) = 3 + 2i`. The covariance `P` is a
//! dense column-major faer matrix, kept exactly symmetric after each step.
//!
//! ## The math, term by term
//!
//! | step | equation | function |
//! |---|---|---|
//! | predict | `x_r ← x_r ⊕ u`; `P_rr ← J₁P_rrJ₁ᵀ + J₂QJ₂ᵀ`; `P_rf ← J₁P_rf` | [`SlamState::predict`] |
//! | predicted measurement | `ẑ = h(x_r, f_i)`, `H = [H_r 0 … H_f … 0]`, `S = HPHᵀ + R` | [`SlamState::predict_measurement`] |
//! | joint innovation of pairings `(i₁,z₁)…(i_k,z_k)` | `ν = [z_a − ẑ_a]`, `S_J = H_J P H_Jᵀ + R_J`, `d² = νᵀS_J⁻¹ν` | [`SlamState::joint_innovation`] |
//! | update (Joseph form) | `K = PH_JᵀS_J⁻¹`; `x ← x + Kν`; `P ← (I−KH)P(I−KH)ᵀ + KRKᵀ` | [`SlamState::update`] |
//! | augment with a new feature | `f = g(x_r, z)`; `P_ff = G_rP_rrG_rᵀ + G_zRG_zᵀ`; `P_f· = G_rP_r·` | [`SlamState::augment`] |
//! | posterior marginal without updating | `x_I + K_Iν`, `P_II − K_I S_J K_Iᵀ` | [`JointInnovation::posterior_marginal`] |
//!
//! ### Why the Joseph form is evaluated expanded
//!
//! `H` touches only the robot and the paired features, so `M = PHᵀ` costs
//! `O(n·k)`. Expanding the Joseph form with `M`,
//! `(I−KH)P(I−KH)ᵀ + KRKᵀ = P − KMᵀ − MKᵀ + K·S·Kᵀ`,
//! keeps its defining property — for *any* gain `K = K* + E` the result is
//! the optimal posterior plus the PSD term `E·S·Eᵀ`, so rounding in `K`
//! cannot make `P` indefinite to first order — at `O(n²k)` instead of the
//! `O(n³)` of forming `I − KH`. The result is symmetrised exactly.
//! Second-order rounding remains: where an update or a prediction removes
//! (almost) all of a variance, it can land a few ulps below zero
//! (−1.9·10⁻²⁴ was seen by `cargo xtask stress` in an extreme configuration);
//! `update` and `predict` clamp such a diagonal entry at 0, and change
//! nothing else (the committed datasets are the same bytes with and without).
//!
//! ## Errors, not panics
//!
//! A singular innovation covariance, a feature index out of range or a
//! non-finite input is an [`EkfError`] value carrying the numbers; the state
//! is left unchanged when an operation fails.

use faer::Mat;
use nalgebra::{Matrix3x2, SMatrix, SVector};
use naps_geometry::sensor::{self, RangeBearing};
use naps_geometry::{Gaussian2, GeometryError, Mat2, Mat2x3, Mat3, Pose2, Vec2, wrap_angle};

mod small;

/// Offset of feature `i` in the state vector.
#[inline]
pub const fn feature_offset(i: usize) -> usize {
    3 + 2 * i
}

/// What can go wrong in the EKF; every variant carries the values that caused it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EkfError {
    /// A geometric computation failed (e.g. a feature at the robot's position).
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// A matrix that must be positive definite is not (e.g. an innovation covariance).
    #[error("{what} is not positive definite (pivot {pivot} = {value:e} at dimension {dim})")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
        /// The failing Cholesky pivot.
        pivot: usize,
        /// Its value.
        value: f64,
        /// The matrix' dimension.
        dim: usize,
    },
    /// A feature index beyond the map.
    #[error("feature {feature} does not exist (the state has {n_features} features)")]
    NoSuchFeature {
        /// The index asked for.
        feature: usize,
        /// How many features there are.
        n_features: usize,
    },
    /// The same feature paired twice in one joint innovation.
    #[error("feature {feature} is paired with two measurements")]
    DuplicateFeature {
        /// The feature.
        feature: usize,
    },
    /// An input or a result that must be finite is not.
    #[error("{what} is not finite: {value}")]
    NonFinite {
        /// Which value.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A covariance lost symmetry or has a negative variance.
    #[error("covariance is not symmetric positive semi-definite: {detail}")]
    BadCovariance {
        /// What was found.
        detail: String,
    },
}

fn check_finite(what: &'static str, values: &[f64]) -> Result<(), EkfError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(EkfError::NonFinite { what, value }),
        None => Ok(()),
    }
}

/// A predicted measurement of one feature: `ẑ`, the two non-zero blocks of
/// `H` and `S = HPHᵀ + R`.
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
        let det = a * c - b * b;
        if !(a > 0.0 && det > 0.0) {
            return Err(EkfError::NotPositiveDefinite {
                what: "innovation covariance S",
                pivot: if a > 0.0 { 1 } else { 0 },
                value: if a > 0.0 { det } else { a },
                dim: 2,
            });
        }
        Ok((c * nu[0] * nu[0] - 2.0 * b * nu[0] * nu[1] + a * nu[1] * nu[1]) / det)
    }
}

/// A pairing of a measurement with a feature of the state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pairing {
    /// The feature index.
    pub feature: usize,
    /// The measurement.
    pub z: RangeBearing,
}

/// The joint innovation of a set of pairings: everything the score, the
/// joint-compatibility gate and the update need, computed once.
#[derive(Debug, Clone)]
pub struct JointInnovation {
    pairings: Vec<PredictedMeasurement>,
    /// `ν`, length `2k`.
    nu: Vec<f64>,
    /// `S_J`, `2k × 2k`, row-major.
    s: Vec<f64>,
    /// The lower Cholesky factor of `S_J`, row-major.
    l: Vec<f64>,
    /// `L⁻¹ν`.
    whitened: Vec<f64>,
    mahalanobis_sq: f64,
    /// Dimension of the state this was computed against.
    dim: usize,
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
    fn m_row(&self, state: &SlamState, i: usize, out: &mut [f64]) {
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

    /// The posterior mean and covariance of the state entries `indices`, as
    /// [`SlamState::update`] would leave them, without touching the state:
    /// `x_I + M_I S⁻¹ν` and `P_II − M_I S⁻¹ M_Iᵀ`, with `M_I` the rows `I` of
    /// `PHᵀ` (the heading, state index 2, wrapped to `(−π, π]` as the update
    /// wraps it). Cost `O(|I|·k²)`, independent of the map size.
    ///
    /// # Errors
    /// [`EkfError::BadCovariance`] when `state` is not the state this
    /// innovation was computed from (dimension mismatch);
    /// [`EkfError::NoSuchFeature`] when an index is out of range (its
    /// `feature` field then carries the offending state index).
    pub fn posterior_marginal<const N: usize>(
        &self,
        state: &SlamState,
        indices: &[usize; N],
    ) -> Result<(SVector<f64, N>, SMatrix<f64, N, N>), EkfError> {
        self.check_state(state)?;
        if let Some(&bad) = indices.iter().find(|&&i| i >= state.dim()) {
            return Err(EkfError::NoSuchFeature { feature: bad, n_features: state.n_features() });
        }
        let k2 = self.nu.len();
        // W = L⁻¹ M_Iᵀ, column by column (one column per index).
        let mut w = vec![0.0; k2 * N];
        for (j, &i) in indices.iter().enumerate() {
            self.whitened_row(state, i, &mut w[j * k2..(j + 1) * k2]);
        }
        Ok(self.posterior_from_rows(state, indices, &w))
    }

    fn check_state(&self, state: &SlamState) -> Result<(), EkfError> {
        if state.dim() != self.dim {
            return Err(EkfError::BadCovariance {
                detail: format!("joint innovation computed for dimension {}, state has {}", self.dim, state.dim()),
            });
        }
        Ok(())
    }

    /// `L⁻¹·(row i of M)ᵀ` into `out` (length `2k`).
    #[inline]
    fn whitened_row(&self, state: &SlamState, i: usize, out: &mut [f64]) {
        if out.is_empty() {
            return;
        }
        self.m_row(state, i, out);
        small::forward_substitute(&self.l, out.len(), out);
    }

    /// The posterior block of `indices` from their whitened rows `w`
    /// (`w[j·2k ..]` belongs to `indices[j]`).
    fn posterior_from_rows<const N: usize>(
        &self,
        state: &SlamState,
        indices: &[usize; N],
        w: &[f64],
    ) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
        let mut mean = SVector::<f64, N>::from_fn(|i, _| state.mean[indices[i]]);
        let mut cov = SMatrix::<f64, N, N>::zeros();
        for (j, &c) in indices.iter().enumerate() {
            let col = state.cov.col_as_slice(c);
            for (i, &r) in indices.iter().enumerate() {
                cov[(i, j)] = col[r];
            }
        }
        let k2 = self.nu.len();
        if k2 == 0 {
            return (mean, cov);
        }
        for a in 0..N {
            let wa = &w[a * k2..(a + 1) * k2];
            mean[a] += wa.iter().zip(&self.whitened).map(|(x, y)| x * y).sum::<f64>();
            // The heading is wrapped, as `SlamState::update` wraps it.
            if indices[a] == 2 {
                mean[a] = wrap_angle(mean[a]);
            }
            for b in 0..=a {
                let wb = &w[b * k2..(b + 1) * k2];
                let d: f64 = wa.iter().zip(wb).map(|(x, y)| x * y).sum();
                cov[(a, b)] -= d;
                if a != b {
                    cov[(b, a)] -= d;
                }
            }
        }
        (mean, cov)
    }

    /// A view of the posterior that computes the robot's part once, for
    /// callers that need the posterior marginal of the robot with many
    /// features (the negative-information term): each
    /// [`PosteriorView::robot_feature`] then costs `O(k²)` for the feature's
    /// two rows only, and equals `posterior_marginal(state, &[0, 1, 2, o, o+1])`
    /// bit for bit.
    ///
    /// # Errors
    /// [`EkfError::BadCovariance`] when `state` is not the state this
    /// innovation was computed from.
    pub fn posterior_view<'a>(&'a self, state: &'a SlamState) -> Result<PosteriorView<'a>, EkfError> {
        self.check_state(state)?;
        let k2 = self.nu.len();
        let mut w = vec![0.0; 5 * k2];
        for i in 0..3 {
            self.whitened_row(state, i, &mut w[i * k2..(i + 1) * k2]);
        }
        let (robot_mean, robot_cov) = self.posterior_from_rows(state, &[0, 1, 2], &w[..3 * k2]);
        Ok(PosteriorView { ji: self, state, w, prepared: None, robot_mean, robot_cov })
    }
}

/// The posterior of one joint innovation, with the robot's part precomputed
/// (see [`JointInnovation::posterior_view`]).
#[derive(Debug, Clone)]
pub struct PosteriorView<'a> {
    ji: &'a JointInnovation,
    state: &'a SlamState,
    /// Whitened rows: robot x, y, θ, then one feature's two rows.
    w: Vec<f64>,
    /// The feature whose rows are in `w[3·2k..]`.
    prepared: Option<usize>,
    robot_mean: SVector<f64, 3>,
    robot_cov: Mat3,
}

impl PosteriorView<'_> {
    /// The posterior robot pose and its covariance.
    pub fn robot(&self) -> (Pose2, Mat3) {
        let m = &self.robot_mean;
        (Pose2::new(m[0], m[1], m[2]), self.robot_cov)
    }

    fn prepare(&mut self, f: usize) -> Result<usize, EkfError> {
        let o = self.state.check_feature(f)?;
        if self.prepared != Some(f) {
            let k2 = self.ji.nu.len();
            let tail = &mut self.w[3 * k2..];
            self.ji.whitened_row(self.state, o, &mut tail[..k2]);
            self.ji.whitened_row(self.state, o + 1, &mut tail[k2..2 * k2]);
            self.prepared = Some(f);
        }
        Ok(o)
    }

    /// The posterior mean of feature `f` alone (`O(k²)`); equal bit for bit
    /// to the last two entries of [`PosteriorView::robot_feature`]'s mean.
    ///
    /// # Errors
    /// [`EkfError::NoSuchFeature`].
    pub fn feature_mean(&mut self, f: usize) -> Result<Vec2, EkfError> {
        let o = self.prepare(f)?;
        let k2 = self.ji.nu.len();
        let dot = |row: &[f64]| row.iter().zip(&self.ji.whitened).map(|(x, y)| x * y).sum::<f64>();
        let (wx, wy) = (&self.w[3 * k2..4 * k2], &self.w[4 * k2..5 * k2]);
        if k2 == 0 {
            return Ok(Vec2::new(self.state.mean[o], self.state.mean[o + 1]));
        }
        Ok(Vec2::new(self.state.mean[o] + dot(wx), self.state.mean[o + 1] + dot(wy)))
    }

    /// The posterior joint marginal of robot and feature `f`, as
    /// [`SlamState::robot_feature_marginal`] gives the prior's; equal bit for
    /// bit to `posterior_marginal(state, &[0, 1, 2, o, o + 1])`.
    ///
    /// # Errors
    /// [`EkfError::NoSuchFeature`].
    pub fn robot_feature(&mut self, f: usize) -> Result<(SVector<f64, 5>, SMatrix<f64, 5, 5>), EkfError> {
        let o = self.prepare(f)?;
        let k2 = self.ji.nu.len();
        let mut mean = SVector::<f64, 5>::zeros();
        let mut cov = SMatrix::<f64, 5, 5>::zeros();
        for a in 0..3 {
            mean[a] = self.robot_mean[a];
            for b in 0..3 {
                cov[(a, b)] = self.robot_cov[(a, b)];
            }
        }
        let (c0, c1) = (self.state.cov.col_as_slice(o), self.state.cov.col_as_slice(o + 1));
        for (a, col) in [c0, c1].into_iter().enumerate() {
            let a = a + 3;
            for b in 0..3 {
                cov[(a, b)] = col[b];
            }
            cov[(a, 3)] = col[o];
            cov[(a, 4)] = col[o + 1];
        }
        mean[3] = self.state.mean[o];
        mean[4] = self.state.mean[o + 1];
        if k2 > 0 {
            for a in 3..5 {
                let wa = &self.w[a * k2..(a + 1) * k2];
                mean[a] += wa.iter().zip(&self.ji.whitened).map(|(x, y)| x * y).sum::<f64>();
                for b in 0..=a {
                    let wb = &self.w[b * k2..(b + 1) * k2];
                    let d: f64 = wa.iter().zip(wb).map(|(x, y)| x * y).sum();
                    cov[(a, b)] -= d;
                }
            }
        }
        for a in 3..5 {
            for b in 0..a {
                cov[(b, a)] = cov[(a, b)];
            }
        }
        Ok((mean, cov))
    }
}

/// The EKF-SLAM estimate of one hypothesis (see the crate docs).
#[derive(Debug)]
pub struct SlamState {
    mean: Vec<f64>,
    cov: Mat<f64>,
    /// Rows (= columns) the covariance's allocation can hold.
    capacity: usize,
}

/// Rows and columns of headroom kept in the covariance's allocation, so that
/// augmenting a state (two rows and columns per new feature) rarely
/// reallocates and moves the whole matrix.
const HEADROOM: usize = 8;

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
        Self { mean, cov, capacity: n + HEADROOM }
    }
}

impl SlamState {
    /// A state with only the robot, `N(robot, robot_cov)`.
    ///
    /// # Errors
    /// [`EkfError::NonFinite`] for non-finite inputs.
    pub fn new(robot: Pose2, robot_cov: &Mat3) -> Result<Self, EkfError> {
        check_finite("robot pose", &[robot.x, robot.y, robot.theta])?;
        check_finite("robot covariance", robot_cov.as_slice())?;
        let mut cov = Mat::<f64>::zeros(3, 3);
        for i in 0..3 {
            for j in 0..3 {
                cov[(i, j)] = 0.5 * (robot_cov[(i, j)] + robot_cov[(j, i)]);
            }
        }
        Ok(Self { mean: vec![robot.x, robot.y, wrap_angle(robot.theta)], cov, capacity: 3 })
    }

    /// Adds a feature known a priori, `N(m, Σ)`, uncorrelated with everything
    /// else; returns its index.
    ///
    /// # Errors
    /// [`EkfError::NonFinite`] for non-finite inputs.
    pub fn add_prior_feature(&mut self, feature: &Gaussian2) -> Result<usize, EkfError> {
        check_finite("a-priori feature mean", feature.mean.as_slice())?;
        check_finite("a-priori feature covariance", feature.cov.as_slice())?;
        let n = self.dim();
        self.grow(n + 2);
        self.mean.extend_from_slice(&[feature.mean[0], feature.mean[1]]);
        for i in 0..2 {
            for j in 0..2 {
                self.cov[(n + i, n + j)] = 0.5 * (feature.cov[(i, j)] + feature.cov[(j, i)]);
            }
        }
        Ok(self.n_features() - 1)
    }

    fn grow(&mut self, new_dim: usize) {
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

    fn check_feature(&self, i: usize) -> Result<usize, EkfError> {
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
        Ok(())
    }

    /// The predicted measurement of feature `i` with measurement noise `r`.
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
    /// `mount` in the robot frame: the sensor's pose is `s = x_r ⊕ mount`,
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
        PredictedMeasurement { feature: i, z_hat, h_robot: hr, h_feature: hf, s }
    }

    /// The joint innovation of a set of pairings (distinct features) with
    /// per-measurement noise `r`. An empty set gives `d² = 0`.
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
    /// `predicted` and `pairings` differ in length or in their features.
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
        Ok(JointInnovation { pairings: predicted, nu, s, l, whitened, mahalanobis_sq, dim: self.dim() })
    }

    /// The EKF update with a joint innovation computed against this state, in
    /// Joseph form (see the crate docs). The covariance is symmetrised.
    ///
    /// # Errors
    /// [`EkfError::BadCovariance`] when the innovation belongs to another
    /// state, [`EkfError::NonFinite`] when the result is not finite (the
    /// state is then unchanged).
    pub fn update(&mut self, ji: &JointInnovation) -> Result<(), EkfError> {
        if ji.dim != self.dim() {
            return Err(EkfError::BadCovariance {
                detail: format!("joint innovation computed for dimension {}, state has {}", ji.dim, self.dim()),
            });
        }
        let k2 = ji.nu.len();
        if k2 == 0 {
            return Ok(());
        }
        let n = self.dim();
        // M = P Hᵀ, column-major n × 2k: column (2a+r) = Σ_c P[:, c]·H_a[r, c].
        let mut m = vec![0.0; n * k2];
        for (a, pm) in ji.pairings.iter().enumerate() {
            let fo = feature_offset(pm.feature);
            for r in 0..2 {
                let out = &mut m[(2 * a + r) * n..(2 * a + r + 1) * n];
                for (c, h) in [(0, pm.h_robot[(r, 0)]), (1, pm.h_robot[(r, 1)]), (2, pm.h_robot[(r, 2)])]
                    .into_iter()
                    .chain([(fo, pm.h_feature[(r, 0)]), (fo + 1, pm.h_feature[(r, 1)])])
                {
                    if h != 0.0 {
                        for (o, p) in out.iter_mut().zip(self.cov.col_as_slice(c)) {
                            *o += h * p;
                        }
                    }
                }
            }
        }
        // K = M S⁻¹, column by column from the small explicit inverse (2k × 2k).
        let s_inv = small::cholesky_inverse(&ji.l, k2);
        let mut kmat = vec![0.0; n * k2];
        for c in 0..k2 {
            let kc = &mut kmat[c * n..(c + 1) * n];
            for d in 0..k2 {
                let w = s_inv[d * k2 + c];
                for (k, x) in kc.iter_mut().zip(&m[d * n..(d + 1) * n]) {
                    *k += x * w;
                }
            }
        }
        // E = M − K·S: zero for the exact optimal gain; keeping it is what
        // makes this the Joseph form for the gain actually computed.
        let mut e = m.clone();
        for c in 0..k2 {
            for d in 0..k2 {
                let sdc = ji.s[d * k2 + c];
                if sdc != 0.0 {
                    let (ec, kd) = (&mut e[c * n..(c + 1) * n], &kmat[d * n..(d + 1) * n]);
                    for (x, k) in ec.iter_mut().zip(kd) {
                        *x -= k * sdc;
                    }
                }
            }
        }
        // Everything below is done in place, so check first that it cannot
        // leave the state half-updated: with finite factors each new entry is
        // a sum of 2·2k finite products, finite unless it overflows, which the
        // magnitude bound excludes.
        let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let (km, mm, em) = (max_abs(&kmat), max_abs(&m), max_abs(&e));
        let bound = (km * mm + em * km) * (2 * k2) as f64 + max_abs(self.cov.col_as_slice(0));
        if !(bound.is_finite() && bound < 1e300) {
            return Err(EkfError::NonFinite { what: "Kalman gain or its products", value: bound });
        }
        let mut mean = self.mean.clone();
        for c in 0..k2 {
            let nu_c = ji.nu[c];
            for i in 0..n {
                mean[i] += kmat[c * n + i] * nu_c;
            }
        }
        mean[2] = wrap_angle(mean[2]);
        check_finite("updated mean", &mean)?;
        self.mean = mean;
        // P ← P − K Mᵀ − M Kᵀ + K S Kᵀ = P − K Mᵀ − E Kᵀ, column by column.
        // Entry (i, j) subtracts Σ_c (K_ic·M_jc + E_ic·K_jc) for i ≥ j; the
        // upper part of column j takes, for r < j, the very same products in
        // the same order as entry (j, r) does, so P stays exactly symmetric
        // without a strided mirroring pass, and both loops are contiguous.
        for j in 0..n {
            let col = self.cov.col_as_slice_mut(j);
            let (upper, lower) = col.split_at_mut(j);
            for c in 0..k2 {
                let (mc, kc, ec) = (&m[c * n..(c + 1) * n], &kmat[c * n..(c + 1) * n], &e[c * n..(c + 1) * n]);
                let (a, b) = (mc[j], kc[j]);
                for ((x, k), r) in lower.iter_mut().zip(&kc[j..]).zip(&ec[j..]) {
                    *x -= k * a + r * b;
                }
                let (kj, ej) = (kc[j], ec[j]);
                for ((x, mr), kr) in upper.iter_mut().zip(&mc[..j]).zip(&kc[..j]) {
                    *x -= kj * mr + ej * kr;
                }
            }
            // A variance that the update (almost) removes can end a few ulps
            // below zero by rounding; a variance is never negative. (Found by
            // `cargo xtask stress`; tests/regressions.rs in naps-experiment.)
            if lower[0] < 0.0 {
                lower[0] = 0.0;
            }
        }
        Ok(())
    }

    /// Augments the state with a new feature measured as `z` (noise `r`):
    /// `f = g(x_r, z)`, `P_ff = G_rP_rrG_rᵀ + G_zRG_zᵀ`, `P_f· = G_rP_r·`.
    /// Returns the new feature's index.
    ///
    /// # Errors
    /// [`EkfError::NonFinite`] for a non-finite measurement.
    pub fn augment(&mut self, z: &RangeBearing, r: &Mat2) -> Result<usize, EkfError> {
        self.augment_mounted(z, r, &Pose2::identity())
    }

    /// As [`SlamState::augment`], for a measurement taken by a sensor mounted
    /// at `mount` in the robot frame: `f = g(x_r ⊕ mount, z)`,
    /// `G_r = ∂g/∂s · J₁(x_r, mount)`. The identity mount is [`SlamState::augment`].
    ///
    /// # Errors
    /// [`EkfError::NonFinite`] for a non-finite measurement or mount.
    pub fn augment_mounted(&mut self, z: &RangeBearing, r: &Mat2, mount: &Pose2) -> Result<usize, EkfError> {
        check_finite("measurement", &[z.range, z.bearing])?;
        check_finite("measurement covariance", r.as_slice())?;
        check_finite("sensor mount", &[mount.x, mount.y, mount.theta])?;
        let robot = self.robot();
        let (f, gr, gz) = if *mount == Pose2::identity() {
            let (gr, gz) = sensor::inverse_observe_jacobians(&robot, z);
            (sensor::inverse_observe(&robot, z), gr, gz)
        } else {
            let sensor_pose = robot.compose(mount);
            let (j1, _) = robot.compose_jacobians(mount);
            let (gs, gz) = sensor::inverse_observe_jacobians(&sensor_pose, z);
            (sensor::inverse_observe(&sensor_pose, z), gs * j1, gz)
        };
        let n = self.dim();
        // P_f· = G_r P_r· for all existing columns (computed before growing).
        let cross: Vec<[f64; 2]> = (0..n)
            .map(|j| {
                let col = self.cov.col_as_slice(j);
                [
                    gr[(0, 0)] * col[0] + gr[(0, 1)] * col[1] + gr[(0, 2)] * col[2],
                    gr[(1, 0)] * col[0] + gr[(1, 1)] * col[1] + gr[(1, 2)] * col[2],
                ]
            })
            .collect();
        let prr = self.robot_cov();
        let pff = gr * prr * gr.transpose() + gz * r * gz.transpose();
        self.grow(n + 2);
        self.mean.extend_from_slice(&[f[0], f[1]]);
        for (j, c) in cross.iter().enumerate() {
            for a in 0..2 {
                self.cov[(n + a, j)] = c[a];
                self.cov[(j, n + a)] = c[a];
            }
        }
        for a in 0..2 {
            for b in 0..2 {
                self.cov[(n + a, n + b)] = 0.5 * (pff[(a, b)] + pff[(b, a)]);
            }
        }
        Ok(self.n_features() - 1)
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
