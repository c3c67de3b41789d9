//! Statistics of Bernoulli trials: proportions, paired differences, McNemar.
//!
//! A mission is a Bernoulli trial. With `k` successes in `n` missions:
//!
//! | quantity | formula | function |
//! |---|---|---|
//! | rate | `p̂ = k/n` | [`Proportion::rate`] |
//! | standard error | `√(p̂(1−p̂)/n)` | [`Proportion::standard_error`] |
//! | Wilson interval | `(p̂ + z²/2n ± z·√(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n)` | [`Proportion::wilson`] |
//!
//! Series run on the *same* worlds, so two scorers A and B are compared
//! mission by mission. With `b` = missions A won and B lost, `c` = the
//! reverse:
//!
//! | quantity | formula | function |
//! |---|---|---|
//! | paired difference | `d = (b − c)/n` | [`PairedComparison::difference`] |
//! | its standard error | `√(b + c − (b − c)²/n) / n` | [`PairedComparison::standard_error`] |
//! | 95 % interval | `d ± z·SE` (Wald, paired) | [`PairedComparison::interval`] |
//! | McNemar's exact test | `p = min(1, 2·Σ_{i ≤ min(b,c)} C(b+c, i)/2^{b+c})` | [`PairedComparison::mcnemar_p_value`] |
//!
//! McNemar's exact (binomial) form is used at every size: it is exact, and
//! its cost is one pass of `min(b, c)` log-binomial terms.

use serde::Serialize;
use statrs::function::gamma::ln_gamma;

/// The two-sided 95 % normal quantile `z = Φ⁻¹(0.975)`.
pub const Z95: f64 = 1.959_963_984_540_054;

/// Successes out of trials.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Proportion {
    /// Trials.
    pub n: u64,
    /// Successes.
    pub successes: u64,
}

impl Proportion {
    /// `p̂ = k/n` (0 when `n = 0`).
    pub fn rate(&self) -> f64 {
        if self.n == 0 { 0.0 } else { self.successes as f64 / self.n as f64 }
    }

    /// `√(p̂(1−p̂)/n)` (0 when `n = 0`).
    pub fn standard_error(&self) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        let p = self.rate();
        (p * (1.0 - p) / self.n as f64).sqrt()
    }

    /// The Wilson score interval at normal quantile `z` (`(0, 1)` when `n = 0`).
    pub fn wilson(&self, z: f64) -> (f64, f64) {
        if self.n == 0 {
            return (0.0, 1.0);
        }
        let n = self.n as f64;
        let p = self.rate();
        let z2 = z * z;
        let denom = 1.0 + z2 / n;
        let centre = p + z2 / (2.0 * n);
        let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
        (((centre - half) / denom).max(0.0), ((centre + half) / denom).min(1.0))
    }
}

/// The 2×2 table of two series run on the same missions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct PairedComparison {
    /// Missions both series won.
    pub both: u64,
    /// Missions only A won (`b`).
    pub only_a: u64,
    /// Missions only B won (`c`).
    pub only_b: u64,
    /// Missions both lost.
    pub neither: u64,
}

impl PairedComparison {
    /// Adds one paired mission.
    pub fn record(&mut self, a: bool, b: bool) {
        match (a, b) {
            (true, true) => self.both += 1,
            (true, false) => self.only_a += 1,
            (false, true) => self.only_b += 1,
            (false, false) => self.neither += 1,
        }
    }

    /// Number of paired missions.
    pub fn n(&self) -> u64 {
        self.both + self.only_a + self.only_b + self.neither
    }

    /// `d = rate(A) − rate(B) = (b − c)/n`.
    pub fn difference(&self) -> f64 {
        let n = self.n();
        if n == 0 { 0.0 } else { (self.only_a as f64 - self.only_b as f64) / n as f64 }
    }

    /// `√(b + c − (b − c)²/n) / n`, the standard error of the paired difference.
    pub fn standard_error(&self) -> f64 {
        let n = self.n() as f64;
        if n == 0.0 {
            return 0.0;
        }
        let (b, c) = (self.only_a as f64, self.only_b as f64);
        ((b + c - (b - c) * (b - c) / n).max(0.0)).sqrt() / n
    }

    /// `d ± z·SE`, clamped to `[−1, 1]`.
    pub fn interval(&self, z: f64) -> (f64, f64) {
        let d = self.difference();
        let h = z * self.standard_error();
        ((d - h).max(-1.0), (d + h).min(1.0))
    }

