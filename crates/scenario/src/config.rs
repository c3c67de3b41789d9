//! The configuration: every number of the model, the Table 4.1 baseline, and
//! TOML reading (merged over a base), writing (canonical, commented),
//! overriding by key path and fingerprinting.

use crate::error::ConfigError;
pub use crate::hash::fnv1a64;
pub use crate::optional::{OPTIONAL_KEYS, OptionalKey};
pub use crate::planner::{ParticleProposal, PlannerConfig, PlannerObjective};
use crate::toml_tree::{Source, format_value};
use naps_geometry::{Mat2, Mat3, Sector};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::LazyLock;
use toml::{Table, Value};

/// The embedded baseline (Table 4.1 of the thesis plus the choices of docs/MODEL.md).
/// `crates/scenario/baseline.toml` is a symbolic link to
/// `fixtures/baseline.toml`, so that the packaged crate carries the file.
pub const BASELINE_TOML: &str = include_str!("../baseline.toml");

/// The whole configuration of a mission (docs/MODEL.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The feature field and its a-priori map (docs/MODEL.md).
    pub world: WorldConfig,
    /// The vehicle: motion limits, odometry noise, initial uncertainty (docs/MODEL.md).
    pub robot: RobotConfig,
    /// The forward-looking sonar (docs/MODEL.md).
    pub sensor: SensorConfig,
    /// The multi-hypothesis EKF and its pruning (docs/MODEL.md).
    pub estimator: EstimatorConfig,
    /// How the negative-information term is computed (docs/MODEL.md).
    pub negative_info: NegativeInfoConfig,
    /// The plan and the end of a mission (docs/MODEL.md).
    pub mission: MissionConfig,
    /// The active planner of `mission.plan = "active"` (docs/MODEL.md, "active planning").
    pub planner: PlannerConfig,
}

/// The feature field (docs/MODEL.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldConfig {
    /// Rows of the a-priori grid (along North).
    pub rows: usize,
    /// Columns of the a-priori grid (along East).
    pub cols: usize,
    /// Spacing `d` of the grid, metres.
    pub spacing: f64,
    /// `D_offset`: each node is displaced by `offset·d` in a uniform direction.
    pub offset: f64,
    /// `σ_E` of each a-priori feature (East–West), metres.
    pub feature_sigma_e: f64,
    /// `σ_N` of each a-priori feature (North–South), metres.
    pub feature_sigma_n: f64,
    /// `s_t`: the true features' spread about the a-priori means as a
    /// multiple of the stated σ, `f_k = m_k + s_t·(σ_E·n₁, σ_N·n₂)`. 1 (the
    /// baseline): the map's own Gaussian; below 1 the map is better than it
    /// claims (thesis §4.4: an accurate map whose stated uncertainty was
    /// raised to 5 m). The estimators only ever see the stated σ.
    pub truth_sigma_scale: f64,
    /// Visibility `v`: detection probability of a feature in the footprint.
    pub visibility: f64,
    /// Mean number of clutter detections per scan (extension; 0 in the thesis).
    pub clutter_rate: f64,
    /// A fixed target: the index `k = i·cols + j` of an a-priori feature,
    /// `k < rows·cols`. `None` (the key absent, the baseline): the target is
    /// drawn uniformly per mission. The [`crate::Purpose::Target`] stream is
    /// drawn either way, so fixing the target shifts no other draw.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<usize>,
}

/// The vehicle (docs/MODEL.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// Largest advance per step, metres.
    pub max_step: f64,
    /// Largest turn per step, degrees.
    pub max_turn_deg: f64,
    /// How the odometry noise scales with the step.
    pub odometry_model: OdometryModel,
    /// `per_step`: odometry noise σ of `(x, y, θ)` per step: metres, metres, degrees.
    pub odometry_sigma: [f64; 3],
    /// `per_distance`: σ of `(x, y, θ)` per metre of advance: m, m, deg (variances add with distance).
    pub odometry_sigma_per_metre: [f64; 3],
    /// `per_distance`: σ of `(x, y, θ)` per 90° of turn: m, m, deg (variances add with the angle).
    pub odometry_sigma_per_turn: [f64; 3],
    /// σ of the initial pose `(E, N, θ)`: metres, metres, degrees.
    pub initial_sigma: [f64; 3],
    /// Initial-σ coefficient multiplying `initial_sigma` (Figure 4-6).
    pub initial_sigma_scale: f64,
}

