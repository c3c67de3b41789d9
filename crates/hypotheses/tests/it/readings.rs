//! The thesis' open readings as tree options (docs/MODEL.md): one miss
//! factor per measurement or per sweep (`NiFactors`), created features in or
//! out of `C_neg` (`NiFeatures`), and the base simulator's new-feature rule
//! (`NewFeatureRule`), each against a constructed case whose answer is known
//! without the tree; and the one-sweep case, where the two factor readings
//! are the same model and must give the same tree to the bit.
#![allow(clippy::unwrap_used)]

use crate::common;
use common::{diag3, iso, noise};
use naps_geometry::{Footprint, Gaussian2, Mat3, Pose2, RangeBearing, Vec2};
use naps_hypotheses::{
    Association, HypothesisTree, NewFeatureRule, NiFactors, NiFeatures, NiMethod, Scan, Scorer, TreeConfig,
};
use naps_negative_info::FootprintProbability;
use naps_negative_info::exact::Exact;
use naps_negative_info::swept::union_estimate;

fn exact() -> Exact {
    Exact::new(1e-12).unwrap()
}

fn config(factors: NiFactors) -> TreeConfig {
    let mut c = common::config(Scorer::Naps, NiMethod::exact(exact()), noise());
    c.negative_info.factors = factors;
    c
}

/// A tree that is sure of its pose, with `map`, stepped once by `advance`
/// metres with no detection over `sweeps` sweeps: its only child's `C_neg`.
fn c_neg_of_a_blind_step(factors: NiFactors, map: &[Gaussian2], advance: f64, sweeps: usize) -> f64 {
    let cfg = config(factors);
    let sector = cfg.sector;
    let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &Mat3::zeros(), map).unwrap();
    let footprint = Footprint::along_step(sector, advance, sweeps);
    let scan = Scan::swept(Vec::new(), footprint, Vec::new());
    tree.step(&Pose2::new(advance, 0.0, 0.0), &Mat3::zeros(), &scan).unwrap();
    assert_eq!(tree.hypotheses().len(), 1);
    tree.ml().last().negative
}

#[test]
fn per_sweep_factors_are_the_sum_over_the_sweeps() {
    // The robot ends at (4, 0) heading east, certain of it; so each feature's
    // relative Gaussian is its own, shifted by −(4, 0): no tree code needed.
    let map = [iso(14.0, 0.5, 1.0), iso(20.0, -3.0, 2.0), iso(9.0, 2.0, 0.5)];
    let (advance, k) = (4.0, 4);
    let sector = config(NiFactors::PerSweep).sector;
    let footprint = Footprint::along_step(sector, advance, k);
    let v = 0.9; // v_ap: no update before the first term.
    let mut per_sweep = 0.0;
    let mut per_measurement = 0.0;
    for f in &map {
        let rel = Gaussian2::new_unchecked(f.mean - Vec2::new(advance, 0.0), f.cov);
        for a in footprint.apexes() {
            // Sweep i's sector at its apex: the Gaussian seen from there.
            let p = exact().probability(&Gaussian2::new_unchecked(rel.mean - a, rel.cov), &sector);
            per_sweep += (-v * p).ln_1p();
        }
        let union = union_estimate(&exact(), &rel, &footprint).unwrap().value;
        per_measurement += (-v * union).ln_1p();
    }
    let tree_sweep = c_neg_of_a_blind_step(NiFactors::PerSweep, &map, advance, k);
    let tree_measurement = c_neg_of_a_blind_step(NiFactors::PerMeasurement, &map, advance, k);
    // Quadrature to 10⁻¹² per P_f; each term's error is at most v·10⁻¹²/(1 − v·P) < 10⁻¹¹.
    assert!((tree_sweep - per_sweep).abs() < 1e-9, "tree {tree_sweep}, sum over sweeps {per_sweep}");
    assert!((tree_measurement - per_measurement).abs() < 1e-9, "tree {tree_measurement}, union {per_measurement}");
    // Not the same reading: the overlapping sweeps count a feature up to k times.
    assert!(tree_sweep < 1.5 * tree_measurement, "per sweep {tree_sweep}, per measurement {tree_measurement}");
}

