//! Gate statistics on hand-computed cases: the individual `νᵀS⁻¹ν` and the
//! joint `νᵀS_J⁻¹ν` on a state whose `S_J` is worked out by hand below.

use nalgebra::{Matrix4, Vector3, Vector4};
use naps_ekf::{Pairing, PredictedMeasurement, SlamState, StateStamp};
use naps_geometry::{Gaussian2, Mat2, Mat2x3, Mat3, Pose2, RangeBearing, Vec2, chi2_quantile};
use std::f64::consts::FRAC_PI_2;

#[test]
fn individual_mahalanobis_of_a_hand_computed_case() {
    // S = [[4, 2], [2, 3]], det 8, S⁻¹ = ⅛[[3, −2], [−2, 4]]; ν = (1, −2):
    // νᵀS⁻¹ν = (3·1 − 2·2·1·(−2) + 4·(−2)²)/8 = (3 + 8 + 16)/8 = 27/8,
    // with ν = z − ẑ for ẑ = (10, 0.5), z = (11, −1.5).
    let pm = PredictedMeasurement {
        feature: 0,
        z_hat: RangeBearing::new(10.0, 0.5),
        h_robot: Mat2x3::zeros(),
        h_feature: Mat2::identity(),
        s: Mat2::new(4.0, 2.0, 2.0, 3.0),
        stamp: StateStamp::DETACHED,
    };
    let z = RangeBearing::new(11.0, -1.5);
    assert_eq!(pm.innovation(&z), Vec2::new(1.0, -2.0));
    assert!((pm.mahalanobis_sq(&z).unwrap() - 27.0 / 8.0).abs() < 1e-14);
    // The innovation's bearing is wrapped: ẑ_b = 3.0, z_b = −3.0 differ by
    // 2π − 6 ≈ 0.283, not −6.
    let pm2 = PredictedMeasurement { z_hat: RangeBearing::new(10.0, 3.0), ..pm };
    let nu = pm2.innovation(&RangeBearing::new(10.0, -3.0));
    assert!((nu[1] - (2.0 * std::f64::consts::PI - 6.0)).abs() < 1e-14, "{nu:?}");
    // A non-PD S is an error.
    let bad = PredictedMeasurement { s: Mat2::new(1.0, 2.0, 2.0, 1.0), ..pm };
    assert!(bad.mahalanobis_sq(&z).is_err());
    let bad = PredictedMeasurement { s: Mat2::new(-1.0, 0.0, 0.0, 1.0), ..pm };
    assert!(bad.mahalanobis_sq(&z).is_err());
}

/// Robot at the origin heading East, `P_rr = diag(0.04, 0.09, 0.01)`;
/// feature 0 at (10, 0) with `diag(1, 4)`, feature 1 at (0, 5) with
/// `diag(0.25, 1)`; `R = diag(0.01, 0.0004)`.
fn hand_state(robot_var: [f64; 3]) -> (SlamState, Mat2) {
    let mut s =
        SlamState::new(Pose2::identity(), &Mat3::from_diagonal(&Vector3::from(robot_var))).expect("valid test fixture");
    s.add_prior_feature(
        &Gaussian2::new(Vec2::new(10.0, 0.0), Mat2::new(1.0, 0.0, 0.0, 4.0)).expect("valid test fixture"),
    )
    .expect("valid test fixture");
    s.add_prior_feature(
        &Gaussian2::new(Vec2::new(0.0, 5.0), Mat2::new(0.25, 0.0, 0.0, 1.0)).expect("valid test fixture"),
    )
    .expect("valid test fixture");
    (s, Mat2::new(0.01, 0.0, 0.0, 0.0004))
}

