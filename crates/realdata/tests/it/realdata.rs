//! The recorded-data experiment end to end on the committed excerpt of
//! MRCLAM dataset 6 (50 s of robots 1 and 2): paired draws, the scorer apart
//! from the estimators, determinism across thread counts, and the
//! known-association bound.
#![allow(clippy::unwrap_used)]

use naps_experiment::tree_config::Prepared;
use naps_mrclam::{DATASET6_PROFILE, Dataset, FrameOptions, SensorProfile, split};
use naps_realdata::fly::{self, Models};
use naps_realdata::setup::{self, Field, Truth};
use naps_realdata::{self as realdata, DetectionSet, RealDataOptions, RealEstimator};
use naps_scenario::rng::MissionSeed;
use std::path::Path;

fn data() -> Dataset {
    Dataset::from_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/mrclam/dataset6-excerpt")).unwrap()
}

fn profile() -> SensorProfile {
    SensorProfile::from_toml(DATASET6_PROFILE, "embedded").unwrap()
}

/// Short segments, so the 50 s excerpt holds several.
fn options() -> RealDataOptions {
    RealDataOptions {
        robots: Some(vec![2]),
        seeds: 2,
        horizon: 30.0,
        segment_every: 10.0,
        skip: 5.0,
        estimators: vec![
            RealEstimator::Known,
            RealEstimator::DeadReckoning,
            RealEstimator::Jcbb,
            RealEstimator::Pos,
            RealEstimator::Naps,
            RealEstimator::NapsPd,
        ],
        ..RealDataOptions::default()
    }
}

fn pd() -> Option<&'static realdata::PdModel> {
    Some(&realdata::pd::model)
}

fn json(threads: usize) -> String {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let report = pool.install(|| realdata::run(&data(), &profile(), &options(), pd()).unwrap());
    serde_json::to_string(&report).unwrap()
}

/// Robot 2 of the excerpt, ready to fly: what `realdata::run` builds per robot.
struct Robot2 {
    data: Dataset,
    profile: SensorProfile,
    o: RealDataOptions,
    prep: Prepared,
    field: Field,
    input: naps_mrclam::EstimatorInput,
    truth: Vec<Vec<Truth>>,
}

fn robot2() -> Robot2 {
    let (data, profile, o) = (data(), profile(), options());
    let prep = Prepared::new(setup::config(&o.base, &profile, o.match_weight)).unwrap();
    let field = Field::of(&data);
    let (input, labels) = split(&data, 2, &FrameOptions::default()).unwrap();
    let truth = setup::truths(&data, &field, &input, &labels, o.max_groundtruth_gap).unwrap();
    Robot2 { data, profile, o, prep, field, input, truth }
}

impl Robot2 {
    /// The models of the tree and baselines (no `naps_pd`), all detections given.
    fn models(&self) -> Models<'_> {
        Models {
            prep: &self.prep,
            naps_pd: None,
            profile: &self.profile,
            set: DetectionSet::All,
            children: self.o.children,
            unmatched: self.o.unmatched,
            known: self.o.known,
        }
    }
}

#[test]
fn same_options_same_bytes_on_one_or_two_threads() {
    let one = json(1);
    assert_eq!(one, json(2));
    // And the draws depend on the master seed.
    let other = RealDataOptions { master_seed: 2, ..options() };
    let report = realdata::run(&data(), &profile(), &other, pd()).unwrap();
    assert_ne!(one, serde_json::to_string(&report).unwrap());
}

#[test]
fn every_estimator_flies_the_same_runs_and_the_bounds_hold() {
    let report = realdata::run(&data(), &profile(), &options(), pd()).unwrap();
    let n = options().estimators.len();
    assert!(report.rows.len() >= 2 * n, "at least one segment × 2 seeds: {}", report.rows.len());
    assert_eq!(report.rows.len() % n, 0);
    for run in report.rows.chunks(n) {
        for r in run {
            assert_eq!(
                (r.run, r.robot, r.segment, r.seed, r.frames),
                (run[0].run, run[0].robot, run[0].segment, run[0].seed, run[0].frames)
            );
        }
        let by = |e: RealEstimator| run.iter().find(|r| r.estimator == e).unwrap();
        // The known-association EKF pairs by barcode: every match is right.
        let known = by(RealEstimator::Known).score.final_;
        assert_eq!(known.correct, known.matched);
        assert!(known.matched > 0);
        // Dead reckoning matches nothing.
        assert_eq!(by(RealEstimator::DeadReckoning).score.final_.matched, 0);
        // Every tube detection with a reliable label is counted once per estimator.
        assert_eq!(by(RealEstimator::Pos).score.final_.reliable, known.reliable);
    }
}

