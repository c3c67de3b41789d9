//! Every analytic Jacobian against central finite differences.
//!
//! Step and tolerance: central differences with `h = 1e-6` have truncation
//! error `h²/6·|f'''|` and rounding error `≈ ε·|f|/h`. Over these inputs
//! (`|f| ≤ ~150`, ranges ≥ 0.5 m so `|f'''| ≤ ~50` for the bearing's `1/r³`
//! terms) both are ≤ ~3e-8, so each entry is compared to
//! `TOL·(1 + |J_ij|)` with `TOL = 1e-6` — loose enough for rounding, while a
//! wrong sign or a missing term is an O(1) error.
//! Angular outputs are differenced with `wrap_angle`, so the ±π cut does not
//! produce spurious 2π jumps.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use naps_geometry::sensor::{
    self, inverse_observe, inverse_observe_jacobians, observe, observe_jacobians, relative_position,
    relative_position_jacobians,
};
use naps_geometry::{Pose2, RangeBearing, Vec2, pose_difference, wrap_angle};
use proptest::prelude::*;
use std::f64::consts::PI;

const H: f64 = 1e-6;
const TOL: f64 = 1e-6;

/// Central-difference Jacobian of `f: ℝⁿ → ℝᵐ`; `angular[i]` marks output
/// components to difference with wrapping.
fn fd_jacobian(f: impl Fn(&DVector<f64>) -> DVector<f64>, x: &DVector<f64>, angular: &[bool]) -> DMatrix<f64> {
    let m = f(x).len();
    let mut j = DMatrix::zeros(m, x.len());
    for c in 0..x.len() {
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[c] += H;
        xm[c] -= H;
        let (fp, fm) = (f(&xp), f(&xm));
        for r in 0..m {
            let d = if angular[r] { wrap_angle(fp[r] - fm[r]) } else { fp[r] - fm[r] };
            j[(r, c)] = d / (2.0 * H);
        }
    }
    j
}

fn assert_jacobian_close<const R: usize, const C: usize>(analytic: &SMatrix<f64, R, C>, fd: &DMatrix<f64>, what: &str) {
    assert_eq!((fd.nrows(), fd.ncols()), (R, C));
    for r in 0..R {
        for c in 0..C {
            let (a, n) = (analytic[(r, c)], fd[(r, c)]);
            assert!((a - n).abs() <= TOL * (1.0 + a.abs()), "{what}[{r},{c}]: analytic {a}, finite difference {n}");
        }
    }
}

fn pose() -> impl Strategy<Value = Pose2> {
    (-50.0..50.0f64, -50.0..50.0f64, -PI..PI).prop_map(|(x, y, t)| Pose2::new(x, y, t))
}

fn control() -> impl Strategy<Value = Pose2> {
    (-5.0..5.0f64, -5.0..5.0f64, -PI..PI).prop_map(|(x, y, t)| Pose2::new(x, y, t))
}

/// A feature 0.5–40 m from `pose` in any direction (closer points make the
/// bearing's curvature, ∝ 1/r², blow up the FD truncation error).
fn pose_and_feature() -> impl Strategy<Value = (Pose2, Vec2)> {
    (pose(), 0.5..40.0f64, -PI..PI).prop_map(|(p, r, b)| (p, Vec2::new(p.x + r * b.cos(), p.y + r * b.sin())))
}

fn pose_of(v: &DVector<f64>) -> Pose2 {
    Pose2::new(v[0], v[1], v[2])
}

