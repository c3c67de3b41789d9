//! Stress test of the mission loop: many random-seed baseline missions and
//! many missions with extreme but valid configurations, flown in parallel;
//! every number of every record is checked to be finite, every diagnostic
//! counter of the tree is summed, and panics and errors are caught and
//! reported with the mission (and configuration) that caused them.
//!
//! Run it through `cargo xtask stress` (which builds it in release mode), or:
//!
//! ```text
//! cargo run --release -p naps-devsupport --example stress -- --missions 100000 --extreme 10000 --seed 1
//! ```
//!
//! Options: `--missions N` baseline missions (master seed `S`, missions
//! `0..N`); `--extreme N` missions with a random extreme configuration each
//! (mission `i` draws its configuration from its own stream, so it is the
//! same for any thread count); `--seed S`; `--scorers pos,naps,ums` (default
//! `pos,naps`); `--print-config I` prints the configuration of extreme
//! mission `I` (as TOML, for `naps mission --config`) and exits. The exit code is 0 when no mission panicked, failed or
//! produced a non-finite number, 1 otherwise, 2 for bad options.
#![allow(clippy::unwrap_used)]

use naps_experiment::mission::{Ending, MissionRecord, Trace, fly};
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::{Diagnostics, Scorer};
use naps_scenario::rng::{MissionSeed, Purpose, uniform01};
use naps_scenario::{Config, NiMethod, NiState, Plan, sample_world, survey_length};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

const USAGE: &str = "usage: stress [--missions N] [--extreme N] [--seed S] [--scorers pos,naps,ums] [--print-config I]";

/// Missions slower than this are reported on stderr as they finish.
const SLOW_SECONDS: f64 = 20.0;

/// At most this many examples of each kind of problem are kept.
const KEEP: usize = 5;

struct Options {
    missions: u64,
    extreme: u64,
    seed: u64,
    scorers: Vec<Scorer>,
    print_config: Option<u64>,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o =
        Options { missions: 1000, extreme: 100, seed: 1, scorers: vec![Scorer::Pos, Scorer::Naps], print_config: None };
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        let number = |v: &str| v.parse::<u64>().map_err(|_| format!("{flag} = {v}: not a non-negative integer"));
        match flag.as_str() {
            "--missions" => o.missions = number(value()?)?,
            "--extreme" => o.extreme = number(value()?)?,
            "--seed" => o.seed = number(value()?)?,
            "--print-config" => o.print_config = Some(number(value()?)?),
            "--scorers" => {
                o.scorers = value()?.split(',').map(str::parse).collect::<Result<Vec<Scorer>, String>>()?;
                if o.scorers.is_empty() {
                    return Err("--scorers is empty".into());
                }
            }
            "--help" | "-h" => return Err(String::new()),
            other => return Err(format!("unknown option '{other}'")),
        }
    }
    Ok(o)
}

/// One scorer's counts.
#[derive(Debug, Clone, Default)]
struct ScorerTally {
    flights: u64,
    successes: u64,
    arrived: u64,
    budget: u64,
    extinct: u64,
    /// Extinct missions by what pruned or rejected the last children:
    /// the minimum score, failed updates, non-finite scores, none of these.
    extinct_by: [u64; 4],
    steps: u64,
    max_hypotheses: usize,
    diagnostics: Diagnostics,
}

/// A problem found, with the mission that showed it (kept sorted by mission, so deterministic).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Problem {
    mission: u64,
    what: String,
}

/// Everything counted over a set of missions.
#[derive(Debug, Clone, Default)]
struct Tally {
    missions: u64,
    scorers: Vec<(Scorer, ScorerTally)>,
    rejected_configs: u64,
    panics: u64,
    errors: u64,
    non_finite: u64,
    examples: Vec<Problem>,
    slowest: (f64, u64),
}

impl Tally {
    fn new(scorers: &[Scorer]) -> Self {
        Self { scorers: scorers.iter().map(|&s| (s, ScorerTally::default())).collect(), ..Self::default() }
    }

    fn problem(&mut self, mission: u64, what: String) {
        self.examples.push(Problem { mission, what });
        self.examples.sort();
        self.examples.truncate(3 * KEEP);
    }

