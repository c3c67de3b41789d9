//! What sharing a parent's covariance could save: the covariance work of the
//! tree's survivors at d = 35 … 200 and H = 30 … 100, and the part of it each
//! structural option of issue 11 could avoid — measured on real missions
//! before any of them is built.
//!
//! ```text
//! cargo run --release -p naps-devsupport --example covariance_options -- [--missions N] [--seed S] [--out DIR]
//! ```
//!
//! **The dense work.** A survivor of a step costs, in `HypothesisTree::step`,
//! a copy of its parent's covariance (every surviving child of a parent but
//! the last: `clone`) and, when it paired `k ≥ 1` detections, the Joseph
//! update of that copy (`update`, `O(d²·2k)`). Both are timed here on this
//! machine, on the correlated state of `crates/ekf/benches` made dense, at
//! 16 … 130 features, `k = 1, 2, 3` (more pairings: the `k = 3` time scaled
//! by `k/3`), and interpolated in `d²` — the *modelled* covariance time of a
//! mission, set against its measured CPU time (one thread) as a share.
//!
//! **The options** (an upper bound each: what the option's bookkeeping
//! costs is not subtracted):
//! - *fused copy*: a child written as `parent − correction` in one pass
//!   instead of copied, then updated: saves at most each copy (`clone`).
//! - *dormant features*: an a-priori feature that no update has touched
//!   has exactly zero covariance with the robot and every other feature,
//!   and no `predict`, `update` or `augment` changes that (its rows of
//!   `F`, `K`, `M`, `E` are exact zeros): kept apart as its own 2 × 2
//!   block, the copy and update work on the active dimension
//!   `d_a = d − 2·(dormant features)` only. Counted per parent from its
//!   covariance (exact zeros).
//! - *deferred children, horizon m*: a child kept as its parent plus the
//!   update's factors and made dense only once its lineage has lived `m`
//!   more steps: the dense work of every survivor whose lineage dies
//!   within `m` steps is never done. Counted from `HypothesisTree::parents`
//!   over the whole mission (lineages alive at the end count as living).
//!
//! Cases: POS and NAPS (Monte Carlo NI); the field `rows = cols ∈ {4, 6, 10}`
//! (16, 36, 100 features: d = 35, 75, 203 before any feature is created) ×
//! `H ∈ {30, 60, 100}`, and Figure 4-7's λ = 0 point on the baseline field
//! (every detection a new feature: d grows to ≈ 180). Missions `0..N`
//! (default 10) of master seed `S` (default 1). Prints a Markdown table and
//! writes `DIR/covariance-options.csv` (default `DIR = docs/performance`).
#![allow(clippy::unwrap_used)]

/// The allocator of the `naps` binary, so that the timings measure what it runs.
#[global_allocator]
static GLOBAL: naps_devsupport::Allocator = naps_devsupport::Allocator;

use naps_ekf::{Pairing, SlamState};
use naps_experiment::mission::{Flight, fly};
use naps_experiment::tree_config::Prepared;
use naps_geometry::RangeBearing;
use naps_hypotheses::{Association, Scorer};
use naps_scenario::{Config, MissionSeed, sample_world};
use std::fmt::Write as _;
use std::hint::black_box;

use cpu_clock::thread_cpu_ns;
use naps_devsupport::cpu_clock;
use naps_devsupport::ekf_state as state;
use naps_devsupport::git;

/// Timed dense costs (ns) at a grid of state dimensions.
struct DenseCosts {
    dims: Vec<f64>,
    /// `dims[i]²`, the interpolation's abscissae.
    dims_sq: Vec<f64>,
    clone: Vec<f64>,
    /// `update[k − 1][i]`: the update with `k` pairings at `dims[i]`.
    update: [Vec<f64>; 3],
}

