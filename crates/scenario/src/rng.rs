//! The determinism contract: one random stream per (master seed, mission, purpose).
//!
//! Every random number NAPS draws comes from a [`rand_pcg::Pcg64`]
//! (PCG XSL RR 128/64, `rand_pcg` 0.10) obtained from [`MissionSeed::stream`]
//! (or [`MissionSeed::substream`]) for one [`Purpose`]. The state and stream
//! (increment) of that generator are derived from the triple
//! `(master, mission, purpose)` by the SplitMix64 chain below, so
//!
//! * a mission's randomness does not depend on which other missions ran, in
//!   which order, on how many threads, or how the work was sharded;
//! * drawing more (or fewer) numbers for one purpose — say the map of a
//!   world with more features — never shifts another purpose's numbers: the
//!   odometry noise of mission 7 is the same whether or not clutter is on;
//! * POS and NAPS runs of the same mission see the same world, start, noise
//!   and detections (paired comparisons, the thesis' §4.2–4.3, docs/RESULTS.md).
//!
//! ## Stream derivation
//!
//! With `SM(s)` the SplitMix64 output function applied to the state `s`
//! after one increment (`s ← s + 0x9E3779B97F4A7C15`, then
//! `z = (s ⊕ s≫30)·0xBF58476D1CE4E5B9`, `z = (z ⊕ z≫27)·0x94D049BB133111EB`,
//! `z ⊕ z≫31`, all arithmetic modulo 2⁶⁴):
//!
//! ```text
//! a = SM(master)
//! b = SM(a ⊕ mission)
//! c = SM(b ⊕ purpose.code())
//! k = SM(c ⊕ sub)                       (sub = 0 for MissionSeed::stream)
//! then four successive SplitMix64 outputs from the state k:
//!   w₁, w₂, w₃, w₄
//! Pcg64::new(state = w₁·2⁶⁴ + w₂, stream = w₃·2⁶⁴ + w₄)
//! ```
//!
//! ## Our own transforms
//!
//! [`uniform01`], [`standard_normal`], [`poisson`] and [`uniform_index`] are
//! written here, not taken from `rand`'s distributions, so that their values
//! are under this project's control: a `rand` upgrade that changes a sampling
//! algorithm cannot change a result. They use only `next_u64`, IEEE
//! arithmetic and `f64::{ln, sqrt, cos, exp}`; `sqrt` is exactly rounded, the
//! others come from the platform's math library, so bit-for-bit equality
//! across platforms holds where those agree (they do on x86-64 and aarch64
//! Linux with the Rust standard library).

use rand::Rng;
use rand_pcg::Pcg64;

/// What a random stream is used for. The codes are part of the determinism
/// contract: they are never renumbered, and a new purpose gets a new code.
#[repr(u64)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Purpose {
    /// Code 1: the displacement directions of the a-priori map nodes (`D_offset`, docs/MODEL.md).
    Map = 1,
    /// Code 2: the true feature positions around their a-priori means (docs/MODEL.md).
    Features = 2,
    /// Code 3: the choice of the target feature (docs/MODEL.md).
    Target = 3,
    /// Code 4: the true start pose around the nominal start (docs/MODEL.md).
    Start = 4,
    /// Code 5: the odometry noise `w ~ N(0, Q)` of every step (docs/MODEL.md).
    Odometry = 5,
    /// Code 6: the Bernoulli detection draws with probability `v` (docs/MODEL.md).
    Detection = 6,
    /// Code 7: the range and bearing noise of every measurement (docs/MODEL.md).
    MeasurementNoise = 7,
    /// Code 8: the number and positions of clutter detections (docs/MODEL.md).
    Clutter = 8,
    /// Code 9: any randomness of the hypothesis tree (tie-breaking, sampling).
    Branching = 9,
    /// Code 10: the particle filter's draws (initial particles, motion
    /// samples, resampling), in the order `naps-particle` documents.
    Particles = 10,
    /// Code 11: the ingress heading of a mission, one of eight (`mission.ingress = "compass8"`, docs/MODEL.md).
    Ingress = 11,
    /// Code 12: the approach bearing of a mission, one of eight (`mission.approach = "compass8"`, docs/MODEL.md).
    Approach = 12,
}

