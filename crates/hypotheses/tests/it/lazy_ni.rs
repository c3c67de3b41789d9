//! The lazy negative information must not change the answer: a tree that
//! computes a child's NI term only when the child can survive the pruning
//! (`src/tree/lazy.rs`) gives the very tree of one that computes every
//! child's term first — the same hypotheses in the same order, the same
//! scores to the last bit, the same step reports and counters — over many
//! random missions with fixed seeds, under NAPS, UMS and POS, for the exact,
//! Monte Carlo, grid and a misbehaving custom method, the IIR and two-state
//! visibility, prior and posterior evaluation, swept footprints with one miss
//! factor per measurement or per sweep, created features in or out of `C_neg`,
//! both new-feature rules, small caps and minimum scores the children straddle.
#![allow(clippy::unwrap_used)]

use crate::common;
use common::{diag3, iso, noise};
use naps_geometry::{Footprint, Gaussian2, Pose2, RangeBearing, Sector, Vec2};
use naps_hypotheses::{
    Children, GridSettings, HypothesisTree, NewFeatureRule, NiFactors, NiFeatures, NiMethod, NiState, Scan, Scorer,
    StepReport, TreeConfig, TreeError, Unmatched,
};
use naps_negative_info::exact::Exact;
use naps_negative_info::monte_carlo::MonteCarlo;
use naps_negative_info::{FootprintProbability, TwoStateVisibility};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// SplitMix64: the test's own fixed-seed generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.unit().max(1e-300), self.unit());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
    fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[(self.next() % xs.len() as u64) as usize]
    }
}

/// Delegates to a method, counts its calls, and (when `wild`) answers some
/// of them with values no probability has (NaN, ∞, negative, above 1):
/// the tree must clamp them the same way whenever it asks.
#[derive(Debug)]
struct Probe {
    inner: MonteCarlo,
    wild: bool,
    calls: AtomicUsize,
}

impl FootprintProbability for Probe {
    fn probability(&self, g: &Gaussian2, sector: &Sector) -> f64 {
        // Per-sweep factors ask for each sweep's sector.
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.wild(g, self.inner.probability(g, sector))
    }
    fn swept_probability(&self, g: &Gaussian2, footprint: &Footprint) -> f64 {
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.wild(g, self.inner.swept_probability(g, footprint))
    }
    fn negligible_beyond(&self) -> Option<f64> {
        if self.wild { None } else { self.inner.negligible_beyond() }
    }
    fn name(&self) -> &str {
        "probe"
    }
}

impl Probe {
    fn wild(&self, g: &Gaussian2, p: f64) -> f64 {
        if !self.wild {
            return p;
        }
        // A function of the input only, as the tree assumes of any method.
        match (g.mean[0].to_bits() ^ g.mean[1].to_bits()) % 7 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => -0.5,
            3 => 1.5 * p + 0.2,
            _ => p,
        }
    }
}

/// The grid heuristic over the missions' field (features at x in [2, 30], |y| ≤ 6).
fn grid() -> NiMethod {
    NiMethod::Grid(GridSettings {
        cell: 0.5,
        confirm_detections: 1,
        prior_scans: 10.0,
        min: Vec2::new(-40.0, -40.0),
        max: Vec2::new(60.0, 40.0),
    })
}

/// One random configuration; `probe` the custom method when drawn; with
/// `grid`, always the grid method (which must stay eager: its term can be
/// positive, so no lower bound of the per-scan kind holds for it).
fn random_config(rng: &mut Rng, probe: &Arc<Probe>, grid_only: bool) -> TreeConfig {
    // POS too: it ranks without C_neg, so nothing may be deferred for it.
    let scorer = rng.pick(&[Scorer::Naps, Scorer::Ums, Scorer::Naps, Scorer::Ums, Scorer::Pos]);
    let draw = rng.next() % 5;
    let method = match draw {
        _ if grid_only => grid(),
        0 => NiMethod::exact(Exact::new(1e-9).unwrap()),
        1 => NiMethod::PerScan(probe.clone()),
        2 => grid(),
        _ => NiMethod::monte_carlo(MonteCarlo::new(128, 20110509, 0.95).unwrap()),
    };
    let mut c = common::config(scorer, method, noise());
    c.sector = Sector::new(rng.range(8.0, 20.0), rng.range(0.2, 0.8)).unwrap();
    c.max_hypotheses = rng.pick(&[1, 2, 3, 5, 8, 30]);
    c.min_score = rng.pick(&[-1e4, f64::NEG_INFINITY, -40.0, -15.0, -5.0, 0.0, 10.0]);
    c.bhattacharyya_threshold = rng.pick(&[0.729, 0.3, 0.95, 1.0]);
    c.match_weight = rng.pick(&[12.0, 3.0, 0.5]);
    c.children = rng.pick(&[Children::All, Children::All, Children::Best(3)]);
    c.unmatched = rng.pick(&[Unmatched::NewFeature, Unmatched::NewFeature, Unmatched::Clutter]);
    let ni = &mut c.negative_info;
    ni.evaluate_on = rng.pick(&[NiState::Posterior, NiState::Prior]);
    ni.min_miss_probability = rng.pick(&[1e-9, 1e-3, 0.05, 0.5, 1.0, 0.0]);
    ni.prior_visibility = rng.pick(&[0.9, 0.5, 1.0]);
    if rng.next().is_multiple_of(3) {
        ni.two_state = Some(TwoStateVisibility::new(0.9, rng.range(0.1, 0.8), 0.7).unwrap());
    }
    ni.factors = rng.pick(&[NiFactors::PerMeasurement, NiFactors::PerSweep]);
    ni.features = rng.pick(&[NiFeatures::All, NiFeatures::All, NiFeatures::APriori]);
    c.new_feature = rng.pick(&[NewFeatureRule::Always, NewFeatureRule::IfIncompatible]);
    c
}