    fn record(&mut self, r: &MissionRecord) {
        if let Some((_, t)) = self.scorers.iter_mut().find(|(s, _)| r.scorer == *s) {
            t.flights += 1;
            t.successes += u64::from(r.success);
            match r.ending {
                Ending::Arrived => t.arrived += 1,
                Ending::Budget => t.budget += 1,
                Ending::Extinct => {
                    t.extinct += 1;
                    let d = &r.diagnostics;
                    let cause = if d.min_score_prunes > 0 {
                        0
                    } else if d.update_failures > 0 {
                        1
                    } else if d.non_finite_scores > 0 {
                        2
                    } else {
                        3
                    };
                    t.extinct_by[cause] += 1;
                }
            }
            t.steps += u64::from(r.steps);
            t.max_hypotheses = t.max_hypotheses.max(r.max_hypotheses);
            t.diagnostics.accumulate(&r.diagnostics);
        }
    }

    fn merge(mut self, o: Tally) -> Tally {
        self.missions += o.missions;
        for ((_, a), (_, b)) in self.scorers.iter_mut().zip(&o.scorers) {
            a.flights += b.flights;
            a.successes += b.successes;
            a.arrived += b.arrived;
            a.budget += b.budget;
            a.extinct += b.extinct;
            for (x, y) in a.extinct_by.iter_mut().zip(b.extinct_by) {
                *x += y;
            }
            a.steps += b.steps;
            a.max_hypotheses = a.max_hypotheses.max(b.max_hypotheses);
            a.diagnostics.accumulate(&b.diagnostics);
        }
        self.rejected_configs += o.rejected_configs;
        self.panics += o.panics;
        self.errors += o.errors;
        self.non_finite += o.non_finite;
        for p in o.examples {
            self.problem(p.mission, p.what);
        }
        if o.slowest.0 > self.slowest.0 {
            self.slowest = o.slowest;
        }
        self
    }

    fn clean(&self) -> bool {
        self.panics == 0 && self.errors == 0 && self.non_finite == 0
    }
}

/// The names and values of the record's floating-point numbers.
fn record_numbers(r: &MissionRecord) -> Vec<(&'static str, f64)> {
    vec![
        ("final_distance", r.final_distance),
        ("ml_terms.mahalanobis", r.ml_terms.mahalanobis),
        ("ml_terms.negative", r.ml_terms.negative),
    ]
}

/// The first non-finite number of a trace, or a covariance that is not
/// symmetric with non-negative variances.
fn trace_problem(t: &Trace) -> Option<String> {
    let cov_problem = |what: &str, c: &[f64; 9]| -> Option<String> {
        if let Some(v) = c.iter().find(|v| !v.is_finite()) {
            return Some(format!("{what}: covariance entry {v}"));
        }
        for i in 0..3 {
            if c[4 * i] < 0.0 {
                return Some(format!("{what}: negative variance {}", c[4 * i]));
            }
            for j in 0..i {
                if c[3 * i + j] != c[3 * j + i] {
                    return Some(format!("{what}: asymmetric covariance {c:?}"));
                }
            }
        }
        None
    };
    for s in &t.steps {
        for (what, p) in [("true pose", s.true_pose), ("ML pose", s.ml_pose)] {
            if ![p.x, p.y, p.theta].iter().all(|v| v.is_finite()) {
                return Some(format!("step {}: {what} {p:?}", s.step));
            }
        }
        if let Some(p) = cov_problem(&format!("step {}: ML", s.step), &s.ml_cov) {
            return Some(p);
        }
        for d in &s.detections {
            if ![d.z.range, d.z.bearing, d.world[0], d.world[1]].iter().all(|v| v.is_finite()) {
                return Some(format!("step {}: detection {d:?}", s.step));
            }
        }
    }
    for h in &t.final_hypotheses {
        let p = h.pose;
        let numbers = [p.x, p.y, p.theta, h.score, h.terms.mahalanobis, h.terms.negative];
        if !numbers.iter().all(|v| v.is_finite()) {
            return Some(format!("final hypothesis {}: {numbers:?}", h.rank));
        }
        if let Some(p) = cov_problem(&format!("final hypothesis {}", h.rank), &h.cov) {
            return Some(p);
        }
    }
    None
}

