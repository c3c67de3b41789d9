//! Frames, the clock, synthesised empty frames and the folded odometry, on constructed cases.

use crate::support;

use naps_geometry::unicycle::UnicycleInput;
use naps_geometry::{Pose2, pose_difference};
use naps_mrclam::read::parse_measurements;
use naps_mrclam::{
    Dataset, FrameOptions, OdometryRecord, clock_times, compose_segments, estimate_period, fold_odometry, group_frames,
    split,
};
use support::{BARCODES, LANDMARKS, scratch};

#[test]
fn detections_within_the_window_form_one_frame() {
    let (m, _) =
        parse_measurements("10.000 63 2.0 0.1\n10.000 81 2.2 0.4\n10.002 5 3.0 -0.2\n10.250 63 2.0 0.1\n", "m")
            .unwrap();
    let frames = group_frames(&m, 0.02);
    assert_eq!(frames.iter().map(|f| (f.0, f.1.len())).collect::<Vec<_>>(), [(10.0, 3), (10.25, 1)]);
    let exact = group_frames(&m, 0.0);
    assert_eq!(exact.len(), 3, "window 0: equal stamps only");
}

#[test]
fn the_period_is_recovered_from_gaps_that_are_multiples() {
    // A 0.25 s camera with ±3 ms jitter; 45 % of the slots unlogged.
    let mut times = Vec::new();
    for k in 0..400u32 {
        if (k * 7919) % 100 < 55 {
            times.push(100.0 + 0.25 * f64::from(k) + 0.003 * ((f64::from(k) * 1.7).sin()));
        }
    }
    let p = estimate_period(&times).unwrap();
    assert!((p - 0.25).abs() < 5e-4, "period {p}");
    assert_eq!(estimate_period(&[1.0, 2.0]), None, "one gap is not enough");
}

#[test]
fn empty_frames_are_synthesised_between_logged_ones() {
    let logged = [1.0, 1.24, 1.98, 2.21];
    let t = clock_times(&logged, 0.245);
    // 1.0 → 1.24: one slot; 1.24 → 1.98 (≈ 3 slots): two synthesised at thirds; 1.98 → 2.21: one.
    let got: Vec<(f64, Option<usize>)> = t.iter().map(|(t, i)| ((t * 1e6).round() / 1e6, *i)).collect();
    assert_eq!(
        got,
        [(1.0, Some(0)), (1.24, Some(1)), (1.486667, None), (1.733333, None), (1.98, Some(2)), (2.21, Some(3))]
    );
}

#[test]
fn a_constant_arc_folds_to_its_closed_form() {
    // v = 0.08 m/s, ω = 0.3 rad/s logged at an irregular ~67 Hz from t = 0 to 3 s.
    let (v, w) = (0.08, 0.3);
    let mut t = 0.0;
    let mut odo = Vec::new();
    let mut k = 0u32;
    while t < 3.0 {
        odo.push(OdometryRecord { time: t, v, omega: w });
        t += 0.012 + 0.006 * f64::from(k % 3);
        k += 1;
    }
    let mut cursor = 0;
    let segs = fold_odometry(&odo, &mut cursor, 0.5, 2.5);
    let total: f64 = segs.iter().map(|s| s.dt).sum();
    assert!((total - 2.0).abs() < 1e-12, "held for {total} s");
    let got = compose_segments(&segs);
    let th = w * 2.0;
    let expected = Pose2::new(v / w * th.sin(), v / w * (1.0 - th.cos()), th);
    assert!(pose_difference(&got, &expected).abs().max() < 1e-12, "{got:?} vs {expected:?}");
    // The next interval continues from the cursor; the last command holds on past the log.
    let more = fold_odometry(&odo, &mut cursor, 2.5, 4.0);
    assert!((more.iter().map(|s| s.dt).sum::<f64>() - 1.5).abs() < 1e-12);
    // Before the first command nothing moves.
    let mut c = 0;
    assert!(fold_odometry(&odo[5..], &mut c, 0.0, odo[5].time).is_empty());
}

#[test]
fn zero_dt_commands_contribute_nothing() {
    let odo = [
        OdometryRecord { time: 0.0, v: 0.1, omega: 0.0 },
        OdometryRecord { time: 1.0, v: 5.0, omega: 3.0 },
        OdometryRecord { time: 1.0, v: 0.1, omega: 0.0 },
    ];
    let mut c = 0;
    let segs = fold_odometry(&odo, &mut c, 0.0, 2.0);
    assert!(segs.iter().all(|s| s.dt > 0.0), "{segs:?}");
    assert!(segs.iter().all(|s| s.input == UnicycleInput::new(0.1, 0.0)));
    let p = compose_segments(&segs);
    assert!((p.x - 0.2).abs() < 1e-12 && p.y.abs() < 1e-12);
}

