//! # naps-scenario — from a configuration and a seed to a world
//!
//! A NAPS experiment is a large number of missions, each a Bernoulli trial:
//! did the AUV end up within `d_s` of the right mine? To compare scorers
//! fairly (POS against NAPS on *the same* worlds, the thesis' §4.2–4.3, docs/RESULTS.md) and to re-run any
//! single mission years later, a mission must be a pure function of two
//! things: a [`Config`] — every number of the model, with nothing hidden in
//! code — and a [`MissionSeed`] — the experiment's master seed and the
//! mission's index. This crate is where those two things are defined and
//! where the world of a mission is made from them.
//!
//! ## Central types
//!
//! * [`Config`] and its six tables ([`WorldConfig`], [`RobotConfig`],
//!   [`SensorConfig`], [`EstimatorConfig`], [`NegativeInfoConfig`],
//!   [`MissionConfig`]). The baseline ([`Config::baseline`]) is the thesis'
//!   Table 4.1 plus the `[choice]`s of docs/MODEL.md, embedded from
//!   `fixtures/baseline.toml`. A user file names only what it changes and is
//!   merged over the baseline ([`Config::from_toml_str`]); unknown keys,
//!   wrong types and broken rules are [`ConfigError`]s that name the key path
//!   and, for a file, the line and column. [`Config::to_toml_string`] writes
//!   the canonical, commented form; [`Config::with_override`] sets one key by
//!   path (what a parameter sweep does); [`Config::fingerprint`] identifies a
//!   configuration in a results manifest.
//! * [`MissionSeed`] and [`rng::Purpose`] — see below.
//! * [`World`], made by [`sample_world`]: the published a-priori map, the
//!   true features, the target, the believed and the true start, and the
//!   survey waypoints ([`survey_waypoints`]) — with `mission.ingress =
//!   "compass8"` the whole plan turned by one of eight [`Compass8`] headings
//!   about the field's centre ([`PlanRotation`]), with `mission.approach =
//!   "compass8"` an [`ApproachPoint`] the seek phase passes first (the
//!   thesis' sea trial, §4.4).
//!
//! ## Why one random stream per purpose
//!
//! A mission needs random numbers for many unrelated things: the map, the
//! true features, the start, the odometry noise of every step, every
//! detection. Drawing them all from one generator would tie them together:
//! if NAPS and POS take different paths, they take a different number of
//! steps, and everything drawn after the first difference — including the
//! detections of features both would have seen — would differ, destroying
//! the pairing. Changing the number of features would shift the odometry
//! noise. So every *purpose* has its own generator, derived from
//! `(master, mission, purpose)` ([`MissionSeed::stream`]); changing how many
//! numbers one purpose draws never changes another's, and nothing depends on
//! which thread runs which mission. The transforms from raw bits to uniforms,
//! normals and Poisson counts are this crate's own ([`rng`]), so their values
//! are fixed by this code, not by a dependency's version. The contract is
//! written out in `docs/REPRODUCIBILITY.md`.
//!
//! ```
//! use naps_scenario::{Config, MissionSeed, sample_world};
//!
//! let config = Config::from_toml_str("[world]\nvisibility = 0.5", "example")?;
//! assert_eq!(config.world.visibility, 0.5);
//! assert_eq!(config.world.rows, 4); // everything else from the baseline
//! let world = sample_world(&config, &MissionSeed { master: 1, mission: 0 });
//! assert_eq!(world.true_features.len(), 16);
//! # Ok::<(), naps_scenario::ConfigError>(())
//! ```

mod compass;
mod config;
mod error;
mod hash;
mod keys;
mod optional;
mod overlay;
mod planner;
mod readings;
pub mod rng;
mod text;
mod toml_tree;
mod validate;
mod world;

pub use compass::{Compass8, PlanRotation};
pub use config::{
    Approach, BASELINE_TOML, Config, ConfigKey, CreatedFeatures, DEFAULT_GREEDY_BELIEF, Distance, EstimatorConfig,
    GreedyTrigger, Ingress, MatchReward, MissionConfig, NegativeInfoConfig, NewFeature, NiFactors, NiMethod, NiState,
    OPTIONAL_KEYS, OdometryModel, OptionalKey, ParticleProposal, Plan, PlannerConfig, PlannerObjective, RobotConfig,
    SensorConfig, TABLES, WorldConfig, fnv1a64,
};
pub use error::{ConfigError, Location};
pub use rng::{MissionSeed, Purpose, poisson, standard_normal, uniform_index, uniform01};
pub use text::{MAX_CONFIG_BYTES, MAX_NESTING};
pub use validate::{MAX_COVARIANCE_BYTES, MAX_FEATURES, MAX_GRID_CELLS, MAX_MAGNITUDE, MIN_EXACT_TOLERANCE};
pub use world::{
    ApproachPoint, MAX_WAYPOINTS, World, field_bounds, field_centre, grid_node, nominal_start, plan_rotation,
    prior_means, sample_world, survey_corners, survey_length, survey_waypoints,
};

#[cfg(test)]
mod tests;

/// The README's example, compiled and run as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
