//! The real-data scores on a hand-built five-frame run, every number
//! computed by hand in the comments (the audit: precision, recall, cluster,
//! clutter, ATE and success had no test with a value worked out apart from
//! the code).
#![allow(clippy::unwrap_used)]

use super::*;
use crate::fly::{Assigned, Flown};
use crate::setup::{Draw, Field, Segment, Truth};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, Vec2};
use naps_mrclam::frames::{Detection, Frame, ScanClock};
use naps_mrclam::profile::FieldOfView;
use naps_mrclam::{Dataset, EstimatorInput, GroundTruthPose, RobotLog, Trajectory};

/// Robot 1 stands still at the origin facing +x from t = 1000 to 1050 s.
fn dataset() -> Dataset {
    let samples = (0..=500).map(|k| GroundTruthPose { time: 1000.0 + 0.1 * k as f64, pose: Pose2::identity() });
    Dataset {
        name: "hand".into(),
        barcodes: naps_mrclam::read::parse_barcodes("1 5\n6 63\n7 81\n8 18\n", "Barcodes.dat").unwrap(),
        landmarks: Vec::new(),
        robots: vec![RobotLog {
            id: 1,
            groundtruth: Trajectory::new(samples.collect()),
            odometry: Vec::new(),
            measurements: Vec::new(),
            reports: Default::default(),
        }],
    }
}

/// Tubes T0 (2, 0) and T1 (2, 0.3) form cluster 0; T2 (5, 5) is cluster 2.
fn field() -> Field {
    Field {
        subjects: vec![6, 7, 8],
        positions: vec![Vec2::new(2.0, 0.0), Vec2::new(2.0, 0.3), Vec2::new(5.0, 5.0)],
        cluster: vec![0, 0, 2],
    }
}

/// The start frame (t = 1000) and five flown frames at 1005, 1015, 1025, 1035, 1045 s.
fn input() -> EstimatorInput {
    let frame = |time: f64, n: usize| Frame {
        time,
        synthesized: false,
        detections: vec![Detection { time, range: 2.0, bearing: 0.0 }; n],
        odometry: Vec::new(),
        increment: Pose2::identity(),
    };
    EstimatorInput {
        robot: 1,
        start_time: 1000.0,
        clock: ScanClock { period: 10.0, estimated: false, logged: 6, synthesized: 0 },
        frames: vec![
            frame(1000.0, 0),
            frame(1005.0, 2),
            frame(1015.0, 2),
            frame(1025.0, 2),
            frame(1035.0, 2),
            frame(1045.0, 1),
        ],
        long_holds: 0,
    }
}

/// What each detection is (index 0 is the start frame, not flown).
fn truth() -> Vec<Vec<Truth>> {
    use Truth::*;
    vec![
        vec![],
        vec![Tube(0), Robot],
        vec![Tube(1), Tube(2)],
        vec![Unknown, Unreliable(0)],
        vec![Tube(0), Robot],
        vec![Tube(2)],
    ]
}

fn draw() -> Draw {
    let g = |x: f64, y: f64| Gaussian2::new(Vec2::new(x, y), Mat2::identity() * 0.01).unwrap();
    Draw {
        map: vec![g(2.0, 0.0), g(2.0, 0.3), g(5.0, 5.0)],
        map_tubes: vec![Some(0), Some(1), Some(2)],
        start: Pose2::identity(),
        start_cov: Mat3::identity(),
        jump: None,
    }
}

fn fov() -> FieldOfView {
    FieldOfView {
        bearing_min: -0.6,
        bearing_max: 0.6,
        range_min: 1.0,
        range_max: 9.0,
        bearing_core: [-0.5, 0.5],
        range_core: [1.5, 8.0],
        n: 100,
    }
}

