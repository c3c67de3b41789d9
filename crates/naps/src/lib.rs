//! # naps — negative and positive scoring for multi-hypothesis SLAM
//!
//! The facade: it re-exports the workspace's library crates under one name,
//! so a user can depend on `naps` alone, or on the single crates it is made
//! of. `naps::geometry` has the SE(2) poses, the sonar and its footprint;
//! `naps::ekf` the EKF-SLAM estimate of one hypothesis;
//! `naps::negative_info` the probability `P_f` that a feature lies in the
//! footprint; `naps::hypotheses` the hypothesis tree and its POS, NAPS and
//! UMS scorers; `naps::scenario` configurations, worlds and seeded random
//! streams; `naps::baselines` the single-hypothesis associators a user
//! would pick instead (nearest neighbour, JCBB); `naps::particle` a
//! particle filter with and without negative information;
//! `naps::mrclam` the UTIAS MRCLAM recorded data (reader, leak guard,
//! calibration); `naps::experiment` the mission loop for every estimator
//! and paired runs; `naps::sweep` the thesis figure sweeps, their files and
//! ablations; `naps::realdata` the estimators on the MRCLAM data;
//! `naps::plot` the SVG figures, mission pictures and the HTML replay.
//! docs/ARCHITECTURE.md maps each to its invariants, docs/MODEL.md gives the
//! equations.
//!
//! `naps::experiment` also keeps the paths the four had when they were one
//! crate (`naps::experiment::sweep`, `::ablation`, `::realdata`, `::svg`,
//! `::render`, `::replay`).
//!
//! Re-exports only: the `naps` command line is its own package, `naps-cli`
//! (crates/cli), so depending on this crate compiles no argument parser,
//! progress bar, signal handler or allocator.

pub use naps_baselines as baselines;
pub use naps_ekf as ekf;
pub use naps_geometry as geometry;
pub use naps_hypotheses as hypotheses;
pub use naps_mrclam as mrclam;
pub use naps_negative_info as negative_info;
pub use naps_particle as particle;
pub use naps_plot as plot;
pub use naps_realdata as realdata;
pub use naps_scenario as scenario;
pub use naps_sweep as sweep;

/// The mission loop for every estimator (`naps-experiment`), with the
/// sweeps, the recorded-data experiment and the pictures at the paths they
/// had inside it.
pub mod experiment {
    pub use naps_experiment::*;
    pub use naps_plot::{render, replay, svg};
    pub use naps_realdata as realdata;
    pub use naps_sweep as sweep;
    pub use naps_sweep::ablation;
}

/// The README's example, compiled and run as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
