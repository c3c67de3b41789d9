//! `naps ablate`'s library: an ablation file is parsed with errors that name
//! what is wrong, every cell is exactly `fly_missions` on the cell's
//! configuration (so rows and scorers are paired on the same missions), and
//! the three outputs say the same thing, and an interrupted resumable run
//! resumes into the bytes of an uninterrupted one.
#![allow(clippy::unwrap_used, clippy::panic)]

use naps_experiment::run::{RunPlan, fly_missions};
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use naps_scenario::Config;
use naps_sweep::ablation::{self, AblationDir, AblationError, AblationRun, CellEvent};
use std::sync::atomic::{AtomicBool, Ordering};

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

/// A fresh directory for one test.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("ablation").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The three outputs of an ablation directory.
fn outputs(dir: &AblationDir) -> Vec<Vec<u8>> {
    dir.outputs().iter().map(|p| std::fs::read(p).unwrap()).collect()
}

/// The resumable run, stopped for real (the stop flag raised as cell 2
/// starts, so its missions are skipped and it is discarded), keeps cells 0
/// and 1 on disk; resumed, it takes them from disk, flies the rest, and
/// writes the bytes of the plain in-memory `ablation::run` — so the
/// checkpoints give back the flown records bit for bit. A damaged
/// checkpoint is flown again, not taken.
#[test]
fn an_interrupted_ablation_resumes_into_the_same_bytes() {
    let file = FILE.replace(
        "[[measure]]\nname = \"short\"",
        "[[measure]]\nname = \"few rows\"\noverrides = { mission.seek_max_steps = 3, world.rows = 3 }\n[[measure]]\nname = \"short\"",
    );
    let (spec, scorers) = ablation::parse(&file, "f.toml").unwrap();
    assert_eq!(spec.row.len() * spec.measure.len(), 4);
    let n = 3;
    let plain = ablation::run(&spec, &scorers, n, "f.toml", &|_, _, _| {}).unwrap();
    let clean = AblationDir::new(&scratch("clean"));
    clean.write_outputs(&spec, &plain).unwrap();

    let dir = AblationDir::new(&scratch("resumed"));
    let stop = AtomicBool::new(false);
    let started = std::cell::RefCell::new(Vec::new());
    let progress = |e: CellEvent<'_>| {
        if let CellEvent::Start { index, .. } = e {
            started.borrow_mut().push(index);
            if index == 2 {
                stop.store(true, Ordering::SeqCst);
            }
        }
    };
    let run = AblationRun { n, resume: false };
    let e = ablation::run_resumable(&spec, &scorers, run, "f.toml", &dir, &progress, &stop).unwrap_err();
    assert!(matches!(e, AblationError::Interrupted { kept: 2, cells: 4, .. }), "{e}");
    assert_eq!(std::fs::read_dir(dir.cells_dir()).unwrap().count(), 2, "cells 0 and 1 kept, 2 discarded");
    assert!(dir.outputs().iter().all(|p| !p.exists()), "no output from an interrupted run");

    // A damaged checkpoint (cut in half, as by a full disk) is flown again, not taken.
    let mut kept: Vec<_> = std::fs::read_dir(dir.cells_dir()).unwrap().map(|e| e.unwrap().path()).collect();
    kept.sort();
    let text = std::fs::read_to_string(&kept[0]).unwrap();
    std::fs::write(&kept[0], &text[..text.len() / 2]).unwrap();

    started.borrow_mut().clear();
    let resumed_cells = std::cell::RefCell::new(Vec::new());
    let reflown = std::cell::Cell::new(0);
    let progress = |e: CellEvent<'_>| match e {
        CellEvent::Start { index, .. } => started.borrow_mut().push(index),
        CellEvent::Resumed { index, .. } => resumed_cells.borrow_mut().push(index),
        CellEvent::Refly { .. } => reflown.set(reflown.get() + 1),
    };
    let run = AblationRun { n, resume: true };
    let no_stop = AtomicBool::new(false);
    let cells = ablation::run_resumable(&spec, &scorers, run, "f.toml", &dir, &progress, &no_stop).unwrap();
    // One of cells 0 and 1 from disk, the damaged one flown again, then 2 and 3.
    let resumed = resumed_cells.borrow().clone();
    assert!(resumed == [0] || resumed == [1], "{resumed:?}");
    assert_eq!(reflown.get(), 1);
    assert_eq!(*started.borrow(), if resumed == [0] { [1, 2, 3] } else { [0, 2, 3] });
    dir.write_outputs(&spec, &cells).unwrap();
    assert_eq!(outputs(&dir), outputs(&clean), "the resumed outputs differ from an uninterrupted run's");
    for (a, b) in cells.iter().zip(&plain) {
        assert_eq!(a.summary, b.summary);
    }
}
