//! The baselines as math, on random problems (a fixed proptest seed;
//! `PROPTEST_CASES`, `PROPTEST_RNG_SEED` widen a local hunt):
//!
//! - JCBB is the exhaustive search of its space (every assignment of
//!   distinct features whose pairings are individually compatible and whose
//!   every prefix passes the joint gate), with either tie rule: the bound
//!   never changes the answer.
//! - Every JCBB pairing passes the individual gate and every prefix the
//!   joint gate; its reported `d²` is the joint statistic of its pairings.
//! - NN pairs distinct, individually compatible features, each the nearest
//!   left; JCBB pairs at least as many as NN whenever NN's assignment is
//!   jointly compatible (not always otherwise: a pinned counter-example).
//! - The same input gives the same bits.
//!
//! Tolerances: none — the checks compare the same computations (the
//! exhaustive search calls the same `joint_sq` on the same pairings in the
//! same order), so equalities are exact.

#![allow(clippy::unwrap_used, clippy::panic)]

use crate::common;

use common::*;
use naps_baselines::{
    Baseline, Compatibility, Innovations, JcbbConfig, MatrixPrediction, StatePrediction, TieBreak, jcbb,
    nearest_neighbour,
};
use naps_geometry::{Mat2, RangeBearing};
use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, RngSeed};

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn config(cases: u64) -> ProptestConfig {
    ProptestConfig {
        cases: env_or("PROPTEST_CASES", cases) as u32,
        rng_seed: RngSeed::Fixed(env_or("PROPTEST_RNG_SEED", 2001)),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn draws() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.0..1.0f64, 64..256)
}

const TIES: [TieBreak; 2] = [TieBreak::FirstFound, TieBreak::SmallestDistance];

/// The checks shared by both problem sources.
fn check_all<I: Innovations>(compat: &Compatibility<I>) -> Result<(), TestCaseError> {
    let m = compat.n_measurements();
    let first = jcbb(compat, &JcbbConfig { ties: TieBreak::FirstFound });
    for ties in TIES {
        let ours = jcbb(compat, &JcbbConfig { ties });
        let (expected, d2) = exhaustive(compat, ties);
        prop_assert_eq!(&ours.assignment, &expected, "{:?}", ties);
        prop_assert_eq!(ours.mahalanobis_sq, d2);
        prop_assert_eq!(ours.pairings, ours.assignment.iter().flatten().count());
        // Gates: individual, every prefix joint, distinct features.
        prop_assert_eq!(prefix_compatible(compat, &ours.assignment), Some(ours.mahalanobis_sq));
        // Same count under either rule; the smallest-distance rule never a larger d².
        prop_assert_eq!(ours.pairings, first.pairings);
        if ties == TieBreak::SmallestDistance {
            prop_assert!(ours.mahalanobis_sq <= first.mahalanobis_sq);
        }
        // Determinism: the same bits, the same search.
        prop_assert_eq!(&jcbb(compat, &JcbbConfig { ties }), &ours);
    }
    let nn = nearest_neighbour(compat);
    prop_assert_eq!(nn.len(), m);
    prop_assert!(distinct(&nn));
    for j in 0..m {
        let left: Vec<usize> = compat.candidates(j).iter().copied().filter(|f| !nn[..j].contains(&Some(*f))).collect();
        match nn[j] {
            None => prop_assert!(left.is_empty(), "measurement {j} left {left:?} unpaired"),
            Some(f) => {
                prop_assert!(compat.is_compatible(j, f));
                prop_assert!(left.contains(&f));
                let d = compat.mahalanobis_sq(j, f);
                for g in left {
                    // The nearest; of equal distances, the lowest index.
                    prop_assert!(d < compat.mahalanobis_sq(j, g) || (d == compat.mahalanobis_sq(j, g) && f <= g));
                }
            }
        }
    }
    prop_assert_eq!(nearest_neighbour(compat), nn.clone());
    if prefix_compatible(compat, &nn).is_some() {
        prop_assert!(
            first.pairings >= nn.iter().flatten().count(),
            "NN {nn:?} is jointly compatible, JCBB {:?}",
            first
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(1024))]

    #[test]
    fn jcbb_is_the_exhaustive_search_on_matrix_problems(m in 1..=5usize, n in 1..=6usize, u in draws()) {
        let compat = Compatibility::new(matrix_problem(m, n, &u), 0.95).unwrap();
        check_all(&compat)?;
    }
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn jcbb_is_the_exhaustive_search_on_slam_states(
        m in 1..=4usize,
        n_prior in 0..=3usize,
        n_mapped in 0..=2usize,
        p in prop_oneof![Just(0.95), Just(0.99), Just(0.8)],
        u in draws(),
    ) {
        let (state, scan, noise) = state_problem(m, n_prior, n_mapped, &u);
        let prediction = StatePrediction::new(&state, &scan, &noise).unwrap();
        let compat = Compatibility::new(prediction, p).unwrap();
        check_all(&compat)?;
        // The public path gives the same answer and the joint innovation of it.
        for ties in TIES {
            let baseline = Baseline { method: naps_baselines::Method::Jcbb(ties), gate_probability: p, noise };
            let association = baseline.associate(&state, &scan).unwrap();
            let expected = jcbb(&compat, &JcbbConfig { ties });
            prop_assert_eq!(&association.assignment, &expected.assignment);
            prop_assert_eq!(association.mahalanobis_sq(), expected.mahalanobis_sq);
            prop_assert_eq!(association.joint.as_ref().map_or(0, |j| j.len()), expected.pairings);
        }
        let nn = Baseline::nearest_neighbour(p, noise).associate(&state, &scan).unwrap();
        prop_assert_eq!(&nn.assignment, &nearest_neighbour(&compat));
    }
}