/// The forward-looking sonar (docs/MODEL.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// Footprint radius `R`, metres.
    pub range: f64,
    /// Footprint half-angle `α`, degrees.
    pub half_angle_deg: f64,
    /// Range noise σ_r, metres.
    pub sigma_range: f64,
    /// Range noise growing with range: `σ_r(r)² = sigma_range² + (c·r)²`, `c` in m/m.
    pub sigma_range_per_metre: f64,
    /// Bearing noise σ_b, degrees.
    pub sigma_bearing_deg: f64,
    /// `k`, sweeps of the sector along each step that make one measurement (1 = the end pose only).
    pub sweeps: usize,
}

/// The multi-hypothesis EKF (docs/MODEL.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorConfig {
    /// `H`: hypotheses kept after pruning.
    pub max_hypotheses: usize,
    /// `χ_B`: Bhattacharyya-coefficient threshold of the pose-similarity prune.
    pub bhattacharyya_threshold: f64,
    /// `λ`: score reward per measurement matched to an a-priori feature.
    pub match_weight: f64,
    /// Probability of the individual and joint compatibility gates.
    pub gate_probability: f64,
    /// Hypotheses whose cumulative score falls below this are pruned.
    pub min_score: f64,
    /// Whether `N_f` also counts matches to features the hypothesis created.
    pub count_created_matches: bool,
    /// The scale of the distance term `D`.
    pub distance: Distance,
    /// Whether `λ·N_f` pays every match or each feature's first match.
    pub match_reward: MatchReward,
    /// Most joint assignments enumerated per hypothesis and scan; the rest of
    /// that hypothesis' children are not built (a counted diagnostic).
    pub max_assignments: usize,
    /// Particles of the particle-filter estimators (`pf`, `pf_naps`).
    pub particles: usize,
    /// The particle filter resamples when its effective sample size falls
    /// below this fraction of the particles.
    pub particle_resample_below: f64,
    /// When the star branch of a measurement adds a feature (optional key; default `always`).
    #[serde(default, skip_serializing_if = "NewFeature::is_default")]
    pub new_feature: NewFeature,
    /// Where the particle filter draws each particle's pose from: the motion
    /// model (FastSLAM 1.0, the default; the key then absent from the
    /// canonical form, so that the fingerprint stays) or the proposal
    /// conditioned on the scan (FastSLAM 2.0).
    #[serde(default, skip_serializing_if = "ParticleProposal::is_motion")]
    pub particle_proposal: ParticleProposal,
}

/// How `P_f` and the negative-information term are computed (docs/MODEL.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NegativeInfoConfig {
    /// The integration method.
    pub method: NiMethod,
    /// `v_ap`: the a-priori visibility the estimates start from.
    pub prior_visibility: f64,
    /// `a`: gain of the visibility IIR filter.
    pub iir_gain: f64,
    /// Probability mass of the ellipse that must meet the footprint.
    pub ellipse_probability: f64,
    /// Points of the fixed Monte Carlo set.
    pub mc_points: usize,
    /// Seed of the fixed Monte Carlo set (at most 2⁶³ − 1: TOML integers are signed 64-bit).
    pub mc_seed: u64,
    /// Absolute tolerance of the exact quadrature.
    pub exact_tolerance: f64,
    /// Cell size of the scan-count grid, metres.
    pub grid_cell: f64,
    /// `n_d`: detections that confirm a feature (grid method).
    pub grid_confirm_detections: u32,
    /// Prior weight, in scans, of `prior_visibility` in the grid method's visibility estimate.
    pub grid_prior_scans: f64,
    /// Floor of the miss probability `1 − v̂·P_f` inside the logarithm.
    pub min_miss_probability: f64,
    /// Whether `C_neg` is evaluated on the updated (posterior) or predicted (prior) estimate.
    pub evaluate_on: NiState,
    /// One miss factor per measurement, or one per sweep (optional key; default `per_measurement`).
    #[serde(default, skip_serializing_if = "NiFactors::is_default")]
    pub factors: NiFactors,
    /// Whether features created during the mission contribute miss terms
    /// (optional key; default `included`).
    #[serde(default, skip_serializing_if = "CreatedFeatures::is_default")]
    pub created_features: CreatedFeatures,
}

