//! Visibility estimates and the per-feature miss term [thesis (3.13)–(3.15)].
//!
//! The Monte Carlo heuristic tracks each feature's visibility, per
//! hypothesis, by the first-order IIR filter (3.15)
//!
//! ```text
//! v̂_t = a·y_t + (1 − a)·v̂_{t−1},      v̂_0 = v_ap,      y_t = 1 if h matched f at t, else 0
//! ```
//!
//! updated whenever `f` is predicted in view. With a constant input `y` it
//! converges geometrically, `v̂_t − y = (1 − a)ᵗ·(v_ap − y)`. `a = 0.1` in the
//! thesis; `a = 0` freezes the a-priori guess and `a = 1` trusts the last scan.
//!
//! The miss term of one feature is `ln(1 − v̂·P)` (3.13)–(3.14). When both
//! `v̂` and `P` are 1 the miss is impossible under the hypothesis and the
//! logarithm is `−∞`; [`ln_miss`] floors `1 − v̂·P` at a configured `floor`
//! so that one impossible miss costs `ln(floor)` instead of erasing the
//! hypothesis' score (which would make every such hypothesis tie at `−∞`).

use crate::NiError;

/// The IIR visibility filter (3.15) with gain `a`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VisibilityFilter {
    /// The gain `a ∈ [0, 1]`. Set through [`VisibilityFilter::new`]; a value
    /// set directly outside `[0, 1]` is clamped on use (NaN as 0).
    pub gain: f64,
}

impl VisibilityFilter {
    /// A filter with gain `gain` (0.1 in the thesis).
    ///
    /// # Errors
    /// [`NiError::OutOfRange`] unless `0 ≤ gain ≤ 1`.
    pub fn new(gain: f64) -> Result<Self, NiError> {
        if !(0.0..=1.0).contains(&gain) {
            return Err(NiError::OutOfRange {
                what: "visibility filter gain",
                value: gain,
                rule: "must be within [0, 1]",
            });
        }
        Ok(Self { gain })
    }

    /// The filter's starting value: the a-priori visibility `v_ap`, clamped
    /// to `[0, 1]` (NaN as 0).
    #[inline]
    pub fn start(&self, prior_visibility: f64) -> f64 {
        clamp_unit(prior_visibility)
    }

    /// One step: `a·y + (1 − a)·v` with `y = 1` if `detected`, else 0. The
    /// result stays in `[0, 1]` (the input `v` is clamped first).
    #[inline]
    pub fn update(&self, v: f64, detected: bool) -> f64 {
        let a = clamp_unit(self.gain);
        let y = if detected { 1.0 } else { 0.0 };
        clamp_unit(a * y + (1.0 - a) * clamp_unit(v))
    }

    /// The `v` that [`VisibilityFilter::update`] turned into `after`:
    /// `(after − a·y)/(1 − a)`, clamped to `[0, 1]`; `None` for `a = 1`, whose
    /// update keeps nothing of `v`.
    #[inline]
    pub fn before_update(&self, after: f64, detected: bool) -> Option<f64> {
        let kept = 1.0 - clamp_unit(self.gain);
        if kept == 0.0 {
            return None;
        }
        let y = if detected { clamp_unit(self.gain) } else { 0.0 };
        Some(clamp_unit((after - y) / kept))
    }
}

/// The two-state ("bursty") visibility: `v̂` is `after_detection` after a
/// frame that detected the feature, `after_miss` after one that missed it,
/// and `start` before the first.
///
/// ## Intended use: the Gilbert model of bursty misses
///
/// A camera's misses come in bursts (occlusion, motion blur, a bad exposure):
/// with `P(d∣d₋)` and `P(d∣m₋)` the probabilities of a detection after a
/// detection and after a miss (the `burst` line of
/// `fixtures/mrclam/dataset6-profile.toml`: 0.584 and 0.202), a two-state
/// Markov chain (Gilbert's channel) describes the detections of one feature.
/// The thesis' NI term `ln(1 − v̂·P)` expresses it exactly when the detection
/// table holds `P_D` *after a detection*, `P_D(r, b)·P(d∣d₋)/P(d)` — then
///
/// ```text
/// v̂ = 1                    after a detection   (the table is P(d | d₋))
/// v̂ = P(d∣m₋)/P(d∣d₋)      after a miss
/// v̂ = P(d)/P(d∣d₋)         at the start (no frame yet: the marginal rate)
/// ```
///
/// with `P(d) = P(d∣m₋)/(1 − P(d∣d₋) + P(d∣m₋))` the chain's stationary rate
/// ([`TwoStateVisibility::from_markov`]). This assumes the burst ratios are
/// the same in every cell; a cell whose scaled value would exceed 1 breaks
/// that assumption (with the profile's numbers the scale is 1.79, so cells
/// above `P_D` = 0.56 do), and [`crate::DetectionTable::new`] refuses it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoStateVisibility {
    /// `v̂` after a detection, in `[0, 1]`.
    pub after_detection: f64,
    /// `v̂` after a miss, in `[0, 1]`.
    pub after_miss: f64,
    /// `v̂` before the first frame, in `[0, 1]`.
    pub start: f64,
}

