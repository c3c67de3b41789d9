//! Timing of the EKF-SLAM operations of one hypothesis, at 16, 36 and 100
//! features (state dimension 35, 75 and 203).
//!
//! ## Setup (fixed, no random numbers drawn at run time)
//!
//! [`build_state`] makes a state whose covariance is dense and correlated the
//! way a hypothesis' is after a few steps of a mission:
//!
//! 1. the robot at `(15, −15, π/2)` with the baseline initial σ
//!    `(4 m, 8 m, 2°)`;
//! 2. `n − 2` a-priori features on a square grid of spacing 10 m, each with a
//!    covariance of σ ≈ 1 m and a small correlation taken from a fixed
//!    xorshift sequence (seed 20110509);
//! 3. six steps of `predict` (3 m ahead, baseline odometry noise), each
//!    followed by an `update` — four with one pairing, two with two — whose
//!    measurements are the predicted ones perturbed by a few σ of the
//!    baseline sonar noise (so the updates move the mean and correlate the
//!    robot with every feature it touched);
//! 4. two `augment`s (new features at 8 m and 12 m), giving `n` features.
//!
//! The timed operations then run on that state: `predict`, `augment` and
//! `update` on a fresh clone per iteration (criterion's `iter_batched_ref`,
//! so the clone is not timed; `clone` is timed separately for reference);
//! `predict_measurement` and `joint_innovation` read the state only.
//!
//! Run: `cargo bench -p naps-ekf --bench ekf -- --warm-up-time 1 --measurement-time 2`.
//! Timed with the thread's CPU time (`benches/support` of naps-experiment);
//! `NAPS_BENCH_CLOCK=wall` for wall time.
#![allow(clippy::unwrap_used)]

use naps_devsupport::naps_bench_main;

/// The allocator of the `naps` binary, so that the timings measure what it runs.
#[global_allocator]
static GLOBAL: naps_devsupport::Allocator = naps_devsupport::Allocator;

use criterion::{BatchSize, BenchmarkId, Criterion, measurement::Measurement};
use naps_ekf::{Pairing, SlamState};
use naps_geometry::{Pose2, RangeBearing};
use std::hint::black_box;

use naps_devsupport::ekf_state as state;
use state::{build_state, noise, odometry};

/// One or two pairings against `s`: the predicted measurements of features
/// 0 and `n/2`, perturbed by about one σ of the sonar noise.
fn pairings(s: &SlamState, k: usize) -> Vec<Pairing> {
    let r = noise();
    [0, s.n_features() / 2]
        .iter()
        .take(k)
        .map(|&f| {
            let pm = s.predict_measurement(f, &r).unwrap();
            Pairing { feature: f, z: RangeBearing::new(pm.z_hat.range + 0.02, pm.z_hat.bearing - 0.1f64.to_radians()) }
        })
        .collect()
}

const SIZES: [usize; 3] = [16, 36, 100];

fn ekf<M: Measurement + 'static>(c: &mut Criterion<M>) {
    let r = noise();
    let q = odometry();
    let states: Vec<(usize, SlamState)> = SIZES.iter().map(|&n| (n, build_state(n))).collect();

    let mut g = c.benchmark_group("ekf/clone");
    for (n, s) in &states {
        g.bench_with_input(BenchmarkId::from_parameter(n), s, |b, s| b.iter(|| black_box(s).clone()));
    }
    g.finish();

    let mut g = c.benchmark_group("ekf/predict");
    let u = Pose2::new(3.0, 0.1, 0.05);
    for (n, s) in &states {
        g.bench_with_input(BenchmarkId::from_parameter(n), s, |b, s| {
            b.iter_batched_ref(|| s.clone(), |s| s.predict(black_box(&u), black_box(&q)), BatchSize::SmallInput)
        });
    }
    g.finish();

    let mut g = c.benchmark_group("ekf/predict_measurement");
    for (n, s) in &states {
        g.bench_with_input(BenchmarkId::from_parameter(n), s, |b, s| {
            b.iter(|| s.predict_measurement(black_box(n / 2), black_box(&r)))
        });
    }
    g.finish();

    for k in [1usize, 2] {
        let mut g = c.benchmark_group(format!("ekf/joint_innovation/{k}_pairing"));
        for (n, s) in &states {
            let p = pairings(s, k);
            g.bench_with_input(BenchmarkId::from_parameter(n), s, |b, s| {
                b.iter(|| s.joint_innovation(black_box(&p), black_box(&r)))
            });
        }
        g.finish();
    }

    for k in [1usize, 2] {
        let mut g = c.benchmark_group(format!("ekf/update/{k}_pairing"));
        for (n, s) in &states {
            let ji = s.joint_innovation(&pairings(s, k), &r).unwrap();
            g.bench_with_input(BenchmarkId::from_parameter(n), s, |b, s| {
                b.iter_batched_ref(|| s.clone(), |s| s.update(black_box(&ji)), BatchSize::SmallInput)
            });
        }
        g.finish();
    }

    let mut g = c.benchmark_group("ekf/augment");
    let z = RangeBearing::new(14.0, 0.2);
    for (n, s) in &states {
        g.bench_with_input(BenchmarkId::from_parameter(n), s, |b, s| {
            b.iter_batched_ref(|| s.clone(), |s| s.augment(black_box(&z), black_box(&r)), BatchSize::SmallInput)
        });
    }
    g.finish();
}

naps_bench_main!(ekf);
