//! The active planner (`mission.plan = "active"`, docs/MODEL.md "active planning").
//!
//! * Constructed two-hypothesis beliefs: the planner chooses the leg that separates them; and
//!   where only a predicted miss can separate them, the NAPS objective chooses that leg and the
//!   POS objective does not.
//! * The planner cannot see the truth: its inputs are the tree and the configuration (no
//!   `World` in any signature), and two worlds that differ only in the truth of a feature never
//!   detected give the same scans, so the same trees, so the same decisions.
//! * Flights with the active plan are deterministic and stay paired.
#![allow(clippy::unwrap_used, clippy::panic)]

use naps_experiment::mission::Flight;
use naps_experiment::planner::{Belief, Candidate, Decision, FeatureView, HypothesisView, Leg, Planner, PlannerInput};
use naps_experiment::tree_config::Prepared;
use naps_geometry::nalgebra::SMatrix;
use naps_geometry::{Mat3, Pose2, Vec2};
use naps_hypotheses::Scorer;
use naps_scenario::{Config, MissionSeed, sample_world};

fn prepared(extra: &str) -> Prepared {
    Prepared::new(Config::from_toml_str(&format!("[mission]\nplan = \"active\"\n{extra}"), "test").unwrap()).unwrap()
}

/// An a-priori feature at (x, y) with σ = `sigma` on both axes, visibility estimate 0.9.
fn feature_with(x: f64, y: f64, sigma: f64) -> FeatureView {
    FeatureView {
        mean: Vec2::new(x, y),
        cov: SMatrix::<f64, 2, 2>::identity() * (sigma * sigma),
        cross: SMatrix::<f64, 3, 2>::zeros(),
        visibility: 0.9,
        prior: true,
        target: false,
    }
}

fn feature(x: f64, y: f64) -> FeatureView {
    feature_with(x, y, 1.0)
}

/// A hypothesis at the origin heading east (+x), its features given, the target feature 0.
fn hypothesis(belief: f64, mut features: Vec<FeatureView>) -> HypothesisView {
    features[0].target = true;
    let cov = Mat3::from_diagonal(&naps_geometry::Vec3::new(0.01, 0.01, 1e-4));
    HypothesisView::new(belief, Pose2::new(0.0, 0.0, 0.0), cov, features)
}

fn belief(hypotheses: Vec<HypothesisView>) -> Belief {
    let all = hypotheses.iter().map(|h| (h.belief, h.target_relative)).collect();
    Belief::new(hypotheses, all)
}

fn decide(prep: &Prepared, b: &Belief) -> Decision {
    let planner = Planner::new(prep).unwrap();
    planner.decide_on(b, &PlannerInput { target: 0, survey: &[], explore_steps: 0 }, 1)
}

fn chosen(d: &Decision) -> &Candidate {
    &d.candidates[d.chosen.unwrap()]
}

fn heading(c: &Candidate) -> Option<f64> {
    match c.leg {
        Leg::Heading { offset_deg, .. } => Some(offset_deg),
        _ => None,
    }
}

/// B (the ML, belief 0.55) puts the target 32 m away at −68°, out of reach of every leg; A puts
/// it at (12, 8), which only the left turns (+30°, +60°) bring into the sonar. Flying toward
/// the ML target (the first candidate, what a planner blind to the objective would fly) or
/// straight on sees nothing that tells them apart.
#[test]
fn the_planner_flies_the_leg_that_separates_two_hypotheses() {
    let b = belief(vec![hypothesis(0.55, vec![feature(12.0, -30.0)]), hypothesis(0.45, vec![feature(12.0, 8.0)])]);
    for objective in ["naps", "pos"] {
        let prep = prepared(&format!("[planner]\nobjective = \"{objective}\""));
        let d = decide(&prep, &b);
        assert!(d.seek.is_none(), "{d:?}");
        let c = chosen(&d);
        assert!(matches!(heading(c), Some(h) if h == 30.0 || h == 60.0), "{objective}: chose {:?}\n{d:#?}", c.leg);
        let target_leg = d.candidates.iter().find(|c| c.leg == Leg::Target).unwrap();
        let straight = d.candidates.iter().find(|c| heading(c) == Some(0.0)).unwrap();
        // Nothing in view: the value is the prior mass of the true region, Σ b² = 0.505.
        for other in [target_leg, straight] {
            assert!((other.value - 0.505).abs() < 1e-9, "{objective}: {other:?}");
            assert!(c.value > other.value + 0.1, "{objective}: {c:?} vs {other:?}");
        }
        // A's feature seen on the chosen leg: a detection of an a-priori feature is worth
        // q·(λ − D(2)) = 0.9·(12 − 2) per scan when A is true.
        assert!(c.detection > 1.0, "{c:?}");
    }
}

