//! The tree's core as math: each score term recomputed outside the tree from
//! the hypothesis' own state, and each ranking and pruning decision against
//! the algebra or a brute-force reference.
//!
//! * `C_neg` of every child equals `Σ_{f unmatched} ln(1 − v̂_f·P_f)` with
//!   `P_f` by the exact quadratures from the child's posterior (or the
//!   parent's prediction) marginal of robot and feature, for one sector and
//!   for four sweeps; `v̂` follows the IIR recursion from `v_ap`.
//! * UMS and NAPS, `N_f` per match and per feature, `D = d²` and `½d²`
//!   change a ranking exactly as the score terms predict.
//! * Figure 3-1 for the exact, Monte Carlo and grid methods.
//! * Bhattacharyya pruning at `χ_B` to the last bit, and the whole pruning
//!   (minimum score, rank, Bhattacharyya, cap) against a brute force on
//!   random small trees; the minimum score never removes the best child.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;
use naps_ekf::{Pairing, SlamState};
use naps_geometry::footprint::Footprint;
use naps_geometry::sensor::{observe, relative_gaussian};
use naps_geometry::{
    Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Sector, Vec2, Vec3, bhattacharyya_coefficient_pose, chi2_quantile,
    pose_difference, wrap_angle,
};
use naps_hypotheses::{
    Association, DistanceScale, FeatureOrigin, GridSettings, Hypothesis, HypothesisTree, MatchCount, MatchReward,
    NiMethod, NiState, Scan, ScoreTerms, Scorer, TreeConfig,
};
use naps_negative_info::exact::Exact;
use naps_negative_info::monte_carlo::MonteCarlo;
use naps_negative_info::swept::union_estimate;
use naps_negative_info::{ScanGrid, grid_feature_term, grid_visibility, ln_miss};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_8};

fn fixed(cases: u32, seed: u64) -> Config {
    Config { cases, rng_seed: RngSeed::Fixed(seed), failure_persistence: None, ..Config::default() }
}

fn iso(x: f64, y: f64, s: f64) -> Gaussian2 {
    Gaussian2::new_unchecked(Vec2::new(x, y), Mat2::new(s * s, 0.0, 0.0, s * s))
}

/// `diag(a², b², c²)`.
fn diag3(a: f64, b: f64, c: f64) -> Mat3 {
    Mat3::new(a * a, 0.0, 0.0, 0.0, b * b, 0.0, 0.0, 0.0, c * c)
}

/// The exact method at tolerance 1e-10, as the tree uses it below.
const TREE_TOL: f64 = 1e-10;

fn exact() -> NiMethod {
    NiMethod::exact(Exact::new(TREE_TOL).unwrap())
}

fn mc() -> NiMethod {
    NiMethod::monte_carlo(MonteCarlo::new(1024, 20110509, 0.95).unwrap())
}

fn grid() -> NiMethod {
    NiMethod::Grid(GridSettings {
        cell: 0.5,
        confirm_detections: 1,
        prior_scans: 10.0,
        min: Vec2::new(-40.0, -40.0),
        max: Vec2::new(40.0, 40.0),
    })
}

/// The test configuration with no pruning at all: every child survives.
fn unpruned(scorer: Scorer, method: NiMethod) -> TreeConfig {
    let mut c = common::config(scorer, method, common::noise());
    c.max_hypotheses = 100_000;
    c.bhattacharyya_threshold = 1.0;
    c.min_score = f64::NEG_INFINITY;
    c
}

/// A hypothesis' association history, oldest step last.
fn history(h: &Hypothesis) -> Vec<(u32, Vec<Association>)> {
    h.history().map(|s| (s.step, s.associations.to_vec())).collect()
}

/// The parent of `child` among `parents` (the tree's hypotheses before step
/// `step`): the one whose history is the child's without this step. A
/// history is unique to its hypothesis (children of one parent differ in
/// this step's associations).
fn parent_of<'a>(child: &Hypothesis, parents: &'a [Hypothesis], step: u32) -> &'a Hypothesis {
    let mut h = history(child);
    if h.first().is_some_and(|(s, _)| *s == step) {
        h.remove(0);
    }
    let found: Vec<&Hypothesis> = parents.iter().filter(|p| history(p) == h).collect();
    assert_eq!(found.len(), 1, "exactly one parent has the history {h:?}");
    found[0]
}

fn matched(child: &Hypothesis, step: u32) -> Vec<usize> {
    child
        .associations_at(step)
        .map(|a| a.iter().filter_map(|x| if let Association::Matched(f) = x { Some(*f) } else { None }).collect())
        .unwrap_or_default()
}

// ------------------------------------------------------------------- C_neg

/// The reference `P_f`: the polar quadrature for one sector at the robot,
/// the union quadrature for sweeps, at tolerance 1e-12 (they agree to a few
/// 10⁻¹² between themselves, `naps-negative-info/tests/swept.rs`).
fn reference_probability(rel: &Gaussian2, fp: &Footprint) -> f64 {
    let ex = Exact::new(1e-12).unwrap();
    match fp.as_single() {
        Some(s) => ex.estimate(rel, s).unwrap().value,
        None => union_estimate(&ex, rel, fp).unwrap().value,
    }
}

/// What the reference makes of one child: `C_neg`, its error bound, and per
/// parent feature its `P_f` and whether its relative mean is in view.
struct NegativeReference {
    c_neg: f64,
    bound: f64,
    p: Vec<f64>,
    in_view: Vec<bool>,
}

/// `C_neg` of `child` recomputed from scratch: for every feature of the
/// parent that the child did not match, the marginal of robot and feature
/// (the child's posterior, or the parent's prediction `x_r ⊕ u`), its
/// relative Gaussian, the exact `P_f`, and `ln(1 − v̂·P_f)` with the parent's
/// `v̂` (floored as the tree floors it).
///
/// Error bound per feature: `|d ln(1 − vP)/dP| = v/(1 − vP)` times the error
/// of `P`: the tree's quadrature 1e-10, the reference's 1e-11 (its measured
/// agreement floor), the far gate's 1e-12 (`exact::FAR_LEVEL`), and 1e-10 for
/// the posterior the tree takes from its `PosteriorView` where the reference
/// reads the updated state (the two agree to ~1e-15 relative; `|∂P/∂μ|` and
/// `|∂P/∂Σ|` are O(1) here, so 1e-10 is generous).
fn reference_negative(
    parent: &Hypothesis,
    child: &Hypothesis,
    step: u32,
    (u, q): (&Pose2, &Mat3),
    fp: &Footprint,
    cfg: &TreeConfig,
) -> NegativeReference {
    let matched = matched(child, step);
    let state = match cfg.negative_info.evaluate_on {
        NiState::Posterior => child.state().clone(),
        NiState::Prior => {
            let mut s = parent.state().clone();
            s.predict(u, q).unwrap();
            s
        }
    };
    let delta = TREE_TOL + 1e-11 + 1e-12 + 1e-10;
    let mut out = NegativeReference { c_neg: 0.0, bound: 0.0, p: Vec::new(), in_view: Vec::new() };
    for (f, info) in parent.features().iter().enumerate() {
        let (mean, cov) = state.robot_feature_marginal(f).unwrap();
        let rel = relative_gaussian(&mean, &cov);
        let p = reference_probability(&rel, fp);
        out.p.push(p);
        out.in_view.push(fp.contains_local(&rel.mean));
        if matched.contains(&f) {
            continue;
        }
        let v = info.visibility;
        out.c_neg += ln_miss(v, p, cfg.negative_info.min_miss_probability);
        out.bound += v / (1.0 - v * (p + delta).min(1.0)) * delta;
    }
    out
}

