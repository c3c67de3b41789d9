//! Timing of one step of the hypothesis tree (predict, branch, score, prune,
//! materialise) at the cap H = 30, for POS and NAPS (Monte Carlo NI), and
//! NAPS with the grid NI.
//!
//! ## Setup
//!
//! The tree configuration is the baseline's, built as a mission builds it
//! (`naps_experiment::tree_config::Prepared::new(Config::baseline())`). A
//! baseline mission prefix is flown with the public API only: world of
//! `MissionSeed { master: 1, mission }`, the robot steered at the survey
//! waypoints from the ML pose (turn and step clamped as in a mission), the
//! truth moved by `u + w`, scans simulated from the true features
//! (visibility, range–bearing noise). The first step from step 15 on at
//! which the tree holds 30 hypotheses and the scan has one or two
//! detections is snapshotted (the tree, the control, the scan); likewise the
//! first step with 30 hypotheses and no detection. Missions 0, 1, … are
//! tried until both are found. The snapshot is printed to stderr.
//!
//! Benchmarks per scorer: `step` (criterion's `iter_batched_ref`: a fresh
//! clone per iteration, the clone not timed), `clone+step` (both timed) and
//! `clone` alone. `step` and `(clone+step) − clone` differ by cache effects:
//! the clones that `iter_batched_ref` prepares for a batch are not all hot,
//! the clone just made in `clone+step` is.
//!
//! Run: `cargo bench -p naps-hypotheses --bench tree -- --warm-up-time 1 --measurement-time 2`.
//! Timed with the thread's CPU time (`benches/support` of naps-experiment);
//! `NAPS_BENCH_CLOCK=wall` for wall time.
#![allow(clippy::unwrap_used, clippy::panic)]

#[path = "../../experiment/benches/support/cpu_clock.rs"]
mod cpu_clock;
#[macro_use]
#[path = "../../experiment/benches/support/criterion_cpu.rs"]
mod criterion_cpu;

/// The allocator of the `naps` binary, so that the timings measure what it runs.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{BatchSize, Criterion, measurement::Measurement};
use naps_experiment::tree_config::Prepared;
use naps_geometry::sensor::observe;
use naps_geometry::{Mat3, Pose2, RangeBearing, Vec2, wrap_angle};
use naps_hypotheses::{HypothesisTree, Scan, Scorer};
use naps_scenario::{Config, MissionSeed, NiMethod, Purpose, sample_world, standard_normal, uniform01};
use std::hint::black_box;

/// A tree just before a step, with that step's inputs.
struct Snapshot {
    tree: HypothesisTree,
    control: Pose2,
    q: Mat3,
    scan: Scan,
    what: String,
}

fn steer(ml: &Pose2, goal: &Vec2, max_turn: f64, max_step: f64) -> Pose2 {
    let d = goal - ml.position();
    let dist = d.norm();
    if dist == 0.0 {
        return Pose2::identity();
    }
    let phi = wrap_angle(d[1].atan2(d[0]) - ml.theta).clamp(-max_turn, max_turn);
    Pose2::turn_then_advance(phi, dist.min(max_step))
}