/// With λ = E[D] = D(2) = 2 (`estimator.match_weight = 2`, squared distance), a detection of a
/// feature only one hypothesis predicts is worth nothing in expectation: only the miss can
/// separate A (its target at (10, 10), in view after a left turn) from B (its target far away).
/// A decoy to the right: both predict a feature there, 1 m apart (d² = 1/2 with C_g + C_f = 2I),
/// which separates them a little by detections alone (`q·d² = 0.45` nats per scan either way).
/// The NAPS objective values the left leg (B true: A pays `−ln(1 − 0.9)` = 2.3 nats per scan for
/// the feature it predicts and nobody sees) above the decoy; the POS objective cannot see it.
#[test]
fn only_the_naps_objective_flies_the_leg_that_separates_by_misses() {
    let a = hypothesis(0.5, vec![feature(10.0, 10.0), feature(10.0, -10.0)]);
    let b = hypothesis(0.5, vec![feature(-25.0, 45.0), feature(10.0, -11.0)]);
    let b = belief(vec![a, b]);
    let left = |c: &Candidate| matches!(heading(c), Some(h) if h > 0.0) || c.leg == Leg::Target;
    let right = |c: &Candidate| matches!(heading(c), Some(h) if h < 0.0);
    let naps = decide(&prepared("[estimator]\nmatch_weight = 2.0\n[planner]\nobjective = \"naps\""), &b);
    let pos = decide(&prepared("[estimator]\nmatch_weight = 2.0\n[planner]\nobjective = \"pos\""), &b);
    let (cn, cp) = (chosen(&naps), chosen(&pos));
    assert!(left(cn), "NAPS chose {:?}\n{naps:#?}", cn.leg);
    assert!(right(cp), "POS chose {:?}\n{pos:#?}", cp.leg);
    // On the legs that see only A's target feature the detection part is exactly 0 (λ = D(2))
    // and the miss part carries the value.
    let only_a = naps.candidates.iter().filter(|c| left(c) && c.miss.abs() > 1e-6).collect::<Vec<_>>();
    assert!(!only_a.is_empty());
    for c in only_a {
        assert!(c.detection.abs() < 1e-9, "{c:?}");
        assert!(c.miss > 0.0 && c.value_naps > c.value_pos, "{c:?}");
        assert!((c.value_pos - 0.5).abs() < 1e-9, "{c:?}");
    }
    // The two objectives differ in nothing but the miss terms: same candidates, same values
    // for the objective each did not use.
    assert_eq!(naps.candidates.len(), pos.candidates.len());
    for (x, y) in naps.candidates.iter().zip(&pos.candidates) {
        assert_eq!((x.value_naps, x.value_pos, x.detection, x.miss), (y.value_naps, y.value_pos, y.detection, y.miss));
    }
}

/// A belief no leg can inform (nothing near): every value is equal, the planner resumes the
/// survey, so an active mission that learns nothing flies the standard survey. The stopping
/// mass is the belief that the target lies within d_s = 1.5 m of the ML's estimate, robot
/// uncertainty included: with a 1 m target σ 30 m behind the robot (0.3 m more from its 0.01 rad
/// heading σ) about 1 − exp(−1.5²/(2·1.1)) ≈ 0.64 of the ML's belief; with 0.1 m, nearly all.
#[test]
fn an_uninformative_belief_resumes_the_survey_and_a_sure_one_seeks() {
    let prep = prepared("");
    let planner = Planner::new(&prep).unwrap();
    let b = belief(vec![hypothesis(0.6, vec![feature(-30.0, 0.0)]), hypothesis(0.4, vec![feature(-30.0, 30.0)])]);
    let survey = [Vec2::new(0.0, 3.0)];
    let d = planner.decide_on(&b, &PlannerInput { target: 0, survey: &survey, explore_steps: 0 }, 1);
    assert_eq!(d.leg(), Some(Leg::Survey), "{d:#?}");
    assert!(d.seek.is_none());
    // The disc integral is the tree's 128-point Monte Carlo P_f (twice, one per half-disc): its
    // error is of the order of √(0.68·0.32/128) ≈ 0.04, so 0.1 of the ML's belief is ≥ 2 SE.
    assert!((d.region_mass - 0.6 * 0.64).abs() < 0.6 * 0.1, "{}", d.region_mass);
    // τ = 0.9 reached: seek.
    let sure = belief(vec![
        hypothesis(0.95, vec![feature_with(-30.0, 0.0, 0.1)]),
        hypothesis(0.05, vec![feature_with(-30.0, 30.0, 0.1)]),
    ]);
    let d = planner.decide_on(&sure, &PlannerInput { target: 0, survey: &survey, explore_steps: 0 }, 1);
    assert!(d.region_mass > 0.9 && d.region_mass <= 0.95 + 1e-9, "{}", d.region_mass);
    assert_eq!(d.seek, Some(naps_experiment::planner::SeekReason::Threshold));
    // The budget spent: seek.
    let d = planner.decide_on(&b, &PlannerInput { target: 0, survey: &survey, explore_steps: 44 }, 1);
    assert_eq!(d.seek, Some(naps_experiment::planner::SeekReason::Budget));
}

