//! # naps-plot — figures, mission pictures and the mission replay
//!
//! Everything NAPS draws, and nothing else: this crate turns records into
//! pictures and knows no estimator. It reads what the mission loop
//! (`naps-experiment`) recorded — a [`naps_experiment::mission::Trace`], a
//! [`naps_experiment::mission::LiveTrace`] — and the worlds of
//! `naps-scenario`; it never flies, scores or steps a filter.
//!
//! - [`svg`]: a tiny, deterministic SVG writer (a [`svg::Canvas`] with fixed
//!   decimals, and a ready-made [`svg::LineChart`]), so the same drawing is
//!   the same bytes on every run and platform and pictures can be committed
//!   and diffed. The sweeps' figures and the real-data plots use it too.
//! - [`render`]: Figure 4-1 of the thesis (a sampled world) and the picture
//!   of one flown mission.
//! - [`replay`]: the interactive replay of one mission, a self-contained HTML
//!   page with every live hypothesis at every step.
//!
//! ## Determinism
//!
//! Every output is a function of its input records only: numbers are written
//! with fixed decimals, maps iterate in order, and nothing reads a clock.

pub mod render;
pub mod replay;
pub mod svg;