/// Flies survey prefixes until a step with 30 hypotheses and a scan whose
/// detection count satisfies `want` comes up (from step 15 on).
fn snapshot(prep: &Prepared, scorer: Scorer, want: impl Fn(usize) -> bool, label: &str) -> Snapshot {
    let cfg = &prep.config;
    let q = cfg.robot.odometry_cov();
    let qs = [q[(0, 0)].sqrt(), q[(1, 1)].sqrt(), q[(2, 2)].sqrt()];
    let (sr, sb) = (cfg.sensor.sigma_range, cfg.sensor.sigma_bearing_deg.to_radians());
    for mission in 0..200 {
        let seed = MissionSeed { master: 1, mission };
        let world = sample_world(cfg, &seed);
        let mut tree =
            HypothesisTree::new(prep.tree_config(scorer), world.nominal_start, &world.initial_cov, &world.prior_map)
                .unwrap();
        let (mut odo, mut det, mut noise) =
            (seed.stream(Purpose::Odometry), seed.stream(Purpose::Detection), seed.stream(Purpose::MeasurementNoise));
        let mut truth = world.true_start;
        for (step, goal) in world.survey.iter().enumerate() {
            let u = steer(&tree.ml().robot(), goal, cfg.robot.max_turn(), cfg.robot.max_step);
            let w = [
                qs[0] * standard_normal(&mut odo),
                qs[1] * standard_normal(&mut odo),
                qs[2] * standard_normal(&mut odo),
            ];
            truth = truth.compose(&Pose2::new(u.x + w[0], u.y + w[1], u.theta + w[2]));
            let mut measurements = Vec::new();
            for f in &world.true_features {
                let (d, nr, nb) = (uniform01(&mut det), standard_normal(&mut noise), standard_normal(&mut noise));
                if prep.sector.contains(&truth, f) && d < cfg.world.visibility {
                    let z = observe(&truth, f);
                    measurements.push(RangeBearing::new((z.range + sr * nr).abs(), wrap_angle(z.bearing + sb * nb)));
                }
            }
            let scan = Scan { measurements };
            if step >= 15 && tree.hypotheses().len() == 30 && want(scan.measurements.len()) {
                let ml = tree.ml();
                let what = format!(
                    "{label} {scorer} ({}): mission {mission} step {}, {} hypotheses, {} detections, ML map {} features",
                    prep.tree_config(scorer).negative_info.method.name(),
                    step + 1,
                    tree.hypotheses().len(),
                    scan.measurements.len(),
                    ml.state().n_features(),
                );
                return Snapshot { tree, control: u, q, scan, what };
            }
            if tree.step(&u, &q, &scan).is_err() {
                break;
            }
        }
    }
    panic!("no step with 30 hypotheses and the wanted detections in 200 missions");
}

fn bench_snapshot<M: Measurement + 'static>(c: &mut Criterion<M>, name: &str, s: &Snapshot) {
    let mut probe = s.tree.clone();
    let report = probe.step(&s.control, &s.q, &s.scan).unwrap();
    eprintln!("{}; the step makes {} children, keeps {}", s.what, report.children, report.survivors);
    let mut g = c.benchmark_group(format!("tree/{name}"));
    g.bench_function("step", |b| {
        b.iter_batched_ref(
            || s.tree.clone(),
            |t| t.step(black_box(&s.control), black_box(&s.q), black_box(&s.scan)).unwrap(),
            BatchSize::SmallInput,
        )
    });
    g.bench_function("clone+step", |b| {
        b.iter(|| {
            let mut t = black_box(&s.tree).clone();
            t.step(black_box(&s.control), black_box(&s.q), black_box(&s.scan)).unwrap();
            t
        })
    });
    g.bench_function("clone", |b| b.iter(|| black_box(&s.tree).clone()));
    g.finish();
}

fn tree<M: Measurement + 'static>(c: &mut Criterion<M>) {
    let mc = Prepared::new(Config::baseline()).unwrap();
    let mut grid_cfg = Config::baseline();
    grid_cfg.negative_info.method = NiMethod::Grid;
    let grid = Prepared::new(grid_cfg).unwrap();
    let cases: [(&str, &Prepared, Scorer); 3] =
        [("pos", &mc, Scorer::Pos), ("naps", &mc, Scorer::Naps), ("naps_grid", &grid, Scorer::Naps)];
    for (name, prep, scorer) in cases {
        let with = snapshot(prep, scorer, |m| (1..=2).contains(&m), "detections");
        bench_snapshot(c, &format!("{name}/H30_detections"), &with);
        let without = snapshot(prep, scorer, |m| m == 0, "no detection");
        bench_snapshot(c, &format!("{name}/H30_no_detection"), &without);
    }
}

naps_bench_main!(tree);