/// Per step, the tree's every hypothesis to the bit.
fn snapshot(tree: &HypothesisTree) -> String {
    let mut out = format!("{:?}\n", tree.diagnostics());
    for h in tree.hypotheses() {
        let hist: Vec<String> = h.history().map(|r| format!("{}:{:?}", r.step, r.associations)).collect();
        let (t, l) = (h.total(), h.last());
        out += &format!(
            "{} {:?} {:?} {:?} {:?} {}\n",
            h.rank_score().to_bits(),
            [t.mahalanobis, t.negative, l.mahalanobis, l.negative].map(f64::to_bits),
            h.features(),
            h.state().mean().iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            h.robot_cov().as_slice().iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            hist.join(","),
        );
    }
    out
}

/// A short mission over a row of features, one sweep per step, detections
/// (some missed) from the truth; every step's snapshot.
fn one_sweep_mission(cfg: TreeConfig, swept: bool) -> (Vec<String>, f64) {
    let truth: Vec<Vec2> =
        (0..6).map(|i| Vec2::new(6.0 + 3.0 * i as f64, if i % 2 == 0 { 1.0 } else { -1.5 })).collect();
    let map: Vec<Gaussian2> = truth.iter().map(|t| iso(t[0] + 0.2, t[1] - 0.1, 0.4)).collect();
    let sector = cfg.sector;
    let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(0.3, 0.3, 0.02), &map).unwrap();
    let q = diag3(0.05, 0.05, 0.01);
    let mut robot = Pose2::identity();
    let mut out = Vec::new();
    let mut least = 0.0f64;
    for step in 0..10 {
        let u = Pose2::new(1.5, 0.0, if step % 3 == 0 { 0.02 } else { -0.01 });
        robot = robot.compose(&u);
        let mut zs = Vec::new();
        for (i, t) in truth.iter().enumerate() {
            let rel = robot.to_local(t);
            let (r, b) = (rel.norm(), rel[1].atan2(rel[0]));
            if r < sector.range() && b.abs() < sector.half_angle() && (i + step) % 4 != 0 {
                zs.push(RangeBearing::new(r + 0.01, b - 0.001));
            }
        }
        let scan = match swept {
            true => Scan::swept(zs, Footprint::along_step(sector, u.x, 1), Vec::new()),
            false => Scan::new(zs),
        };
        tree.step(&u, &q, &scan).unwrap();
        out.push(snapshot(&tree));
        least = tree.hypotheses().iter().map(|h| h.last().negative).fold(least, f64::min);
    }
    (out, least)
}

#[test]
fn with_one_sweep_both_factor_readings_give_the_same_tree() {
    for swept in [false, true] {
        for rule in [NewFeatureRule::Always, NewFeatureRule::IfIncompatible] {
            let fly = |factors| one_sweep_mission(TreeConfig { new_feature: rule, ..config(factors) }, swept);
            let (a, least) = fly(NiFactors::PerMeasurement);
            let (b, _) = fly(NiFactors::PerSweep);
            assert_eq!(a, b, "swept footprint {swept}, {rule:?}");
            // Not vacuous: the mission scores negative information.
            assert!(least < -1.0, "{least}");
        }
    }
}

/// One a-priori feature 10 m ahead; a detection on it (compatible) and one
/// 5 m off to the side (compatible with nothing).
fn rule_tree(rule: NewFeatureRule) -> HypothesisTree {
    let mut cfg = TreeConfig { new_feature: rule, ..common::config(Scorer::Pos, common::mc(), noise()) };
    // Both children survive: no pose-similarity prune.
    cfg.bhattacharyya_threshold = 1.0;
    let mut tree =
        HypothesisTree::new(cfg, Pose2::identity(), &diag3(0.05, 0.05, 0.005), &[iso(10.0, 0.0, 0.1)]).unwrap();
    let on = naps_geometry::sensor::observe(&Pose2::identity(), &Vec2::new(10.02, 0.01));
    let off = RangeBearing::new(5.0, 0.3);
    tree.step(&Pose2::identity(), &diag3(1e-3, 1e-3, 1e-4), &Scan::new(vec![on, off])).unwrap();
    tree
}