    /// McNemar's exact two-sided p-value (1 when no mission is discordant).
    pub fn mcnemar_p_value(&self) -> f64 {
        let m = self.only_a + self.only_b;
        if m == 0 {
            return 1.0;
        }
        let k = self.only_a.min(self.only_b);
        let mf = m as f64;
        let ln_choose = |i: u64| ln_gamma(mf + 1.0) - ln_gamma(i as f64 + 1.0) - ln_gamma((m - i) as f64 + 1.0);
        let ln_half = -mf * std::f64::consts::LN_2;
        // log-sum-exp over i = 0..=k.
        let terms: Vec<f64> = (0..=k).map(|i| ln_choose(i) + ln_half).collect();
        let top = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let sum: f64 = terms.iter().map(|t| (t - top).exp()).sum();
        (2.0 * (top + sum.ln()).exp()).min(1.0)
    }
}

/// A running mean and variance (Welford), for continuous per-mission quantities.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct MeanVar {
    /// Observations.
    pub n: u64,
    mean: f64,
    m2: f64,
}

impl MeanVar {
    /// Adds an observation.
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    /// The mean (0 when empty).
    pub fn mean(&self) -> f64 {
        self.mean
    }

    /// The unbiased sample variance (0 with fewer than two observations).
    pub fn variance(&self) -> f64 {
        if self.n < 2 { 0.0 } else { self.m2 / (self.n - 1) as f64 }
    }

    /// The standard error of the mean.
    pub fn standard_error(&self) -> f64 {
        if self.n < 2 { 0.0 } else { (self.variance() / self.n as f64).sqrt() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Reference values computed independently from the closed forms (Python `math`).
    #[test]
    fn wilson_matches_closed_form() {
        let cases = [
            (50, 100, 0.403_831_530_365_995_7, 0.596_168_469_634_004_4),
            (0, 20, 0.0, 0.161_125_158_052_819_38),
            (20, 20, 0.838_874_841_947_180_6, 1.0),
            (1, 10, 0.017_876_213_095_072_89, 0.404_150_026_795_238_5),
        ];
        for (k, n, lo, hi) in cases {
            let (l, h) = Proportion { n, successes: k }.wilson(Z95);
            assert!((l - lo).abs() < 1e-12 && (h - hi).abs() < 1e-12, "{k}/{n}: ({l}, {h})");
        }
    }

    #[test]
    fn mcnemar_matches_exact_binomial_sums() {
        let table = |b, c| PairedComparison { both: 7, only_a: b, only_b: c, neither: 3 };
        assert!((table(10, 2).mcnemar_p_value() - 0.038_574_218_75).abs() < 1e-12);
        assert!((table(5, 5).mcnemar_p_value() - 1.0).abs() < 1e-12);
        assert!((table(0, 6).mcnemar_p_value() - 0.031_25).abs() < 1e-12);
        assert!((table(300, 250).mcnemar_p_value() - 0.036_578_745_549_102_704).abs() < 1e-10);
        assert_eq!(table(0, 0).mcnemar_p_value(), 1.0);
    }

    #[test]
    fn paired_difference_and_its_error() {
        let mut t = PairedComparison::default();
        for (a, b) in [(true, true), (true, false), (true, false), (false, true), (false, false)] {
            t.record(a, b);
        }
        assert_eq!(t.n(), 5);
        assert!((t.difference() - 0.2).abs() < 1e-15);
        // b = 2, c = 1, n = 5: √(3 − 1/5)/5.
        assert!((t.standard_error() - (2.8f64).sqrt() / 5.0).abs() < 1e-15);
        let (lo, hi) = t.interval(Z95);
        assert!(lo < 0.2 && hi > 0.2 && (hi - 0.2 - (0.2 - lo)).abs() < 1e-12);
    }

    #[test]
    fn mean_var_matches_two_pass() {
        let xs = [1.0, 4.0, 2.5, -3.0, 10.0];
        let mut mv = MeanVar::default();
        xs.iter().for_each(|&x| mv.push(x));
        let mean = xs.iter().sum::<f64>() / 5.0;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / 4.0;
        assert!((mv.mean() - mean).abs() < 1e-12 && (mv.variance() - var).abs() < 1e-12);
    }
}
