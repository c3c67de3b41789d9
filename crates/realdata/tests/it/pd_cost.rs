//! The `naps_pd` miss cost as a number worked out by hand: a profile whose
//! detection counts and burst counts are chosen so that every quantity of
//! `crates/realdata/src/pd.rs` has a short closed form, flown through the
//! real tree (`pd::model` → `HypothesisTree`) with one feature at a known
//! place and (almost) no uncertainty.
//!
//! The hand computation (the cell of the feature: 12 detections in 40
//! opportunities; every other cell 4 in 40; the burst counts 30 of 50 after
//! a detection, 10 of 50 after a miss):
//!
//! ```text
//! P_D              = 12/40                       = 0.3
//! P(d|d₋), P(d|m₋) = 30/50, 10/50                = 0.6, 0.2
//! P(d)             = P(d|m₋)/(1 − P(d|d₋) + P(d|m₋)) = 0.2/0.6 = 1/3
//! table value      = P_D·P(d|d₋)/P(d)            = 0.3·1.8  = 0.54
//! v̂ at the start   = P(d)/P(d|d₋)                = 5/9
//! v̂ after a detect = 1,   after a miss = P(d|m₋)/P(d|d₋) = 1/3
//!
//! miss with no frame before   ln(1 − 5/9·0.54) = ln(1 − P_D)               = ln 0.70
//! miss after a detection      ln(1 − 1·0.54)   = ln(1 − P_D·P(d|d₋)/P(d))  = ln 0.46
//! miss after a miss           ln(1 − 1/3·0.54) = ln(1 − P_D·P(d|m₋)/P(d))  = ln 0.82
//! ```
//!
//! The tree's `C_neg` of each step must be these numbers. The feature's
//! ellipse (σ = 0.1 mm) lies inside one table cell, so the Monte Carlo
//! `E[P_D]` over its 128 points is that cell's value up to rounding; the
//! tolerance 1e-12 is that rounding (128 additions of numbers < 1).
#![allow(clippy::unwrap_used)]

use naps_experiment::tree_config::Prepared;
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Vec2};
use naps_hypotheses::{Association, HypothesisTree, Scan};
use naps_mrclam::profile::Count;
use naps_mrclam::{DATASET6_PROFILE, SensorProfile};
use naps_realdata::{RealDataOptions, pd, setup};

/// Where the feature sits in the robot's frame: the range bin [2.5, 3.0) m
/// and the bearing bin [0.0, 0.1) rad of the profile's table.
const RANGE: f64 = 2.75;
const BEARING: f64 = 0.05;

fn hand_profile() -> SensorProfile {
    let mut p = SensorProfile::from_toml(DATASET6_PROFILE, "embedded").unwrap();
    let d = &mut p.detection;
    let (i, j) = (
        naps_mrclam::profile::DetectionTable::bin(&d.range_edges, RANGE).unwrap(),
        naps_mrclam::profile::DetectionTable::bin(&d.bearing_edges, BEARING).unwrap(),
    );
    for (r, (n, k)) in d.n.iter_mut().zip(d.detected.iter_mut()).enumerate() {
        for (c, (n, k)) in n.iter_mut().zip(k.iter_mut()).enumerate() {
            *n = 40;
            *k = if (r, c) == (i, j) { 12 } else { 4 };
        }
    }
    p.burst.after_detect = Count { n: 50, detected: 30 };
    p.burst.after_miss = Count { n: 50, detected: 10 };
    p
}

#[test]
fn the_naps_pd_miss_cost_is_the_hand_computed_gilbert_chain() {
    let profile = hand_profile();
    let o = RealDataOptions::default();
    let prep = Prepared::new(setup::config(&o.base, &profile, o.match_weight)).unwrap();
    // Robot 2 has no blind bearings in the profile: the table is unmasked.
    let mut cfg = pd::model(&prep, &profile, 2).unwrap();
    cfg.max_hypotheses = 1;
    let tiny = 1e-4;
    let feature = Gaussian2::new_unchecked(
        Vec2::new(RANGE * BEARING.cos(), RANGE * BEARING.sin()),
        Mat2::new(tiny * tiny, 0.0, 0.0, tiny * tiny),
    );
    let still = Mat3::from_diagonal(&naps_geometry::nalgebra::Vector3::new(1e-12, 1e-12, 1e-12));
    let mut tree = HypothesisTree::new(cfg, Pose2::new(0.0, 0.0, 0.0), &still, &[feature]).unwrap();
    let zero = Pose2::new(0.0, 0.0, 0.0);
    let miss = Scan::new(Vec::new());
    let seen = Scan::new(vec![RangeBearing { range: RANGE, bearing: BEARING }]);

    let p_d: f64 = 12.0 / 40.0;
    let (p_dd, p_dm): (f64, f64) = (30.0 / 50.0, 10.0 / 50.0);
    let stationary = p_dm / (1.0 - p_dd + p_dm);
    let expected = [
        ("no frame before", (1.0 - p_d).ln()),
        ("after a detection", (1.0 - p_d * p_dd / stationary).ln()),
        ("after a miss", (1.0 - p_d * p_dm / stationary).ln()),
    ];
    // The closed forms themselves, so a slip in the algebra above shows.
    for ((_, got), want) in expected.iter().zip([0.70f64.ln(), 0.46f64.ln(), 0.82f64.ln()]) {
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }

    tree.step(&zero, &still, &miss).unwrap();
    let c0 = tree.hypotheses()[0].last().negative;
    tree.step(&zero, &still, &seen).unwrap();
    let h = &tree.hypotheses()[0];
    assert_eq!(h.associations_at(2).unwrap(), &[Association::Matched(0)], "the detection matched the feature");
    assert_eq!(h.last().negative, 0.0, "a matched feature costs nothing");
    tree.step(&zero, &still, &miss).unwrap();
    let c1 = tree.hypotheses()[0].last().negative;
    tree.step(&zero, &still, &miss).unwrap();
    let c2 = tree.hypotheses()[0].last().negative;

    for ((what, want), got) in expected.iter().zip([c0, c1, c2]) {
        assert!((got - want).abs() < 1e-12, "miss {what}: the tree's C_neg {got}, by hand {want}");
    }
}
