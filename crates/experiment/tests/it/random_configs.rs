//! Random configurations — extreme, inconsistent, sometimes invalid — either
//! fail validation with a clean `<key> = <value>: <rule>` error, or prepare,
//! sample a world and fly a short mission to a record whose every number is
//! finite. Never a panic, never a hang: the generator caps the survey
//! waypoints and the seek steps, which bound a mission's steps, and the test
//! checks that bound.
#![allow(clippy::unwrap_used)]

use naps_experiment::mission::{Trace, fly};
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use naps_scenario::{
    Approach, Config, ConfigError, CreatedFeatures, DEFAULT_GREEDY_BELIEF, Distance, EstimatorConfig, GreedyTrigger,
    Ingress, MatchReward, MissionConfig, MissionSeed, NegativeInfoConfig, NewFeature, NiFactors, NiMethod, NiState,
    OdometryModel, ParticleProposal, Plan, RobotConfig, SensorConfig, WorldConfig, sample_world, survey_length,
};
use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, RngSeed};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// A value that breaks most rules.
fn hostile() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(-0.0),
        Just(-1.0),
        Just(1e308),
        Just(f64::MIN_POSITIVE),
    ]
}

/// Log-uniform in `[lo, hi]`.
fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..=hi.ln()).prop_map(f64::exp)
}

/// Mostly `valid`, rarely a hostile value.
fn or_hostile(valid: impl Strategy<Value = f64>) -> impl Strategy<Value = f64> {
    prop_oneof![150 => valid, 1 => hostile()]
}

/// A positive length, log-uniform over `[lo, hi]`, rarely hostile.
fn length(lo: f64, hi: f64) -> BoxedStrategy<f64> {
    or_hostile(log_uniform(lo, hi)).boxed()
}

/// A non-negative σ: 0 one time in five, else log-uniform, rarely hostile.
fn sigma(hi: f64) -> BoxedStrategy<f64> {
    or_hostile(prop_oneof![1 => Just(0.0), 4 => log_uniform(1e-6, hi)]).boxed()
}

/// A probability-like value: the ends of `[0, 1]` often, rarely hostile.
fn unit() -> BoxedStrategy<f64> {
    or_hostile(prop_oneof![1 => Just(0.0), 1 => Just(1.0), 4 => 0.0..=1.0f64]).boxed()
}

/// An open-interval probability close to either end.
fn open_unit() -> BoxedStrategy<f64> {
    or_hostile(prop_oneof![log_uniform(1e-9, 0.5), log_uniform(1e-9, 0.5).prop_map(|x| 1.0 - x)]).boxed()
}

prop_compose! {
    fn world()(
        rows in prop_oneof![30 => 1usize..=3, 1 => Just(0usize)],
        cols in 1usize..=3,
        spacing in length(0.05, 300.0),
        offset in unit(),
        sig in (sigma(20.0), sigma(20.0)),
        visibility in prop_oneof![1 => unit(), 2 => (0.5..=1.0f64).boxed()],
        clutter in prop_oneof![3 => Just(0.0), 1 => log_uniform(0.01, 3.0), 1 => hostile()],
        target in prop_oneof![3 => Just(None), 1 => (0usize..10).prop_map(Some)],
    ) -> WorldConfig {
        WorldConfig {
            rows, cols, spacing, offset, feature_sigma_e: sig.0, feature_sigma_n: sig.1,
            truth_sigma_scale: 1.0, visibility, clutter_rate: clutter, target,
        }
    }
}

prop_compose! {
    fn robot()(
        max_step in length(0.01, 50.0),
        max_turn in or_hostile(prop_oneof![Just(180.0), log_uniform(1e-3, 180.0)]),
        odometry in [sigma(2.0), sigma(2.0), sigma(30.0)],
        initial in [sigma(200.0), sigma(200.0), sigma(180.0)],
        scale in or_hostile(prop_oneof![Just(0.0), log_uniform(0.01, 5.0)]),
        per_distance in any::<bool>(),
        per_metre in [sigma(0.5), sigma(0.5), sigma(20.0)],
        per_turn in [sigma(0.5), sigma(0.5), sigma(20.0)],
    ) -> RobotConfig {
        RobotConfig { max_step, max_turn_deg: max_turn,
            odometry_model: if per_distance { OdometryModel::PerDistance } else { OdometryModel::PerStep },
            odometry_sigma: odometry, odometry_sigma_per_metre: per_metre, odometry_sigma_per_turn: per_turn,
            initial_sigma: initial, initial_sigma_scale: scale }
    }
}

