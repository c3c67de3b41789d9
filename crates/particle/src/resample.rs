//! Systematic resampling and the effective sample size.

/// How far the points keep from the cumulative sums' integer crossings (see
/// [`systematic_resample`]).
const EDGE: f64 = 1e-9;

/// The parents chosen by systematic resampling of normalised weights `w`
/// (non-negative, summing to 1) with the single uniform `u ∈ [0, 1)`:
/// `N` points `(u + k)/N`, `k = 0 … N−1`, and particle `i` is the parent of
/// every point in `[C_{i−1}, C_i)`, `C_i = Σ_{a≤i} w_a`. Returns `N`
/// parent indices in ascending order.
///
/// Particle `i` gets `⌈N·C_i − u⌉ − ⌈N·C_{i−1} − u⌉` offspring, which is
/// `⌊N w_i⌋` or `⌈N w_i⌉` (exactly so for the computed `N·C_i`; the
/// cumulative sums round, so against `N·w_i` up to that rounding). The `C`
/// of the last particle of positive weight is set to 1, so the count is
/// always `N` whatever the rounding of the sum, and a particle of weight 0
/// never has offspring. A `u` outside `[0, 1)` (or NaN) is taken as 0;
/// weights that are negative or NaN count as 0; if none is positive, every
/// particle is its own parent.
///
/// \[choice\] `u` is first mapped onto `[10⁻⁹, 1 − 10⁻⁹)`: with equal (or
/// dyadic) weights `N·C_i` is an integer up to rounding, and `u = 0` would
/// put a point on it — and rounding to either side, giving one particle two
/// offspring and the next none. Keeping the points 10⁻⁹ away (far above the
/// sums' rounding, ~10⁻¹³ for thousands of particles) makes such weights
/// resample exactly; it biases the uniform by 10⁻⁹, far below any Monte
/// Carlo error.
pub fn systematic_resample(w: &[f64], u: f64) -> Vec<usize> {
    let n = w.len();
    let Some(last) = w.iter().rposition(|&x| x > 0.0) else {
        return (0..n).collect();
    };
    let u = if (0.0..1.0).contains(&u) { u } else { 0.0 };
    let u = EDGE + u * (1.0 - 2.0 * EDGE);
    let nf = n as f64;
    let mut parents = Vec::with_capacity(n);
    let mut cum = 0.0;
    // ⌈N·C_{i−1} − u⌉ for C_{−1} = 0 and u ∈ [0, 1) is 0.
    let mut before = 0usize;
    for (i, &wi) in w.iter().enumerate() {
        cum += if wi > 0.0 { wi } else { 0.0 };
        let scaled = if i >= last { nf } else { (nf * cum).min(nf) };
        let upto = ((scaled - u).ceil().max(0.0) as usize).min(n);
        for _ in before..upto {
            parents.push(i);
        }
        before = before.max(upto);
    }
    parents
}

/// The effective sample size `1 / Σ w_i²` of normalised weights (0 for none).
pub fn effective_sample_size(w: &[f64]) -> f64 {
    let s: f64 = w.iter().map(|x| x * x).sum();
    if s > 0.0 { 1.0 / s } else { 0.0 }
}