proptest! {
    // A fixed seed: a failure is reproducible from the log.
    #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0x30cf54), failure_persistence: None, ..proptest::test_runner::Config::default() })]
    #[test]
    fn compose_jacobians_match_finite_differences(x in pose(), u in control()) {
        let (j1, j2) = x.compose_jacobians(&u);
        let angular = [false, false, true];
        let f_x = |v: &DVector<f64>| DVector::from_column_slice(pose_of(v).compose(&u).to_vector().as_slice());
        let f_u = |v: &DVector<f64>| DVector::from_column_slice(x.compose(&pose_of(v)).to_vector().as_slice());
        assert_jacobian_close(&j1, &fd_jacobian(f_x, &DVector::from_column_slice(x.to_vector().as_slice()), &angular), "J1");
        assert_jacobian_close(&j2, &fd_jacobian(f_u, &DVector::from_column_slice(u.to_vector().as_slice()), &angular), "J2");
    }

    #[test]
    fn observe_jacobians_match_finite_differences((x, f) in pose_and_feature()) {
        let (hr, hf) = observe_jacobians(&x, &f).unwrap();
        let angular = [false, true];
        let obs = |z: RangeBearing| DVector::from_vec(vec![z.range, z.bearing]);
        let f_r = |v: &DVector<f64>| obs(observe(&pose_of(v), &f));
        let f_f = |v: &DVector<f64>| obs(observe(&x, &Vec2::new(v[0], v[1])));
        assert_jacobian_close(&hr, &fd_jacobian(f_r, &DVector::from_column_slice(x.to_vector().as_slice()), &angular), "∂h/∂x_r");
        assert_jacobian_close(&hf, &fd_jacobian(f_f, &DVector::from_column_slice(f.as_slice()), &angular), "∂h/∂f");
    }

    #[test]
    fn inverse_observe_jacobians_match_finite_differences(x in pose(), r in 0.0..40.0f64, b in -PI..PI) {
        let z = RangeBearing::new(r, b);
        let (gr, gz) = inverse_observe_jacobians(&x, &z);
        let angular = [false, false];
        let f_r = |v: &DVector<f64>| DVector::from_column_slice(inverse_observe(&pose_of(v), &z).as_slice());
        let f_z = |v: &DVector<f64>| DVector::from_column_slice(inverse_observe(&x, &RangeBearing::new(v[0], v[1])).as_slice());
        assert_jacobian_close(&gr, &fd_jacobian(f_r, &DVector::from_column_slice(x.to_vector().as_slice()), &angular), "∂g/∂x_r");
        assert_jacobian_close(&gz, &fd_jacobian(f_z, &DVector::from_vec(vec![r, b]), &angular), "∂g/∂z");
    }

    #[test]
    fn relative_position_jacobians_match_finite_differences((x, f) in pose_and_feature()) {
        let (jr, jf) = relative_position_jacobians(&x, &f);
        let angular = [false, false];
        let f_r = |v: &DVector<f64>| DVector::from_column_slice(relative_position(&pose_of(v), &f).as_slice());
        let f_f = |v: &DVector<f64>| DVector::from_column_slice(relative_position(&x, &Vec2::new(v[0], v[1])).as_slice());
        assert_jacobian_close(&jr, &fd_jacobian(f_r, &DVector::from_column_slice(x.to_vector().as_slice()), &angular), "∂ρ/∂x_r");
        assert_jacobian_close(&jf, &fd_jacobian(f_f, &DVector::from_column_slice(f.as_slice()), &angular), "∂ρ/∂f");
    }

    #[test]
    fn observe_and_inverse_observe_are_inverse((x, f) in pose_and_feature()) {
        // g(x_r, h(x_r, f)) = f to rounding (|f| ≤ 90 m ⇒ ≤ ~1e-13 m).
        let back = inverse_observe(&x, &observe(&x, &f));
        prop_assert!((back - f).norm() <= 1e-11, "{back:?} vs {f:?}");
        // h(x_r, g(x_r, z)) = z for z with a wrapped bearing.
        let z = observe(&x, &f);
        prop_assert!(z.bearing > -PI && z.bearing <= PI);
        let z2 = observe(&x, &inverse_observe(&x, &z));
        prop_assert!(z2.difference(&z).norm() <= 1e-11);
        // The measured point in the sensor frame is the relative position.
        prop_assert!((z.to_local() - relative_position(&x, &f)).norm() <= 1e-11);
    }

    #[test]
    fn relative_gaussian_is_j_sigma_jt(
        (x, f) in pose_and_feature(),
        l in prop::collection::vec(-1.0..1.0f64, 15),
    ) {
        // A random SPD 5×5 covariance Σ = L Lᵀ + 0.01·I.
        let mut lm = SMatrix::<f64, 5, 5>::zeros();
        let mut k = 0;
        for i in 0..5 {
            for j in 0..=i {
                lm[(i, j)] = l[k];
                k += 1;
            }
        }
        let cov = lm * lm.transpose() + SMatrix::<f64, 5, 5>::identity() * 0.01;
        let mean = SVector::<f64, 5>::from_column_slice(&[x.x, x.y, x.theta, f[0], f[1]]);
        let g = sensor::relative_gaussian(&mean, &cov);
        let rel = |v: &DVector<f64>| DVector::from_column_slice(relative_position(&pose_of(v), &Vec2::new(v[3], v[4])).as_slice());
        let j = fd_jacobian(rel, &DVector::from_column_slice(mean.as_slice()), &[false, false]);
        let sigma = DMatrix::from_column_slice(5, 5, cov.as_slice());
        let expected = &j * sigma * j.transpose();
        // The FD error δJ (only the θ column is non-linear: δJ ≲ 1e-10·|ρ|)
        // enters J Σ Jᵀ as ≤ 2·|δJ|·|Σ|·|J|, relative to J Σ Jᵀ (≥ 0.01·J Jᵀ)
        // at most ~1e-8; the bound 1e-6·(1 + max|J Σ Jᵀ|) leaves margin, while
        // a wrong Jacobian term is an O(1) relative error.
        let scale = 1.0 + expected.amax();
        for r in 0..2 {
            for c in 0..2 {
                let (a, b) = (g.cov[(r, c)], expected[(r, c)]);
                prop_assert!((a - b).abs() <= 1e-6 * scale, "cov[{r},{c}]: {a} vs {b}");
            }
        }
        prop_assert_eq!(g.cov[(0, 1)], g.cov[(1, 0)], "exactly symmetric");
        prop_assert!((g.mean - relative_position(&x, &f)).norm() == 0.0);
        prop_assert!(g.min_eigenvalue() >= -1e-12 * (1.0 + g.max_eigenvalue()));
    }
}

