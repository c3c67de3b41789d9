//! The lineage diagnosis (`mission::fly_lineage`): it flies the mission `fly` flies, it names the
//! step at which the last consistent hypothesis died, and the rule it names is one the tree had
//! switched on.
#![allow(clippy::unwrap_used)]

use naps_experiment::Estimator;
use naps_experiment::mission::{LostBy, fly, fly_lineage};
use naps_experiment::tree_config::Prepared;
use naps_scenario::rng::MissionSeed;
use naps_scenario::{Config, sample_world};

/// Flies missions `0..n` of seed 7 with `scorer` under `config`; per mission, the record of
/// `fly`, its trace's per-step consistent rank, and the diagnosis.
fn flights(
    config: Config,
    scorer: Estimator,
    n: u64,
) -> Vec<(naps_experiment::mission::MissionRecord, Vec<Option<usize>>, Option<naps_experiment::mission::TrueLost>)> {
    let prep = Prepared::new(config).unwrap();
    (0..n)
        .map(|m| {
            let seed = MissionSeed { master: 7, mission: m };
            let world = sample_world(&prep.config, &seed);
            let (record, trace) = fly(&prep, &world, &seed, scorer, true).unwrap();
            let (again, lost) = fly_lineage(&prep, &world, &seed, scorer).unwrap();
            assert_eq!(record, again, "mission {m}: fly_lineage must fly the mission fly flies");
            let ranks = trace.unwrap().steps.iter().map(|s| s.consistent_rank).collect();
            (record, ranks, lost)
        })
        .collect()
}

#[test]
fn it_flies_the_same_mission_and_names_the_step_the_lineage_died() {
    let mut lost_seen = 0;
    for scorer in [Estimator::Pos, Estimator::Naps] {
        for (record, ranks, lost) in flights(Config::baseline(), scorer, 24) {
            let m = record.mission;
            // Lost exactly when no consistent hypothesis is alive at the end.
            assert_eq!(lost.is_some(), record.consistent_hypothesis_rank.is_none(), "{scorer} mission {m}: {lost:?}");
            let Some(lost) = lost else { continue };
            lost_seen += 1;
            // The trace agrees: consistent until the step before, none from the step on.
            let at = lost.step as usize;
            assert!(at >= 1 && at <= ranks.len(), "{scorer} mission {m}: step {at} of {}", ranks.len());
            assert!(ranks[..at - 1].iter().all(Option::is_some), "{scorer} mission {m}: died before step {at}");
            assert!(ranks[at - 1..].iter().all(Option::is_none), "{scorer} mission {m}: alive after step {at}");
            assert!(!lost.detail.is_empty());
        }
    }
    // At the baseline about one mission in six loses every consistent hypothesis
    // (docs/REGIME.md: 326 of 2000 for POS at H = 30); 48 flights without one would
    // mean the diagnosis is never exercised (probability below 10⁻³).
    assert!(lost_seen >= 1, "no mission lost its consistent lineage");
}

#[test]
fn with_only_the_cap_on_every_loss_is_the_cap() {
    // No minimum score (the lowest finite one), no Bhattacharyya test: only H = 2 prunes, so a
    // lineage can die only by the cap — or never be made (the assignment cap).
    let mut c = Config::baseline();
    c.estimator.max_hypotheses = 2;
    c.estimator.bhattacharyya_threshold = 1.0;
    c.estimator.min_score = -1e300;
    let mut by_cap = 0;
    for (record, _, lost) in flights(c, Estimator::Pos, 12) {
        let Some(lost) = lost else { continue };
        assert!(
            matches!(lost.by, LostBy::HypothesisCap | LostBy::AssignmentCap),
            "mission {}: {:?} ({})",
            record.mission,
            lost.by,
            lost.detail
        );
        by_cap += usize::from(lost.by == LostBy::HypothesisCap);
    }
    // Two hypotheses cannot hold a field's worth of ambiguity: the cap must bite.
    assert!(by_cap >= 1, "H = 2 never removed the last consistent hypothesis in 12 missions");
}

#[test]
fn without_the_bhattacharyya_test_it_is_never_blamed() {
    // χ_B = 1 switches the test off (a coefficient never exceeds 1), at a small cap so that
    // lineages die; the verdicts left are the minimum score and the caps.
    let mut c = Config::baseline();
    c.estimator.max_hypotheses = 4;
    c.estimator.bhattacharyya_threshold = 1.0;
    let mut lost = 0;
    for (record, _, l) in flights(c, Estimator::Naps, 12) {
        let Some(l) = l else { continue };
        lost += 1;
        assert_ne!(l.by, LostBy::Bhattacharyya, "mission {}: {}", record.mission, l.detail);
    }
    assert!(lost >= 1, "H = 4 lost no consistent lineage in 12 missions");
}

#[test]
fn a_baseline_filter_has_no_tree_to_diagnose() {
    let prep = Prepared::new(Config::baseline()).unwrap();
    let seed = MissionSeed { master: 7, mission: 0 };
    let world = sample_world(&prep.config, &seed);
    let (record, lost) = fly_lineage(&prep, &world, &seed, Estimator::Nn).unwrap();
    assert_eq!(record, fly(&prep, &world, &seed, Estimator::Nn, false).unwrap().0);
    assert_eq!(lost, None);
}
