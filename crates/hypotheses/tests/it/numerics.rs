//! Numerical trouble in the tree: a feature at the robot's position, a
//! singular individual or joint innovation covariance, scores that overflow,
//! huge coordinates and covariances, non-finite inputs. Each must reject the
//! branch (or the step) with a counted diagnostic or an error value — never a
//! panic, never a NaN score, never an asymmetric covariance.
#![allow(clippy::unwrap_used, clippy::panic)]

use crate::common;
use common::{config, noise};
use naps_geometry::sensor::observe;
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Vec2};
use naps_hypotheses::{Diagnostics, GridSettings, HypothesisTree, NiMethod, Scan, Scorer, TreeConfig, TreeError};
use naps_negative_info::exact::Exact;
use naps_negative_info::monte_carlo::MonteCarlo;

fn methods() -> Vec<NiMethod> {
    vec![
        NiMethod::monte_carlo(MonteCarlo::new(128, 20110509, 0.95).unwrap()),
        NiMethod::exact(Exact::new(1e-6).unwrap()),
        NiMethod::Grid(GridSettings {
            cell: 1.0,
            confirm_detections: 1,
            prior_scans: 10.0,
            min: Vec2::new(-40.0, -40.0),
            max: Vec2::new(40.0, 40.0),
        }),
    ]
}

/// Every (scorer, method) pair the tree supports.
fn configs(measurement_noise: Mat2) -> Vec<TreeConfig> {
    let mut out = Vec::new();
    for scorer in Scorer::ALL {
        for method in methods() {
            out.push(config(scorer, method, measurement_noise));
        }
    }
    out
}

fn gaussian(x: f64, y: f64, var: f64) -> Gaussian2 {
    Gaussian2::new_unchecked(Vec2::new(x, y), Mat2::new(var, 0.0, 0.0, var))
}

fn diag3(a: f64, b: f64, c: f64) -> Mat3 {
    Mat3::new(a, 0.0, 0.0, 0.0, b, 0.0, 0.0, 0.0, c)
}

