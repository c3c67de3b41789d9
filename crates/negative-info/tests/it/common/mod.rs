//! What the footprint tests share: a fixed-seed proptest configuration and
//! Gaussians from their principal axes.
#![allow(dead_code)]

use naps_geometry::{Gaussian2, Mat2, Vec2};
use proptest::test_runner::{Config, RngSeed};

/// `cases` cases from the fixed seed `seed`, nothing persisted: the same
/// cases on every run and machine.
pub fn fixed(cases: u32, seed: u64) -> Config {
    Config { cases, rng_seed: RngSeed::Fixed(seed), failure_persistence: None, ..Config::default() }
}

/// `R(θ)·diag(σ₁², σ₂²)·R(θ)ᵀ`, symmetrised.
pub fn rotated_cov(s1: f64, s2: f64, theta: f64) -> Mat2 {
    let (s, c) = theta.sin_cos();
    let r = Mat2::new(c, -s, s, c);
    let cov = r * Mat2::new(s1 * s1, 0.0, 0.0, s2 * s2) * r.transpose();
    (cov + cov.transpose()) * 0.5
}

/// The Gaussian at `(mx, my)` with standard deviations `s1`, `s2` along axes rotated by `theta`.
pub fn gaussian(mx: f64, my: f64, s1: f64, s2: f64, theta: f64) -> Gaussian2 {
    Gaussian2::new_unchecked(Vec2::new(mx, my), rotated_cov(s1, s2, theta))
}