/// A small survey: the robot advances 1.5 m per step along +x past six
/// features — one detected whenever it is in view (F0), one never detected
/// though always in view (F1), one just outside an edge (F2, a fractional
/// `P_f`), one far away (F3) and one behind (F4), both culled by the
/// prefilter, and one on the arc at the first step (F5, detected).
struct Survey {
    truth: [Vec2; 6],
    visible: [bool; 6],
    prior: Vec<Gaussian2>,
    sector: Sector,
}

impl Survey {
    fn new() -> Self {
        let truth = [
            Vec2::new(14.0, 1.0),
            Vec2::new(18.0, -1.5),
            Vec2::new(16.0, 6.5),
            Vec2::new(150.0, 80.0),
            Vec2::new(-20.0, 3.0),
            Vec2::new(21.0, 0.5),
        ];
        let sigma = [0.3, 0.3, 0.5, 1.0, 0.5, 0.4];
        let offset = [(0.1, -0.05), (-0.1, 0.05), (0.2, 0.1), (0.5, -0.5), (0.1, 0.2), (-0.15, 0.0)];
        let prior = (0..6).map(|k| iso(truth[k][0] + offset[k].0, truth[k][1] + offset[k].1, sigma[k])).collect();
        Survey {
            truth,
            visible: [true, false, false, true, true, true],
            prior,
            sector: Sector::new(20.0, 0.4).unwrap(),
        }
    }

    /// The scan at the end pose `pose`: every visible feature truly in the
    /// footprint, measured from the last sweep that contains it.
    fn scan(&self, pose: &Pose2, fp: Option<Footprint>) -> Scan {
        let mut zs = Vec::new();
        let mut sweeps = Vec::new();
        for (f, t) in self.truth.iter().enumerate() {
            if !self.visible[f] {
                continue;
            }
            match fp {
                None => {
                    if self.sector.contains(pose, t) {
                        zs.push(observe(pose, t));
                    }
                }
                Some(fp) => {
                    if let Some(i) = fp.sweep_containing(&pose.to_local(t)) {
                        zs.push(observe(&pose.compose(&fp.mount(i)), t));
                        sweeps.push(i);
                    }
                }
            }
        }
        match fp {
            None => Scan::new(zs),
            Some(fp) => Scan::swept(zs, fp, sweeps),
        }
    }
}

/// `C_neg` of every child at every step of the survey equals the
/// independent sum (see [`reference_negative`] for the bound), for the
/// posterior and the prior, one sector and four sweeps; every feature's
/// `v̂` follows `v̂ ← a·y + (1 − a)·v̂` (y = 1 matched, 0 unmatched in view,
/// unchanged out of view, `v_ap` when created) exactly; after six steps the
/// never-detected F1 has `(1 − a)⁶·v_ap` and the always-detected F0
/// `1 − (1 − a)⁶·(1 − v_ap)` in the ML hypothesis (to 1e-14: the recursion
/// against the closed form's powers). Coverage is asserted too: features in
/// view (P ≈ 1), fractional (0.05 < P < 0.95) and culled (P < 1e-12).
#[test]
fn negative_information_equals_the_independent_sum_with_the_iir_visibility() {
    let survey = Survey::new();
    let u = Pose2::new(1.5, 0.0, 0.0);
    let q = diag3(0.05, 0.05, 0.004);
    for evaluate_on in [NiState::Posterior, NiState::Prior] {
        for swept in [false, true] {
            let mut cfg = common::config(Scorer::Naps, exact(), common::noise());
            cfg.sector = survey.sector;
            cfg.max_hypotheses = 8;
            cfg.negative_info.evaluate_on = evaluate_on;
            cfg.negative_info.prior_visibility = 0.8;
            cfg.negative_info.iir_gain = 0.25;
            let a = cfg.negative_info.iir_gain;
            let v_ap = cfg.negative_info.prior_visibility;
            let fp = swept.then(|| Footprint::along_step(survey.sector, u.x, 4));
            let footprint = fp.unwrap_or_else(|| Footprint::single(survey.sector));
            let what = format!("{evaluate_on:?}, {} sweep(s)", footprint.apexes().len());
            let mut tree =
                HypothesisTree::new(cfg.clone(), Pose2::identity(), &diag3(0.4, 0.4, 0.02), &survey.prior).unwrap();
            let mut pose = Pose2::identity();
            let (mut seen_full, mut seen_fraction, mut seen_culled) = (false, false, false);
            let mut worst = 0.0f64;
            for step in 1..=6u32 {
                pose = pose.compose(&u);
                let scan = survey.scan(&pose, fp);
                let parents = tree.hypotheses().to_vec();
                tree.step(&u, &q, &scan).unwrap();
                for child in tree.hypotheses() {
                    let parent = parent_of(child, &parents, step);
                    let r = reference_negative(parent, child, step, (&u, &q), &footprint, &cfg);
                    let got = child.last().negative;
                    worst = worst.max((got - r.c_neg).abs());
                    assert!(
                        (got - r.c_neg).abs() <= r.bound,
                        "{what}, step {step}: C_neg {got} vs reference {} (bound {:e}), P {:?}",
                        r.c_neg,
                        r.bound,
                        r.p
                    );
                    assert!(got <= 0.0);
                    let m = matched(child, step);
                    for (f, info) in parent.features().iter().enumerate() {
                        let v = info.visibility;
                        let want = if m.contains(&f) {
                            a * 1.0 + (1.0 - a) * v
                        } else if r.in_view[f] {
                            a * 0.0 + (1.0 - a) * v
                        } else {
                            v
                        };
                        assert_eq!(child.features()[f].visibility, want, "{what}, step {step}, feature {f}");
                        if !m.contains(&f) {
                            seen_full |= r.p[f] > 0.999;
                            seen_fraction |= r.p[f] > 0.05 && r.p[f] < 0.95;
                            seen_culled |= f == 3 && r.p[f] < 1e-12;
                        }
                    }
                    for info in &child.features()[parent.features().len()..] {
                        assert_eq!(info.visibility, v_ap, "{what}: a created feature starts at v_ap");
                    }
                }
            }
            println!("{what}: worst |C_neg − reference| = {worst:.2e}");
            assert!(
                seen_full && seen_fraction && seen_culled,
                "{what}: coverage {seen_full} {seen_fraction} {seen_culled}"
            );
            let ml = tree.ml();
            let all_matched = ml.history().all(|s| s.associations.contains(&Association::Matched(0)));
            assert!(all_matched && ml.history().count() == 6, "{what}: the ML matched F0 at every step");
            let f1 = ml.features()[1].visibility;
            assert!((f1 - (1.0 - a).powi(6) * v_ap).abs() <= 1e-14, "{what}: v̂(F1) = {f1}");
            let f0 = ml.features()[0].visibility;
            assert!((f0 - (1.0 - (1.0 - a).powi(6) * (1.0 - v_ap))).abs() <= 1e-14, "{what}: v̂(F0) = {f0}");
        }
    }
}