#[test]
fn the_new_feature_rule_adds_a_feature_only_where_none_is_compatible() {
    // Always: two children, (match, new) and (new, new).
    let always = rule_tree(NewFeatureRule::Always);
    let mut seen: Vec<(Vec<Association>, usize)> =
        always.hypotheses().iter().map(|h| (h.associations_at(1).unwrap().to_vec(), h.state().n_features())).collect();
    seen.sort_by_key(|(_, n)| *n);
    assert_eq!(seen.len(), 2, "{seen:?}");
    assert_eq!(seen[0], (vec![Association::Matched(0), Association::New(1)], 2));
    assert_eq!(seen[1], (vec![Association::New(1), Association::New(2)], 3));
    // The base simulator's rule: the compatible detection's star discards it;
    // the incompatible one still makes a feature.
    let rule = rule_tree(NewFeatureRule::IfIncompatible);
    let mut seen: Vec<(Vec<Association>, usize)> =
        rule.hypotheses().iter().map(|h| (h.associations_at(1).unwrap().to_vec(), h.state().n_features())).collect();
    seen.sort_by_key(|(a, _)| a[0] != Association::Matched(0));
    assert_eq!(seen.len(), 2, "{seen:?}");
    assert_eq!(seen[0], (vec![Association::Matched(0), Association::New(1)], 2));
    assert_eq!(seen[1], (vec![Association::Clutter, Association::New(1)], 2));
}

#[test]
fn created_features_can_be_left_out_of_c_neg() {
    // Step 1 creates a feature 6 m ahead (no a-priori feature is near);
    // step 2 sees nothing while the created feature stays in view.
    let fly = |features| {
        let mut cfg = config(NiFactors::PerMeasurement);
        cfg.negative_info.features = features;
        let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &Mat3::zeros(), &[iso(0.0, 30.0, 0.1)]).unwrap();
        let z = RangeBearing::new(6.0, 0.0);
        let q = diag3(1e-3, 1e-3, 1e-4);
        tree.step(&Pose2::identity(), &q, &Scan::new(vec![z])).unwrap();
        tree.step(&Pose2::identity(), &q, &Scan::new(Vec::new())).unwrap();
        tree.ml().last().negative
    };
    let all = fly(NiFeatures::All);
    // The created feature is in view with P_f ≈ 1: ln(1 − 0.9·P_f) ≈ −2.3.
    assert!(all < -2.0, "{all}");
    assert_eq!(fly(NiFeatures::APriori), 0.0);
}

/// A feature in view and not detected, under the two-state visibility: the
/// step replaced its `v̂` by the chain's after-miss state, so the `v̂` the
/// term used cannot be recovered. The explanation says so (before the fix it
/// divided by `1 − iir_gain` and returned terms that did not sum to the
/// tree's `C_neg`, silently).
#[test]
fn explaining_under_the_two_state_model_is_a_typed_error() {
    let mut cfg = config(NiFactors::PerMeasurement);
    cfg.negative_info.two_state = Some(naps_negative_info::TwoStateVisibility::new(1.0, 0.3, 0.5).unwrap());
    let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &Mat3::zeros(), &[iso(8.0, 0.0, 0.2)]).unwrap();
    let scan = Scan::new(Vec::new());
    tree.step(&Pose2::identity(), &diag3(1e-3, 1e-3, 1e-4), &scan).unwrap();
    assert!(tree.ml().last().negative < -0.1, "the feature was in view: {}", tree.ml().last().negative);
    assert_eq!(tree.explain_negative(0, &scan), Err(naps_hypotheses::ExplainError::TwoStateForgets));
}

/// Per-sweep factors are explained term by term too: the terms sum to the
/// tree's `C_neg` (the IIR filter undone as before).
#[test]
fn per_sweep_terms_are_explained() {
    let map = [iso(14.0, 0.5, 1.0), iso(20.0, -3.0, 2.0), iso(9.0, 2.0, 0.5)];
    let cfg = config(NiFactors::PerSweep);
    let footprint = Footprint::along_step(cfg.sector, 4.0, 4);
    let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &Mat3::zeros(), &map).unwrap();
    let scan = Scan::swept(Vec::new(), footprint, Vec::new());
    tree.step(&Pose2::new(4.0, 0.0, 0.0), &Mat3::zeros(), &scan).unwrap();
    let terms = tree.explain_negative(0, &scan).unwrap();
    let sum: f64 = terms.iter().map(|t| t.term).sum();
    let c_neg = tree.ml().last().negative;
    assert!(terms.len() >= 2 && (sum - c_neg).abs() <= 1e-12 * c_neg.abs().max(1.0), "{sum} vs {c_neg}");
}
