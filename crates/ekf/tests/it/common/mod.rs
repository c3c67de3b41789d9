//! Shared helpers of the EKF tests: random scenarios and a naive dense
//! reference EKF written with nalgebra `DMatrix`, independent of the crate's
//! sparse-aware kernels (it uses only `naps_geometry`'s models and Jacobians,
//! which have their own finite-difference tests).
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector, Matrix2, Matrix3};
use naps_ekf::{Pairing, SlamState, feature_offset};
use naps_geometry::sensor::{observe, observe_jacobians};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Vec2, wrap_angle};
use proptest::prelude::*;
use std::f64::consts::PI;

/// The covariance as a dense nalgebra matrix.
pub fn dense_cov(s: &SlamState) -> DMatrix<f64> {
    let c = s.covariance();
    DMatrix::from_fn(c.nrows(), c.ncols(), |i, j| c[(i, j)])
}

pub fn dense_mean(s: &SlamState) -> DVector<f64> {
    DVector::from_column_slice(s.mean())
}

/// The smallest eigenvalue of the (symmetric) dense covariance.
pub fn min_eigenvalue(p: &DMatrix<f64>) -> f64 {
    p.clone().symmetric_eigen().eigenvalues.min()
}

/// `max_ij |a − b|`.
pub fn max_abs_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    (a - b).amax()
}

/// `D·L·Lᵀ·D + diag(floor)` with `L` lower triangular from 6 entries.
pub fn spd3(l: &[f64; 6], scale: [f64; 3], floor: [f64; 3]) -> Mat3 {
    let lm = Matrix3::new(l[0], 0.0, 0.0, l[1], l[2], 0.0, l[3], l[4], l[5]);
    let d = Matrix3::from_diagonal(&nalgebra::Vector3::from(scale));
    let c = d * lm * lm.transpose() * d + Matrix3::from_diagonal(&nalgebra::Vector3::from(floor));
    (c + c.transpose()) * 0.5
}

/// `L·Lᵀ + floor·I` with `L` lower triangular from 3 entries.
pub fn spd2(l: &[f64; 3], floor: f64) -> Mat2 {
    let lm = Matrix2::new(l[0], 0.0, l[1], l[2]);
    let c = lm * lm.transpose() + Matrix2::identity() * floor;
    (c + c.transpose()) * 0.5
}

/// A measurement noise with standard deviations `sr`, `sb` and correlation `rho`.
pub fn meas_noise(sr: f64, sb: f64, rho: f64) -> Mat2 {
    Mat2::new(sr * sr, rho * sr * sb, rho * sr * sb, sb * sb)
}

/// The parameters of one random estimate (see [`Scenario::build`]).
#[derive(Debug, Clone)]
pub struct Scenario {
    pub robot: Pose2,
    pub robot_l: [f64; 6],
    /// Prior features: range 6–25 m and bearing from the initial robot, covariance factor.
    pub features: Vec<(f64, f64, [f64; 3])>,
    /// Controls before the augmentations: (φ, δ) and the Q factor.
    pub steps_before: Vec<(f64, f64, [f64; 6])>,
    /// Augmentations: range 3–15 m, bearing, noise (σ_r, σ_b, ρ).
    pub augments: Vec<(f64, f64, (f64, f64, f64))>,
    /// Controls after the augmentations (they correlate the new features further).
    pub steps_after: Vec<(f64, f64, [f64; 6])>,
}

fn arr6() -> impl Strategy<Value = [f64; 6]> {
    prop::array::uniform6(-1.0..1.0f64)
}

fn arr3() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-1.0..1.0f64)
}

fn step() -> impl Strategy<Value = (f64, f64, [f64; 6])> {
    (-PI / 2.0..PI / 2.0, 0.0..1.0f64, arr6())
}

/// Measurement noise parameters: σ_r ∈ [0.01, 0.5] m, σ_b ∈ [0.002, 0.05] rad, |ρ| ≤ 0.5.
pub fn noise() -> impl Strategy<Value = (f64, f64, f64)> {
    (0.01..0.5f64, 0.002..0.05f64, -0.5..0.5f64)
}

/// 1–8 prior features, 0–3 predictions, 0–2 augmentations, 0–2 predictions.
/// The robot moves at most 5 m (δ ≤ 1 m per step), so every feature stays
/// ≥ 1 m from it and the bearing Jacobian stays well conditioned.
pub fn scenario() -> impl Strategy<Value = Scenario> {
    (
        (-20.0..20.0f64, -20.0..20.0f64, -PI..PI),
        arr6(),
        prop::collection::vec((6.0..25.0f64, -PI..PI, arr3()), 1..=8),
        prop::collection::vec(step(), 0..=3),
        prop::collection::vec((3.0..15.0f64, -PI..PI, noise()), 0..=2),
        prop::collection::vec(step(), 0..=2),
    )
        .prop_map(|((x, y, t), robot_l, features, steps_before, augments, steps_after)| Scenario {
            robot: Pose2::new(x, y, t),
            robot_l,
            features,
            steps_before,
            augments,
            steps_after,
        })
}

