//! # naps-baselines — the estimators a user would pick instead of the tree
//!
//! The hypothesis tree keeps every gated association of a scan and lets the
//! scores decide later. The classical alternative commits to one association
//! per scan and runs one EKF: a *single-hypothesis* filter. This crate holds
//! the two standard ones, on the same EKF (`naps-ekf`) and the same gates as
//! the tree, so that comparing them with the tree isolates the association
//! strategy and nothing else.
//!
//! ## The gates (as the tree's)
//!
//! Measurement `j` against feature `f`: `ν_jf = z_j − ẑ_jf` (bearing
//! wrapped), `S_jf = H_jf P H_jfᵀ + R`, `d²_jf = ν_jfᵀS_jf⁻¹ν_jf`; the pair is
//! *individually compatible* when `d²_jf ≤ χ²₂(p)`. A set of `k` pairings is
//! tested on its stacked innovation `ν = [ν_{j_a f_a}]` with
//! `S_J = H_J P H_Jᵀ + R_J` (off-diagonal blocks from the shared robot and
//! map uncertainty): `νᵀS_J⁻¹ν ≤ χ²_{2k}(p)`, *joint compatibility*. `R`
//! may grow with range as the tree's does ([`MeasurementNoise`]: at the
//! feature's predicted distance from the sensor for gating, at the measured
//! range for a new feature).
//!
//! ## The math, term by term
//!
//! | step | equation | function |
//! |---|---|---|
//! | gates | `χ²₂(p)`, `χ²_{2k}(p)`, `k = 1 … min(m, n)` | [`Gates::new`] |
//! | predictions of a scan (each sensor mount) | `ẑ_jf = h(x_r ⊕ mount_j, f)`, `H_jf`, `S_jf` | [`StatePrediction::new`] → `SlamState::predict_measurement_mounted` |
//! | individual statistic | `d²_jf = ν_jfᵀS_jf⁻¹ν_jf` | [`Innovations::individual_sq`] |
//! | individual compatibility table | `d²_jf ≤ χ²₂(p)`, candidates of `j` by feature index | [`Compatibility::new`] |
//! | joint statistic | `νᵀS_J⁻¹ν` | [`Innovations::joint_sq`] → `SlamState::joint_innovation_from` |
//! | nearest neighbour | `f_j = argmin_{f compatible, not taken} d²_jf`, in scan order | [`nearest_neighbour`] |
//! | JCBB | `argmax_H #pairings(H)` over jointly compatible `H` | [`jcbb`] |
//! | the update's joint innovation | `ν`, `S_J` of the chosen pairings | [`StatePrediction::joint_innovation`] |
//! | the filter step | predict; associate; Joseph update; augment the stars | [`Baseline::step`] |
//!
//! The same gates can also be fed predictions given directly as `h` and
//! `HPHᵀ` ([`MatrixPrediction`], `[S_J]_ab = [HPHᵀ]_{f_a f_b} + δ_ab R_{j_a}`),
//! the form the reference implementation takes; `nearest_neighbour` and
//! `jcbb` see only a [`Compatibility`] and do not know which.
//!
//! ## Nearest neighbour (NN)
//!
//! Measurement by measurement, in scan order, NN takes the individually
//! compatible feature of least `d²_jf` that no earlier measurement took (of
//! equal distances, the lowest index), and otherwise declares a new feature.
//! It never tests the pairings jointly: two pairings that are each plausible
//! but not together (both innovations pulling the shared robot pose apart)
//! are accepted — the failure JCBB was invented for. So NN can pair *more*
//! measurements than JCBB; but when NN's assignment is jointly compatible
//! (in the sense below), JCBB pairs at least as many.
//!
//! ## Joint Compatibility Branch and Bound (JCBB)
//!
//! Neira & Tardós, *Data association in stochastic mapping using the joint
//! compatibility test*, IEEE T-RA 17(6), 2001. The interpretation tree has
//! one level per measurement, in scan order; at level `j` the branches are
//! the individually compatible features not yet taken, by index, then the
//! star (`j` is a new feature). A branch is entered only if the pairings so
//! far plus `(j, f)` pass the joint gate `χ²_{2k}(p)`. The search keeps the
//! hypothesis with the most pairings.
//!
//! The space searched is therefore: assignments of *distinct* features,
//! every pairing individually compatible, and *every prefix* of the pairings
//! (in scan order) jointly compatible. Since `d²` grows by less than the gate
//! does from `2k − 2` to `2k` degrees of freedom, an assignment can pass the
//! joint gate while a prefix of it does not; JCBB does not reach it (nor does
//! the reference). The tree's associator gates the full assignment only, so
//! its set of assignments is not exactly JCBB's (`tests/it/properties.rs` pins a
//! case).
//!
//! **Bound.** A node at measurement `j` with `k` pairings can reach at most
//! `k + (measurements from j on that have a candidate)` pairings; a branch
//! that cannot beat the best so far is cut — the standard bound, counting
//! only the measurements left that have a candidate (as the reference's does;
//! tighter than counting all, and as exact). Under [`TieBreak::FirstFound`]
//! "beat" means strictly more pairings, so the bound never changes the
//! answer; under [`TieBreak::SmallestDistance`] an equal count is still
//! explored.
//!
//! **Ties.** Many hypotheses can share the largest count.
//! [`TieBreak::FirstFound`] (the default) keeps the first in depth-first
//! order, as the reference does (it replaces its best only on strictly more
//! pairings); [`TieBreak::SmallestDistance`] keeps the one of least joint
//! `νᵀS_J⁻¹ν`, the first of equal distances.
//!
//! **Cost.** Each extension recomputes `S_J` and its Cholesky factor
//! (`O(k³)`, `k ≤ min(m, n)`), not Neira & Tardós' incremental update: a
//! scan's `k` is a handful. The interpretation tree is exponential in the
//! worst case; on an unambiguous scan the bound leaves one path of `m + 1`
//! nodes ([`SearchStats`] counts what a search did).
//!
//! ## Against the reference implementation
//!
//! `tests/it/golden.rs` replays `fixtures/jcbb/golden.csv`: random small
//! problems solved by the public MATLAB `JCBB.m` / `NN.m` of J. Neira and
//! J. Tardós (University of Zaragoza; `scripts/jcbb-golden/` says where to get
//! it and how to regenerate). Two documented differences: the reference does
//! not require distinct features (a feature may pair with two measurements,
//! and its NN pairs every measurement with its nearest feature, taken or
//! not); its gates are strict (`<`) where the tree's and these are `≤`. Of
//! the 300 cases, the reference's JCBB pairs distinct features in 270, and
//! ours is the same in all 270 (through `MatrixPrediction`, and through a
//! `SlamState` for the 197 of them that have a state); in the other 30 ours
//! pairs no more than the reference. NN is checked on all 300.
//!
//! ## Errors, not panics
//!
//! Bad inputs (a gate probability outside (0, 1), non-finite measurements,
//! inconsistent shapes) are a [`BaselineError`] carrying the values. A
//! prediction that fails numerically pairs with nothing
//! ([`Compatibility::individual_failures`] counts them), as in the tree.
//! [`Baseline::step`] leaves the state unchanged when it fails.
#![cfg_attr(docsrs, feature(doc_cfg))]