impl TwoStateVisibility {
    /// The model with the three visibilities. Fields set directly outside
    /// `[0, 1]` are clamped on use (NaN as 0).
    ///
    /// # Errors
    /// [`NiError::OutOfRange`] naming the field unless each is within `[0, 1]`.
    pub fn new(after_detection: f64, after_miss: f64, start: f64) -> Result<Self, NiError> {
        for (what, value) in [
            ("two-state visibility after_detection", after_detection),
            ("two-state visibility after_miss", after_miss),
            ("two-state visibility start", start),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(NiError::OutOfRange { what, value, rule: "must be within [0, 1]" });
            }
        }
        Ok(Self { after_detection, after_miss, start })
    }

    /// The Gilbert model of the type docs from `P(d∣d₋)` and `P(d∣m₋)`:
    /// `v̂ = 1`, `P(d∣m₋)/P(d∣d₋)`, `P(d)/P(d∣d₋)` with `P(d)` the stationary rate.
    ///
    /// # Errors
    /// [`NiError::OutOfRange`] unless `0 < P(d∣m₋) ≤ P(d∣d₋) ≤ 1` (misses
    /// that are bursty, or at worst independent).
    pub fn from_markov(p_after_detection: f64, p_after_miss: f64) -> Result<Self, NiError> {
        if !(p_after_detection > 0.0 && p_after_detection <= 1.0) {
            return Err(NiError::OutOfRange {
                what: "P(detect | detected before)",
                value: p_after_detection,
                rule: "must be within (0, 1]",
            });
        }
        if !(p_after_miss > 0.0 && p_after_miss <= p_after_detection) {
            return Err(NiError::OutOfRange {
                what: "P(detect | missed before)",
                value: p_after_miss,
                rule: "must be within (0, P(detect | detected before)]",
            });
        }
        let stationary = p_after_miss / (1.0 - p_after_detection + p_after_miss);
        Self::new(1.0, p_after_miss / p_after_detection, (stationary / p_after_detection).min(1.0))
    }

    /// `v̂` after this frame: `after_detection` if `detected`, else
    /// `after_miss` (the previous `v` does not matter: the chain's state is
    /// the last frame).
    #[inline]
    pub fn update(&self, _v: f64, detected: bool) -> f64 {
        clamp_unit(if detected { self.after_detection } else { self.after_miss })
    }
}

/// How a feature's visibility `v̂` evolves over the frames (one per hypothesis and feature).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VisibilityModel {
    /// The thesis' IIR filter (3.15).
    Iir(VisibilityFilter),
    /// The two-state (bursty) model.
    TwoState(TwoStateVisibility),
}

impl VisibilityModel {
    /// `v̂` of a new feature: the IIR filter's `v_ap`; the two-state model's
    /// own `start` (`v_ap` is not used).
    #[inline]
    pub fn start(&self, prior_visibility: f64) -> f64 {
        match self {
            VisibilityModel::Iir(f) => f.start(prior_visibility),
            VisibilityModel::TwoState(t) => clamp_unit(t.start),
        }
    }

    /// One frame in which the feature was predicted in view.
    #[inline]
    pub fn update(&self, v: f64, detected: bool) -> f64 {
        match self {
            VisibilityModel::Iir(f) => f.update(v, detected),
            VisibilityModel::TwoState(t) => t.update(v, detected),
        }
    }

    /// The `v̂` before [`VisibilityModel::update`] made `after` of it, or
    /// `None` when the update forgets it: the IIR filter at gain 1, and the
    /// two-state model always (its `v̂` is the last frame's state, whatever
    /// came before).
    #[inline]
    pub fn before_update(&self, after: f64, detected: bool) -> Option<f64> {
        match self {
            VisibilityModel::Iir(f) => f.before_update(after, detected),
            VisibilityModel::TwoState(_) => None,
        }
    }
}

/// `ln(1 − v·p)` with `1 − v·p` floored at `floor`, so the score stays
/// finite; `v` (visibility) and `p` (footprint probability) are clamped to
/// `[0, 1]` (NaN as 0, i.e. no negative information), `floor` to
/// `[f64::MIN_POSITIVE, 1]` (NaN as `f64::MIN_POSITIVE`).
///
/// Evaluated as `ln_1p(−v·p)`, accurate for small `v·p`.
#[inline]
pub fn ln_miss(v: f64, p: f64, floor: f64) -> f64 {
    let floor = if floor.is_nan() { f64::MIN_POSITIVE } else { floor.clamp(f64::MIN_POSITIVE, 1.0) };
    let vp = clamp_unit(v) * clamp_unit(p);
    if 1.0 - vp >= floor { (-vp).ln_1p() } else { floor.ln() }
}

/// Clamp to `[0, 1]`, NaN to 0.
#[inline]
pub(crate) fn clamp_unit(x: f64) -> f64 {
    if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) }
}
