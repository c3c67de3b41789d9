//! # naps-mrclam — the UTIAS MRCLAM datasets as a NAPS estimator meets them
//!
//! ## Why this crate exists
//!
//! Everything else in NAPS has only met data it generated itself. The UTIAS
//! Multi-Robot Cooperative Localization and Mapping datasets (K. Y. K. Leung,
//! Y. Halpern, T. D. Barfoot, H. H. T. Liu, IJRR 30(8), 2011) are real: five
//! robots with monocular cameras among 15 barcoded tubes, range–bearing
//! detections of barcodes, velocity-command odometry (~67 Hz) and Vicon
//! ground truth, in nine datasets. This crate reads any of them and turns a
//! robot's log into what an estimator of *unknown* association may see, and
//! measures the camera against the ground truth (a [`SensorProfile`]).
//!
//! ## The leak guard
//!
//! Each detection's barcode *is* the true association. An experiment that
//! tests association must not let it reach the estimator, so the split is a
//! type boundary, not a convention: [`split`] returns an [`EstimatorInput`]
//! — frames of [`Detection`]s (time, range, bearing) and the odometry folded
//! per frame — which has no field for a barcode, a subject or a pose of the
//! truth; and a [`Labels`] value, per frame and detection index, the barcode
//! and its [`Subject`] (landmark, robot or unknown), joined by (frame time,
//! index). [`rejoin`] reverses it; `tests/it/leak_guard.rs` shows the round trip
//! and names every estimator-side field in exhaustive patterns, so adding one
//! fails to compile there. The ground truth stays in the [`Dataset`].
//!
//! ## Frames, the clock and the folded odometry
//!
//! The camera logs only frames with a detection. Detections within
//! [`FrameOptions::merge_within`] (20 ms) of a frame's first one are that
//! frame (one image's stamps differ by up to 2 ms). The period is estimated
//! from the gaps between logged frames ([`estimate_period`]); the unlogged
//! empty frames are put back between logged ones ([`clock_times`]), which is
//! what makes negative information possible at all. Between consecutive
//! frames the velocity commands are held (zero-order) and composed as exact
//! unicycle arcs into one [`naps_geometry::Pose2`] increment per frame.
//!
//! ## The math, step by step
//!
//! | step | equation | function |
//! |---|---|---|
//! | frame grouping | `t_j − t_first ≤ merge_within` | [`group_frames`] |
//! | camera period | `P₀` = lower quartile of gaps, `P ← Σgᵢ/Σkᵢ`, `kᵢ = round(gᵢ/P)` | [`estimate_period`] |
//! | empty frames | `k = round((t_b − t_a)/P) ≥ 2` ⇒ `t_a + j(t_b − t_a)/k`, `j < k` | [`clock_times`] |
//! | odometry per frame | `Δ = ⊕_i f((0,0,0), (v_i, ω_i), dt_i)` over the held pieces | [`fold_odometry`], [`compose_segments`] |
//! | unicycle arc and Jacobians | `naps_geometry::unicycle` | [`naps_geometry::unicycle::step`] |
//! | ground truth at `t` | linear in `x, y`, shorter arc in `θ`; none across gaps | [`Trajectory::pose_at`] |
//! | residuals | `Δr = r − ‖m − t‖`, `Δb = wrap(b − h_b(x_GT, m))` | [`calibrate`] |
//! | robust σ | `1.4826 · median(|Δ − median Δ|)` | [`profile::NoiseStats`] |
//! | occlusion | nearer occluder with `|b′ − b| < atan(ρ/r′)` | [`calibrate`] |
//! | P_D, burstiness | `detected/n`; `P(d∣d₋₁)`, `P(d∣m₋₁)` | [`profile::Count`], [`profile::Burst`] |
//! | odometry error | `e = (x_a⁻¹ ⊕ x_b) ⊖ Δ` over ≥ 1 s windows, `σ² = Σe²/ΣΔt` | [`profile::OdometryNoise`] |
//!
//! ## Documented behaviours of the reader
//!
//! * `#` lines are comments, blank lines skipped, fields split on any
//!   whitespace, exact field counts, finite numbers, plain integers.
//! * A barcode not in `Barcodes.dat` is **kept**, labelled
//!   [`Subject::Unknown`], and **counted** by the calibration.
//! * Records out of time order are **kept and counted**
//!   ([`FileReport::out_of_order`]); the file is re-sorted (stable).
//! * Repeated times are **counted**; ground truth keeps the first record,
//!   odometry the last (the earlier command held for 0 s), measurements all.
//! * A zero Δt contributes nothing to the folded odometry; a long one (next
//!   command late by more than [`FrameOptions::long_hold`]) is **held and
//!   counted** ([`EstimatorInput::long_holds`]).
//! * Ground-truth coverage gaps (beyond the end, or between samples more than
//!   `max_gap` apart) give **no pose** ([`Trajectory::pose_at`] is `None`,
//!   never a clamped value); the calibration counts such frames and skips them.
//! * Robots are discovered from the `Robot{i}_*.dat` names; neither five
//!   robots nor fifteen landmarks are assumed.
//!
//! ## Error policy
//!
//! Reading returns a [`MrclamError`] naming the file, the 1-based line, the
//! field and the text of the first bad line; options out of range are
//! [`MrclamError::Invalid`]. Nothing panics on any input
//! (`tests/it/malformed.rs` feeds arbitrary lines).
#![cfg_attr(docsrs, feature(doc_cfg))]

pub mod calibrate;
mod dataset;
mod error;
pub mod frames;
pub mod profile;
pub mod read;

pub use calibrate::{CalibrateOptions, Seen, calibrate, seen_from};
pub use dataset::{Dataset, RobotLog, Subject, Trajectory};
pub use error::MrclamError;
pub use frames::{
    Detection, DetectionLabel, EstimatorInput, Frame, FrameLabels, FrameOptions, Labels, OdometrySegment, ScanClock,
    clock_times, compose_segments, estimate_period, fold_odometry, group_frames, rejoin, split,
};
pub use profile::SensorProfile;
pub use read::{BarcodeTable, FileReport, GroundTruthPose, Landmark, MeasurementRecord, OdometryRecord};

/// The sensor profile calibrated on the full dataset 6 (all five robots), as
/// committed in `fixtures/mrclam/dataset6-profile.toml` (a test keeps the two
/// equal): the default camera of `naps mrclam run` on every dataset.
pub const DATASET6_PROFILE: &str = include_str!("../dataset6-profile.toml");

/// The README's example, compiled and run as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
