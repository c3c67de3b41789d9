//! Value stability: a fixed hand-built sequence whose results are pinned.
//!
//! Robot N((1, 2, 0.3), diag(0.25, 0.16, 0.01)); two a-priori features;
//! predict with u = turn 0.2 rad then advance 2 m; update with one pairing;
//! augment with one new measurement. The pinned numbers were printed by this
//! very sequence once (run with `--nocapture` to see them again) and pasted
//! here; a change beyond 1e-12 means the arithmetic changed.

use naps_ekf::{Pairing, SlamState};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Vec2};

fn run() -> SlamState {
    let mut s =
        SlamState::new(Pose2::new(1.0, 2.0, 0.3), &Mat3::new(0.25, 0.02, 0.0, 0.02, 0.16, 0.01, 0.0, 0.01, 0.01))
            .expect("valid test fixture");
    s.add_prior_feature(
        &Gaussian2::new(Vec2::new(12.0, 6.0), Mat2::new(1.0, 0.1, 0.1, 0.8)).expect("valid test fixture"),
    )
    .expect("valid test fixture");
    s.add_prior_feature(
        &Gaussian2::new(Vec2::new(8.0, 14.0), Mat2::new(0.5, -0.05, -0.05, 1.2)).expect("valid test fixture"),
    )
    .expect("valid test fixture");
    let q = Mat3::from_diagonal(&nalgebra::Vector3::new(0.01, 0.01, 0.0003));
    s.predict(&Pose2::turn_then_advance(0.2, 2.0), &q).expect("valid test fixture");
    let r = Mat2::new(0.03f64.powi(2), 0.0, 0.0, 0.125f64.to_radians().powi(2));
    let ji = s
        .joint_innovation(&[Pairing { feature: 0, z: RangeBearing::new(8.9, -0.15) }], &r)
        .expect("valid test fixture");
    s.update(&ji).expect("valid test fixture");
    s.augment(&RangeBearing::new(6.0, 0.35), &r).expect("valid test fixture");
    s
}

/// Pinned: the whole mean and a few covariance entries (row, column, value).
#[rustfmt::skip]
const MEAN: [f64; 9] = [
    2.9398800081541334, 2.9411010870942533, 0.4837223834326624,
    11.346356833465462, 5.869472381273821,
    8.0, 14.0,
    6.972625372097612, 7.383731482433527,
];
const COV: [(usize, usize, f64); 8] = [
    (0, 0, 0.20653000956878254),
    (1, 2, 0.0024679170761594746),
    (2, 2, 0.0037243415460206306),
    (3, 3, 0.24236783358774894),
    (0, 4, 0.01462331714881332),
    (5, 6, -0.05),
    (7, 7, 0.28190584968560445),
    (2, 8, 0.017487238179616258),
];

#[test]
fn golden_sequence_is_reproducible() {
    let s = run();
    let p = s.covariance();
    println!("const MEAN: [f64; 9] = {:?};", s.mean());
    let entries: Vec<String> = COV.iter().map(|&(i, j, _)| format!("({i}, {j}, {:?})", p[(i, j)])).collect();
    println!("const COV = [{}];", entries.join(", "));
    assert_eq!(s.dim(), 9);
    s.check_covariance().unwrap();
    // 1e-12: far above run-to-run rounding (none: the sequence is fixed and
    // single-threaded) yet tight enough to catch any change of formula.
    for (i, (a, b)) in s.mean().iter().zip(MEAN).enumerate() {
        assert!((a - b).abs() <= 1e-12, "mean[{i}] = {a:?}, pinned {b:?}");
    }
    for (i, j, v) in COV {
        assert!((p[(i, j)] - v).abs() <= 1e-12, "P[{i},{j}] = {:?}, pinned {v:?}", p[(i, j)]);
    }
    // And the run is deterministic within one process.
    let again = run();
    assert_eq!(again.mean(), s.mean());
}