// ------------------------------------------------------- rankings by algebra

/// The thesis' Figure 3-1 prior (two features on the robot's axis), the
/// robot uncertain along the axis only, and one detection at 15 m.
fn figure_3_1(sigma: f64) -> ([Gaussian2; 2], Mat3, RangeBearing) {
    ([iso(10.0, 0.0, sigma), iso(20.0, 0.0, sigma)], diag3(10.0, 0.01, 0.001), RangeBearing::new(15.0, 0.0))
}

fn find<'a>(tree: &'a HypothesisTree, want: &[(u32, Vec<Association>)]) -> (usize, &'a Hypothesis) {
    let found = tree.hypotheses().iter().enumerate().find(|(_, h)| history(h).iter().rev().eq(want.iter()));
    found.unwrap_or_else(|| panic!("no hypothesis with history {want:?}"))
}

/// UMS and NAPS rank two hypotheses in opposite orders. Step 1 is Figure
/// 3-1: `h_a` matches X1 (the robot moves back, X2 out of range: `C_neg ≈ 0`),
/// `h_b` matches X2 (X1 in view unseen: `C_neg,1 ≈ ln 0.1`); POS ties them.
/// Step 2 turns the robot by 90° with an empty scan: a third feature X3 sits
/// on `h_a`'s edge of the footprint (`P ≈ ½`, `C_neg,2 ≈ ln(1 − 0.9·½)`) and
/// out of `h_b`'s. So NAPS (`C_neg,1 + C_neg,2`) puts `h_a` first, UMS (only
/// `C_neg,2`) puts `h_b` first. The two trees hold the same children with
/// the same terms (the scorer only ranks), and each rank is the scorer's
/// formula of those terms, to the bit.
#[test]
fn ums_and_naps_rank_two_hypotheses_in_opposite_orders() {
    let (fig, robot_cov, z) = figure_3_1(0.1);
    let prior = [fig[0], fig[1], iso(-5.0 - 15.0 * FRAC_PI_8.tan(), 15.0, 0.5)];
    let q = diag3(1e-3, 1e-3, 1e-4);
    let run = |scorer| {
        let mut tree = HypothesisTree::new(unpruned(scorer, exact()), Pose2::identity(), &robot_cov, &prior).unwrap();
        tree.step(&Pose2::identity(), &q, &Scan::new(vec![z])).unwrap();
        tree.step(&Pose2::new(0.0, 0.0, FRAC_PI_2), &q, &Scan::default()).unwrap();
        tree
    };
    let (naps, ums) = (run(Scorer::Naps), run(Scorer::Ums));
    let h_a = vec![(1, vec![Association::Matched(0)])];
    let h_b = vec![(1, vec![Association::Matched(1)])];
    let lambda = naps.config().match_weight;
    let (ia_n, a_n) = find(&naps, &h_a);
    let (ib_n, b_n) = find(&naps, &h_b);
    let (ia_u, a_u) = find(&ums, &h_a);
    let (ib_u, b_u) = find(&ums, &h_b);
    // The same terms in both trees.
    assert_eq!((a_n.total(), a_n.last()), (a_u.total(), a_u.last()));
    assert_eq!((b_n.total(), b_n.last()), (b_u.total(), b_u.last()));
    let (ta, tb) = (*a_n.total(), *b_n.total());
    let (c_a2, c_b2) = (a_n.last().negative, b_n.last().negative);
    let (c_a1, c_b1) = (ta.negative - c_a2, tb.negative - c_b2);
    println!("C_neg: h_a {c_a1:.4} then {c_a2:.4}; h_b {c_b1:.4} then {c_b2:.4}");
    // The construction: equal positive terms, h_b pays at step 1, h_a (less) at
    // step 2. "Free" is 1e-9: the features then lie ≥ 5 m (≥ 10σ) outside the
    // footprint, where the exact method's mass is below 1e-12 (its far gate).
    assert_eq!(ta.positive(lambda), tb.positive(lambda), "POS ties h_a and h_b");
    assert!(c_a1.abs() < 1e-9 && c_b2.abs() < 1e-9, "h_a free at step 1, h_b free at step 2");
    assert!(c_b1 < c_a2 - 0.5 && c_a2 < -0.1, "h_b's step-1 term outweighs h_a's step-2 term");
    // Each rank is its scorer's formula of the terms.
    assert_eq!(a_n.rank_score(), ta.naps(lambda));
    assert_eq!(b_n.rank_score(), tb.naps(lambda));
    assert_eq!(a_u.rank_score(), ta.positive(lambda) + a_u.last().negative);
    assert_eq!(b_u.rank_score(), tb.positive(lambda) + b_u.last().negative);
    // Hence opposite orders: NAPS a before b, UMS b before a.
    assert!(a_n.rank_score() > b_n.rank_score() && ia_n < ib_n, "NAPS ranks h_a first");
    assert!(b_u.rank_score() > a_u.rank_score() && ib_u < ia_u, "UMS ranks h_b first");
}

