//! From a scenario configuration to the tree's configuration (and the
//! single-hypothesis baselines', on the same gate and noise), once per run.

use naps_baselines::{Baseline, MeasurementNoise, Method};
use naps_geometry::Sector;
use naps_hypotheses::{
    DistanceScale, GridSettings, MatchCount, MatchReward, NewFeatureRule, NiFactors, NiFeatures, NiMethod, NiSettings,
    NiState, Scorer, TreeConfig,
};
use naps_negative_info::exact::Exact;
use naps_negative_info::monte_carlo::MonteCarlo;
use naps_particle::{NegativeInfo, ParticleConfig};
use naps_scenario::{Config, field_bounds};

/// The exact `P_f` quadrature of a configuration (`negative_info.exact_tolerance`),
/// as the tree gets it — and `naps ni`, so that both compute the same thing.
///
/// # Errors
/// [`crate::ExperimentError::NegativeInfo`] for a tolerance out of range.
pub fn exact(config: &Config) -> Result<Exact, crate::ExperimentError> {
    Ok(Exact::new(config.negative_info.exact_tolerance)?)
}

/// The thesis' Monte Carlo `P_f` of a configuration (`negative_info.mc_points`,
/// `mc_seed`, `ellipse_probability`), as the tree gets it.
///
/// # Errors
/// [`crate::ExperimentError::NegativeInfo`] for a point count or level out of range.
pub fn monte_carlo(config: &Config) -> Result<MonteCarlo, crate::ExperimentError> {
    let ni = &config.negative_info;
    Ok(MonteCarlo::new(ni.mc_points, ni.mc_seed, ni.ellipse_probability)?)
}

/// The grid heuristic's settings of a configuration (`negative_info.grid_*`,
/// the grid over the field's bounds), as the tree gets them.
pub fn grid_settings(config: &Config) -> GridSettings {
    let ni = &config.negative_info;
    let (min, max) = field_bounds(config);
    GridSettings {
        cell: ni.grid_cell,
        confirm_detections: ni.grid_confirm_detections,
        prior_scans: ni.grid_prior_scans,
        min,
        max,
    }
}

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
            naps_scenario::NiMethod::Exact => NiMethod::exact(exact(&config)?),
            naps_scenario::NiMethod::MonteCarlo => NiMethod::monte_carlo(monte_carlo(&config)?),
            naps_scenario::NiMethod::Grid => NiMethod::Grid(grid_settings(&config)),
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
                two_state: None,
                factors: match ni.factors {
                    naps_scenario::NiFactors::PerMeasurement => NiFactors::PerMeasurement,
                    naps_scenario::NiFactors::PerSweep => NiFactors::PerSweep,
                },
                features: match ni.created_features {
                    naps_scenario::CreatedFeatures::Included => NiFeatures::All,
                    naps_scenario::CreatedFeatures::Excluded => NiFeatures::APriori,
                },
            },
            // 0: no cap.
            max_assignments: match config.estimator.max_assignments {
                0 => usize::MAX,
                cap => cap,
            },
            children: naps_hypotheses::Children::All,
            unmatched: naps_hypotheses::Unmatched::NewFeature,
            new_feature: match config.estimator.new_feature {
                naps_scenario::NewFeature::Always => NewFeatureRule::Always,
                naps_scenario::NewFeature::IfIncompatible => NewFeatureRule::IfIncompatible,
            },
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

    /// The scale of `D` every estimator scores with (`estimator.distance`).
    pub fn distance(&self) -> DistanceScale {
        self.template.distance
    }

    /// Which matches count towards `N_f` (`estimator.count_created_matches`).
    pub fn match_count(&self) -> MatchCount {
        self.template.match_count
    }

    /// The tree configuration for one scorer.
    pub fn tree_config(&self, scorer: Scorer) -> TreeConfig {
        TreeConfig { scorer, ..self.template.clone() }
    }

    /// The particle filter's configuration: `estimator.particles`, the
    /// tree's gate and noise, and — with `explicit_ni` — the tree's per-scan
    /// `P_f` method and `v_ap` in every particle's weight.
    ///
    /// # Errors
    /// [`crate::ExperimentError::Unsupported`] for explicit NI with the grid
    /// method (a scan-count grid per particle is not built).
    pub fn particle_config(&self, explicit_ni: bool) -> Result<ParticleConfig, crate::ExperimentError> {
        let e = &self.config.estimator;
        let noise = naps_particle::MeasurementNoise {
            r: self.template.measurement_noise,
            range_per_metre: self.template.range_noise_per_metre,
        };
        let negative_info = match (&self.template.negative_info.method, explicit_ni) {
            (_, false) => NegativeInfo::None,
            (NiMethod::PerScan(method), true) => NegativeInfo::Explicit {
                method: method.clone(),
                prior_visibility: self.template.negative_info.prior_visibility,
            },
            (NiMethod::Grid(_), true) => {
                return Err(crate::ExperimentError::Unsupported {
                    what: "pf_naps with negative_info.method = \"grid\"",
                    why: "the particle filter computes P_f per particle: use \"exact\" or \"monte_carlo\"",
                });
            }
        };
        Ok(ParticleConfig {
            particles: e.particles,
            gate_probability: self.template.gate_probability,
            noise,
            resample_below: e.particle_resample_below,
            negative_info,
            proposal: match e.particle_proposal {
                naps_scenario::ParticleProposal::Motion => naps_particle::Proposal::Motion,
                naps_scenario::ParticleProposal::Measurement => naps_particle::Proposal::Measurement,
            },
        })
    }

    /// A single-hypothesis filter with the tree's gate and measurement
    /// noise (the same `R(ρ)`), so that only the association strategy differs.
    pub fn baseline(&self, method: Method) -> Baseline {
        Baseline {
            method,
            gate_probability: self.template.gate_probability,
            noise: MeasurementNoise {
                r: self.template.measurement_noise,
                range_per_metre: self.template.range_noise_per_metre,
            },
        }
    }
}
