//! Timing of one full baseline mission per scorer: world sampling plus
//! `mission::fly`, as `naps run` does per mission and scorer.
//!
//! Each benchmark cycles through a fixed set of 20 mission seeds
//! (`MissionSeed { master: 1, mission: 0..20 }`, one per iteration, in
//! order), so criterion's mean is the mean over those 20 missions of very
//! different lengths; its median and spread are those of the iteration
//! batches, not of the missions. For the distribution over seeds (median,
//! p90, max over 200 missions) use the example instead:
//! `cargo run --release -p naps-devsupport --example mission_timings -- --no-sweeps`
//! (or `cargo xtask bench`).
//!
//! Series: POS, NAPS (Monte Carlo NI, the baseline), UMS; NAPS with the grid
//! and with the exact NI as extras (exact is ~20× slower: run it alone with
//! `-- naps_exact`).
//!
//! Run: `cargo bench -p naps-experiment --bench mission -- --warm-up-time 1 --measurement-time 5`.
//! Timed with the thread's CPU time (`benches/support` of naps-experiment);
//! `NAPS_BENCH_CLOCK=wall` for wall time.
#![allow(clippy::unwrap_used)]

use naps_devsupport::naps_bench_main;

/// The allocator of the `naps` binary, so that the timings measure what it runs.
#[global_allocator]
static GLOBAL: naps_devsupport::Allocator = naps_devsupport::Allocator;

use criterion::{Criterion, SamplingMode, measurement::Measurement};
use naps_experiment::mission::fly;
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use naps_scenario::{Config, MissionSeed, NiMethod, World, sample_world};
use std::hint::black_box;

const SEEDS: u64 = 20;

fn mission<M: Measurement + 'static>(c: &mut Criterion<M>) {
    let cases: [(&str, Scorer, NiMethod); 5] = [
        ("pos", Scorer::Pos, NiMethod::MonteCarlo),
        ("naps", Scorer::Naps, NiMethod::MonteCarlo),
        ("ums", Scorer::Ums, NiMethod::MonteCarlo),
        ("naps_grid", Scorer::Naps, NiMethod::Grid),
        ("naps_exact", Scorer::Naps, NiMethod::Exact),
    ];
    let mut g = c.benchmark_group("mission/baseline");
    g.sampling_mode(SamplingMode::Flat).sample_size(10);
    for (name, scorer, ni) in cases {
        let mut config = Config::baseline();
        config.negative_info.method = ni;
        let prep = Prepared::new(config).unwrap();
        let seeds: Vec<MissionSeed> = (0..SEEDS).map(|i| MissionSeed { master: 1, mission: i }).collect();
        let mut next = 0usize;
        g.bench_function(name, |b| {
            b.iter(|| {
                let s = &seeds[next % seeds.len()];
                next += 1;
                let world: World = sample_world(&prep.config, s);
                fly(black_box(&prep), &world, s, scorer, false).unwrap().0
            })
        });
    }
    g.finish();
}

naps_bench_main!(mission);
