//! The tree's configuration: which scorer, the gates, the pruning, the NI method.

use naps_geometry::{Mat2, MeasurementNoise, Sector, Vec2};
use naps_negative_info::FootprintProbability;
use naps_negative_info::exact::Exact;
use naps_negative_info::monte_carlo::MonteCarlo;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

/// How hypotheses are ranked [docs/MODEL.md].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scorer {
    /// Positive-only scoring: `S = Σ(−D + λ·N_f)`.
    Pos,
    /// Negative and positive scoring: `S = Σ(−D + λ·N_f + C_neg)`.
    Naps,
    /// Folkesson's Unseen Match Scale as the thesis describes it [4.4]: the
    /// cumulative POS score plus the NI term of the current step only.
    Ums,
}

impl Scorer {
    /// All scorers, in a fixed order.
    pub const ALL: [Scorer; 3] = [Scorer::Pos, Scorer::Naps, Scorer::Ums];

    /// The lower-case name (`pos`, `naps`, `ums`).
    pub fn name(&self) -> &'static str {
        match self {
            Scorer::Pos => "pos",
            Scorer::Naps => "naps",
            Scorer::Ums => "ums",
        }
    }

    /// Whether the scorer needs the negative-information term at all.
    #[inline]
    pub fn uses_negative_information(&self) -> bool {
        !matches!(self, Scorer::Pos)
    }

    /// The ranking score from the cumulative terms and the latest step's.
    #[inline]
    pub fn rank(&self, total: &crate::ScoreTerms, last: &crate::ScoreTerms, match_weight: f64) -> f64 {
        match self {
            Scorer::Pos => total.positive(match_weight),
            Scorer::Naps => total.naps(match_weight),
            Scorer::Ums => total.positive(match_weight) + last.negative,
        }
    }
}

impl TreeConfig {
    /// `R` for a measurement at `range` metres (see [`TreeConfig::range_noise_per_metre`]).
    #[inline]
    pub fn noise_at(&self, range: f64) -> Mat2 {
        MeasurementNoise { r: self.measurement_noise, range_per_metre: self.range_noise_per_metre }.at(range)
    }
}

impl fmt::Display for Scorer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Scorer {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "pos" => Ok(Scorer::Pos),
            "naps" => Ok(Scorer::Naps),
            "ums" => Ok(Scorer::Ums),
            other => Err(format!("unknown scorer '{other}': expected pos, naps or ums")),
        }
    }
}

/// Which features `N_f` counts [docs/MODEL.md, a choice].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MatchCount {
    /// Only matches to a-priori features (thesis 3.7: "matched to the a priori map").
    APriori,
    /// Matches to any feature, created ones included.
    All,
}

/// Against which estimate of hypothesis h the NI term is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NiState {
    /// The child's posterior (after this step's matches): what h believes
    /// once it has made its association (thesis Figure 3-1).
    Posterior,
    /// The parent's prediction, before this step's update.
    Prior,
}

/// Settings of the grid heuristic [3.3.3].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSettings {
    /// Cell size, metres.
    pub cell: f64,
    /// `n_d`, detections needed to confirm a feature.
    pub confirm_detections: u32,
    /// Pseudo-scans of the prior visibility in `v̂ = (d + n₀·v_ap)/(ŝ + n₀)`.
    pub prior_scans: f64,
    /// Lower-left corner of the grid.
    pub min: Vec2,
    /// Upper-right corner of the grid.
    pub max: Vec2,
}

/// A per-scan way to get `P_f`, shared by every hypothesis and thread.
pub type SharedProbability = Arc<dyn FootprintProbability + Send + Sync>;

/// How the NI term is obtained (docs/MODEL.md, "negative information").
#[derive(Clone)]
pub enum NiMethod {
    /// A per-scan `P_f` (exact quadrature, the thesis' Monte Carlo, or your
    /// own [`FootprintProbability`]) with the IIR visibility filter.
    PerScan(SharedProbability),
    /// The grid heuristic (Folkesson's): per-hypothesis scan counts.
    Grid(GridSettings),
}

impl NiMethod {
    /// The thesis' Monte Carlo heuristic.
    pub fn monte_carlo(mc: MonteCarlo) -> Self {
        NiMethod::PerScan(Arc::new(mc))
    }

    /// The exact reference.
    pub fn exact(ex: Exact) -> Self {
        NiMethod::PerScan(Arc::new(ex))
    }

    /// The name (`exact`, `monte_carlo`, `grid`, or a custom method's).
    pub fn name(&self) -> &str {
        match self {
            NiMethod::PerScan(p) => p.name(),
            NiMethod::Grid(_) => "grid",
        }
    }
}