/// Flies `world` with the active plan and returns every step's scan and decision.
fn fly(
    prep: &Prepared,
    world: &naps_scenario::World,
    seed: &MissionSeed,
) -> Vec<(naps_hypotheses::Scan, Option<Decision>, Vec<Option<usize>>)> {
    let mut flight = Flight::new(prep, world, seed, Scorer::Naps).unwrap();
    let mut out = Vec::new();
    while let Some(s) = flight.step().unwrap() {
        out.push((s.scan, s.decision, s.sources));
    }
    out
}

/// Two worlds that differ only in the true position of a feature the robot never detects (moved
/// 1 km away: out of view, and the detection draws are fixed per feature, so nothing else
/// shifts): the scans are the same at every step, so are the trees, so must the decisions be —
/// the planner has only the tree and the configuration to go on.
#[test]
fn the_planner_decides_the_same_in_worlds_that_differ_only_in_the_truth() {
    let prep = prepared("");
    let mut checked = 0;
    for mission in 0..12 {
        let seed = MissionSeed { master: 7, mission };
        let world = sample_world(&prep.config, &seed);
        let a = fly(&prep, &world, &seed);
        let seen: std::collections::BTreeSet<usize> =
            a.iter().flat_map(|(_, _, s)| s.iter().flatten().copied()).collect();
        // Prefer the target: the truth a planner would most want to peek at.
        let Some(k) = std::iter::once(world.target).chain(0..world.true_features.len()).find(|k| !seen.contains(k))
        else {
            continue;
        };
        let mut other = world.clone();
        other.true_features[k] += Vec2::new(1000.0, 1000.0);
        assert_ne!(other.true_features, world.true_features);
        let b = fly(&prep, &other, &seed);
        assert_eq!(a.len(), b.len(), "mission {mission}");
        let mut decisions = 0;
        for (step, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(x.0.measurements, y.0.measurements, "mission {mission} step {step}: the scans must agree");
            assert_eq!(x.1, y.1, "mission {mission} step {step}: the decision read the truth");
            decisions += usize::from(x.1.is_some());
        }
        assert!(decisions > 0);
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} missions had a feature never detected");
}

/// The active plan explores, decides every `replan_every` steps, and is deterministic.
#[test]
fn active_flights_decide_and_are_deterministic() {
    let prep = prepared("");
    let seed = MissionSeed { master: 3, mission: 1 };
    let world = sample_world(&prep.config, &seed);
    let a = fly(&prep, &world, &seed);
    let b = fly(&prep, &world, &seed);
    assert_eq!(a.iter().map(|x| &x.1).collect::<Vec<_>>(), b.iter().map(|x| &x.1).collect::<Vec<_>>());
    let decisions: Vec<&Decision> = a.iter().filter_map(|x| x.1.as_ref()).collect();
    assert!(decisions.len() >= 2, "{}", decisions.len());
    // Consecutive exploring decisions are replan_every = 2 steps apart.
    for w in decisions.windows(2) {
        if w[0].seek.is_none() {
            assert_eq!(w[1].step - w[0].step, 2, "{:?} {:?}", w[0].step, w[1].step);
        }
    }
    // At most one decision ends exploring, and it is the last (it is recorded unless the seek
    // phase ends the mission at its first step).
    let seeks: Vec<usize> = decisions.iter().enumerate().filter(|(_, d)| d.seek.is_some()).map(|(i, _)| i).collect();
    assert!(seeks.len() <= 1 && seeks.iter().all(|&i| i + 1 == decisions.len()), "{seeks:?}");
}

/// A single-hypothesis estimator cannot fly the active plan: a typed error, not a panic.
#[test]
fn the_active_plan_needs_the_tree() {
    let prep = prepared("");
    let seed = MissionSeed { master: 1, mission: 0 };
    let world = sample_world(&prep.config, &seed);
    let err = Flight::new(&prep, &world, &seed, naps_experiment::Estimator::Nn).err().unwrap();
    assert!(err.to_string().contains("single-hypothesis"), "{err}");
}
