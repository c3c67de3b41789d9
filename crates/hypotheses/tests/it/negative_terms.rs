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
//! * The pruning against a brute force is in `pruning.rs`.
#![allow(clippy::unwrap_used, clippy::panic)]

use crate::common;
use crate::terms_support;
use terms_support::*;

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

// ------------------------------------------- C_neg explained, term by term

/// `explain_negative` after each of the survey's six steps: for every live
/// hypothesis its terms add up to the `C_neg,t` the tree summed (to 1e-12),
/// for the exact and the Monte Carlo method, one sector and four sweeps,
/// NAPS and UMS; each term is `ln_miss` of its own `P_f` and `v̂`, the `v̂`
/// the one before the step (the parent's), and the never-detected F1 is
/// among the terms of the ML at every step. What it cannot explain it names
/// (`naps-experiment/tests/explain_negative.rs` does the same over whole
/// baseline missions).
#[test]
fn explained_terms_add_up_to_c_neg() {
    let survey = Survey::new();
    let u = Pose2::new(1.5, 0.0, 0.0);
    let q = diag3(0.05, 0.05, 0.004);
    for (method, name) in [(exact(), "exact"), (mc(), "monte_carlo")] {
        for scorer in [Scorer::Naps, Scorer::Ums] {
            for swept in [false, true] {
                let mut cfg = common::config(scorer, method.clone(), common::noise());
                cfg.sector = survey.sector;
                cfg.max_hypotheses = 8;
                let fp = swept.then(|| Footprint::along_step(survey.sector, u.x, 4));
                let what = format!("{name}, {scorer}, swept {swept}");
                let mut tree =
                    HypothesisTree::new(cfg.clone(), Pose2::identity(), &diag3(0.4, 0.4, 0.02), &survey.prior).unwrap();
                let empty = Scan::new(Vec::new());
                assert_eq!(tree.explain_negative(0, &empty), Err(ExplainError::NoStep), "{what}");
                let mut pose = Pose2::identity();
                for step in 1..=6u32 {
                    pose = pose.compose(&u);
                    let scan = survey.scan(&pose, fp);
                    let parents = tree.hypotheses().to_vec();
                    tree.step(&u, &q, &scan).unwrap();
                    for (i, child) in tree.hypotheses().iter().enumerate() {
                        let terms = tree.explain_negative(i, &scan).unwrap();
                        let sum: f64 = terms.iter().map(|t| t.term).sum();
                        let got = child.last().negative;
                        assert!((sum - got).abs() <= 1e-12, "{what}, step {step}, hypothesis {i}: {sum} vs {got}");
                        let parent = parent_of(child, &parents, step);
                        for t in &terms {
                            let floor = cfg.negative_info.min_miss_probability;
                            assert_eq!(t.term, ln_miss(t.visibility, t.p_f, floor), "{what}");
                            let before = parent.features()[t.feature].visibility;
                            assert!(
                                (t.visibility - before).abs() <= 1e-15,
                                "{what}: v̂ {} vs the parent's {before}",
                                t.visibility
                            );
                            assert!(!matched(child, step).contains(&t.feature), "{what}: a matched feature explained");
                        }
                        if i == 0 {
                            assert!(
                                terms.iter().any(|t| t.feature == 1 && t.in_view),
                                "{what}, step {step}: F1 unseen"
                            );
                        }
                    }
                }
                let live = tree.hypotheses().len();
                let scan = survey.scan(&pose, fp);
                assert_eq!(
                    tree.explain_negative(live, &scan),
                    Err(ExplainError::NoSuchHypothesis { index: live, live })
                );
            }
        }
    }
    // POS, the grid, the prior state, a gain of 1: named, after a step.
    let cases = [
        (Scorer::Pos, exact(), NiState::Posterior, 0.1, ExplainError::NoNegativeInformation { scorer: Scorer::Pos }),
        (Scorer::Naps, grid(), NiState::Posterior, 0.1, ExplainError::GridMethod),
        (Scorer::Naps, exact(), NiState::Prior, 0.1, ExplainError::PriorState),
        (Scorer::Naps, exact(), NiState::Posterior, 1.0, ExplainError::VisibilityForgotten { gain: 1.0 }),
    ];
    for (scorer, method, evaluate_on, gain, want) in cases {
        let mut cfg = common::config(scorer, method, common::noise());
        cfg.sector = survey.sector;
        cfg.negative_info.evaluate_on = evaluate_on;
        cfg.negative_info.iir_gain = gain;
        let mut tree = HypothesisTree::new(cfg, Pose2::identity(), &diag3(0.4, 0.4, 0.02), &survey.prior).unwrap();
        let scan = survey.scan(&u, None);
        tree.step(&u, &q, &scan).unwrap();
        assert_eq!(tree.explain_negative(0, &scan), Err(want.clone()));
        assert!(want.to_string().contains(' '), "{want}");
    }
}

// ------------------------------------------------------- rankings by algebra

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