fn q_of(l: &[f64; 6]) -> Mat3 {
    // σ up to ~0.2 m per axis and ~0.05 rad, plus a floor.
    spd3(l, [0.2, 0.2, 0.05], [1e-6, 1e-6, 1e-8])
}

impl Scenario {
    /// The robot prior: σ up to ~2 m and ~0.2 rad, correlated.
    pub fn robot_cov(&self) -> Mat3 {
        spd3(&self.robot_l, [2.0, 2.0, 0.2], [1e-4, 1e-4, 1e-6])
    }

    pub fn build(&self) -> SlamState {
        let mut s = SlamState::new(self.robot, &self.robot_cov()).expect("valid test fixture");
        for &(r, b, l) in &self.features {
            let m = self.robot.to_global(&Vec2::new(r * b.cos(), r * b.sin()));
            // σ up to ~1.4 m per axis, floor 0.01 m².
            let g = Gaussian2::new(m, spd2(&l, 0.01)).expect("valid test fixture");
            s.add_prior_feature(&g).expect("valid test fixture");
        }
        for (phi, delta, l) in &self.steps_before {
            s.predict(&Pose2::turn_then_advance(*phi, *delta), &q_of(l)).expect("valid test fixture");
        }
        for &(r, b, (sr, sb, rho)) in &self.augments {
            s.augment(&RangeBearing::new(r, b), &meas_noise(sr, sb, rho)).expect("valid test fixture");
        }
        for (phi, delta, l) in &self.steps_after {
            s.predict(&Pose2::turn_then_advance(*phi, *delta), &q_of(l)).expect("valid test fixture");
        }
        s
    }
}

/// Chooses up to 3 distinct features from `picks` (indices into what remains)
/// and measures each at its prediction plus a perturbation.
pub fn pairings(state: &SlamState, picks: &[(usize, f64, f64)]) -> Vec<Pairing> {
    let mut remaining: Vec<usize> = (0..state.n_features()).collect();
    let robot = state.robot();
    let mut out = Vec::new();
    for &(pick, dr, db) in picks {
        if remaining.is_empty() {
            break;
        }
        let feature = remaining.remove(pick % remaining.len());
        let z_hat = observe(&robot, &state.feature(feature).expect("valid test fixture"));
        out.push(Pairing { feature, z: RangeBearing::new(z_hat.range + dr, wrap_angle(z_hat.bearing + db)) });
    }
    out
}

/// 1–3 picks with perturbations of ≤ 0.3 m and ≤ 0.05 rad.
pub fn picks() -> impl Strategy<Value = Vec<(usize, f64, f64)>> {
    prop::collection::vec((0..1000usize, -0.3..0.3f64, -0.05..0.05f64), 1..=3)
}

/// The dense reference of one update.
pub struct DenseUpdate {
    pub h: DMatrix<f64>,
    pub nu: DVector<f64>,
    pub s: DMatrix<f64>,
    pub k: DMatrix<f64>,
    pub mean: DVector<f64>,
    /// `(I − KH)P`, symmetrised.
    pub standard: DMatrix<f64>,
    /// `(I − KH)P(I − KH)ᵀ + K R Kᵀ`.
    pub joseph: DMatrix<f64>,
    /// `νᵀS⁻¹ν`.
    pub d2: f64,
}

/// The textbook EKF update: full `H` (2k × n), `S = HPHᵀ + R`, `K = PHᵀS⁻¹`.
pub fn dense_update(state: &SlamState, pairings: &[Pairing], r: &Mat2) -> DenseUpdate {
    let n = state.dim();
    let k2 = 2 * pairings.len();
    let p = dense_cov(state);
    let x = dense_mean(state);
    let robot = state.robot();
    let mut h = DMatrix::zeros(k2, n);
    let mut nu = DVector::zeros(k2);
    let mut rj = DMatrix::zeros(k2, k2);
    for (a, pr) in pairings.iter().enumerate() {
        let f = state.feature(pr.feature).expect("valid test fixture");
        let (hr, hf) = observe_jacobians(&robot, &f).expect("valid test fixture");
        let o = feature_offset(pr.feature);
        for i in 0..2 {
            for c in 0..3 {
                h[(2 * a + i, c)] = hr[(i, c)];
            }
            for c in 0..2 {
                h[(2 * a + i, o + c)] = hf[(i, c)];
                rj[(2 * a + i, 2 * a + c)] = r[(i, c)];
            }
        }
        let v = pr.z.difference(&observe(&robot, &f));
        nu[2 * a] = v[0];
        nu[2 * a + 1] = v[1];
    }
    let s = &h * &p * h.transpose() + &rj;
    let s_inv = s.clone().try_inverse().expect("S invertible");
    let k = &p * h.transpose() * &s_inv;
    let mut mean = &x + &k * &nu;
    mean[2] = wrap_angle(mean[2]);
    let ikh = DMatrix::identity(n, n) - &k * &h;
    let standard = &ikh * &p;
    let standard = (&standard + standard.transpose()) * 0.5;
    let joseph = &ikh * &p * ikh.transpose() + &k * &rj * k.transpose();
    let d2 = (nu.transpose() * &s_inv * &nu)[(0, 0)];
    DenseUpdate { h, nu, s, k, mean, standard, joseph, d2 }
}
