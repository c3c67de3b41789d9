//! The per-feature EKF of a particle: against the dense `naps_ekf::SlamState`
//! with a zero robot covariance (the pose known exactly), its Jacobians
//! against central finite differences, its covariances symmetric PSD
//! (a fixed proptest seed; `PROPTEST_CASES`, `PROPTEST_RNG_SEED` widen a
//! local hunt).

#![allow(clippy::unwrap_used, clippy::panic)]

use naps_ekf::{Pairing, SlamState};
use naps_geometry::sensor::{self, RangeBearing};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, Vec2};
use naps_particle::feature;
use proptest::prelude::*;
use proptest::test_runner::Config as ProptestConfig;

use crate::support;

fn config(cases: u64) -> ProptestConfig {
    support::config(cases, 2002)
}

/// A covariance `A Aᵀ + ε I` from four entries.
fn cov(a: [f64; 4], eps: f64) -> Mat2 {
    let a = Mat2::new(a[0], a[1], a[2], a[3]);
    let c = a * a.transpose() + Mat2::identity() * eps;
    Mat2::new(c[(0, 0)], 0.5 * (c[(0, 1)] + c[(1, 0)]), 0.5 * (c[(0, 1)] + c[(1, 0)]), c[(1, 1)])
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// The smallest eigenvalue of a symmetric 2×2 matrix.
fn min_eig(m: &Mat2) -> f64 {
    let (a, b, c) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
    0.5 * (a + c) - (0.25 * (a - c) * (a - c) + b * b).sqrt()
}

fn pose() -> impl Strategy<Value = Pose2> {
    (-20.0..20.0f64, -20.0..20.0f64, -3.1..3.1f64).prop_map(|(x, y, t)| Pose2::new(x, y, t))
}

fn mount() -> impl Strategy<Value = Pose2> {
    prop_oneof![
        Just(Pose2::identity()),
        (-2.0..0.5f64, -0.5..0.5f64, -0.3..0.3f64).prop_map(|(x, y, t)| Pose2::new(x, y, t))
    ]
}

proptest! {
    #![proptest_config(config(256))]

    /// The update of one matched feature equals the dense EKF's (zero robot
    /// covariance, the feature alone in the map), to 1e-12 relative: same
    /// `ẑ`, `S`, `d²`, posterior mean and covariance; the robot stays put.
    #[test]
    fn update_equals_the_dense_ekf(
        robot in pose(),
        mount in mount(),
        range in 2.0..40.0f64,
        bearing in -1.2..1.2f64,
        a in prop::array::uniform4(-1.0..1.0f64),
        r_diag in (1e-4..0.1f64, 1e-6..1e-2f64),
        dz in (-0.3..0.3f64, -0.05..0.05f64),
    ) {
        let sensor = robot.compose(&mount);
        let mean = sensor::inverse_observe(&sensor, &RangeBearing::new(range, bearing));
        let g = Gaussian2::new(mean, cov(a, 1e-4)).unwrap();
        let r = Mat2::new(r_diag.0, 0.0, 0.0, r_diag.1);
        let z_true = sensor::observe(&sensor, &mean);
        let z = RangeBearing::new(z_true.range + dz.0, z_true.bearing + dz.1);

        let pred = feature::predict(&sensor, &g, &r).unwrap();
        let post = feature::update(&g, &pred, &z).unwrap();

        let mut dense = SlamState::new(robot, &Mat3::zeros()).unwrap();
        dense.add_prior_feature(&g).unwrap();
        let dp = dense.predict_measurement_mounted(0, &r, &robot, &Mat3::zeros(), &mount).unwrap();
        prop_assert!(close(pred.z_hat.range, dp.z_hat.range, 1e-12) && close(pred.z_hat.bearing, dp.z_hat.bearing, 1e-12));
        for i in 0..4 {
            prop_assert!(close(pred.s[i], dp.s[i], 1e-12), "S {} vs {}", pred.s, dp.s);
            prop_assert!(close(pred.h[i], dp.h_feature[i], 1e-12));
        }
        prop_assert!(close(pred.mahalanobis_sq(&z), dp.mahalanobis_sq(&z).unwrap(), 1e-10));
        let ji = dense.joint_innovation_from(vec![dp], &[Pairing { feature: 0, z }]).unwrap();
        dense.update(&ji).unwrap();
        let (m, c) = (dense.feature(0).unwrap(), dense.feature_cov(0).unwrap());
        let scale = g.cov.abs().max();
        for i in 0..2 {
            prop_assert!((post.mean[i] - m[i]).abs() <= 1e-12 * (1.0 + m[i].abs()), "mean {} vs {}", post.mean, m);
        }
        for i in 0..4 {
            prop_assert!((post.cov[i] - c[i]).abs() <= 1e-12 * scale, "cov {} vs {}", post.cov, c);
        }
        let rb = dense.robot();
        prop_assert_eq!((rb.x, rb.y), (robot.x, robot.y));
    }

    /// Covariances stay symmetric positive semi-definite and shrink: the
    /// posterior is exactly symmetric, its eigenvalues non-negative (to
    /// rounding) and its trace at most the prior's; a new feature's
    /// covariance is symmetric PSD too.
    #[test]
    fn covariances_stay_symmetric_psd(
        sensor in pose(),
        range in 0.5..60.0f64,
        bearing in -3.0..3.0f64,
        a in prop::array::uniform4(-3.0..3.0f64),
        eps in 0.0..1e-3f64,
        r_diag in (1e-6..1.0f64, 1e-8..0.1f64),
        dz in (-1.0..1.0f64, -0.5..0.5f64),
    ) {
        let mean = sensor::inverse_observe(&sensor, &RangeBearing::new(range, bearing));
        let g = Gaussian2::new_unchecked(mean, cov(a, eps));
        let r = Mat2::new(r_diag.0, 0.0, 0.0, r_diag.1);
        let z0 = sensor::observe(&sensor, &mean);
        let z = RangeBearing::new((z0.range + dz.0).abs(), z0.bearing + dz.1);
        let pred = feature::predict(&sensor, &g, &r).unwrap();
        let post = feature::update(&g, &pred, &z).unwrap();
        let scale = g.cov.abs().max();
        prop_assert_eq!(post.cov[(0, 1)], post.cov[(1, 0)]);
        prop_assert!(min_eig(&post.cov) >= -1e-12 * scale, "posterior {}", post.cov);
        prop_assert!(post.cov.trace() <= g.cov.trace() * (1.0 + 1e-12));
        prop_assert_eq!(pred.s[(0, 1)], pred.s[(1, 0)]);
        let fresh = feature::initialise(&sensor, &z, &r);
        prop_assert_eq!(fresh.cov[(0, 1)], fresh.cov[(1, 0)]);
        prop_assert!(min_eig(&fresh.cov) >= -1e-12 * fresh.cov.abs().max());
    }

    /// `H = ∂h/∂f` against central differences of `observe`, and the columns
    /// of `G_z = ∂g/∂z` (seen through `initialise` with a unit `R` on one
    /// axis: `P = g_k g_kᵀ`) against central differences of `inverse_observe`.
    /// Step 1e-6 (of metres, radians): truncation O(h²) ≈ 1e-12 relative to
    /// second derivatives of order 1/r², rounding ≈ 1e-16/1e-6 = 1e-10; the
    /// tolerance is 1e-6 relative to the Jacobian's scale.
    #[test]
    fn jacobians_match_central_differences(sensor in pose(), range in 1.0..50.0f64, bearing in -3.0..3.0f64) {
        let z = RangeBearing::new(range, bearing);
        let f = sensor::inverse_observe(&sensor, &z);
        let g = Gaussian2::new_unchecked(f, Mat2::identity());
        let pred = feature::predict(&sensor, &g, &Mat2::identity()).unwrap();
        let h = 1e-6;
        for c in 0..2 {
            let mut e = Vec2::zeros();
            e[c] = h;
            let (p, m) = (sensor::observe(&sensor, &(f + e)), sensor::observe(&sensor, &(f - e)));
            let col = p.difference(&m) / (2.0 * h);
            for r in 0..2 {
                prop_assert!((pred.h[(r, c)] - col[r]).abs() <= 1e-6 * (1.0 + pred.h.abs().max()), "H {} vs fd {}", pred.h, col);
            }
        }
        for (k, unit) in [Mat2::new(1.0, 0.0, 0.0, 0.0), Mat2::new(0.0, 0.0, 0.0, 1.0)].iter().enumerate() {
            let p_k = feature::initialise(&sensor, &z, unit).cov;
            let (mut zp, mut zm) = (z, z);
            if k == 0 { zp.range += h; zm.range -= h; } else { zp.bearing += h; zm.bearing -= h; }
            let col = (sensor::inverse_observe(&sensor, &zp) - sensor::inverse_observe(&sensor, &zm)) / (2.0 * h);
            let outer = col * col.transpose();
            for i in 0..4 {
                prop_assert!((p_k[i] - outer[i]).abs() <= 1e-6 * (1.0 + outer.abs().max()), "G_z col {k}: {} vs {}", p_k, outer);
            }
        }
        prop_assert!(feature::initialise(&sensor, &z, &Mat2::identity()).mean == f);
    }

    /// A feature expressed in the robot frame is a rigid transform: back to
    /// the world it is the same point, and the covariance keeps trace and
    /// determinant.
    #[test]
    fn to_frame_is_rigid(robot in pose(), m in (-30.0..30.0f64, -30.0..30.0f64), a in prop::array::uniform4(-2.0..2.0f64)) {
        let g = Gaussian2::new_unchecked(Vec2::new(m.0, m.1), cov(a, 1e-3));
        let l = feature::to_frame(&robot, &g);
        prop_assert!((robot.to_global(&l.mean) - g.mean).norm() <= 1e-12 * (1.0 + g.mean.norm() + robot.position().norm()));
        prop_assert!(close(l.cov.trace(), g.cov.trace(), 1e-12));
        prop_assert!(close(l.cov.determinant(), g.cov.determinant(), 1e-9));
        prop_assert_eq!(l.cov[(0, 1)], l.cov[(1, 0)]);
    }
}

/// The likelihood is the bivariate normal density, written out.
#[test]
fn ln_density_is_the_normal_density() {
    let sensor = Pose2::new(1.0, -2.0, 0.3);
    let g = Gaussian2::new(Vec2::new(9.0, 3.0), Mat2::new(0.5, 0.1, 0.1, 0.3)).unwrap();
    let r = Mat2::new(0.01, 0.0, 0.0, 1e-4);
    let pred = feature::predict(&sensor, &g, &r).unwrap();
    let z = RangeBearing::new(pred.z_hat.range + 0.2, pred.z_hat.bearing - 0.01);
    let s = pred.s;
    let nu = Vec2::new(0.2, -0.01);
    let d2 = nu.dot(&(s.try_inverse().unwrap() * nu));
    let expected = (-0.5 * d2).exp() / (2.0 * std::f64::consts::PI * s.determinant().sqrt());
    assert!((pred.ln_density(&z) - expected.ln()).abs() < 1e-12, "{} vs {}", pred.ln_density(&z), expected.ln());
    assert!((pred.mahalanobis_sq(&z) - d2).abs() < 1e-12 * d2.max(1.0));
}

/// A feature at the sensor cannot be predicted: an error, not a panic.
#[test]
fn a_feature_at_the_sensor_is_an_error() {
    let sensor = Pose2::new(3.0, 4.0, 0.0);
    let g = Gaussian2::new_unchecked(Vec2::new(3.0, 4.0), Mat2::identity());
    assert!(feature::predict(&sensor, &g, &Mat2::identity()).is_err());
    let g = Gaussian2::new_unchecked(Vec2::new(10.0, 4.0), Mat2::zeros());
    assert!(feature::predict(&sensor, &g, &Mat2::zeros()).is_err(), "S = 0 is not positive definite");
}
