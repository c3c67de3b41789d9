//! The tree on constructed cases: branch counts, the thesis' Figure 3-1,
//! Bhattacharyya pruning, the ML hypothesis, and an unambiguous world.
#![allow(clippy::unwrap_used)]

use crate::common;
use common::{diag3, iso, mc, noise};
use naps_ekf::{Pairing, SlamState};
use naps_geometry::sensor::observe;
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Sector, Vec2, chi2_quantile};
use naps_hypotheses::{Association, HypothesisTree, NiMethod, Scan, Scorer, TreeConfig};
use naps_negative_info::exact::Exact;
use proptest::prelude::*;

fn config(scorer: Scorer, method: NiMethod) -> TreeConfig {
    common::config(scorer, method, noise())
}

fn exact() -> NiMethod {
    NiMethod::exact(Exact::new(1e-9).unwrap())
}

/// Zero-motion step with a negligible odometry noise.
fn still() -> (Pose2, Mat3) {
    (Pose2::identity(), diag3(1e-6, 1e-6, 1e-8))
}

/// The thesis' Figure 3-1: one detection, two a-priori features ahead on the
/// robot's axis, the robot uncertain along the axis only. Matching the
/// detection to the near feature X1 moves the robot back, so X2 falls out of
/// range: no negative information ("h2" of the figure). Matching it to X2
/// moves the robot forward, so X1 sits in the footprint unseen ("h1"). POS
/// cannot tell them apart: same innovation magnitude, same `S`, one match.
#[test]
fn figure_3_1_naps_prefers_the_hypothesis_without_negative_information() {
    let prior = [iso(10.0, 0.0, 0.1), iso(20.0, 0.0, 0.1)];
    let robot_cov = diag3(10.0, 0.01, 0.001);
    let z = Scan::new(vec![RangeBearing::new(15.0, 0.0)]);
    let (u, q) = still();
    let ranked = |scorer: Scorer, method: NiMethod| {
        let mut tree = HypothesisTree::new(config(scorer, method), Pose2::identity(), &robot_cov, &prior).unwrap();
        let report = tree.step(&u, &q, &z).unwrap();
        assert_eq!(report.children, 3, "X1, X2 and the star");
        let score_of = |f: Option<usize>| {
            tree.hypotheses()
                .iter()
                .find(|h| {
                    h.associations_at(1).unwrap()[0]
                        == match f {
                            Some(f) => Association::Matched(f),
                            None => Association::New(2),
                        }
                })
                .map(|h| (h.rank_score(), *h.total()))
                .unwrap()
        };
        (score_of(Some(0)), score_of(Some(1)), score_of(None))
    };
    // POS: the two matched hypotheses tie exactly, and beat the null by ≈ λ.
    let ((h2, t2), (h1, t1), (null, _)) = ranked(Scorer::Pos, exact());
    assert_eq!(h1, h2, "POS ties h1 and h2");
    assert_eq!(t1.mahalanobis, t2.mahalanobis);
    assert!(h1 > null + 11.0);
    // NAPS: h2 (X1 matched, X2 out of range) above h1 (X2 matched, X1 unseen in view).
    for method in [exact(), mc()] {
        let ((h2, t2), (h1, t1), _) = ranked(Scorer::Naps, method);
        assert!(h2 > h1 + 1.0, "NAPS ranks h2 ({h2}) above h1 ({h1})");
        assert!(t2.negative > -1e-3, "h2 has no NI: {}", t2.negative);
        // X1 surely in view and unseen: ln(1 − 0.9·P) with P ≈ 1.
        assert!(t1.negative < 0.9 * (1.0f64 - 0.9).ln(), "h1 pays for the unseen X1: {}", t1.negative);
    }
}