/// The final associations:
/// - 1005: T0 → map 0 (right), robot → map 2 (clutter matched);
/// - 1015: T1 → map 0 (wrong tube, right cluster), T2 → new;
/// - 1025: unknown → map 1 (matched, wrong), unreliable → map 0 (not counted);
/// - 1035: T0 → map 0 (right), robot → new;
/// - 1045: T2 → map 2 (right).
fn flown(poses: [Pose2; 5]) -> Flown {
    use Assigned::*;
    Flown {
        poses: poses.into_iter().map(Some).collect(),
        online: vec![vec![New, New], vec![New, New], vec![New, New], vec![New, New], vec![Map(2)]],
        final_: vec![vec![Map(0), Map(2)], vec![Map(0), New], vec![Map(1), Map(0)], vec![Map(0), New], vec![Map(2)]],
        extinct: false,
        hypotheses: 1,
        ml_switched: vec![false; 5],
    }
}

fn run<'a>(
    dataset: &'a Dataset,
    field: &'a Field,
    input: &'a EstimatorInput,
    truth: &'a [Vec<Truth>],
    segment: &'a Segment,
    draw: &'a Draw,
    fov: &'a FieldOfView,
) -> RunData<'a> {
    RunData { dataset, field, input, truth, segment, draw, max_gap: 0.25, fov }
}

#[test]
fn the_scores_of_a_hand_built_run() {
    let (dataset, field, input, truth, draw, fov) = (dataset(), field(), input(), truth(), draw(), fov());
    let segment = Segment { robot: 1, index: 0, start_frame: 0, end_frame: 5, start_truth: Pose2::identity() };
    let data = run(&dataset, &field, &input, &truth, &segment, &draw, &fov);
    // Poses before 1020 s (ATE from 20 s after the start) do not count; after
    // it the errors against the origin are 0.5, 0.1 and 0.2 m.
    let p = |x: f64, y: f64, th: f64| Pose2::new(x, y, th);
    let a = flown([p(9.0, 9.0, 0.0), p(9.0, 9.0, 0.0), p(0.3, 0.4, 0.0), p(0.0, 0.1, 0.0), p(0.2, 0.0, 0.0)]);
    let o = Pose2::identity();
    let known = flown([o, o, o, o, p(0.1, 0.0, 0.05)]);
    let s = score(&data, &a, Some(&known));
    // Reliable tube detections with the tube mapped: T0, T1, T2, T0, T2 = 5.
    // Matched: T0, robot, T1, unknown, T0, T2 = 6; right tube: 3 (1005, 1035,
    // 1045); right cluster: those and T1 → T0 = 4; robots 2, one matched.
    assert_eq!(
        s.final_,
        Counts { reliable: 5, matched: 6, correct: 3, correct_cluster: 4, robot: 2, robot_matched: 1 }
    );
    assert_eq!(s.final_.precision(), Some(0.5));
    assert_eq!(s.final_.recall(), Some(0.6));
    assert_eq!(s.final_.cluster_precision(), Some(4.0 / 6.0));
    assert_eq!(s.final_.clutter_rate(), Some(0.5));
    // Online: only T2 at 1045 was matched, rightly.
    assert_eq!(
        s.online,
        Counts { reliable: 5, matched: 1, correct: 1, correct_cluster: 1, robot: 2, robot_matched: 0 }
    );
    // ATE = √((0.5² + 0.1² + 0.2²)/3) = √0.1.
    assert!((s.ate.unwrap() - 0.1f64.sqrt()).abs() < 1e-12, "{:?}", s.ate);
    // The end (0.2, 0, 0) is 0.1 m and 0.05 rad from known's, but the final
    // precision over the last 30 s (frames 1015 … 1045: 2 right of 4 matched)
    // is 0.5 < 0.9: no success. Against the truth: 0.2 m ≤ 0.3 m.
    // Cluster precision over the window is 3 of 4 (T1 → T0 is the right
    // cluster, the unknown matched is not): 0.75 < 0.9, no success either.
    assert_eq!((s.success, s.success_tube, s.success_gt), (Some(false), Some(false), true));
    // Every frame sees T0 at range 2 m, bearing 0: no frame without a tube in view.
    assert_eq!((s.unseen_frames, s.unseen_switches), (0, 0));
    assert!(!s.extinct);

    // Right associations in the window (1015 on: T1 → map 1, unknown → new)
    // make it a success; without `known` success is undefined.
    let mut b = a.clone();
    b.final_[1][0] = Assigned::Map(1);
    b.final_[2][0] = Assigned::New;
    let sb = score(&data, &b, Some(&known));
    assert_eq!((sb.success, sb.success_tube), (Some(true), Some(true)));
    assert_eq!(score(&data, &b, None).success, None);
    assert_eq!(score(&data, &b, None).success_tube, None);
    // T1 → map 0 again (the right cluster, the wrong tube) with the unknown
    // left new: window tube precision 2 of 3 < 0.9, cluster 3 of 3 — a
    // success under the second round's rule only.
    let mut e = b.clone();
    e.final_[1][0] = Assigned::Map(0);
    let se = score(&data, &e, Some(&known));
    assert_eq!((se.success, se.success_tube), (Some(true), Some(false)));
    // The same associations 0.31 m off known's end: neither.
    let mut f = e.clone();
    f.poses[4] = Some(p(0.41, 0.0, 0.0));
    assert_eq!(score(&data, &f, Some(&known)).success, Some(false));
    // 0.31 m from known's end and 0.41 m from the truth: neither.
    let mut c = b.clone();
    c.poses[4] = Some(p(0.41, 0.0, 0.0));
    let sc = score(&data, &c, Some(&known));
    assert_eq!((sc.success, sc.success_gt), (Some(false), false));
    // A dead estimator has no ATE.
    let mut d = b;
    d.extinct = true;
    assert_eq!(score(&data, &d, Some(&known)).ate, None);
}

