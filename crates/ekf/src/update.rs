//! The Joseph-form update with a joint innovation, and augmentation of the
//! map with a new feature.

use crate::error::check_finite;
use crate::{EkfError, JointInnovation, SlamState, feature_offset, small};
use naps_geometry::sensor::{self, RangeBearing};
use naps_geometry::{Mat2, Pose2, wrap_angle};

impl SlamState {
    /// The EKF update with a joint innovation computed against this state, in
    /// Joseph form (see the crate docs). The covariance is symmetrised.
    ///
    /// The innovation must come from this state as it is now (or from the
    /// state this one is an unchanged clone of): an innovation from another
    /// state, or from before a `predict`, `update` or `augment`, is refused.
    /// A successful update with at least one pairing is a new revision.
    ///
    /// # Errors
    /// [`EkfError::StaleInnovation`] when the innovation belongs to another
    /// state or an earlier revision of this one ([`crate::StateStamp`]);
    /// [`EkfError::NonFinite`] when the result is not finite. The state is
    /// then unchanged.
    pub fn update(&mut self, ji: &JointInnovation) -> Result<(), EkfError> {
        ji.check_state(self)?;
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
        // Entry (i, j) subtracts, for c = 0 … 2k − 1 in turn, K_ic·M_jc + E_ic·K_jc
        // for i ≥ j; the upper part of column j takes, for r < j, the very same
        // products in the same order as entry (j, r) does, so P stays exactly
        // symmetric without a strided mirroring pass, and both loops are
        // contiguous. The 2k columns are applied together per entry (one
        // pass over P; the order of the subtractions per entry is unchanged),
        // with 2k a constant for the common sizes so that the loop vectorises.
        let cols = Factors { n, m: &m, k: &kmat, e: &e };
        match k2 {
            2 => cols.subtract_from::<2>(&mut self.cov),
            4 => cols.subtract_from::<4>(&mut self.cov),
            6 => cols.subtract_from::<6>(&mut self.cov),
            _ => cols.subtract_from_any(&mut self.cov, k2),
        }
        self.stamp.bump();
        Ok(())
    }

    /// Augments the state with a new feature measured as `z` (range m,
    /// bearing rad; noise `r`, the covariance of `(range, bearing)` in m²,
    /// rad²):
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
        self.stamp.bump();
        Ok(self.n_features() - 1)
    }
}

/// The `2k` columns of one factor.
type Columns<'a, const K2: usize> = [&'a [f64]; K2];

/// The factors of the update's rank-2k correction, column-major `n × 2k`:
/// `M = PHᵀ`, the gain `K` and `E = M − K·S`.
struct Factors<'a> {
    n: usize,
    m: &'a [f64],
    k: &'a [f64],
    e: &'a [f64],
}

impl Factors<'_> {
    /// `P ← P − K Mᵀ − E Kᵀ` for `2k = K2` (see [`SlamState::update`]).
    fn subtract_from<const K2: usize>(&self, cov: &mut faer::Mat<f64>) {
        let n = self.n;
        let (m, k, e): (Columns<'_, K2>, Columns<'_, K2>, Columns<'_, K2>) = (
            std::array::from_fn(|c| &self.m[c * n..(c + 1) * n]),
            std::array::from_fn(|c| &self.k[c * n..(c + 1) * n]),
            std::array::from_fn(|c| &self.e[c * n..(c + 1) * n]),
        );
        for j in 0..n {
            let col = cov.col_as_slice_mut(j);
            let (upper, lower) = col.split_at_mut(j);
            let len = n - j;
            let (a, b): ([f64; K2], [f64; K2]) = (std::array::from_fn(|c| m[c][j]), std::array::from_fn(|c| k[c][j]));
            let (kl, el): ([&[f64]; K2], [&[f64]; K2]) =
                (std::array::from_fn(|c| &k[c][j..][..len]), std::array::from_fn(|c| &e[c][j..][..len]));
            let lower = &mut lower[..len];
            subtract_columns(lower, &kl, &a, &el, &b);
            let ej: [f64; K2] = std::array::from_fn(|c| e[c][j]);
            let (mu, ku): ([&[f64]; K2], [&[f64]; K2]) =
                (std::array::from_fn(|c| &m[c][..j]), std::array::from_fn(|c| &k[c][..j]));
            subtract_columns(&mut upper[..j], &mu, &b, &ku, &ej);
            clamp_variance(lower);
        }
    }

    /// [`Factors::subtract_from`] for any `2k`.
    fn subtract_from_any(&self, cov: &mut faer::Mat<f64>, k2: usize) {
        let n = self.n;
        for j in 0..n {
            let col = cov.col_as_slice_mut(j);
            let (upper, lower) = col.split_at_mut(j);
            for c in 0..k2 {
                let (mc, kc, ec) =
                    (&self.m[c * n..(c + 1) * n], &self.k[c * n..(c + 1) * n], &self.e[c * n..(c + 1) * n]);
                let (a, b) = (mc[j], kc[j]);
                for ((x, k), r) in lower.iter_mut().zip(&kc[j..]).zip(&ec[j..]) {
                    *x -= k * a + r * b;
                }
                let (kj, ej) = (kc[j], ec[j]);
                for ((x, mr), kr) in upper.iter_mut().zip(&mc[..j]).zip(&kc[..j]) {
                    *x -= kj * mr + ej * kr;
                }
            }
            clamp_variance(lower);
        }
    }
}

