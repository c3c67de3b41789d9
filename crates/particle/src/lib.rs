//! # naps-particle — a Rao-Blackwellised particle filter against an a-priori map
//!
//! The hypothesis tree keeps every gated association of a scan; the
//! single-hypothesis baselines (`naps-baselines`) commit to one. A particle
//! filter sits between them: each of `N` particles commits to one
//! association per scan, but the particles disagree — they carry different
//! robot poses, so they associate differently — and the weights decide.
//! This crate is FastSLAM 1.0 (Montemerlo et al., AAAI 2002) — or, with
//! [`Proposal::Measurement`], FastSLAM 2.0 (Montemerlo, Thrun, Koller,
//! Wegbreit, IJCAI 2003) — on the a-priori map of NAPS: each particle is a robot pose sample with, per feature, a
//! small 2-D EKF, initialised from the map `N(m_f, Σ_f)`. Given the pose, the
//! features are independent, so a particle's map is a list of 2×2 filters
//! rather than one joint covariance (the Rao-Blackwellisation).
//!
//! It exists to answer one question beside the tree: what does *explicit*
//! negative information add to a filter that already has the inherent kind?
//! With [`NegativeInfo::None`] a particle that mispredicts the map is
//! punished only through its matches — it matches badly, or not at all and
//! pays the new-feature price. With [`NegativeInfo::Explicit`] every
//! a-priori feature the particle puts inside the footprint that the scan
//! did not report costs `ln(1 − v̂·P_f)` as well, the tree's `C_neg` term
//! (`naps-negative-info`).
//!
//! ## One step, term by term
//!
//! | step | equation | function |
//! |---|---|---|
//! | start | `x⁽ⁱ⁾ = x₀ + L n⁽ⁱ⁾`, `L Lᵀ = P₀`, `n⁽ⁱ⁾ ~ N(0, I₃)` | [`ParticleFilter::new`] |
//! | 1. propagate | `x⁽ⁱ⁾ ← x⁽ⁱ⁾ ⊕ (u + w)`, `w_k = √Q_kk · n_k` | [`ParticleFilter::step`] |
//! | 2. predict (pose known) | `s = x ⊕ mount`, `ẑ = h(s, μ_f)`, `H = ∂h/∂f`, `S = H P_f Hᵀ + R` | [`feature::predict`] |
//! | 2. gate | `d² = νᵀS⁻¹ν ≤ χ²₂(p)` | [`FeaturePrediction::mahalanobis_sq`], [`ParticleConfig::validate`] |
//! | 2. associate | in measurement order, the compatible feature not yet taken of largest `N(ν; 0, S)`, else new | [`ParticleFilter::step`] |
//! | 3. update (Joseph) | `K = P Hᵀ S⁻¹`, `μ += Kν`, `P ← (I−KH)P(I−KH)ᵀ + KRKᵀ` | [`feature::update`] |
//! | 3. new feature | `μ = g(s, z)`, `P = G_z R G_zᵀ` | [`feature::initialise`] |
//! | 4. match weight | `ln N(ν; 0, S) = −ln 2π − ½ ln det S − ½ d²` | [`FeaturePrediction::ln_density`] |
//! | 4. new-feature weight | `ln p_new = −ln 2π − ½ ln det S* − ½ χ²₂(p)` | [`FeaturePrediction::ln_density_at`] |
//! | 5. negative information | `Σ_{a-priori f unmatched} ln(1 − v̂·P_f)`, `P_f = ∫_{footprint} N(Rᵀ(μ_f − t), RᵀP_fR)` | [`naps_negative_info::FootprintProbability::swept_probability`], [`feature::to_frame`] |
//! | 6. normalise, ESS | `w ∝ exp(ln w)`, `ESS = 1/Σw²` | [`ParticleFilter::weights`], [`ParticleFilter::ess`] |
//! | 6. resample | systematic, one `u ~ U[0, 1)`, when `ESS < resample_below·N` | [`systematic_resample`] |
//!
//! ## The measurement proposal (FastSLAM 2.0), term by term
//!
//! With [`Proposal::Measurement`] steps 1–4 become (per particle; `m` a
//! measurement's sensor mount, `s = x ⊕ m`; [`proposal`]):
//!
//! | step | equation | function |
//! |---|---|---|
//! | 1. predict the pose | `x̂ = x ⊕ u`, `P = J Q Jᵀ`, `J = ∂(x ⊕ v)/∂v` (exact: `⊕` is linear in `v`) | [`proposal::motion_prior`] |
//! | 2. linearise at `μ` | `ν = z − h(μ ⊕ m, μ_f)`, `H_x = ∂h/∂s · ∂(μ ⊕ m)/∂x`, `Q_z = H_m Σ_f H_mᵀ + R` | `proposal::linearise` |
//! | 2. gate, associate | `d² = νᵀT⁻¹ν ≤ χ²₂(p)`, `T = H_x Σ H_xᵀ + Q_z`; the compatible feature of largest `N(ν; 0, T)` | [`ParticleFilter::proposal`] |
//! | 3. condition | `K = Σ H_xᵀ T⁻¹`, `μ ← μ + Kν`, `Σ ← (I−KH_x)Σ(I−KH_x)ᵀ + K Q_z Kᵀ` (= `(H_xᵀQ_z⁻¹H_x + Σ⁻¹)⁻¹`) | [`proposal::condition`] |
//! | 4. match weight | `ln N(ν; 0, T) = −ln 2π − ½ ln det T − ½ d²`, at the `(μ, Σ)` of step 3 before this match | [`proposal::condition`] |
//! | 4. new-feature weight | `ln p_new` as above, `S*` the nearest feature's `T` | [`ParticleFilter::proposal`] |
//! | 5. draw | `x = μ + L n`, `L Lᵀ = Σ` (after the last match) | [`proposal::sample`] |
//! | 6. features | update and create at the drawn `x`, as steps 2–3 above; then the NI factor at `x` | [`feature::update`], [`feature::initialise`] |
//!
//! Steps 2–4 run over the scan's measurements in order, `(μ, Σ)` starting at
//! `(x̂, P)` and conditioned on each match before the next is linearised.
//!
//! **The weight, derived.** The importance weight of a proposal is target
//! over proposal. For one step of particle `i` (previous pose `x'`, map
//! `M`), the target is `p(x | x', u) p(z | x, M)` and the proposal is
//! `π(x) ≈ p(x | x', u, z, M)`, so
//! `w = p(x | x', u) p(z | x, M) / p(x | x', u, z, M) = p(z | x', u, M)`:
//! the *predictive* density of the scan, which does not depend on the drawn
//! `x` (Montemerlo et al. 2003, eq. 16; Probabilistic Robotics, eq. 13.49).
//! Linearised, each term is Gaussian:
//! `p(z_j | x, M) ≈ N(z_j; ẑ_j + H_x(x − μ), Q_z)` (the feature marginalised
//! with the pose known — `Q_z` is the FastSLAM 1.0 `S`), and `x ~ N(μ, Σ)`,
//! so `p(z_j | ·) = ∫ N(z_j; ẑ_j + H_x(x − μ), Q_z) N(x; μ, Σ) dx = N(z_j; ẑ_j,
//! H_x Σ H_xᵀ + Q_z)`: pose term `H_x Σ H_xᵀ`, map term `H_m Σ_f H_mᵀ`, noise
//! `R`. Several matches: by the chain rule `p(z_1 … z_k | ·) = Π_j p(z_j |
//! z_1 … z_{j−1}, ·)`, and conditioning on `z_1 … z_{j−1}` is exactly steps
//! 2–3, so factor `j` is evaluated at the proposal conditioned on the matches
//! before it — at the predicted pose `(x̂, P)` for the first. (The product
//! of `N(z_j; ẑ_j(x̂), H_x P H_xᵀ + Q_z)` all at the predicted pose would
//! count the pose uncertainty once per match; for a linear-Gaussian model
//! the chain is the joint `N(z; ẑ, H_x P H_xᵀ + diag(Q_z))` exactly,
//! `tests/it/proposal.rs`.) New features and the NI factor enter as for the
//! motion proposal; the NI factor is evaluated at the drawn pose.
//!
//! `R` may grow with range ([`MeasurementNoise`]): at the distance from the
//! sensor to the feature's mean for a prediction, at the measured range for
//! a new feature — as the baselines and the tree do.
//!
//! ## Choices
//!
//! * **\[choice\] the new-feature likelihood.** A measurement that matches
//!   nothing adds `ln p_new`, the density `N(ν; 0, S*)` *on the gate's
//!   boundary* `d² = χ²₂(p)`, where `S*` is the innovation covariance of the
//!   measurement against its nearest feature (least `d²`, among those not
//!   taken; `R` at the measured range if no feature can be predicted):
//!   "a new feature is as likely as the least likely accepted match". A
//!   constant `p_new` (FastSLAM's `p₀`) would have to be tuned to the map's
//!   uncertainty; this one scales with it, and an accepted match is never
//!   less likely than a new feature against the same `S`. (Across particles
//!   it is not a bound: a particle whose nearest feature is tight can pay
//!   less for a new feature than another pays for a loose match.)
//! * **\[choice\] association by likelihood.** Among the compatible features
//!   the one of largest `N(ν; 0, S)` (the ML association of FastSLAM), not of
//!   least `d²` (the baselines' nearest neighbour); ties go to the lowest
//!   index. The gate is the baselines' (`≤ χ²₂(p)`, distinct features,
//!   greedy in measurement order); new features are made after the
//!   association, so no measurement matches a feature created in its own
//!   step.
//! * **\[choice\] the miss term is floored** at `ln(f64::MIN_POSITIVE)` through
//!   [`naps_negative_info::ln_miss`]: a miss the particle deems impossible
//!   (`v̂ = P_f = 1`) costs about −708 rather than `−∞`, so a step in which
//!   every particle makes such a miss still ranks them.
//! * **\[choice\] only the a-priori features** carry negative information:
//!   they are what the comparison with the tree is about (its `C_neg` runs
//!   over the map it was given), and a feature a particle created itself
//!   may be a duplicate or a false alarm whose visibility nothing tells.
//! * **\[choice\] matches are reported by the particle's feature index**:
//!   below [`ParticleFilter::n_prior`] the a-priori map's, above it the
//!   particle's own features in creation order.
//! * **\[choice\] the default proposal is the motion model** (FastSLAM 1.0):
//!   when `Q` is wide against `R`, many particles miss the gate each step
//!   and pay `p_new`, and the filter leans on resampling; a particle that
//!   explains an a-priori feature by a feature of its own can then live on
//!   by matching it — which is what the explicit negative information
//!   punishes (`tests/it/mission.rs` counts it). [`Proposal::Measurement`] is
//!   the standard answer (FastSLAM 2.0, above).
//! * **\[choice\] the measurement proposal associates by maximum likelihood**
//!   per particle and measurement, greedily in measurement order, at the
//!   proposal conditioned on the matches before (FastSLAM 2.0's ML
//!   association; not sampled): gate and likelihood use `T`, which includes
//!   the pose's uncertainty, so a particle off the measured pose still
//!   matches and is moved onto it instead of paying `p_new`.
//! * **\[choice\] the measurement proposal relinearises** `h` at the
//!   conditioned mean before each further match (an iterated sequential
//!   update), and uses the Kalman form, which needs no `P⁻¹` (a zero odometry
//!   variance makes `P` singular; the proposal is then `x̂` itself and the
//!   filter is the motion proposal's, bit for bit).
//! * **\[choice\] only `Q`'s diagonal** is used (independent components, as the
//!   simulator draws them).
//!
//! ## The draws contract
//!
//! Every random number comes from the one `rand_pcg::Pcg64` given to
//! [`ParticleFilter::new`], through [`draw::uniform01`] and
//! [`draw::standard_normal`] (the formulas of `naps_scenario::rng`, two
//! `next_u64` per normal). In this order, and no other:
//!
//! 1. `new`: per particle in index order, three normals `n_x, n_y, n_θ`
//!    (also for a zero start covariance);
//! 2. each `step`: per particle in index order, three normals `n_x, n_y, n_θ`
//!    (also for a zero `Q`; the motion proposal scales them by `√Q_kk`, the
//!    measurement proposal maps them through `L`, `L Lᵀ = Σ`); then, if the
//!    step resamples, one uniform.
//!
//! Association, updates and the negative information draw nothing, and the
//! particles are processed sequentially, so the same inputs and seed give the
//! same bits. A step that fails leaves the generator (and everything else)
//! as it was. (`ParticleFilter::from_particles` draws nothing.)
//!
//! ## Errors, not panics
//!
//! Bad inputs (a particle count of 0, a probability outside (0, 1), a
//! non-finite or non-PSD `R`, start covariance or odometry variance,
//! non-finite measurements) are a [`ParticleError`] naming the field and
//! its value, and leave the filter unchanged. Numerical trouble stays inside
//! a particle: a feature that cannot be predicted (at the sensor, `S` not
//! positive definite) is not a candidate for association, a failed update
//! (or a new feature too far away to be represented, `G_z R G_zᵀ`
//! overflowing) makes that particle's weight 0 (`ln w = −∞`); only when every particle
//! is dead does the step fail, with [`ParticleError::Extinct`]. The
//! accessors [`ParticleFilter::robot`] and
//! [`ParticleFilter::matched_at_last_step`] index like a slice (their checked
//! form is [`ParticleFilter::particle`]).
#![cfg_attr(docsrs, feature(doc_cfg))]