/// `N_f` per match or per feature: `h_x` matches P0 twice, `h_y` P0 then P1.
/// Per match both earn 2λ and `h_x` leads by `Δ = ΣD_y − ΣD_x > 0`; per
/// feature `h_x` earns λ only (P0's second match is not its first), so with
/// `λ = 2Δ` it trails by `λ − Δ = Δ`. The D terms do not depend on λ or on
/// the reading (no pruning here), so Δ is read from a first run; then every
/// rank is `−ΣD + λ·ΣN_f` to the bit.
#[test]
fn per_match_and_per_feature_rewards_reorder_as_the_algebra_predicts() {
    let prior = [iso(10.0, 0.0, 0.4), iso(10.0, 0.9, 0.4)];
    let robot_cov = diag3(0.05, 0.05, 0.002);
    let z = observe(&Pose2::identity(), &Vec2::new(10.0, 0.1));
    let q = diag3(1e-3, 1e-3, 1e-5);
    let h_x = vec![(1, vec![Association::Matched(0)]), (2, vec![Association::Matched(0)])];
    let h_y = vec![(1, vec![Association::Matched(0)]), (2, vec![Association::Matched(1)])];
    let run = |reward, lambda| {
        let mut cfg = unpruned(Scorer::Pos, exact());
        cfg.match_reward = reward;
        cfg.match_weight = lambda;
        let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &robot_cov, &prior).unwrap();
        for _ in 0..2 {
            tree.step(&Pose2::identity(), &q, &Scan::new(vec![z])).unwrap();
        }
        tree
    };
    let probe = run(MatchReward::PerMatch, 12.0);
    let delta = find(&probe, &h_y).1.total().mahalanobis - find(&probe, &h_x).1.total().mahalanobis;
    assert!(delta > 0.1, "P1 is the worse second match: Δ = {delta}");
    let lambda = 2.0 * delta;
    let (per_match, per_feature) = (run(MatchReward::PerMatch, lambda), run(MatchReward::PerFeature, lambda));
    for (tree, nx, ny) in [(&per_match, 2, 2), (&per_feature, 1, 2)] {
        let (x, y) = (find(tree, &h_x).1, find(tree, &h_y).1);
        assert_eq!((x.total().matches, y.total().matches), (nx, ny));
        for h in [x, y] {
            let t = h.total();
            assert_eq!(h.rank_score(), -t.mahalanobis + lambda * f64::from(t.matches));
        }
        // D is the same whatever the reading.
        assert_eq!(x.total().mahalanobis, find(&probe, &h_x).1.total().mahalanobis);
    }
    // The gaps to 1e-12·λ: differences of two-term sums of size ≤ 2λ, each rounded once.
    let order = |tree: &HypothesisTree| find(tree, &h_x).0 < find(tree, &h_y).0;
    let gap = |tree: &HypothesisTree| find(tree, &h_x).1.rank_score() - find(tree, &h_y).1.rank_score();
    assert!(order(&per_match) && (gap(&per_match) - delta).abs() <= 1e-12 * lambda, "per match h_x leads by Δ");
    assert!(!order(&per_feature) && (gap(&per_feature) + delta).abs() <= 1e-12 * lambda, "per feature h_x trails by Δ");
}

/// `D = d²` or `½d²`: one feature and one detection, `d²` computed outside
/// the tree with the EKF's own prediction; with `λ = ¾d²` the match scores
/// `−d² + λ = −¼d² < 0` (below the star's 0) on the squared scale and
/// `−½d² + λ = +¼d² > 0` on the half scale: the ML flips. The tree's D is
/// `d²` or `½d²` to rounding (1e-12 relative: the joint innovation of one
/// pairing against the individual one).
#[test]
fn the_distance_scale_reorders_as_the_algebra_predicts() {
    let prior = [iso(10.0, 0.0, 0.5)];
    let robot_cov = diag3(0.2, 0.2, 0.01);
    let z = observe(&Pose2::identity(), &Vec2::new(10.6, 0.5));
    let q = diag3(1e-3, 1e-3, 1e-5);
    let mut state = SlamState::new(Pose2::identity(), &robot_cov).unwrap();
    state.add_prior_feature(&prior[0]).unwrap();
    state.predict(&Pose2::identity(), &q).unwrap();
    let d2 = state.predict_measurement(0, &common::noise()).unwrap().mahalanobis_sq(&z).unwrap();
    assert!(d2 > 1.0 && d2 < chi2_quantile(2, 0.95).unwrap(), "gated, and not small: d² = {d2}");
    let lambda = 0.75 * d2;
    for (scale, factor, match_wins) in [(DistanceScale::Squared, 1.0, false), (DistanceScale::HalfSquared, 0.5, true)] {
        let mut cfg = unpruned(Scorer::Pos, exact());
        cfg.distance = scale;
        cfg.match_weight = lambda;
        let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &robot_cov, &prior).unwrap();
        tree.step(&Pose2::identity(), &q, &Scan::new(vec![z])).unwrap();
        let (_, m) = find(&tree, &[(1, vec![Association::Matched(0)])]);
        let (_, star) = find(&tree, &[(1, vec![Association::New(1)])]);
        assert!(
            (m.last().mahalanobis - factor * d2).abs() <= 1e-12 * d2,
            "{scale:?}: D {} vs {}",
            m.last().mahalanobis,
            factor * d2
        );
        assert_eq!(m.rank_score(), -m.last().mahalanobis + lambda);
        assert_eq!(star.rank_score(), 0.0);
        let ml = tree.ml().associations_at(1).unwrap()[0];
        assert_eq!(ml == Association::Matched(0), match_wins, "{scale:?}: ML {ml:?}, match {}", m.rank_score());
    }
}

// ---------------------------------------------------- Figure 3-1, all methods

