//! # naps — negative and positive scoring for multi-hypothesis SLAM
//!
//! The facade: it re-exports the workspace's crates under one name, so a user
//! can depend on `naps` alone, or on the single crates it is made of.

pub use naps_ekf as ekf;
pub use naps_experiment as experiment;
pub use naps_geometry as geometry;
pub use naps_hypotheses as hypotheses;
pub use naps_negative_info as negative_info;
pub use naps_scenario as scenario;

/// The README's example, compiled and run as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