impl Purpose {
    /// Every purpose, in code order.
    pub const ALL: [Purpose; 12] = [
        Purpose::Map,
        Purpose::Features,
        Purpose::Target,
        Purpose::Start,
        Purpose::Odometry,
        Purpose::Detection,
        Purpose::MeasurementNoise,
        Purpose::Clutter,
        Purpose::Branching,
        Purpose::Particles,
        Purpose::Ingress,
        Purpose::Approach,
    ];

    /// The stable numeric code that enters the stream derivation.
    #[inline]
    pub const fn code(self) -> u64 {
        self as u64
    }

    /// A lower-case name, for logs and manifests.
    pub const fn name(self) -> &'static str {
        match self {
            Purpose::Map => "map",
            Purpose::Features => "features",
            Purpose::Target => "target",
            Purpose::Start => "start",
            Purpose::Odometry => "odometry",
            Purpose::Detection => "detection",
            Purpose::MeasurementNoise => "measurement_noise",
            Purpose::Clutter => "clutter",
            Purpose::Branching => "branching",
            Purpose::Particles => "particles",
            Purpose::Ingress => "ingress",
            Purpose::Approach => "approach",
        }
    }
}

/// The seed of one mission: the experiment's master seed and the mission's
/// index within it. Everything random about the mission follows from these two.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct MissionSeed {
    /// The master seed of the experiment (`naps world --seed`).
    pub master: u64,
    /// The index of the mission within the experiment (`naps world --mission`).
    pub mission: u64,
}

/// SplitMix64's golden-ratio increment.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// One SplitMix64 step: advances `state` and returns the mixed output.
#[inline]
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(GOLDEN);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// `SM(s)`: the first SplitMix64 output from state `s`.
#[inline]
fn sm(mut s: u64) -> u64 {
    splitmix64(&mut s)
}

impl MissionSeed {
    /// A seed from its master seed and mission index.
    #[inline]
    pub const fn new(master: u64, mission: u64) -> Self {
        Self { master, mission }
    }

    /// The generator for `purpose` (the sub-stream 0 of [`MissionSeed::substream`]).
    #[inline]
    pub fn stream(&self, purpose: Purpose) -> Pcg64 {
        self.substream(purpose, 0)
    }

    /// The generator for the `sub`-th independent stream of `purpose`, for a
    /// user that needs several (e.g. one per hypothesis). `substream(p, 0)`
    /// is `stream(p)`. The derivation is in the module docs.
    pub fn substream(&self, purpose: Purpose, sub: u64) -> Pcg64 {
        let a = sm(self.master);
        let b = sm(a ^ self.mission);
        let c = sm(b ^ purpose.code());
        let mut k = sm(c ^ sub);
        let w1 = splitmix64(&mut k);
        let w2 = splitmix64(&mut k);
        let w3 = splitmix64(&mut k);
        let w4 = splitmix64(&mut k);
        let state = (u128::from(w1) << 64) | u128::from(w2);
        let stream = (u128::from(w3) << 64) | u128::from(w4);
        Pcg64::new(state, stream)
    }
}

