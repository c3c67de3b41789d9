//! Cheap, exact bounds that rule work out before it is done: the
//! individual gate's window test, the NI prefilter's disc, the
//! Bhattacharyya test's Mahalanobis bound. Each may only say "certainly not";
//! the full computation decides everything else (`tests/shortcut*.rs`).

use crate::hypothesis::Hypothesis;
use naps_ekf::SlamState;
use naps_geometry::{Footprint, Mat2, Mat3, Pose2, RangeBearing};

/// The individual-compatibility gate of one parent, with a cheap exact
/// test that rules a feature out before its innovation covariance is built.
///
/// For a 2×2 SPD `S`, `νᵀS⁻¹ν ≥ ν_r²/S_rr` and `≥ ν_b²/S_bb`. The range
/// row of `H` is a unit vector on the position difference, so
/// `S_rr ≤ (σ_p + σ_f)² + σ_r²`; the bearing row is that difference's normal
/// over `r` minus the heading, so `S_bb ≤ ((σ_p + σ_f)/r + σ_θ)² + σ_b²`
/// (σ's: root traces of the position blocks, the heading's standard
/// deviation; standard deviations of correlated terms add at most).
pub(super) struct Gate {
    pub(super) robot: Pose2,
    pub(super) robot_cov: Mat3,
    sd_pos: f64,
    sd_theta: f64,
    var_r: f64,
    var_b: f64,
    range_noise_per_metre: f64,
    level: f64,
}

/// Where one group of a scan's measurements was taken from: a sweep's mount
/// `m` (robot frame), its world pose `x_r ⊕ m` under the parent, and the
/// lever `|m|` that turns heading uncertainty into sensor-position
/// uncertainty (`σ_s ≤ σ_p + |m|·σ_θ`).
pub(super) struct SensorSite {
    pub(super) mount: Pose2,
    pub(super) pose: Pose2,
    lever: f64,
}

impl Gate {
    pub(super) fn new(state: &SlamState, r: &Mat2, range_noise_per_metre: f64, level: f64) -> Self {
        let robot_cov = state.robot_cov();
        Gate {
            robot: state.robot(),
            sd_pos: (robot_cov[(0, 0)] + robot_cov[(1, 1)]).max(0.0).sqrt(),
            sd_theta: robot_cov[(2, 2)].max(0.0).sqrt(),
            robot_cov,
            var_r: r[(0, 0)].max(0.0),
            var_b: r[(1, 1)].max(0.0),
            range_noise_per_metre,
            level,
        }
    }

    /// The site of a sensor mounted at `mount` under this parent.
    pub(super) fn site(&self, mount: Pose2) -> SensorSite {
        if mount == Pose2::identity() {
            return SensorSite { mount, pose: self.robot, lever: 0.0 };
        }
        SensorSite { mount, pose: self.robot.compose(&mount), lever: mount.x.hypot(mount.y) }
    }

    /// True only when no measurement `zs` taken from `site` can pass feature `f`'s gate.
    pub(super) fn certainly_incompatible<'z>(
        &self,
        state: &SlamState,
        f: usize,
        site: &SensorSite,
        zs: impl IntoIterator<Item = &'z RangeBearing>,
    ) -> bool {
        let (Ok(mean), Ok(cov)) = (state.feature(f), state.feature_cov(f)) else { return false };
        let z_hat = naps_geometry::sensor::observe(&site.pose, &mean);
        // Near the sensor the bearing is ill-defined: leave it to the full gate.
        if z_hat.range.is_nan() || z_hat.range <= 1e-6 {
            return false;
        }
        let sd_sensor = if site.lever == 0.0 { self.sd_pos } else { self.sd_pos + site.lever * self.sd_theta };
        let sd = sd_sensor + (cov[(0, 0)] + cov[(1, 1)]).max(0.0).sqrt();
        let var_r = if self.range_noise_per_metre == 0.0 {
            self.var_r
        } else {
            self.var_r + (self.range_noise_per_metre * z_hat.range).powi(2)
        };
        let margin = 1.0 + 1e-9;
        let window_r = (self.level * (sd * sd + var_r)).sqrt() * margin;
        let sb = sd / z_hat.range + self.sd_theta;
        let window_b = (self.level * (sb * sb + self.var_b)).sqrt() * margin;
        zs.into_iter().all(|z| {
            (z.range - z_hat.range).abs() > window_r
                || naps_geometry::wrap_angle(z.bearing - z_hat.bearing).abs() > window_b
        })
    }
}