/// Figure 3-1 for the exact, Monte Carlo and grid methods: `h2` (X1
/// matched, the robot moved back, X2 out of range) must rank above `h1` (X2
/// matched, X1 in view and not detected) under NAPS and UMS, where POS ties
/// them (the detection is half-way between the two features as predicted
/// from the end pose). Three situations: the robot still, one sector; a 2 m
/// advance with four sweeps, X1 ahead at the end; and a 3.5 m advance with
/// four sweeps where, under `h1`, the robot *passes* X1 during the step — X1
/// ends 0.5 m behind the end pose, out of the last sweep's sector but in the
/// three earlier ones (X2 is then 14 m beyond X1, so that `h2`'s robot has it
/// out of range), so only the swept footprint explains the miss. For the
/// grid method the terms are recomputed: `h2`'s is exactly 0 (X1 confirmed,
/// X2 never scanned), `h1`'s is `ln P(X1 not confirmed)` from a fresh grid's
/// `ŝ` of X1 with this measurement's footprint (to 1e-12: the same
/// arithmetic on the materialised pose), and `h1`'s grid holds that
/// footprint once.
#[test]
fn figure_3_1_every_method_prefers_the_hypothesis_that_explains_the_miss() {
    let (fig, robot_cov, _) = figure_3_1(0.3);
    let q = diag3(1e-3, 1e-3, 1e-4);
    let sector = common::config(Scorer::Pos, exact(), common::noise()).sector;
    let situations = [
        ("still", fig[1], 0.0, 1),
        ("ahead at the end", fig[1], 2.0, 4),
        ("passed during the step", iso(24.0, 0.0, 0.3), 3.5, 4),
    ];
    for (situation, x2, advance, sweeps) in situations {
        let prior = [fig[0], x2];
        let u = Pose2::new(advance, 0.0, 0.0);
        let fp = Footprint::along_step(sector, advance, sweeps);
        // From the predicted end pose the features are at X1 − δ and X2 − δ; detect half-way.
        let z = RangeBearing::new(0.5 * (prior[0].mean[0] + prior[1].mean[0]) - advance, 0.0);
        let scan = if sweeps > 1 { Scan::swept(vec![z], fp, vec![sweeps - 1]) } else { Scan::new(vec![z]) };
        let h1 = [(1, vec![Association::Matched(1)])];
        let h2 = [(1, vec![Association::Matched(0)])];
        let pos = {
            let mut t =
                HypothesisTree::new(unpruned(Scorer::Pos, exact()), Pose2::identity(), &robot_cov, &prior).unwrap();
            t.step(&u, &q, &scan).unwrap();
            t
        };
        assert_eq!(find(&pos, &h1).1.rank_score(), find(&pos, &h2).1.rank_score(), "POS ties h1 and h2");
        for (name, method) in [("exact", exact()), ("monte_carlo", mc()), ("grid", grid())] {
            for scorer in [Scorer::Naps, Scorer::Ums] {
                let what = format!("{name}, {scorer}, {situation}");
                let cfg = unpruned(scorer, method.clone());
                let mut tree = HypothesisTree::new(cfg.clone(), Pose2::identity(), &robot_cov, &prior).unwrap();
                tree.step(&u, &q, &scan).unwrap();
                let (i1, a) = find(&tree, &h1);
                let (i2, b) = find(&tree, &h2);
                println!("{what}: C_neg h1 {:.4}, h2 {:.4}", a.last().negative, b.last().negative);
                // Margins of the construction, not tolerances: X1 is surely in view under h1
                // (P ≈ 1, so ln(1 − 0.9·P) ≈ −2.3; the grid's ŝ·ln(1 − v) ≈ −1.7) and X2
                // ≥ 7 m out of range under h2.
                assert!(
                    b.rank_score() > a.rank_score() + 0.5 && i2 < i1,
                    "{what}: h2 {} vs h1 {}",
                    b.rank_score(),
                    a.rank_score()
                );
                assert!(b.last().negative > -1e-3, "{what}: h2 has no NI: {}", b.last().negative);
                assert!(a.last().negative < -0.5, "{what}: h1 pays for the unseen X1: {}", a.last().negative);
                if name == "grid" {
                    assert_eq!(b.last().negative, 0.0, "{what}");
                    let ni = &cfg.negative_info;
                    let k = chi2_quantile(2, ni.ellipse_probability).unwrap();
                    let fresh = ScanGrid::new(Vec2::new(-40.0, -40.0), Vec2::new(40.0, 40.0), 0.5).unwrap();
                    let x1 =
                        Gaussian2::new_unchecked(a.feature_position(0).unwrap(), a.state().feature_cov(0).unwrap());
                    let s_hat = fresh.weighted_scan_count_with_swept(&x1, k, &a.robot(), &fp);
                    let v = grid_visibility(0, s_hat, ni.prior_visibility, 10.0);
                    let term = grid_feature_term(s_hat, 0, v, 1, ni.min_miss_probability);
                    assert!(s_hat > 0.5, "{what}: X1 was scanned: ŝ = {s_hat}");
                    assert!((a.last().negative - term).abs() <= 1e-12, "{what}: {} vs {term}", a.last().negative);
                    let mut recorded = fresh.clone();
                    recorded.record_swept(&a.robot(), &fp);
                    assert_eq!(a.grid().unwrap(), &recorded, "{what}: the footprint recorded once");
                    assert!(recorded.counts().iter().all(|&c| c <= 1));
                }
            }
        }
    }
}

// ----------------------------------------------------- pruning, brute force

/// A child as the tree plans it, recomputed with the EKF's public API.
#[derive(Debug, Clone)]
struct RefChild {
    parent: usize,
    assignment: Vec<Option<usize>>,
    rank: f64,
    robot: Pose2,
    cov: Mat3,
}

/// Every child of `parents` for one step under the POS scorer: predict,
/// gate (individual `χ²₂`, joint `χ²_{2k}`), enumerate (measurement by
/// measurement, features by index, the star last), score
/// `total.positive(λ)` with `D = distance.apply(d²)` and `N_f` per the
/// configuration, and the robot pose the Bhattacharyya test compares (the
/// posterior of the joint innovation, or the prediction for no match) —
/// the same floating-point operations as the tree, so ranks and poses are
/// bit-identical.
fn reference_children(cfg: &TreeConfig, parents: &[Hypothesis], u: &Pose2, q: &Mat3, scan: &Scan) -> Vec<RefChild> {
    let r = cfg.measurement_noise;
    let ic = chi2_quantile(2, cfg.gate_probability).unwrap();
    let mut out = Vec::new();
    for (pi, p) in parents.iter().enumerate() {
        let mut state = p.state().clone();
        state.predict(u, q).unwrap();
        let n = state.n_features();
        let zs = &scan.measurements;
        let candidates: Vec<Vec<usize>> = zs
            .iter()
            .map(|z| {
                (0..n).filter(|&f| state.predict_measurement(f, &r).unwrap().mahalanobis_sq(z).unwrap() <= ic).collect()
            })
            .collect();
        let mut assignments = Vec::new();
        fn rec(j: usize, cand: &[Vec<usize>], cur: &mut Vec<Option<usize>>, out: &mut Vec<Vec<Option<usize>>>) {
            if j == cand.len() {
                out.push(cur.clone());
                return;
            }
            for &f in &cand[j] {
                if !cur[..j].contains(&Some(f)) {
                    cur[j] = Some(f);
                    rec(j + 1, cand, cur, out);
                }
            }
            cur[j] = None;
            rec(j + 1, cand, cur, out);
        }
        rec(0, &candidates, &mut vec![None; zs.len()], &mut assignments);
        for assignment in assignments {
            let pairings: Vec<Pairing> =
                assignment.iter().zip(zs).filter_map(|(a, z)| a.map(|feature| Pairing { feature, z: *z })).collect();
            let (d2, robot, cov) = if pairings.is_empty() {
                (0.0, state.robot(), state.robot_cov())
            } else {
                let ji = state.joint_innovation(&pairings, &r).unwrap();
                if ji.mahalanobis_sq() > chi2_quantile(2 * pairings.len(), cfg.gate_probability).unwrap() {
                    continue;
                }
                let (pose, cov) = ji.posterior_view(&state).unwrap().robot();
                (ji.mahalanobis_sq(), Pose2::new(pose.x, pose.y, wrap_angle(pose.theta)), cov)
            };
            let matches = pairings
                .iter()
                .filter(|pr| {
                    let info = &p.features()[pr.feature];
                    let counted = cfg.match_count == MatchCount::All || matches!(info.origin, FeatureOrigin::Prior(_));
                    let first = match info.origin {
                        FeatureOrigin::Prior(_) => info.detections == 0,
                        FeatureOrigin::Created { .. } => info.detections <= 1,
                    };
                    counted && (cfg.match_reward == MatchReward::PerMatch || first)
                })
                .count() as u32;
            let terms = ScoreTerms { mahalanobis: cfg.distance.apply(d2), matches, negative: 0.0 };
            let rank = p.total().plus(&terms).positive(cfg.match_weight);
            out.push(RefChild { parent: pi, assignment, rank, robot, cov });
        }
    }
    out
}