/// An independent count of the children: every assignment of the
/// measurements to distinct features or the star whose pairings pass the
/// individual and joint gates, computed with the EKF's public API.
fn brute_force_children(state: &SlamState, scan: &Scan) -> usize {
    let r = noise();
    let n = state.n_features();
    let m = scan.measurements.len();
    let ic = chi2_quantile(2, 0.95).unwrap();
    let mut count = 0;
    let mut assignment = vec![usize::MAX; m];
    fn rec(j: usize, a: &mut Vec<usize>, n: usize, f: &mut dyn FnMut(&[usize])) {
        if j == a.len() {
            f(a);
            return;
        }
        for c in 0..=n {
            // c == n is the star.
            if c < n && a[..j].contains(&c) {
                continue;
            }
            a[j] = c;
            rec(j + 1, a, n, f);
        }
    }
    rec(0, &mut assignment, n, &mut |a: &[usize]| {
        let pairings: Vec<Pairing> = a
            .iter()
            .enumerate()
            .filter(|&(_, &f)| f < n)
            .map(|(j, &f)| Pairing { feature: f, z: scan.measurements[j] })
            .collect();
        for p in &pairings {
            let pm = state.predict_measurement(p.feature, &r).unwrap();
            if pm.mahalanobis_sq(&p.z).unwrap() > ic {
                return;
            }
        }
        if !pairings.is_empty() {
            let ji = state.joint_innovation(&pairings, &r).unwrap();
            let gate = chi2_quantile(2 * pairings.len(), 0.95).unwrap();
            if ji.mahalanobis_sq() > gate {
                return;
            }
        }
        count += 1;
    });
    count
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, rng_seed: proptest::test_runner::RngSeed::Fixed(0x51ffd3), failure_persistence: None, ..ProptestConfig::default() })]

    /// The tree's children are exactly the gated joint assignments.
    #[test]
    fn branch_count_matches_brute_force(
        fs in proptest::collection::vec((5.0f64..18.0, -6.0f64..6.0), 2..6),
        zs in proptest::collection::vec((6.0f64..18.0, -0.35f64..0.35), 1..4),
        sx in 0.5f64..6.0, sy in 0.5f64..6.0, st in 0.005f64..0.05,
        fsig in 0.2f64..1.5,
    ) {
        let prior: Vec<Gaussian2> = fs.iter().map(|&(x, y)| iso(x, y, fsig)).collect();
        let robot_cov = diag3(sx, sy, st);
        let scan = Scan::new(zs.iter().map(|&(r, b)| RangeBearing::new(r, b)).collect());
        let (u, q) = still();
        let mut tree = HypothesisTree::new(config(Scorer::Pos, exact()), Pose2::identity(), &robot_cov, &prior).unwrap();
        // The tree predicts before branching; so does the reference.
        let mut state = SlamState::new(Pose2::identity(), &robot_cov).unwrap();
        for g in &prior { state.add_prior_feature(g).unwrap(); }
        state.predict(&u, &q).unwrap();
        let expected = brute_force_children(&state, &scan);
        let report = tree.step(&u, &q, &scan).unwrap();
        prop_assert_eq!(report.children, expected);
        prop_assert!(report.survivors <= expected.min(30));
    }

    /// The ML hypothesis is never pruned: whatever the cap and the
    /// Bhattacharyya threshold, the top child of one step is the same.
    #[test]
    fn ml_survives_any_pruning(
        fs in proptest::collection::vec((5.0f64..18.0, -6.0f64..6.0), 2..6),
        zs in proptest::collection::vec((6.0f64..18.0, -0.35f64..0.35), 1..3),
        sx in 0.5f64..6.0, sy in 0.5f64..6.0,
        scorer in prop_oneof![Just(Scorer::Pos), Just(Scorer::Naps), Just(Scorer::Ums)],
    ) {
        let prior: Vec<Gaussian2> = fs.iter().map(|&(x, y)| iso(x, y, 0.7)).collect();
        let robot_cov = diag3(sx, sy, 0.02);
        let scan = Scan::new(zs.iter().map(|&(r, b)| RangeBearing::new(r, b)).collect());
        let (u, q) = still();
        let top = |h: usize, bc: f64| {
            let mut c = config(scorer, mc());
            c.max_hypotheses = h;
            c.bhattacharyya_threshold = bc;
            let mut tree = HypothesisTree::new(c, Pose2::identity(), &robot_cov, &prior).unwrap();
            tree.step(&u, &q, &scan).unwrap();
            (tree.ml().rank_score(), tree.ml().associations_at(1).map(<[Association]>::to_vec))
        };
        let reference = top(1000, 1.0);
        prop_assert_eq!(top(1, 1.0), reference.clone());
        prop_assert_eq!(top(30, 0.729), reference.clone());
        prop_assert_eq!(top(3, 1e-9), reference);
    }

    /// `parents()` names each survivor's parent: the survivor's history is
    /// the parent's plus this step's associations, and its score terms are
    /// the parent's plus this step's (a wrong index would pair a child with
    /// a sibling's parent, whose history or totals differ).
    #[test]
    fn parents_name_each_survivors_parent(
        fs in proptest::collection::vec((5.0f64..18.0, -6.0f64..6.0), 3..7),
        zs in proptest::collection::vec((6.0f64..18.0, -0.35f64..0.35), 1..4),
        sx in 0.5f64..6.0, sy in 0.5f64..6.0,
        scorer in prop_oneof![Just(Scorer::Pos), Just(Scorer::Naps)],
        cap in 2usize..12,
    ) {
        let prior: Vec<Gaussian2> = fs.iter().map(|&(x, y)| iso(x, y, 0.7)).collect();
        let scan = Scan::new(zs.iter().map(|&(r, b)| RangeBearing::new(r, b)).collect());
        let (u, q) = still();
        let mut c = config(scorer, mc());
        c.max_hypotheses = cap;
        let mut tree = HypothesisTree::new(c, Pose2::identity(), &diag3(sx, sy, 0.02), &prior).unwrap();
        prop_assert_eq!(tree.parents(), &[0][..]);
        let history = |h: &naps_hypotheses::Hypothesis, upto: u32| -> Vec<(u32, Vec<Association>)> {
            h.history().filter(|s| s.step <= upto).map(|s| (s.step, s.associations.to_vec())).collect()
        };
        for step in 1..=3u32 {
            let before = tree.hypotheses().to_vec();
            tree.step(&u, &q, &scan).unwrap();
            prop_assert_eq!(tree.parents().len(), tree.hypotheses().len());
            for (child, &p) in tree.hypotheses().iter().zip(tree.parents()) {
                prop_assert!(p < before.len(), "parent {} of {}", p, before.len());
                let parent = &before[p];
                prop_assert_eq!(history(child, step - 1), history(parent, step - 1));
                prop_assert_eq!(child.total().matches, parent.total().matches + child.last().matches);
                prop_assert_eq!(child.total().mahalanobis, parent.total().mahalanobis + child.last().mahalanobis);
            }
        }
    }
}

