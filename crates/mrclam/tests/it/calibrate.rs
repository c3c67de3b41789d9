//! Calibration end to end on the excerpt, and the profile's TOML round trip.

use crate::support;

use naps_geometry::sensor::observe;
use naps_geometry::{Vec2, wrap_angle};
use naps_mrclam::{CalibrateOptions, Dataset, FrameOptions, SensorProfile, Subject, calibrate, split};
use support::excerpt;

#[test]
fn the_profile_is_consistent_with_the_data() {
    let d = Dataset::from_dir(excerpt()).unwrap();
    let o = CalibrateOptions::default();
    let p = calibrate(&d, &o).unwrap();
    assert_eq!(p.robots, [1, 2]);
    assert_eq!(p.dataset, "dataset6-excerpt");
    let fov = p.field_of_view;
    // Recompute the detections used independently: every landmark detection with
    // ground truth and a non-gross residual lies in the fitted interval, and the
    // extremes are attained.
    let (mut used, mut gross) = (0u64, 0u64);
    let (mut bmin, mut bmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for robot in [1, 2] {
        let log = d.robot(robot).unwrap();
        let (input, labels) = split(&d, robot, &FrameOptions::default()).unwrap();
        for (f, l) in input.frames.iter().zip(&labels.frames) {
            let Some(pose) = log.groundtruth.pose_at(f.time, o.max_groundtruth_gap) else { continue };
            for (det, lab) in f.detections.iter().zip(&l.detections) {
                let Subject::Landmark(s) = lab.subject else { continue };
                let m = d.landmark(s).unwrap();
                let z = observe(&pose, &Vec2::new(m.x, m.y));
                if (det.range - z.range).abs() > 0.5 || wrap_angle(det.bearing - z.bearing).abs() > 0.15 {
                    gross += 1;
                    continue;
                }
                used += 1;
                assert!(fov.contains(det.range, det.bearing), "{det:?} outside {fov:?}");
                bmin = bmin.min(det.bearing);
                bmax = bmax.max(det.bearing);
            }
        }
    }
    assert_eq!(fov.n, used);
    assert_eq!((fov.bearing_min, fov.bearing_max), (bmin, bmax));
    assert_eq!(p.robot.iter().map(|r| r.gross).sum::<u64>(), gross);
    // The camera looks forward, within about ±0.6 rad and 1–9 m (the files' own extremes).
    assert!(
        fov.bearing_min > -0.7 && fov.bearing_min < -0.2 && fov.bearing_max > 0.2 && fov.bearing_max < 0.7,
        "{fov:?}"
    );
    assert!(fov.range_min > 0.5 && fov.range_max < 9.0 && fov.range_core[0] >= fov.range_min);
    // Counts add up; P_D is a probability and far from 1 (the camera misses often).
    let total: u64 = p.detection.n.iter().flatten().sum();
    let det: u64 = p.detection.detected.iter().flatten().sum();
    assert!(total > 1000 && det <= total);
    for r in &p.robot {
        assert!(r.in_view.n > 0 && r.in_view.detected <= r.in_view.n);
        assert!(r.in_view.p() > 0.05 && r.in_view.p() < 0.9, "robot {} P_D {}", r.id, r.in_view.p());
        // Adding the empty frames can only lower the per-frame P_D.
        assert!(r.in_view.p() <= r.in_view_logged.p() + 1e-12);
        assert!(r.period > 0.2 && r.period < 0.28, "period {}", r.period);
        assert!(r.frames_synthesized > 0 && r.frames_logged > 50);
        let b = r.burst;
        assert!(b.after_detect.n + b.after_miss.n > 0);
    }
    // Misses are bursty here too: a detection makes the next one likelier.
    assert!(p.burst.after_detect.p() > p.burst.after_miss.p(), "{:?}", p.burst);
    // Noise: bearing σ of a few milliradians to centiradians, range σ centimetres to decimetres.
    for bin in &p.noise {
        assert!(bin.stats.n > 0 && bin.stats.bearing_sigma < 0.05 && bin.stats.range_sigma < 0.4, "{bin:?}");
    }
}

#[test]
fn the_profile_round_trips_through_toml() {
    let d = Dataset::from_dir(excerpt()).unwrap();
    let p = calibrate(&d, &CalibrateOptions::default()).unwrap();
    let text = p.to_toml();
    assert!(text.starts_with("# NAPS sensor profile calibrated on UTIAS MRCLAM dataset6-excerpt"));
    assert!(text.contains("(n "), "n per cell in the comments");
    let back = SensorProfile::from_toml(&text, "profile.toml").unwrap();
    assert_eq!(back, p);
    assert_eq!(back.to_toml(), text);
    // A damaged table is refused with the file named.
    let bad = text.replacen("range_edges = [0.0, ", "range_edges = [", 1);
    let e = SensorProfile::from_toml(&bad, "profile.toml").unwrap_err();
    assert!(e.to_string().starts_with("profile.toml: detection.n"), "{e}");
    let e = SensorProfile::from_toml("dataset = 3", "x.toml").unwrap_err();
    assert!(e.to_string().starts_with("x.toml: "), "{e}");
}

#[test]
fn options_are_checked_and_robots_chosen() {
    let d = Dataset::from_dir(excerpt()).unwrap();
    let p = calibrate(&d, &CalibrateOptions { robots: Some(vec![2]), ..CalibrateOptions::default() }).unwrap();
    assert_eq!(p.robot.len(), 1);
    assert!(p.robot[0].blind.is_empty(), "no other robot to compare with: no mask");
    let e = calibrate(&d, &CalibrateOptions { robots: Some(vec![4]), ..CalibrateOptions::default() }).unwrap_err();
    assert!(e.to_string().starts_with("robot = 4"), "{e}");
    let e =
        calibrate(&d, &CalibrateOptions { range_edges: vec![1.0, 0.5], ..CalibrateOptions::default() }).unwrap_err();
    assert!(e.to_string().starts_with("range_edges"), "{e}");
}

#[test]
fn the_committed_dataset6_profile_reads_back() {
    let path = support::excerpt().join("../dataset6-profile.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let p = SensorProfile::from_toml(&text, "dataset6-profile.toml").unwrap();
    assert_eq!((p.dataset.as_str(), p.robots.as_slice()), ("dataset6", &[1, 2, 3, 4, 5][..]));
    assert_eq!(p.to_toml(), text, "written by this version of to_toml (rerun `naps mrclam calibrate`)");
    assert_eq!(naps_mrclam::DATASET6_PROFILE, text, "the embedded copy is the committed fixture");
    // The odometry calibration agrees with a rough independent look at the data:
    // over 1-s windows the heading error of the commands is a few hundredths of a radian.
    assert!(p.odometry.windows > 1000 && (0.02..0.08).contains(&p.odometry.heading), "{:?}", p.odometry);
    assert!(p.odometry.along > p.odometry.across, "the commands err more along the track: {:?}", p.odometry);
    // The blind right side of robot 4 (docs/REALDATA.md) is in the mask.
    let r4 = p.robot.iter().find(|r| r.id == 4).unwrap();
    assert!(r4.blind.iter().any(|b| b[0] <= -0.3 && b[1] >= -0.15), "{:?}", r4.blind);
}

#[test]
fn p_detect_applies_the_field_of_view_and_the_blind_masks() {
    let text = std::fs::read_to_string(support::excerpt().join("../dataset6-profile.toml")).unwrap();
    let p = SensorProfile::from_toml(&text, "dataset6-profile.toml").unwrap();
    let ahead = p.p_detect(2, 2.2, 0.05).unwrap();
    assert!(ahead > 0.2 && ahead < 0.7, "{ahead}");
    assert_eq!(p.p_detect(4, 2.2, -0.4), Some(0.0), "robot 4's blind right side");
    assert!(p.p_detect(2, 2.2, -0.4).unwrap() > 0.1, "robot 2 sees there");
    assert_eq!(p.p_detect(2, 2.2, 1.0), Some(0.0), "outside the field of view");
    assert_eq!(p.p_detect(2, 12.0, 0.0), Some(0.0));
    assert_eq!(p.p_detect(9, 2.2, 0.0), None, "no such robot");
}

/// The P_D table of a hand-built dataset, cell by cell. Robot 1 stands at
/// the origin facing +x for 20 camera frames (period 0.25 s, given). Tube 6
/// at (2.2, 0.05) — range 2.2006 m, bearing 0.0227 rad: the cell [2.0, 2.5) m
/// × [0.0, 0.1) rad, (4, 8) — is detected in every frame but 3, 7 and 11;
/// tube 7 at (2.2, 1.0) — 2.4166 m, 0.4266 rad: cell (4, 12) — in frames 0,
/// 5, 10 and 15. Tube 8 at (3.3, 0.075) is on tube 6's line of sight, behind
/// it (within the 0.12 m occluder radius): never an opportunity. Frames 3, 7
/// and 11 hold no detection, are not logged, and are put back on the clock.
/// So cell (4, 8) has n = 20, detected = 17; cell (4, 12) n = 20, detected
/// = 4; every other cell n = 0 (tube 8's (6, 8) among them).
#[test]
fn the_detection_table_of_a_hand_built_dataset() {
    use std::fmt::Write as _;
    let (mut gt, mut odo, mut meas) = (String::new(), String::new(), String::new());
    for k in 0..=160 {
        let t = 999.0 + 0.05 * f64::from(k);
        let _ = writeln!(gt, "{t:.3}\t0.0\t0.0\t0.0");
        let _ = writeln!(odo, "{t:.3}\t0.0\t0.0");
    }
    let (r6, b6) = (2.2f64.hypot(0.05), 0.05f64.atan2(2.2));
    let (r7, b7) = (2.2f64.hypot(1.0), 1.0f64.atan2(2.2));
    for k in 0..20 {
        let t = 1000.0 + 0.25 * f64::from(k);
        if ![3, 7, 11].contains(&k) {
            let _ = writeln!(meas, "{t:.3}\t63\t{r6}\t{b6}");
        }
        if k % 5 == 0 {
            let _ = writeln!(meas, "{t:.3}\t81\t{r7}\t{b7}");
        }
    }
    let dir = support::scratch(
        "hand-built-pd",
        &[
            ("Barcodes.dat", "1 5\n6 63\n7 81\n8 18\n"),
            (
                "Landmark_Groundtruth.dat",
                "6 2.2 0.05 0.0001 0.0001\n7 2.2 1.0 0.0001 0.0001\n8 3.3 0.075 0.0001 0.0001\n",
            ),
            ("Robot1_Groundtruth.dat", &gt),
            ("Robot1_Odometry.dat", &odo),
            ("Robot1_Measurement.dat", &meas),
        ],
    );
    let d = Dataset::from_dir(&dir).unwrap();
    let mut o = CalibrateOptions::default();
    o.frames.period = Some(0.25);
    let p = calibrate(&d, &o).unwrap();
    let r = &p.robot[0];
    assert_eq!((r.frames_logged, r.frames_synthesized, r.landmark_detections), (17, 3, 21));
    let t = &p.detection;
    let mut expected = vec![vec![(0u64, 0u64); t.bearing_edges.len() - 1]; t.range_edges.len() - 1];
    expected[4][8] = (20, 17);
    expected[4][12] = (20, 4);
    for (i, row) in expected.iter().enumerate() {
        for (j, &(n, k)) in row.iter().enumerate() {
            assert_eq!(
                (t.n[i][j], t.detected[i][j]),
                (n, k),
                "cell ({i}, {j}): {:?} m × {:?} rad",
                &t.range_edges[i..i + 2],
                &t.bearing_edges[j..j + 2]
            );
        }
    }
}
