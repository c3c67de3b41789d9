//! The trace → page-data logic, on real missions (mission 0 of seed 1 on the
//! baseline, flown once per estimator and shared by the tests), and the
//! page's assembly.
#![allow(clippy::unwrap_used, clippy::panic)]

use super::page::{CSS, SCRIPT, SLOTS, TEMPLATE, escape_json_for_script, html};
use super::*;
use naps_experiment::Estimator;
use naps_experiment::mission::{Trace, fly_live};
use naps_experiment::tree_config::Prepared;
use naps_scenario::rng::MissionSeed;
use naps_scenario::sample_world;
use std::sync::OnceLock;

const SEED: MissionSeed = MissionSeed { master: 1, mission: 0 };

fn prepared() -> &'static Prepared {
    static PREP: OnceLock<Prepared> = OnceLock::new();
    PREP.get_or_init(|| Prepared::new(Config::baseline()).unwrap())
}

/// The live trace of `estimator` on the shared mission (flown once).
fn live(estimator: Estimator) -> &'static LiveTrace {
    static CACHE: OnceLock<Vec<(Estimator, LiveTrace)>> = OnceLock::new();
    let all = CACHE.get_or_init(|| {
        let prep = prepared();
        let world = sample_world(&prep.config, &SEED);
        [Estimator::Naps, Estimator::Pos, Estimator::Ums, Estimator::Nn, Estimator::Pf]
            .into_iter()
            .map(|e| (e, fly_live(prep, &world, &SEED, e).unwrap().1))
            .collect()
    });
    &all.iter().find(|(e, _)| *e == estimator).unwrap().1
}

fn data(estimator: Estimator, options: ReplayOptions) -> ReplayData {
    ReplayData::simulated(live(estimator), &prepared().config, (SEED.master, SEED.mission), "t", options).unwrap()
}

/// The trace of a replay is the trace `fly` writes, to the value.
#[test]
fn the_live_trace_is_the_plain_trace() {
    let prep = prepared();
    let world = sample_world(&prep.config, &SEED);
    for e in [Estimator::Naps, Estimator::Nn, Estimator::Pf] {
        let (_, plain) = naps_experiment::mission::fly(prep, &world, &SEED, e, true).unwrap();
        let plain: Trace = plain.unwrap();
        assert_eq!(live(e).trace, plain, "{e}");
        assert_eq!(live(e).live.len(), plain.steps.len(), "{e}");
    }
}

/// Per step: the tree draws every live hypothesis (as many as the trace
/// counts), ranked 0, 1, …; the ML is the trace's ML; a parent is a rank of
/// the step before; a single filter and a particle filter draw one estimate
/// and count what is alive.
#[test]
fn counts_ranks_and_parents_follow_the_trace() {
    for e in [Estimator::Naps, Estimator::Pos, Estimator::Nn, Estimator::Pf] {
        let d = data(e, ReplayOptions::default());
        let trace = &live(e).trace;
        assert_eq!(d.steps.len(), trace.steps.len());
        for (k, (s, t)) in d.steps.iter().zip(&trace.steps).enumerate() {
            assert_eq!(s.step, t.step);
            assert_eq!(s.alive, t.hypotheses, "{e}, step {}", t.step);
            match d.kind {
                EstimatorKind::Tree => assert_eq!(s.hyps.len(), t.hypotheses, "{e}, step {}", t.step),
                EstimatorKind::Single | EstimatorKind::Particles => assert_eq!(s.hyps.len(), 1),
            }
            for (i, h) in s.hyps.iter().enumerate() {
                assert_eq!(h.rank, i);
                assert_eq!(h.assoc.len(), s.detections.len(), "{e}, step {}", t.step);
                if d.kind == EstimatorKind::Tree {
                    let before = if k == 0 { 1 } else { d.steps[k - 1].hyps.len() };
                    assert!(h.parent.is_some_and(|p| p < before), "{e}, step {}: parent {:?}", t.step, h.parent);
                }
            }
            let ml = &s.hyps[0].pose;
            assert!((ml[0] - t.ml_pose.x).abs() <= 5e-4 && (ml[1] - t.ml_pose.y).abs() <= 5e-4, "{e}");
            assert_eq!(s.detections.len(), t.detections.len());
            assert!(s.sweeps.len() == prepared().config.sensor.sweeps, "{e}: {} sweeps", s.sweeps.len());
        }
        assert_eq!(d.kind == EstimatorKind::Tree, e.scorer().is_some());
    }
}