/// The median CPU time (ns) of `f` over `reps` calls, in batches of 8.
fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut v: Vec<f64> = (0..reps)
        .map(|_| {
            let c = thread_cpu_ns();
            for _ in 0..8 {
                f();
            }
            thread_cpu_ns().saturating_sub(c) as f64 / 8.0
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

impl DenseCosts {
    fn measure() -> Self {
        let r = state::noise();
        let mut out = DenseCosts {
            dims: Vec::new(),
            dims_sq: Vec::new(),
            clone: Vec::new(),
            update: [Vec::new(), Vec::new(), Vec::new()],
        };
        for n in [16usize, 24, 36, 50, 70, 100, 130] {
            // The benchmarks' state, made dense: `P + 10⁻³·𝟙𝟙ᵀ` correlates
            // every pair of entries, so no column is skipped as dormant and
            // the times are those of the full update.
            let s = state::build_state(n);
            let d = s.dim();
            let p = s.covariance();
            let dense = naps_ekf::faer::Mat::<f64>::from_fn(d, d, |i, j| p[(i, j)] + 1e-3);
            let s = SlamState::from_joint(s.mean(), dense.as_ref()).unwrap();
            out.dims.push(s.dim() as f64);
            out.dims_sq.push((s.dim() * s.dim()) as f64);
            let t_clone = time(60, || {
                black_box(black_box(&s).clone());
            });
            out.clone.push(t_clone);
            for k in 1..=3 {
                let pairings: Vec<Pairing> = (0..k)
                    .map(|a| {
                        let f = a * n / 3;
                        let pm = s.predict_measurement(f, &r).unwrap();
                        Pairing { feature: f, z: RangeBearing::new(pm.z_hat.range + 0.02, pm.z_hat.bearing - 0.002) }
                    })
                    .collect();
                let ji = s.joint_innovation(&pairings, &r).unwrap();
                let both = time(60, || {
                    let mut c = black_box(&s).clone();
                    c.update(&ji).unwrap();
                    black_box(c);
                });
                out.update[k - 1].push((both - t_clone).max(0.0));
            }
        }
        out
    }

    /// Piecewise linear in `d²` between the timed dimensions (proportional
    /// to `d²` beyond them).
    fn at(&self, table: &[f64], d: f64) -> f64 {
        let x = d * d;
        let sq = &self.dims_sq;
        let last = sq.len() - 1;
        if x >= sq[last] {
            return table[last] * x / sq[last];
        }
        if x <= sq[0] {
            return table[0] * x / sq[0];
        }
        let i = sq.iter().position(|&s| s >= x).unwrap_or(last).max(1);
        let w = (x - sq[i - 1]) / (sq[i] - sq[i - 1]);
        table[i - 1] + w * (table[i] - table[i - 1])
    }

    fn clone_ns(&self, d: f64) -> f64 {
        self.at(&self.clone, d)
    }

    fn update_ns(&self, d: f64, k: usize) -> f64 {
        match k {
            0 => 0.0,
            1..=3 => self.at(&self.update[k - 1], d),
            _ => self.at(&self.update[2], d) * k as f64 / 3.0,
        }
    }
}

/// The 2 × 2 blocks of `s`'s features that are dormant: exactly zero
/// covariance with the robot and with every other state entry.
fn dormant_features(s: &SlamState) -> usize {
    let p = s.covariance();
    let d = s.dim();
    (0..s.n_features())
        .filter(|&f| {
            let o = 3 + 2 * f;
            let zero = |j: usize| p[(o, j)] == 0.0 && p[(o + 1, j)] == 0.0;
            // The robot's three columns first: they rule out almost every active feature.
            (0..3).all(zero) && (3..d).filter(|&j| j != o && j != o + 1).all(zero)
        })
        .count()
}

/// One survivor of one step: its parent and the dense work it cost.
struct Survivor {
    parent: usize,
    dense: f64,
    copy: f64,
    /// The same work on the active dimension only.
    active: f64,
}

/// What one case measured, summed over its missions.
#[derive(Default)]
struct Totals {
    missions: u64,
    steps: u64,
    survivors: u64,
    d_sum: f64,
    da_sum: f64,
    cpu_ms: f64,
    dense_ms: f64,
    copy_ms: f64,
    dormant_saves_ms: f64,
    /// Dense work of survivors whose lineage dies within m = 1, 2, 4, 8 steps.
    dies_within_ms: [f64; 4],
}

const HORIZONS: [usize; 4] = [1, 2, 4, 8];

fn measure_mission(prep: &Prepared, scorer: Scorer, seed: &MissionSeed, costs: &DenseCosts, t: &mut Totals) {
    let world = sample_world(&prep.config, seed);
    let c = thread_cpu_ns();
    fly(prep, &world, seed, scorer, false).unwrap();
    t.cpu_ms += thread_cpu_ns().saturating_sub(c) as f64 / 1e6;
    t.missions += 1;
    // The same mission again, step by step, with the tree inspected.
    let mut flight = Flight::new(prep, &world, seed, scorer).unwrap();
    let root = flight.tree().unwrap().ml().state();
    let (mut dims, mut dormant) = (vec![root.dim()], vec![dormant_features(root)]);
    let mut steps: Vec<Vec<Survivor>> = Vec::new();
    while let Some(s) = flight.step().unwrap() {
        let tree = flight.tree().unwrap();
        let parents = tree.parents();
        let mut survivors = Vec::with_capacity(parents.len());
        for (i, (h, &p)) in tree.hypotheses().iter().zip(parents).enumerate() {
            let k = h
                .associations_at(s.step)
                .map_or(0, |a| a.iter().filter(|x| matches!(x, Association::Matched(_))).count());
            // Every surviving child of a parent but the last is a copy.
            let is_copy = parents[i + 1..].contains(&p);
            let (d, da) = (dims[p] as f64, (dims[p] - 2 * dormant[p]) as f64);
            let copy = if is_copy { costs.clone_ns(d) } else { 0.0 };
            let active = if is_copy { costs.clone_ns(da) } else { 0.0 } + costs.update_ns(da, k);
            survivors.push(Survivor { parent: p, dense: copy + costs.update_ns(d, k), copy, active });
            t.d_sum += d;
            t.da_sum += da;
        }
        dims = tree.hypotheses().iter().map(|h| h.state().dim()).collect();
        dormant = tree.hypotheses().iter().map(|h| dormant_features(h.state())).collect();
        steps.push(survivors);
    }
    // Lineage depth: how many more steps each survivor has descendants
    // (usize::MAX: alive at the end of the mission).
    let mut depth_next: Vec<usize> = Vec::new();
    for (ti, survivors) in steps.iter().enumerate().rev() {
        let mut depth = vec![if ti + 1 == steps.len() { usize::MAX } else { 0 }; survivors.len()];
        if let Some(next) = steps.get(ti + 1) {
            for (j, child) in next.iter().enumerate() {
                let dj = depth_next[j].saturating_add(1);
                depth[child.parent] = depth[child.parent].max(dj);
            }
        }
        for (s, &dep) in survivors.iter().zip(&depth) {
            t.dense_ms += s.dense / 1e6;
            t.copy_ms += s.copy / 1e6;
            t.dormant_saves_ms += (s.dense - s.active) / 1e6;
            for (m, &h) in HORIZONS.iter().enumerate() {
                if dep < h {
                    t.dies_within_ms[m] += s.dense / 1e6;
                }
            }
        }
        t.steps += 1;
        t.survivors += survivors.len() as u64;
        depth_next = depth;
    }
}

fn main() {
    let (mut missions, mut seed) = (10u64, 1u64);
    let mut out = std::path::PathBuf::from("docs/performance");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--missions" => missions = args.next().and_then(|v| v.parse().ok()).expect("--missions N"),
            "--seed" => seed = args.next().and_then(|v| v.parse().ok()).expect("--seed S"),
            "--out" => out = args.next().expect("--out DIR").into(),
            _ => {
                eprintln!("usage: covariance_options [--missions N] [--seed S] [--out DIR]");
                std::process::exit(2);
            }
        }
    }
    let costs = DenseCosts::measure();
    let mut table =
        String::from("| d (timed) | clone µs | update k=1 µs | k=2 µs | k=3 µs |\n|---:|---:|---:|---:|---:|\n");
    for i in 0..costs.dims.len() {
        let us = |v: f64| v / 1e3;
        writeln!(
            table,
            "| {} | {:.2} | {:.2} | {:.2} | {:.2} |",
            costs.dims[i],
            us(costs.clone[i]),
            us(costs.update[0][i]),
            us(costs.update[1][i]),
            us(costs.update[2][i])
        )
        .unwrap();
    }
    let mut cases: Vec<(String, usize, usize, Config)> = Vec::new();
    for side in [4usize, 6, 10] {
        for h in [30usize, 60, 100] {
            let mut c = Config::baseline();
            c.world.rows = side;
            c.world.cols = side;
            c.estimator.max_hypotheses = h;
            cases.push((format!("{}×{}", side, side), side * side, h, c));
        }
    }
    let mut c = Config::baseline();
    c.estimator.match_weight = 0.0;
    cases.push(("4×4, λ = 0".into(), 16, 30, c));
    let mut csv = String::from(
        "scorer,field,features,h,missions,steps,survivors_per_step,mean_d,mean_d_active,cpu_ms_per_mission,\
         dense_ms_per_mission,dense_share_modelled,fused_copy_of_dense,dormant_of_dense,deferred_m1_of_dense,\
         deferred_m2_of_dense,deferred_m4_of_dense,deferred_m8_of_dense\n",
    );
    let mut md = String::from(
        "| scorer | field | H | d (mean) | d_a (mean) | survivors/step | mission CPU ms | modelled covariance ms (share) | \
         of it: fused copy | dormant | deferred m=1 | m=2 | m=4 | m=8 |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for (name, features, h, config) in &cases {
        let prep = Prepared::new(config.clone()).unwrap();
        for scorer in [Scorer::Pos, Scorer::Naps] {
            let mut t = Totals::default();
            for i in 0..missions {
                measure_mission(&prep, scorer, &MissionSeed { master: seed, mission: i }, &costs, &mut t);
            }
            let n = t.missions as f64;
            let per = |v: f64| v / n;
            // Savings as a share of the modelled covariance work.
            let of_dense = |v: f64| 100.0 * v / t.dense_ms;
            let sv = t.survivors.max(1) as f64;
            eprintln!("{name} H={h} {}: done", scorer.name());
            writeln!(
                csv,
                "{},{name},{features},{h},{},{},{:.2},{:.1},{:.1},{:.3},{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
                scorer.name(),
                t.missions,
                t.steps,
                sv / t.steps.max(1) as f64,
                t.d_sum / sv,
                t.da_sum / sv,
                per(t.cpu_ms),
                per(t.dense_ms),
                t.dense_ms / t.cpu_ms,
                t.copy_ms / t.dense_ms,
                t.dormant_saves_ms / t.dense_ms,
                t.dies_within_ms[0] / t.dense_ms,
                t.dies_within_ms[1] / t.dense_ms,
                t.dies_within_ms[2] / t.dense_ms,
                t.dies_within_ms[3] / t.dense_ms,
            )
            .unwrap();
            writeln!(
                md,
                "| {} | {name} | {h} | {:.0} | {:.0} | {:.1} | {:.1} | {:.2} ({:.0} %) | {:.1} % | {:.1} % | {:.1} % | {:.1} % | {:.1} % | {:.1} % |",
                scorer.name().to_uppercase(),
                t.d_sum / sv,
                t.da_sum / sv,
                sv / t.steps.max(1) as f64,
                per(t.cpu_ms),
                per(t.dense_ms),
                100.0 * t.dense_ms / t.cpu_ms,
                of_dense(t.copy_ms),
                of_dense(t.dormant_saves_ms),
                of_dense(t.dies_within_ms[0]),
                of_dense(t.dies_within_ms[1]),
                of_dense(t.dies_within_ms[2]),
                of_dense(t.dies_within_ms[3]),
            )
            .unwrap();
        }
    }
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("covariance-options.csv"), &csv).unwrap();
    println!(
        "covariance_options: {missions} missions per case, seed {seed}, commit {}, one thread\n\n{table}\n{md}",
        git::git_commit()
    );
}