prop_compose! {
    fn sensor()(
        range in length(0.01, 150.0),
        half_angle in or_hostile(prop_oneof![
            1 => log_uniform(1e-9, 1.0).prop_map(|e| 180.0 - e),
            1 => log_uniform(1e-6, 1.0),
            6 => 5.0..90.0f64,
        ]),
        sigma_range in length(1e-6, 5.0),
        sigma_bearing in length(1e-5, 20.0),
        per_metre in prop_oneof![3 => Just(0.0), 1 => sigma(0.2)],
        sweeps in prop_oneof![10 => 1usize..=6, 1 => Just(16usize), 1 => Just(0usize), 1 => Just(17usize)],
    ) -> SensorConfig {
        SensorConfig { range, half_angle_deg: half_angle, sigma_range, sigma_range_per_metre: per_metre,
            sigma_bearing_deg: sigma_bearing, sweeps }
    }
}

prop_compose! {
    fn estimator()(
        h in prop_oneof![30 => 1usize..=6, 1 => Just(0usize)],
        chi_b in or_hostile(prop_oneof![Just(1.0), log_uniform(1e-6, 1.0)]),
        lambda in or_hostile(prop_oneof![Just(0.0), log_uniform(0.01, 1000.0)]),
        gate in open_unit(),
        min_score in or_hostile(prop_oneof![4 => Just(-1e4), 1 => log_uniform(1e-3, 1e9).prop_map(|x| -x)]),
        created in any::<bool>(),
        // 0 is "no cap" (valid); beyond 10⁶ is the invalid value.
        assignments in prop_oneof![20 => 1usize..=64, 1 => Just(1_000_001usize)],
        squared in any::<bool>(),
        per_feature in any::<bool>(),
        particles in 1usize..=50,
        resample_below in 0.0f64..=1.0,
        measurement_proposal in any::<bool>(),
    ) -> EstimatorConfig {
        EstimatorConfig { max_hypotheses: h, bhattacharyya_threshold: chi_b, match_weight: lambda,
            gate_probability: gate, min_score, count_created_matches: created,
            max_assignments: assignments, particles, particle_resample_below: resample_below,
            particle_proposal: if measurement_proposal { ParticleProposal::Measurement } else { ParticleProposal::Motion },
            distance: if squared { Distance::Squared } else { Distance::HalfSquared },
            match_reward: if per_feature { MatchReward::PerFeature } else { MatchReward::PerMatch },
            new_feature: NewFeature::Always }
    }
}

prop_compose! {
    fn negative_info()(
        method in prop_oneof![Just(NiMethod::MonteCarlo), Just(NiMethod::Grid), Just(NiMethod::Exact)],
        prior_visibility in unit(),
        iir_gain in unit(),
        ellipse in open_unit(),
        points in prop_oneof![30 => 1usize..=64, 1 => Just(0usize)],
        seed in any::<u32>(),
        tolerance in or_hostile(log_uniform(1e-12, 0.1)),
        cell in length(0.05, 50.0),
        confirm in prop_oneof![30 => 1u32..=3, 1 => Just(0u32)],
        prior_scans in sigma(1000.0),
        floor in open_unit(),
        prior in any::<bool>(),
    ) -> NegativeInfoConfig {
        NegativeInfoConfig { method, prior_visibility, iir_gain, ellipse_probability: ellipse, mc_points: points,
            mc_seed: u64::from(seed), exact_tolerance: tolerance, grid_cell: cell, grid_confirm_detections: confirm,
            grid_prior_scans: prior_scans, min_miss_probability: floor,
            evaluate_on: if prior { NiState::Prior } else { NiState::Posterior },
            factors: NiFactors::PerMeasurement, created_features: CreatedFeatures::Included }
    }
}

prop_compose! {
    fn mission()(
        plan in prop_oneof![Just(Plan::Standard), Just(Plan::GreedyIfSeeTarget), Just(Plan::DirectGreedy)],
        overshoot in or_hostile(prop_oneof![Just(0.0), 0.0..4.0f64]),
        seek_step in length(0.01, 50.0),
        seek_steps in 0usize..=15,
        arrive in length(1e-4, 20.0),
        success in length(1e-4, 20.0),
        survey_offset in prop_oneof![3 => Just(0.0), 1 => -1.0..1.0f64],
    ) -> MissionConfig {
        // The ingress and approach stay at their defaults: drawing them here would move every
        // later case of the fixed seed (tests/table4_2.rs flies the compass options).
        MissionConfig { plan, waypoint_spacing: 3.0, survey_overshoot: overshoot, survey_offset,
            ingress: Ingress::South, seek_max_step: seek_step, seek_max_steps: seek_steps,
            approach: Approach::Direct, approach_distance: 10.0, arrive_radius: arrive, success_radius: success,
            greedy_trigger: GreedyTrigger::Matched, greedy_belief: DEFAULT_GREEDY_BELIEF }
    }
}