/// What must hold after any step: a non-empty tree, finite ranking scores
/// and score terms, covariances exactly symmetric with non-negative
/// variances, finite means, beliefs that sum to one.
fn assert_sane(tree: &HypothesisTree, what: &str) {
    assert!(!tree.hypotheses().is_empty(), "{what}: empty tree");
    for (rank, h) in tree.hypotheses().iter().enumerate() {
        assert!(h.rank_score().is_finite(), "{what}: hypothesis {rank} ranks {}", h.rank_score());
        let t = h.total();
        assert!(t.mahalanobis.is_finite() && t.negative.is_finite(), "{what}: hypothesis {rank} terms {t:?}");
        h.state().check_covariance().unwrap_or_else(|e| panic!("{what}: hypothesis {rank}: {e}"));
        assert!(
            h.state().mean().iter().all(|v| v.is_finite()),
            "{what}: hypothesis {rank} mean {:?}",
            h.state().mean()
        );
    }
    for w in tree.hypotheses().windows(2) {
        assert!(w[0].rank_score() >= w[1].rank_score(), "{what}: not ranked");
    }
    let beliefs = tree.beliefs();
    assert!((beliefs.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{what}: beliefs {beliefs:?}");
}

fn sum(d: &Diagnostics) -> u64 {
    d.entries().iter().map(|(_, v)| v).sum()
}

/// A prior feature exactly at the robot: its range is 0, the measurement
/// Jacobian does not exist, so its prediction fails — counted as a gate
/// failure, once per step with measurements; the other feature is matched.
#[test]
fn a_feature_at_the_robot_is_a_counted_gate_failure() {
    let prior = [gaussian(0.0, 0.0, 1.0), gaussian(10.0, 0.0, 0.01)];
    for cfg in configs(noise()) {
        let what = format!("{} / {}", cfg.scorer, cfg.negative_info.method.name());
        let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(0.01, 0.01, 1e-4), &prior).unwrap();
        let z = observe(&Pose2::identity(), &Vec2::new(10.0, 0.0));
        let scan = Scan::new(vec![z]);
        let report = tree.step(&Pose2::identity(), &diag3(0.0, 0.0, 0.0), &scan).unwrap();
        assert_eq!(report.diagnostics.gate_failures, 1, "{what}: {report:?}");
        assert_eq!(report.children, 2, "{what}: the match to feature 1 and the star");
        assert_sane(&tree, &what);
        // A scan without measurements predicts nothing: no failure.
        let report = tree.step(&Pose2::identity(), &diag3(0.0, 0.0, 0.0), &Scan::default()).unwrap();
        assert_eq!(report.diagnostics.gate_failures, 0, "{what}");
        assert_sane(&tree, &what);
        assert_eq!(tree.diagnostics().gate_failures, 1, "{what}");
    }
}

/// No uncertainty anywhere and no measurement noise: every innovation
/// covariance is the zero matrix, so no measurement can be gated. Each
/// measurement is exactly its feature's prediction, so neither feature can
/// be ruled out before its (singular) covariance is formed: at least one
/// counted failure per (a-priori feature, measurement) and step; the star
/// branch alone survives.
#[test]
fn a_zero_covariance_state_with_zero_noise_is_counted_not_nan() {
    let prior = [gaussian(10.0, 0.0, 0.0), gaussian(12.0, 2.0, 0.0)];
    for cfg in configs(Mat2::zeros()) {
        let what = format!("{} / {}", cfg.scorer, cfg.negative_info.method.name());
        let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &Mat3::zeros(), &prior).unwrap();
        let z = prior.iter().map(|f| observe(&Pose2::identity(), &f.mean)).collect();
        let scan = Scan::new(z);
        let mut total = 0;
        for _ in 1..=3 {
            let report = tree.step(&Pose2::identity(), &Mat3::zeros(), &scan).unwrap();
            assert!(report.diagnostics.gate_failures >= 4, "{what}: {report:?}");
            assert_eq!(report.children, 1, "{what}: only the star branch: {report:?}");
            assert_eq!(report.diagnostics.joint_failures, 0, "{what}");
            total += report.diagnostics.gate_failures;
            assert_sane(&tree, &what);
        }
        assert_eq!(tree.diagnostics().gate_failures, total, "{what}: {:?}", tree.diagnostics());
    }
}

/// Each innovation covariance is positive definite, but the joint one is
/// singular: the robot's position is uncertain (heading exactly known), the
/// features and the sensor are exact, so two measurements share the robot's
/// two degrees of freedom and `S_J` (4 × 4) has rank 2. Every number is a
/// binary fraction, so the Cholesky pivot is exactly 0: a counted joint
/// failure; the single matches and the star survive.
#[test]
fn a_singular_joint_innovation_covariance_is_a_counted_joint_failure() {
    let prior = [gaussian(8.0, 0.0, 0.0), gaussian(0.0, 8.0, 0.0)];
    for cfg in configs(Mat2::zeros()) {
        let what = format!("{} / {}", cfg.scorer, cfg.negative_info.method.name());
        let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(1.0, 1.0, 0.0), &prior).unwrap();
        let z = [observe(&Pose2::identity(), &Vec2::new(8.0, 0.0)), observe(&Pose2::identity(), &Vec2::new(0.0, 8.0))];
        let scan = Scan::new(z.to_vec());
        let report = tree.step(&Pose2::identity(), &Mat3::zeros(), &scan).unwrap();
        assert_eq!(report.diagnostics.joint_failures, 1, "{what}: {report:?}");
        assert_eq!(report.diagnostics.gate_failures, 0, "{what}");
        assert_eq!(report.children, 3, "{what}: (f0, *), (*, f1), (*, *)");
        assert_sane(&tree, &what);
    }
}