/// What the brute-force pruning keeps, in rank order, and its counts.
#[derive(Debug, Default, PartialEq)]
struct Pruned {
    kept: Vec<usize>,
    min_score: u64,
    bhattacharyya: u64,
    cap: u64,
}

/// The pruning of the model, without any shortcut: drop children below the
/// minimum score except the first best; sort by rank, stably; keep a child
/// unless its full Bhattacharyya coefficient with an already kept one
/// exceeds `χ_B`; stop at `H`.
fn reference_prune(cfg: &TreeConfig, children: &[RefChild]) -> Pruned {
    let mut out = Pruned::default();
    let best = (0..children.len()).fold(None, |b: Option<usize>, i| match b {
        Some(j) if children[j].rank >= children[i].rank => b,
        _ => Some(i),
    });
    let mut order: Vec<usize> =
        (0..children.len()).filter(|&i| children[i].rank >= cfg.min_score || Some(i) == best).collect();
    out.min_score = (children.len() - order.len()) as u64;
    order.sort_by(|&a, &b| children[b].rank.total_cmp(&children[a].rank));
    for (n, &i) in order.iter().enumerate() {
        let c = &children[i];
        let similar = out.kept.iter().any(|&k| {
            let bc = bhattacharyya_coefficient_pose(&c.robot, &c.cov, &children[k].robot, &children[k].cov).unwrap();
            bc > cfg.bhattacharyya_threshold
        });
        if similar {
            out.bhattacharyya += 1;
            continue;
        }
        out.kept.push(i);
        if out.kept.len() == cfg.max_hypotheses {
            out.cap = (order.len() - n - 1) as u64;
            break;
        }
    }
    out
}

/// One step of `tree` against the brute force: the same survivors in the
/// same order (rank to the bit, associations, parent), the same counts.
fn step_against_reference(tree: &mut HypothesisTree, u: &Pose2, q: &Mat3, scan: &Scan) -> (Vec<RefChild>, Pruned) {
    let parents = tree.hypotheses().to_vec();
    let step = tree.step_count() + 1;
    let cfg = tree.config().clone();
    let children = reference_children(&cfg, &parents, u, q, scan);
    let expected = reference_prune(&cfg, &children);
    let report = tree.step(u, q, scan).unwrap();
    let d = report.diagnostics;
    assert_eq!(report.children, children.len(), "children");
    assert_eq!(
        (d.min_score_prunes, d.bhattacharyya_prunes, d.cap_prunes, d.bhattacharyya_failures, d.update_failures),
        (expected.min_score, expected.bhattacharyya, expected.cap, 0, 0),
        "pruning counts"
    );
    assert_eq!(tree.hypotheses().len(), expected.kept.len());
    for (h, &k) in tree.hypotheses().iter().zip(&expected.kept) {
        let c = &children[k];
        assert_eq!(h.rank_score(), c.rank, "rank");
        let n_parent = parents[c.parent].features().len();
        let mut stars = 0;
        let want: Vec<Association> = c
            .assignment
            .iter()
            .map(|a| match a {
                Some(f) => Association::Matched(*f),
                None => {
                    stars += 1;
                    Association::New(n_parent + stars - 1)
                }
            })
            .collect();
        assert_eq!(h.associations_at(step).unwrap(), &want[..]);
        assert!(std::ptr::eq(parent_of(h, &parents, step), &parents[c.parent]), "parent");
    }
    (children, expected)
}

/// The children of one step from a fresh tree, with the pose Bhattacharyya
/// coefficient of the pair (`lower`, `higher`) of assignments as the tree
/// computes it (lower tested against higher), the shortcut's position bound
/// on it, and whether the two covariances are bit-identical.
fn pair_bc(
    cfg: &TreeConfig,
    prior: &[Gaussian2],
    robot_cov: &Mat3,
    q: &Mat3,
    scan: &Scan,
    lower: &[Option<usize>],
    higher: &[Option<usize>],
) -> (HypothesisTree, f64, f64, bool) {
    let tree = HypothesisTree::new(cfg.clone(), Pose2::identity(), robot_cov, prior).unwrap();
    let children = reference_children(cfg, tree.hypotheses(), &Pose2::identity(), q, scan);
    let get = |a: &[Option<usize>]| children.iter().find(|c| c.assignment == a).unwrap().clone();
    let (lo, hi) = (get(lower), get(higher));
    assert!(hi.rank > lo.rank, "{higher:?} ranks above {lower:?}");
    let bc = bhattacharyya_coefficient_pose(&lo.robot, &lo.cov, &hi.robot, &hi.cov).unwrap();
    // The shortcut's bound exp(−⅛·Δ_pᵀΣ̄_pp⁻¹Δ_p).
    let avg = (lo.cov + hi.cov) * 0.5;
    let dp = pose_difference(&lo.robot, &hi.robot).xy();
    let pp = Mat2::new(avg[(0, 0)], avg[(0, 1)], avg[(1, 0)], avg[(1, 1)]);
    let bound = (-dp.dot(&(pp.try_inverse().unwrap() * dp)) / 8.0).exp();
    assert!(bc <= bound * (1.0 + 1e-12), "BC {bc} above its position bound {bound}");
    (tree, bc, bound, lo.cov == hi.cov)
}

