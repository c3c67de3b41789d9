//! # naps-experiment — the mission loop for every estimator
//!
//! This crate flies the thesis' experiment [4.1]: a simulated AUV, a true
//! world sampled by `naps-scenario`, an estimator steering it — the
//! hypothesis tree of `naps-hypotheses` under a scorer, a single-hypothesis
//! baseline of `naps-baselines`, or a particle filter of `naps-particle` —
//! and the statistics that say whether NAPS re-acquires the target more
//! often than POS.
//!
//! - [`mission`]: one mission — the simulator (truth, odometry noise, the
//!   sonar with its visibility and noise), the ML-driven control loop, the
//!   three capture plans, the seek phase, the success test — and its
//!   [`mission::MissionRecord`] (success, final distance, hypotheses, whether
//!   the true association history survived, the ML's score terms);
//!   [`mission::fly_live`] records every live hypothesis per step.
//! - [`mission::Navigator`]: the estimator seam (an API boundary): every
//!   estimator is stepped and asked through it, by the mission loop and by
//!   the recorded-data experiment (`naps-realdata`).
//! - [`estimator`]: what flies a mission — the tree under a scorer (`pos`,
//!   `naps`, `ums`), nearest neighbour or JCBB on one EKF, a particle filter
//!   without or with negative information (`pf`, `pf_naps`).
//! - [`run`]: N missions per estimator on the *same* worlds (paired seeds),
//!   in parallel with rayon, summarised in mission order.
//! - [`stats`]: proportions with Wilson intervals, paired differences,
//!   McNemar's exact test.
//! - [`tree_config`]: from a scenario configuration to the tree's (and the
//!   particle filter's and baselines'), with the costly shared parts (the
//!   Monte Carlo point set) built once per run.
//! - [`atomic`]: output files written whole or not at all, devices and
//!   FIFOs in place.
//!
//! Around it: `naps-sweep` (figure sweeps, their files, ablations),
//! `naps-realdata` (the MRCLAM experiment) and `naps-plot` (SVG figures,
//! mission pictures, the HTML replay) each depend on this crate, never the
//! other way round.
//!
//! ## Determinism
//!
//! A mission's outcome is a function of (configuration, master seed, mission
//! index, scorer) only: every random draw comes from a per-purpose stream of
//! its seed (see `naps_scenario::rng`), and a fixed number of draws is taken
//! per step, so results are the same bytes for any number of threads.

pub mod atomic;
pub mod estimator;
pub mod mission;
pub mod planner;
pub mod run;
pub mod stats;
pub mod tree_config;

/// The README's example, compiled and run as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

/// What can go wrong while running experiments.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] naps_scenario::ConfigError),
    /// The tree failed.
    #[error(transparent)]
    Tree(#[from] naps_hypotheses::TreeError),
    /// The NI machinery could not be built.
    #[error(transparent)]
    NegativeInfo(#[from] naps_negative_info::NiError),
    /// A single-hypothesis baseline was given inputs it rejects.
    #[error(transparent)]
    Baseline(#[from] naps_baselines::BaselineError),
    /// The particle filter was given inputs it rejects.
    #[error(transparent)]
    Particle(#[from] naps_particle::ParticleError),
    /// An estimator and a configuration that do not go together.
    #[error("{what} is not supported: {why}")]
    Unsupported {
        /// The combination.
        what: &'static str,
        /// Why, and what to use instead.
        why: &'static str,
    },
}

pub use atomic::write_atomic;
pub use estimator::Estimator;