/// The mission plan and its end (docs/MODEL.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionConfig {
    /// The plan.
    pub plan: Plan,
    /// Arc length between survey waypoints, metres.
    pub waypoint_spacing: f64,
    /// How far the survey leaves the field, in units of the spacing.
    pub survey_overshoot: f64,
    /// East shift of both survey legs, in units of the spacing (0: legs between columns; 0.5: over them).
    pub survey_offset: f64,
    /// The ingress: the plan as planned (from the south), or turned per mission to one of eight headings.
    pub ingress: Ingress,
    /// Largest advance per step while seeking, metres.
    pub seek_max_step: f64,
    /// Seek steps allowed.
    pub seek_max_steps: usize,
    /// The approach: straight at the target, or through a point on a bearing drawn per mission.
    pub approach: Approach,
    /// With `approach = "compass8"`: the distance of that point from the target, metres.
    pub approach_distance: f64,
    /// Seeking ends when the ML estimate is this close to the target, metres.
    pub arrive_radius: f64,
    /// `d_s`: success radius, metres.
    pub success_radius: f64,
    /// What starts the seek of `greedy_if_see_target` (optional key; default `matched`).
    #[serde(default, skip_serializing_if = "GreedyTrigger::is_default")]
    pub greedy_trigger: GreedyTrigger,
    /// With `greedy_trigger = "belief"`: the belief the ML hypothesis must
    /// hold (optional key; default 0.9).
    #[serde(default = "default_greedy_belief", skip_serializing_if = "is_default_greedy_belief")]
    pub greedy_belief: f64,
}

pub use crate::readings::{CreatedFeatures, DEFAULT_GREEDY_BELIEF, GreedyTrigger, NewFeature, NiFactors};
use crate::readings::{default_greedy_belief, is_default_greedy_belief};

/// The method that computes `P_f` (docs/MODEL.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NiMethod {
    /// Numerical quadrature of the Gaussian over the sector (the reference).
    Exact,
    /// Mean of the indicator over a fixed set of Gaussian points [3.3.2].
    MonteCarlo,
    /// Scan counts on a regular grid [3.3.3].
    Grid,
}

/// Which estimate of a hypothesis the negative information is evaluated on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NiState {
    /// After this step's measurement update.
    Posterior,
    /// After the prediction, before the update.
    Prior,
}

/// How the odometry noise scales with a step (docs/MODEL.md, "odometry").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OdometryModel {
    /// One `Q` per step, whatever its length.
    PerStep,
    /// Variances per metre of advance plus per 90° of turn (the base simulator's form).
    PerDistance,
}

/// The scale of the distance term `D` (docs/MODEL.md, "the distance D").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distance {
    /// `D = νᵀS⁻¹ν` (the base simulator's `mahalanobis.m`).
    Squared,
    /// `D = ½·νᵀS⁻¹ν`.
    HalfSquared,
}

/// How the match reward counts (docs/MODEL.md, "match reward").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MatchReward {
    /// Every matched measurement of every step.
    PerMatch,
    /// Each distinct feature once over a hypothesis' history.
    PerFeature,
}

impl OdometryModel {
    /// The TOML spelling.
    pub const fn as_str(self) -> &'static str {
        match self {
            OdometryModel::PerStep => "per_step",
            OdometryModel::PerDistance => "per_distance",
        }
    }
}

impl Distance {
    /// The TOML spelling.
    pub const fn as_str(self) -> &'static str {
        match self {
            Distance::Squared => "squared",
            Distance::HalfSquared => "half_squared",
        }
    }
}

impl MatchReward {
    /// The TOML spelling.
    pub const fn as_str(self) -> &'static str {
        match self {
            MatchReward::PerMatch => "per_match",
            MatchReward::PerFeature => "per_feature",
        }
    }
}

/// The mission plan [4.1.1, 4.3.3].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Plan {
    /// Survey, then seek the target.
    Standard,
    /// Survey, but seek as soon as the ML hypothesis matches the target.
    GreedyIfSeeTarget,
    /// Seek from the first step.
    DirectGreedy,
    /// Explore by the active planner (`[planner]`), then seek.
    Active,
}

/// Where a mission enters the field from (docs/MODEL.md, "the Table 4.2 scenario").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ingress {
    /// The plan as planned: the start south of the field, heading north (Figure 4-1).
    South,
    /// The whole plan (nominal start, its covariance, the survey) turned by `k·45°` about the
    /// field's centre, `k` drawn uniformly per mission (thesis §4.4: "the eight cardinal and
    /// sub-cardinal compass points").
    Compass8,
}

