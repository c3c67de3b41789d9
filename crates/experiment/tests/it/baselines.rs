//! The estimators a user would pick instead, in the mission loop: the seam
//! adds nothing to `naps_baselines::Baseline::step`, the baselines and the
//! particle filters meet the same world and noise as the tree, and their
//! histories are judged like a hypothesis'.
#![allow(clippy::unwrap_used)]

use naps_baselines::{Measurement, Method, TieBreak};
use naps_ekf::SlamState;
use naps_experiment::Estimator;
use naps_experiment::mission::{Flight, fly};
use naps_experiment::tree_config::Prepared;
use naps_scenario::rng::MissionSeed;
use naps_scenario::{Config, sample_world};
use toml::Value;

fn baseline() -> Prepared {
    Prepared::new(Config::baseline()).unwrap()
}

/// Flying JCBB or NN through `Flight` is the library's filter step driven by
/// hand with the flight's own controls and scans: the same robot pose, bit
/// for bit, at every step.
#[test]
fn the_flight_is_the_library_filter_step() {
    let prep = baseline();
    for (estimator, method) in
        [(Estimator::Jcbb, Method::Jcbb(TieBreak::FirstFound)), (Estimator::Nn, Method::NearestNeighbour)]
    {
        for mission in 0..3 {
            let seed = MissionSeed { master: 21, mission };
            let world = sample_world(&prep.config, &seed);
            let mut flight = Flight::new(&prep, &world, &seed, estimator).unwrap();
            let filter = prep.baseline(method);
            let mut state = SlamState::new(world.nominal_start, &world.initial_cov).unwrap();
            for g in &world.prior_map {
                state.add_prior_feature(g).unwrap();
            }
            let mut steps = 0;
            while let Some(s) = flight.step().unwrap() {
                assert!(s.report.is_none(), "a baseline has no tree report");
                let scan = Measurement::from_footprint(&s.scan.measurements, s.scan.footprint.as_ref(), &s.scan.sweeps)
                    .unwrap();
                filter.step(&mut state, &s.control, &s.odometry_cov, &scan).unwrap();
                let (x, y, theta) = {
                    let trace = fly(&prep, &world, &seed, estimator, true).unwrap().1.unwrap();
                    let t = &trace.steps[steps];
                    (t.ml_pose.x, t.ml_pose.y, t.ml_pose.theta)
                };
                let r = state.robot();
                assert_eq!((r.x, r.y, r.theta), (x, y, theta), "{estimator} mission {mission} step {}", s.step);
                steps += 1;
                if steps == 12 {
                    break;
                }
            }
            assert!(steps >= 5, "{estimator} mission {mission}: only {steps} steps");
        }
    }
}

/// The first step's control comes from the believed start for every
/// estimator, so all meet the same true move and the same scan; and a
/// baseline keeps one hypothesis.
#[test]
fn baselines_fly_the_trees_worlds_with_one_hypothesis() {
    let prep = baseline();
    for mission in 0..4 {
        let seed = MissionSeed { master: 3, mission };
        let world = sample_world(&prep.config, &seed);
        let first = |e: Estimator| Flight::new(&prep, &world, &seed, e).unwrap().step().unwrap().unwrap();
        let pos = first(Estimator::Pos);
        for e in [Estimator::Nn, Estimator::Jcbb] {
            let s = first(e);
            assert_eq!(
                (s.control, s.true_pose, &s.scan, &s.sources),
                (pos.control, pos.true_pose, &pos.scan, &pos.sources)
            );
            let (r, _) = fly(&prep, &world, &seed, e, false).unwrap();
            assert_eq!((r.max_hypotheses, r.final_hypotheses, r.scorer), (1, 1, e));
            assert_eq!(r.diagnostics, Default::default());
            assert_eq!(r.true_hypothesis_survived, r.true_hypothesis_rank == Some(0));
        }
    }
}