/// A parent's features, reduced to what bounds each child's NI gate: if
/// the disc that holds a child's posterior `k`-ellipse of a feature's
/// relative position misses the footprint, the feature contributes nothing
/// to that child and its posterior need not be computed.
///
/// The relative position is `ρ = Rᵀ(θ)·u` with `u = f − p`. For a child
/// whose joint innovation has Mahalanobis distance `s`, any linear
/// combination `eᵀx` of the state moves by at most `s·√(eᵀPe)` (the shift's
/// Mahalanobis length in the prior metric is at most `s`), so `u` moves by
/// at most `s·√tr C_u`, `C_u = P_ff − P_fp − P_pf + P_pp` its prior
/// covariance. With the child's posterior heading θ⁺ known exactly,
/// `ρ⁺` lies within `s·√tr C_u` of `ρ̃ = Rᵀ(θ⁺)·u_prior`. The posterior
/// relative covariance is `Cov(Rᵀδu + b·δθ)`, `|b| = |ρ⁺|`, whose standard
/// deviation along any direction is at most `√λ_max(C_u) + |ρ⁺|·σ_θ⁺`
/// (posterior blocks are below the prior's); so the `k`-ellipse lies within
/// `√k·(√λ_max(C_u) + |ρ⁺|·σ_θ⁺)` of `ρ⁺`. `C_u` is small for a feature
/// correlated with the robot (recently seen), which keeps the disc tight.
pub(super) struct ParentBounds {
    sqrt_k: f64,
    features: Vec<FeatureBound>,
}

struct FeatureBound {
    /// `u = f − p` at the prior means.
    u: naps_geometry::Vec2,
    /// `√tr C_u`.
    sd_trace: f64,
    /// `√λ_max(C_u)`.
    sd_max: f64,
}

/// A child's robot heading, for [`ParentBounds`].
pub(super) struct ChildFrame {
    sin: f64,
    cos: f64,
    sd_theta: f64,
    /// `√d²` of the joint innovation (0 without matches, or on the prior).
    shift: f64,
}

impl ChildFrame {
    pub(super) fn new(pose: &Pose2, cov: &Mat3, shift: f64) -> Self {
        let (sin, cos) = pose.theta.sin_cos();
        ChildFrame { sin, cos, sd_theta: cov[(2, 2)].max(0.0).sqrt(), shift }
    }
}

impl ParentBounds {
    pub(super) fn new(parent: &Hypothesis, k: f64) -> Self {
        let state = &parent.state;
        let robot = state.robot();
        let pc = state.robot_cov();
        let features = (0..state.n_features())
            .map(|f| {
                let (Ok(mean), Ok(cov), Ok(cross)) =
                    (state.feature(f), state.feature_cov(f), state.robot_feature_cov(f))
                else {
                    return FeatureBound {
                        u: naps_geometry::Vec2::zeros(),
                        sd_trace: f64::INFINITY,
                        sd_max: f64::INFINITY,
                    };
                };
                // C_u = P_ff − P_fp − P_pf + P_pp; cross = P_{r,f} (3×2), so P_pf = cross[0..2, ..].
                let cxx = cov[(0, 0)] - 2.0 * cross[(0, 0)] + pc[(0, 0)];
                let cyy = cov[(1, 1)] - 2.0 * cross[(1, 1)] + pc[(1, 1)];
                let cxy = cov[(0, 1)] - cross[(0, 1)] - cross[(1, 0)] + pc[(0, 1)];
                let half = 0.5 * (cxx + cyy);
                let lambda = half + (0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy).sqrt();
                FeatureBound {
                    u: mean - robot.position(),
                    sd_trace: (cxx + cyy).max(0.0).sqrt(),
                    sd_max: lambda.max(0.0).sqrt(),
                }
            })
            .collect();
        ParentBounds { sqrt_k: k.sqrt(), features }
    }

    #[inline]
    pub(super) fn certainly_out_of_view(&self, f: usize, child: &ChildFrame, sector: &Footprint) -> bool {
        let Some(b) = self.features.get(f) else { return false };
        let (ux, uy) = (b.u[0], b.u[1]);
        let rho = naps_geometry::Vec2::new(child.cos * ux + child.sin * uy, -child.sin * ux + child.cos * uy);
        self.disc_misses(b, &rho, child.shift * b.sd_trace, child, sector)
    }

    /// As [`ParentBounds::certainly_out_of_view`], knowing the child's exact
    /// relative mean `rho`.
    #[inline]
    pub(super) fn certainly_out_of_view_at(
        &self,
        f: usize,
        rho: &naps_geometry::Vec2,
        child: &ChildFrame,
        sector: &Footprint,
    ) -> bool {
        let Some(b) = self.features.get(f) else { return false };
        self.disc_misses(b, rho, 0.0, child, sector)
    }

    /// Whether the disc that holds the child's `k`-ellipse misses the
    /// footprint: centred at `rho`, its radius is the mean's possible
    /// displacement `moved` plus the ellipse's reach
    /// `√k·(√λ_max(C_u) + (|ρ| + moved)·σ_θ⁺)`.
    #[inline]
    fn disc_misses(
        &self,
        b: &FeatureBound,
        rho: &naps_geometry::Vec2,
        moved: f64,
        child: &ChildFrame,
        sector: &Footprint,
    ) -> bool {
        let reach = self.sqrt_k * (b.sd_max + (rho.norm() + moved) * child.sd_theta);
        let threshold = (moved + reach) * (1.0 + 1e-9) + 1e-9;
        surely_farther_than(sector, rho, threshold) || sector.distance_to(rho) > threshold
    }
}