/// What one step gave (or the error), and the whole tree after it, to the bit.
fn snapshot(tree: &HypothesisTree, report: &Result<StepReport, TreeError>) -> String {
    let mut out = format!("{report:?}\n{:?}\n", tree.diagnostics());
    for h in tree.hypotheses() {
        let hist: Vec<String> = h.history().map(|r| format!("{}:{:?}", r.step, r.associations)).collect();
        let bits = |xs: &[f64]| xs.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let (t, l) = (h.total(), h.last());
        out += &format!(
            "{} {:?} {:?} {:?} {:?} {:?} {}\n",
            h.rank_score().to_bits(),
            bits(&[t.mahalanobis, t.negative, l.mahalanobis, l.negative]),
            (t.matches, l.matches),
            h.features(),
            bits(h.state().mean()),
            bits(h.robot_cov().as_slice()),
            hist.join(","),
        );
    }
    out
}

/// Flies one random mission with both trees; returns the swept-probability calls (lazy, eager).
fn mission(seed: u64, grid_only: bool) -> (usize, usize) {
    let mut rng = Rng(seed);
    let probe = Arc::new(Probe {
        inner: MonteCarlo::new(128, 20110509, 0.95).unwrap(),
        wild: rng.next().is_multiple_of(2),
        calls: AtomicUsize::new(0),
    });
    let config = random_config(&mut rng, &probe, grid_only);
    // A field of features ahead; the map holds most of them, a little off.
    let n = 4 + (rng.next() % 10) as usize;
    let truth: Vec<Vec2> = (0..n).map(|_| Vec2::new(rng.range(2.0, 30.0), rng.range(-6.0, 6.0))).collect();
    let mut map = Vec::new();
    for t in &truth {
        if rng.unit() < 0.85 {
            map.push(iso(t[0] + 0.1 * rng.normal(), t[1] + 0.1 * rng.normal(), rng.range(0.05, 0.4)));
        }
    }
    let p0 = diag3(rng.range(0.05, 1.0), rng.range(0.05, 1.0), rng.range(0.01, 0.1));
    let make = || HypothesisTree::new(config.clone(), Pose2::identity(), &p0, &map).unwrap();
    let mut lazy = make();
    let mut eager = make().eager_negative_information();
    let q = diag3(0.05, 0.05, 0.01);
    let sweeps = 1 + (rng.next() % 3) as usize;
    let mut robot = Pose2::identity();
    let (mut lazy_calls, mut eager_calls) = (0, 0);
    for step in 0..12 {
        let u = Pose2::new(rng.range(0.3, 1.2), 0.0, rng.range(-0.05, 0.05));
        robot = robot.compose(&u);
        let footprint = Footprint::along_step(config.sector, u.x, sweeps);
        // Detections of the true features in the sector (some missed), and clutter.
        let mut zs = Vec::new();
        for t in &truth {
            let rel = robot.to_local(t);
            let (r, b) = (rel.norm(), rel[1].atan2(rel[0]));
            if r < config.sector.range() && b.abs() < config.sector.half_angle() && rng.unit() < 0.8 {
                zs.push(RangeBearing::new(r + 0.03 * rng.normal(), b + 0.002 * rng.normal()));
            }
        }
        if rng.unit() < 0.2 {
            zs.push(RangeBearing::new(rng.range(1.0, config.sector.range()), rng.range(-0.2, 0.2)));
        }
        zs.truncate(4);
        let scan = if sweeps > 1 {
            let last = vec![sweeps - 1; zs.len()];
            Scan::swept(zs, footprint, last)
        } else {
            Scan::new(zs)
        };
        let before = probe.calls.load(Ordering::Relaxed);
        let a = lazy.step(&u, &q, &scan);
        let mid = probe.calls.load(Ordering::Relaxed);
        let b = eager.step(&u, &q, &scan);
        lazy_calls += mid - before;
        eager_calls += probe.calls.load(Ordering::Relaxed) - mid;
        assert_eq!(snapshot(&lazy, &a), snapshot(&eager, &b), "seed {seed}, step {step}, {config:?}");
    }
    (lazy_calls, eager_calls)
}

#[test]
fn lazy_negative_information_gives_the_eager_tree() {
    let (mut lazy, mut eager) = (0, 0);
    for seed in 0..300u64 {
        let (l, e) = mission(0x1A2_7000 + seed, false);
        assert!(l <= e, "seed {seed}: the lazy tree asked the method more often ({l} > {e})");
        lazy += l;
        eager += e;
    }
    // Not vacuous: the lazy tree did skip some children's terms.
    assert!(lazy < eager, "no NI term was skipped ({lazy} of {eager} calls)");
}

#[test]
fn the_grid_method_stays_eager_and_gives_the_same_tree() {
    // The mutation that let the grid method be lazy (`src/tree/lazy.rs`:
    // `PerScan(_) | Grid(_)`) survived every test of the crate; a positive
    // grid term above the per-scan "upper bound" reorders the children.
    for seed in 0..150u64 {
        let (l, e) = mission(0x1A2_7000 + seed, true);
        assert_eq!((l, e), (0, 0), "seed {seed}: the grid method asks no per-scan probability");
    }
}