/// A parent link is the real one: the child's score terms are its parent's
/// cumulative terms plus its own step's.
#[test]
fn a_child_carries_its_parents_totals() {
    let d = data(Estimator::Naps, ReplayOptions::default());
    let mut checked = 0;
    for k in 1..d.steps.len() {
        for h in &d.steps[k].hyps {
            let p = &d.steps[k - 1].hyps[h.parent.unwrap()];
            assert_eq!(h.total.1, p.total.1 + h.last.1, "step {}: N_f", d.steps[k].step);
            assert!((h.total.0 - (p.total.0 + h.last.0)).abs() < 1e-3, "step {}: D", d.steps[k].step);
            assert!((h.total.2 - (p.total.2 + h.last.2)).abs() < 1e-3, "step {}: C_neg", d.steps[k].step);
            checked += 1;
        }
    }
    assert!(checked > 500, "{checked}");
}

/// The true hypothesis is marked once while it lives, at the trace's rank,
/// and the step it was lost at is the first without it.
#[test]
fn the_true_hypothesis_and_the_step_it_was_lost() {
    for e in [Estimator::Naps, Estimator::Pos, Estimator::Nn, Estimator::Pf] {
        let d = data(e, ReplayOptions::default());
        let trace = &live(e).trace;
        let first_lost = trace.steps.iter().position(|t| t.true_rank.is_none());
        assert_eq!(d.true_lost_step, first_lost.map(|i| trace.steps[i].step), "{e}");
        for (s, t) in d.steps.iter().zip(&trace.steps) {
            assert_eq!(s.true_rank, t.true_rank);
            let marked: Vec<usize> = s.hyps.iter().filter(|h| h.is_true).map(|h| h.rank).collect();
            match (d.kind, t.true_rank) {
                (EstimatorKind::Tree, Some(r)) => assert_eq!(marked, vec![r], "{e}, step {}", t.step),
                (_, Some(0)) => assert_eq!(marked, vec![0], "{e}, step {}", t.step),
                _ => assert!(marked.is_empty(), "{e}, step {}: {marked:?}", t.step),
            }
        }
        // Once lost, never back: a history cannot be regained.
        if let Some(i) = first_lost {
            assert!(trace.steps[i..].iter().all(|t| t.true_rank.is_none()), "{e}");
        }
    }
    // The mission chosen loses it under NAPS (else the test above proves less).
    assert!(data(Estimator::Naps, ReplayOptions::default()).true_lost_step.is_some());
}

/// The page says why the tree lost the true history (the newcomer trial:
/// "lost at step 25", no reason): at that step, by one of the tree's rules,
/// with the numbers; a single filter or particle filter has no such rule.
#[test]
fn the_replay_says_why_the_true_history_was_lost() {
    for e in [Estimator::Naps, Estimator::Pos, Estimator::Ums, Estimator::Nn, Estimator::Pf] {
        let d = data(e, ReplayOptions::default());
        match (d.kind, d.true_lost_step) {
            (EstimatorKind::Tree, Some(step)) => {
                let why = d.true_lost_why.as_ref().unwrap_or_else(|| panic!("{e}: lost at {step}, no reason"));
                assert_eq!(why.step, step, "{e}");
                assert!(why.detail.len() > 20, "{e}: {why:?}");
                let json = serde_json::to_value(why).unwrap();
                let by = json["by"].as_str().unwrap();
                let kinds = ["gated", "assignment_cap", "min_score", "bhattacharyya", "hypothesis_cap", "pruning"];
                assert!(kinds.contains(&by), "{e}: {by}");
                println!("{e}: lost at step {step}: {by}: {}", why.detail);
            }
            _ => assert!(d.true_lost_why.is_none(), "{e}: {:?}", d.true_lost_why),
        }
    }
}

