//! The configuration types of the two estimators' options beyond the thesis: the active
//! planner's `[planner]` table (`mission.plan = "active"`, docs/MODEL.md "active planning") and
//! the particle filter's proposal (`estimator.particle_proposal`). Split from `config.rs`, whose
//! schema re-exports them.

use serde::{Deserialize, Serialize};

/// The active planner (`mission.plan = "active"`, docs/MODEL.md "active planning"): every few
/// steps it chooses one of a few candidate legs by the expected score gaps the tree's own
/// scorer would add between its live hypotheses, and seeks once the target's decision region
/// holds `stop_threshold` of the belief. Its keys have no effect on other plans (and are then
/// left out of [`Config::fingerprint`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerConfig {
    /// The evidence the objective predicts: detections and misses, or detections only.
    pub objective: PlannerObjective,
    /// Heading offsets of the candidate legs from the ML heading, degrees.
    pub headings_deg: Vec<f64>,
    /// Steps each candidate leg is predicted over.
    pub leg_steps: usize,
    /// Steps flown on the chosen leg before the next decision (`<= leg_steps`).
    pub replan_every: usize,
    /// Advance per exploring step, metres.
    pub step_length: f64,
    /// `τ`: seek once the ML target's decision region holds this much belief.
    pub stop_threshold: f64,
    /// Exploring steps before the robot seeks whatever the belief.
    pub max_explore_steps: usize,
    /// `M`: at most this many hypotheses (best first) enter the objective.
    pub max_hypotheses: usize,
    /// ... and no more than cover this much of the belief.
    pub mass_cover: f64,
}

/// What the active planner's objective predicts (docs/MODEL.md, "active planning").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlannerObjective {
    /// Predicted detections and predicted misses (`ln(1 − v̂·P_f)`), as the NAPS scorer counts them.
    Naps,
    /// Predicted detections only: the miss terms removed (the ablation of NI in planning).
    Pos,
}

impl PlannerObjective {
    /// The TOML spelling.
    pub const fn as_str(self) -> &'static str {
        match self {
            PlannerObjective::Naps => "naps",
            PlannerObjective::Pos => "pos",
        }
    }
}

/// The particle filter's proposal (docs/MODEL.md, "estimator.particle_proposal").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParticleProposal {
    /// The motion model (FastSLAM 1.0).
    #[default]
    Motion,
    /// The motion model conditioned on the scan's matched measurements (FastSLAM 2.0).
    Measurement,
}

impl ParticleProposal {
    /// The TOML spelling.
    pub const fn as_str(self) -> &'static str {
        match self {
            ParticleProposal::Motion => "motion",
            ParticleProposal::Measurement => "measurement",
        }
    }

    /// Whether this is the default, the motion model.
    pub const fn is_motion(&self) -> bool {
        matches!(self, ParticleProposal::Motion)
    }
}
