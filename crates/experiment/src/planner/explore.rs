//! The exploring phase of `mission.plan = "active"` in a flight: when to decide, which leg is
//! flown, where its next goal is. [`crate::mission::Flight`] asks [`Explorer::next`] for the
//! goal of every exploring step and gives it only the tree, the ML pose, the target's index and
//! the survey's waypoints.

use super::{Decision, Leg, Planner, PlannerInput};
use naps_geometry::{Pose2, Vec2};
use naps_hypotheses::HypothesisTree;

/// The goal of the next exploring step, or the end of exploring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Next {
    /// Steer toward `goal`, advancing at most `max_step` metres.
    Goal {
        /// The goal (world frame).
        goal: Vec2,
        /// Largest advance, metres.
        max_step: f64,
    },
    /// Seek the target from now on.
    Seek,
}

/// The planner's state in one flight.
#[derive(Debug, Clone)]
pub struct Explorer {
    planner: Planner,
    leg: Option<Leg>,
    on_leg: usize,
    explore_steps: usize,
    survey_cursor: usize,
    last: Option<Decision>,
    decisions: u32,
}

impl Explorer {
    /// The explorer of one flight.
    pub fn new(planner: Planner) -> Self {
        Explorer { planner, leg: None, on_leg: 0, explore_steps: 0, survey_cursor: 0, last: None, decisions: 0 }
    }

    /// The goal of step `step` (about to be flown): a new decision every
    /// `planner.replan_every` steps, else the next step of the current leg.
    pub fn next(&mut self, tree: &HypothesisTree, ml: &Pose2, target: usize, survey: &[Vec2], step: u32) -> Next {
        let input = self.input(target, survey);
        let survey = input.survey;
        let replan = self.planner.settings().replan_every;
        self.last = None;
        if self.leg.is_none() || self.on_leg >= replan || (self.leg == Some(Leg::Survey) && survey.is_empty()) {
            let decision = self.planner.decide(tree, &input, step);
            self.decisions += 1;
            self.leg = if decision.seek.is_some() { None } else { decision.leg() };
            self.on_leg = 0;
            self.last = Some(decision);
        }
        let Some(leg) = self.leg else { return Next::Seek };
        let ml_target = tree.ml().feature_position(target);
        let Some((goal, max_step)) = self.planner.goal(&leg, ml_target, survey, 0, ml) else { return Next::Seek };
        self.on_leg += 1;
        self.explore_steps += 1;
        if leg == Leg::Survey {
            self.survey_cursor += 1;
        }
        Next::Goal { goal, max_step }
    }

    /// The decision made at the last [`Explorer::next`], if it made one.
    pub fn last_decision(&self) -> Option<&Decision> {
        self.last.as_ref()
    }

    /// Decisions made so far.
    pub fn decisions(&self) -> u32 {
        self.decisions
    }

    /// Exploring steps flown so far.
    pub fn explore_steps(&self) -> usize {
        self.explore_steps
    }

    /// What the planner is given at the next decision: the target, the survey's waypoints not
    /// yet flown (of `survey`, the whole survey), the steps explored.
    pub fn input<'s>(&self, target: usize, survey: &'s [Vec2]) -> PlannerInput<'s> {
        PlannerInput {
            target,
            survey: survey.get(self.survey_cursor..).unwrap_or(&[]),
            explore_steps: self.explore_steps,
        }
    }

    /// The planner.
    pub fn planner(&self) -> &Planner {
        &self.planner
    }
}