#[test]
fn the_ceiling_in_the_given_map_by_hand() {
    // Every detection is at (2, 0) from the origin, where T0 stands. Reliable
    // tube detections: T0, T1, T2, T0, T2.
    let (dataset, field, input, truth, fov) = (dataset(), field(), input(), truth(), fov());
    let segment = Segment { robot: 1, index: 0, start_frame: 0, end_frame: 5, start_truth: Pose2::identity() };
    let noise = naps_geometry::MeasurementNoise::constant(Mat2::new(0.01, 0.0, 0.0, 1e-4));
    let g = |x: f64, y: f64| Gaussian2::new(Vec2::new(x, y), Mat2::identity() * 0.01).unwrap();
    // The true map: nearest is T0 for all five — right for the two T0s, the
    // right cluster for T1 too.
    let exact = draw();
    let want = Counts { reliable: 5, matched: 5, correct: 2, correct_cluster: 3, robot: 0, robot_matched: 0 };
    assert_eq!(ceiling_given(&run(&dataset, &field, &input, &truth, &segment, &exact, &fov), &noise), want);
    assert_eq!(ceiling(&dataset, &field, &input, &truth, &segment, &noise, 0.25), want);
    // A perturbed map that swapped T0 and T1: the nearest feature now stands
    // for T1 — right for the one T1, the right cluster for T0, T1, T0.
    let swapped = Draw { map: vec![g(2.0, 0.3), g(2.0, 0.0), g(5.0, 5.0)], ..draw() };
    assert_eq!(
        ceiling_given(&run(&dataset, &field, &input, &truth, &segment, &swapped, &fov), &noise),
        Counts { correct: 1, ..want }
    );
    // A phantom where T0 stands (T0's own feature pushed 0.1 m away): nothing is right.
    let phantom = Draw {
        map: vec![g(2.1, 0.0), g(2.0, 0.3), g(5.0, 5.0), g(2.0, 0.0)],
        map_tubes: vec![Some(0), Some(1), Some(2), None],
        ..draw()
    };
    assert_eq!(
        ceiling_given(&run(&dataset, &field, &input, &truth, &segment, &phantom, &fov), &noise),
        Counts { correct: 0, correct_cluster: 0, ..want }
    );
}
