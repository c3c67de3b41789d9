//! Posterior marginals of a joint innovation without updating the state:
//! `x_I + K_Iν`, `P_II − K_I S_J K_Iᵀ` at a cost independent of the map size
//! (what the tree scores its children with before it builds any).

use crate::{EkfError, JointInnovation, SlamState, small};
use nalgebra::{SMatrix, SVector};
use naps_geometry::{Mat3, Pose2, Vec2, wrap_angle};

impl JointInnovation {
    /// The posterior mean and covariance of the state entries `indices`, as
    /// [`SlamState::update`] would leave them, without touching the state:
    /// `x_I + M_I S⁻¹ν` and `P_II − M_I S⁻¹ M_Iᵀ`, with `M_I` the rows `I` of
    /// `PHᵀ` (the heading, state index 2, wrapped to `(−π, π]` as the update
    /// wraps it). Cost `O(|I|·k²)`, independent of the map size.
    ///
    /// # Errors
    /// [`EkfError::StaleInnovation`] when `state` is not the state this
    /// innovation was computed from, as it was then;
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

    /// `L⁻¹·(row i of M)ᵀ` into `out` (length `2k`).
    #[inline]
    pub(crate) fn whitened_row(&self, state: &SlamState, i: usize, out: &mut [f64]) {
        if out.is_empty() {
            return;
        }
        self.m_row(state, i, out);
        small::forward_substitute(&self.l, out.len(), out);
    }

    /// The posterior block of `indices` from their whitened rows `w`
    /// (`w[j·2k ..]` belongs to `indices[j]`).
    pub(crate) fn posterior_from_rows<const N: usize>(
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
    /// [`EkfError::StaleInnovation`] when `state` is not the state this
    /// innovation was computed from, as it was then.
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