/// `x_i −= u_c[i]·s_c + v_c[i]·t_c` for `c = 0 … K2 − 1` in turn, per entry.
/// A function of its own so that `x` is known not to alias the factors
/// (and every slice is cut to `x`'s length): the loop then vectorises.
#[inline(never)]
fn subtract_columns<const K2: usize>(x: &mut [f64], u: &[&[f64]; K2], s: &[f64; K2], v: &[&[f64]; K2], t: &[f64; K2]) {
    let n = x.len();
    let u: [&[f64]; K2] = std::array::from_fn(|c| &u[c][..n]);
    let v: [&[f64]; K2] = std::array::from_fn(|c| &v[c][..n]);
    for i in 0..n {
        for c in 0..K2 {
            x[i] -= u[c][i] * s[c] + v[c][i] * t[c];
        }
    }
}

/// A variance that the update (almost) removes can end a few ulps below
/// zero by rounding; a variance is never negative (tests/regressions.rs in
/// naps-experiment). `lower[0]` is the diagonal entry of its column.
#[inline]
fn clamp_variance(lower: &mut [f64]) {
    if let Some(v) = lower.first_mut().filter(|v| **v < 0.0) {
        *v = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::Factors;

    /// A deterministic, well-spread pseudo-random sequence (xorshift64*).
    fn values(seed: u64, count: usize) -> Vec<f64> {
        let mut s = seed;
        (0..count)
            .map(|_| {
                s ^= s >> 12;
                s ^= s << 25;
                s ^= s >> 27;
                (s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect()
    }

    /// The per-size loops (2k = 2, 4, 6) subtract the same products in the
    /// same order as the general loop, so they give the same matrix bit for
    /// bit, at sizes around the vector width and the map sizes of a mission.
    #[test]
    fn fixed_size_corrections_equal_the_general_one_bit_for_bit() {
        for n in [3usize, 4, 5, 7, 35, 52, 83] {
            for (k2, seed) in [(2usize, 1u64), (4, 2), (6, 3)] {
                let (m, k, e) = (values(seed, n * k2), values(seed + 10, n * k2), values(seed + 20, n * k2));
                let p = values(seed + 30, n * n);
                let start = faer::Mat::<f64>::from_fn(n, n, |i, j| {
                    p[i.max(j) * n + i.min(j)] + 4.0 * f64::from(u8::from(i == j))
                });
                let factors = Factors { n, m: &m, k: &k, e: &e };
                let (mut fixed, mut general) = (start.clone(), start.clone());
                match k2 {
                    2 => factors.subtract_from::<2>(&mut fixed),
                    4 => factors.subtract_from::<4>(&mut fixed),
                    _ => factors.subtract_from::<6>(&mut fixed),
                }
                factors.subtract_from_any(&mut general, k2);
                for j in 0..n {
                    for i in 0..n {
                        assert_eq!(
                            fixed[(i, j)].to_bits(),
                            general[(i, j)].to_bits(),
                            "n = {n}, 2k = {k2}, ({i}, {j})"
                        );
                        assert_eq!(fixed[(i, j)].to_bits(), fixed[(j, i)].to_bits(), "symmetric: n = {n}, ({i}, {j})");
                    }
                }
                assert_ne!(fixed[(0, 0)], start[(0, 0)], "the correction did something");
            }
        }
    }
}
