//! Missions that once broke an invariant, flown again (the configurations
//! live in `fixtures/regressions/`, each with a comment saying what broke).
#![allow(clippy::unwrap_used)]

use naps_experiment::mission::{Trace, fly};
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use naps_scenario::{Config, MissionSeed, sample_world};
use std::path::Path;

fn config(name: &str) -> Config {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/regressions").join(name);
    Config::from_file(&path).unwrap()
}

/// Every variance of every robot covariance the trace shows (the ML's at
/// each step, each final hypothesis'), with where it was seen.
fn variances(t: &Trace) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for s in &t.steps {
        for i in 0..3 {
            out.push((format!("step {} ML", s.step), s.ml_cov[4 * i]));
        }
    }
    for h in &t.final_hypotheses {
        for i in 0..3 {
            out.push((format!("final hypothesis {}", h.rank), h.cov[4 * i]));
        }
    }
    out
}

/// `cargo xtask stress` (2026-12-12) found, in extreme mission 9888 of seed 1,
/// an ML robot variance of −1.9·10⁻²⁴ after an update whose measurement left
/// almost nothing of it. A variance is never negative: the update clamps the
/// rounding at zero.
#[test]
fn an_update_that_removes_a_variance_leaves_it_at_zero_not_below() {
    let config = config("negative-variance-9888.toml");
    let prep = Prepared::new(config.clone()).unwrap();
    let seed = MissionSeed { master: 1, mission: 9888 };
    let world = sample_world(&config, &seed);
    for scorer in [Scorer::Pos, Scorer::Naps] {
        let (_, trace) = fly(&prep, &world, &seed, scorer, true).unwrap();
        let trace = trace.unwrap();
        assert!(trace.steps.len() > 9, "{scorer:?}: the mission ended before the step that broke");
        for (where_, v) in variances(&trace) {
            assert!(v >= 0.0 && v.is_finite(), "{scorer:?}: {where_}: variance {v}");
        }
    }
}
