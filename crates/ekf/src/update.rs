//! The Joseph-form update with a joint innovation, and augmentation of the
//! map with a new feature.

use crate::error::check_finite;
use crate::state::HEADROOM;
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
        let Some(c) = self.correction(ji)? else { return Ok(()) };
        c.subtract(&mut self.cov, None);
        self.mean = c.mean;
        self.stamp.bump();
        Ok(())
    }

    /// What [`SlamState::update`] would make of a clone of this state, built
    /// in one pass: each column of the new covariance is this one's column
    /// with the update's correction subtracted while it is in cache, instead
    /// of a whole copy followed by a whole update. The same subtractions in
    /// the same order per entry, so the result is bit for bit that of
    /// `clone()` then `update(ji)` (`tests/it/updated_copy.rs`); the copy has
    /// the room for a few features that a clone has. This is how the tree
    /// builds every surviving child of a parent but the last.
    ///
    /// # Errors
    /// As [`SlamState::update`]; this state is never changed.
    pub fn updated_copy(&self, ji: &JointInnovation) -> Result<SlamState, EkfError> {
        ji.check_state(self)?;
        let Some(c) = self.correction(ji)? else { return Ok(self.clone()) };
        let n = self.dim();
        let mut cov = faer::Mat::<f64>::with_capacity(n + HEADROOM, n + HEADROOM);
        cov.resize_with(n, n, |_, _| 0.0);
        c.subtract(&mut cov, Some(&self.cov));
        let mut mean = Vec::with_capacity(n + HEADROOM);
        mean.extend_from_slice(&c.mean);
        let mut stamp = self.stamp;
        stamp.bump();
        Ok(SlamState { mean, cov, capacity: n + HEADROOM, stamp })
    }

    /// The updated mean and the factors of the covariance correction
    /// (`None` for an innovation without pairings), checked so that
    /// applying them cannot fail.
    fn correction(&self, ji: &JointInnovation) -> Result<Option<Correction>, EkfError> {
        let k2 = ji.nu.len();
        if k2 == 0 {
            return Ok(None);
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
        // Applied in place, a correction that failed half-way would leave the
        // state half-updated, so check first that it cannot: with finite factors each new entry is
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
        Ok(Some(Correction { n, k2, mean, m, k: kmat, e }))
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

/// An update's result before it is applied: the new mean and the factors
/// of `P ← P − K Mᵀ − E Kᵀ`.
struct Correction {
    n: usize,
    k2: usize,
    mean: Vec<f64>,
    m: Vec<f64>,
    k: Vec<f64>,
    e: Vec<f64>,
}

impl Correction {
    /// Applies the covariance correction to `cov` — in place, or to a copy
    /// of `source` written column by column into `cov` (zeroed, `n × n`).
    ///
    /// Entry (i, j) subtracts, for c = 0 … 2k − 1 in turn, K_ic·M_jc + E_ic·K_jc
    /// for i ≥ j; the upper part of column j takes, for r < j, the very same
    /// products in the same order as entry (j, r) does, so P stays exactly
    /// symmetric without a strided mirroring pass, and both loops are
    /// contiguous. The 2k columns are applied together per entry (one
    /// pass over P; the order of the subtractions per entry is unchanged),
    /// with 2k a constant for the common sizes so that the loop vectorises.
    fn subtract(&self, cov: &mut faer::Mat<f64>, source: Option<&faer::Mat<f64>>) {
        let cols = Factors { n: self.n, m: &self.m, k: &self.k, e: &self.e, source };
        match self.k2 {
            2 => cols.subtract_from::<2>(cov),
            4 => cols.subtract_from::<4>(cov),
            6 => cols.subtract_from::<6>(cov),
            _ => cols.subtract_from_any(cov, self.k2),
        }
    }
}

/// The `2k` columns of one factor.
type Columns<'a, const K2: usize> = [&'a [f64]; K2];

/// The factors of the update's rank-2k correction, column-major `n × 2k`:
/// `M = PHᵀ`, the gain `K` and `E = M − K·S`.
#[derive(Clone, Copy)]
struct Factors<'a> {
    n: usize,
    m: &'a [f64],
    k: &'a [f64],
    e: &'a [f64],
    /// Copy each column from here first (`None`: update in place).
    source: Option<&'a faer::Mat<f64>>,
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
            if let Some(src) = self.source {
                col.copy_from_slice(src.col_as_slice(j));
            }
            // A column whose rows of M, K and E are all zero takes only zero
            // products (`K_i·0 + E_i·0` below, `0·M_r + 0·K_r` above): an
            // a-priori feature no update has correlated with anything (its
            // covariance with the robot and every other entry exactly +0,
            // which predict, update and augment all keep). Skipping it leaves
            // every entry as `x − 0` would; the one exception, the sign of an
            // entry that is −0.0 (invisible to comparisons and to any sum
            // with a nonzero term), is set out in docs/REPRODUCIBILITY.md.
            if (0..K2).all(|c| m[c][j] == 0.0 && k[c][j] == 0.0 && e[c][j] == 0.0) {
                continue;
            }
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

    /// [`Factors::subtract_from`] for any `2k`, every column (no zero
    /// column skipped: the reference the per-size loops are tested against).
    fn subtract_from_any(&self, cov: &mut faer::Mat<f64>, k2: usize) {
        let n = self.n;
        for j in 0..n {
            let col = cov.col_as_slice_mut(j);
            if let Some(src) = self.source {
                col.copy_from_slice(src.col_as_slice(j));
            }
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
                let (mut m, mut k, mut e) =
                    (values(seed, n * k2), values(seed + 10, n * k2), values(seed + 20, n * k2));
                let p = values(seed + 30, n * n);
                // Every third index from 3 on is dormant (n ≥ 7): zero rows
                // in the factors, zero covariance with every other index, as
                // an untouched a-priori feature has; the per-size loops skip
                // those columns, the general one does not.
                let dormant = |i: usize| n >= 7 && i >= 3 && i.is_multiple_of(3);
                for c in 0..k2 {
                    for i in (0..n).filter(|&i| dormant(i)) {
                        (m[c * n + i], k[c * n + i], e[c * n + i]) = (0.0, 0.0, 0.0);
                    }
                }
                let start = faer::Mat::<f64>::from_fn(n, n, |i, j| {
                    let v = p[i.max(j) * n + i.min(j)] + 4.0 * f64::from(u8::from(i == j));
                    if i != j && (dormant(i) || dormant(j)) { 0.0 } else { v }
                });
                let factors = Factors { n, m: &m, k: &k, e: &e, source: None };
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
                // The same, written into a copy of the start matrix (updated_copy's path).
                let mut into = faer::Mat::<f64>::zeros(n, n);
                let copying = Factors { source: Some(&start), ..factors };
                match k2 {
                    2 => copying.subtract_from::<2>(&mut into),
                    4 => copying.subtract_from::<4>(&mut into),
                    _ => copying.subtract_from::<6>(&mut into),
                }
                for j in 0..n {
                    for i in 0..n {
                        assert_eq!(into[(i, j)].to_bits(), general[(i, j)].to_bits(), "copy: n = {n}, ({i}, {j})");
                    }
                }
            }
        }
    }
}