/// How the seek phase approaches the target (docs/MODEL.md, "the Table 4.2 scenario").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Approach {
    /// Straight at the target's position in the ML map.
    Direct,
    /// First to the point `approach_distance` from the target on one of the eight compass
    /// bearings, drawn per mission, then to the target (thesis §4.4: "the designated target and
    /// approach direction was also randomly assigned").
    Compass8,
}

impl Ingress {
    /// The TOML spelling.
    pub const fn as_str(self) -> &'static str {
        match self {
            Ingress::South => "south",
            Ingress::Compass8 => "compass8",
        }
    }
}

impl Approach {
    /// The TOML spelling.
    pub const fn as_str(self) -> &'static str {
        match self {
            Approach::Direct => "direct",
            Approach::Compass8 => "compass8",
        }
    }
}

impl NiMethod {
    /// Every method, in the order the documentation lists them.
    pub const ALL: [NiMethod; 3] = [NiMethod::Exact, NiMethod::MonteCarlo, NiMethod::Grid];

    /// The TOML spelling.
    pub const fn as_str(self) -> &'static str {
        match self {
            NiMethod::Exact => "exact",
            NiMethod::MonteCarlo => "monte_carlo",
            NiMethod::Grid => "grid",
        }
    }
}

impl std::str::FromStr for NiMethod {
    type Err = String;

    /// The TOML spelling back ([`NiMethod::as_str`]).
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL.into_iter().find(|m| m.as_str() == s).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|m| m.as_str()).collect();
            format!("unknown NI method '{s}' (expected one of: {})", names.join(", "))
        })
    }
}

impl NiState {
    /// The TOML spelling.
    pub const fn as_str(self) -> &'static str {
        match self {
            NiState::Posterior => "posterior",
            NiState::Prior => "prior",
        }
    }
}

impl Plan {
    /// The TOML spelling.
    pub const fn as_str(self) -> &'static str {
        match self {
            Plan::Standard => "standard",
            Plan::GreedyIfSeeTarget => "greedy_if_see_target",
            Plan::DirectGreedy => "direct_greedy",
            Plan::Active => "active",
        }
    }

    /// The plans of Figure 4-5, in its order (not [`Plan::Active`], which is beyond the thesis).
    pub const ALL: [Plan; 3] = [Plan::Standard, Plan::GreedyIfSeeTarget, Plan::DirectGreedy];
}

impl RobotConfig {
    /// The odometry covariance `Q = diag(σ_x², σ_y², σ_θ²)` (m², m², rad²) of
    /// a step "turn `phi` radians, then advance `delta` metres": `per_step`,
    /// the same for every step; `per_distance`,
    /// `Q = (δ/1 m)·diag(σ_metre²) + (|φ|/90°)·diag(σ_turn²)`.
    pub fn odometry_cov(&self, phi: f64, delta: f64) -> Mat3 {
        let diag = |[x, y, t]: [f64; 3], w: f64| {
            let t = t.to_radians();
            naps_geometry::Vec3::new(w * x * x, w * y * y, w * t * t)
        };
        match self.odometry_model {
            OdometryModel::PerStep => Mat3::from_diagonal(&diag(self.odometry_sigma, 1.0)),
            OdometryModel::PerDistance => {
                let along = diag(self.odometry_sigma_per_metre, delta.abs());
                let turn = diag(self.odometry_sigma_per_turn, phi.abs() / std::f64::consts::FRAC_PI_2);
                Mat3::from_diagonal(&(along + turn))
            }
        }
    }

    /// The initial pose covariance `diag((s·σ_E)², (s·σ_N)², (s·σ_θ)²)`,
    /// `s` = `initial_sigma_scale`, θ in radians.
    pub fn initial_cov(&self) -> Mat3 {
        let s = self.initial_sigma_scale;
        let [e, n, t] = self.initial_sigma;
        let (e, n, t) = (s * e, s * n, s * t.to_radians());
        Mat3::from_diagonal(&naps_geometry::Vec3::new(e * e, n * n, t * t))
    }

    /// The largest turn per step, radians.
    pub fn max_turn(&self) -> f64 {
        self.max_turn_deg.to_radians()
    }
}

