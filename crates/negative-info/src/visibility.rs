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