#[test]
fn the_estimators_never_see_the_labels() {
    // Fly the tree with the true labels and with every label scrambled: with
    // all detections given, the flight (poses, associations) is the same —
    // only the scorer reads the labels.
    let r = robot2();
    let Robot2 { data, o, field, input, truth, .. } = &r;
    let scrambled: Vec<Vec<Truth>> = truth
        .iter()
        .map(|f| f.iter().enumerate().map(|(j, _)| if j % 2 == 0 { Truth::Robot } else { Truth::Tube(0) }).collect())
        .collect();
    let segment = setup::segments(data, field, input, truth, o).into_iter().next().unwrap();
    let seed = MissionSeed::new(1, 0);
    let draw = setup::draw(field, &segment, &seed, o, &setup::detected_tubes(&segment, truth));
    let models = r.models();
    for e in [RealEstimator::Pos, RealEstimator::Naps, RealEstimator::Jcbb] {
        let a = fly::fly(e, &models, input, truth, &segment, &draw, &seed).unwrap();
        let b = fly::fly(e, &models, input, &scrambled, &segment, &draw, &seed).unwrap();
        assert_eq!(a.poses, b.poses, "{e:?}");
        assert_eq!(a.final_, b.final_, "{e:?}");
    }
    // The landmarks-only oracle does read them (it is labelled an oracle).
    let oracle = Models { set: DetectionSet::Landmarks, ..models };
    let a = fly::fly(RealEstimator::Pos, &oracle, input, truth, &segment, &draw, &seed).unwrap();
    let b = fly::fly(RealEstimator::Pos, &oracle, input, &scrambled, &segment, &draw, &seed).unwrap();
    assert!(a.final_ != b.final_ || a.poses != b.poses);
}

#[test]
fn range_noise_fit_recovers_a_known_law() {
    // Bins whose sd follows σ² = 0.05² + (0.04 r)² exactly give back (0.05, 0.04).
    let mut p = profile();
    for b in &mut p.noise {
        let r = 0.5 * (b.range_lo + b.range_hi);
        b.stats.range_sd = (0.05f64.powi(2) + (0.04 * r).powi(2)).sqrt();
        b.stats.n = 500;
    }
    let (s0, c) = setup::range_noise(&p);
    assert!((s0 - 0.05).abs() < 1e-9 && (c - 0.04).abs() < 1e-9, "{s0} {c}");
}

#[test]
fn bad_options_name_the_field() {
    let o = RealDataOptions { map_sigma: -1.0, ..options() };
    let e = realdata::run(&data(), &profile(), &o, pd()).unwrap_err().to_string();
    assert!(e.contains("map_sigma") && e.contains("-1"), "{e}");
    let o = RealDataOptions { robots: Some(vec![9]), ..options() };
    let e = realdata::run(&data(), &profile(), &o, pd()).unwrap_err().to_string();
    assert!(e.contains('9'), "{e}");
}

#[test]
fn naps_pd_without_its_model_is_an_error_not_a_silent_skip() {
    let e = realdata::run(&data(), &profile(), &options(), None).unwrap_err().to_string();
    assert!(e.contains("naps_pd"), "{e}");
}

#[test]
fn the_calibrated_table_masks_blind_bearings_and_pools_small_cells() {
    let p = profile();
    // Robot 4 is blind right of −0.1 rad: zero there, seen on the left.
    let t4 = realdata::pd::table(&p, 4, 1.0).unwrap();
    assert_eq!(t4.p_detect(2.2, -0.4), 0.0);
    assert!(t4.p_detect(2.2, 0.2) > 0.1);
    // Robot 2 has no mask: a well-populated cell is the profile's own ratio.
    let t2 = realdata::pd::table(&p, 2, 1.0).unwrap();
    let cell = p.detection.cell(3.25, 0.05).unwrap();
    assert!(cell.n >= realdata::pd::MIN_CELL_N);
    assert!((t2.p_detect(3.25, 0.05) - cell.p()).abs() < 1e-12);
    // Outside the field of view, nothing.
    assert_eq!(t2.p_detect(0.5, 0.0), 0.0);
    assert_eq!(t2.p_detect(3.0, 0.7), 0.0);
    // Scaled for the two-state chain, capped at 1.
    let big = realdata::pd::table(&p, 2, 10.0).unwrap();
    assert_eq!(big.p_detect(3.25, 0.05), 1.0);
    // The chain's visibilities from the profile's burst counts.
    let chain = realdata::pd::two_state(&p).unwrap();
    let (dd, dm) = (p.burst.after_detect.p(), p.burst.after_miss.p());
    assert_eq!(chain.after_detection, 1.0);
    assert!((chain.after_miss - dm / dd).abs() < 1e-12);
}

