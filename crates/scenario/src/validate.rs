//! The rules every configuration must satisfy. Each broken rule is reported
//! as `<toml path> = <value>: <rule>` ([`ConfigError::Invalid`]); the first
//! broken rule, in canonical key order, is reported.

use crate::config::{Config, invalid};
use crate::error::ConfigError;
use crate::world::{MAX_WAYPOINTS, field_bounds, survey_length};

/// Largest `rows · cols`.
pub const MAX_FEATURES: usize = 10_000;
/// Largest number of cells of the scan-count grid.
pub const MAX_GRID_CELLS: f64 = 4_000_000.0;

type Check = Result<(), ConfigError>;

/// `v > 0` and finite.
fn positive(path: &str, v: f64) -> Check {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else if v.is_finite() {
        Err(invalid(path, v, "must be > 0"))
    } else {
        Err(invalid(path, v, "must be finite and > 0"))
    }
}

/// `v ≥ 0` and finite.
fn non_negative(path: &str, v: f64) -> Check {
    if v >= 0.0 && v.is_finite() { Ok(()) } else { Err(invalid(path, v, "must be finite and >= 0")) }
}

/// `v` finite.
fn finite(path: &str, v: f64) -> Check {
    if v.is_finite() { Ok(()) } else { Err(invalid(path, v, "must be finite")) }
}

/// `v` within an interval; `open_lo` / `open_hi` exclude the bounds.
fn within(path: &str, v: f64, lo: f64, hi: f64, open_lo: bool, open_hi: bool) -> Check {
    let above = if open_lo { v > lo } else { v >= lo };
    let below = if open_hi { v < hi } else { v <= hi };
    if above && below {
        Ok(())
    } else {
        let (l, r) = (if open_lo { "(" } else { "[" }, if open_hi { ")" } else { "]" });
        Err(invalid(path, v, format!("must be within {l}{lo}, {hi}{r}")))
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
        positive("world.spacing", w.spacing)?;
        closed("world.offset", w.offset, 0.0, 1.0)?;
        non_negative("world.feature_sigma_e", w.feature_sigma_e)?;
        non_negative("world.feature_sigma_n", w.feature_sigma_n)?;
        closed("world.visibility", w.visibility, 0.0, 1.0)?;
        non_negative("world.clutter_rate", w.clutter_rate)?;
        closed("world.clutter_rate", w.clutter_rate, 0.0, 100.0)?;

        let r = &self.robot;
        positive("robot.max_step", r.max_step)?;
        within("robot.max_turn_deg", r.max_turn_deg, 0.0, 180.0, true, false)?;
        each("robot.odometry_sigma", &r.odometry_sigma, non_negative)?;
        each("robot.initial_sigma", &r.initial_sigma, non_negative)?;
        non_negative("robot.initial_sigma_scale", r.initial_sigma_scale)?;
        closed("robot.initial_sigma_scale", r.initial_sigma_scale, 0.0, 100.0)?;

        let s = &self.sensor;
        positive("sensor.range", s.range)?;
        within("sensor.half_angle_deg", s.half_angle_deg, 0.0, 180.0, true, true)?;
        positive("sensor.sigma_range", s.sigma_range)?;
        positive("sensor.sigma_bearing_deg", s.sigma_bearing_deg)?;

        let e = &self.estimator;
        int_within("estimator.max_hypotheses", u(e.max_hypotheses), 1, 10_000)?;
        within("estimator.bhattacharyya_threshold", e.bhattacharyya_threshold, 0.0, 1.0, true, false)?;
        non_negative("estimator.match_weight", e.match_weight)?;
        within("estimator.gate_probability", e.gate_probability, 0.0, 1.0, true, true)?;
        finite("estimator.min_score", e.min_score)?;

        let n = &self.negative_info;
        closed("negative_info.prior_visibility", n.prior_visibility, 0.0, 1.0)?;
        closed("negative_info.iir_gain", n.iir_gain, 0.0, 1.0)?;
        within("negative_info.ellipse_probability", n.ellipse_probability, 0.0, 1.0, true, true)?;
        int_within("negative_info.mc_points", u(n.mc_points), 1, 1_000_000)?;
        int_at_most("negative_info.mc_seed", n.mc_seed, i64::MAX as u64)?;
        within("negative_info.exact_tolerance", n.exact_tolerance, 0.0, 0.1, true, false)?;
        positive("negative_info.grid_cell", n.grid_cell)?;
        int_at_least("negative_info.grid_confirm_detections", u64::from(n.grid_confirm_detections), 1)?;
        non_negative("negative_info.grid_prior_scans", n.grid_prior_scans)?;
        within("negative_info.min_miss_probability", n.min_miss_probability, 0.0, 1.0, true, true)?;

        let m = &self.mission;
        positive("mission.waypoint_spacing", m.waypoint_spacing)?;
        non_negative("mission.survey_overshoot", m.survey_overshoot)?;
        positive("mission.seek_max_step", m.seek_max_step)?;
        int_at_most("mission.seek_max_steps", u(m.seek_max_steps), 100_000)?;
        positive("mission.arrive_radius", m.arrive_radius)?;
        positive("mission.success_radius", m.success_radius)?;

        // Derived quantities.
        let length = survey_length(self);
        if !(length > 0.0 && length.is_finite()) {
            return Err(invalid(
                "mission.survey_overshoot",
                m.survey_overshoot,
                format!("the survey path must have a finite, positive length (is {length} m)"),
            ));
        }
        let waypoints = (length / m.waypoint_spacing).ceil();
        if !(waypoints.is_finite() && waypoints <= MAX_WAYPOINTS as f64) {
            return Err(invalid(
                "mission.waypoint_spacing",
                m.waypoint_spacing,
                format!("the {length} m survey would have {waypoints} waypoints (must be <= {MAX_WAYPOINTS})"),
            ));
        }
        let (lo, hi) = field_bounds(self);
        let cells = ((hi[0] - lo[0]) / n.grid_cell).ceil() * ((hi[1] - lo[1]) / n.grid_cell).ceil();
        if !(cells.is_finite() && cells <= MAX_GRID_CELLS) {
            return Err(invalid(
                "negative_info.grid_cell",
                n.grid_cell,
                format!(
                    "the scan-count grid over the {:.1} m x {:.1} m mission region would have {cells} cells (must be <= {MAX_GRID_CELLS})",
                    hi[0] - lo[0],
                    hi[1] - lo[1]
                ),
            ));
        }
        Ok(())
    }
}