/// True only when `footprint.distance_to(rho) > threshold` certainly holds,
/// decided with a few flops per sweep and no square root: each sweep's
/// sector lies in the disc of its range around its apex `a` and (for a
/// half-angle α ≤ π/2) in the half-planes behind its apex and outside its
/// two edge lines, so with `d = rho − a` its distance is at least
/// `|d| − R`, `−d_x` and `n±·d` (`n± = (−sin α, ±cos α)`, the edges'
/// outward normals). A margin far above the rounding of either computation
/// keeps "certainly" certain; everything else goes to `distance_to`.
#[inline]
fn surely_farther_than(footprint: &Footprint, rho: &naps_geometry::Vec2, threshold: f64) -> bool {
    let sector = footprint.sector();
    let range = sector.range();
    let (sh, ch) = (sector.sin_half_angle(), sector.cos_half_angle());
    let convex = ch >= 0.0;
    footprint.apexes().iter().all(|a| {
        let (dx, dy) = (rho[0] - a[0], rho[1] - a[1]);
        let far = threshold + 1e-9 * (1.0 + range + dx.abs() + dy.abs());
        let beyond_arc = range + far;
        let beyond_line = convex && (-dx > far || dy * ch - dx * sh > far || -dy * ch - dx * sh > far);
        beyond_line || dx * dx + dy * dy > beyond_arc * beyond_arc
    })
}

/// True when the Bhattacharyya coefficient of two pose Gaussians with mean
/// difference `diff` is certainly at most `exp(−far/8)`: the Mahalanobis
/// term `ΔᵀΣ̄⁻¹Δ` of `D_B` is at least that of any marginal, so at least the
/// position part's `Δ_pᵀΣ̄_pp⁻¹Δ_p` and the heading's `Δ_θ²/Σ̄_θθ` (cheap,
/// closed-form 2×2 and 1×1 inverses).
#[inline]
pub(super) fn bhattacharyya_surely_below(diff: &naps_geometry::Vec3, c1: &Mat3, c2: &Mat3, far: f64) -> bool {
    let a = 0.5 * (c1[(0, 0)] + c2[(0, 0)]);
    let b = 0.25 * (c1[(0, 1)] + c2[(0, 1)] + c1[(1, 0)] + c2[(1, 0)]);
    let c = 0.5 * (c1[(1, 1)] + c2[(1, 1)]);
    let t = 0.5 * (c1[(2, 2)] + c2[(2, 2)]);
    let det = a * c - b * b;
    let (dx, dy, dt) = (diff[0], diff[1], diff[2]);
    let q_pos = if det > 0.0 { (c * dx * dx - 2.0 * b * dx * dy + a * dy * dy) / det } else { 0.0 };
    let q_theta = if t > 0.0 { dt * dt / t } else { 0.0 };
    // A relative margin for the rounding of the 2×2 inverse.
    q_pos.max(q_theta) * (1.0 - 1e-9) > far
}

#[cfg(test)]
mod tests {
    use super::surely_farther_than;
    use naps_geometry::{Footprint, Sector, Vec2};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 4096, rng_seed: proptest::test_runner::RngSeed::Fixed(0xB0D5), ..ProptestConfig::default() })]

        /// The square-root-free prefilter only says "farther" where the
        /// footprint's exact distance is farther: narrow, right-angled and
        /// wider-than-a-half-plane sectors, one to six sweeps anywhere near,
        /// points around and inside, thresholds from 0 to beyond the range.
        #[test]
        fn the_prefilter_never_contradicts_the_distance(
            range in 1.0..40.0f64,
            half in prop_oneof![Just(0.19634954084936207f64), Just(std::f64::consts::FRAC_PI_2), 0.01..3.1f64],
            apexes in proptest::collection::vec((-8.0..8.0f64, -3.0..3.0f64), 1..=6),
            point in (-60.0..60.0f64, -60.0..60.0f64),
            threshold in prop_oneof![Just(0.0f64), 0.0..50.0f64],
        ) {
            let sector = Sector::new(range, half).unwrap();
            let apexes: Vec<Vec2> = apexes.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
            let fp = Footprint::swept(sector, &apexes).unwrap();
            let rho = Vec2::new(point.0, point.1);
            if surely_farther_than(&fp, &rho, threshold) {
                prop_assert!(fp.distance_to(&rho) > threshold, "{rho:?} at {} ≤ {threshold}", fp.distance_to(&rho));
            }
        }
    }

    /// It does rule out the common cases (behind, beside, beyond range), or it would be no prefilter.
    #[test]
    fn the_prefilter_rules_out_points_behind_beside_and_beyond() {
        let sector = Sector::new(20.0, 0.19634954084936207).unwrap();
        let fp = Footprint::swept(sector, &[Vec2::new(-3.0, 0.0), Vec2::new(-2.0, 0.0), Vec2::zeros()]).unwrap();
        for p in [Vec2::new(-10.0, 0.0), Vec2::new(5.0, 8.0), Vec2::new(5.0, -8.0), Vec2::new(30.0, 0.0)] {
            assert!(surely_farther_than(&fp, &p, 1.0), "{p:?}");
        }
        assert!(!surely_farther_than(&fp, &Vec2::new(10.0, 0.0), 0.0));
    }
}