/// Two a-priori features at (almost) the same place: matching either gives
/// (almost) the same robot pose, so the Bhattacharyya test prunes one — the
/// lower-scoring one.
#[test]
fn bhattacharyya_keeps_the_better_of_two_identical_poses() {
    let prior = [iso(10.0, 0.02, 0.5), iso(10.0, 0.0, 0.5)];
    let robot_cov = diag3(2.0, 2.0, 0.01);
    // The measurement points exactly at feature 1: its innovation is smaller.
    let z = observe(&Pose2::identity(), &Vec2::new(10.0, 0.0));
    let scan = Scan::new(vec![z]);
    let (u, q) = still();
    let mut tree = HypothesisTree::new(config(Scorer::Pos, exact()), Pose2::identity(), &robot_cov, &prior).unwrap();
    let report = tree.step(&u, &q, &scan).unwrap();
    assert_eq!(report.children, 3);
    assert_eq!(report.diagnostics.bhattacharyya_prunes, 1);
    let matched: Vec<_> = tree.hypotheses().iter().map(|h| h.associations_at(1).unwrap()[0]).collect();
    assert!(matched.contains(&Association::Matched(1)), "the better match survives: {matched:?}");
    assert!(!matched.contains(&Association::Matched(0)), "the worse one is pruned: {matched:?}");
    assert_eq!(tree.ml().associations_at(1).unwrap()[0], Association::Matched(1));
}