impl SensorConfig {
    /// The footprint sector.
    ///
    /// # Errors
    /// [`ConfigError::Invalid`] naming `sensor.range` or `sensor.half_angle_deg`
    /// when they do not make a sector (never for a validated configuration).
    pub fn sector(&self) -> Result<Sector, ConfigError> {
        Sector::new(self.range, self.half_angle()).map_err(|_| {
            if !(self.range > 0.0 && self.range.is_finite()) {
                invalid("sensor.range", Num(self.range), "must be > 0")
            } else {
                invalid("sensor.half_angle_deg", Num(self.half_angle_deg), "must be within (0, 180)")
            }
        })
    }

    /// The measurement noise covariance `diag(σ_r², σ_b²)`, bearing in radians.
    pub fn noise_cov(&self) -> Mat2 {
        let b = self.sigma_bearing_deg.to_radians();
        Mat2::new(self.sigma_range * self.sigma_range, 0.0, 0.0, b * b)
    }

    /// The half-angle `α`, radians.
    pub fn half_angle(&self) -> f64 {
        self.half_angle_deg.to_radians()
    }
}

impl WorldConfig {
    /// The a-priori covariance of every feature, `diag(σ_E², σ_N²)`.
    pub fn feature_cov(&self) -> Mat2 {
        Mat2::new(self.feature_sigma_e * self.feature_sigma_e, 0.0, 0.0, self.feature_sigma_n * self.feature_sigma_n)
    }

    /// The number of features, `rows · cols` (saturating).
    pub fn n_features(&self) -> usize {
        self.rows.saturating_mul(self.cols)
    }
}

/// A float as a message shows it: Rust's `Display` (`-3`, `0.25`, `NaN`,
/// `inf`), but in exponent form (`1e300`, `1e-14`) when that would be long.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if v.is_finite() && v != 0.0 && !(1e-5..1e16).contains(&v.abs()) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

pub(crate) fn invalid(path: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> ConfigError {
    ConfigError::Invalid { origin: None, path: path.to_string(), value: value.to_string(), rule: rule.into() }
}

/// One key of the canonical serialization: its table, name, value and comment.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigKey {
    /// The table, e.g. `world`.
    pub table: &'static str,
    /// The key within the table, e.g. `visibility`.
    pub key: &'static str,
    /// The value.
    pub value: Value,
    /// The documentation comment: unit, source (`Table 4.1`, or
    /// `[choice] docs/MODEL.md: reason`), and the allowed values of a choice.
    pub comment: &'static str,
}

impl ConfigKey {
    /// The dotted path `table.key`.
    pub fn path(&self) -> String {
        format!("{}.{}", self.table, self.key)
    }
}

/// The tables of a configuration, in canonical order, with their headings.
pub const TABLES: [(&str, &str); 7] = [
    ("world", "The feature field and its a-priori map (docs/MODEL.md, thesis §4.1.1)."),
    ("robot", "The vehicle (docs/MODEL.md)."),
    ("sensor", "The forward-looking sonar (docs/MODEL.md)."),
    ("estimator", "The multi-hypothesis EKF and its pruning (docs/MODEL.md, thesis §4.1.2)."),
    ("negative_info", "The negative-information term C_neg (docs/MODEL.md, thesis §3.2–3.3)."),
    ("mission", "The plan and the end of a mission (docs/MODEL.md, thesis §4.1.1)."),
    (
        "planner",
        "The active planner of mission.plan = \"active\" (docs/MODEL.md, active planning; beyond the thesis, §5.2.2).",
    ),
];

/// The optional key at `path` (`table.key`), if it is one.
pub(crate) fn optional_key(path: &[String]) -> Option<&'static OptionalKey> {
    match path {
        [table, key] => OPTIONAL_KEYS.iter().find(|o| o.table == table && o.key == key),
        _ => None,
    }
}

impl Config {
    /// The baseline: `fixtures/baseline.toml`, embedded at compile time
    /// (Table 4.1 of the thesis and the choices of docs/MODEL.md).
    pub fn baseline() -> Config {
        static BASELINE: LazyLock<Config> =
            LazyLock::new(|| toml::from_str::<Config>(BASELINE_TOML).unwrap_or_else(|_| Config::table_4_1()));
        BASELINE.clone()
    }