/// A match weight so large that two matches overflow the score to +inf:
/// that child is rejected and counted; one match alone is finite.
#[test]
fn an_overflowing_score_is_a_counted_rejection() {
    let prior = [gaussian(8.0, 0.0, 0.01), gaussian(8.0, 3.0, 0.01)];
    for mut cfg in configs(noise()) {
        cfg.match_weight = f64::MAX;
        let what = format!("{} / {}", cfg.scorer, cfg.negative_info.method.name());
        let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(0.01, 0.01, 1e-6), &prior).unwrap();
        let z = [observe(&Pose2::identity(), &Vec2::new(8.0, 0.0)), observe(&Pose2::identity(), &Vec2::new(8.0, 3.0))];
        let scan = Scan::new(z.to_vec());
        let report = tree.step(&Pose2::identity(), &diag3(1e-6, 1e-6, 1e-8), &scan).unwrap();
        assert_eq!(report.diagnostics.non_finite_scores, 1, "{what}: {report:?}");
        assert_eq!(report.children, 3, "{what}: the double match is rejected");
        assert_sane(&tree, &what);
        // One more step: every match adds λ to a score of λ, so every match overflows.
        let report = tree.step(&Pose2::identity(), &diag3(1e-6, 1e-6, 1e-8), &scan).unwrap();
        assert!(report.diagnostics.non_finite_scores >= 1, "{what}: {report:?}");
        assert_sane(&tree, &what);
    }
}

/// A minimum score above every child's: the threshold never kills the tree —
/// the best child of the step survives, every other child is counted as
/// pruned, and the survivor is a sane estimate.
#[test]
fn a_minimum_score_above_every_child_keeps_the_best_child() {
    let prior = [gaussian(8.0, 0.0, 0.01)];
    for mut cfg in configs(noise()) {
        cfg.min_score = 1e9;
        let what = format!("{} / {}", cfg.scorer, cfg.negative_info.method.name());
        let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(0.01, 0.01, 1e-6), &prior).unwrap();
        let scan = Scan::new(vec![observe(&Pose2::new(1.0, 0.0, 0.0), &Vec2::new(8.0, 0.0))]);
        let report = tree.step(&Pose2::new(1.0, 0.0, 0.0), &diag3(1e-2, 1e-2, 1e-4), &scan).unwrap();
        let d = tree.diagnostics();
        assert_eq!((d.children, d.min_score_prunes), (2, 1), "{what}: the match and the star, one pruned: {d:?}");
        assert_eq!((report.survivors, tree.hypotheses().len()), (1, 1), "{what}");
        // The match (λ = 12 against a small D) outranks the star: it is the one kept.
        assert_eq!(tree.ml().associations_at(1).unwrap(), &[naps_hypotheses::Association::Matched(0)], "{what}");
        tree.ml().state().check_covariance().unwrap();
    }
}

/// Coordinates of 1e150 m and covariances of 1e300 m²: the products in the
/// EKF approach or pass the largest double. Whatever fails must fail as a
/// counted rejection or an error value, and what survives must be sane.
/// (Beyond ~1e154 m a measured range squared overflows; a validated
/// configuration keeps every length below 1e6 m.)
#[test]
fn huge_coordinates_and_covariances_stay_finite_or_are_rejected() {
    let scales: [(f64, f64); 6] =
        [(1e150, 1.0), (1e150, 1e-300), (0.0, 1e300), (1e150, 1e300), (1e100, 1e100), (1e-300, 1e-300)];
    for (at, var) in scales {
        let robot = Pose2::new(at, at, 0.3);
        let prior = [gaussian(2.0 * at + 10.0, at, var), gaussian(3.0 * at, 2.0 * at + 5.0, var)];
        for cfg in configs(noise()) {
            let what = format!("{} / {} at {at:e}, variance {var:e}", cfg.scorer, cfg.negative_info.method.name());
            let mut tree = match HypothesisTree::new(cfg, robot, &diag3(var, var, 0.1), &prior) {
                Ok(t) => t,
                Err(e) => panic!("{what}: finite inputs are accepted: {e}"),
            };
            let z = observe(&robot, &prior[0].mean);
            let scans = [Scan::new(vec![z]), Scan::new(vec![z, RangeBearing::new(5.0, 0.1)]), Scan::default()];
            let mut before = 0;
            for (k, scan) in scans.iter().cycle().take(6).enumerate() {
                match tree.step(&Pose2::new(1.0, 0.0, 0.01), &diag3(0.01, 0.01, 1e-4), scan) {
                    Ok(_) | Err(TreeError::Extinct { .. }) => {}
                    // A pose that left the finite numbers is refused as an input, and the tree is unchanged.
                    Err(TreeError::NonFinite { .. }) => {}
                    Err(e) => panic!("{what}, step {k}: {e}"),
                }
                assert_sane(&tree, &format!("{what}, step {k}"));
                let now = sum(tree.diagnostics());
                assert!(now >= before, "{what}: counters only grow");
                before = now;
            }
        }
    }
}