/// NN's pairings need not be jointly compatible, and then it can pair more
/// than JCBB: two features whose predicted ranges are 0.99 correlated
/// (one robot error moves both), measured 1.8σ long and 1.8σ short.
/// Each is individually fine (d² = 3.24 ≤ 5.99), together they are not
/// (d² ≈ 649 > χ²₄ = 9.49).
#[test]
fn nn_can_pair_more_than_jcbb_when_its_pairing_is_not_jointly_compatible() {
    let (s, rho) = (1.0, 0.99);
    let h = vec![RangeBearing::new(10.0, -0.3), RangeBearing::new(10.0, 0.3)];
    // Rows/cols: r0, b0, r1, b1; R adds 0 to the ranges here (exact numbers).
    #[rustfmt::skip]
    let hph = vec![
        s * s,       0.0,  rho * s * s, 0.0,
        0.0,         1e-4, 0.0,         0.0,
        rho * s * s, 0.0,  s * s,       0.0,
        0.0,         0.0,  0.0,         1e-4,
    ];
    let z = vec![RangeBearing::new(11.8, -0.3), RangeBearing::new(8.2, 0.3)];
    let r = vec![Mat2::new(1e-12, 0.0, 0.0, 1e-6); 2];
    let compat = Compatibility::new(MatrixPrediction::new(h, hph, z, r).unwrap(), 0.95).unwrap();
    assert!((compat.mahalanobis_sq(0, 0).unwrap() - 3.24).abs() < 1e-6);
    assert!(compat.joint_mahalanobis_sq(&[(0, 0), (1, 1)]).unwrap() > 600.0);
    assert_eq!(nearest_neighbour(&compat), [Some(0), Some(1)]);
    let ours = jcbb(&compat, &JcbbConfig::default());
    assert_eq!(ours.assignment, [Some(0), None], "the first of the two single pairings");
    assert_eq!(ours.pairings, 1);
}

/// JCBB extends only jointly compatible prefixes. Three independent pairings
/// with d² = 5.0, 5.0, 0.1: all three together pass χ²₆(0.95) = 12.59
/// (10.1), but the first two do not pass χ²₄(0.95) = 9.49 (10.0), so JCBB
/// — like the reference — pairs two, where a gate on the whole assignment
/// (the tree's associator) would admit three.
#[test]
fn jcbb_needs_every_prefix_jointly_compatible() {
    let h: Vec<RangeBearing> = (0..3).map(|k| RangeBearing::new(5.0 + 5.0 * k as f64, 0.0)).collect();
    let mut hph = vec![0.0; 36];
    for i in 0..6 {
        hph[i * 6 + i] = 1.0;
    }
    let r = vec![Mat2::zeros(); 3];
    let z = vec![
        RangeBearing::new(5.0 + 5f64.sqrt(), 0.0),
        RangeBearing::new(10.0, 5f64.sqrt()),
        RangeBearing::new(15.0 + 0.1f64.sqrt(), 0.0),
    ];
    let compat = Compatibility::new(MatrixPrediction::new(h, hph, z, r).unwrap(), 0.95).unwrap();
    let all = [(0, 0), (1, 1), (2, 2)];
    assert!((compat.joint_mahalanobis_sq(&all).unwrap() - 10.1).abs() < 1e-9);
    assert!(compat.joint_mahalanobis_sq(&all).unwrap() <= compat.gates().joint(3).unwrap());
    assert!(compat.joint_mahalanobis_sq(&all[..2]).unwrap() > compat.gates().joint(2).unwrap());
    let ours = jcbb(&compat, &JcbbConfig::default());
    assert_eq!(ours.assignment, [Some(0), None, Some(2)]);
    assert_eq!(exhaustive(&compat, TieBreak::FirstFound).0, ours.assignment);
}

