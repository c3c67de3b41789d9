//! Timing of one step of the hypothesis tree (predict, branch, score, prune,
//! materialise) at the cap H = 30, for POS and NAPS (Monte Carlo NI), and
//! NAPS with the grid NI.
//!
//! ## Setup
//!
//! The tree configuration is the baseline's, built as a mission builds it
//! (`Prepared::new(Config::baseline())`). Baseline missions (world of
//! `MissionSeed { master: 1, mission }`) are flown with the experiment's own
//! stepwise loop, [`Flight`]; the first step from step 16 on at which the
//! tree holds 30 hypotheses and the scan has one or two detections is
//! snapshotted (the tree before the step, the control, its `Q`, the scan);
//! likewise the first step with 30 hypotheses and no detection. Missions 0,
//! 1, … are tried until both are found. The snapshot is printed to stderr.
//!
//! Benchmarks per scorer: `step` (criterion's `iter_batched_ref`: a fresh
//! clone per iteration, the clone not timed), `clone+step` (both timed) and
//! `clone` alone. `step` and `(clone+step) − clone` differ by cache effects:
//! the clones that `iter_batched_ref` prepares for a batch are not all hot,
//! the clone just made in `clone+step` is.
//!
//! Run: `cargo bench -p naps-experiment --bench tree -- --warm-up-time 1 --measurement-time 2`.
//! Timed with the thread's CPU time (`benches/support`);
//! `NAPS_BENCH_CLOCK=wall` for wall time.
#![allow(clippy::unwrap_used, clippy::panic)]

use naps_devsupport::naps_bench_main;

/// The allocator of the `naps` binary, so that the timings measure what it runs.
#[global_allocator]
static GLOBAL: naps_devsupport::Allocator = naps_devsupport::Allocator;

use criterion::{BatchSize, Criterion, measurement::Measurement};
use naps_experiment::mission::Flight;
use naps_experiment::tree_config::Prepared;
use naps_geometry::{Mat3, Pose2};
use naps_hypotheses::{HypothesisTree, Scan, Scorer};
use naps_scenario::{Config, MissionSeed, NiMethod, sample_world};
use std::hint::black_box;

/// A tree just before a step, with that step's inputs.
struct Snapshot {
    tree: HypothesisTree,
    control: Pose2,
    q: Mat3,
    scan: Scan,
    what: String,
}

/// Flies baseline missions with [`Flight`] until a step from step 15 on
/// with 30 hypotheses and a scan whose detection count satisfies `want`
/// comes up; the snapshot is the tree just before that step.
fn snapshot(prep: &Prepared, scorer: Scorer, want: impl Fn(usize) -> bool, label: &str) -> Snapshot {
    for mission in 0..200 {
        let seed = MissionSeed { master: 1, mission };
        let world = sample_world(&prep.config, &seed);
        let mut flight = Flight::new(prep, &world, &seed, scorer).unwrap();
        loop {
            let before = flight.tree().expect("a tree scorer flies a tree").clone();
            let Ok(Some(s)) = flight.step() else { break };
            if s.step >= 16 && before.hypotheses().len() == 30 && want(s.scan.measurements.len()) {
                let what = format!(
                    "{label} {scorer} ({}): mission {mission} step {}, {} hypotheses, {} detections, ML map {} features",
                    prep.tree_config(scorer).negative_info.method.name(),
                    s.step,
                    before.hypotheses().len(),
                    s.scan.measurements.len(),
                    before.ml().state().n_features(),
                );
                return Snapshot { tree: before, control: s.control, q: s.odometry_cov, scan: s.scan, what };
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
