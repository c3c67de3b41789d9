//! Arbitrary and mutated texts through the configuration reader (the same
//! properties as the fuzz target in `fuzz/`, on stable, as a test): never a
//! panic; an accepted text is valid and its canonical form parses back to
//! the same configuration; every refusal names where or what.
#![allow(clippy::unwrap_used)]

use naps_scenario::{BASELINE_TOML, Config, ConfigError};
use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, RngSeed};

/// The properties of one text.
fn check(text: &str) -> Result<(), TestCaseError> {
    match Config::from_toml_str(text, "t.toml") {
        Ok(c) => {
            prop_assert!(c.validate().is_ok());
            let again = Config::from_toml_str(&c.to_toml_string(), "printed");
            prop_assert_eq!(again.as_ref().ok(), Some(&c), "{:?}", again.as_ref().err());
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("t.toml: "), "{}", msg);
            prop_assert!(msg.len() < 2048, "{} bytes", msg.len());
            prop_assert!(!msg.chars().any(|c| c.is_control() && c != '\n'), "{:?}", msg);
            if let ConfigError::Invalid { path, value, rule, .. } = &e {
                prop_assert!(!path.is_empty() && !value.is_empty() && !rule.is_empty(), "{:?}", e);
            }
        }
    }
    Ok(())
}

/// A piece of TOML-ish text: punctuation, keys of the configuration, values.
fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "[",
            "]",
            "{",
            "}",
            "=",
            ",",
            ".",
            "\"",
            "'",
            "\n",
            " ",
            "#",
            "[world]",
            "[robot]",
            "[sensor]",
            "[estimator]",
            "[negative_info]",
            "[mission]",
            "rows",
            "cols",
            "spacing",
            "target",
            "visibility",
            "range",
            "half_angle_deg",
            "odometry_sigma",
            "initial_sigma",
            "method",
            "plan",
            "max_hypotheses",
            "nan",
            "+inf",
            "-inf",
            "-0.0",
            "1e308",
            "1e400",
            "0",
            "1",
            "-1",
            "4",
            "17",
            "0.5",
            "true",
            "\"grid\"",
            "\"exact\"",
            "\"direct_greedy\"",
            "99999999999999999999",
            "[[",
            "]]",
            "\u{0}",
            "\u{1b}",
        ])
        .prop_map(str::to_string),
        "[ -~]{0,8}",
    ]
}

/// `PROPTEST_CASES` and `PROPTEST_RNG_SEED` widen a local hunt; the
/// defaults keep the test fast and reproducible.
fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: env_or("PROPTEST_CASES", 512) as u32,
        rng_seed: RngSeed::Fixed(env_or("PROPTEST_RNG_SEED", 20110509)),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn arbitrary_strings(text in any::<String>()) {
        check(&text)?;
    }

    #[test]
    fn token_soup(tokens in prop::collection::vec(token(), 0..40)) {
        check(&tokens.concat())?;
    }

    #[test]
    fn mutated_baseline(cut in 0usize..BASELINE_TOML.len(), len in 0usize..40, insert in token()) {
        let mut bytes = BASELINE_TOML.as_bytes().to_vec();
        let end = (cut + len).min(bytes.len());
        bytes.splice(cut..end, insert.bytes());
        let text = String::from_utf8_lossy(&bytes);
        check(&text)?;
    }
}
