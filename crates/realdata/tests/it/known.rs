//! The known-association EKF as an upper bound, by construction on the
//! committed excerpt (robot 2 of dataset 6, 50 s): an injected pose error and
//! a burst of heavy-tailed range residuals. The first round's `known` (95 %
//! gate, no robust handling) loses its labelled pairs after the pose error and
//! never gets them back; the default one (99.9 % gate, Huber tail, recovery of
//! a drifted state) must recover. Both halves are asserted.
#![allow(clippy::unwrap_used)]

use naps_experiment::tree_config::Prepared;
use naps_geometry::Pose2;
use naps_mrclam::{DATASET6_PROFILE, Dataset, EstimatorInput, FrameOptions, SensorProfile, split};
use naps_realdata::fly::{self, Flown, KnownOptions, Models};
use naps_realdata::setup::{self, Field, Jump, Segment, Truth};
use naps_realdata::{DetectionSet, RealDataOptions, RealEstimator};
use naps_scenario::rng::MissionSeed;
use std::path::Path;

struct Case {
    data: Dataset,
    profile: SensorProfile,
    prep: Prepared,
    field: Field,
    input: EstimatorInput,
    truth: Vec<Vec<Truth>>,
    segment: Segment,
}

fn case() -> Case {
    let data = Dataset::from_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/mrclam/dataset6-excerpt"))
        .unwrap();
    let profile = SensorProfile::from_toml(DATASET6_PROFILE, "embedded").unwrap();
    let o = RealDataOptions::default();
    let prep = Prepared::new(setup::config(&o.base, &profile, o.match_weight)).unwrap();
    let field = Field::of(&data);
    let (input, labels) = split(&data, 2, &FrameOptions::default()).unwrap();
    let truth = setup::truths(&data, &field, &input, &labels, o.max_groundtruth_gap).unwrap();
    // The whole excerpt after its first 2 s as one segment.
    let t0 = input.frames[0].time + 2.0;
    let start_frame = input.frames.partition_point(|f| f.time < t0);
    let end_frame = input.frames.len() - 1;
    let start_truth = data.robot(2).unwrap().groundtruth.pose_at(input.frames[start_frame].time, 0.25).unwrap();
    let segment = Segment { robot: 2, index: 0, start_frame, end_frame, start_truth };
    Case { data, profile, prep, field, input, truth, segment }
}

impl Case {
    /// The exact map and a tight start at the truth.
    fn draw(&self, jump: Option<Jump>) -> setup::Draw {
        let o = RealDataOptions { map_sigma: 0.0, start_sigma: [0.01, 0.005], ..RealDataOptions::default() };
        let mut d = setup::draw(&self.field, &self.segment, &MissionSeed::new(1, 0), &o, &[]);
        d.start = self.segment.start_truth;
        d.jump = jump;
        d
    }

    fn fly(&self, known: KnownOptions, input: &EstimatorInput, draw: &setup::Draw) -> Flown {
        let models = Models {
            prep: &self.prep,
            naps_pd: None,
            profile: &self.profile,
            set: DetectionSet::All,
            children: naps_hypotheses::Children::Best(30),
            unmatched: naps_hypotheses::Unmatched::Clutter,
            known,
        };
        fly::fly(RealEstimator::Known, &models, input, &self.truth, &self.segment, draw, &MissionSeed::new(1, 0))
            .unwrap()
    }

    /// Labelled tube detections and how many were paired, over frames `from..`.
    fn paired(&self, f: &Flown, from: usize) -> (usize, usize) {
        let (mut n, mut k) = (0, 0);
        for (i, a) in f.final_.iter().enumerate().skip(from) {
            for (a, t) in a.iter().zip(&self.truth[self.segment.start_frame + 1 + i]) {
                if matches!(t, Truth::Tube(_)) {
                    n += 1;
                    k += usize::from(matches!(a, fly::Assigned::Map(_)));
                }
            }
        }
        (n, k)
    }

    /// Position error against the truth at the end, metres.
    fn end_error(&self, f: &Flown) -> f64 {
        let t = self.segment.frames(&self.input).last().unwrap().time;
        let g = self.data.robot(2).unwrap().groundtruth.pose_at(t, 0.25).unwrap();
        (f.poses.last().unwrap().unwrap().position() - g.position()).norm()
    }

