//! The configuration values of the thesis' open readings (docs/MODEL.md, "the thesis' open
//! readings and the literal profile"): optional keys whose default is today's model, left out
//! of the canonical key set (and so of every fingerprint) at their default.

use serde::{Deserialize, Serialize};

/// The default of [`MissionConfig::greedy_belief`]: thesis §4.1.1 "90% sure".
pub const DEFAULT_GREEDY_BELIEF: f64 = 0.9;

pub(crate) fn default_greedy_belief() -> f64 {
    DEFAULT_GREEDY_BELIEF
}

// Compared by bits, so that only the default itself is left out (a NaN is written out).
pub(crate) fn is_default_greedy_belief(v: &f64) -> bool {
    v.to_bits() == DEFAULT_GREEDY_BELIEF.to_bits()
}

/// How many miss factors an unmatched feature contributes per measurement (docs/MODEL.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NiFactors {
    /// One, over the union of the sweeps' sectors.
    #[default]
    PerMeasurement,
    /// One per sweep; the match reward stays one λ per measurement.
    PerSweep,
}

/// Whether features created during the mission contribute miss terms (docs/MODEL.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CreatedFeatures {
    /// From the step after their creation, as a-priori features do.
    #[default]
    Included,
    /// Never: only a-priori features are charged for being missed.
    Excluded,
}

/// When the star branch of an unmatched measurement adds a feature (docs/MODEL.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NewFeature {
    /// Always.
    #[default]
    Always,
    /// Only when no feature of the hypothesis is individually compatible (the base simulator).
    IfIncompatible,
}

/// What starts the seek of `plan = "greedy_if_see_target"` (docs/MODEL.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GreedyTrigger {
    /// The ML hypothesis matches a measurement to the target.
    #[default]
    Matched,
    /// The ML hypothesis holds at least `greedy_belief` of the belief over the
    /// live hypotheses, once it has matched an a-priori feature.
    Belief,
}

macro_rules! spelled {
    ($t:ty { $($v:ident => $s:literal),+ $(,)? }) => {
        impl $t {
            /// The TOML spelling.
            pub const fn as_str(self) -> &'static str {
                match self { $(<$t>::$v => $s),+ }
            }
            /// Whether this is the default (the key is then left out of the canonical key set).
            pub fn is_default(&self) -> bool {
                *self == <$t>::default()
            }
        }
    };
}

spelled!(NiFactors { PerMeasurement => "per_measurement", PerSweep => "per_sweep" });
spelled!(CreatedFeatures { Included => "included", Excluded => "excluded" });
spelled!(NewFeature { Always => "always", IfIncompatible => "if_incompatible" });
spelled!(GreedyTrigger { Matched => "matched", Belief => "belief" });
