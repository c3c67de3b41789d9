//! The unicycle model: closed forms, the group property, Jacobians against
//! central finite differences (`h = 1e-6`, tolerance `1e-6·(1 + |J|)` as in
//! tests/it/jacobians.rs), and the covariance propagation symmetric PSD.

use naps_geometry::unicycle::{UnicycleInput, increment, propagate, step, step_jacobians};
use naps_geometry::{Mat2, Mat3, Pose2, pose_difference, wrap_angle};
use proptest::prelude::*;

const H: f64 = 1e-6;
const TOL: f64 = 1e-6;

fn close(a: &Pose2, b: &Pose2, tol: f64) -> bool {
    pose_difference(a, b).abs().max() <= tol
}

#[test]
fn constant_arc_matches_the_circle() {
    // v = 0.5 m/s, ω = 0.25 rad/s for 4 s from (1, 2, 0.3): a circle of radius 2 m.
    let (x0, v, w, t) = (Pose2::new(1.0, 2.0, 0.3), 0.5, 0.25, 4.0);
    let r = v / w;
    let th = x0.theta + w * t;
    let expected = Pose2::new(x0.x + r * (th.sin() - x0.theta.sin()), x0.y - r * (th.cos() - x0.theta.cos()), th);
    let got = step(&x0, &UnicycleInput::new(v, w), t);
    assert!(close(&got, &expected, 1e-12), "{got:?} vs {expected:?}");
}

#[test]
fn straight_line_and_turn_in_place() {
    let x0 = Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2);
    let got = step(&x0, &UnicycleInput::new(0.1, 0.0), 10.0);
    assert!(close(&got, &Pose2::new(0.0, 1.0, std::f64::consts::FRAC_PI_2), 1e-12), "{got:?}");
    let spun = step(&x0, &UnicycleInput::new(0.0, 0.5), 2.0);
    assert!(close(&spun, &Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2 + 1.0), 1e-12), "{spun:?}");
}

#[test]
fn series_and_closed_form_agree_at_the_switch() {
    // |ω·dt/2| just below and just above 1e-2: the chord must be continuous.
    let u = UnicycleInput::new(0.3, 0.02);
    let below = increment(&u, 0.999_999);
    let above = increment(&u, 1.000_001);
    assert!(close(&below, &above, 1e-6), "{below:?} {above:?}");
}

fn fd_columns(f: impl Fn(&[f64]) -> Pose2, at: &[f64]) -> Vec<[f64; 3]> {
    (0..at.len())
        .map(|c| {
            let (mut p, mut m) = (at.to_vec(), at.to_vec());
            p[c] += H;
            m[c] -= H;
            let (fp, fm) = (f(&p), f(&m));
            [(fp.x - fm.x) / (2.0 * H), (fp.y - fm.y) / (2.0 * H), wrap_angle(fp.theta - fm.theta) / (2.0 * H)]
        })
        .collect()
}

proptest! {
    // A fixed seed: a failure is reproducible from the log.
    #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0x4b47ed), failure_persistence: None, ..proptest::test_runner::Config::default() })]
    #[test]
    fn jacobians_match_finite_differences(
        x in -20.0..20.0f64, y in -20.0..20.0f64, th in -3.1..3.1f64,
        v in -1.0..1.0f64, w in prop_oneof![Just(0.0), -1.5..1.5f64, -1e-3..1e-3f64], dt in 0.0..2.0f64,
    ) {
        let pose = Pose2::new(x, y, th);
        let u = UnicycleInput::new(v, w);
        let (f, g) = step_jacobians(&pose, &u, dt);
        let fd_x = fd_columns(|s| step(&Pose2::new(s[0], s[1], s[2]), &u, dt), &[x, y, th]);
        let fd_u = fd_columns(|s| step(&pose, &UnicycleInput::new(s[0], s[1]), dt), &[v, w]);
        for (c, col) in fd_x.iter().enumerate() {
            for r in 0..3 {
                prop_assert!((f[(r, c)] - col[r]).abs() <= TOL * (1.0 + f[(r, c)].abs()), "F[{r},{c}] {} vs {}", f[(r, c)], col[r]);
            }
        }
        for (c, col) in fd_u.iter().enumerate() {
            for r in 0..3 {
                prop_assert!((g[(r, c)] - col[r]).abs() <= TOL * (1.0 + g[(r, c)].abs()), "G[{r},{c}] {} vs {}", g[(r, c)], col[r]);
            }
        }
    }

    #[test]
    fn holding_a_command_is_a_group(
        th in -3.1..3.1f64, v in -1.0..1.0f64, w in -1.5..1.5f64, t1 in 0.0..3.0f64, t2 in 0.0..3.0f64,
    ) {
        let pose = Pose2::new(0.5, -1.0, th);
        let u = UnicycleInput::new(v, w);
        let twice = step(&step(&pose, &u, t1), &u, t2);
        let once = step(&pose, &u, t1 + t2);
        prop_assert!(close(&twice, &once, 1e-12), "{twice:?} vs {once:?}");
        prop_assert!(close(&pose.compose(&increment(&u, t1)), &step(&pose, &u, t1), 1e-12));
    }

    #[test]
    fn propagated_covariance_is_symmetric_psd(
        th in -3.1..3.1f64, v in -1.0..1.0f64, w in -1.5..1.5f64, dt in 0.0..2.0f64,
        a in prop::array::uniform6(-1.0..1.0f64), sv in 0.0..0.5f64, sw in 0.0..0.5f64, rho in -0.99..0.99f64,
    ) {
        // P = LLᵀ from an arbitrary lower-triangular L: PSD by construction (possibly singular).
        let l = Mat3::new(a[0], 0.0, 0.0, a[1], a[2], 0.0, a[3], a[4], a[5]);
        let p = l * l.transpose();
        let m = Mat2::new(sv * sv, rho * sv * sw, rho * sv * sw, sw * sw);
        let (_, q) = propagate(&Pose2::new(1.0, 1.0, th), &p, &UnicycleInput::new(v, w), &m, dt);
        prop_assert_eq!(q, q.transpose());
        let scale = 1.0 + q.abs().max();
        for e in q.symmetric_eigenvalues().iter() {
            prop_assert!(*e >= -1e-12 * scale, "eigenvalue {e} of {q}");
        }
    }
}
