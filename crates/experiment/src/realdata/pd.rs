//! The calibrated detection model of `naps_pd`: the tree's configuration
//! with its negative information taken from the profile's `P_D(r, b)`.

use super::RealDataError;
use naps_hypotheses::TreeConfig;
use naps_mrclam::SensorProfile;

/// The `naps_pd` tree configuration of `robot`.
///
/// # Errors
/// [`RealDataError::NoModel`] until the detection model is built.
pub fn model(_tree: &TreeConfig, _profile: &SensorProfile, _robot: u32) -> Result<TreeConfig, RealDataError> {
    Err(RealDataError::NoModel { estimator: "naps_pd" })
}