impl fmt::Debug for NiMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NiMethod::PerScan(p) => write!(f, "PerScan({})", p.name()),
            NiMethod::Grid(g) => write!(f, "Grid({g:?})"),
        }
    }
}

/// The distance term `D` of a child (docs/MODEL.md, "the distance D").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistanceScale {
    /// `D = νᵀS⁻¹ν`, the base simulator's `mahalanobis.m` ("the Mahalanobis distance").
    Squared,
    /// `D = ½·νᵀS⁻¹ν`, the negative log-likelihood up to a constant.
    HalfSquared,
}

impl DistanceScale {
    /// `D` from the squared Mahalanobis distance `d²`.
    #[inline]
    pub fn apply(&self, d2: f64) -> f64 {
        match self {
            DistanceScale::Squared => d2,
            DistanceScale::HalfSquared => 0.5 * d2,
        }
    }
}

/// How the match reward `λ·N_f` counts (docs/MODEL.md, "match reward").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MatchReward {
    /// Every matched measurement of every step ("rewarding feature-matching").
    PerMatch,
    /// Each distinct feature once over the hypothesis' history (eq. 3.7 read
    /// as a prior `p(h) ∝ e^{λN_f}` over the features matched so far).
    PerFeature,
}

/// Which joint assignments of a scan become children of a parent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Children {
    /// Every gated joint assignment (up to `max_assignments`): the thesis' tree.
    All,
    /// The `k` best by their additive individual score `Σ_j (λ·[rewarded] − D(d²_j))`,
    /// found by branch and bound (`tree/kbest.rs`); exact when a parent has at most `k`.
    Best(usize),
}

/// What the star branch (a measurement matched to no feature) means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Unmatched {
    /// A new feature, added to the map (the thesis: the map is incomplete).
    NewFeature,
    /// A false alarm: nothing is added (a complete a-priori map among moving clutter).
    Clutter,
}

/// How many miss factors an unmatched feature contributes per measurement
/// (docs/MODEL.md, "NI factors per step").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NiFactors {
    /// One: `ln(1 − v̂·P_f)`, `P_f` the mass of the union of the sweeps'
    /// sectors (thesis §3.3.1: the "whole area sensed during measurement z_t").
    PerMeasurement,
    /// One per sweep: `Σ_i ln(1 − v̂·P_f(sweep i))`, while the match reward
    /// stays one `λ` per measurement (thesis §3.3.3: `ŝ_f` counts scans).
    /// With one sweep, the same as [`NiFactors::PerMeasurement`], bit for bit.
    PerSweep,
}

/// Which features contribute miss terms to `C_neg` (docs/MODEL.md,
/// "created features in C_neg").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NiFeatures {
    /// Every feature of the parent, a-priori or created (from the step after
    /// its creation).
    All,
    /// The a-priori features only (thesis Fig. 3-1 counts the a-priori X's).
    APriori,
}

/// When the star branch of an unmatched measurement adds a feature
/// (docs/MODEL.md, "new feature for an unmatched measurement").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NewFeatureRule {
    /// Always (thesis §4.1.2: the star node is "a new feature in the map").
    Always,
    /// Only when no feature of the parent is individually compatible with the
    /// measurement (the base simulator's `slam.m`); otherwise the star
    /// discards the measurement, as [`Unmatched::Clutter`] does.
    IfIncompatible,
}

/// Settings of the negative-information term.
#[derive(Debug, Clone)]
pub struct NiSettings {
    /// The method.
    pub method: NiMethod,
    /// The a-priori visibility guess `v_ap`.
    pub prior_visibility: f64,
    /// The IIR gain `a` of the visibility filter (per-scan methods).
    pub iir_gain: f64,
    /// χ² level of the "95 % ellipse" used by the gates of the heuristics.
    pub ellipse_probability: f64,
    /// Floor of `1 − v̂·P_f` (keeps the score finite).
    pub min_miss_probability: f64,
    /// Which estimate the term is evaluated on.
    pub evaluate_on: NiState,
    /// `v̂` by the two-state (bursty-miss) model instead of the IIR filter of
    /// gain `iir_gain` (`None`: the thesis' filter; `v_ap` is then not used).
    pub two_state: Option<naps_negative_info::TwoStateVisibility>,
    /// One miss factor per measurement or one per sweep (per-scan methods).
    pub factors: NiFactors,
    /// Which features contribute miss terms (per-scan methods).
    pub features: NiFeatures,
}

