//! A user's own negative-information method plugs into the tree through the
//! one trait the tree calls, `FootprintProbability`: the tree asks it for
//! `P_f` of every feature it cannot rule out, and its answer is the answer.
//!
//! Two methods of our own on the thesis' Figure 3-1 case (one detection, two
//! a-priori features ahead of a robot uncertain along its axis): a wrapper
//! that delegates to the exact quadrature and counts its calls must give the
//! exact method's scores bit for bit and be called at least once; a method
//! that never predicts a feature in view (`P_f = 0`) must leave NAPS with no
//! negative information at all, so it ranks exactly as POS.
#![allow(clippy::unwrap_used)]

use crate::common;
use common::iso;
use naps_geometry::{Footprint, Gaussian2, Mat3, Pose2, RangeBearing, Sector};
use naps_hypotheses::{HypothesisTree, NiMethod, Scan, Scorer};
use naps_negative_info::FootprintProbability;
use naps_negative_info::exact::Exact;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Delegates to the exact method and counts the calls.
#[derive(Debug)]
struct Counting {
    inner: Exact,
    calls: AtomicUsize,
}

impl FootprintProbability for Counting {
    fn probability(&self, g: &Gaussian2, sector: &Sector) -> f64 {
        self.inner.probability(g, sector)
    }
    fn swept_probability(&self, g: &Gaussian2, footprint: &Footprint) -> f64 {
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.inner.swept_probability(g, footprint)
    }
    fn negligible_beyond(&self) -> Option<f64> {
        self.inner.negligible_beyond()
    }
    fn name(&self) -> &str {
        "counting exact"
    }
}

/// Never predicts a feature in view.
#[derive(Debug)]
struct Blind;

impl FootprintProbability for Blind {
    fn probability(&self, _: &Gaussian2, _: &Sector) -> f64 {
        0.0
    }
}

/// The scores (ranking score, C_neg of the step) of the tree's hypotheses
/// after one step of the Figure 3-1 case, in rank order.
fn figure_3_1(scorer: Scorer, method: NiMethod) -> Vec<(f64, f64)> {
    let prior = [iso(10.0, 0.0, 0.1), iso(20.0, 0.0, 0.1)];
    let robot_cov = Mat3::new(10.0, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 1e-6);
    let config = common::config(scorer, method, common::noise());
    let mut tree = HypothesisTree::new(config, Pose2::identity(), &robot_cov, &prior).unwrap();
    let q = Mat3::new(1e-12, 0.0, 0.0, 0.0, 1e-12, 0.0, 0.0, 0.0, 1e-16);
    tree.step(&Pose2::identity(), &q, &Scan::new(vec![RangeBearing::new(15.0, 0.0)])).unwrap();
    tree.hypotheses().iter().map(|h| (h.rank_score(), h.last().negative)).collect()
}

#[test]
fn a_plugged_in_method_is_what_the_tree_asks() {
    let counting = Arc::new(Counting { inner: Exact::new(1e-9).unwrap(), calls: AtomicUsize::new(0) });
    let ours = figure_3_1(Scorer::Naps, NiMethod::PerScan(counting.clone()));
    let exact = figure_3_1(Scorer::Naps, NiMethod::exact(Exact::new(1e-9).unwrap()));
    assert_eq!(ours, exact);
    assert!(counting.calls.load(Ordering::Relaxed) > 0, "the tree never asked the plugged-in method");
    // The case has negative information to find: some hypothesis pays for X1 in view.
    assert!(exact.iter().any(|&(_, c)| c < -0.1), "{exact:?}");
    assert_eq!(NiMethod::PerScan(counting).name(), "counting exact");
}

#[test]
fn a_method_that_sees_nothing_turns_naps_into_pos() {
    let blind = figure_3_1(Scorer::Naps, NiMethod::PerScan(Arc::new(Blind)));
    let pos = figure_3_1(Scorer::Pos, NiMethod::exact(Exact::new(1e-9).unwrap()));
    assert!(blind.iter().all(|&(_, c)| c == 0.0), "{blind:?}");
    let ranks = |v: &[(f64, f64)]| v.iter().map(|&(r, _)| r).collect::<Vec<_>>();
    assert_eq!(ranks(&blind), ranks(&pos));
}