/// On an unambiguous scan (each measurement one candidate, all jointly
/// compatible) the bound leaves one root-to-leaf path: m + 1 nodes, every
/// star cut.
#[test]
fn an_unambiguous_scan_is_one_path() {
    let n = 6;
    let h: Vec<RangeBearing> = (0..n).map(|k| RangeBearing::new(4.0 + 2.0 * k as f64, -0.5 + 0.2 * k as f64)).collect();
    let mut hph = vec![0.0; 4 * n * n];
    for i in 0..2 * n {
        hph[i * 2 * n + i] = if i % 2 == 0 { 0.01 } else { 1e-5 };
    }
    let z: Vec<RangeBearing> = h.iter().map(|p| RangeBearing::new(p.range + 0.05, p.bearing - 0.001)).collect();
    let r = vec![Mat2::new(0.01, 0.0, 0.0, 1e-5); n];
    let compat = Compatibility::new(MatrixPrediction::new(h, hph, z, r).unwrap(), 0.95).unwrap();
    let ours = jcbb(&compat, &JcbbConfig::default());
    assert_eq!(ours.assignment, (0..n).map(Some).collect::<Vec<_>>());
    assert_eq!(ours.stats.nodes, n as u64 + 1, "{:?}", ours.stats);
    assert_eq!(ours.stats.pruned, n as u64);
    assert_eq!(ours.stats.joint_tests, n as u64);
}

/// Exact ties: two identical features, one measurement. NN and JCBB take
/// the lower index; both rules of JCBB agree (equal distances).
#[test]
fn exact_ties_go_to_the_lower_index() {
    let h = vec![RangeBearing::new(10.0, 0.0); 2];
    #[rustfmt::skip]
    let hph = vec![
        0.5, 0.0, 0.5, 0.0,
        0.0, 1e-3, 0.0, 1e-3,
        0.5, 0.0, 0.5, 0.0,
        0.0, 1e-3, 0.0, 1e-3,
    ];
    let z = vec![RangeBearing::new(10.3, 0.01)];
    let r = vec![Mat2::new(0.01, 0.0, 0.0, 1e-4)];
    let compat = Compatibility::new(MatrixPrediction::new(h, hph, z, r).unwrap(), 0.95).unwrap();
    assert_eq!(compat.mahalanobis_sq(0, 0), compat.mahalanobis_sq(0, 1));
    assert_eq!(nearest_neighbour(&compat), [Some(0)]);
    for ties in TIES {
        assert_eq!(jcbb(&compat, &JcbbConfig { ties }).assignment, [Some(0)]);
    }
}

/// Where several hypotheses share the largest count, the two rules may
/// differ: first found takes feature 0 (searched first), smallest distance
/// the closer feature 1.
#[test]
fn the_tie_rules_differ_where_the_first_is_not_the_closest() {
    let h = vec![RangeBearing::new(10.0, 0.0), RangeBearing::new(10.5, 0.0)];
    let mut hph = vec![0.0; 16];
    for (i, v) in [0.25, 1e-4, 0.25, 1e-4].into_iter().enumerate() {
        hph[i * 4 + i] = v;
    }
    let z = vec![RangeBearing::new(10.4, 0.0)];
    let r = vec![Mat2::new(0.01, 0.0, 0.0, 1e-4)];
    let compat = Compatibility::new(MatrixPrediction::new(h, hph, z, r).unwrap(), 0.95).unwrap();
    assert_eq!(compat.candidates(0), [0, 1]);
    assert_eq!(jcbb(&compat, &JcbbConfig { ties: TieBreak::FirstFound }).assignment, [Some(0)]);
    assert_eq!(jcbb(&compat, &JcbbConfig { ties: TieBreak::SmallestDistance }).assignment, [Some(1)]);
    assert_eq!(nearest_neighbour(&compat), [Some(1)]);
}