/// An irregular field seen from a well-known start: the true association
/// history is the ML at the end, under every scorer.
#[test]
fn unambiguous_world_ends_with_the_true_association_as_ml() {
    let truth = [
        Vec2::new(12.0, 1.0),
        Vec2::new(20.0, -4.0),
        Vec2::new(31.0, 3.5),
        Vec2::new(38.0, -1.0),
        Vec2::new(47.0, 2.0),
    ];
    let prior: Vec<Gaussian2> = truth.iter().map(|t| iso(t[0] + 0.3, t[1] - 0.2, 0.5)).collect();
    let robot_cov = diag3(1.0, 1.0, 0.02);
    let q = diag3(0.1, 0.1, 1f64.to_radians());
    let sector = Sector::new(20.0, std::f64::consts::FRAC_PI_8).unwrap();
    for scorer in Scorer::ALL {
        let mut tree = HypothesisTree::new(config(scorer, mc()), Pose2::identity(), &robot_cov, &prior).unwrap();
        let mut pose = Pose2::identity();
        let u = Pose2::new(2.0, 0.0, 0.0);
        let mut sources = Vec::new();
        for step in 1..=20u32 {
            pose = pose.compose(&u);
            let mut found: Vec<(RangeBearing, usize)> = truth
                .iter()
                .enumerate()
                .filter(|(_, f)| sector.contains(&pose, f))
                .map(|(k, f)| (observe(&pose, f), k))
                .collect();
            found.sort_by(|a, b| a.0.bearing.total_cmp(&b.0.bearing));
            let scan = Scan::new(found.iter().map(|(z, _)| *z).collect());
            tree.step(&u, &q, &scan).unwrap();
            if !found.is_empty() {
                sources.push((step, found.iter().map(|(_, k)| *k).collect::<Vec<_>>()));
            }
        }
        assert!(!sources.is_empty());
        let ml = tree.ml();
        let history: Vec<_> = ml.history().collect();
        assert_eq!(history.len(), sources.len(), "{scorer}");
        for (rec, (step, ks)) in history.iter().rev().zip(&sources) {
            assert_eq!(rec.step, *step);
            let want: Vec<Association> = ks.iter().map(|&k| Association::Matched(k)).collect();
            assert_eq!(&*rec.associations, &want[..], "{scorer} at step {step}");
        }
        assert!(ml.robot().position().metric_distance(&pose.position()) < 0.5, "{scorer}");
    }
}

/// A scan whose sweep indices do not fit its footprint is refused with the
/// offending value, and the tree is left as it was.
#[test]
fn a_scan_with_bad_sweep_indices_is_refused() {
    use naps_geometry::Footprint;
    use naps_hypotheses::TreeError;
    let prior = [iso(10.0, 0.0, 0.1)];
    let mut tree =
        HypothesisTree::new(config(Scorer::Naps, mc()), Pose2::identity(), &diag3(0.1, 0.1, 0.01), &prior).unwrap();
    let (u, q) = still();
    let fp = Footprint::along_step(Sector::new(20.0, std::f64::consts::FRAC_PI_8).unwrap(), 2.0, 4);
    let z = vec![RangeBearing::new(10.0, 0.0)];
    let too_few = Scan::swept(z.clone(), fp, vec![]);
    assert!(tree.clone().step(&u, &q, &too_few).is_ok(), "no indices: the last sweep for all");
    for (sweeps, value, rule) in [
        (vec![4], 4.0, "must index a sweep of the scan's footprint"),
        (vec![0, 1], 2.0, "must be empty or one sweep index per measurement"),
    ] {
        let err = tree.step(&u, &q, &Scan::swept(z.clone(), fp, sweeps)).unwrap_err();
        assert_eq!(err, TreeError::Config { field: "scan.sweeps", value, rule });
        assert_eq!(tree.step_count(), 0, "the tree is unchanged");
        assert_eq!(tree.hypotheses().len(), 1);
    }
}

/// The tree checks its measurement noise as the baselines and the particle
/// filter do (`MeasurementNoise::validate`): a NaN or an asymmetric `R` is an
/// error at construction, not NaN scores later.
#[test]
fn a_broken_measurement_noise_is_refused_at_construction() {
    let prior = [common::iso(10.0, 0.0, 0.5)];
    for (r, what) in [
        (Mat2::new(f64::NAN, 0.0, 0.0, 1e-6), "noise.r"),
        (Mat2::new(1e-3, 1e-4, 0.0, 1e-6), "noise.r asymmetry (r[0][1] − r[1][0])"),
    ] {
        let cfg = common::config(Scorer::Naps, common::mc(), r);
        let err = HypothesisTree::new(cfg, Pose2::identity(), &common::diag3(0.1, 0.1, 0.01), &prior).unwrap_err();
        assert!(err.to_string().contains(what), "{err}");
        assert!(matches!(err, naps_hypotheses::TreeError::Geometry(_)), "{err:?}");
    }
}
