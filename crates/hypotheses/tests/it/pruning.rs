//! The tree's pruning against a brute force: Bhattacharyya at `χ_B` to the
//! last bit, the whole pruning (minimum score, rank, Bhattacharyya, cap) on
//! random small trees, the shortcut's bounds, and the minimum score that
//! never removes the best child. (Split from `negative_terms.rs`.)
#![allow(clippy::unwrap_used, clippy::panic)]

use crate::common;
use crate::terms_support;
use terms_support::*;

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

/// Every child of `parents` for one step under the POS or NAPS scorer:
/// predict, gate (individual `χ²₂`, joint `χ²_{2k}`), enumerate (measurement
/// by measurement, features by index, the star last), score
/// `total.positive(λ)` with `D = distance.apply(d²)` and `N_f` per the
/// configuration, and the robot pose the Bhattacharyya test compares (the
/// posterior of the joint innovation, or the prediction for no match) —
/// the same floating-point operations as the tree, so POS ranks and poses
/// are bit-identical. Under NAPS the rank adds [`reference_c_neg`], which is
/// computed independently of the tree (see there), so NAPS ranks agree only
/// to [`NAPS_RANK_TOL`].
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
            let (d2, robot, cov, posterior) = if pairings.is_empty() {
                (0.0, state.robot(), state.robot_cov(), None)
            } else {
                let ji = state.joint_innovation(&pairings, &r).unwrap();
                if ji.mahalanobis_sq() > chi2_quantile(2 * pairings.len(), cfg.gate_probability).unwrap() {
                    continue;
                }
                let (pose, cov) = ji.posterior_view(&state).unwrap().robot();
                let posterior = (cfg.scorer == Scorer::Naps).then(|| state.updated_copy(&ji).unwrap());
                (ji.mahalanobis_sq(), Pose2::new(pose.x, pose.y, wrap_angle(pose.theta)), cov, posterior)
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
            let negative = match cfg.scorer {
                Scorer::Naps => reference_c_neg(cfg, p, posterior.as_ref().unwrap_or(&state), &assignment),
                _ => 0.0,
            };
            let terms = ScoreTerms { mahalanobis: cfg.distance.apply(d2), matches, negative };
            let total = p.total().plus(&terms);
            let rank = match cfg.scorer {
                Scorer::Naps => total.naps(cfg.match_weight),
                _ => total.positive(cfg.match_weight),
            };
            out.push(RefChild { parent: pi, assignment, rank, robot, cov });
        }
    }
    out
}

/// How far a NAPS rank of the reference may be from the tree's: per
/// feature `|d ln(1 − v̂P)/dP|·δP` with `δP` the tree's quadrature tolerance
/// (1e-10, `TREE_TOL`) plus the reference's (1e-12) plus the posterior read
/// from the updated state instead of the tree's `PosteriorView` (~1e-15
/// relative, taken as 1e-10); with `v̂ ≤ 1`, `P ≤ 0.99` here and at most 6
/// features, 6·100·3e-10 < 1e-6. Two steps add two such errors.
const NAPS_RANK_TOL: f64 = 1e-6;

