//! World generation (docs/MODEL.md): the a-priori map, the true field, the
//! target, the start, and the planned survey.

use crate::compass::{Compass8, PlanRotation};
use crate::config::{Approach, Config, Ingress};
use crate::rng::{MissionSeed, Purpose, standard_normal, uniform_index, uniform01};
use naps_geometry::{Gaussian2, Mat3, Pose2, Vec2, wrap_angle};
use rand::Rng;
use std::f64::consts::{FRAC_PI_2, TAU};

/// The most waypoints a survey may have (a validation rule keeps configurations below it).
pub const MAX_WAYPOINTS: usize = 1_000_000;

/// One sampled world: what the robot is told (the a-priori map, the nominal
/// start and its covariance, the survey) and what is true (the features and
/// the start pose).
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// The published a-priori map: feature `k` has mean `m_k` and covariance
    /// `diag(σ_E², σ_N²)`; node `(i, j)` is feature `k = i·cols + j`.
    pub prior_map: Vec<Gaussian2>,
    /// The true feature positions `f_k ~ N(m_k, diag(σ_E², σ_N²))`, same indexing.
    pub true_features: Vec<Vec2>,
    /// The index of the target feature.
    pub target: usize,
    /// The start the robot believes: the mean of its initial pose.
    pub nominal_start: Pose2,
    /// The covariance of the believed initial pose ([`crate::RobotConfig::initial_cov`]).
    pub initial_cov: Mat3,
    /// The true start pose, drawn from `N(nominal_start, initial_cov)`.
    pub true_start: Pose2,
    /// The survey waypoints ([`survey_waypoints`], turned by `ingress`),
    /// followed by plans `standard` and `greedy_if_see_target`.
    pub survey: Vec<Vec2>,
    /// The turn of the plan about the field's centre: the identity for
    /// `mission.ingress = "south"`, `k·45°` drawn per mission for `"compass8"`.
    /// `nominal_start`, `initial_cov`, `true_start` and `survey` are already turned.
    pub ingress: PlanRotation,
    /// The point the seek phase passes first, `None` for `mission.approach = "direct"`.
    pub approach: Option<ApproachPoint>,
}

/// Where the seek phase approaches the target from (`mission.approach = "compass8"`):
/// it steers first to the point `distance` from the target on the bearing `from`
/// (in the ML map, as it steers to the target), then to the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachPoint {
    /// The bearing from the target to the point; the final leg runs the opposite way.
    pub from: Compass8,
    /// The distance of the point from the target, metres (`mission.approach_distance`).
    pub distance: f64,
}

impl ApproachPoint {
    /// The point relative to the target, `distance·(cos, sin)` of the bearing.
    pub fn offset(&self) -> Vec2 {
        self.from.unit() * self.distance
    }
}

impl World {
    /// The number of features.
    pub fn n_features(&self) -> usize {
        self.prior_map.len()
    }

    /// The a-priori Gaussian of the target, if the world has one.
    pub fn target_prior(&self) -> Option<&Gaussian2> {
        self.prior_map.get(self.target)
    }

    /// The true position of the target, if the world has one.
    pub fn target_true(&self) -> Option<Vec2> {
        self.true_features.get(self.target).copied()
    }
}

/// The undisplaced grid node of feature `k`: node `(i, j) = (k / cols, k % cols)`
/// at `(j·d, i·d)`.
pub fn grid_node(config: &Config, k: usize) -> Vec2 {
    let cols = config.world.cols.max(1);
    let (i, j) = (k / cols, k % cols);
    let d = config.world.spacing;
    Vec2::new(j as f64 * d, i as f64 * d)
}

/// The a-priori means `m_k`: each grid node moved by `offset·d` in a direction
/// drawn uniformly from `[0, 2π)`, one [`uniform01`] per node in index order
/// from `rng` (the [`Purpose::Map`] stream). The draw happens even when the
/// offset is 0, so that the other streams' use never depends on it.
pub fn prior_means(config: &Config, rng: &mut impl Rng) -> Vec<Vec2> {
    let r = config.world.offset * config.world.spacing;
    (0..config.world.n_features())
        .map(|k| {
            let (s, c) = (TAU * uniform01(rng)).sin_cos();
            grid_node(config, k) + Vec2::new(r * c, r * s)
        })
        .collect()
}