/// Flies mission `seed` of `prep` with every scorer into `tally`; `deep`
/// also records a trace and checks every number in it.
fn fly_all(prep: &Prepared, seed: &MissionSeed, scorers: &[Scorer], deep: bool, label: &str, tally: &mut Tally) {
    let started = Instant::now();
    tally.missions += 1;
    let world = match catch_unwind(AssertUnwindSafe(|| sample_world(&prep.config, seed))) {
        Ok(w) => w,
        Err(_) => {
            tally.panics += 1;
            tally.problem(seed.mission, format!("PANIC in sample_world ({label})"));
            return;
        }
    };
    for &scorer in scorers {
        match catch_unwind(AssertUnwindSafe(|| fly(prep, &world, seed, scorer, deep))) {
            Err(_) => {
                tally.panics += 1;
                tally.problem(seed.mission, format!("PANIC flying {scorer} ({label})"));
            }
            Ok(Err(e)) => {
                tally.errors += 1;
                tally.problem(seed.mission, format!("error flying {scorer}: {e} ({label})"));
            }
            Ok(Ok((record, trace))) => {
                tally.record(&record);
                let bad = record_numbers(&record)
                    .into_iter()
                    .find(|(_, v)| !v.is_finite())
                    .map(|(name, v)| format!("record.{name} = {v}"))
                    .or_else(|| trace.as_ref().and_then(trace_problem));
                if let Some(what) = bad {
                    tally.non_finite += 1;
                    tally.problem(seed.mission, format!("{scorer}: {what} ({label})"));
                }
            }
        }
    }
    let secs = started.elapsed().as_secs_f64();
    if secs > SLOW_SECONDS {
        eprintln!("  slow: mission {} took {secs:.1} s ({label})", seed.mission);
    }
    if secs > tally.slowest.0 {
        tally.slowest = (secs, seed.mission);
    }
}

/// A uniform draw in `[lo, hi)`.
fn between(rng: &mut rand_pcg::Pcg64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * uniform01(rng)
}

/// A log-uniform draw in `[lo, hi)`.
fn log_between(rng: &mut rand_pcg::Pcg64, lo: f64, hi: f64) -> f64 {
    (lo.ln() + (hi.ln() - lo.ln()) * uniform01(rng)).exp()
}

/// `value` with probability `p`, else `otherwise`.
fn sometimes(
    rng: &mut rand_pcg::Pcg64,
    p: f64,
    value: f64,
    otherwise: impl FnOnce(&mut rand_pcg::Pcg64) -> f64,
) -> f64 {
    if uniform01(rng) < p { value } else { otherwise(rng) }
}

/// An integer in `lo..=hi`.
fn int(rng: &mut rand_pcg::Pcg64, lo: usize, hi: usize) -> usize {
    lo + ((hi - lo + 1) as f64 * uniform01(rng)) as usize
}

