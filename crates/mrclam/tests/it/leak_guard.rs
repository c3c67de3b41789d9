//! The estimator's side of `split` carries no barcode, subject or ground truth,
//! and joining the two sides gives back the original records.
//!
//! The destructuring patterns below are exhaustive (no `..`): a field added to
//! any estimator-side type — a barcode, a pose — stops this file compiling
//! until someone has looked at it here.

use crate::support;

use naps_geometry::Pose2;
use naps_geometry::unicycle::UnicycleInput;
use naps_mrclam::{
    Dataset, Detection, EstimatorInput, Frame, FrameOptions, OdometrySegment, ScanClock, Subject, rejoin, split,
};
use support::excerpt;

/// Every number an estimator can read, by exhaustive destructuring.
fn everything_visible(input: &EstimatorInput) -> Vec<f64> {
    let EstimatorInput { robot, start_time, clock, frames, long_holds } = input;
    let ScanClock { period, estimated, logged, synthesized } = clock;
    let mut out = vec![f64::from(*robot), *start_time, *period, f64::from(u8::from(*estimated))];
    out.extend([*logged as f64, *synthesized as f64, *long_holds as f64]);
    for f in frames {
        let Frame { time, synthesized, detections, odometry, increment } = f;
        let Pose2 { x, y, theta } = increment;
        out.extend([*time, f64::from(u8::from(*synthesized)), *x, *y, *theta]);
        for d in detections {
            let Detection { time, range, bearing } = d;
            out.extend([*time, *range, *bearing]);
        }
        for s in odometry {
            let OdometrySegment { input: UnicycleInput { v, omega }, dt } = s;
            out.extend([*v, *omega, *dt]);
        }
    }
    out
}

#[test]
fn split_then_rejoin_gives_back_the_records() {
    let d = Dataset::from_dir(excerpt()).unwrap();
    for robot in [1, 2] {
        let (input, labels) = split(&d, robot, &FrameOptions::default()).unwrap();
        let back = rejoin(&input, &labels).unwrap();
        assert_eq!(back, d.robot(robot).unwrap().measurements, "robot {robot}");
        assert!(input.clock.synthesized > 0, "the excerpt has unlogged empty frames");
        // Labels are found by (frame time, index) and agree with the records.
        let f = input.frames.iter().find(|f| f.detections.len() >= 2).unwrap();
        let l = labels.get(f.time, 1).unwrap();
        let rec = back.iter().find(|r| r.time == f.detections[1].time && r.range == f.detections[1].range).unwrap();
        assert_eq!(l.barcode, rec.barcode);
        assert_eq!(l.subject, d.subject_of(rec.barcode));
        assert!(labels.get(f.time, f.detections.len()).is_none());
        assert!(labels.get(f.time + 1e-4, 0).is_none(), "the join is by exact frame time");
    }
}

#[test]
fn no_barcode_reaches_the_estimator() {
    let d = Dataset::from_dir(excerpt()).unwrap();
    let (input, labels) = split(&d, 1, &FrameOptions::default()).unwrap();
    let visible = everything_visible(&input);
    assert!(visible.len() > 1000);
    // Changing every label changes nothing the estimator sees.
    let mut relabelled = d.clone();
    for r in &mut relabelled.robots {
        for m in &mut r.measurements {
            m.barcode = 999;
        }
    }
    let (input2, labels2) = split(&relabelled, 1, &FrameOptions::default()).unwrap();
    assert_eq!(input2, input);
    assert_eq!(everything_visible(&input2), visible);
    assert_ne!(labels2, labels);
    assert!(labels2.frames.iter().flat_map(|f| &f.detections).all(|l| l.subject == Subject::Unknown { barcode: 999 }));
    // Nor does moving the ground truth.
    for r in &mut relabelled.robots {
        r.groundtruth = naps_mrclam::Trajectory::new(Vec::new());
    }
    assert_eq!(split(&relabelled, 1, &FrameOptions::default()).unwrap().0, input);
}
