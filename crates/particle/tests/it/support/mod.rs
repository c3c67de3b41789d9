//! What the property tests share: a proptest configuration with a fixed
//! seed per test file, widened by `PROPTEST_CASES` / `PROPTEST_RNG_SEED`
//! for a local hunt.

use proptest::test_runner::{Config as ProptestConfig, RngSeed};

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// `cases` cases (or `PROPTEST_CASES`) from the fixed seed `seed` (or
/// `PROPTEST_RNG_SEED`), no failure files.
pub fn config(cases: u64, seed: u64) -> ProptestConfig {
    ProptestConfig {
        cases: env_or("PROPTEST_CASES", cases) as u32,
        rng_seed: RngSeed::Fixed(env_or("PROPTEST_RNG_SEED", seed)),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}