/// With an exact map, an exact start, no odometry or measurement noise and
/// every feature seen, there is nothing to get wrong: JCBB and NN keep the
/// true association history to the end and succeed; so does the tree.
#[test]
fn on_a_noiseless_world_the_baselines_keep_the_true_history() {
    let mut config = Config::baseline();
    for (key, value) in [
        ("world.visibility", Value::Float(1.0)),
        ("world.feature_sigma_e", Value::Float(0.0)),
        ("world.feature_sigma_n", Value::Float(0.0)),
        ("robot.initial_sigma_scale", Value::Float(0.0)),
        ("robot.odometry_sigma_per_metre", Value::Array(vec![Value::Float(0.0); 3])),
        ("robot.odometry_sigma_per_turn", Value::Array(vec![Value::Float(0.0); 3])),
    ] {
        config = config.with_override(key, value).unwrap();
    }
    let prep = Prepared::new(config).unwrap();
    for mission in 0..3 {
        let seed = MissionSeed { master: 8, mission };
        let world = sample_world(&prep.config, &seed);
        for e in [Estimator::Nn, Estimator::Jcbb, Estimator::Pos, Estimator::Pf, Estimator::PfNaps] {
            let (r, _) = fly(&prep, &world, &seed, e, false).unwrap();
            assert!(r.detections > 10, "{e} mission {mission}: {} detections", r.detections);
            assert!(r.consistent_hypothesis_rank == Some(0), "{e} mission {mission}: {r:?}");
            assert!(r.success, "{e} mission {mission}: {r:?}");
        }
    }
}

/// The particle filters: a function of the seed; the NI factor needs a
/// per-scan P_f (the grid is refused by name); with NI the filter differs.
#[test]
fn particle_filters_are_paired_deterministic_and_refuse_the_grid() {
    let config = Config::baseline().with_override("estimator.particles", Value::Integer(40)).unwrap();
    let prep = Prepared::new(config.clone()).unwrap();
    let mut differ = 0;
    for mission in 0..3 {
        let seed = MissionSeed { master: 2, mission };
        let world = sample_world(&prep.config, &seed);
        let pf = fly(&prep, &world, &seed, Estimator::Pf, false).unwrap().0;
        assert_eq!(pf, fly(&prep, &world, &seed, Estimator::Pf, false).unwrap().0);
        let pf_naps = fly(&prep, &world, &seed, Estimator::PfNaps, false).unwrap().0;
        assert!(pf.max_hypotheses == 40 && pf_naps.final_hypotheses == 40);
        differ += usize::from(pf.final_distance != pf_naps.final_distance);
    }
    assert!(differ > 0, "the NI factor changed no mission");
    let grid =
        Prepared::new(config.with_override("negative_info.method", Value::String("grid".into())).unwrap()).unwrap();
    let seed = MissionSeed { master: 2, mission: 0 };
    let world = sample_world(&grid.config, &seed);
    let err = fly(&grid, &world, &seed, Estimator::PfNaps, false).unwrap_err().to_string();
    assert!(err.contains("grid") && err.contains("monte_carlo"), "{err}");
    assert!(fly(&grid, &world, &seed, Estimator::Pf, false).is_ok(), "the plain filter needs no P_f");
}

/// The particle diagnostics count what the filter did: one entry per flown
/// step, a resampling only where the rule allows one (never with threshold
/// 0; at least as often with threshold 1 as with ½), and
/// `ESS / N` within `(0, 1]` with the minimum below the mean.
#[test]
fn particle_diagnostics_count_steps_and_resamplings() {
    let fly_with = |below: f64, estimator: Estimator| {
        let config = Config::baseline()
            .with_override("estimator.particles", Value::Integer(40))
            .unwrap()
            .with_override("estimator.particle_resample_below", Value::Float(below))
            .unwrap();
        let prep = Prepared::new(config).unwrap();
        let seed = MissionSeed { master: 5, mission: 2 };
        let world = sample_world(&prep.config, &seed);
        let mut flight = Flight::new(&prep, &world, &seed, estimator).unwrap();
        let mut steps = 0u32;
        while flight.step().unwrap().is_some() {
            steps += 1;
        }
        (steps, flight.particle_diagnostics().unwrap())
    };
    for estimator in [Estimator::Pf, Estimator::PfNaps] {
        let (steps, never) = fly_with(0.0, estimator);
        assert_eq!(never.steps, steps, "{estimator}");
        assert_eq!(never.resamplings, 0, "{estimator}: threshold 0 never resamples");
        let (steps, usual) = fly_with(0.5, estimator);
        assert_eq!(usual.steps, steps);
        assert!(usual.resamplings > 0 && usual.resamplings <= usual.steps, "{estimator}: {usual:?}");
        assert!(usual.min_ess_fraction > 0.0 && usual.min_ess_fraction <= usual.mean_ess_fraction);
        assert!(usual.mean_ess_fraction <= 1.0 + 1e-12, "{usual:?}");
        let (_, always) = fly_with(1.0, estimator);
        assert!(always.resamplings >= usual.resamplings, "{estimator}: {always:?} against {usual:?}");
    }
    let prep = baseline();
    let seed = MissionSeed { master: 5, mission: 2 };
    let world = sample_world(&prep.config, &seed);
    assert!(Flight::new(&prep, &world, &seed, Estimator::Pos).unwrap().particle_diagnostics().is_none());
}
