//! The rules every configuration must satisfy. Each broken rule is reported
//! as `<toml path> = <value>: <rule>` ([`ConfigError::Invalid`]); the first
//! broken rule, in canonical key order, is reported.

use crate::config::{Config, CreatedFeatures, NiFactors, NiMethod, Num, invalid};
use crate::error::ConfigError;
use crate::world::{MAX_WAYPOINTS, field_bounds, survey_length};
use std::f64::consts::PI;

/// Largest `rows · cols`.
pub const MAX_FEATURES: usize = 10_000;
/// Largest number of cells of the scan-count grid (the grid method's own limit).
pub const MAX_GRID_CELLS: f64 = 4_000_000.0;
/// Largest length (metres), angle σ (degrees) or match weight: a thousand
/// kilometres is beyond any AUV mission, and the bound keeps every derived
/// quantity (variances, the mission region, scores) far from overflow.
pub const MAX_MAGNITUDE: f64 = 1e6;
/// Smallest tolerance of the exact quadrature (`naps_negative_info::exact::MIN_TOLERANCE`:
/// below it the rounding of the sum of pieces dominates).
pub const MIN_EXACT_TOLERANCE: f64 = 1e-13;
/// Largest estimated covariance memory of the a-priori map over the tree,
/// `2·H·(3 + 2·rows·cols)²·8` bytes (the live hypotheses and their children's
/// copies), so that a configuration cannot ask for more memory than a
/// workstation has; features created during the mission add to it.
pub const MAX_COVARIANCE_BYTES: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;

type Check = Result<(), ConfigError>;

/// `v > 0` and finite.
fn positive(path: &str, v: f64) -> Check {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else if v.is_finite() {
        Err(invalid(path, Num(v), "must be > 0"))
    } else {
        Err(invalid(path, Num(v), "must be finite and > 0"))
    }
}

/// `v ≥ 0` and finite.
fn non_negative(path: &str, v: f64) -> Check {
    if v >= 0.0 && v.is_finite() { Ok(()) } else { Err(invalid(path, Num(v), "must be finite and >= 0")) }
}

/// `v` finite.
fn finite(path: &str, v: f64) -> Check {
    if v.is_finite() { Ok(()) } else { Err(invalid(path, Num(v), "must be finite")) }
}

/// `v` within an interval; `open_lo` / `open_hi` exclude the bounds.
fn within(path: &str, v: f64, lo: f64, hi: f64, open_lo: bool, open_hi: bool) -> Check {
    let above = if open_lo { v > lo } else { v >= lo };
    let below = if open_hi { v < hi } else { v <= hi };
    if above && below {
        Ok(())
    } else {
        let (l, r) = (if open_lo { "(" } else { "[" }, if open_hi { ")" } else { "]" });
        Err(invalid(path, Num(v), format!("must be within {l}{}, {}{r}", Num(lo), Num(hi))))
    }
}

fn closed(path: &str, v: f64, lo: f64, hi: f64) -> Check {
    within(path, v, lo, hi, false, false)
}

fn int_at_least(path: &str, v: u64, min: u64) -> Check {
    if v >= min { Ok(()) } else { Err(invalid(path, v, format!("must be >= {min}"))) }
}

fn int_within(path: &str, v: u64, lo: u64, hi: u64) -> Check {
    if (lo..=hi).contains(&v) { Ok(()) } else { Err(invalid(path, v, format!("must be within [{lo}, {hi}]"))) }
}

fn int_at_most(path: &str, v: u64, max: u64) -> Check {
    if v <= max { Ok(()) } else { Err(invalid(path, v, format!("must be <= {max}"))) }
}

/// `v ≤ MAX_MAGNITUDE` (after a rule that made it finite).
fn at_most_magnitude(path: &str, v: f64) -> Check {
    if v <= MAX_MAGNITUDE { Ok(()) } else { Err(invalid(path, Num(v), format!("must be <= {}", Num(MAX_MAGNITUDE)))) }
}

