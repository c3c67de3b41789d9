//! The golden cases of the reference implementation (`fixtures/jcbb/`): the
//! public MATLAB `JCBB.m` and `NN.m` of Neira and Tardós, run unchanged
//! under Octave by `scripts/jcbb-golden/generate.m`.
//!
//! Where the reference pairs distinct features, our answer must be the same,
//! pairing by pairing, on every case. Where it pairs a feature twice (it does
//! not exclude taken features; we do, as the tree and the EKF do), ours must
//! pair no more measurements than it (our search space is a subset of its,
//! searched in the same order), and our NN must agree with it on every
//! measurement up to the first whose nearest feature we already gave away.
//!
//! Tolerances. The gate tests use the reference's own χ² table
//! (`Gates::from_quantiles`), so the gates are the same doubles; the
//! statistics are computed by a different factorisation (closed-form 2×2,
//! our Cholesky vs Octave's `chol` and `\`), equal to ~1e-15 relative. The
//! reference gates with `<`, we with `≤`: the two differ only on a statistic
//! exactly at a gate, which a random case does not produce: the closest any
//! statistic the search computed came to its gate is printed (`--nocapture`)
//! and must be above 1e-9 relative. Our own χ² quantiles agree with
//! the reference's table to 1e-9 relative, and the path through
//! `Baseline::associate` (our quantiles, our `SlamState` predictions) gives
//! the same answers. The predictions of `StatePrediction` agree with the
//! driver's `h` and `HPHᵀ` to 1e-9 (relative to the largest entry).

#![allow(clippy::unwrap_used, clippy::panic)]

use crate::common;

use common::*;
use naps_baselines::{
    Baseline, BaselineError, Compatibility, Gates, Innovations, JcbbConfig, MatrixPrediction, Measurement,
    MeasurementNoise, StatePrediction, jcbb, nearest_neighbour,
};
use naps_ekf::SlamState;
use naps_geometry::Gaussian2;
use std::cell::Cell;
use std::collections::BTreeMap;

fn reference_gates(case: &GoldenCase) -> Gates {
    // dof 2k is chi2[2k − 1].
    let joint = (1..=case.m).map(|k| case.chi2[2 * k - 1]).collect();
    Gates::from_quantiles(case.p, joint).unwrap()
}

fn matrix(case: &GoldenCase) -> MatrixPrediction {
    MatrixPrediction::new(case.h.clone(), case.hph.clone(), case.z.clone(), case.r.clone()).unwrap()
}

fn slam_state(case: &GoldenCase) -> Option<SlamState> {
    let mut state = SlamState::new(case.robot?, &case.robot_cov?).unwrap();
    for (mean, cov) in case.features.iter().zip(&case.feature_covs) {
        state.add_prior_feature(&Gaussian2::new(*mean, *cov).unwrap()).unwrap();
    }
    Some(state)
}

/// An innovation source that remembers how close any joint statistic the
/// search computed came to its gate (relative), and passes everything on.
struct Margins<I> {
    inner: I,
    gates: Gates,
    closest: Cell<f64>,
}

impl<I: Innovations> Innovations for Margins<I> {
    fn n_measurements(&self) -> usize {
        self.inner.n_measurements()
    }
    fn n_features(&self) -> usize {
        self.inner.n_features()
    }
    fn individual_sq(&self, j: usize, f: usize) -> Result<f64, BaselineError> {
        let d = self.inner.individual_sq(j, f)?;
        let g = self.gates.individual();
        self.closest.set(self.closest.get().min((d - g).abs() / g));
        Ok(d)
    }
    fn joint_sq(&self, pairings: &[(usize, usize)]) -> Result<f64, BaselineError> {
        let d = self.inner.joint_sq(pairings)?;
        if let Some(g) = self.gates.joint(pairings.len()) {
            self.closest.set(self.closest.get().min((d - g).abs() / g));
        }
        Ok(d)
    }
}

fn count(a: &[Option<usize>]) -> usize {
    a.iter().flatten().count()
}

#[test]
fn the_fixture_has_enough_varied_cases() {
    let cases = golden_cases();
    assert!(cases.len() >= 200, "{} cases", cases.len());
    let mut kinds = BTreeMap::new();
    for c in &cases {
        *kinds.entry(c.kind.as_str()).or_insert(0) += 1;
    }
    assert_eq!(kinds.len(), 4, "{kinds:?}");
    for m in 1..=6 {
        assert!(cases.iter().any(|c| c.m == m), "no case with m = {m}");
    }
    for n in 1..=8 {
        assert!(cases.iter().any(|c| c.n == n), "no case with n = {n}");
    }
    let comparable = cases.iter().filter(|c| distinct(&c.jcbb)).count();
    assert!(comparable >= 200, "{comparable} cases with a distinct-feature reference answer");
    // Ambiguity: JCBB and NN disagree on a fair share, and many scans have a
    // measurement with two or more candidates.
    let differ = cases.iter().filter(|c| c.jcbb != c.nn).count();
    let ambiguous = cases
        .iter()
        .filter(|c| {
            let compat = Compatibility::with_gates(matrix(c), reference_gates(c)).unwrap();
            (0..c.m).any(|j| compat.candidates(j).len() >= 2)
        })
        .count();
    println!("{} cases {kinds:?}; {comparable} comparable; JCBB ≠ NN in {differ}; ambiguous {ambiguous}", cases.len());
    assert!(differ >= 50 && ambiguous >= 100, "differ {differ}, ambiguous {ambiguous}");
}

