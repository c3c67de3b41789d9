//! The active planner checked two ways (docs/MODEL.md, "active planning"; docs/RESULTS.md):
//!
//! * **rank agreement** with the slow reference planner (`planner::reference`): at every
//!   exploring decision of `--missions` active missions, both value every candidate leg; the
//!   report gives the top-1 agreement and Kendall's `τ_b` (median and mean), and how often the
//!   `naps` and `pos` objectives choose the same leg;
//! * **cost**: thread CPU time per decision (the planner called again on the same tree) and
//!   per mission, the active plan against the standard plan on the same worlds.
//!
//! ```sh
//! cargo run --release -p naps-devsupport --example planner_check -- --missions 300 --scorer naps
//! ```
//! Prints one JSON object. Options: `--missions N` (300), `--seed S` (1001: not the evaluation
//! seed), `--scorer pos|naps` (naps), `--objective naps|pos` (naps), `--no-reference` (cost only).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stdout, clippy::print_stderr)]

use naps_devsupport::cpu_clock::thread_cpu_ns;

use naps_experiment::mission::Flight;
use naps_experiment::planner::reference::{argmax, kendall_tau_b, values};
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use naps_scenario::{Config, MissionSeed, sample_world};
use serde_json::json;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let missions: u64 = get("--missions").map_or(300, |v| v.parse().expect("--missions N"));
    let seed: u64 = get("--seed").map_or(1001, |v| v.parse().expect("--seed S"));
    let scorer = match get("--scorer").as_deref() {
        None | Some("naps") => Scorer::Naps,
        Some("pos") => Scorer::Pos,
        Some(other) => {
            eprintln!("error: --scorer {other}: expected pos or naps");
            std::process::exit(2)
        }
    };
    let objective = get("--objective").unwrap_or_else(|| "naps".into());
    let reference = !args.iter().any(|a| a == "--no-reference");
    let text = format!("[mission]\nplan = \"active\"\n[planner]\nobjective = \"{objective}\"\n");
    let active = Prepared::new(Config::from_toml_str(&text, "active").unwrap()).unwrap();
    let standard = Prepared::new(Config::baseline()).unwrap();

    let (mut top1, mut decisions_ref, mut taus) = (0u64, 0u64, Vec::new());
    let (mut same_leg, mut decisions) = (0u64, 0u64);
    let (mut decide_ns, mut active_ns, mut standard_ns) = (Vec::new(), Vec::new(), Vec::new());
    let mut explore_steps = Vec::new();
    for mission in 0..missions {
        let seed = MissionSeed { master: seed, mission };
        let world = sample_world(&active.config, &seed);
        // The standard mission's cost on the same world.
        let t0 = thread_cpu_ns();
        let mut flight = Flight::new(&standard, &world, &seed, scorer).unwrap();
        while flight.step().unwrap().is_some() {}
        standard_ns.push(thread_cpu_ns() - t0);
        // The active mission, timed as a whole, with every decision checked.
        let mut flight = Flight::new(&active, &world, &seed, scorer).unwrap();
        let mut own_ns = 0u64;
        let t0 = thread_cpu_ns();
        loop {
            // The tree and planner state before the step (their copying is not the mission's cost).
            let tc = thread_cpu_ns();
            let before = (flight.tree().cloned(), flight.explorer().cloned());
            own_ns += thread_cpu_ns() - tc;
            let Some(step) = flight.step().unwrap() else { break };
            let Some(decision) = step.decision else { continue };
            if decision.candidates.is_empty() {
                continue;
            }
            decisions += 1;
            let values_pos: Vec<f64> = decision.candidates.iter().map(|c| c.value_pos).collect();
            let values_naps: Vec<f64> = decision.candidates.iter().map(|c| c.value_naps).collect();
            same_leg += u64::from(argmax(&values_pos) == argmax(&values_naps));
            if let (Some(tree), Some(explorer)) = before {
                let t1 = thread_cpu_ns();
                let input = explorer.input(world.target, &world.survey);
                let again = explorer.planner().decide(&tree, &input, decision.step);
                let t2 = thread_cpu_ns();
                decide_ns.push(t2 - t1);
                assert_eq!(again, decision, "the planner is a function of the tree and its input");
                own_ns += t2 - t1;
                if !reference {
                    continue;
                }
                let t3 = thread_cpu_ns();
                let r = values(explorer.planner(), &tree, &input, &decision);
                own_ns += thread_cpu_ns() - t3;
                let fast: Vec<f64> = decision.candidates.iter().map(|c| c.value).collect();
                decisions_ref += 1;
                top1 += u64::from(argmax(&fast) == argmax(&r));
                if let Some(t) = kendall_tau_b(&fast, &r) {
                    taus.push(t);
                }
            }
        }
        active_ns.push(thread_cpu_ns() - t0 - own_ns);
        explore_steps.push(flight.explorer().map_or(0, |e| e.explore_steps()) as f64);
    }
    taus.sort_by(f64::total_cmp);
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        if v.is_empty() { f64::NAN } else { v[v.len() / 2] }
    };
    let ms = |v: &[u64]| v.iter().map(|&x| x as f64 / 1e6).collect::<Vec<f64>>();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (mut dec, mut act, mut std_) = (ms(&decide_ns), ms(&active_ns), ms(&standard_ns));
    let out = json!({
        "missions": missions,
        "seed": seed,
        "scorer": scorer.name(),
        "objective": objective,
        "decisions": decisions,
        "objectives_choose_same_leg": same_leg as f64 / decisions.max(1) as f64,
        "reference": {
            "decisions": decisions_ref,
            "top1_agreement": top1 as f64 / decisions_ref.max(1) as f64,
            "kendall_tau_b_median": if taus.is_empty() { f64::NAN } else { taus[taus.len() / 2] },
            "kendall_tau_b_mean": mean(&taus),
            "kendall_tau_b_defined": taus.len(),
        },
        "cpu_ms": {
            "per_decision_median": median(&mut dec),
            "per_decision_mean": mean(&dec),
            "active_mission_mean": mean(&act),
            "active_mission_median": median(&mut act),
            "standard_mission_mean": mean(&std_),
            "standard_mission_median": median(&mut std_),
            "planner_per_mission_mean": mean(&dec) * decisions as f64 / missions.max(1) as f64,
        },
        "explore_steps_median": median(&mut explore_steps),
        "explore_steps_mean": mean(&explore_steps),
        "clock": "thread CPU",
    });
    println!("{}", serde_json::to_string_pretty(&out).unwrap());
}