#[test]
fn split_puts_frames_on_the_clock_and_folds_odometry_per_frame() {
    let meas = "10.000 63 2.0 0.0\n10.001 5 3.0 0.1\n10.250 81 2.2 0.4\n11.000 63 1.9 0.0\n11.250 63 1.85 0.0\n";
    let odo = "9.500 0.1 0.0\n10.600 0.1 0.2\n10.600 0.1 0.0\n12.000 0.0 0.0\n";
    let dir = scratch(
        "split",
        &[
            ("Barcodes.dat", BARCODES),
            ("Landmark_Groundtruth.dat", LANDMARKS),
            ("Robot1_Groundtruth.dat", "9.0 0 0 0\n12.0 0.3 0 0\n"),
            ("Robot1_Odometry.dat", odo),
            ("Robot1_Measurement.dat", meas),
        ],
    );
    let d = Dataset::from_dir(&dir).unwrap();
    assert_eq!(d.robot(1).unwrap().reports[1].dropped, 1, "the repeated odometry stamp");
    let (input, labels) = split(&d, 1, &FrameOptions { period: Some(0.25), ..FrameOptions::default() }).unwrap();
    let times: Vec<(f64, bool, usize)> =
        input.frames.iter().map(|f| ((f.time * 1e6).round() / 1e6, f.synthesized, f.detections.len())).collect();
    assert_eq!(
        times,
        [(10.0, false, 2), (10.25, false, 1), (10.5, true, 0), (10.75, true, 0), (11.0, false, 1), (11.25, false, 1)]
    );
    assert_eq!((input.clock.logged, input.clock.synthesized), (4, 2));
    assert_eq!(input.start_time, 9.5);
    assert_eq!(input.long_holds, 2, "9.5 → 10.6 and 10.6 → 12.0 are held > 0.5 s");
    // Straight at 0.1 m/s throughout (the 0.2 rad/s command was superseded at the same stamp).
    let xs: Vec<f64> = input.frames.iter().map(|f| (f.increment.x * 1e9).round() / 1e9).collect();
    assert_eq!(xs, [0.05, 0.025, 0.025, 0.025, 0.025, 0.025]);
    assert_eq!(labels.frames.len(), input.frames.len());
    assert!(labels.frames[2].detections.is_empty() && labels.frames[3].detections.is_empty());
    // Estimated instead of given: the same clock.
    let (est, _) = split(&d, 1, &FrameOptions::default()).unwrap();
    assert!(est.clock.estimated && (est.clock.period - 0.25).abs() < 1e-9, "{:?}", est.clock);
    let e = split(&d, 2, &FrameOptions::default()).unwrap_err();
    assert!(e.to_string().starts_with("robot = 2"), "{e}");
    let e = split(&d, 1, &FrameOptions { merge_within: -1.0, ..FrameOptions::default() }).unwrap_err();
    assert!(e.to_string().starts_with("merge_within = -1"), "{e}");
}

mod clock {
    use naps_mrclam::{clock_times, estimate_period};
    use proptest::prelude::*;

    proptest! {
        // A fixed seed: a failure is reproducible from the log.
        #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0xdbe17a), failure_persistence: None, ..proptest::test_runner::Config::default() })]
        /// A jittered camera with random unlogged frames: the estimated period is
        /// within 1 % and the clock puts back exactly the dropped slots.
        #[test]
        fn the_clock_recovers_the_dropped_slots(
            period in 0.1..0.5f64,
            jitter in prop::collection::vec(-0.04..0.04f64, 200),
            keep in prop::collection::vec(0.0..1.0f64, 200),
            rate in 0.6..0.9f64,
        ) {
            let mut logged = Vec::new();
            let mut slots = Vec::new();
            for k in 0..200 {
                let t = 50.0 + period * (k as f64 + jitter[k]);
                if k == 0 || k == 199 || keep[k] < rate {
                    logged.push(t);
                    slots.push(true);
                } else {
                    slots.push(false);
                }
            }
            let p = estimate_period(&logged).unwrap();
            prop_assert!((p / period - 1.0).abs() < 0.01, "estimated {p}, true {period}");
            let clock = clock_times(&logged, p);
            prop_assert_eq!(clock.len(), 200);
            let synthesized: Vec<bool> = clock.iter().map(|(_, i)| i.is_some()).collect();
            prop_assert_eq!(synthesized, slots);
        }
    }
}