/// Everything the tree needs to branch, score and prune.
#[derive(Debug, Clone)]
pub struct TreeConfig {
    /// The scorer.
    pub scorer: Scorer,
    /// `H`, the cap on live hypotheses.
    pub max_hypotheses: usize,
    /// `χ_B`: a hypothesis whose robot pose has a Bhattacharyya coefficient
    /// above this with a higher-ranked survivor is pruned.
    pub bhattacharyya_threshold: f64,
    /// `λ`, the match weight.
    pub match_weight: f64,
    /// Probability of the χ² gates (individual and joint compatibility).
    pub gate_probability: f64,
    /// Hypotheses whose ranking score falls below this are pruned — except
    /// the best child of the step, which is always kept (the tree never dies
    /// of its own threshold).
    pub min_score: f64,
    /// Which matches `N_f` counts.
    pub match_count: MatchCount,
    /// Measurement noise `R = diag(σ_r², σ_b²)`: range in m², bearing in rad².
    pub measurement_noise: Mat2,
    /// The sonar footprint.
    pub sector: Sector,
    /// The NI term.
    pub negative_info: NiSettings,
    /// The scale of the distance term `D`.
    pub distance: DistanceScale,
    /// How `N_f` counts matches over time.
    pub match_reward: MatchReward,
    /// Range noise growing with range: `σ_r(r)² = R₀₀ + (c·r)²`, `c` here
    /// (0: the constant `R`). Evaluated at the predicted range for a match and
    /// at the measured range for a new feature.
    pub range_noise_per_metre: f64,
    /// Safety cap on joint assignments enumerated per hypothesis and step
    /// (counted in the diagnostics when reached); `usize::MAX`: no cap.
    pub max_assignments: usize,
    /// Which joint assignments become children ([`Children::All`] in the simulator).
    pub children: Children,
    /// What an unmatched measurement becomes ([`Unmatched::NewFeature`] in the simulator).
    pub unmatched: Unmatched,
    /// With [`Unmatched::NewFeature`]: whether every star adds a feature.
    pub new_feature: NewFeatureRule,
}

impl TreeConfig {
    /// The tree of the thesis' baseline (Table 4.1 as the simulator runs it,
    /// `naps config --print`): `H` = 30, `χ_B` = 0.729, `λ` = 12, 95 % gates,
    /// minimum score −10⁴, `N_f` over a-priori matches, `D = νᵀS⁻¹ν`, a
    /// reward per match, at most 4096 joint assignments; σ_r = 0.03 m and
    /// σ_b = 0.125° constant; a footprint of 20 m and ±22.5°; the thesis'
    /// Monte Carlo `P_f` (128 points, seed 20110509, 95 % ellipse) with
    /// `v_ap` = 0.9, IIR gain 0.1, floor 10⁻⁹, on the posterior; every gated
    /// assignment a child, an unmatched detection a new feature.
    ///
    /// The values are those `naps-experiment` builds from the baseline
    /// configuration (`tree_config::Prepared`), which its tests check field
    /// by field; change one field for a variant:
    /// `TreeConfig { max_hypotheses: 10, ..TreeConfig::baseline(Scorer::Pos) }`.
    ///
    /// # Panics
    /// Never: the constants are within every constructor's range.
    #[must_use]
    pub fn baseline(scorer: Scorer) -> Self {
        let sector = Sector::new(20.0, 22.5f64.to_radians()).expect("the baseline footprint is valid");
        let mc = MonteCarlo::new(128, 20110509, 0.95).expect("the baseline Monte Carlo settings are valid");
        let bearing = 0.125f64.to_radians();
        TreeConfig {
            scorer,
            max_hypotheses: 30,
            bhattacharyya_threshold: 0.729,
            match_weight: 12.0,
            gate_probability: 0.95,
            min_score: -1e4,
            match_count: MatchCount::APriori,
            measurement_noise: Mat2::new(0.03 * 0.03, 0.0, 0.0, bearing * bearing),
            sector,
            negative_info: NiSettings {
                method: NiMethod::monte_carlo(mc),
                prior_visibility: 0.9,
                iir_gain: 0.1,
                ellipse_probability: 0.95,
                min_miss_probability: 1e-9,
                evaluate_on: NiState::Posterior,
                two_state: None,
                factors: NiFactors::PerMeasurement,
                features: NiFeatures::All,
            },
            distance: DistanceScale::Squared,
            match_reward: MatchReward::PerMatch,
            range_noise_per_metre: 0.0,
            max_assignments: 4096,
            children: Children::All,
            unmatched: Unmatched::NewFeature,
            new_feature: NewFeatureRule::Always,
        }
    }

    /// The exact `P_f` quadrature (tolerance `tolerance`) in place of the
    /// configured method — the reference the heuristics are measured against.
    ///
    /// # Errors
    /// [`naps_negative_info::NiError`] for a tolerance out of range.
    pub fn with_exact_ni(mut self, tolerance: f64) -> Result<Self, naps_negative_info::NiError> {
        self.negative_info.method = NiMethod::exact(Exact::new(tolerance)?);
        Ok(self)
    }
}
