//! The tree's two recorded-data options at the crate boundary:
//! `Children::Best(k)` gives the very tree of `Children::All` whenever no
//! parent has more than `k` gated assignments (and only prunes children
//! otherwise), and `Unmatched::Clutter` adds no feature for the star.
#![allow(clippy::unwrap_used)]

use crate::common;
use common::{diag3, iso, mc, noise};
use naps_geometry::{Gaussian2, Pose2, RangeBearing, Vec2};
use naps_hypotheses::{Association, Children, HypothesisTree, Scan, Scorer, TreeConfig, Unmatched};

/// A cluster of three features 0.3 m apart 8 m ahead, the robot uncertain:
/// every detection gates with every feature.
fn cluster() -> Vec<Gaussian2> {
    vec![iso(8.0, -0.3, 0.1), iso(8.0, 0.0, 0.1), iso(8.0, 0.3, 0.1)]
}

fn scans() -> Vec<Scan> {
    let z = |r: f64, b: f64| RangeBearing::new(r, b);
    vec![
        Scan::new(vec![z(8.0, 0.0), z(8.01, 0.037)]),
        Scan::new(vec![z(7.9, -0.038), z(7.9, 0.0), z(7.91, 0.038)]),
        Scan::new(vec![]),
        Scan::new(vec![z(7.8, 0.039)]),
    ]
}

fn fly(children: Children, unmatched: Unmatched, scorer: Scorer) -> HypothesisTree {
    let cfg = TreeConfig { children, unmatched, ..common::config(scorer, mc(), noise()) };
    let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(0.5, 0.5, 0.05), &cluster()).unwrap();
    let (u, q) = (Pose2::new(0.05, 0.0, 0.0), diag3(0.01, 0.01, 0.002));
    for scan in scans() {
        tree.step(&u, &q, &scan).unwrap();
    }
    tree
}

/// Everything a user can see of a tree: per hypothesis, rank score, robot and history.
fn fingerprint(t: &HypothesisTree) -> Vec<String> {
    t.hypotheses()
        .iter()
        .map(|h| {
            let hist: Vec<String> = h.history().map(|r| format!("{}:{:?}", r.step, r.associations)).collect();
            format!("{:?} {:?} {:?} {}", h.rank_score().to_bits(), h.robot(), h.state().mean(), hist.join(","))
        })
        .collect()
}

#[test]
fn best_k_at_least_the_assignment_count_is_the_full_tree() {
    // The largest scan has 3 measurements × (3 features + star): at most 4·3·2·1 + … < 100 assignments.
    for scorer in [Scorer::Pos, Scorer::Naps] {
        for unmatched in [Unmatched::NewFeature, Unmatched::Clutter] {
            let all = fly(Children::All, unmatched, scorer);
            let best = fly(Children::Best(1000), unmatched, scorer);
            assert_eq!(fingerprint(&all), fingerprint(&best), "{scorer:?} {unmatched:?}");
        }
    }
}

#[test]
fn a_small_k_makes_fewer_children_and_keeps_the_best_child() {
    let all = fly(Children::All, Unmatched::Clutter, Scorer::Pos);
    let best = fly(Children::Best(2), Unmatched::Clutter, Scorer::Pos);
    assert!(best.diagnostics().children < all.diagnostics().children);
    // The well-separated pairings dominate the additive score, so the ML is the same history.
    let hist = |t: &HypothesisTree| t.ml().history().map(|r| r.associations.to_vec()).collect::<Vec<_>>();
    assert_eq!(hist(&all), hist(&best));
}

#[test]
fn clutter_star_adds_no_feature() {
    let cfg = TreeConfig { unmatched: Unmatched::Clutter, ..common::config(Scorer::Pos, mc(), noise()) };
    let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(0.01, 0.01, 0.001), &cluster()).unwrap();
    // One detection far from every feature: only the star gates.
    let scan = Scan::new(vec![RangeBearing::new(3.0, 0.5)]);
    tree.step(&Pose2::identity(), &diag3(1e-3, 1e-3, 1e-4), &scan).unwrap();
    for h in tree.hypotheses() {
        assert_eq!(h.state().n_features(), 3);
        assert_eq!(h.associations_at(1).unwrap(), &[Association::Clutter]);
    }
    // The same under NewFeature grows the map.
    let cfg = common::config(Scorer::Pos, mc(), noise());
    let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(0.01, 0.01, 0.001), &cluster()).unwrap();
    tree.step(&Pose2::identity(), &diag3(1e-3, 1e-3, 1e-4), &scan).unwrap();
    assert_eq!(tree.ml().state().n_features(), 4);
}

#[test]
fn two_state_visibility_follows_the_last_frame() {
    let chain = naps_negative_info::TwoStateVisibility::new(1.0, 0.3, 0.5).unwrap();
    let mut cfg = common::config(Scorer::Naps, mc(), noise());
    cfg.negative_info.two_state = Some(chain);
    cfg.unmatched = Unmatched::Clutter;
    // Two features ahead, well apart; the robot is sure of itself.
    let prior = [iso(6.0, 0.0, 0.05), iso(6.0, 1.5, 0.05)];
    let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(0.01, 0.01, 0.001), &prior).unwrap();
    assert!(tree.ml().features().iter().all(|f| f.visibility == 0.5), "the chain's start, not v_ap");
    // Feature 0 is detected, feature 1 (in view) is not.
    let z0 = naps_geometry::sensor::observe(&Pose2::identity(), &Vec2::new(6.0, 0.0));
    tree.step(&Pose2::identity(), &diag3(1e-3, 1e-3, 1e-4), &Scan::new(vec![z0])).unwrap();
    let ml = tree.ml();
    assert_eq!(ml.associations_at(1).unwrap(), &[Association::Matched(0)]);
    assert_eq!(ml.features()[0].visibility, 1.0);
    assert_eq!(ml.features()[1].visibility, 0.3);
}