/// A uniform draw from `[0, 1)`: the top 53 bits of one `next_u64`, times 2⁻⁵³.
#[inline]
pub fn uniform01(rng: &mut impl Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniform index in `0..n` by the multiply-shift map `⌊x·n / 2⁶⁴⌋` of one
/// `next_u64` `x` (bias below `n / 2⁶⁴`, irrelevant for the sizes used here).
/// Returns 0 for `n = 0`.
#[inline]
pub fn uniform_index(rng: &mut impl Rng, n: usize) -> usize {
    let x = u128::from(rng.next_u64());
    ((x * n as u128) >> 64) as usize
}

/// A standard normal draw by the Box–Muller transform: two uniforms
/// `u₁ ∈ (0, 1]` (as `1 − uniform01`) and `u₂ ∈ [0, 1)`, then
/// `√(−2 ln u₁)·cos(2π u₂)`. Each call consumes exactly two `next_u64` and
/// returns one normal; the pair's sine partner is discarded, so that the
/// function keeps no state and a stream's `k`-th normal is always made of its
/// `(2k−1)`-th and `2k`-th words.
#[inline]
pub fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1 = 1.0 - uniform01(rng);
    let u2 = uniform01(rng);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Largest mean drawn in one piece by Knuth's method in [`poisson`].
const POISSON_CHUNK: f64 = 16.0;

/// A Poisson draw with the given mean.
///
/// Knuth's multiplication method: count uniforms until their running product
/// falls to `e^{−mean}`. A mean above 16 is split into chunks of at most 16
/// whose draws are summed (a sum of independent Poisson variables is Poisson
/// with the summed mean), which keeps `e^{−chunk}` far from underflow; the
/// cost is about `mean + chunks` uniforms. A mean that is not finite and
/// positive gives 0; the count saturates at `u32::MAX`.
pub fn poisson(rng: &mut impl Rng, mean: f64) -> u32 {
    if !(mean > 0.0 && mean.is_finite()) {
        return 0;
    }
    let mut remaining = mean;
    let mut total: u32 = 0;
    while remaining > 0.0 {
        let chunk = remaining.min(POISSON_CHUNK);
        remaining -= chunk;
        let limit = (-chunk).exp();
        let mut product = uniform01(rng);
        while product > limit {
            total = total.saturating_add(1);
            product *= uniform01(rng);
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed() -> MissionSeed {
        MissionSeed::new(1, 0)
    }

    #[test]
    fn purpose_codes_are_pinned() {
        let codes: Vec<u64> = Purpose::ALL.iter().map(|p| p.code()).collect();
        assert_eq!(codes, vec![1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]);
    }

    #[test]
    fn first_outputs_are_pinned() {
        // Golden values of the determinism contract (master 1, mission 0).
        let mut r = seed().stream(Purpose::Map);
        let u: Vec<f64> = (0..3).map(|_| uniform01(&mut r)).collect();
        let mut r = seed().stream(Purpose::Features);
        let n: Vec<f64> = (0..3).map(|_| standard_normal(&mut r)).collect();
        let mut r = seed().stream(Purpose::Odometry);
        let w = r.next_u64();
        let expect_u = [GOLDEN_U[0], GOLDEN_U[1], GOLDEN_U[2]];
        let expect_n = [GOLDEN_N[0], GOLDEN_N[1], GOLDEN_N[2]];
        for (a, b) in u.iter().zip(expect_u) {
            assert!((a - b).abs() <= 1e-15, "{a} vs {b}");
        }
        for (a, b) in n.iter().zip(expect_n) {
            assert!((a - b).abs() <= 1e-12, "{a} vs {b}");
        }
        assert_eq!(w, GOLDEN_W);
    }

    const GOLDEN_U: [f64; 3] = [0.2531965783150074, 0.813571124884376, 0.5161991607467307];
    const GOLDEN_N: [f64; 3] = [-0.5214490819728351, -0.9716647692447699, 0.26470172046666696];
    const GOLDEN_W: u64 = 13117548763243227043;

    #[test]
    fn streams_differ_by_purpose_mission_master_and_sub() {
        let first = |s: MissionSeed, p: Purpose, sub: u64| s.substream(p, sub).next_u64();
        let base = first(seed(), Purpose::Map, 0);
        assert_eq!(base, seed().stream(Purpose::Map).next_u64());
        assert_ne!(base, first(seed(), Purpose::Features, 0));
        assert_ne!(base, first(MissionSeed::new(1, 1), Purpose::Map, 0));
        assert_ne!(base, first(MissionSeed::new(2, 0), Purpose::Map, 0));
        assert_ne!(base, first(seed(), Purpose::Map, 1));
        let mut all: Vec<u64> = Purpose::ALL.iter().map(|&p| first(seed(), p, 0)).collect();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), Purpose::ALL.len());
    }

    #[test]
    fn draws_from_one_purpose_do_not_move_another() {
        let s = MissionSeed::new(42, 7);
        let mut map = s.stream(Purpose::Map);
        for _ in 0..1000 {
            uniform01(&mut map);
        }
        let mut odo_a = s.stream(Purpose::Odometry);
        let a: Vec<u64> = (0..5).map(|_| odo_a.next_u64()).collect();
        let mut odo_b = MissionSeed::new(42, 7).stream(Purpose::Odometry);
        let b: Vec<u64> = (0..5).map(|_| odo_b.next_u64()).collect();
        assert_eq!(a, b);
    }

    #[test]
    fn uniform01_is_in_unit_interval_and_uniform() {
        let mut r = seed().stream(Purpose::Branching);
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let u = uniform01(&mut r);
            assert!((0.0..1.0).contains(&u));
            sum += u;
        }
        // Mean 1/2, standard error √(1/12 / n) ≈ 9.1e-4; allow 5 standard errors.
        let se = (1.0 / 12.0 / n as f64).sqrt();
        assert!((sum / n as f64 - 0.5).abs() < 5.0 * se);
    }

    #[test]
    fn standard_normal_has_zero_mean_and_unit_variance() {
        let mut r = seed().stream(Purpose::MeasurementNoise);
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut r)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
        // Standard error of the mean: 1/√n ≈ 3.2e-3. Of the variance: √(2/n) ≈ 4.5e-3
        // (the fourth moment of a normal is 3). Allow 5 standard errors each.
        assert!(mean.abs() < 5.0 / (n as f64).sqrt(), "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * (2.0 / n as f64).sqrt(), "variance {var}");
        // The tails are there: P(|x| > 3) ≈ 0.0027, so ≈ 270 of 100k.
        let tail = xs.iter().filter(|x| x.abs() > 3.0).count();
        assert!((150..400).contains(&tail), "tail count {tail}");
        assert!(xs.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn poisson_has_the_right_mean_and_variance() {
        for mean in [0.5, 3.0, 40.0] {
            let mut r = seed().stream(Purpose::Clutter);
            let n = 20_000;
            let ks: Vec<f64> = (0..n).map(|_| f64::from(poisson(&mut r, mean))).collect();
            let m = ks.iter().sum::<f64>() / n as f64;
            let v = ks.iter().map(|k| (k - m) * (k - m)).sum::<f64>() / (n - 1) as f64;
            // Standard error of the mean √(mean/n); allow 5 of them. The variance
            // equals the mean for a Poisson variable; allow 10 %.
            assert!((m - mean).abs() < 5.0 * (mean / n as f64).sqrt(), "mean {m} for {mean}");
            assert!((v / mean - 1.0).abs() < 0.1, "variance {v} for {mean}");
        }
    }

    #[test]
    fn poisson_degenerate_means_give_zero() {
        let mut r = seed().stream(Purpose::Clutter);
        assert_eq!(poisson(&mut r, 0.0), 0);
        assert_eq!(poisson(&mut r, -1.0), 0);
        assert_eq!(poisson(&mut r, f64::NAN), 0);
        assert_eq!(poisson(&mut r, f64::INFINITY), 0);
    }

    #[test]
    fn uniform_index_covers_the_range() {
        let mut r = seed().stream(Purpose::Target);
        let mut counts = [0usize; 16];
        for _ in 0..16_000 {
            counts[uniform_index(&mut r, 16)] += 1;
        }
        // Each count ~ Binomial(16000, 1/16): mean 1000, sd ≈ 30.6; allow 5 sd.
        assert!(counts.iter().all(|&c| (847..1153).contains(&c)), "{counts:?}");
        assert_eq!(uniform_index(&mut r, 0), 0);
    }
}