prop_compose! {
    /// A whole configuration; the waypoint spacing gives between 1 and 15
    /// survey waypoints, or is longer than the whole survey, or is hostile.
    fn any_config()(
        world in world(), robot in robot(), sensor in sensor(), estimator in estimator(),
        negative_info in negative_info(), mission in mission(),
        waypoints in prop_oneof![10 => (1.0..15.0f64).prop_map(Some), 1 => Just(None)],
        beyond in 1.0..10.0f64,
        hostile_spacing in prop_oneof![50 => Just(None), 1 => hostile().prop_map(Some)],
        relative_range in prop_oneof![1 => Just(None), 3 => log_uniform(0.3, 6.0).prop_map(Some)],
    ) -> Config {
        let planner = Config::baseline().planner;
        let mut c = Config { world, robot, sensor, estimator, negative_info, mission, planner };
        // The exact quadrature costs ~100 times the Monte Carlo set per
        // feature and child: keep its trees small (a step has up to
        // H × 4096 children when every detection is compatible with every feature).
        if c.negative_info.method == NiMethod::Exact {
            c.world.cols = c.world.cols.min(2);
            c.world.rows = c.world.rows.min(1);
            c.world.clutter_rate = 0.0;
            c.estimator.max_hypotheses = c.estimator.max_hypotheses.min(2);
            c.negative_info.exact_tolerance = c.negative_info.exact_tolerance.max(1e-8);
            c.sensor.half_angle_deg = c.sensor.half_angle_deg.min(120.0);
        }
        // Mostly a footprint on the scale of the field, so that features are seen.
        if let Some(f) = relative_range && c.world.spacing.is_finite() && c.sensor.range.is_finite() {
            c.sensor.range = (f * c.world.spacing).max(1e-3);
        }
        let length = survey_length(&c);
        c.mission.waypoint_spacing = match (hostile_spacing, waypoints) {
            (Some(h), _) => h,
            (None, Some(k)) => length / k,
            (None, None) => length * beyond,
        };
        c
    }
}

/// The first non-finite number of a trace, or a covariance that is not symmetric.
fn trace_problem(t: &Trace) -> Option<String> {
    let r = &t.record;
    for (what, v) in [
        ("final_distance", r.final_distance),
        ("mahalanobis", r.ml_terms.mahalanobis),
        ("negative", r.ml_terms.negative),
    ] {
        if !v.is_finite() {
            return Some(format!("record {what} = {v}"));
        }
    }
    let covs = t.steps.iter().map(|s| s.ml_cov).chain(t.final_hypotheses.iter().map(|h| h.cov));
    for c in covs {
        if !c.iter().all(|v| v.is_finite())
            || (0..3).any(|i| c[4 * i] < 0.0)
            || c[1] != c[3]
            || c[2] != c[6]
            || c[5] != c[7]
        {
            return Some(format!("covariance {c:?}"));
        }
    }
    let poses = t.steps.iter().flat_map(|s| [s.true_pose, s.ml_pose]).chain(t.final_hypotheses.iter().map(|h| h.pose));
    for p in poses {
        if ![p.x, p.y, p.theta].iter().all(|v| v.is_finite()) {
            return Some(format!("pose {p:?}"));
        }
    }
    t.final_hypotheses.iter().find(|h| !h.score.is_finite()).map(|h| format!("score {}", h.score))
}

