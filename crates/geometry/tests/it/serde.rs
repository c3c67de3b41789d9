//! The `serde` feature: poses, measurements and sectors round-trip through
//! JSON, and a sector is validated on the way in. (`cargo test --workspace`
//! turns the feature on, as naps-experiment needs it.)
#![cfg(feature = "serde")]

use naps_geometry::{Pose2, RangeBearing, Sector};

#[test]
fn pose_and_measurement_round_trip() {
    let p = Pose2::new(1.5, -2.25, 0.75);
    let text = serde_json::to_string(&p).unwrap();
    assert_eq!(serde_json::from_str::<Pose2>(&text).unwrap(), p);
    let z = RangeBearing::new(12.0, -0.125);
    let text = serde_json::to_string(&z).unwrap();
    assert_eq!(text, r#"{"range":12.0,"bearing":-0.125}"#);
    assert_eq!(serde_json::from_str::<RangeBearing>(&text).unwrap(), z);
}

#[test]
fn sector_round_trips_through_its_constructor() {
    let s = Sector::new(20.0, 0.5).unwrap();
    let text = serde_json::to_string(&s).unwrap();
    assert_eq!(text, r#"{"range":20.0,"half_angle":0.5}"#);
    assert_eq!(serde_json::from_str::<Sector>(&text).unwrap(), s);
    // A sector that `Sector::new` refuses is refused here too, with its message.
    let err = serde_json::from_str::<Sector>(r#"{"range":-3.0,"half_angle":0.5}"#).unwrap_err();
    assert!(err.to_string().contains("range -3"), "{err}");
}