#[test]
fn observe_jacobian_rejects_a_feature_at_the_robot() {
    let x = Pose2::new(1.0, 2.0, 0.3);
    assert!(observe_jacobians(&x, &Vec2::new(1.0, 2.0)).is_err());
    assert!(observe_jacobians(&x, &Vec2::new(1.0 + 1e-12, 2.0)).is_err());
    assert!(observe_jacobians(&x, &Vec2::new(f64::NAN, 2.0)).is_err());
    assert!(observe_jacobians(&x, &Vec2::new(1.0 + 1e-6, 2.0)).is_ok());
}

#[test]
fn observe_known_values() {
    // From (1, 2) heading π/2 a feature at (1, 5) is 3 m dead ahead, one at
    // (0, 2) is 1 m to the left (bearing +π/2), one at (1, 1) dead astern (π).
    let x = Pose2::new(1.0, 2.0, PI / 2.0);
    let z = observe(&x, &Vec2::new(1.0, 5.0));
    assert!((z.range - 3.0).abs() < 1e-15 && z.bearing.abs() < 1e-15, "{z:?}");
    let z = observe(&x, &Vec2::new(0.0, 2.0));
    assert!((z.range - 1.0).abs() < 1e-15 && (z.bearing - PI / 2.0).abs() < 1e-15, "{z:?}");
    let z = observe(&x, &Vec2::new(1.0, 1.0));
    assert!((z.range - 1.0).abs() < 1e-15 && (z.bearing.abs() - PI).abs() < 1e-15 && z.bearing > -PI, "{z:?}");
    let d = pose_difference(&x, &x);
    assert_eq!(d.norm(), 0.0);
}