/// What the property checks for one configuration; `Err` describes a failure.
fn check(config: &Config, seed: u64, scorer: Scorer) -> Result<(), String> {
    if let Err(e) = config.validate() {
        // A clean error: `<key> = <value>: <rule>` about a key of the configuration.
        let ConfigError::Invalid { path, rule, .. } = &e else { return Err(format!("not an Invalid error: {e:?}")) };
        let key = path.split('[').next().unwrap_or_default();
        let known = config.keys().iter().any(|k| k.path() == key) || key == "world.target";
        if !known || rule.is_empty() || !e.to_string().starts_with(&format!("{path} = ")) {
            return Err(format!("malformed error: {e}"));
        }
        return Ok(());
    }
    // A valid configuration must prepare, and must fly without an error.
    let prep = Prepared::new(config.clone()).map_err(|e| format!("validated, but Prepared::new failed: {e}"))?;
    let seed = MissionSeed { master: seed, mission: 0 };
    let world = sample_world(&prep.config, &seed);
    if world.target >= world.n_features() || world.survey.is_empty() {
        return Err(format!(
            "bad world: target {} of {}, {} waypoints",
            world.target,
            world.n_features(),
            world.survey.len()
        ));
    }
    if let Some(t) = config.world.target
        && world.target != t
    {
        return Err(format!("world.target = {t} but the world's target is {}", world.target));
    }
    let (record, trace) =
        fly(&prep, &world, &seed, scorer, true).map_err(|e| format!("validated, but fly failed: {e}"))?;
    let bound = world.survey.len() + config.mission.seek_max_steps;
    if record.steps as usize > bound {
        return Err(format!("{} steps, more than the bound {bound}", record.steps));
    }
    if record.max_hypotheses > config.estimator.max_hypotheses {
        return Err(format!("{} hypotheses, more than H = {}", record.max_hypotheses, config.estimator.max_hypotheses));
    }
    match trace.as_ref().and_then(trace_problem) {
        Some(p) => Err(format!("non-finite or asymmetric: {p}")),
        None => Ok(()),
    }
}

/// `PROPTEST_CASES` and `PROPTEST_RNG_SEED` widen a local hunt; the
/// defaults (128 cases, a fixed seed) keep the test fast and reproducible.
fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: env_or("PROPTEST_CASES", 128) as u32,
        rng_seed: RngSeed::Fixed(env_or("PROPTEST_RNG_SEED", 20110509)),
        failure_persistence: None,
        max_shrink_iters: 200,
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_configs_fail_cleanly_or_fly(
        config in any_config(),
        seed in any::<u64>(),
        scorer in prop_oneof![Just(Scorer::Pos), Just(Scorer::Naps), Just(Scorer::Ums)],
    ) {
        let outcome = catch_unwind(AssertUnwindSafe(|| check(&config, seed, scorer)));
        let text = || config.to_toml_string();
        match outcome {
            Ok(Ok(())) => {}
            Ok(Err(problem)) => prop_assert!(false, "{problem}\nseed {seed}, scorer {scorer}, configuration:\n{}", text()),
            Err(_) => prop_assert!(false, "PANIC\nseed {seed}, scorer {scorer}, configuration:\n{}", text()),
        }
    }
}

/// The generator is not only producing invalid configurations: a fair share
/// of its cases validate and fly.
#[test]
fn the_generator_produces_valid_and_invalid_configurations() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::new(ProptestConfig { rng_seed: RngSeed::Fixed(7), ..ProptestConfig::default() });
    let strategy = any_config();
    let n = 400;
    let valid = (0..n).filter(|_| strategy.new_tree(&mut runner).unwrap().current().validate().is_ok()).count();
    assert!(valid > n / 5 && valid < n * 9 / 10, "{valid} of {n} valid");
}

/// The validation's exact-quadrature limit is the integrator's own.
#[test]
fn validation_limits_match_the_machinery() {
    assert_eq!(naps_scenario::MIN_EXACT_TOLERANCE, naps_negative_info::exact::MIN_TOLERANCE);
    assert_eq!(naps_scenario::MAX_GRID_CELLS, naps_negative_info::grid::MAX_CELLS as f64);
    let mut c = Config::baseline();
    c.negative_info.method = NiMethod::Exact;
    c.negative_info.exact_tolerance = naps_scenario::MIN_EXACT_TOLERANCE;
    Prepared::new(c.clone()).unwrap();
    c.negative_info.exact_tolerance = naps_scenario::MIN_EXACT_TOLERANCE * 0.99;
    assert_eq!(c.validate().unwrap_err().key_path(), Some("negative_info.exact_tolerance"));
    // The finest grid that validates is built.
    let mut c = Config::baseline();
    c.negative_info.method = NiMethod::Grid;
    c.negative_info.grid_cell = 100.0 / 1999.0;
    c.validate().unwrap();
    let (min, max) = naps_scenario::field_bounds(&c);
    let grid = naps_negative_info::grid::ScanGrid::new(min, max, c.negative_info.grid_cell).unwrap();
    assert_eq!(grid.nx() * grid.ny(), 2000 * 2000);
    c.negative_info.grid_cell = 0.05;
    let e = c.validate().unwrap_err();
    assert_eq!(e.key_path(), Some("negative_info.grid_cell"), "{e}");
    assert!(naps_negative_info::grid::ScanGrid::new(min, max, 0.05).is_err());
}