/// NAPS: every hypothesis has its terms, they add up to its C_neg of the
/// step (to the rounding of the data); POS: none, and the page is told why.
#[test]
fn evidence_adds_up_and_its_absence_is_explained() {
    let d = data(Estimator::Naps, ReplayOptions::default());
    assert_eq!(d.evidence_unavailable, None);
    let mut terms = 0;
    for s in &d.steps {
        for h in &s.hyps {
            let ev = h.evidence.as_ref().unwrap();
            let sum: f64 = ev.iter().map(|r| r.3).sum();
            // Rounding only: C_neg to 10⁻⁴, each term to 10⁻⁵.
            assert!(
                (sum - h.last.2).abs() <= 5e-5 + 5e-6 * ev.len() as f64 + 1e-12,
                "step {}: {sum} vs {}",
                s.step,
                h.last.2
            );
            for r in ev {
                // Its estimate is in the data (or it is still the a-priori one).
                assert!(h.features.iter().any(|f| f.0 == r.0) || r.0 < d.world.prior.len(), "feature {}", r.0);
                assert!(r.1 > 0.0 && r.1 <= 1.0 && r.3 <= 0.0);
            }
            terms += ev.len();
        }
    }
    assert!(terms > 100, "{terms}");
    let pos = data(Estimator::Pos, ReplayOptions::default());
    assert!(pos.steps.iter().flat_map(|s| &s.hyps).all(|h| h.evidence.is_none()));
    assert!(pos.evidence_unavailable.as_deref().unwrap().contains("pos"), "{:?}", pos.evidence_unavailable);
    let nn = data(Estimator::Nn, ReplayOptions::default());
    assert!(nn.evidence_unavailable.as_deref().unwrap().starts_with("nn:"), "{:?}", nn.evidence_unavailable);
}

/// Within the map budget every map is whole; past it the ML keeps its whole
/// map and the others the features they used; an a-priori estimate still
/// equal to the a-priori Gaussian is left out either way.
#[test]
fn maps_follow_the_budget() {
    let l = live(Estimator::Naps);
    let all = data(Estimator::Naps, ReplayOptions { map_budget: usize::MAX });
    let some = data(Estimator::Naps, ReplayOptions { map_budget: 0 });
    assert_eq!((all.maps, some.maps), (MapDetail::All, MapDetail::Involved));
    let n_prior = all.world.prior.len();
    for ((a, s), ls) in all.steps.iter().zip(&some.steps).zip(&l.live) {
        for ((ha, hs), lh) in a.hyps.iter().zip(&s.hyps).zip(&ls.hypotheses) {
            let omitted: Vec<usize> =
                (0..lh.features.len()).filter(|f| !ha.features.iter().any(|r| r.0 == *f)).collect();
            for f in &omitted {
                assert!(*f < n_prior, "step {}: created feature {f} left out", a.step);
                assert_eq!(gaussian(&lh.features[*f].gaussian), all.world.prior[*f], "step {}: feature {f}", a.step);
            }
            if hs.rank == 0 {
                assert_eq!(ha.features, hs.features);
            } else {
                let used = involved(lh, all.world.target);
                assert!(hs.features.iter().all(|r| used.contains(&r.0)), "step {}", a.step);
                assert!(hs.features.iter().all(|r| ha.features.contains(r)), "step {}", a.step);
            }
        }
    }
    assert!(all.to_json().unwrap().len() > some.to_json().unwrap().len());
}

/// Steps that are not one mission's are refused, naming where.
#[test]
fn a_mismatched_live_trace_is_refused() {
    let mut l = live(Estimator::Nn).clone();
    let last = l.live.pop().unwrap();
    let config = &prepared().config;
    let err = ReplayData::simulated(&l, config, (1, 0), "t", ReplayOptions::default()).unwrap_err();
    let n = l.live.len();
    assert_eq!(err, ReplayError::Mismatch { index: n, trace: Some(last.step), live: None });
    assert!(err.to_string().contains(&format!("position {n}")), "{err}");
}

#[test]
fn rounding() {
    assert_eq!(round_to(1.23456, 3), 1.235);
    assert_eq!(round_to(-0.0004, 3), -0.0);
    assert_eq!(sig3(0.000123456), 0.000123);
    assert_eq!(sig3(98765.0), 98800.0);
    assert_eq!(sig4(-1.62849), -1.628);
    assert!(sig4(f64::NAN).is_nan());
    assert_eq!(sig4(f64::NEG_INFINITY), f64::NEG_INFINITY);
    assert_eq!(round_to(1e308, 3), 1e308);
}