/// `0 < v ≤ MAX_MAGNITUDE`.
fn positive_length(path: &str, v: f64) -> Check {
    positive(path, v)?;
    at_most_magnitude(path, v)
}

/// `0 ≤ v ≤ MAX_MAGNITUDE`.
fn non_negative_length(path: &str, v: f64) -> Check {
    non_negative(path, v)?;
    at_most_magnitude(path, v)
}

fn each(path: &str, vs: &[f64], rule: fn(&str, f64) -> Check) -> Check {
    for (i, v) in vs.iter().enumerate() {
        rule(&format!("{path}[{i}]"), *v)?;
    }
    Ok(())
}

fn u(v: usize) -> u64 {
    v as u64
}

impl Config {
    /// Checks every rule (see the crate docs and `docs/MODEL.md`).
    ///
    /// # Errors
    /// The first broken rule, as [`ConfigError::Invalid`] with the message
    /// `<toml path> = <value>: <rule>`, e.g. `world.visibility = 1.7: must be within [0, 1]`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let w = &self.world;
        int_at_least("world.rows", u(w.rows), 1)?;
        int_at_least("world.cols", u(w.cols), 1)?;
        match w.rows.checked_mul(w.cols) {
            Some(n) if n <= MAX_FEATURES => {}
            product => {
                let shown = product.map_or_else(|| "more than usize::MAX".to_string(), |n| n.to_string());
                return Err(invalid(
                    "world.cols",
                    w.cols,
                    format!("rows * cols must be <= {MAX_FEATURES} (is {shown})"),
                ));
            }
        }
        positive_length("world.spacing", w.spacing)?;
        closed("world.offset", w.offset, 0.0, 1.0)?;
        non_negative_length("world.feature_sigma_e", w.feature_sigma_e)?;
        non_negative_length("world.feature_sigma_n", w.feature_sigma_n)?;
        closed("world.truth_sigma_scale", w.truth_sigma_scale, 0.0, 10.0)?;
        closed("world.visibility", w.visibility, 0.0, 1.0)?;
        non_negative("world.clutter_rate", w.clutter_rate)?;
        closed("world.clutter_rate", w.clutter_rate, 0.0, 100.0)?;
        if let Some(t) = w.target {
            let n = w.rows * w.cols; // checked above
            if t >= n {
                return Err(invalid("world.target", t, format!("must be < {n} (rows × cols)")));
            }
        }

        let r = &self.robot;
        positive_length("robot.max_step", r.max_step)?;
        within("robot.max_turn_deg", r.max_turn_deg, 0.0, 180.0, true, false)?;
        each("robot.odometry_sigma", &r.odometry_sigma, non_negative_length)?;
        each("robot.odometry_sigma_per_metre", &r.odometry_sigma_per_metre, non_negative_length)?;
        each("robot.odometry_sigma_per_turn", &r.odometry_sigma_per_turn, non_negative_length)?;
        each("robot.initial_sigma", &r.initial_sigma, non_negative_length)?;
        non_negative("robot.initial_sigma_scale", r.initial_sigma_scale)?;
        closed("robot.initial_sigma_scale", r.initial_sigma_scale, 0.0, 100.0)?;

        let s = &self.sensor;
        positive_length("sensor.range", s.range)?;
        within("sensor.half_angle_deg", s.half_angle_deg, 0.0, 180.0, true, true)?;
        let alpha = s.half_angle();
        if !(alpha > 0.0 && alpha < PI) {
            // 179.99999999999997° rounds to π radians: not a sector either.
            return Err(invalid(
                "sensor.half_angle_deg",
                Num(s.half_angle_deg),
                format!("must be within (0, 180) once in radians (is {alpha} rad, π = {PI})"),
            ));
        }
        positive_length("sensor.sigma_range", s.sigma_range)?;
        non_negative_length("sensor.sigma_range_per_metre", s.sigma_range_per_metre)?;
        int_within("sensor.sweeps", u(s.sweeps), 1, naps_geometry::footprint::MAX_SWEEPS as u64)?;
        positive_length("sensor.sigma_bearing_deg", s.sigma_bearing_deg)?;