/// Non-finite inputs are refused before anything changes.
#[test]
fn non_finite_inputs_are_refused_and_leave_the_tree_unchanged() {
    let prior = [gaussian(8.0, 0.0, 0.01)];
    let cfg = config(Scorer::Naps, methods().remove(0), noise());
    let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(0.01, 0.01, 1e-6), &prior).unwrap();
    let good = Scan::new(vec![observe(&Pose2::identity(), &Vec2::new(8.0, 0.0))]);
    tree.step(&Pose2::identity(), &diag3(1e-4, 1e-4, 1e-6), &good).unwrap();
    let (n, step, diagnostics) = (tree.hypotheses().len(), tree.step_count(), *tree.diagnostics());
    let q = diag3(1e-4, 1e-4, 1e-6);
    let nan_scan = Scan::new(vec![RangeBearing::new(f64::NAN, 0.0)]);
    let inf_scan = Scan::new(vec![RangeBearing::new(5.0, f64::INFINITY)]);
    let cases: [(Pose2, Mat3, &Scan); 4] = [
        (Pose2::new(f64::NAN, 0.0, 0.0), q, &good),
        (Pose2::identity(), diag3(f64::INFINITY, 0.0, 0.0), &good),
        (Pose2::identity(), q, &nan_scan),
        (Pose2::identity(), q, &inf_scan),
    ];
    for (u, q, scan) in cases {
        let err = tree.step(&u, &q, scan).unwrap_err();
        assert!(matches!(err, TreeError::NonFinite { .. }), "{err:?}");
        assert_eq!((tree.hypotheses().len(), tree.step_count(), *tree.diagnostics()), (n, step, diagnostics));
        assert_sane(&tree, "after a refused step");
    }
    // Non-finite initial values are refused when the tree is built.
    let cfg = config(Scorer::Naps, methods().remove(0), noise());
    assert!(HypothesisTree::new(cfg.clone(), Pose2::new(f64::NAN, 0.0, 0.0), &Mat3::zeros(), &prior).is_err());
    assert!(HypothesisTree::new(cfg.clone(), Pose2::identity(), &diag3(f64::INFINITY, 1.0, 1.0), &prior).is_err());
    assert!(HypothesisTree::new(cfg, Pose2::identity(), &Mat3::zeros(), &[gaussian(f64::NAN, 0.0, 1.0)]).is_err());
}

/// Many detections of many compatible features: the enumeration of joint
/// assignments stops at the cap and says so, instead of exploding.
#[test]
fn the_assignment_cap_is_counted() {
    let prior: Vec<Gaussian2> = (0..8).map(|k| gaussian(10.0 + 0.1 * k as f64, 0.0, 4.0)).collect();
    let mut cfg = config(Scorer::Naps, methods().remove(0), noise());
    cfg.max_assignments = 50;
    let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(1.0, 1.0, 1e-4), &prior).unwrap();
    let scan = Scan::new((0..6).map(|j| RangeBearing::new(10.0 + 0.05 * j as f64, 0.0)).collect());
    let report = tree.step(&Pose2::identity(), &diag3(1e-4, 1e-4, 1e-6), &scan).unwrap();
    assert_eq!(report.diagnostics.assignment_cap_hits, 1, "{report:?}");
    assert!(report.children <= 50, "{report:?}");
    assert_sane(&tree, "capped");
}