/// `C_neg` of a child from scratch, without the tree: for every feature of
/// the parent that the child's assignment leaves unmatched, the robot–feature
/// marginal of the child's posterior (the prediction for no match), its
/// relative Gaussian, `P_f` by the exact quadrature at 1e-12 over the
/// configured sector, and `ln(1 − v̂·P_f)` with the parent's `v̂`, floored as
/// the model floors it (`ln_miss`).
fn reference_c_neg(cfg: &TreeConfig, parent: &Hypothesis, posterior: &SlamState, assignment: &[Option<usize>]) -> f64 {
    let ex = Exact::new(1e-12).unwrap();
    let mut c_neg = 0.0;
    for (f, info) in parent.features().iter().enumerate() {
        if assignment.contains(&Some(f)) {
            continue;
        }
        let (mean, cov) = posterior.robot_feature_marginal(f).unwrap();
        let p = ex.estimate(&relative_gaussian(&mean, &cov), &cfg.sector).unwrap().value;
        c_neg += ln_miss(info.visibility, p, cfg.negative_info.min_miss_probability);
    }
    c_neg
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
/// same order (rank to the bit under POS, to [`NAPS_RANK_TOL`] under NAPS;
/// associations, parent), the same counts. `None` (NAPS only): the step was
/// taken but not compared, because two reference ranks, or a rank and the
/// minimum score, are closer than twice the tolerance — there the order is
/// decided by rounding, which the reference does not share with the tree.
fn step_against_reference(
    tree: &mut HypothesisTree,
    u: &Pose2,
    q: &Mat3,
    scan: &Scan,
) -> Option<(Vec<RefChild>, Pruned)> {
    let parents = tree.hypotheses().to_vec();
    let step = tree.step_count() + 1;
    let cfg = tree.config().clone();
    let children = reference_children(&cfg, &parents, u, q, scan);
    let tol = if cfg.scorer == Scorer::Naps { NAPS_RANK_TOL } else { 0.0 };
    if tol > 0.0 {
        let mut ranks: Vec<f64> = children.iter().map(|c| c.rank).collect();
        ranks.sort_by(f64::total_cmp);
        let tie = ranks.windows(2).any(|w| w[1] - w[0] < 2.0 * tol);
        if tie || ranks.iter().any(|r| (r - cfg.min_score).abs() < 2.0 * tol) {
            tree.step(u, q, scan).unwrap();
            return None;
        }
    }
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
        if tol == 0.0 {
            assert_eq!(h.rank_score(), c.rank, "rank");
        } else {
            assert!((h.rank_score() - c.rank).abs() <= tol, "rank {} vs the reference {}", h.rank_score(), c.rank);
        }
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
    Some((children, expected))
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
        let (_, pruned) = step_against_reference(&mut above, &Pose2::identity(), q, &scan_above).unwrap();
        let (_, kept) = step_against_reference(&mut below, &Pose2::identity(), q, &scan_below).unwrap();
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
    let (near, _, skipped) = random_trees_against_reference(Scorer::Pos, 512, 0xB0A7D);
    assert!(near > 20, "the random trees test the threshold itself");
    assert_eq!(skipped, 0, "POS ranks are bit-identical: no step is skipped");
}

/// The same brute force under NAPS (the audit's request: NAPS pruning was
/// compared only with itself, lazy against eager). The reference ranks add
/// `C_neg` recomputed without the tree ([`reference_c_neg`]), so the
/// ordering, the minimum score, Bhattacharyya and the cap are checked on
/// scores that include negative information; steps whose reference ranks
/// nearly tie are taken but not compared, and must stay rare (< 5 % of the
/// 512 × 2 steps: a tie needs two children whose scores agree to 2e-6).
#[test]
fn naps_pruning_matches_a_brute_force_on_random_small_trees() {
    let (near, compared, skipped) = random_trees_against_reference(Scorer::Naps, 512, 0x7A95);
    assert!(near > 20, "the random trees test the threshold itself");
    assert!(skipped * 20 < compared + skipped, "{skipped} of {} steps skipped as near-ties", compared + skipped);
}

/// `cases` random two-step trees under `scorer`, each step checked by
/// [`step_against_reference`]: (child pairs within 10 % of `χ_B`, steps
/// compared, steps skipped as near-ties).
fn random_trees_against_reference(scorer: Scorer, cases: u32, seed: u64) -> (usize, usize, usize) {
    let strategy = (
        proptest::collection::vec((6.0..18.0f64, -5.0..5.0f64, 0.2..1.0f64), 3..=6),
        proptest::collection::vec((0usize..6, -0.6..0.6f64, -0.6..0.6f64), 1..=3),
        proptest::collection::vec((0usize..6, -0.6..0.6f64, -0.6..0.6f64), 1..=2),
        (0.3..3.0f64, 0.3..3.0f64, 0.005..0.05f64),
        (1usize..=6, 0.05..0.99f64, -10.0..30.0f64, any::<bool>(), any::<bool>()),
    );
    let mut runner = TestRunner::new(fixed(cases, seed));
    let (pairs_near, total_bc) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    let (compared, skipped) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    runner
        .run(&strategy, |(fs, z1, z2, (sx, sy, st), (h, chi_b, min_score, squared, per_feature))| {
            let prior: Vec<Gaussian2> = fs.iter().map(|&(x, y, s)| iso(x, y, s)).collect();
            let near = |&(k, dx, dy): &(usize, f64, f64), pose: &Pose2| {
                let f = prior[k % prior.len()].mean;
                observe(pose, &Vec2::new(f[0] + dx, f[1] + dy))
            };
            let mut cfg = common::config(scorer, exact(), common::noise());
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
                let Some((children, _)) = step_against_reference(&mut tree, u, &q, scan) else {
                    skipped.set(skipped.get() + 1);
                    continue;
                };
                compared.set(compared.get() + 1);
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
    println!(
        "{scorer:?}: {} of {} child pairs within 10 % of χ_B; {} steps compared, {} skipped as near-ties",
        pairs_near.get(),
        total_bc.get(),
        compared.get(),
        skipped.get()
    );
    (pairs_near.get(), compared.get(), skipped.get())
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
        let (children, expected) = step_against_reference(&mut tree, &u, &q, &scan).unwrap();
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

/// `χ_B = 1`, the "no Bhattacharyya pruning" setting: two children with
/// bit-identical robot posteriors (twin a-priori features at one place, one
/// detection of them) have BC = 1 exactly, and "BC > χ_B merges" keeps both.
/// A `>=` in the comparison would merge them.
#[test]
fn chi_b_one_keeps_children_whose_poses_are_identical() {
    let mut cfg = common::config(Scorer::Pos, exact(), common::noise());
    cfg.bhattacharyya_threshold = 1.0;
    let prior = [iso(10.0, 1.0, 0.3), iso(10.0, 1.0, 0.3)];
    let robot_cov = diag3(0.5, 0.5, 0.01);
    let q = diag3(1e-3, 1e-3, 1e-5);
    let scan = Scan::new(vec![observe(&Pose2::identity(), &Vec2::new(10.05, 1.0))]);
    let mut tree = HypothesisTree::new(cfg.clone(), Pose2::identity(), &robot_cov, &prior).unwrap();
    // The construction: the two matches' posteriors are the same bits, BC = 1.
    let children = reference_children(&cfg, tree.hypotheses(), &Pose2::identity(), &q, &scan);
    let get = |f: usize| children.iter().find(|c| c.assignment == [Some(f)]).unwrap();
    let (a, b) = (get(0), get(1));
    assert_eq!((a.robot, a.cov, a.rank), (b.robot, b.cov, b.rank), "twins");
    assert_eq!(bhattacharyya_coefficient_pose(&a.robot, &a.cov, &b.robot, &b.cov).unwrap(), 1.0);
    let (_, expected) = step_against_reference(&mut tree, &Pose2::identity(), &q, &scan).unwrap();
    assert_eq!(expected.bhattacharyya, 0);
    for f in 0..2 {
        assert!(
            tree.hypotheses().iter().any(|h| h.associations_at(1).unwrap() == [Association::Matched(f)]),
            "the match to twin {f} survives at χ_B = 1"
        );
    }
}

/// The brute force where the shortcut's bound is an equality, at a
/// threshold just below a pair's coefficient. One to three a-priori features
/// on the robot's axis (diagonal covariances) and two detections straight
/// ahead: the pairs of single matches have bit-identical posterior
/// covariances and differ in x only, so `BC = exp(−⅛·Δ_x²/Σ_xx)` meets the
/// position bound with equality. `χ_B` is then drawn just below one such
/// pair's coefficient (by a relative 1e-12 … 1e-3): the pair must be merged,
/// exactly as the brute force (full coefficients) says. A shortcut cut-off
/// tighter than `8·ln(1/χ_B)` by less than 0.1 % keeps it; the random trees
/// above never come that close.
#[test]
fn pruning_matches_the_brute_force_where_the_shortcut_bound_is_tight() {
    let strategy = (
        proptest::collection::vec((6.0..16.0f64, 0.2..0.8f64), 1..=3),
        (0usize..3, -0.3..0.3f64, 0.05..1.2f64),
        (0.3..2.0f64, 0.3..2.0f64, 0.01..0.1f64),
        (2usize..=8, -12.0..-3.0f64, 0usize..64, 0.0..1.0f64),
    );
    let mut runner = TestRunner::new(fixed(256, 0xB0A7E));
    let (tight, merged) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    runner
        .run(&strategy, |(fs, (k, dr, delta), (sx, sy, st), (h, log_eps, pick, min_score))| {
            let prior: Vec<Gaussian2> = fs.iter().map(|&(x, s)| iso(x, 0.0, s)).collect();
            let r = prior[k % prior.len()].mean[0] + dr;
            let scan = Scan::new(vec![RangeBearing::new(r, 0.0), RangeBearing::new(r + delta, 0.0)]);
            let robot_cov = diag3(sx, sy, st);
            let mut cfg = common::config(Scorer::Pos, exact(), common::noise());
            cfg.max_hypotheses = h;
            cfg.min_score = -1e4 * min_score;
            let tree = HypothesisTree::new(cfg.clone(), Pose2::identity(), &robot_cov, &prior).unwrap();
            let children = reference_children(&cfg, tree.hypotheses(), &Pose2::identity(), &Mat3::zeros(), &scan);
            // The pairs of equal covariance whose coefficient is a usable threshold.
            let mut pairs = Vec::new();
            for (i, a) in children.iter().enumerate() {
                for b in &children[..i] {
                    let bc = bhattacharyya_coefficient_pose(&a.robot, &a.cov, &b.robot, &b.cov).unwrap();
                    if a.cov == b.cov && a.rank != b.rank && bc > 0.05 && bc < 0.999 {
                        pairs.push(bc);
                    }
                }
            }
            if pairs.is_empty() {
                return Ok(());
            }
            tight.set(tight.get() + 1);
            cfg.bhattacharyya_threshold = pairs[pick % pairs.len()] * (1.0 - 10f64.powf(log_eps));
            let mut tree = HypothesisTree::new(cfg.clone(), Pose2::identity(), &robot_cov, &prior).unwrap();
            let (_, expected) = step_against_reference(&mut tree, &Pose2::identity(), &Mat3::zeros(), &scan).unwrap();
            merged.set(merged.get() + usize::from(expected.bhattacharyya > 0));
            Ok(())
        })
        .unwrap();
    println!("{} cases at a tight pair, {} with a Bhattacharyya merge", tight.get(), merged.get());
    assert!(tight.get() > 100 && merged.get() > 50, "the cases reach the cut-off");
}