/// The four corners of the standard survey (docs/MODEL.md, "plans"): with
/// `x_m = (cols−1)·d/2 + survey_offset·d`, `o = survey_overshoot·d`,
/// `y_max = (rows−1)·d`, `P0 = (x_m, −o)`, `P1 = (x_m, y_max + o)`,
/// `P2 = (x_m − d, y_max + o)`, `P3 = (x_m − d, −o)`: north through the
/// middle (shifted east by the offset), one column west, south.
pub fn survey_corners(config: &Config) -> [Vec2; 4] {
    let d = config.world.spacing;
    let xm = config.world.cols.saturating_sub(1) as f64 * d / 2.0 + config.mission.survey_offset * d;
    let o = config.mission.survey_overshoot * d;
    let ymax = config.world.rows.saturating_sub(1) as f64 * d;
    [Vec2::new(xm, -o), Vec2::new(xm, ymax + o), Vec2::new(xm - d, ymax + o), Vec2::new(xm - d, -o)]
}

/// The length of the survey polyline, metres: `2·(y_max + 2o) + d`.
pub fn survey_length(config: &Config) -> f64 {
    let c = survey_corners(config);
    c.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// The survey waypoints: points along the polyline [`survey_corners`] every
/// `waypoint_spacing` metres of arc length, the first one spacing after `P0`,
/// the last exactly `P3` (even if it is closer than a spacing to the one
/// before; a regular point within 1e-9 of `P3`'s arc length is replaced by `P3`).
/// At most [`MAX_WAYPOINTS`] points.
pub fn survey_waypoints(config: &Config) -> Vec<Vec2> {
    let corners = survey_corners(config);
    let total = survey_length(config);
    let w = config.mission.waypoint_spacing;
    let mut points = Vec::new();
    if w > 0.0 && w.is_finite() && total.is_finite() {
        let eps = 1e-9 * total.max(1.0);
        let mut k = 1usize;
        while points.len() + 1 < MAX_WAYPOINTS {
            let s = k as f64 * w;
            if s >= total - eps {
                break;
            }
            points.push(point_at(&corners, s));
            k += 1;
        }
    }
    points.push(corners[3]);
    points
}

/// The point at arc length `s` along a polyline (clamped to its ends).
fn point_at(corners: &[Vec2], s: f64) -> Vec2 {
    let mut left = s.max(0.0);
    for seg in corners.windows(2) {
        let len = (seg[1] - seg[0]).norm();
        if left <= len && len > 0.0 {
            return seg[0] + (seg[1] - seg[0]) * (left / len);
        }
        left -= len;
    }
    corners.last().copied().unwrap_or_else(Vec2::zeros)
}

/// The centre of the field, `((cols − 1)·d/2, (rows − 1)·d/2)`: the point a
/// compass ingress turns the plan about.
pub fn field_centre(config: &Config) -> Vec2 {
    let d = config.world.spacing;
    let xmax = config.world.cols.saturating_sub(1) as f64 * d;
    let ymax = config.world.rows.saturating_sub(1) as f64 * d;
    Vec2::new(xmax / 2.0, ymax / 2.0)
}

/// The turn of the plan for the ingress direction `k` ([`Compass8`]): the
/// identity for `mission.ingress = "south"` whatever `k`, `k·45°` about
/// [`field_centre`] for `"compass8"`.
pub fn plan_rotation(config: &Config, k: Compass8) -> PlanRotation {
    let turn = match config.mission.ingress {
        Ingress::South => Compass8::EAST,
        Ingress::Compass8 => k,
    };
    PlanRotation::new(turn, field_centre(config))
}

/// The nominal start: `P0` of the survey, `1.5·d` (`survey_overshoot·d`)
/// south of the field's middle, heading north (`π/2`).
pub fn nominal_start(config: &Config) -> Pose2 {
    let p0 = survey_corners(config)[0];
    Pose2::new(p0[0], p0[1], FRAC_PI_2)
}

/// The minimum and maximum corners of the region a mission can cover: the
/// field `[0, (cols−1)d] × [0, (rows−1)d]` grown on every side by
/// `survey_overshoot·d + range + offset·d` (the survey's excursion, the
/// sonar's reach beyond it, and the largest displacement of an a-priori node).
///
/// With `mission.approach = "compass8"` the margin is at least
/// `offset·d + approach_distance + range` (the point the seek phase passes
/// and the sonar's reach beyond it). With `mission.ingress = "compass8"` the
/// region is the smallest box about the field's centre that holds that
/// rectangle turned by every multiple of 45°: half-sides `a`, `b` become
/// `h = max(a, b, (a + b)/√2)` on both axes. With the defaults both rules are
/// off and the region is the rectangle above, bit for bit.
pub fn field_bounds(config: &Config) -> (Vec2, Vec2) {
    let d = config.world.spacing;
    let mut margin = (config.mission.survey_overshoot + config.world.offset + config.mission.survey_offset.abs()) * d
        + config.sensor.range;
    if config.mission.approach == Approach::Compass8 {
        margin = margin.max(config.world.offset * d + config.mission.approach_distance + config.sensor.range);
    }
    let xmax = config.world.cols.saturating_sub(1) as f64 * d;
    let ymax = config.world.rows.saturating_sub(1) as f64 * d;
    match config.mission.ingress {
        Ingress::South => (Vec2::new(-margin, -margin), Vec2::new(xmax + margin, ymax + margin)),
        Ingress::Compass8 => {
            let (a, b) = (xmax / 2.0 + margin, ymax / 2.0 + margin);
            let h = a.max(b).max((a + b) * std::f64::consts::FRAC_1_SQRT_2);
            let c = field_centre(config);
            (Vec2::new(c[0] - h, c[1] - h), Vec2::new(c[0] + h, c[1] + h))
        }
    }
}

/// Samples the world of one mission (docs/MODEL.md). The configuration is
/// assumed valid ([`Config::validate`]). Streams used, each from its own
/// purpose so none shifts another:
///
/// * [`Purpose::Map`]: one uniform per node for the displacement direction ([`prior_means`]);
/// * [`Purpose::Features`]: two normals per feature, `f_k = m_k + s_t·(σ_E·n₁, σ_N·n₂)`,
///   `s_t` = `world.truth_sigma_scale` (1 at the baseline);
/// * [`Purpose::Target`]: one [`uniform_index`] over `0..rows·cols`, drawn even
///   when `world.target` fixes the target (which then replaces it);
/// * [`Purpose::Start`]: three normals, `true_start = nominal + s·(σ_E·n₁, σ_N·n₂, σ_θ·n₃)`,
///   heading wrapped, `s` = `initial_sigma_scale`;
/// * [`Purpose::Ingress`]: one [`Compass8::draw`], the turn `k` of the plan
///   ([`plan_rotation`]: used only with `mission.ingress = "compass8"`). The
///   nominal start, the initial covariance and the survey are turned by it, and
///   the true start is the turned nominal start plus the turned error
///   `R_k·s·(σ_E·n₁, σ_N·n₂)`, heading `+ s·σ_θ·n₃`: the same three normals;
/// * [`Purpose::Approach`]: one [`Compass8::draw`], the bearing of the
///   [`ApproachPoint`] (used only with `mission.approach = "compass8"`).
///
/// The two compass draws are made whatever the options, so switching them
/// moves no other draw; with both options at their defaults the world is the
/// one of the plan as planned, bit for bit.
pub fn sample_world(config: &Config, seed: &MissionSeed) -> World {
    let w = &config.world;
    let means = prior_means(config, &mut seed.stream(Purpose::Map));
    let cov = w.feature_cov();
    let prior_map: Vec<Gaussian2> = means.iter().map(|m| Gaussian2::new_unchecked(*m, cov)).collect();

    let mut rng = seed.stream(Purpose::Features);
    let true_features = means
        .iter()
        .map(|m| {
            let n1 = standard_normal(&mut rng);
            let n2 = standard_normal(&mut rng);
            // `s·σ` is `σ` exactly at s = 1: the baseline's bytes.
            let s = w.truth_sigma_scale;
            m + Vec2::new(s * w.feature_sigma_e * n1, s * w.feature_sigma_n * n2)
        })
        .collect();

    // Drawn even when the configuration fixes the target, so that fixing it
    // changes nothing else (and the drawn value stays what it was).
    let drawn = uniform_index(&mut seed.stream(Purpose::Target), means.len());
    let target = w.target.unwrap_or(drawn);

    let ingress = plan_rotation(config, Compass8::draw(&mut seed.stream(Purpose::Ingress)));
    let from = Compass8::draw(&mut seed.stream(Purpose::Approach));
    let approach = match config.mission.approach {
        Approach::Direct => None,
        Approach::Compass8 => Some(ApproachPoint { from, distance: config.mission.approach_distance }),
    };

    let start = ingress.pose(nominal_start(config));
    let r = &config.robot;
    let s = r.initial_sigma_scale;
    let mut rng = seed.stream(Purpose::Start);
    let n1 = standard_normal(&mut rng);
    let n2 = standard_normal(&mut rng);
    let n3 = standard_normal(&mut rng);
    let error = ingress.vector(Vec2::new(s * r.initial_sigma[0] * n1, s * r.initial_sigma[1] * n2));
    let true_start = Pose2::new(
        start.x + error[0],
        start.y + error[1],
        wrap_angle(start.theta + s * r.initial_sigma[2].to_radians() * n3),
    );

    World {
        prior_map,
        true_features,
        target,
        nominal_start: start,
        initial_cov: ingress.covariance(&r.initial_cov()),
        true_start,
        survey: survey_waypoints(config).into_iter().map(|p| ingress.point(p)).collect(),
        ingress,
        approach,
    }
}