#[test]
fn success_without_the_known_association_ekf_is_absent_not_zero() {
    // Success is judged against `known`'s end pose: a run without `known`
    // has no success, and the table says so instead of printing 0 %.
    let without = RealDataOptions { estimators: vec![RealEstimator::Pos, RealEstimator::Naps], ..options() };
    let report = realdata::run(&data(), &profile(), &without, pd()).unwrap();
    assert!(!report.rows.is_empty());
    assert!(report.rows.iter().all(|r| r.score.success.is_none()));
    assert!(report.summaries.iter().all(|s| s.success.n == 0));
    assert!(report.paired.iter().all(|p| p.success.n() == 0));
    let table = report.table();
    assert!(table.contains("success — (needs known)"), "{table}");
    // With `known` every run has one.
    let with = realdata::run(&data(), &profile(), &options(), pd()).unwrap();
    assert!(with.rows.iter().all(|r| r.score.success.is_some()));
}

#[test]
fn the_reliability_diagram_counts_every_opportunity_once_per_model() {
    use naps_realdata::reliability::{BINS, Occluded, reliability};
    let keep = reliability(&data(), &profile(), None, Occluded::Keep).unwrap();
    let drop = reliability(&data(), &profile(), None, Occluded::Drop).unwrap();
    assert!(keep.opportunities > 500, "{}", keep.opportunities);
    assert_eq!(drop.occluded, 0);
    assert_eq!(drop.opportunities + keep.occluded, keep.opportunities);
    assert!(drop.detected <= keep.detected);
    for r in [&keep, &drop] {
        // scalar, table, two_state, conditional, and its leave-one-robot-out (two robots here).
        assert_eq!(r.models.len(), 5);
        for m in &r.models {
            assert_eq!(m.bins.len(), BINS);
            let n: u64 = m.bins.iter().map(|b| b.observed.n).sum();
            let k: u64 = m.bins.iter().map(|b| b.observed.successes).sum();
            assert_eq!((n, k), (r.opportunities, r.detected), "{}", m.model);
            for (i, b) in m.bins.iter().enumerate().filter(|(_, b)| b.observed.n > 0) {
                let (lo, hi) = (i as f64 / BINS as f64, (i + 1) as f64 / BINS as f64);
                assert!(b.predicted >= lo - 1e-12 && b.predicted <= hi + 1e-12, "{} bin {i}: {}", m.model, b.predicted);
            }
            // Brier of a prediction in [0, 1] against 0/1 lies in [0, 1];
            // a constant prediction p has Brier p² + (1 − 2p)·rate.
            assert!((0.0..=1.0).contains(&m.brier));
        }
        let scalar = &r.models[0];
        let rate = r.detected as f64 / r.opportunities as f64;
        let p = scalar.mean_predicted;
        let only: Vec<_> = scalar.bins.iter().filter(|b| b.observed.n > 0).collect();
        if only.len() == 1 {
            assert!((scalar.brier - (p * p + (1.0 - 2.0 * p) * rate)).abs() < 1e-9);
        }
    }
}

#[test]
fn a_switch_of_the_ml_lineage_is_seen_in_the_tree_and_never_in_one_filter() {
    // ml_switched[i]: the ML's history before frame i is not the previous
    // ML's. A single filter only appends to its one history; the tree, from
    // an uncertain start among look-alike clusters, changes its mind.
    let r = robot2();
    let Robot2 { data, o, field, input, truth, .. } = &r;
    let models = r.models();
    let mut tree_switches = 0;
    for segment in setup::segments(data, field, input, truth, o) {
        for r in 0..2 {
            let seed = MissionSeed::new(1, r);
            let draw = setup::draw(field, &segment, &seed, o, &setup::detected_tubes(&segment, truth));
            for e in [RealEstimator::Known, RealEstimator::Jcbb, RealEstimator::Pos] {
                let f = fly::fly(e, &models, input, truth, &segment, &draw, &seed).unwrap();
                assert_eq!(f.ml_switched.len(), f.poses.len(), "{e:?}");
                assert!(!f.ml_switched.first().copied().unwrap_or(false), "{e:?}: no switch at the first frame");
                let n = f.ml_switched.iter().filter(|s| **s).count();
                if e == RealEstimator::Pos {
                    tree_switches += n;
                } else {
                    assert_eq!(n, 0, "{e:?}");
                }
            }
        }
    }
    assert!(tree_switches > 0, "the tree never switched lineage");
}