#[test]
fn our_quantiles_are_the_references() {
    for case in golden_cases() {
        let ours = Gates::new(case.p, case.m).unwrap();
        for k in 1..=case.m {
            let (a, b) = (ours.joint(k).unwrap(), case.chi2[2 * k - 1]);
            assert!(
                (a - b).abs() <= 1e-9 * b,
                "case {}: χ²_{}({}) = {a} here, {b} in the reference",
                case.id,
                2 * k,
                case.p
            );
        }
    }
}

#[test]
fn jcbb_matches_the_reference() {
    let (mut same, mut weaker, mut margin) = (0, 0, f64::INFINITY);
    for case in golden_cases() {
        let gates = reference_gates(&case);
        let recording = Margins { inner: matrix(&case), gates: gates.clone(), closest: Cell::new(f64::INFINITY) };
        let compat = Compatibility::with_gates(recording, gates).unwrap();
        let ours = jcbb(&compat, &JcbbConfig::default());
        margin = margin.min(compat.innovations().closest.get());
        assert!(distinct(&ours.assignment), "case {}: {:?}", case.id, ours.assignment);
        if distinct(&case.jcbb) {
            assert_eq!(ours.assignment, case.jcbb, "case {} ({}): ours vs the reference", case.id, case.kind);
            same += 1;
        } else {
            assert!(
                ours.pairings <= count(&case.jcbb),
                "case {}: {:?} pairs more than the reference's {:?}",
                case.id,
                ours.assignment,
                case.jcbb
            );
            weaker += 1;
        }
    }
    println!(
        "JCBB: {same} cases the same as the reference, {weaker} where it pairs a feature twice; closest margin {margin:e}"
    );
    assert!(same >= 200);
    assert!(margin > 1e-9, "a statistic within {margin:e} of its gate: the comparison is not robust there");
}

#[test]
fn jcbb_matches_the_reference_through_a_slam_state() {
    let (mut cases_seen, mut same) = (0, 0);
    for case in golden_cases() {
        let Some(state) = slam_state(&case) else { continue };
        cases_seen += 1;
        assert!(case.r.iter().all(|r| *r == case.r[0]), "case {}: one R for the scan", case.id);
        let noise = MeasurementNoise::constant(case.r[0]);
        let scan: Vec<Measurement> = case.z.iter().map(|z| Measurement::at_robot(*z)).collect();
        let prediction = StatePrediction::new(&state, &scan, &noise).unwrap();
        // Our predictions are the driver's h and HPHᵀ (S − R).
        let d = 2 * case.n;
        let scale = case.hph.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for f in 0..case.n {
            let pm = prediction.predicted(0, f).unwrap();
            let dz = pm.z_hat.difference(&case.h[f]);
            assert!(
                dz.norm() <= 1e-9 * (1.0 + case.h[f].range),
                "case {} feature {f}: ẑ {:?} vs {:?}",
                case.id,
                pm.z_hat,
                case.h[f]
            );
            for r in 0..2 {
                for c in 0..2 {
                    let theirs = case.hph[(2 * f + r) * d + 2 * f + c] + case.r[0][(r, c)];
                    assert!((pm.s[(r, c)] - theirs).abs() <= 1e-9 * scale, "case {} feature {f}: S", case.id);
                }
            }
        }
        let compat = Compatibility::with_gates(prediction, reference_gates(&case)).unwrap();
        let ours = jcbb(&compat, &JcbbConfig::default());
        // The public path: our quantiles, Baseline::associate.
        let association = Baseline::jcbb(case.p, noise).associate(&state, &scan).unwrap();
        assert_eq!(association.assignment, ours.assignment, "case {}: our gates vs the reference's", case.id);
        if let Some(ji) = &association.joint {
            assert!(ji.mahalanobis_sq() <= compat.gates().joint(ji.len()).unwrap());
        }
        if distinct(&case.jcbb) {
            assert_eq!(ours.assignment, case.jcbb, "case {} ({}): ours vs the reference", case.id, case.kind);
            same += 1;
        } else {
            assert!(ours.pairings <= count(&case.jcbb), "case {}", case.id);
        }
    }
    println!("JCBB through SlamState: {same} of {cases_seen} state cases the same as the reference");
    assert!(same >= 100, "{same}");
}

#[test]
fn nn_matches_the_reference() {
    let (mut same, mut diverged) = (0, 0);
    for case in golden_cases() {
        let compat = Compatibility::with_gates(matrix(&case), reference_gates(&case)).unwrap();
        let ours = nearest_neighbour(&compat);
        assert!(distinct(&ours), "case {}: {ours:?}", case.id);
        if distinct(&case.nn) {
            assert_eq!(ours, case.nn, "case {} ({}): ours vs the reference", case.id, case.kind);
            same += 1;
            continue;
        }
        // Measurement by measurement: the same, until the reference takes a
        // feature we already gave away; then ours is the nearest one left.
        diverged += 1;
        for j in 0..case.m {
            match case.nn[j] {
                None => assert_eq!(ours[j], None, "case {} measurement {j}", case.id),
                Some(f) if !ours[..j].contains(&Some(f)) => {
                    assert_eq!(ours[j], Some(f), "case {} measurement {j}", case.id)
                }
                Some(f) => {
                    let left: Vec<usize> =
                        compat.candidates(j).iter().copied().filter(|g| !ours[..j].contains(&Some(*g))).collect();
                    let nearest = left.iter().copied().fold(None, |b: Option<usize>, g| match b {
                        Some(b) if compat.mahalanobis_sq(j, b) <= compat.mahalanobis_sq(j, g) => Some(b),
                        _ => Some(g),
                    });
                    assert_ne!(ours[j], Some(f));
                    assert_eq!(ours[j], nearest, "case {} measurement {j}", case.id);
                }
            }
        }
    }
    println!("NN: {same} cases the same as the reference, {diverged} where it takes a feature twice");
    assert!(same >= 100);
}
