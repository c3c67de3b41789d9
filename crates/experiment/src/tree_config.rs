//! From a scenario configuration to the tree's configuration, once per run.

use naps_geometry::Sector;
use naps_hypotheses::{
    DistanceScale, GridSettings, MatchCount, MatchReward, NiMethod, NiSettings, NiState, Scorer, TreeConfig,
};
use naps_negative_info::exact::Exact;
use naps_negative_info::monte_carlo::MonteCarlo;
use naps_scenario::{Config, field_bounds};

/// A validated configuration with everything that is costly to build
/// (the Monte Carlo point set, the χ² gates) built once and shared by every
/// mission of a run.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The configuration.
    pub config: Config,
    /// The sonar footprint.
    pub sector: Sector,
    template: TreeConfig,
}

impl Prepared {
    /// Validates `config` and builds the shared parts.
    ///
    /// # Errors
    /// [`crate::ExperimentError::Config`] for an invalid configuration,
    /// [`crate::ExperimentError::NegativeInfo`] when the NI method cannot be built.
    pub fn new(config: Config) -> Result<Self, crate::ExperimentError> {
        config.validate()?;
        let sector = config.sensor.sector()?;
        let ni = &config.negative_info;
        let method = match ni.method {
            naps_scenario::NiMethod::Exact => NiMethod::exact(Exact::new(ni.exact_tolerance)?),
            naps_scenario::NiMethod::MonteCarlo => {
                NiMethod::monte_carlo(MonteCarlo::new(ni.mc_points, ni.mc_seed, ni.ellipse_probability)?)
            }
            naps_scenario::NiMethod::Grid => {
                let (min, max) = field_bounds(&config);
                NiMethod::Grid(GridSettings {
                    cell: ni.grid_cell,
                    confirm_detections: ni.grid_confirm_detections,
                    prior_scans: ni.grid_prior_scans,
                    min,
                    max,
                })
            }
        };
        let template = TreeConfig {
            scorer: Scorer::Pos,
            max_hypotheses: config.estimator.max_hypotheses,
            bhattacharyya_threshold: config.estimator.bhattacharyya_threshold,
            match_weight: config.estimator.match_weight,
            gate_probability: config.estimator.gate_probability,
            min_score: config.estimator.min_score,
            match_count: if config.estimator.count_created_matches { MatchCount::All } else { MatchCount::APriori },
            measurement_noise: config.sensor.noise_cov(),
            sector,
            negative_info: NiSettings {
                method,
                prior_visibility: ni.prior_visibility,
                iir_gain: ni.iir_gain,
                ellipse_probability: ni.ellipse_probability,
                min_miss_probability: ni.min_miss_probability,
                evaluate_on: match ni.evaluate_on {
                    naps_scenario::NiState::Posterior => NiState::Posterior,
                    naps_scenario::NiState::Prior => NiState::Prior,
                },
            },
            max_assignments: config.estimator.max_assignments,
            distance: match config.estimator.distance {
                naps_scenario::Distance::Squared => DistanceScale::Squared,
                naps_scenario::Distance::HalfSquared => DistanceScale::HalfSquared,
            },
            match_reward: match config.estimator.match_reward {
                naps_scenario::MatchReward::PerMatch => MatchReward::PerMatch,
                naps_scenario::MatchReward::PerFeature => MatchReward::PerFeature,
            },
            range_noise_per_metre: config.sensor.sigma_range_per_metre,
        };
        Ok(Self { config, sector, template })
    }

    /// The tree configuration for one scorer.
    pub fn tree_config(&self, scorer: Scorer) -> TreeConfig {
        TreeConfig { scorer, ..self.template.clone() }
    }
}