    /// Parses `text` (TOML) and merges it over the baseline, then validates.
    /// A table in the text replaces only the keys it names, so
    /// `"[world]\nvisibility = 0.5"` is a complete configuration.
    /// `origin` (a file name) prefixes every message.
    ///
    /// # Errors
    /// [`ConfigError::TooLarge`] beyond [`crate::MAX_CONFIG_BYTES`];
    /// [`ConfigError::Syntax`] (with line and column; also for nesting deeper
    /// than [`crate::MAX_NESTING`]), [`ConfigError::UnknownKey`]
    /// (with the full key path), [`ConfigError::WrongType`] (with line and
    /// column) or [`ConfigError::Invalid`].
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Config, ConfigError> {
        Config::baseline().merge_toml_str(text, origin)
    }

    /// As [`Config::from_toml_str`], but merged over `self` instead of the
    /// baseline (for layered configurations).
    ///
    /// # Errors
    /// As [`Config::from_toml_str`].
    pub fn merge_toml_str(&self, text: &str, origin: &str) -> Result<Config, ConfigError> {
        crate::text::precheck(text, origin)?;
        let user: Table = text.parse::<Table>().map_err(|e| ConfigError::Syntax {
            origin: origin.to_string(),
            message: crate::text::syntax_message(text, &e),
        })?;
        let spans = toml::de::DeTable::parse(text).ok();
        let source = Source { text, spans: spans.as_ref().map(|s| s.get_ref()) };
        self.merge_table(&user, Some(&source)).map_err(|e| e.with_origin(origin))
    }

    /// Reads a TOML file and merges it over the baseline ([`Config::from_toml_str`]).
    ///
    /// # Errors
    /// [`ConfigError::Read`] naming the path when the file cannot be read;
    /// [`ConfigError::TooLarge`] for a file beyond [`crate::MAX_CONFIG_BYTES`]
    /// (it is never read further); [`ConfigError::Syntax`] naming the first
    /// byte that is not UTF-8; otherwise as [`Config::from_toml_str`], with
    /// the path as origin.
    pub fn from_file(path: &Path) -> Result<Config, ConfigError> {
        let text = crate::text::read_file(path)?;
        Config::from_toml_str(&text, &path.display().to_string())
    }

    /// The configuration as a TOML table tree (the canonical key set).
    pub fn to_table(&self) -> Table {
        let mut root = Table::new();
        for key in self.keys() {
            if let Value::Table(t) = root.entry(key.table).or_insert_with(|| Value::Table(Table::new())) {
                t.insert(key.key.to_string(), key.value);
            }
        }
        root
    }

    /// The full configuration as canonical TOML: every table and key in a fixed
    /// order, each key preceded by its comment (unit, source, `[choice]`s and
    /// their options). Parsing it back gives `self` exactly (floats are written
    /// in Rust's shortest round-trip form).
    pub fn to_toml_string(&self) -> String {
        let mut out = String::new();
        out.push_str("# NAPS configuration (canonical form, written by `naps config --print`).\n");
        out.push_str("# Sources: 'Table 4.1' = baseline of McClelland (2011); '[choice]' = a value the thesis\n");
        out.push_str("# does not give, chosen and justified in docs/MODEL.md. A file may name only\n");
        out.push_str("# the keys it changes: it is merged over this baseline.\n");
        let keys = self.keys();
        for (table, heading) in TABLES {
            out.push_str(&format!("\n# {heading}\n[{table}]\n"));
            for key in keys.iter().filter(|k| k.table == table) {
                out.push_str(&format!("# {}\n{} = {}\n", key.comment, key.key, format_value(&key.value)));
            }
            for o in OPTIONAL_KEYS.iter().filter(|o| o.table == table) {
                if !keys.iter().any(|k| k.table == o.table && k.key == o.key) {
                    out.push_str(&format!("# {}\n# {} = {}\n", o.comment, o.key, o.example));
                }
            }
        }
        out
    }

    /// A stable 64-bit FNV-1a hash of the canonical values (`table.key = value`
    /// lines, without comments), as 16 lower-case hex digits. Equal
    /// configurations have equal fingerprints on every platform and run.
    ///
    /// The `[planner]` keys count only when `mission.plan = "active"`: on any other plan they
    /// change nothing flown, so a configuration keeps the fingerprint it had before they existed.
    pub fn fingerprint(&self) -> String {
        let active = self.mission.plan == Plan::Active;
        let lines: String = self
            .keys()
            .iter()
            .filter(|key| active || key.table != "planner")
            .map(|key| format!("{}.{} = {}\n", key.table, key.key, format_value(&key.value)))
            .collect();
        fnv1a64(lines.as_bytes())
    }
}
