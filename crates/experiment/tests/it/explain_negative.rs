//! `HypothesisTree::explain_negative` at the crate boundary, on real
//! missions: the per-feature terms it recomputes after a step add up to the
//! `C_neg,t` the tree summed during the step, for every live hypothesis at
//! every step, under the per-scan methods the baseline can fly (exact and
//! Monte Carlo), NAPS and UMS; and it refuses, with the reason, what it
//! cannot explain (POS, the grid method, `evaluate_on = prior`).
#![allow(clippy::unwrap_used)]

use naps_experiment::mission::Flight;
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::{ExplainError, Scorer};
use naps_scenario::rng::MissionSeed;
use naps_scenario::{Config, sample_world};

fn prepared(overrides: &[(&str, toml::Value)]) -> Prepared {
    let mut config = Config::baseline();
    for (key, value) in overrides {
        config = config.with_override(key, value.clone()).unwrap();
    }
    Prepared::new(config).unwrap()
}

/// What one mission's explanations showed.
#[derive(Default)]
struct Seen {
    /// Hypothesis-steps explained.
    explained: usize,
    /// Of them, with at least one term (a nonzero `C_neg,t`).
    with_terms: usize,
    /// Terms with `0 < v̂·P_f < 1` strictly inside (a fractional miss).
    fractional: usize,
    /// Largest |Σ terms − last().negative|.
    worst: f64,
}

/// Flies `seed` with `scorer` under `prep`; at every step, every live
/// hypothesis' explained terms against its `last().negative`.
fn explain_mission(prep: &Prepared, seed: &MissionSeed, scorer: Scorer) -> Seen {
    let world = sample_world(&prep.config, seed);
    let mut flight = Flight::new(prep, &world, seed, scorer).unwrap();
    let mut seen = Seen::default();
    while let Some(step) = flight.step().unwrap() {
        let tree = flight.tree().unwrap();
        for (i, h) in tree.hypotheses().iter().enumerate() {
            let terms = tree.explain_negative(i, &step.scan).unwrap();
            let sum: f64 = terms.iter().map(|t| t.term).sum();
            let err = (sum - h.last().negative).abs();
            assert!(
                err <= 1e-12,
                "{scorer}, mission {}, step {}, hypothesis {i}: Σ terms {sum} vs C_neg {} ({} terms)",
                seed.mission,
                step.step,
                h.last().negative,
                terms.len()
            );
            seen.worst = seen.worst.max(err);
            seen.explained += 1;
            seen.with_terms += usize::from(!terms.is_empty());
            for t in &terms {
                assert!(t.p_f > 0.0 && t.p_f <= 1.0 && t.term <= 0.0, "{t:?}");
                assert!((0.0..=1.0).contains(&t.visibility), "{t:?}");
                let vp = t.visibility * t.p_f;
                seen.fractional += usize::from(vp > 1e-3 && vp < 0.999);
            }
            // An unmatched feature the step lowered: its v̂ now is (1 − a)·v̂ before.
            for t in terms.iter().filter(|t| t.in_view) {
                let now = h.features()[t.feature].visibility;
                assert!((now - 0.9 * t.visibility).abs() <= 1e-15, "{t:?}: v̂ now {now}");
            }
        }
        // Out of range: the reason, not a panic.
        let live = tree.hypotheses().len();
        assert_eq!(tree.explain_negative(live, &step.scan), Err(ExplainError::NoSuchHypothesis { index: live, live }));
    }
    seen
}

/// The sum equals `C_neg,t` to 1e-12 for Monte Carlo (the baseline) and the
/// exact quadrature, NAPS and UMS, over whole baseline missions (two
/// missions for Monte Carlo, one for the slower exact method; every step,
/// every live hypothesis); the missions exercise it (hypothesis-steps with
/// terms, fractional misses). Measured: worst |Δ| 2·10⁻¹⁵ (Monte Carlo),
/// 7·10⁻¹³ (exact: its adaptive quadrature meets a state that differs from
/// the tree's posterior view by rounding).
#[test]
fn explained_terms_add_up_to_the_trees_negative_information() {
    for (method, missions) in [("monte_carlo", 2), ("exact", 1)] {
        let prep = prepared(&[("negative_info.method", toml::Value::String(method.into()))]);
        for scorer in [Scorer::Naps, Scorer::Ums] {
            let mut total = Seen::default();
            for mission in 0..missions {
                let seed = MissionSeed { master: 1, mission };
                let seen = explain_mission(&prep, &seed, scorer);
                total.explained += seen.explained;
                total.with_terms += seen.with_terms;
                total.fractional += seen.fractional;
                total.worst = total.worst.max(seen.worst);
            }
            eprintln!(
                "{method}, {scorer}: {} hypothesis-steps, {} with terms, {} fractional, worst |Δ| {:e}",
                total.explained, total.with_terms, total.fractional, total.worst
            );
            assert!(total.explained > 500, "{method}, {scorer}: {} hypothesis-steps", total.explained);
            assert!(total.with_terms > 100, "{method}, {scorer}: {} with terms", total.with_terms);
            assert!(total.fractional > 10, "{method}, {scorer}: {} fractional", total.fractional);
        }
    }
}

/// What it cannot explain, it names: POS, the grid method, the prior state.
#[test]
fn what_cannot_be_explained_is_named() {
    let seed = MissionSeed { master: 1, mission: 0 };
    type Overrides<'a> = &'a [(&'a str, toml::Value)];
    let cases: [(Overrides, Scorer, ExplainError); 3] = [
        (&[], Scorer::Pos, ExplainError::NoNegativeInformation { scorer: Scorer::Pos }),
        (&[("negative_info.method", toml::Value::String("grid".into()))], Scorer::Naps, ExplainError::GridMethod),
        (&[("negative_info.evaluate_on", toml::Value::String("prior".into()))], Scorer::Naps, ExplainError::PriorState),
    ];
    for (overrides, scorer, want) in cases {
        let prep = prepared(overrides);
        let world = sample_world(&prep.config, &seed);
        let mut flight = Flight::new(&prep, &world, &seed, scorer).unwrap();
        let step = flight.step().unwrap().unwrap();
        let got = flight.tree().unwrap().explain_negative(0, &step.scan);
        assert_eq!(got, Err(want.clone()), "{overrides:?}");
        assert!(!want.to_string().is_empty());
    }
    // Before any step there is nothing to explain.
    let prep = prepared(&[]);
    let world = sample_world(&prep.config, &seed);
    let flight = Flight::new(&prep, &world, &seed, Scorer::Naps).unwrap();
    let scan = naps_hypotheses::Scan::default();
    assert_eq!(flight.tree().unwrap().explain_negative(0, &scan), Err(ExplainError::NoStep));
}