mod compatibility;
mod gates;
mod innovations;
mod jcbb;
mod nn;
mod small;
mod state;

pub use compatibility::Compatibility;
pub use gates::Gates;
pub use innovations::{Innovations, MatrixPrediction};
pub use jcbb::{JcbbConfig, JcbbOutcome, SearchStats, TieBreak, jcbb};
pub use nn::nearest_neighbour;
pub use state::{Association, Baseline, Measurement, MeasurementNoise, Method, StatePrediction, StepOutcome, Unpaired};

/// What can go wrong here; every variant carries the values that caused it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BaselineError {
    /// A geometric computation failed (e.g. a gate probability outside (0, 1)).
    #[error(transparent)]
    Geometry(#[from] naps_geometry::GeometryError),
    /// An EKF operation failed.
    #[error(transparent)]
    Ekf(#[from] naps_ekf::EkfError),
    /// An input out of its range.
    #[error("{what} = {value}: {rule}")]
    Invalid {
        /// Which input.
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
    /// A measurement or feature index beyond the scan or the map.
    #[error(
        "pairing (measurement {measurement}, feature {feature}) out of range: {measurements} measurements, {features} features"
    )]
    OutOfRange {
        /// The measurement index.
        measurement: usize,
        /// The feature index.
        feature: usize,
        /// Measurements in the scan.
        measurements: usize,
        /// Features in the map.
        features: usize,
    },
    /// A measurement or a feature in two pairings of one set.
    #[error("{what} {index} is in two pairings")]
    Duplicate {
        /// "measurement" or "feature".
        what: &'static str,
        /// Its index.
        index: usize,
    },
    /// A matrix that must be positive definite is not.
    #[error("{what} is not positive definite (pivot {pivot} = {value:e} at dimension {dim})")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
        /// The failing pivot.
        pivot: usize,
        /// Its value.
        value: f64,
        /// The matrix' dimension.
        dim: usize,
    },
}

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
