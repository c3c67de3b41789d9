//! One EKF update, printed and timed, for the side-by-side with a peer
//! implementation (`scripts/peer/compare.sh`, which runs filterpy on the same
//! numbers).
//!
//! The state is the 35-dimensional one of `benches/ekf.rs` at 16 features
//! (the baseline map size): robot + 14 a-priori features, six
//! predict/update steps, two augmentations — dense and correlated. One
//! range–bearing measurement of feature 0 is then applied with
//! `R = diag(0.03 m, 0.125°)²`.
//!
//! Printed (JSON, to `--out FILE` or stdout): the prior `x`, `P` (row-major),
//! the measurement `z`, `R`, the paired feature, the posterior `x`, `P`, and
//! the timings in nanoseconds of thread CPU time per call (fastest of 31
//! batches of `--reps` calls):
//!
//! - `update_ns`: `SlamState::update` alone (given the joint innovation),
//! - `innovation_ns`: `SlamState::joint_innovation` (ẑ, H, S_J, its Cholesky factor),
//! - `full_ns`: both — the work of filterpy's `ExtendedKalmanFilter.update`,
//! - `clone_ns`: the state clone that every timed iteration starts from (subtracted).
//!
//! Run: `cargo run --release -p naps-ekf --example update_timing -- [--reps N] [--out FILE]`.
#![allow(clippy::unwrap_used)]

/// The allocator of the `naps` binary, so that the timings measure what it runs.
#[global_allocator]
static GLOBAL: naps_devsupport::Allocator = naps_devsupport::Allocator;

use naps_ekf::{Pairing, SlamState};
use naps_geometry::RangeBearing;
use std::hint::black_box;

use cpu_clock::thread_cpu_ns;
use naps_devsupport::cpu_clock;

use naps_devsupport::ekf_state as state;
use state::{build_state, noise};

/// The fastest over `batches` of the mean thread CPU time per call of `f`
/// over `reps` calls, ns (CPU time and the fastest batch: the machine is
/// shared, and interference only ever adds time; the Python side does the
/// same with `time.thread_time_ns`).
fn time_ns(batches: usize, reps: usize, mut f: impl FnMut()) -> f64 {
    for _ in 0..reps {
        f();
    }
    (0..batches)
        .map(|_| {
            let t = thread_cpu_ns();
            for _ in 0..reps {
                f();
            }
            thread_cpu_ns().saturating_sub(t) as f64 / reps as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn json_vec(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn row_major(s: &SlamState) -> Vec<f64> {
    let p = s.covariance();
    let n = s.dim();
    (0..n * n).map(|k| p[(k / n, k % n)]).collect()
}

fn main() {
    let mut reps = 2000usize;
    let mut out: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--reps" => reps = args.next().and_then(|v| v.parse().ok()).expect("--reps N"),
            "--out" => out = args.next(),
            "-h" | "--help" => {
                println!("update_timing [--reps N] [--out FILE]: one EKF update at 35 dimensions, printed and timed");
                return;
            }
            other => {
                eprintln!("unknown argument {other}");
                std::process::exit(2);
            }
        }
    }
    let r = noise();
    let state = build_state(16);
    let feature = 0usize;
    let pm = state.predict_measurement(feature, &r).unwrap();
    let z = RangeBearing::new(pm.z_hat.range + 0.05, pm.z_hat.bearing - 0.2f64.to_radians());
    let pairings = [Pairing { feature, z }];
    let ji = state.joint_innovation(&pairings, &r).unwrap();
    let mut post = state.clone();
    post.update(&ji).unwrap();

    let batches = 31;
    let clone_ns = time_ns(batches, reps, || {
        black_box(black_box(&state).clone());
    });
    let update_ns = time_ns(batches, reps, || {
        let mut s = black_box(&state).clone();
        s.update(black_box(&ji)).unwrap();
        black_box(&s);
    }) - clone_ns;
    let innovation_ns = time_ns(batches, reps, || {
        black_box(black_box(&state).joint_innovation(black_box(&pairings), &r).unwrap());
    });
    let full_ns = time_ns(batches, reps, || {
        let mut s = black_box(&state).clone();
        let ji = s.joint_innovation(black_box(&pairings), &r).unwrap();
        s.update(&ji).unwrap();
        black_box(&s);
    }) - clone_ns;

    let json = format!(
        "{{\n  \"implementation\": \"naps-ekf\",\n  \"dim\": {},\n  \"feature\": {},\n  \"feature_offset\": {},\n  \
         \"z\": {},\n  \"R\": {},\n  \"x\": {},\n  \"P\": {},\n  \"x_post\": {},\n  \"P_post\": {},\n  \
         \"mahalanobis_sq\": {:?},\n  \"reps\": {},\n  \"batches\": {},\n  \"clone_ns\": {:.1},\n  \
         \"update_ns\": {:.1},\n  \"innovation_ns\": {:.1},\n  \"full_ns\": {:.1}\n}}\n",
        state.dim(),
        feature,
        naps_ekf::feature_offset(feature),
        json_vec(&[z.range, z.bearing]),
        json_vec(&[r[(0, 0)], r[(0, 1)], r[(1, 0)], r[(1, 1)]]),
        json_vec(state.mean()),
        json_vec(&row_major(&state)),
        json_vec(post.mean()),
        json_vec(&row_major(&post)),
        ji.mahalanobis_sq(),
        reps,
        batches,
        clone_ns,
        update_ns,
        innovation_ns,
        full_ns,
    );
    match out {
        Some(path) => {
            std::fs::write(&path, &json).unwrap();
            println!(
                "naps-ekf, {}-dim state, 1 range-bearing pairing: update {:.0} ns, joint_innovation {:.0} ns, \
                 both {:.0} ns (clone {:.0} ns subtracted); written to {path}",
                state.dim(),
                update_ns,
                innovation_ns,
                full_ns,
                clone_ns
            );
        }
        None => print!("{json}"),
    }
}
