//! The two random transforms the filter uses, copied from
//! `naps_scenario::rng` (the project's draws contract) so that this crate
//! does not depend on the scenario crate: the same formulas, hence the same
//! numbers from the same stream. Only `next_u64`, IEEE arithmetic and
//! `f64::{ln, sqrt, cos}` enter, so a `rand` upgrade cannot change a value.

use rand::Rng;

/// A uniform draw in `[0, 1)` from the top 53 bits of one `next_u64`.
#[inline]
pub fn uniform01(rng: &mut impl Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal draw by Box–Muller: `u₁ = 1 − uniform01 ∈ (0, 1]`,
/// `u₂ = uniform01 ∈ [0, 1)`, `√(−2 ln u₁)·cos(2π u₂)`. Exactly two
/// `next_u64` per call; the sine partner is discarded.
#[inline]
pub fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1 = 1.0 - uniform01(rng);
    let u2 = uniform01(rng);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