/// One extreme configuration: every key drawn over (and beyond) its useful
/// range — 1×1 fields, tiny and huge spacing, visibility 0 and 1, zero noise
/// where allowed, H = 1, huge initial σ, half-angles near π, tiny ranges,
/// λ = 0, clutter — but bounded in cost: a small field, at most ~60 survey
/// waypoints and 40 seek steps, at most 12 hypotheses.
fn extreme_config(rng: &mut rand_pcg::Pcg64) -> Config {
    let mut c = Config::baseline();
    let w = &mut c.world;
    w.rows = int(rng, 1, 4);
    w.cols = int(rng, 1, 4);
    w.spacing = log_between(rng, 0.05, 500.0);
    w.offset = sometimes(rng, 0.3, 0.0, uniform01);
    w.feature_sigma_e = sometimes(rng, 0.2, 0.0, |rng| log_between(rng, 1e-4, 20.0));
    w.feature_sigma_n = sometimes(rng, 0.2, 0.0, |rng| log_between(rng, 1e-4, 20.0));
    w.visibility = match int(rng, 0, 3) {
        0 => 0.0,
        1 => 1.0,
        _ => uniform01(rng),
    };
    w.clutter_rate = sometimes(rng, 0.6, 0.0, |rng| log_between(rng, 0.01, 4.0));
    w.target = if uniform01(rng) < 0.3 { Some(int(rng, 0, w.rows * w.cols - 1)) } else { None };
    let r = &mut c.robot;
    r.max_step = log_between(rng, 0.01, 50.0);
    r.max_turn_deg = sometimes(rng, 0.2, 180.0, |rng| log_between(rng, 0.01, 180.0));
    for (i, s) in r.odometry_sigma.iter_mut().enumerate() {
        *s = sometimes(rng, 0.2, 0.0, |rng| log_between(rng, 1e-6, if i == 2 { 30.0 } else { 3.0 }));
    }
    for (i, s) in r.initial_sigma.iter_mut().enumerate() {
        *s = sometimes(rng, 0.15, 0.0, |rng| log_between(rng, 1e-4, if i == 2 { 180.0 } else { 200.0 }));
    }
    r.initial_sigma_scale = sometimes(rng, 0.1, 0.0, |rng| log_between(rng, 0.01, 5.0));
    let s = &mut c.sensor;
    s.range = log_between(rng, 0.01, 200.0);
    s.half_angle_deg = match int(rng, 0, 4) {
        0 => 180.0 - log_between(rng, 1e-9, 1.0),
        1 => log_between(rng, 1e-6, 1.0),
        _ => between(rng, 1.0, 179.0),
    };
    s.sigma_range = log_between(rng, 1e-6, 5.0);
    s.sigma_bearing_deg = log_between(rng, 1e-5, 20.0);
    let e = &mut c.estimator;
    e.max_hypotheses = int(rng, 1, 12);
    e.bhattacharyya_threshold = sometimes(rng, 0.2, 1.0, |rng| log_between(rng, 1e-6, 1.0));
    e.match_weight = sometimes(rng, 0.2, 0.0, |rng| log_between(rng, 0.01, 1000.0));
    e.gate_probability = 1.0 - log_between(rng, 1e-9, 0.99);
    e.min_score = -log_between(rng, 1e-3, 1e9);
    e.count_created_matches = uniform01(rng) < 0.5;
    e.max_assignments = if uniform01(rng) < 0.2 { int(rng, 1, 64) } else { 4096 };
    let n = &mut c.negative_info;
    n.method = match int(rng, 0, 5) {
        0 => NiMethod::Exact,
        1 | 2 => NiMethod::Grid,
        _ => NiMethod::MonteCarlo,
    };
    n.prior_visibility = sometimes(rng, 0.2, 1.0, uniform01);
    n.iir_gain = sometimes(rng, 0.2, 0.0, uniform01);
    n.ellipse_probability = 1.0 - log_between(rng, 1e-9, 0.99);
    n.mc_points = int(rng, 1, 256);
    n.mc_seed = int(rng, 0, 1 << 40) as u64;
    n.exact_tolerance = log_between(rng, 1e-9, 0.1);
    n.grid_cell = log_between(rng, 0.05, 50.0);
    n.grid_confirm_detections = int(rng, 1, 4) as u32;
    n.grid_prior_scans = sometimes(rng, 0.2, 0.0, |rng| log_between(rng, 0.01, 1000.0));
    n.min_miss_probability = log_between(rng, 1e-15, 0.9);
    n.evaluate_on = if uniform01(rng) < 0.5 { NiState::Posterior } else { NiState::Prior };
    let m = &mut c.mission;
    m.plan = Plan::ALL[int(rng, 0, 2)];
    m.survey_overshoot = sometimes(rng, 0.2, 0.0, |rng| between(rng, 0.0, 4.0));
    m.seek_max_step = log_between(rng, 0.01, 50.0);
    m.seek_max_steps = int(rng, 0, 40);
    m.arrive_radius = log_between(rng, 1e-4, 20.0);
    m.success_radius = log_between(rng, 1e-4, 20.0);
    // Cost: the children of a step grow with the hypotheses times the joint
    // assignments (up to `estimator.max_assignments` each), and every child's NI
    // term costs a quadrature (exact) or a point set per feature. A footprint
    // that sees the whole field, or the exact method, gets a small tree.
    let d = c.world.spacing;
    let wide = c.sensor.half_angle_deg > 90.0 || c.sensor.range > 2.0 * d * (c.world.rows.max(c.world.cols) as f64);
    if wide || c.negative_info.method == NiMethod::Exact {
        c.estimator.max_hypotheses = c.estimator.max_hypotheses.min(3);
        c.world.cols = c.world.cols.min((6 / c.world.rows).max(1));
        c.world.target = c.world.target.filter(|&t| t < c.world.rows * c.world.cols);
        c.world.clutter_rate = c.world.clutter_rate.min(0.5);
    }
    // The exact quadrature's cost grows with the spread of the Gaussians, the
    // grid's with the cells under each feature's ellipse.
    let spread = [c.world.feature_sigma_e, c.world.feature_sigma_n, c.robot.initial_sigma[0], c.robot.initial_sigma[1]]
        .iter()
        .fold(0.0f64, |a, &b| a.max(b))
        .max(c.robot.initial_sigma_scale * c.robot.initial_sigma[0].max(c.robot.initial_sigma[1]));
    match c.negative_info.method {
        NiMethod::Exact => {
            c.sensor.half_angle_deg = c.sensor.half_angle_deg.min(60.0);
            c.robot.initial_sigma_scale = c.robot.initial_sigma_scale.min(1.0);
            for s in &mut c.robot.initial_sigma[..2] {
                *s = s.min(20.0);
            }
        }
        NiMethod::Grid => {
            c.negative_info.grid_cell = c.negative_info.grid_cell.max(spread / 5.0);
            c.negative_info.ellipse_probability = c.negative_info.ellipse_probability.min(0.9999);
        }
        NiMethod::MonteCarlo => {}
    }
    // The survey: between 1 and 60 waypoints, or a spacing beyond the whole path.
    let length = survey_length(&c);
    c.mission.waypoint_spacing = (length / between(rng, 1.0, 60.0)).max(1e-3);
    if uniform01(rng) < 0.1 {
        c.mission.waypoint_spacing = (length * between(rng, 1.0, 10.0)).min(1e6);
    }
    c
}

