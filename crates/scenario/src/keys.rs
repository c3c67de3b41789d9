//! The canonical key set: every configuration value with its TOML name,
//! unit and source, in the order `naps config --print` writes them; and the
//! baseline written out in code.

use crate::config::*;
use toml::Value;

fn float(v: f64) -> Value {
    Value::Float(v)
}

fn int(v: impl TryInto<i64>) -> Value {
    // Values beyond i64 cannot be written in TOML; they only occur in configurations
    // that `validate` rejects, and are written saturated.
    Value::Integer(v.try_into().unwrap_or(i64::MAX))
}

fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().copied().map(Value::Float).collect())
}

fn string(s: &str) -> Value {
    Value::String(s.to_string())
}

impl Config {
    /// The baseline written out in code: the fallback of [`Config::baseline`]
    /// should the embedded file fail to parse, which the crate's tests rule
    /// out (they assert that the file parses to exactly this value).
    pub(crate) fn table_4_1() -> Config {
        Config {
            world: WorldConfig {
                rows: 4,
                cols: 4,
                spacing: 10.0,
                offset: 0.0,
                feature_sigma_e: 1.0,
                feature_sigma_n: 1.0,
                truth_sigma_scale: 1.0,
                visibility: 0.9,
                clutter_rate: 0.0,
                target: None,
            },
            robot: RobotConfig {
                max_step: 4.0,
                max_turn_deg: 90.0,
                odometry_model: OdometryModel::PerDistance,
                odometry_sigma: [0.10, 0.10, 1.0],
                odometry_sigma_per_metre: [0.01, 0.01, 2.0],
                odometry_sigma_per_turn: [0.03, 0.03, 2.5],
                initial_sigma: [4.0, 8.0, 2.0],
                initial_sigma_scale: 1.0,
            },
            sensor: SensorConfig {
                range: 20.0,
                half_angle_deg: 22.5,
                sigma_range: 0.03,
                sigma_range_per_metre: 0.0,
                sigma_bearing_deg: 0.125,
                sweeps: 4,
            },
            estimator: EstimatorConfig {
                max_hypotheses: 30,
                bhattacharyya_threshold: 0.729,
                match_weight: 12.0,
                gate_probability: 0.95,
                min_score: -10000.0,
                count_created_matches: false,
                distance: Distance::Squared,
                match_reward: MatchReward::PerMatch,
                max_assignments: 4096,
                particles: 200,
                particle_resample_below: 0.5,
                new_feature: NewFeature::Always,
                particle_proposal: ParticleProposal::Motion,
            },
            negative_info: NegativeInfoConfig {
                method: NiMethod::MonteCarlo,
                prior_visibility: 0.9,
                iir_gain: 0.1,
                ellipse_probability: 0.95,
                mc_points: 128,
                mc_seed: 20110509,
                exact_tolerance: 1e-6,
                grid_cell: 1.0,
                grid_confirm_detections: 1,
                grid_prior_scans: 10.0,
                min_miss_probability: 1e-9,
                evaluate_on: NiState::Posterior,
                factors: NiFactors::PerMeasurement,
                created_features: CreatedFeatures::Included,
            },
            mission: MissionConfig {
                plan: Plan::Standard,
                waypoint_spacing: 3.0,
                survey_overshoot: 1.5,
                survey_offset: 0.0,
                ingress: Ingress::South,
                seek_max_step: 2.0,
                seek_max_steps: 40,
                approach: Approach::Direct,
                approach_distance: 10.0,
                arrive_radius: 0.25,
                success_radius: 1.5,
                greedy_trigger: GreedyTrigger::Matched,
                greedy_belief: DEFAULT_GREEDY_BELIEF,
            },
            planner: PlannerConfig {
                objective: PlannerObjective::Naps,
                headings_deg: vec![-90.0, -60.0, -30.0, 0.0, 30.0, 60.0, 90.0],
                leg_steps: 2,
                replan_every: 2,
                step_length: 3.0,
                stop_threshold: 0.9,
                max_explore_steps: 44,
                max_hypotheses: 10,
                mass_cover: 0.99,
            },
        }
    }