    /// The frame (counted from the first flown) nearest `s` seconds after the segment's start.
    fn frame_at(&self, s: f64) -> usize {
        let t = self.input.frames[self.segment.start_frame].time + s;
        self.segment.frames(&self.input).partition_point(|f| f.time < t)
    }
}

/// The excerpt's input with 8 s (from 10 s) of Cauchy range errors, scale
/// `scale` m, on every labelled tube detection (a fixed seed).
fn burst(c: &Case, scale: f64) -> EstimatorInput {
    let mut input = c.input.clone();
    let (from, to) = (c.frame_at(10.0), c.frame_at(18.0));
    let mut rng = MissionSeed::new(24, 0).stream(naps_scenario::rng::Purpose::MeasurementNoise);
    for i in from..to {
        let k = c.segment.start_frame + 1 + i;
        for (d, t) in input.frames[k].detections.iter_mut().zip(&c.truth[k]) {
            if matches!(t, Truth::Tube(_)) {
                let u = 0.98 * (naps_scenario::rng::uniform01(&mut rng) - 0.5);
                d.range = (d.range + scale * (std::f64::consts::PI * u).tan()).max(0.2);
            }
        }
    }
    input
}

/// Pairs kept after 30 s (of the labelled detections then) and the end error.
fn after(c: &Case, k: KnownOptions, input: &EstimatorInput, draw: &setup::Draw) -> (usize, usize, f64) {
    let f = c.fly(k, input, draw);
    let (n, p) = c.paired(&f, c.frame_at(30.0));
    (n, p, c.end_error(&f))
}

#[test]
fn the_first_rounds_known_loses_its_pairs_after_a_pose_error_and_the_default_recovers() {
    // A burst of heavy-tailed range residuals (8 s from 10 s), and at 12 s the
    // believed pose jumps by 0.5 m and 0.2 rad (an odometry glitch).
    let c = case();
    let input = burst(&c, 0.3);
    let jump = Jump { frame: c.frame_at(12.0), offset: Pose2::new(0.3, 0.4, 0.2) };
    let (old, new) = (KnownOptions::FIRST_ROUND, KnownOptions::default());
    // Without the jump both pair nearly every labelled detection after 30 s
    // (the burst alone does not unseat either) and end within 0.3 m.
    for k in [old, new] {
        let (n, p, e) = after(&c, k, &input, &c.draw(None));
        assert!(n >= 50, "the excerpt has {n} labelled detections after 30 s");
        assert!(p as f64 >= 0.8 * n as f64 && e < 0.3, "{k:?} without the jump: {p} of {n}, end {e:.2} m");
    }
    let kicked = c.draw(Some(jump));
    // The first round's: after the jump no labelled pair passes its gate again
    // (measured: 0 of 93), and it ends where dead reckoning takes it.
    let (n, p, e) = after(&c, old, &input, &kicked);
    assert!(p as f64 <= 0.1 * n as f64, "the first round's known kept {p} of {n} pairs");
    assert!(e > 0.5, "the first round's known ended {e:.2} m from the truth");
    // The default recovers (measured: 93 of 93, 0.06 m).
    let (n, p, e) = after(&c, new, &input, &kicked);
    assert!(p as f64 >= 0.8 * n as f64, "the default known paired {p} of {n} after the jump");
    assert!(e < 0.3, "the default known ended {e:.2} m from the truth");
}

#[test]
fn the_wider_gate_alone_does_not_recover_from_a_larger_error_the_recovery_does() {
    // The same burst and a 0.5 m / 0.4 rad jump: the 99.9 % gate without the
    // robust handling loses its pairs too (measured 0 of 93); the widening of
    // the drifted state brings them back (93 of 93).
    let c = case();
    let input = burst(&c, 0.3);
    let kicked = c.draw(Some(Jump { frame: c.frame_at(12.0), offset: Pose2::new(0.3, 0.4, 0.4) }));
    let (n, p, _) = after(&c, KnownOptions { gate: 0.999, robust: false }, &input, &kicked);
    assert!(p as f64 <= 0.1 * n as f64, "the 99.9 % gate alone kept {p} of {n}");
    let (n, p, e) = after(&c, KnownOptions::default(), &input, &kicked);
    assert!(p as f64 >= 0.8 * n as f64 && e < 0.3, "the default: {p} of {n}, end {e:.2} m");
}
