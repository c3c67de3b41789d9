//! The filter's configuration: particle count, gate, measurement noise,
//! resampling threshold and the negative-information model.

use crate::ParticleError;
pub use naps_geometry::MeasurementNoise;
use naps_negative_info::FootprintProbability;
use std::fmt;
use std::sync::Arc;

/// Whether the weights see the explicit negative information of the scan.
#[derive(Clone, Default)]
pub enum NegativeInfo {
    /// The plain filter: a particle is judged by its matches alone (its
    /// "inherent" negative information: a particle that mispredicts loses
    /// weight only through the likelihood of the matches it makes, or fails
    /// to make).
    #[default]
    None,
    /// Each a-priori feature not matched in a step multiplies the weight by
    /// `1 − v̂·P_f`, `P_f` the feature's mass in the footprint.
    Explicit {
        /// How `P_f` is computed (`naps_negative_info::Exact`, `MonteCarlo`, or your own).
        method: Arc<dyn FootprintProbability + Send + Sync>,
        /// `v̂ ∈ [0, 1]`, the probability that a feature in the footprint is detected.
        prior_visibility: f64,
    },
}

impl fmt::Debug for NegativeInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NegativeInfo::None => f.write_str("None"),
            NegativeInfo::Explicit { method, prior_visibility } => f
                .debug_struct("Explicit")
                .field("method", &method.name())
                .field("prior_visibility", prior_visibility)
                .finish(),
        }
    }
}

/// Where each particle's new pose is drawn from (crate docs, "the two proposals").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Proposal {
    /// FastSLAM 1.0: the motion model `x ⊕ (u + w)`, weighted by the
    /// likelihood of the scan at the drawn pose.
    #[default]
    Motion,
    /// FastSLAM 2.0 (Montemerlo et al., IJCAI 2003): the Gaussian obtained by
    /// conditioning the motion model on the scan's matched measurements,
    /// linearised, one after the other; weighted by the predictive density of
    /// the matches ([`crate::proposal`]).
    Measurement,
}

impl Proposal {
    /// The configuration spelling: `"motion"` or `"measurement"`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Proposal::Motion => "motion",
            Proposal::Measurement => "measurement",
        }
    }
}

/// The filter's configuration.
#[derive(Debug, Clone)]
pub struct ParticleConfig {
    /// `N ≥ 1`, the number of particles.
    pub particles: usize,
    /// `p` of the individual gate `χ²₂(p)`, in (0, 1).
    pub gate_probability: f64,
    /// `R`.
    pub noise: MeasurementNoise,
    /// Resample when `ESS < resample_below·N`; in `[0, 1]` (0: never, 1:
    /// whenever the weights are not uniform). Default 0.5.
    pub resample_below: f64,
    /// Explicit negative information or none. Default none.
    pub negative_info: NegativeInfo,
    /// The proposal: the motion model (default) or FastSLAM 2.0's.
    pub proposal: Proposal,
}

/// The default resampling threshold, `ESS < N/2`.
pub const DEFAULT_RESAMPLE_BELOW: f64 = 0.5;

impl ParticleConfig {
    /// `particles` particles, gate probability `gate_probability`, noise
    /// `noise`; resampling below `N/2`, no explicit negative information.
    #[inline]
    pub fn new(particles: usize, gate_probability: f64, noise: MeasurementNoise) -> Self {
        ParticleConfig {
            particles,
            gate_probability,
            noise,
            resample_below: DEFAULT_RESAMPLE_BELOW,
            negative_info: NegativeInfo::None,
            proposal: Proposal::Motion,
        }
    }

    /// The same configuration with the proposal `proposal`.
    #[inline]
    pub fn with_proposal(mut self, proposal: Proposal) -> Self {
        self.proposal = proposal;
        self
    }

    /// The same configuration with explicit negative information.
    #[inline]
    pub fn with_negative_info(mut self, negative_info: NegativeInfo) -> Self {
        self.negative_info = negative_info;
        self
    }

    /// Checks every field; returns the gate `χ²₂(p)`.
    ///
    /// # Errors
    /// [`ParticleError::Invalid`] / [`ParticleError::NonFinite`] naming the
    /// field and its value.
    pub fn validate(&self) -> Result<f64, ParticleError> {
        if self.particles == 0 {
            return Err(ParticleError::Invalid { what: "particles", value: 0.0, rule: "must be ≥ 1" });
        }
        let p = self.gate_probability;
        if !(p > 0.0 && p < 1.0) {
            return Err(ParticleError::Invalid { what: "gate_probability", value: p, rule: "must be within (0, 1)" });
        }
        self.noise.validate()?;
        let r = self.resample_below;
        if !(0.0..=1.0).contains(&r) {
            return Err(ParticleError::Invalid { what: "resample_below", value: r, rule: "must be within [0, 1]" });
        }
        if let NegativeInfo::Explicit { prior_visibility: v, .. } = self.negative_info
            && !(0.0..=1.0).contains(&v)
        {
            return Err(ParticleError::Invalid {
                what: "negative_info.prior_visibility",
                value: v,
                rule: "must be within [0, 1]",
            });
        }
        Ok(naps_geometry::chi2_quantile(2, p)?)
    }
}
