//! `naps ablate`'s library: an ablation file is parsed with errors that name
//! what is wrong, every cell is exactly `fly_missions` on the cell's
//! configuration (so rows and scorers are paired on the same missions), and
//! the three outputs say the same thing.
#![allow(clippy::unwrap_used, clippy::panic)]

use naps_experiment::run::{RunPlan, fly_missions};
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use naps_scenario::Config;
use naps_sweep::ablation::{self, AblationError};

const FILE: &str = r#"
title = "test"
seed = 3
n = 4
scorers = ["pos", "naps"]
[[row]]
name = "baseline"
[[row]]
name = "one sweep"
overrides = { sensor.sweeps = 1 }
[[measure]]
name = "short"
overrides = { mission.seek_max_steps = 3, world.rows = 2 }
"#;

#[test]
fn bad_files_are_named() {
    let e = ablation::parse(&FILE.replace("\"naps\"", "\"napz\""), "f.toml").unwrap_err();
    assert!(matches!(e, AblationError::Spec { .. }) && e.to_string().contains("napz"), "{e}");
    let e = ablation::parse(&FILE.replace("sensor.sweeps = 1", "sensor.sweeps = 99"), "f.toml").unwrap_err();
    let text = e.to_string();
    assert!(text.contains("row 'one sweep'") && text.contains("sensor.sweeps = 99"), "{text}");
    let e = ablation::parse(&FILE.replace("sensor.sweeps", "sensor.sweep"), "f.toml").unwrap_err();
    assert!(e.to_string().contains("sensor.sweep"), "{e}");
    let e = ablation::parse(&FILE.replace("n = 4", "n = 0"), "f.toml").unwrap_err();
    assert!(e.to_string().starts_with("f.toml: n must be >= 1"), "{e}");
}

#[test]
fn every_cell_is_the_paired_run_of_its_configuration() {
    let (spec, scorers) = ablation::parse(FILE, "f.toml").unwrap();
    assert_eq!(scorers, [Scorer::Pos, Scorer::Naps]);
    let cells = ablation::run(&spec, &scorers, 3, "f.toml", &|_, _, _| {}).unwrap();
    assert_eq!(cells.len(), 2);
    for (row, cell) in cells.iter().enumerate() {
        let mut config = Config::baseline();
        config.world.rows = 2;
        config.mission.seek_max_steps = 3;
        if row == 1 {
            config.sensor.sweeps = 1;
        }
        let prep = Prepared::new(config).unwrap();
        let plan = RunPlan { seed: 3, first: 0, count: 3, scorers: scorers.clone() };
        let records = fly_missions(&prep, &plan, &|_| {}).unwrap();
        let expected = naps_experiment::run::summarize(&prep, &plan, &records);
        assert_eq!(cell.summary, expected, "row {row}");
    }
    // The outputs: a CSV line per cell and scorer, a table row per cell, a dot per cell.
    let csv = ablation::to_csv(&spec, &cells);
    assert_eq!(csv.lines().count(), 1 + 2 * 2);
    assert_eq!(csv.lines().next().unwrap(), ablation::CSV_COLUMNS.join(","));
    let naps_line = csv.lines().find(|l| l.contains("\"one sweep\",naps")).unwrap();
    let p = &cells[1].summary.paired[0];
    assert!(naps_line.contains(&format!(",{},", p.difference)), "{naps_line}");
    let md = ablation::to_markdown(&spec, &cells);
    assert!(md.contains("| one sweep |") && md.contains("naps − pos"), "{md}");
    let svg = ablation::to_svg(&spec, &cells);
    assert_eq!(svg.matches("<circle").count(), 2);
    // The plot redrawn from the CSV alone is the same plot.
    let dots = ablation::dots_from_csv(&spec, &csv, "ablation.csv").unwrap();
    assert_eq!(dots, ablation::dots(&cells));
    assert_eq!(ablation::plot(&spec, &dots, "naps − pos, points (95 % CI)"), svg);
    let bad = csv.replace("\"one sweep\"", "\"two sweeps\"");
    let e = ablation::dots_from_csv(&spec, &bad, "ablation.csv").unwrap_err();
    assert!(e.to_string().contains("unknown row 'two sweeps'"), "{e}");
    // Deterministic: the same file gives the same bytes.
    let again = ablation::run(&spec, &scorers, 3, "f.toml", &|_, _, _| {}).unwrap();
    assert_eq!(ablation::to_csv(&spec, &again), csv);
}