#[test]
fn joint_mahalanobis_on_a_hand_built_state() {
    let (s, r) = hand_state([0.04, 0.09, 0.01]);
    // By hand. Feature 0 (d = (10, 0), r = 10, q = 100):
    //   H_r = [[−1, 0, 0], [0, −0.1, −1]], H_f = [[1, 0], [0, 0.1]].
    // Feature 1 (d = (0, 5), r = 5, q = 25):
    //   H_r = [[0, −1, 0], [0.2, 0, −1]],  H_f = [[0, 1], [−0.2, 0]].
    // S₀₀ = H_r P_rr H_rᵀ + H_f P_f H_fᵀ + R
    //     = diag(0.04, 0.0009 + 0.01) + diag(1, 0.04) + diag(0.01, 0.0004) = diag(1.05, 0.0513).
    // S₁₁ = diag(0.09, 0.0016 + 0.01) + diag(1, 0.01) + R = diag(1.1, 0.022).
    // S₀₁ = H_r⁰ P_rr H_r¹ᵀ = [[0, −1·0.04·0.2], [−0.1·0.09·(−1), (−1)·0.01·(−1)]]
    //     = [[0, −0.008], [0.009, 0.01]]  (no prior cross-covariances).
    #[rustfmt::skip]
    let s_hand = Matrix4::new(
        1.05,    0.0,    0.0,  -0.008,
        0.0,     0.0513, 0.009, 0.01,
        0.0,     0.009,  1.1,   0.0,
        -0.008,  0.01,   0.0,   0.022,
    );
    // ẑ₀ = (10, 0), ẑ₁ = (5, π/2); ν = (0.5, 0.02, −0.2, −0.01).
    let pairs = [
        Pairing { feature: 0, z: RangeBearing::new(10.5, 0.02) },
        Pairing { feature: 1, z: RangeBearing::new(4.8, FRAC_PI_2 - 0.01) },
    ];
    let ji = s.joint_innovation(&pairs, &r).unwrap();
    let nu = Vector4::new(0.5, 0.02, -0.2, -0.01);
    for i in 0..4 {
        // ν from differences of O(10) values: ≤ ~2e-15.
        assert!((ji.innovation()[i] - nu[i]).abs() < 1e-14, "ν[{i}] = {}", ji.innovation()[i]);
        for j in 0..4 {
            let v = ji.innovation_covariance()[i * 4 + j];
            // Sums of three products of decimal constants: rounding ≤ ~1e-16.
            assert!((v - s_hand[(i, j)]).abs() < 1e-15, "S_J[{i},{j}] = {v}, by hand {}", s_hand[(i, j)]);
        }
    }
    let d2_hand = (nu.transpose() * s_hand.try_inverse().unwrap() * nu)[(0, 0)];
    // S_J has condition ~1e2: the two evaluations agree to ~1e-14 relative.
    assert!((ji.mahalanobis_sq() - d2_hand).abs() < 1e-12 * d2_hand, "{} vs {d2_hand}", ji.mahalanobis_sq());
    assert_eq!(ji.dof(), 4);
    // The individual gate of feature 0 uses the 2×2 diagonal block only.
    let pm = s.predict_measurement(0, &r).unwrap();
    let d2_0 = 0.25 / 1.05 + 0.0004 / 0.0513;
    assert!((pm.mahalanobis_sq(&pairs[0].z).unwrap() - d2_0).abs() < 1e-13);
    assert!((pm.s - Mat2::new(1.05, 0.0, 0.0, 0.0513)).amax() < 1e-15);
    // Gate decisions: this joint innovation passes χ²₄(0.95) ≈ 9.49, and an
    // outlying range (ν₀ = 5 m, ≈ 4.9σ) fails it.
    let gate = chi2_quantile(4, 0.95).unwrap();
    assert!(ji.mahalanobis_sq() < gate);
    let far = [Pairing { feature: 0, z: RangeBearing::new(15.0, 0.02) }, pairs[1]];
    assert!(s.joint_innovation(&far, &r).unwrap().mahalanobis_sq() > gate);
}

#[test]
fn joint_mahalanobis_is_the_sum_without_correlation() {
    // With an exactly known robot the two measurements are independent:
    // S_J is block diagonal and d²_J = d²₀ + d²₁.
    let (s, r) = hand_state([0.0, 0.0, 0.0]);
    let pairs = [
        Pairing { feature: 0, z: RangeBearing::new(9.0, -0.03) },
        Pairing { feature: 1, z: RangeBearing::new(5.4, FRAC_PI_2 + 0.02) },
    ];
    let ji = s.joint_innovation(&pairs, &r).unwrap();
    let s_j = ji.innovation_covariance();
    for (i, j) in [(0, 2), (0, 3), (1, 2), (1, 3)] {
        assert_eq!(s_j[i * 4 + j], 0.0);
        assert_eq!(s_j[j * 4 + i], 0.0);
    }
    let sum: f64 =
        pairs.iter().map(|p| s.predict_measurement(p.feature, &r).unwrap().mahalanobis_sq(&p.z).unwrap()).sum();
    // By hand: ν = (−1, −0.03, 0.4, 0.02); S₀ = diag(1.01, 0.0404), S₁ = diag(1.01, 0.0104).
    let by_hand = 1.0 / 1.01 + 0.0009 / 0.0404 + 0.16 / 1.01 + 0.0004 / 0.0104;
    assert!((sum - by_hand).abs() < 1e-12, "{sum} vs {by_hand}");
    assert!((ji.mahalanobis_sq() - sum).abs() < 1e-12 * sum);
}