mod config;
pub mod draw;
pub mod feature;
mod filter;
pub mod proposal;
mod resample;
mod scan;

pub use config::{DEFAULT_RESAMPLE_BELOW, MeasurementNoise, NegativeInfo, ParticleConfig, Proposal};
pub use feature::FeaturePrediction;
pub use filter::{Particle, ParticleFilter, ParticleStepReport};
pub use proposal::{PoseGaussian, Proposed};
pub use resample::{effective_sample_size, systematic_resample};
pub use scan::ParticleScan;

/// What can go wrong here; every variant carries the values that caused it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParticleError {
    /// A geometric computation failed (a feature at the sensor, an invalid Gaussian).
    #[error(transparent)]
    Geometry(#[from] naps_geometry::GeometryError),
    /// An input out of its range.
    #[error("{what} = {value}: {rule}")]
    Invalid {
        /// Which input (the configuration field's name).
        what: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// An input that must be finite is not.
    #[error("{what} is not finite: {value}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// Inputs of inconsistent sizes.
    #[error("{what}: {got} entries, expected {expected}")]
    Shape {
        /// Which input.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length it must have.
        expected: usize,
    },
    /// A 2×2 matrix that must be positive definite is not.
    #[error("{what} is not positive definite: {entries:?} (row-major)")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
        /// Its entries, row-major.
        entries: [f64; 4],
    },
    /// A covariance that must be symmetric positive semi-definite is not.
    #[error("{what} is not symmetric positive semi-definite: {entries:?} (row-major)")]
    NotPositiveSemiDefinite {
        /// Which matrix.
        what: &'static str,
        /// Its entries, row-major.
        entries: Vec<f64>,
    },
    /// Every particle's weight is zero (each failed, or mispredicted beyond
    /// floating point); the filter is unchanged.
    #[error("all {particles} particles have zero weight")]
    Extinct {
        /// The number of particles.
        particles: usize,
    },
}

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
