//! Helpers shared by `negative_terms.rs` and `pruning.rs`.
#![allow(dead_code, unused_imports, clippy::unwrap_used)]

pub use naps_ekf::{Pairing, SlamState};
pub use naps_geometry::footprint::Footprint;
pub use naps_geometry::sensor::{observe, relative_gaussian};
pub use naps_geometry::{
    Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Sector, Vec2, Vec3, bhattacharyya_coefficient_pose, chi2_quantile,
    pose_difference, wrap_angle,
};
pub use naps_hypotheses::{
    Association, DistanceScale, ExplainError, FeatureOrigin, GridSettings, Hypothesis, HypothesisTree, MatchCount,
    MatchReward, NiMethod, NiState, Scan, ScoreTerms, Scorer, TreeConfig,
};
pub use naps_negative_info::exact::Exact;
pub use naps_negative_info::monte_carlo::MonteCarlo;
pub use naps_negative_info::swept::union_estimate;
pub use naps_negative_info::{ScanGrid, grid_feature_term, grid_visibility, ln_miss};
pub use proptest::prelude::*;
pub use proptest::test_runner::{Config, RngSeed, TestRunner};
pub use std::f64::consts::{FRAC_PI_2, FRAC_PI_8};

pub fn fixed(cases: u32, seed: u64) -> Config {
    Config { cases, rng_seed: RngSeed::Fixed(seed), failure_persistence: None, ..Config::default() }
}

pub fn iso(x: f64, y: f64, s: f64) -> Gaussian2 {
    Gaussian2::new_unchecked(Vec2::new(x, y), Mat2::new(s * s, 0.0, 0.0, s * s))
}

/// `diag(a², b², c²)`.
pub fn diag3(a: f64, b: f64, c: f64) -> Mat3 {
    Mat3::new(a * a, 0.0, 0.0, 0.0, b * b, 0.0, 0.0, 0.0, c * c)
}

/// The exact method at tolerance 1e-10, as the tree uses it below.
pub const TREE_TOL: f64 = 1e-10;

pub fn exact() -> NiMethod {
    NiMethod::exact(Exact::new(TREE_TOL).unwrap())
}

pub fn mc() -> NiMethod {
    NiMethod::monte_carlo(MonteCarlo::new(1024, 20110509, 0.95).unwrap())
}

pub fn grid() -> NiMethod {
    NiMethod::Grid(GridSettings {
        cell: 0.5,
        confirm_detections: 1,
        prior_scans: 10.0,
        min: Vec2::new(-40.0, -40.0),
        max: Vec2::new(40.0, 40.0),
    })
}

/// The test configuration with no pruning at all: every child survives.
pub fn unpruned(scorer: Scorer, method: NiMethod) -> TreeConfig {
    let mut c = crate::common::config(scorer, method, crate::common::noise());
    c.max_hypotheses = 100_000;
    c.bhattacharyya_threshold = 1.0;
    c.min_score = f64::NEG_INFINITY;
    c
}

/// A hypothesis' association history, oldest step last.
pub fn history(h: &Hypothesis) -> Vec<(u32, Vec<Association>)> {
    h.history().map(|s| (s.step, s.associations.to_vec())).collect()
}

/// The parent of `child` among `parents` (the tree's hypotheses before step
/// `step`): the one whose history is the child's without this step. A
/// history is unique to its hypothesis (children of one parent differ in
/// this step's associations).
pub fn parent_of<'a>(child: &Hypothesis, parents: &'a [Hypothesis], step: u32) -> &'a Hypothesis {
    let mut h = history(child);
    if h.first().is_some_and(|(s, _)| *s == step) {
        h.remove(0);
    }
    let found: Vec<&Hypothesis> = parents.iter().filter(|p| history(p) == h).collect();
    assert_eq!(found.len(), 1, "exactly one parent has the history {h:?}");
    found[0]
}

pub fn matched(child: &Hypothesis, step: u32) -> Vec<usize> {
    child
        .associations_at(step)
        .map(|a| a.iter().filter_map(|x| if let Association::Matched(f) = x { Some(*f) } else { None }).collect())
        .unwrap_or_default()
}

/// The thesis' Figure 3-1 prior (two features on the robot's axis), the
/// robot uncertain along the axis only, and one detection at 15 m.
pub fn figure_3_1(sigma: f64) -> ([Gaussian2; 2], Mat3, RangeBearing) {
    ([iso(10.0, 0.0, sigma), iso(20.0, 0.0, sigma)], diag3(10.0, 0.01, 0.001), RangeBearing::new(15.0, 0.0))
}
