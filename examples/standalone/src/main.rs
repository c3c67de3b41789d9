//! An EKF-SLAM step with negative information, written against the
//! published API of three NAPS crates only: predict, gate and update on a
//! detected mine, then the evidence of a second mine that was *not* seen.

use naps_ekf::nalgebra::Vector3;
use naps_ekf::{Pairing, SlamState};
use naps_geometry::sensor::relative_gaussian;
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Sector, Vec2, chi2_quantile};
use naps_negative_info::{Exact, FootprintProbability, ln_miss};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut state = SlamState::new(Pose2::new(0.0, 0.0, 0.0), &Mat3::from_diagonal(&Vector3::new(1.0, 1.0, 0.01)))?;
    let seen = state.add_prior_feature(&Gaussian2::new(Vec2::new(20.0, 1.0), Mat2::identity() * 4.0)?)?;
    let unseen = state.add_prior_feature(&Gaussian2::new(Vec2::new(25.0, -2.0), Mat2::identity() * 4.0)?)?;
    // Odometry noise (x, y in m², θ in rad²) and sonar noise (range m², bearing rad²).
    state.predict(&Pose2::new(5.0, 0.0, 0.0), &Mat3::from_diagonal(&Vector3::new(0.01, 0.01, 1e-4)))?;
    let r = Mat2::from_diagonal(&Vec2::new(0.03f64.powi(2), 0.125f64.to_radians().powi(2)));
    let ji = state.joint_innovation(&[Pairing { feature: seen, z: RangeBearing::new(15.1, 0.06) }], &r)?;
    let gate = chi2_quantile(2, 0.95)?;
    println!("d² = {:.3} (gate {gate:.3})", ji.mahalanobis_sq());
    if ji.mahalanobis_sq() > gate {
        return Err("the detection does not fit the mine".into());
    }
    // The unseen mine's posterior, relative to the sensor, and its footprint probability.
    let (mean, cov) = ji.posterior_view(&state)?.robot_feature(unseen)?;
    let sonar = Sector::new(30.0, 11.25f64.to_radians())?;
    let p = Exact::new(1e-9)?.probability(&relative_gaussian(&mean, &cov), &sonar);
    println!("P(unseen mine in the footprint) = {p:.4}; C_neg = {:.4}", ln_miss(0.9, p, 1e-9));
    state.update(&ji)?;
    state.check_covariance()?;
    println!("robot after the update: {:?}", state.robot());
    // The joint covariance is a faer matrix (naps_ekf::faer), and an estimate
    // can be rebuilt from it (validated).
    let copy = SlamState::from_joint(state.mean(), state.covariance())?;
    assert_eq!(copy.mean(), state.mean());
    Ok(())
}