fn tally<I: Innovations>(compat: &Compatibility<I>, row: &mut [usize; 5]) {
    let first = jcbb(compat, &JcbbConfig::default());
    let close = jcbb(compat, &JcbbConfig { ties: TieBreak::SmallestDistance });
    let nn = nearest_neighbour(compat);
    row[0] += usize::from(first.pairings >= 2);
    row[1] += usize::from((0..compat.n_measurements()).any(|j| compat.candidates(j).len() >= 2));
    row[2] += usize::from(nn != first.assignment);
    row[3] += usize::from(close.assignment != first.assignment);
    row[4] += usize::from(prefix_compatible(compat, &nn).is_none());
}

/// The generators are not trivial: a fair share of their problems pair
/// several measurements, are ambiguous, split NN from JCBB, split the tie
/// rules, and have an NN assignment that is not jointly compatible.
#[test]
fn the_generators_make_hard_problems() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::new(config(1));
    let strategy = (1..=4usize, 1..=5usize, 0..=3usize, 0..=2usize, draws());
    let total = 400;
    let mut counts = [[0usize; 5]; 2];
    for _ in 0..total {
        let (m, n, n_prior, n_mapped, u) = strategy.new_tree(&mut runner).unwrap().current();
        let (state, scan, noise) = state_problem(m, n_prior, n_mapped, &u);
        tally(&Compatibility::new(matrix_problem(m, n, &u), 0.95).unwrap(), &mut counts[0]);
        tally(&Compatibility::new(StatePrediction::new(&state, &scan, &noise).unwrap(), 0.95).unwrap(), &mut counts[1]);
    }
    println!(
        "of {total}: [k ≥ 2, ambiguous, NN ≠ JCBB, ties differ, NN not JC]: matrix {:?}, state {:?}",
        counts[0], counts[1]
    );
    for row in counts {
        let least = [total / 5, total / 5, total / 10, total / 10, total / 40];
        assert!(row.iter().zip(least).all(|(c, l)| *c >= l), "{row:?} below {least:?}");
    }
}

/// The joint gate at its boundary: two measurements, each with one
/// candidate, diagonal `HPHᵀ = I` and `R = 0`, so the pair's joint statistic
/// is exactly the sum of the two individual ones. The second is set so that
/// the sum is the χ²₄(0.95) gate × (1 ± 1e-9): above, the two cannot be
/// paired together and JCBB pairs one; below, both. The gate value comes
/// from the χ² quantile, not from the search. (The golden cases sit at least
/// 1.2e-3 from every gate and let a 0.1 % relaxation of `d <= g` pass.)
#[test]
fn jcbb_rejects_a_joint_statistic_just_above_the_gate_and_accepts_it_just_below() {
    let g = naps_geometry::chi2_quantile(4, 0.95).unwrap();
    for (factor, pairs) in [(1.0 + 1e-9, 1), (1.0 - 1e-9, 2)] {
        let (a, b): (f64, f64) = (5.0, g * factor - 5.0);
        let h = vec![RangeBearing::new(5.0, 0.0), RangeBearing::new(10.0, 0.0)];
        let mut hph = vec![0.0; 16];
        for i in 0..4 {
            hph[i * 4 + i] = 1.0;
        }
        let z = vec![RangeBearing::new(5.0 + a.sqrt(), 0.0), RangeBearing::new(10.0 + f64::sqrt(b), 0.0)];
        let compat =
            Compatibility::new(MatrixPrediction::new(h, hph, z, vec![Mat2::zeros(); 2]).unwrap(), 0.95).unwrap();
        assert_eq!(compat.gates().joint(2).unwrap(), g, "the gate is the χ²₄ quantile");
        let joint = compat.joint_mahalanobis_sq(&[(0, 0), (1, 1)]).unwrap();
        assert!((joint / (g * factor) - 1.0).abs() < 1e-12, "joint {joint} vs {}", g * factor);
        assert_eq!((compat.candidates(0).len(), compat.candidates(1).len()), (1, 1));
        let ours = jcbb(&compat, &JcbbConfig::default());
        let paired = ours.assignment.iter().flatten().count();
        assert_eq!(paired, pairs, "gate × {factor}: {:?}", ours.assignment);
        assert_eq!(exhaustive(&compat, TieBreak::FirstFound).0.iter().flatten().count(), pairs);
    }
}