/// The template holds each slot once, in the filling order; the assets
/// cannot close their own element or fill a slot.
#[test]
fn the_template_and_its_assets() {
    let mut at = 0;
    for slot in SLOTS {
        assert_eq!(TEMPLATE.matches(slot).count(), 1, "{slot}");
        let p = TEMPLATE.find(slot).unwrap();
        assert!(p >= at, "{slot} out of order");
        at = p;
    }
    for (name, text) in [("css", CSS), ("js", SCRIPT)] {
        let lower = text.to_ascii_lowercase();
        assert!(!lower.contains("</script") && !lower.contains("</style") && !lower.contains("<!--"), "{name}");
        assert!(SLOTS.iter().all(|s| !text.contains(s)), "{name} holds a slot");
        assert!(!lower.contains("http://") || name == "js", "{name}: no network");
        assert!(!lower.contains("https://") && !lower.contains("@import"), "{name}: no network");
    }
    // The only address in the script is the SVG namespace.
    assert_eq!(SCRIPT.matches("http://").count(), SCRIPT.matches("http://www.w3.org/2000/svg").count());
}

/// Hostile text in the data cannot leave its script element; `JSON.parse`
/// (here serde_json, which reads the same escapes) gets the same value back.
#[test]
fn the_json_embeds_safely() {
    let hostile = "a</script><script>alert(1)</script><!-- & \u{2028}\u{2029} -->@DATA@/*@JS@*/";
    let json = serde_json::to_string(&hostile).unwrap();
    let safe = escape_json_for_script(&json);
    assert!(!safe.contains('<') && !safe.contains('>') && !safe.contains('&'), "{safe}");
    assert!(!safe.contains('\u{2028}') && !safe.contains('\u{2029}'));
    assert_eq!(serde_json::from_str::<String>(&safe).unwrap(), hostile);

    let mut d = data(Estimator::Nn, ReplayOptions::default());
    d.title = hostile.to_string();
    let page = html(&d).unwrap();
    // Exactly the template's two script elements, closed once each.
    assert_eq!(page.matches("</script>").count(), 2);
    assert_eq!(page.matches("<script").count(), 2);
    assert_eq!(page.matches("</style>").count(), 1);
    assert!(page.contains("<title>a&lt;/script&gt;&lt;script&gt;alert(1)"), "the title as text");
    // The embedded data parses back to the data, hostile title included.
    let start = page.find(r#"<script type="application/json" id="replay-data">"#).unwrap();
    let body = &page[start..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</script>").unwrap()];
    let back: serde_json::Value = serde_json::from_str(body).unwrap();
    assert_eq!(back, serde_json::to_value(&d).unwrap());
    assert_eq!(back["title"], hostile);
    // The style and the script are in, whole.
    assert!(page.contains(CSS) && page.contains(SCRIPT));
}

/// Same mission, same bytes; the page is self-contained (no external resource).
#[test]
fn the_page_is_deterministic_and_self_contained() {
    let a = html(&data(Estimator::Naps, ReplayOptions::default())).unwrap();
    let b = html(&data(Estimator::Naps, ReplayOptions::default())).unwrap();
    assert_eq!(a, b);
    for needle in ["<link", " src=", "import(", "fetch(", "XMLHttpRequest"] {
        assert!(!a.contains(needle), "{needle}");
    }
    assert!(a.starts_with("<!DOCTYPE html>"));
}

/// A particle filter's replay carries its whole cloud every step — one
/// `[x, y, θ, w]` per particle alive, weights summing to 1 (to their
/// rounding), the best particle the drawn estimate — and the tree's none.
#[test]
fn a_particle_filter_replays_its_cloud() {
    let d = data(Estimator::Pf, ReplayOptions::default());
    for s in &d.steps {
        assert_eq!(s.particles.len(), s.alive, "step {}", s.step);
        let sum: f64 = s.particles.iter().map(|p| p[3]).sum();
        assert!((sum - 1.0).abs() <= 5e-3 * s.alive as f64 / 100.0 + 1e-3, "step {}: weights sum to {sum}", s.step);
        let best = s.particles.iter().fold(f64::NEG_INFINITY, |m, p| m.max(p[3]));
        let ml = s.hyps[0].pose;
        assert!(
            s.particles.iter().any(|p| p[3] == best && p[0] == ml[0] && p[1] == ml[1]),
            "step {}: the drawn estimate is not the heaviest particle",
            s.step
        );
    }
    let tree = data(Estimator::Naps, ReplayOptions::default());
    assert!(tree.steps.iter().all(|s| s.particles.is_empty()));
    assert!(!tree.to_json().unwrap().contains("\"particles\""));
}