/// The configuration of extreme mission `i`: drawn from its own stream
/// until it validates (the number of redraws is counted).
fn extreme_prepared(seed: u64, i: u64, tally: &mut Tally) -> Option<(Prepared, String)> {
    let mut rng = MissionSeed { master: seed, mission: i }.substream(Purpose::Branching, 0x5_7E55);
    for _ in 0..100 {
        let config = extreme_config(&mut rng);
        match Prepared::new(config.clone()) {
            Ok(p) => {
                let label =
                    format!("extreme config {}: see it with --seed {seed} --print-config {i}", config.fingerprint());
                return Some((p, label));
            }
            Err(_) => tally.rejected_configs += 1,
        }
    }
    tally.problem(i, "no valid extreme configuration in 100 draws".into());
    tally.errors += 1;
    None
}

/// Missions in flight and when they started, for the watchdog.
type InFlight = Mutex<BTreeMap<u64, Instant>>;

/// Reports, every few seconds, the missions that have been flying longer than [`SLOW_SECONDS`].
fn watchdog(name: &'static str, in_flight: &InFlight, finished: &AtomicBool) {
    let mut reported = std::collections::BTreeSet::new();
    while !finished.load(Ordering::Relaxed) {
        std::thread::sleep(std::time::Duration::from_millis(500));
        let Ok(map) = in_flight.lock() else { return };
        for (&i, t) in map.iter() {
            if t.elapsed().as_secs_f64() > SLOW_SECONDS && reported.insert(i) {
                eprintln!("  {name}: mission {i} has been flying for more than {SLOW_SECONDS} s");
            }
        }
    }
}

fn run_set(name: &'static str, count: u64, o: &Options, fly_one: &(dyn Fn(u64, &mut Tally) + Sync)) -> (Tally, f64) {
    let started = Instant::now();
    let step = (count / 20).max(1);
    let in_flight: InFlight = Mutex::new(BTreeMap::new());
    let finished = AtomicBool::new(false);
    let tally = std::thread::scope(|scope| {
        scope.spawn(|| watchdog(name, &in_flight, &finished));
        // In twenty chunks, each flown in parallel, with a running total
        // after each: a long run that has to be stopped still says something.
        let mut tally = Tally::new(&o.scorers);
        let mut first = 0;
        while first < count {
            let last = (first + step).min(count);
            let chunk = run_missions(first..last, o, fly_one, &in_flight);
            tally = tally.merge(chunk);
            eprintln!(
                "  {name}: {last}/{count} missions, {:.0} s; so far panics {}, errors {}, non-finite {}, extinct {}",
                started.elapsed().as_secs_f64(),
                tally.panics,
                tally.errors,
                tally.non_finite,
                tally.scorers.iter().map(|(_, t)| t.extinct).sum::<u64>()
            );
            first = last;
        }
        finished.store(true, Ordering::Relaxed);
        tally
    });
    (tally, started.elapsed().as_secs_f64())
}

