//! Systematic resampling as math (a fixed proptest seed): every particle's
//! offspring count is `⌊N w_i⌋` or `⌈N w_i⌉`, the counts add up to `N`, the
//! parents come in order, and a weight of 0 has no offspring.

#![allow(clippy::unwrap_used, clippy::panic)]

use naps_particle::{effective_sample_size, systematic_resample};
use proptest::prelude::*;
use proptest::test_runner::Config as ProptestConfig;

use crate::support;

fn config(cases: u64) -> ProptestConfig {
    support::config(cases, 2003)
}

fn normalised(raw: &[f64]) -> Vec<f64> {
    let s: f64 = raw.iter().sum();
    raw.iter().map(|x| x / s).collect()
}

fn counts(parents: &[usize], n: usize) -> Vec<usize> {
    let mut c = vec![0; n];
    for &p in parents {
        c[p] += 1;
    }
    c
}

/// Raw weights: some exactly 0, some tiny, most of order 1.
fn raw_weights() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(prop_oneof![1 => Just(0.0), 1 => 0.0..1e-6f64, 6 => 0.0..1.0f64], 1..300)
        .prop_filter("some weight positive", |w| w.iter().any(|&x| x > 0.0))
}

proptest! {
    #![proptest_config(config(512))]

    /// `⌊N w_i⌋ ≤ count_i ≤ ⌈N w_i⌉`. The property is exact for the
    /// computed cumulative sums; against `N w_i` the sums' rounding (a few
    /// ulps of `N`, below 1e-12 here) could move a count only when `N w_i` is
    /// within that of an integer, so the bounds are widened by 1e-9.
    #[test]
    fn offspring_counts_are_floor_or_ceil(raw in raw_weights(), u in 0.0..1.0f64) {
        let w = normalised(&raw);
        let n = w.len();
        let parents = systematic_resample(&w, u);
        prop_assert_eq!(parents.len(), n);
        prop_assert!(parents.windows(2).all(|p| p[0] <= p[1]), "parents in order");
        for (i, (&c, &wi)) in counts(&parents, n).iter().zip(&w).enumerate() {
            let nw = n as f64 * wi;
            prop_assert!((c as f64) >= (nw - 1e-9).floor() && (c as f64) <= (nw + 1e-9).ceil(), "particle {i}: {c} offspring for N·w = {nw}");
            if wi == 0.0 {
                prop_assert_eq!(c, 0);
            }
        }
    }
}

proptest! {
    #![proptest_config(config(64))]

    /// Averaged over the uniform, the count is `N w_i` (systematic
    /// resampling is unbiased): over a grid of `u` it is exactly so up to
    /// the grid's resolution — `count_i(u)` is a step function of `u` with
    /// at most two values, jumping once, so the grid mean of K points is
    /// within 1/K of `N w_i`.
    #[test]
    fn mean_count_is_n_w(raw in raw_weights()) {
        let w = normalised(&raw);
        let n = w.len();
        let k = 1000;
        let mut sum = vec![0usize; n];
        for j in 0..k {
            let u = (j as f64 + 0.5) / k as f64;
            for (s, c) in sum.iter_mut().zip(counts(&systematic_resample(&w, u), n)) {
                *s += c;
            }
        }
        for (i, (&s, &wi)) in sum.iter().zip(&w).enumerate() {
            let mean = s as f64 / k as f64;
            prop_assert!((mean - n as f64 * wi).abs() <= 1.0 / k as f64 + 1e-9, "particle {i}: mean {mean}, N·w {}", n as f64 * wi);
        }
    }
}

#[test]
fn uniform_weights_keep_every_particle_once() {
    for n in [1, 2, 7, 200] {
        let w = vec![1.0 / n as f64; n];
        for u in [0.0, 0.25, 0.999_999, 1.0 - f64::EPSILON] {
            assert_eq!(systematic_resample(&w, u), (0..n).collect::<Vec<_>>(), "n = {n}, u = {u}");
        }
        assert!((effective_sample_size(&w) - n as f64).abs() < 1e-9 * n as f64);
    }
}

#[test]
fn one_heavy_particle_takes_everything() {
    let mut w = vec![0.0; 10];
    w[3] = 1.0;
    assert_eq!(systematic_resample(&w, 0.7), vec![3; 10]);
    assert_eq!(effective_sample_size(&w), 1.0);
    // Degenerate inputs: no panic, a valid answer.
    assert_eq!(systematic_resample(&[0.0, 0.0], 0.5), vec![0, 1]);
    assert_eq!(systematic_resample(&w, f64::NAN), vec![3; 10]);
    assert!(systematic_resample(&[], 0.5).is_empty());
}
