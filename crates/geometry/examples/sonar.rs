//! The sonar of NAPS in a few lines: where a mine appears to the robot, whether
//! the footprint covers it, how sure the robot is of it, and how alike two pose
//! estimates are.
//!
//! `cargo run -p naps-geometry --example sonar`

use naps_geometry::{
    Gaussian2, GeometryError, Mat2, Mat3, Pose2, Sector, Vec2, Vec3, bhattacharyya_distance_pose, chi2_quantile, sensor,
};

fn main() -> Result<(), GeometryError> {
    // The robot at (10 m, 5 m), heading 30° left of East; a mine 20 m ahead.
    let robot = Pose2::new(10.0, 5.0, 30f64.to_radians());
    let mine = robot.to_global(&Vec2::new(20.0, 0.0));
    let z = sensor::observe(&robot, &mine);
    println!("mine at ({:.2}, {:.2}) m: range {:.2} m, bearing {:.4} rad", mine.x, mine.y, z.range, z.bearing);

    // The footprint of Table 4.1 (range 30 m, half-angle 11.25°).
    let sonar = Sector::new(30.0, 11.25f64.to_radians())?;
    println!("in the footprint: {}; footprint area {:.1} m²", sonar.contains(&robot, &mine), sonar.area());

    // The robot's belief about the mine: 2 m along-track, 1 m across.
    let belief = Gaussian2::new(mine + Vec2::new(1.0, -0.5), Mat2::new(4.0, 0.0, 0.0, 1.0))?;
    let k95 = chi2_quantile(2, 0.95)?;
    let e = belief.ellipse(k95);
    println!(
        "95 % ellipse: semi-axes {:.2} m × {:.2} m; the true mine is at Mahalanobis² {:.2} (gate {k95:.3})",
        e.semi_major,
        e.semi_minor,
        belief.mahalanobis_sq(&mine)?
    );

    // Moving the robot: compound a 5 m step with a 10° turn, and its Jacobians.
    let step = Pose2::turn_then_advance(10f64.to_radians(), 5.0);
    let (j_pose, j_step) = robot.compose_jacobians(&step);
    let next = robot.compose(&step);
    println!(
        "after the step: ({:.2}, {:.2}, {:.4}); ∂(x⊕u)/∂x =\n{j_pose:.3}∂(x⊕u)/∂u =\n{j_step:.3}",
        next.x, next.y, next.theta
    );

    // Two pose estimates 3 m apart: Bhattacharyya distance (no underflow, unlike the coefficient).
    let cov = Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 0.01)); // m², m², rad²
    let other = Pose2::new(next.x + 3.0, next.y, next.theta);
    let db = bhattacharyya_distance_pose(&next, &cov, &other, &cov)?;
    println!("Bhattacharyya distance {db:.4}, coefficient {:.4}", (-db).exp());
    Ok(())
}
