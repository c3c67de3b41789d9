//! Missions at the crate boundary: determinism, pairing, thread-count
//! independence, and the statistics of a run.
#![allow(clippy::unwrap_used)]

use naps_experiment::Estimator;
use naps_experiment::mission::{Ending, fly, fly_paired};
use naps_experiment::run::{RunPlan, fly_missions, summarize};
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use naps_scenario::rng::MissionSeed;
use naps_scenario::{Config, sample_world};

fn baseline() -> Prepared {
    Prepared::new(Config::baseline()).unwrap()
}

#[test]
fn a_mission_is_a_function_of_its_seed() {
    let prep = baseline();
    let seed = MissionSeed { master: 11, mission: 3 };
    let world = sample_world(&prep.config, &seed);
    for scorer in Scorer::ALL {
        let (a, ta) = fly(&prep, &world, &seed, scorer, true).unwrap();
        let (b, tb) = fly(&prep, &world, &seed, scorer, true).unwrap();
        assert_eq!(a, b, "{scorer}");
        assert_eq!(ta, tb, "{scorer}");
        // The trace's record is the record.
        assert_eq!(ta.unwrap().record, a);
    }
}

#[test]
fn records_are_consistent() {
    let prep = baseline();
    for m in 0..4 {
        let seed = MissionSeed { master: 5, mission: m };
        for r in fly_paired(&prep, &seed, &Estimator::ALL).unwrap() {
            assert_eq!(r.mission, m);
            assert!(r.final_distance.is_finite() && r.final_distance >= 0.0);
            assert_eq!(r.success, r.final_distance <= prep.config.mission.success_radius);
            assert!(r.seek_steps <= r.steps);
            assert!(r.seek_steps as usize <= prep.config.mission.seek_max_steps);
            assert!(r.final_hypotheses >= 1 && r.final_hypotheses <= r.max_hypotheses);
            let cap = match r.scorer {
                Estimator::Pf | Estimator::PfNaps => prep.config.estimator.particles,
                _ => prep.config.estimator.max_hypotheses,
            };
            assert!(r.max_hypotheses <= cap, "{}: {} > {cap}", r.scorer, r.max_hypotheses);
            assert_eq!(r.true_hypothesis_survived, r.true_hypothesis_rank.is_some());
            // The true history never matches a wrong feature, so it is also consistent,
            // and the best consistent hypothesis ranks at least as high.
            if let Some(t) = r.true_hypothesis_rank {
                assert!(r.consistent_hypothesis_rank.unwrap() <= t);
            }
            assert!(r.ml_terms.mahalanobis >= 0.0 && r.ml_terms.negative <= 0.0);
            if r.scorer == Scorer::Pos {
                assert_eq!(r.ml_terms.negative, 0.0, "POS computes no NI");
            }
            assert!(r.ending != Ending::Extinct);
        }
    }
}

/// The scorers fly the same world and meet the same noise: with the tree
/// unable to tell them apart (λ large, no NI difference before the first
/// detection), the first steps of POS and NAPS are identical; and the world
/// a run samples for mission i is the one `sample_world` gives.
#[test]
fn scorers_are_paired() {
    let prep = baseline();
    let seed = MissionSeed { master: 2, mission: 9 };
    let world = sample_world(&prep.config, &seed);
    let (_, pos) = fly(&prep, &world, &seed, Scorer::Pos, true).unwrap();
    let (_, naps) = fly(&prep, &world, &seed, Scorer::Naps, true).unwrap();
    let (pos, naps) = (pos.unwrap(), naps.unwrap());
    assert_eq!(pos.world, naps.world);
    // Until the first detection both trees hold the same single hypothesis,
    // steer alike, and the true robot moves alike.
    let first_detection = pos.steps.iter().position(|s| !s.detections.is_empty()).unwrap();
    for k in 0..=first_detection {
        assert_eq!(pos.steps[k].true_pose, naps.steps[k].true_pose, "step {k}");
        assert_eq!(pos.steps[k].detections, naps.steps[k].detections, "step {k}");
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count_or_the_split() {
    let prep = baseline();
    let plan = RunPlan { seed: 4, first: 0, count: 6, scorers: vec![Estimator::Pos, Estimator::Naps] };
    let run = |threads: usize, plan: &RunPlan| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| fly_missions(&prep, plan, &|_| {}).unwrap())
    };
    let one = run(1, &plan);
    let two = run(2, &plan);
    assert_eq!(one, two);
    // Missions 0..3 and 3..6 flown apart are the same records.
    let a = run(2, &RunPlan { first: 0, count: 3, ..plan.clone() });
    let b = run(2, &RunPlan { first: 3, count: 3, ..plan.clone() });
    assert_eq!([a, b].concat(), one);
    let summary = summarize(&prep, &plan, &one);
    assert_eq!(summary.series.len(), 2);
    assert_eq!(summary.paired.len(), 1);
    let s = &summary.series[0];
    assert_eq!(s.n, 6);
    assert_eq!(s.successes, one.iter().filter(|m| m[0].success).count() as u64);
    let p = &summary.paired[0];
    assert_eq!(p.table.n(), 6);
    assert!((p.difference - (summary.series[1].rate - summary.series[0].rate)).abs() < 1e-12);
}