fn run_missions(
    range: std::ops::Range<u64>,
    o: &Options,
    fly_one: &(dyn Fn(u64, &mut Tally) + Sync),
    in_flight: &InFlight,
) -> Tally {
    range
        .into_par_iter()
        .fold(
            || Tally::new(&o.scorers),
            |mut t, i| {
                if let Ok(mut m) = in_flight.lock() {
                    m.insert(i, Instant::now());
                }
                fly_one(i, &mut t);
                if let Ok(mut m) = in_flight.lock() {
                    m.remove(&i);
                }
                t
            },
        )
        .reduce(|| Tally::new(&o.scorers), Tally::merge)
}

fn report(name: &str, t: &Tally, wall: f64) {
    println!(
        "== {name}: {} missions in {wall:.1} s ({:.1} missions/s)",
        t.missions,
        t.missions as f64 / wall.max(1e-9)
    );
    if t.rejected_configs > 0 {
        println!("   configurations redrawn because they failed validation: {}", t.rejected_configs);
    }
    println!(
        "   panics {}, errors {}, non-finite numbers {} (slowest mission {} took {:.2} s)",
        t.panics, t.errors, t.non_finite, t.slowest.1, t.slowest.0
    );
    for (s, st) in &t.scorers {
        println!(
            "   {:<5} flights {}, successes {} ({:.1}%), endings arrived {} / budget {} / extinct {}, mean steps {:.1}, max hypotheses {}",
            s.name(),
            st.flights,
            st.successes,
            100.0 * st.successes as f64 / (st.flights.max(1)) as f64,
            st.arrived,
            st.budget,
            st.extinct,
            st.steps as f64 / (st.flights.max(1)) as f64,
            st.max_hypotheses
        );
        if st.extinct > 0 {
            let [score, update, non_finite, other] = st.extinct_by;
            println!(
                "         extinct missions that had: min-score prunes {score}, else update failures {update}, \
                 else non-finite scores {non_finite}, else none of these {other}"
            );
        }
        let entries: Vec<String> = st.diagnostics.entries().iter().map(|(k, v)| format!("{k} {v}")).collect();
        println!("         diagnostics: {}", entries.join(", "));
    }
    for p in &t.examples {
        println!("   mission {}: {}", p.mission, p.what);
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let o = match parse(&args) {
        Ok(o) => o,
        Err(e) => {
            if !e.is_empty() {
                eprintln!("error: {e}");
            }
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    if let Some(i) = o.print_config {
        let mut tally = Tally::new(&o.scorers);
        return match extreme_prepared(o.seed, i, &mut tally) {
            Some((prep, _)) => {
                print!("{}", prep.config.to_toml_string());
                ExitCode::SUCCESS
            }
            None => ExitCode::from(1),
        };
    }
    // Panics are caught and counted per mission; keep their messages short.
    std::panic::set_hook(Box::new(|info| eprintln!("panic: {info}")));
    let scorers: Vec<&str> = o.scorers.iter().map(Scorer::name).collect();
    println!(
        "stress: seed {}, scorers {}, {} baseline missions, {} extreme missions, {} threads",
        o.seed,
        scorers.join(","),
        o.missions,
        o.extreme,
        rayon::current_num_threads()
    );
    let started = Instant::now();
    let baseline = match Prepared::new(Config::baseline()) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: the baseline does not prepare: {e}");
            return ExitCode::from(1);
        }
    };
    let (base_tally, base_wall) = run_set("baseline", o.missions, &o, &|i, t| {
        fly_all(&baseline, &MissionSeed { master: o.seed, mission: i }, &o.scorers, false, "baseline", t);
    });
    report("baseline (random seeds)", &base_tally, base_wall);
    let (ext_tally, ext_wall) = run_set("extreme", o.extreme, &o, &|i, t| {
        if let Some((prep, label)) = extreme_prepared(o.seed, i, t) {
            fly_all(&prep, &MissionSeed { master: o.seed, mission: i }, &o.scorers, true, &label, t);
        }
    });
    report("extreme configurations", &ext_tally, ext_wall);
    let clean = base_tally.clean() && ext_tally.clean();
    println!(
        "total wall time {:.1} s; {}",
        started.elapsed().as_secs_f64(),
        if clean { "no panic, no error, every number finite" } else { "PROBLEMS FOUND" }
    );
    if clean { ExitCode::SUCCESS } else { ExitCode::from(1) }
}