        let e = &self.estimator;
        int_within("estimator.max_hypotheses", u(e.max_hypotheses), 1, 10_000)?;
        // 0: no cap (docs/MODEL.md: memory and time then grow with the product of the candidate counts).
        int_within("estimator.max_assignments", u(e.max_assignments), 0, 1_000_000)?;
        int_within("estimator.particles", u(e.particles), 1, 1_000_000)?;
        within("estimator.particle_resample_below", e.particle_resample_below, 0.0, 1.0, false, false)?;
        let dim = 3.0 + 2.0 * (w.rows * w.cols) as f64;
        let bytes = 2.0 * e.max_hypotheses as f64 * dim * dim * 8.0;
        if bytes > MAX_COVARIANCE_BYTES {
            return Err(invalid(
                "estimator.max_hypotheses",
                e.max_hypotheses,
                format!(
                    "{} hypotheses of {} a-priori features would need about {:.1} GiB of covariance \
                     (2·H·(3 + 2·rows·cols)²·8 bytes must be <= 4 GiB)",
                    e.max_hypotheses,
                    w.rows * w.cols,
                    bytes / 1024f64.powi(3)
                ),
            ));
        }
        within("estimator.bhattacharyya_threshold", e.bhattacharyya_threshold, 0.0, 1.0, true, false)?;
        non_negative_length("estimator.match_weight", e.match_weight)?;
        within("estimator.gate_probability", e.gate_probability, 0.0, 1.0, true, true)?;
        finite("estimator.min_score", e.min_score)?;

        let n = &self.negative_info;
        closed("negative_info.prior_visibility", n.prior_visibility, 0.0, 1.0)?;
        closed("negative_info.iir_gain", n.iir_gain, 0.0, 1.0)?;
        within("negative_info.ellipse_probability", n.ellipse_probability, 0.0, 1.0, true, true)?;
        int_within("negative_info.mc_points", u(n.mc_points), 1, 1_000_000)?;
        int_at_most("negative_info.mc_seed", n.mc_seed, i64::MAX as u64)?;
        closed("negative_info.exact_tolerance", n.exact_tolerance, MIN_EXACT_TOLERANCE, 0.1)?;
        positive_length("negative_info.grid_cell", n.grid_cell)?;
        int_at_least("negative_info.grid_confirm_detections", u64::from(n.grid_confirm_detections), 1)?;
        non_negative_length("negative_info.grid_prior_scans", n.grid_prior_scans)?;
        within("negative_info.min_miss_probability", n.min_miss_probability, 0.0, 1.0, true, true)?;
        if n.method == NiMethod::Grid && n.factors == NiFactors::PerSweep {
            return Err(invalid(
                "negative_info.factors",
                format!("\"{}\"", n.factors.as_str()),
                "\"per_sweep\" needs a per-scan method (exact or monte_carlo): the grid counts each cell once per measurement",
            ));
        }
        if n.method == NiMethod::Grid && n.created_features == CreatedFeatures::Excluded {
            return Err(invalid(
                "negative_info.created_features",
                format!("\"{}\"", n.created_features.as_str()),
                "\"excluded\" needs a per-scan method (exact or monte_carlo)",
            ));
        }

        let m = &self.mission;
        positive_length("mission.waypoint_spacing", m.waypoint_spacing)?;
        non_negative("mission.survey_overshoot", m.survey_overshoot)?;
        closed("mission.survey_offset", m.survey_offset, -10.0, 10.0)?;
        positive_length("mission.seek_max_step", m.seek_max_step)?;
        int_at_most("mission.seek_max_steps", u(m.seek_max_steps), 100_000)?;
        positive_length("mission.approach_distance", m.approach_distance)?;
        positive_length("mission.arrive_radius", m.arrive_radius)?;
        positive_length("mission.success_radius", m.success_radius)?;
        within("mission.greedy_belief", m.greedy_belief, 0.0, 1.0, true, false)?;