    /// Every key with its value and comment, in canonical order.
    pub fn keys(&self) -> Vec<ConfigKey> {
        let w = &self.world;
        let r = &self.robot;
        let s = &self.sensor;
        let e = &self.estimator;
        let n = &self.negative_info;
        let m = &self.mission;
        let p = &self.planner;
        let k = |table, key, value, comment| ConfigKey { table, key, value, comment };
        let mut keys = vec![
            k(
                "world",
                "rows",
                int(w.rows),
                "rows of the a-priori grid, along North [Table 4.1: a 4 × 4 field, Fig. 4-1]",
            ),
            k("world", "cols", int(w.cols), "columns of the a-priori grid, along East [Table 4.1]"),
            k("world", "spacing", float(w.spacing), "m, distance d between neighbouring nodes [Table 4.1]"),
            k(
                "world",
                "offset",
                float(w.offset),
                "× spacing, D_offset: each node moved by offset·d in a uniform direction [Table 4.1; Fig. 4-4 sweeps 0…0.6]",
            ),
            k(
                "world",
                "feature_sigma_e",
                float(w.feature_sigma_e),
                "m, a-priori σ_E (East–West) of every feature; true f_k ~ N(m_k, diag(σ_E², σ_N²)) [Table 4.1]",
            ),
            k(
                "world",
                "feature_sigma_n",
                float(w.feature_sigma_n),
                "m, a-priori σ_N (North–South) of every feature [Table 4.1; Fig. 4-8 sweeps both 0…2]",
            ),
            k(
                "world",
                "truth_sigma_scale",
                float(w.truth_sigma_scale),
                "×, spread of the true features about the a-priori means as a multiple of the stated σ, 0..=10: f_k = m_k + s·(σ_E·n₁, σ_N·n₂); 1 draws them from the map's own Gaussian [choice] docs/MODEL.md: Table 4.1's map is honest; §4.4's was accurate with its σ raised to 5 m",
            ),
            k(
                "world",
                "visibility",
                float(w.visibility),
                "probability v that a feature in the footprint is detected on a scan [Table 4.1; Fig. 4-2 sweeps 0…1]",
            ),
            k(
                "world",
                "clutter_rate",
                float(w.clutter_rate),
                "mean spurious detections per scan, uniform over the footprint [choice] docs/MODEL.md: extension, the thesis has none",
            ),
            k("robot", "max_step", float(r.max_step), "m, largest advance per step [Table 4.1]"),
            k("robot", "max_turn_deg", float(r.max_turn_deg), "deg, largest turn per step [Table 4.1]"),
            k(
                "robot",
                "odometry_model",
                string(r.odometry_model.as_str()),
                "\"per_distance\" | \"per_step\": how Q scales with a step [choice] docs/MODEL.md: the thesis gives none; per_distance is the base simulator's form (σ per 1 m step and per 90° turn)",
            ),
            k(
                "robot",
                "odometry_sigma",
                floats(&r.odometry_sigma),
                "[m, m, deg], per_step: odometry noise σ of (x, y, θ) per step, Q = diag(σ²) [choice] docs/MODEL.md",
            ),
            k(
                "robot",
                "odometry_sigma_per_metre",
                floats(&r.odometry_sigma_per_metre),
                "[m, m, deg], per_distance: σ of (x, y, θ) per metre of advance; variances add with distance [base simulator: 0.01 m, 0.01 m, 2° per 1 m step]",
            ),
            k(
                "robot",
                "odometry_sigma_per_turn",
                floats(&r.odometry_sigma_per_turn),
                "[m, m, deg], per_distance: σ of (x, y, θ) per 90° of turn; variances add with the angle [base simulator: 0.03 m, 0.03 m, 2.5° per 90° turn]",
            ),
            k(
                "robot",
                "initial_sigma",
                floats(&r.initial_sigma),
                "[m, m, deg], σ of the initial pose (East–West, North–South, heading) [Table 4.1]",
            ),
            k(
                "robot",
                "initial_sigma_scale",
                float(r.initial_sigma_scale),
                "×, initial-σ coefficient multiplying initial_sigma [Fig. 4-6 sweeps 0…2.2]",
            ),
            k("sensor", "range", float(s.range), "m, footprint radius R [Table 4.1]"),
            k(
                "sensor",
                "half_angle_deg",
                float(s.half_angle_deg),
                "deg, footprint half-angle α [Table 4.1 'sensor angle π/8' as the base simulator's ±maxangle; docs/MODEL.md. fixtures/profiles/narrow-11.25.toml: the former full-view reading]",
            ),
            k("sensor", "sigma_range", float(s.sigma_range), "m, range noise σ_r [Table 4.1]"),
            k(
                "sensor",
                "sigma_range_per_metre",
                float(s.sigma_range_per_metre),
                "m/m, range noise growing with range: σ_r(r)² = sigma_range² + (c·r)² [choice] docs/MODEL.md: Table 4.1 gives metres; the base simulator's noise is relative",
            ),
            k("sensor", "sigma_bearing_deg", float(s.sigma_bearing_deg), "deg, bearing noise σ_b [Table 4.1]"),
            k(
                "sensor",
                "sweeps",
                int(s.sweeps),
                "k, sweeps of the sector along each step that make one measurement, 1..=16 (1: the end pose only) [choice] docs/MODEL.md: thesis §3.3.1 'a series of sensor sweeps'; one sweep per metre at the 4 m step",
            ),
            k("estimator", "max_hypotheses", int(e.max_hypotheses), "H, hypotheses kept after pruning [Table 4.1]"),
            k(
                "estimator",
                "bhattacharyya_threshold",
                float(e.bhattacharyya_threshold),
                "χ_B: prune a hypothesis whose pose BC with a better one exceeds this [Table 4.1: 0.9³]",
            ),
            k(
                "estimator",
                "match_weight",
                float(e.match_weight),
                "λ, score per measurement matched to an a-priori feature [Table 4.1; Fig. 4-7 sweeps 0…24]",
            ),
            k(
                "estimator",
                "gate_probability",
                float(e.gate_probability),
                "probability of the individual (χ²₂) and joint (χ²₂ₖ) compatibility gates [thesis §4.1.2: 95%]",
            ),
            k(
                "estimator",
                "min_score",
                float(e.min_score),
                "prune hypotheses whose cumulative score is below this [choice] docs/MODEL.md: 'very low, rarely active' (§4.1.2)",
            ),
            k(
                "estimator",
                "count_created_matches",
                Value::Boolean(e.count_created_matches),
                "true | false: N_f also counts matches to created features [choice] docs/MODEL.md: §3.7 counts the a-priori map only",
            ),
            k(
                "estimator",
                "distance",
                string(e.distance.as_str()),
                "\"squared\" | \"half_squared\": D = νᵀS⁻¹ν or ½·νᵀS⁻¹ν [choice] docs/MODEL.md: 'the Mahalanobis distance', the base simulator's mahalanobis.m has no ½",
            ),
            k(
                "estimator",
                "match_reward",
                string(e.match_reward.as_str()),
                "\"per_match\" | \"per_feature\": λ for every matched measurement, or for each feature's first match [choice] docs/MODEL.md: §3.7 'rewarding feature-matching'",
            ),
            k(
                "estimator",
                "max_assignments",
                int(e.max_assignments),
                "most joint assignments enumerated per hypothesis and scan, a safety cap counted when hit; 0: no cap (memory and time then grow with the product of the candidate counts) [choice] docs/MODEL.md: the thesis enumerates all",
            ),
            k(
                "estimator",
                "particles",
                int(e.particles),
                "particles of the particle-filter estimators pf and pf_naps (not the tree's) [choice] docs/MODEL.md: the thesis names no filter (§5.2.1)",
            ),
            k(
                "estimator",
                "particle_resample_below",
                float(e.particle_resample_below),
                "the particle filter resamples when its effective sample size < this × particles [choice] docs/MODEL.md: the usual N/2",
            ),
            k(
                "negative_info",
                "method",
                string(n.method.as_str()),
                "\"exact\" | \"monte_carlo\" | \"grid\": how P_f is computed [choice] docs/MODEL.md: Monte Carlo is the thesis' main method (§3.3.2)",
            ),
            k(
                "negative_info",
                "prior_visibility",
                float(n.prior_visibility),
                "v_ap, a-priori visibility the estimates start from [thesis §3.3.2; Fig. 4-2 series 'NAPS, v_ap = 0.9']",
            ),
            k(
                "negative_info",
                "iir_gain",
                float(n.iir_gain),
                "a, gain of the visibility filter v̂ ← a·y + (1−a)·v̂ [docs/MODEL.md, thesis eq. 3.15]",
            ),
            k(
                "negative_info",
                "ellipse_probability",
                float(n.ellipse_probability),
                "mass of the ellipse that must meet the footprint before P_f is integrated [thesis §3.3.2: 95%]",
            ),
            k(
                "negative_info",
                "mc_points",
                int(n.mc_points),
                "N, points of the fixed standard-normal set of the Monte Carlo integral [choice] docs/MODEL.md: the thesis gives no number",
            ),
            k(
                "negative_info",
                "mc_seed",
                int(n.mc_seed),
                "seed of the fixed Monte Carlo point set, the same for every mission [choice] docs/MODEL.md: a precomputed set (§3.3.2)",
            ),
            k(
                "negative_info",
                "exact_tolerance",
                float(n.exact_tolerance),
                "absolute tolerance of the exact quadrature of P_f [choice] docs/MODEL.md",
            ),
            k(
                "negative_info",
                "grid_cell",
                float(n.grid_cell),
                "m, cell size of the scan-count grid [choice] docs/MODEL.md",
            ),
            k(
                "negative_info",
                "grid_confirm_detections",
                int(n.grid_confirm_detections),
                "n_d, detections that confirm a feature in the grid method [choice] docs/MODEL.md (n_d = 1 gives ŝ·ln(1−v))",
            ),
            k(
                "negative_info",
                "grid_prior_scans",
                float(n.grid_prior_scans),
                "scans' worth of weight behind prior_visibility in the grid method's estimate d_f/ŝ_f [choice] docs/MODEL.md: v̂ is undefined before a scan",
            ),
            k(
                "negative_info",
                "min_miss_probability",
                float(n.min_miss_probability),
                "floor of 1 − v̂·P_f inside the logarithm, so ln stays finite as v̂·P_f → 1 [choice] docs/MODEL.md",
            ),
            k(
                "negative_info",
                "evaluate_on",
                string(n.evaluate_on.as_str()),
                "\"posterior\" | \"prior\": C_neg on the estimate after or before this step's update [choice] docs/MODEL.md",
            ),
            k(
                "mission",
                "plan",
                string(m.plan.as_str()),
                "\"standard\" | \"greedy_if_see_target\" | \"direct_greedy\" | \"active\" [thesis §4.1.1, §4.3.3; Fig. 4-5; active: [planner], beyond the thesis (§5.2.2), docs/MODEL.md]",
            ),
            k(
                "mission",
                "waypoint_spacing",
                float(m.waypoint_spacing),
                "m, arc length between survey waypoints [choice] docs/MODEL.md: the 'trajectory step', below max_step so the robot catches up",
            ),
            k(
                "mission",
                "survey_overshoot",
                float(m.survey_overshoot),
                "× spacing, how far the survey leaves the field north and south; the nominal start is as far south [choice] docs/MODEL.md: the thesis gives no distance (Fig. 4-1 shows the path leaving the field)",
            ),
            k(
                "mission",
                "survey_offset",
                float(m.survey_offset),
                "× spacing, east shift of both survey legs: 0 runs them between columns (through the field's middle), 0.5 over columns [choice] docs/MODEL.md: the thesis' path is not given",
            ),
            k(
                "mission",
                "ingress",
                string(m.ingress.as_str()),
                "\"south\" | \"compass8\": the plan as planned (start south of the field, heading north), or the whole plan (start, its covariance, survey) turned by k·45° about the field's centre, k drawn per mission [thesis §4.4: ingress 'varied around all eight cardinal and sub-cardinal compass points'; docs/MODEL.md]",
            ),
            k(
                "mission",
                "seek_max_step",
                float(m.seek_max_step),
                "m, largest advance per step while seeking the target [choice] docs/MODEL.md: the 'reduced homing speed' (§4.1.1)",
            ),
            k(
                "mission",
                "seek_max_steps",
                int(m.seek_max_steps),
                "seek steps before the mission ends [choice] docs/MODEL.md: 'a limited amount of steps' (§4.1.1)",
            ),
            k(
                "mission",
                "approach",
                string(m.approach.as_str()),
                "\"direct\" | \"compass8\": seek straight at the target, or first to a point approach_distance from it on a compass bearing drawn per mission [thesis §4.4: 'the designated target and approach direction was also randomly assigned'; docs/MODEL.md]",
            ),
            k(
                "mission",
                "approach_distance",
                float(m.approach_distance),
                "m, with approach = \"compass8\": distance of that point from the target [choice] docs/MODEL.md: the thesis gives none; 10 m (one baseline spacing) keeps the target within the 20 m sensor range along the final leg",
            ),
            k(
                "mission",
                "arrive_radius",
                float(m.arrive_radius),
                "m, seeking ends when the ML hypothesis puts the robot this close to the target [choice] docs/MODEL.md",
            ),
            k(
                "mission",
                "success_radius",
                float(m.success_radius),
                "m, d_s: success when the true robot ends this close to the true target [Table 4.1]",
            ),
            k(
                "planner",
                "objective",
                string(p.objective.as_str()),
                "\"naps\" | \"pos\": the objective predicts detections and misses ln(1 − v̂·P_f), or detections only [choice] docs/MODEL.md: pos isolates NI in planning from NI in scoring",
            ),
            k(
                "planner",
                "headings_deg",
                floats(&p.headings_deg),
                "deg, heading offsets from the ML heading of the candidate legs, besides 'toward the ML target' and 'resume the survey' [choice] docs/MODEL.md: 30° apart up to the 90° turn",
            ),
            k(
                "planner",
                "leg_steps",
                int(p.leg_steps),
                "steps each candidate leg is predicted over, 1..=8 [choice] docs/MODEL.md: two scans, a short receding horizon",
            ),
            k(
                "planner",
                "replan_every",
                int(p.replan_every),
                "steps flown on the chosen leg before the next decision, 1..=leg_steps [choice] docs/MODEL.md",
            ),
            k(
                "planner",
                "step_length",
                float(p.step_length),
                "m, advance per exploring step, <= robot.max_step [choice] docs/MODEL.md: the survey's waypoint spacing, so equal steps fly equal paths",
            ),
            k(
                "planner",
                "stop_threshold",
                float(p.stop_threshold),
                "τ, seek once the ML target's decision region (hypotheses within d_s of it, robot-relative) holds this belief, (0, 1] [thesis §4.1.1: '90 % sure'; docs/MODEL.md]",
            ),
            k(
                "planner",
                "max_explore_steps",
                int(p.max_explore_steps),
                "exploring steps before the robot seeks whatever the belief [choice] docs/MODEL.md: the standard survey's 44 waypoints",
            ),
            k(
                "planner",
                "max_hypotheses",
                int(p.max_hypotheses),
                "M, at most this many live hypotheses (best first) enter the objective, 1..=1000 [choice] docs/MODEL.md: cost grows as M²",
            ),
            k(
                "planner",
                "mass_cover",
                float(p.mass_cover),
                "... and only as many as cover this share of the belief, (0, 1] [choice] docs/MODEL.md",
            ),
        ];
        // Optional keys, when present (the defaulted ones: when not at their
        // default), follow the last key of their table, in OPTIONAL_KEYS' order.
        let present = [
            w.target.map(int),
            (!e.new_feature.is_default()).then(|| string(e.new_feature.as_str())),
            (!e.particle_proposal.is_motion()).then(|| string(e.particle_proposal.as_str())),
            (!n.factors.is_default()).then(|| string(n.factors.as_str())),
            (!n.created_features.is_default()).then(|| string(n.created_features.as_str())),
            (!m.greedy_trigger.is_default()).then(|| string(m.greedy_trigger.as_str())),
            (m.greedy_belief.to_bits() != DEFAULT_GREEDY_BELIEF.to_bits()).then(|| float(m.greedy_belief)),
        ];
        for (o, value) in OPTIONAL_KEYS.iter().zip(present) {
            let Some(value) = value else { continue };
            let at = keys.iter().rposition(|key| key.table == o.table).map_or(keys.len(), |i| i + 1);
            keys.insert(at, k(o.table, o.key, value, o.comment));
        }
        keys
    }
}
