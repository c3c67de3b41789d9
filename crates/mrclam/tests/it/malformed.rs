//! Arbitrary and malformed lines never panic, and a bad line is named by its number.
#![allow(clippy::panic)]

use naps_mrclam::MrclamError;
use naps_mrclam::read::{parse_barcodes, parse_groundtruth, parse_landmarks, parse_measurements, parse_odometry};
use proptest::prelude::*;

fn parse_all(text: &str) -> [Option<usize>; 5] {
    let line = |r: Result<(), MrclamError>| match r {
        Ok(()) => None,
        Err(MrclamError::Parse { line, .. } | MrclamError::Duplicate { line, .. }) => Some(line),
        Err(e) => panic!("unexpected error kind {e}"),
    };
    [
        line(parse_barcodes(text, "b").map(|_| ())),
        line(parse_landmarks(text, "l").map(|_| ())),
        line(parse_groundtruth(text, "g").map(|_| ())),
        line(parse_odometry(text, "o").map(|_| ())),
        line(parse_measurements(text, "m").map(|_| ())),
    ]
}

/// A bad field for a measurement line, with the field's name.
fn corruption() -> impl Strategy<Value = (usize, String, &'static str)> {
    prop_oneof![
        (Just(0usize), "[a-z]{1,4}", Just("time")),
        (Just(1usize), "-?[0-9]+\\.[0-9]", Just("barcode")),
        (
            Just(2usize),
            prop_oneof![Just("-1.0".to_string()), Just("0".to_string()), Just("inf".to_string())],
            Just("range")
        ),
        (Just(3usize), prop_oneof![Just("NaN".to_string()), Just("x1".to_string())], Just("bearing")),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(0x7ca13c), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "(\\PC{0,40}\n){0,8}") {
        let _ = parse_all(&text);
    }

    #[test]
    fn numberish_lines_never_panic(lines in prop::collection::vec("[ \t]*(#|[-+0-9.eEnaif]{0,8}([ \t]+[-+0-9.eEnaif]{0,8}){0,5})", 0..10)) {
        let text = lines.join("\n");
        for line in parse_all(&text).into_iter().flatten() {
            prop_assert!(line >= 1 && line <= lines.len(), "line {line} of {}", lines.len());
        }
    }

    #[test]
    fn the_error_names_the_bad_line(
        n_before in 0usize..20, n_after in 0usize..5, comments in 0usize..4, (col, bad, field) in corruption(),
    ) {
        let good = |k: usize| format!("{}.{:03} \t 14 \t 2.5 \t 0.1", 1_248_444_175 + k, k % 1000);
        let mut lines: Vec<String> = (0..comments).map(|_| "# header".to_string()).collect();
        lines.extend((0..n_before).map(good));
        let mut fields: Vec<String> = good(n_before).split_whitespace().map(String::from).collect();
        fields[col] = bad;
        lines.push(fields.join(" \t "));
        lines.extend((n_before + 1..n_before + 1 + n_after).map(good));
        let e = parse_measurements(&lines.join("\n"), "Robot1_Measurement.dat").unwrap_err();
        let expected_line = comments + n_before + 1;
        match &e {
            MrclamError::Parse { file, line, field: f, .. } => {
                prop_assert_eq!(file.as_str(), "Robot1_Measurement.dat");
                prop_assert_eq!(*line, expected_line);
                prop_assert_eq!(*f, field);
            }
            other => prop_assert!(false, "{other}"),
        }
        let msg = e.to_string();
        let prefix = format!("Robot1_Measurement.dat:{expected_line}: {field}:");
        prop_assert!(msg.starts_with(&prefix), "{}", msg);
    }
}