        let p = &self.planner;
        int_within("planner.headings_deg", u(p.headings_deg.len()), 1, 16).map_err(|_| {
            invalid("planner.headings_deg", format!("{} entries", p.headings_deg.len()), "must have 1 to 16 entries")
        })?;
        each("planner.headings_deg", &p.headings_deg, |path, v| closed(path, v, -180.0, 180.0))?;
        int_within("planner.leg_steps", u(p.leg_steps), 1, 8)?;
        int_within("planner.replan_every", u(p.replan_every), 1, u(p.leg_steps))?;
        positive_length("planner.step_length", p.step_length)?;
        // Across tables only where the planner flies: its keys have no effect on other plans.
        if matches!(self.mission.plan, crate::Plan::Active) && p.step_length > self.robot.max_step {
            return Err(invalid(
                "planner.step_length",
                Num(p.step_length),
                format!("must be <= robot.max_step ({})", Num(self.robot.max_step)),
            ));
        }
        within("planner.stop_threshold", p.stop_threshold, 0.0, 1.0, true, false)?;
        int_at_most("planner.max_explore_steps", u(p.max_explore_steps), 100_000)?;
        int_within("planner.max_hypotheses", u(p.max_hypotheses), 1, 1000)?;
        within("planner.mass_cover", p.mass_cover, 0.0, 1.0, true, false)?;

        // Derived quantities.
        let length = survey_length(self);
        if !(length > 0.0 && length.is_finite()) {
            return Err(invalid(
                "mission.survey_overshoot",
                Num(m.survey_overshoot),
                format!("the survey path must have a finite, positive length (is {length} m)"),
            ));
        }
        let waypoints = (length / m.waypoint_spacing).ceil();
        if !(waypoints.is_finite() && waypoints <= MAX_WAYPOINTS as f64) {
            return Err(invalid(
                "mission.waypoint_spacing",
                Num(m.waypoint_spacing),
                format!("the {length} m survey would have {waypoints} waypoints (must be <= {MAX_WAYPOINTS})"),
            ));
        }
        let (lo, hi) = field_bounds(self);
        if !(lo.iter().chain(hi.iter()).all(|v| v.is_finite())) {
            return Err(invalid(
                "mission.survey_overshoot",
                Num(m.survey_overshoot),
                format!("the mission region [{}, {}] × [{}, {}] must be finite", lo[0], hi[0], lo[1], hi[1]),
            ));
        }
        // The grid method's count: a cell more than the region's extent over the cell size, per axis.
        let cells = (((hi[0] - lo[0]) / n.grid_cell).floor() + 1.0) * (((hi[1] - lo[1]) / n.grid_cell).floor() + 1.0);
        if n.method == NiMethod::Grid && !(cells.is_finite() && cells <= MAX_GRID_CELLS) {
            return Err(invalid(
                "negative_info.grid_cell",
                Num(n.grid_cell),
                format!(
                    "the scan-count grid over the {:.1} m x {:.1} m mission region would have {cells} cells (must be <= {MAX_GRID_CELLS})",
                    hi[0] - lo[0],
                    hi[1] - lo[1]
                ),
            ));
        }
        // Backstop: every variance the filter is given must be finite (the
        // bounds above guarantee it; this names the key should they change).
        let variances: [(&str, Vec<f64>); 4] = [
            ("robot.initial_sigma", self.robot.initial_cov().as_slice().to_vec()),
            (
                "robot.odometry_sigma",
                self.robot.odometry_cov(self.robot.max_turn(), self.robot.max_step).as_slice().to_vec(),
            ),
            ("world.feature_sigma_e", self.world.feature_cov().as_slice().to_vec()),
            ("sensor.sigma_range", self.sensor.noise_cov().as_slice().to_vec()),
        ];
        for (path, values) in variances {
            if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                return Err(invalid(path, Num(*v), "gives a variance that is not finite"));
            }
        }
        Ok(())
    }
}
