//! Fuzz target: configuration parsing and validation (docs/FUZZING.md).
//!
//! For any bytes: reading them as a configuration file never panics; a text
//! that is accepted is valid, and its canonical form (`naps config --print`)
//! parses back to the same configuration. The same bytes deserialized as a
//! *complete* configuration, without the baseline merge, validate without
//! panicking whatever their values, and the override path a sweep takes
//! (`key = value` on the first line) does too.
#![no_main]

use libfuzzer_sys::fuzz_target;
use naps_scenario::Config;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(config) = Config::from_toml_str(text, "fuzz") {
        assert!(config.validate().is_ok(), "an accepted configuration is valid");
        let printed = config.to_toml_string();
        let again = Config::from_toml_str(&printed, "printed").expect("the canonical form parses");
        assert_eq!(again, config, "the canonical form round-trips");
        assert_eq!(again.fingerprint(), config.fingerprint());
        let _ = naps_scenario::sample_world(&config, &naps_scenario::MissionSeed { master: 1, mission: 0 });
    }
    if let Ok(config) = toml::from_str::<Config>(text) {
        let _ = config.validate();
        let _ = config.to_toml_string();
    }
    if let Some((path, value)) = text.lines().next().and_then(|l| l.split_once('=')) {
        if let Ok(value) = value.trim().parse::<toml::Value>() {
            let _ = Config::baseline().with_override(path.trim(), value);
        }
    }
});