/// Two children whose pose Bhattacharyya coefficient straddles `χ_B`, in two
/// constructions, each with a parameter that moves the two robot posteriors
/// apart (so BC falls with it); bisection with the tree's own arithmetic
/// ([`reference_children`]) brackets the parameter where BC = χ_B to 1e-13
/// relative. At the lower end (BC just above χ_B) the lower-ranked child
/// must be pruned, at the upper end (just below) kept; the whole step
/// matches the brute force at both ends.
///
/// 1. Two a-priori features `d` apart across the axis, one detection between
///    them (nearer f1): the two matches' posteriors differ in every
///    coordinate and covariance.
/// 2. One feature on the axis and two detections `δ` apart in range: the
///    two single matches have the same `H`, hence bit-identical posterior
///    covariances, and (a diagonal prior, the feature on the axis) means that
///    differ in x only, x uncorrelated with y and θ. Then
///    `BC = exp(−⅛·Δ_x²/Σ_xx)` exactly: the position part of the Mahalanobis
///    term is all of `D_B`, so the shortcut's cut-off `8·ln(1/χ_B)` is met
///    with equality at BC = χ_B — a shortcut any tighter than the bound would
///    skip this pair and keep it.
#[test]
fn bhattacharyya_prunes_just_above_the_threshold_and_keeps_just_below() {
    let mut cfg = common::config(Scorer::Pos, exact(), common::noise());
    cfg.bhattacharyya_threshold = 0.729;
    let chi_b = cfg.bhattacharyya_threshold;
    let q = diag3(1e-3, 1e-3, 1e-5);
    let two_features = |d: f64| {
        let prior = [iso(10.0, -0.5 * d, 0.3), iso(10.0, 0.5 * d, 0.3)];
        let scan = Scan::new(vec![observe(&Pose2::identity(), &Vec2::new(10.0, 0.05))]);
        let (tree, bc, _, _) = pair_bc(&cfg, &prior, &diag3(1.0, 1.0, 0.01), &q, &scan, &[Some(0)], &[Some(1)]);
        (tree, bc, scan, vec![Some(0)])
    };
    let two_detections = |delta: f64| {
        let prior = [iso(10.0, 0.0, 0.3)];
        let scan = Scan::new(vec![RangeBearing::new(10.0, 0.0), RangeBearing::new(10.0 + delta, 0.0)]);
        let (tree, bc, bound, same_cov) =
            pair_bc(&cfg, &prior, &diag3(1.0, 1.0, 0.01), &Mat3::zeros(), &scan, &[None, Some(0)], &[Some(0), None]);
        // The bound is met with equality (1e-12 relative: rounding of the two 2×2 and 3×3 forms).
        assert!(same_cov && (bc - bound).abs() <= 1e-12 * bc, "δ = {delta}: BC {bc} vs bound {bound}");
        (tree, bc, scan, vec![None, Some(0)])
    };
    type Setup<'a> = &'a dyn Fn(f64) -> (HypothesisTree, f64, Scan, Vec<Option<usize>>);
    // Brackets within which both children pass the gates.
    let constructions: [(&str, Setup<'_>, &Mat3, (f64, f64)); 2] = [
        ("two features", &two_features, &q, (0.05, 3.0)),
        ("two detections", &two_detections, &Mat3::zeros(), (0.05, 1.5)),
    ];
    for (what, setup, q, (mut lo, mut hi)) in constructions {
        assert!(setup(lo).1 > chi_b && setup(hi).1 < chi_b, "{what}: the bracket");
        while hi - lo > 1e-13 * hi {
            let mid = 0.5 * (lo + hi);
            if setup(mid).1 > chi_b {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (mut above, bc_above, scan_above, lower) = setup(lo);
        let (mut below, bc_below, scan_below, _) = setup(hi);
        println!("{what}: at {hi:.15} BC {bc_above:.17} / {bc_below:.17} around χ_B = {chi_b}");
        assert!(bc_above > chi_b && bc_below <= chi_b && bc_above - bc_below < 1e-11, "{what}");
        let n_prior = above.ml().features().len();
        let (_, pruned) = step_against_reference(&mut above, &Pose2::identity(), q, &scan_above);
        let (_, kept) = step_against_reference(&mut below, &Pose2::identity(), q, &scan_below);
        let mut stars = 0;
        let want: Vec<Association> = lower
            .iter()
            .map(|a| match a {
                Some(f) => Association::Matched(*f),
                None => {
                    stars += 1;
                    Association::New(n_prior + stars - 1)
                }
            })
            .collect();
        let has = |t: &HypothesisTree| t.hypotheses().iter().any(|h| h.associations_at(1).unwrap() == &want[..]);
        println!("{what}: Bhattacharyya prunes {} above, {} below", pruned.bhattacharyya, kept.bhattacharyya);
        assert!(!has(&above) && pruned.bhattacharyya >= 1, "{what}: BC just above χ_B: {want:?} is pruned");
        assert!(has(&below) && kept.bhattacharyya + 1 == pruned.bhattacharyya, "{what}: BC just below χ_B: it is kept");
    }
}

/// The whole pruning against the brute force on random small trees: 3–6
/// features ahead, 1–3 detections near them, two steps (the second from
/// every survivor of the first), random `H`, `χ_B`, minimum score, `D` scale
/// and `N_f` reading. Survivors, their order (rank to the bit), their
/// associations and parents, and every counter must match at both steps.
/// The reference computes every Bhattacharyya coefficient in full, so a
/// shortcut that ever disagreed with it would show as a different survivor.
#[test]
fn pruning_matches_a_brute_force_on_random_small_trees() {
    let strategy = (
        proptest::collection::vec((6.0..18.0f64, -5.0..5.0f64, 0.2..1.0f64), 3..=6),
        proptest::collection::vec((0usize..6, -0.6..0.6f64, -0.6..0.6f64), 1..=3),
        proptest::collection::vec((0usize..6, -0.6..0.6f64, -0.6..0.6f64), 1..=2),
        (0.3..3.0f64, 0.3..3.0f64, 0.005..0.05f64),
        (1usize..=6, 0.05..0.99f64, -10.0..30.0f64, any::<bool>(), any::<bool>()),
    );
    let mut runner = TestRunner::new(fixed(512, 0xB0A7D));
    let (pairs_near, total_bc) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    runner
        .run(&strategy, |(fs, z1, z2, (sx, sy, st), (h, chi_b, min_score, squared, per_feature))| {
            let prior: Vec<Gaussian2> = fs.iter().map(|&(x, y, s)| iso(x, y, s)).collect();
            let near = |&(k, dx, dy): &(usize, f64, f64), pose: &Pose2| {
                let f = prior[k % prior.len()].mean;
                observe(pose, &Vec2::new(f[0] + dx, f[1] + dy))
            };
            let mut cfg = common::config(Scorer::Pos, exact(), common::noise());
            cfg.max_hypotheses = h;
            cfg.bhattacharyya_threshold = chi_b;
            cfg.min_score = min_score;
            cfg.distance = if squared { DistanceScale::Squared } else { DistanceScale::HalfSquared };
            cfg.match_reward = if per_feature { MatchReward::PerFeature } else { MatchReward::PerMatch };
            let mut tree = HypothesisTree::new(cfg.clone(), Pose2::identity(), &diag3(sx, sy, st), &prior).unwrap();
            let q = diag3(0.05, 0.05, 0.002);
            let steps = [
                (Pose2::identity(), Scan::new(z1.iter().map(|z| near(z, &Pose2::identity())).collect())),
                (
                    Pose2::new(1.0, 0.0, 0.02),
                    Scan::new(z2.iter().map(|z| near(z, &Pose2::new(1.0, 0.0, 0.02))).collect()),
                ),
            ];
            for (u, scan) in &steps {
                let (children, _) = step_against_reference(&mut tree, u, &q, scan);
                for (i, a) in children.iter().enumerate() {
                    for b in &children[..i] {
                        let bc = bhattacharyya_coefficient_pose(&a.robot, &a.cov, &b.robot, &b.cov).unwrap();
                        total_bc.set(total_bc.get() + 1);
                        if (bc / chi_b).ln().abs() < 0.1 {
                            pairs_near.set(pairs_near.get() + 1);
                        }
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    println!("{} of {} child pairs within 10 % of χ_B", pairs_near.get(), total_bc.get());
    assert!(pairs_near.get() > 20, "the random trees test the threshold itself");
}

/// The shortcut's bound through the public Gaussian functions: for any two
/// pose Gaussians, `BC ≤ exp(−⅛·Δ_pᵀΣ̄_pp⁻¹Δ_p)` and `BC ≤ exp(−⅛·Δ_θ²/Σ̄_θθ)`
/// (a marginal's Mahalanobis term is at most the joint one, and the
/// determinant term of `D_B` is ≥ 0), to 1e-12 relative; and with equal,
/// block-diagonal covariances and no heading difference it is an equality
/// (to 1e-12), so a cut-off at `8·ln(1/χ_B)` on the position part is as
/// tight as a Bhattacharyya shortcut can be.
#[test]
fn bhattacharyya_is_below_its_marginal_mahalanobis_bounds() {
    let strategy = (proptest::collection::vec(-1.0..1.0f64, 12), (-3.0..3.0f64, -3.0..3.0f64, -0.5..0.5f64));
    let mut runner = TestRunner::new(fixed(2000, 0xBC));
    runner
        .run(&strategy, |(l, (dx, dy, dt))| {
            let spd = |o: usize| {
                let m = Mat3::new(
                    1.0 + l[o].abs(),
                    0.0,
                    0.0,
                    l[o + 1],
                    0.5 + l[o + 2].abs(),
                    0.0,
                    0.3 * l[o + 3],
                    0.2 * l[o + 4],
                    0.05 + 0.1 * l[o + 5].abs(),
                );
                m * m.transpose()
            };
            let (c1, c2) = (spd(0), spd(6));
            let (m1, m2) = (Pose2::new(dx, dy, dt), Pose2::identity());
            let bc = bhattacharyya_coefficient_pose(&m1, &c1, &m2, &c2).unwrap();
            let avg = (c1 + c2) * 0.5;
            let diff: Vec3 = pose_difference(&m1, &m2);
            let pp = Mat2::new(avg[(0, 0)], avg[(0, 1)], avg[(1, 0)], avg[(1, 1)]);
            let dp = Vec2::new(diff[0], diff[1]);
            let q_pos = dp.dot(&(pp.try_inverse().unwrap() * dp));
            let q_theta = diff[2] * diff[2] / avg[(2, 2)];
            prop_assert!(
                bc <= (-q_pos / 8.0).exp() * (1.0 + 1e-12),
                "BC {bc} > exp(−q_pos/8) = {}",
                (-q_pos / 8.0).exp()
            );
            prop_assert!(bc <= (-q_theta / 8.0).exp() * (1.0 + 1e-12));
            // Equality: equal covariances, position-heading blocks uncorrelated, no heading difference.
            let mut c = c1;
            for i in 0..2 {
                c[(i, 2)] = 0.0;
                c[(2, i)] = 0.0;
            }
            let same = bhattacharyya_coefficient_pose(&Pose2::new(dx, dy, 0.0), &c, &m2, &c).unwrap();
            let pp = Mat2::new(c[(0, 0)], c[(0, 1)], c[(1, 0)], c[(1, 1)]);
            let q = dp.dot(&(pp.try_inverse().unwrap() * dp));
            prop_assert!((same - (-q / 8.0).exp()).abs() <= 1e-12 * same.max(1e-300) + 1e-300);
            Ok(())
        })
        .unwrap();
}

/// A minimum score above every child's: the tree keeps exactly the best
/// child (it never dies of its own threshold) and counts the others as
/// minimum-score prunes, step after step. With Figure 3-1's POS tie the
/// kept child is the first of the equal bests in generation order (X1,
/// feature 0). Checked against the brute force for POS over three steps,
/// and against an unpruned twin for NAPS and UMS (whose best child is the
/// twin's ML).
#[test]
fn the_minimum_score_keeps_exactly_the_best_child() {
    let prior = [iso(10.0, 0.0, 0.3), iso(12.0, 3.0, 0.3), iso(15.0, -2.0, 0.5)];
    let robot_cov = diag3(0.5, 0.5, 0.01);
    let q = diag3(0.05, 0.05, 0.002);
    let u = Pose2::new(1.0, 0.0, 0.0);
    let mut cfg = common::config(Scorer::Pos, exact(), common::noise());
    cfg.min_score = 1e9;
    let mut tree = HypothesisTree::new(cfg.clone(), Pose2::identity(), &robot_cov, &prior).unwrap();
    let mut pose = Pose2::identity();
    for _ in 0..3 {
        pose = pose.compose(&u);
        let scan = Scan::new(vec![observe(&pose, &Vec2::new(10.1, 0.1)), observe(&pose, &Vec2::new(12.0, 2.8))]);
        let before = tree.diagnostics().min_score_prunes;
        let (children, expected) = step_against_reference(&mut tree, &u, &q, &scan);
        assert!(children.len() >= 3, "several children: {}", children.len());
        assert_eq!(tree.hypotheses().len(), 1);
        let best = children.iter().map(|c| c.rank).fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(tree.ml().rank_score(), best);
        assert!(best < cfg.min_score);
        assert_eq!(expected.min_score, children.len() as u64 - 1);
        assert_eq!(tree.diagnostics().min_score_prunes - before, children.len() as u64 - 1);
    }
    // The first of equal bests.
    let (fig, fig_cov, z) = figure_3_1(0.1);
    let mut t = HypothesisTree::new(cfg.clone(), Pose2::identity(), &fig_cov, &fig).unwrap();
    let report = t.step(&Pose2::identity(), &q, &Scan::new(vec![z])).unwrap();
    assert_eq!((report.children, report.survivors, report.diagnostics.min_score_prunes), (3, 1, 2));
    assert_eq!(t.ml().associations_at(1).unwrap(), [Association::Matched(0)]);
    // NAPS and UMS: the survivor is the unpruned twin's ML.
    for scorer in [Scorer::Naps, Scorer::Ums] {
        let mut c = common::config(scorer, mc(), common::noise());
        c.min_score = 1e9;
        let mut pruned = HypothesisTree::new(c, Pose2::identity(), &robot_cov, &prior).unwrap();
        let mut twin = HypothesisTree::new(unpruned(scorer, mc()), Pose2::identity(), &robot_cov, &prior).unwrap();
        let scan = Scan::new(vec![observe(&u, &Vec2::new(10.1, 0.1)), observe(&u, &Vec2::new(12.0, 2.8))]);
        let report = pruned.step(&u, &q, &scan).unwrap();
        twin.step(&u, &q, &scan).unwrap();
        assert_eq!(report.survivors, 1, "{scorer}");
        assert_eq!(report.diagnostics.min_score_prunes, report.children as u64 - 1, "{scorer}");
        assert_eq!(pruned.ml().rank_score(), twin.ml().rank_score(), "{scorer}");
        assert_eq!(history(pruned.ml()), history(twin.ml()), "{scorer}");
    }
}
