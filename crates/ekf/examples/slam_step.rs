//! A few EKF-SLAM steps by hand: a robot with an uncertain start, one
//! a-priori mine, a straight run past it with a sonar that sees it and a
//! new feature that it adds to its map.
//!
//! `cargo run -p naps-ekf --example slam_step`

use naps_ekf::{EkfError, Pairing, SlamState};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Vec2, Vec3, chi2_quantile, sensor};

fn main() -> Result<(), EkfError> {
    // Start: believed at the origin heading East, ±2 m and ±3°.
    let start_cov = Mat3::from_diagonal(&Vec3::new(4.0, 4.0, 3f64.to_radians().powi(2)));
    let mut state = SlamState::new(Pose2::new(0.0, 0.0, 0.0), &start_cov)?;
    // An a-priori mine at (40, 2) m, ±3 m; the truth is at (41, 1.5).
    let mine = state.add_prior_feature(&Gaussian2::new(Vec2::new(40.0, 2.0), Mat2::identity() * 9.0)?)?;
    let truth_mine = Vec2::new(41.0, 1.5);
    let mut truth = Pose2::new(0.8, -0.6, 0.02);

    // Odometry noise per 5 m step: x, y in m², θ in rad² (robot frame).
    let q = Mat3::from_diagonal(&Vec3::new(0.05f64.powi(2), 0.05f64.powi(2), 0.2f64.to_radians().powi(2)));
    // Sonar noise: range in m², bearing in rad² (Table 4.1: 0.03 m, 0.125°).
    let r = Mat2::from_diagonal(&Vec2::new(0.03f64.powi(2), 0.125f64.to_radians().powi(2)));
    let gate = chi2_quantile(2, 0.95)?;
    let u = Pose2::new(5.0, 0.0, 0.0);

    for step in 1..=5 {
        truth = truth.compose(&u);
        state.predict(&u, &q)?;
        // A noise-free sonar return of the true mine, paired with the a-priori one.
        let z = sensor::observe(&truth, &truth_mine);
        let ji = state.joint_innovation(&[Pairing { feature: mine, z }], &r)?;
        let d2 = ji.mahalanobis_sq();
        if d2 <= gate {
            state.update(&ji)?;
        }
        let (robot, cov) = (state.robot(), state.robot_cov());
        println!(
            "step {step}: d² = {d2:7.3} ({}), robot ({:6.2}, {:5.2}) ± {:.3} m (true ({:6.2}, {:5.2}))",
            if d2 <= gate { "updated" } else { "gated out" },
            robot.x,
            robot.y,
            (cov[(0, 0)] + cov[(1, 1)]).sqrt(),
            truth.x,
            truth.y
        );
    }

    // A new feature, seen 12 m ahead and a little left: augment the map.
    let f = state.augment(&RangeBearing::new(12.0, 0.1), &r)?;
    let (m, c) = (state.feature(f)?, state.feature_cov(f)?);
    println!("new feature {f} at ({:.2}, {:.2}) ± {:.3} m", m.x, m.y, (c[(0, 0)] + c[(1, 1)]).sqrt());
    let (m, c) = (state.feature(mine)?, state.feature_cov(mine)?);
    println!("mine at ({:.2}, {:.2}) ± {:.3} m (true (41.00, 1.50))", m.x, m.y, (c[(0, 0)] + c[(1, 1)]).sqrt());
    state.check_covariance()?;
    Ok(())
}
