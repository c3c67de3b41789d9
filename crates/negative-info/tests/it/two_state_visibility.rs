//! The two-state ("bursty") visibility and the visibility-model enum.

use naps_negative_info::{NiError, TwoStateVisibility, VisibilityFilter, VisibilityModel};

#[test]
fn two_state_update_returns_the_state_of_the_last_frame() {
    let t = TwoStateVisibility::new(0.9, 0.3, 0.5).unwrap();
    for v in [0.0, 0.42, 1.0, f64::NAN] {
        assert_eq!(t.update(v, true), 0.9);
        assert_eq!(t.update(v, false), 0.3);
    }
    let model = VisibilityModel::TwoState(t);
    assert_eq!(model.start(0.77), 0.5, "the two-state model starts from its own `start`");
    let mut v = model.start(0.77);
    for (detected, want) in [(false, 0.3), (false, 0.3), (true, 0.9), (false, 0.3)] {
        v = model.update(v, detected);
        assert_eq!(v, want);
    }
    // Fields set out of range directly are clamped on use.
    let wild = TwoStateVisibility { after_detection: 1.5, after_miss: f64::NAN, start: -1.0 };
    assert_eq!((wild.update(0.5, true), wild.update(0.5, false)), (1.0, 0.0));
    assert_eq!(VisibilityModel::TwoState(wild).start(0.5), 0.0);
}

#[test]
fn the_iir_variant_is_the_filter() {
    let f = VisibilityFilter::new(0.1).unwrap();
    let model = VisibilityModel::Iir(f);
    assert_eq!(model.start(0.9), f.start(0.9));
    let (mut a, mut b) = (model.start(0.9), f.start(0.9));
    for detected in [false, false, true, false, true, true] {
        a = model.update(a, detected);
        b = f.update(b, detected);
        assert_eq!(a, b);
    }
    assert_ne!(a, 0.9, "the filter moved");
}

/// The profile's burst statistics (`fixtures/mrclam/dataset6-profile.toml`):
/// P(d | d₋) = 7389/12650, P(d | m₋) = 5309/26341.
#[test]
fn from_markov_is_the_gilbert_model() {
    let (a, b) = (7389.0 / 12650.0, 5309.0 / 26341.0);
    let t = TwoStateVisibility::from_markov(a, b).unwrap();
    assert_eq!(t.after_detection, 1.0);
    assert!((t.after_miss - b / a).abs() < 1e-15);
    // The stationary rate π solves π = π·a + (1 − π)·b.
    let pi = t.start * a;
    assert!((pi - (pi * a + (1.0 - pi) * b)).abs() < 1e-15, "π = {pi}");
    assert!((pi - 0.3264).abs() < 1e-3, "π = {pi}");
    // Independent detections (a = b): the miss carries no memory and v̂ is 1 throughout.
    let flat = TwoStateVisibility::from_markov(0.4, 0.4).unwrap();
    assert_eq!((flat.after_detection, flat.after_miss), (1.0, 1.0));
    assert!((flat.start - 1.0).abs() < 1e-15);
}

#[test]
fn two_state_validation_names_the_field_and_value() {
    let e = TwoStateVisibility::new(1.2, 0.3, 0.5).unwrap_err();
    assert!(matches!(e, NiError::OutOfRange { what: "two-state visibility after_detection", value: 1.2, .. }));
    assert!(e.to_string().contains("after_detection = 1.2"));
    let e = TwoStateVisibility::new(0.9, -0.1, 0.5).unwrap_err();
    assert!(matches!(e, NiError::OutOfRange { what: "two-state visibility after_miss", value: -0.1, .. }));
    let e = TwoStateVisibility::new(0.9, 0.3, f64::NAN).unwrap_err();
    assert!(matches!(e, NiError::OutOfRange { what: "two-state visibility start", value, .. } if value.is_nan()));
    let e = TwoStateVisibility::from_markov(0.0, 0.0).unwrap_err();
    assert!(matches!(e, NiError::OutOfRange { what: "P(detect | detected before)", value: 0.0, .. }));
    let e = TwoStateVisibility::from_markov(0.3, 0.5).unwrap_err();
    assert!(matches!(e, NiError::OutOfRange { what: "P(detect | missed before)", value: 0.5, .. }));
    let e = TwoStateVisibility::from_markov(0.3, 0.0).unwrap_err();
    assert!(matches!(e, NiError::OutOfRange { what: "P(detect | missed before)", value: 0.0, .. }));
}

#[test]
fn before_update_undoes_the_iir_filter_and_says_when_a_model_forgets() {
    for gain in [0.0, 0.1, 0.5, 0.9] {
        let model = VisibilityModel::Iir(VisibilityFilter::new(gain).unwrap());
        for v in [0.0, 0.3, 0.9, 1.0] {
            for detected in [false, true] {
                let back = model.before_update(model.update(v, detected), detected).unwrap();
                assert!((back - v).abs() <= 1e-15, "a = {gain}, v = {v}, y = {detected}: {back}");
            }
        }
    }
    // A gain of 1 keeps nothing of v; the two-state model never does.
    assert_eq!(VisibilityModel::Iir(VisibilityFilter::new(1.0).unwrap()).before_update(0.0, false), None);
    let chain = VisibilityModel::TwoState(TwoStateVisibility::new(0.9, 0.3, 0.5).unwrap());
    for detected in [false, true] {
        assert_eq!(chain.before_update(chain.update(0.7, detected), detected), None);
    }
}
