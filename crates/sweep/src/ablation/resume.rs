//! An ablation that survives interruption: each finished cell is kept on
//! disk, and a resumed run ends with the bytes of one never stopped.
//!
//! ```text
//! DIR/ablation.{csv,md,svg}                     the outputs
//! DIR/.cells/cell-KEY.missions.csv              a finished cell
//! ```
//!
//! A cell's checkpoint is `# ` and a [`CellHeader`] as JSON on the first
//! line, then the cell's per-mission CSV (the sweep's [`MISSION_COLUMNS`],
//! one row per mission and scorer, missions in order). `KEY` hashes what the
//! cell's records depend on (seed, n, scorers, the row's and the measure's
//! names, the cell's configuration fingerprint), so a run with `--measure`
//! or another n never takes a cell of a different run. Every summary comes
//! from records read back from that text — the floats are written in
//! shortest round-trip form, so they are the flown records bit for bit — in
//! a resumed run and in an uninterrupted one alike.

use super::{AblationError, AblationSpec, Cell, cell_config};
use crate::dir::write_file;
use crate::{MISSION_COLUMNS, MissionRow, fnv1a64, missions_csv, parse_missions_csv};
use naps_experiment::estimator::Estimator;
use naps_experiment::mission::{MissionRecord, fly_paired};
use naps_experiment::run::{RunPlan, summarize};
use naps_experiment::tree_config::Prepared;
use naps_scenario::MissionSeed;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The format tag of a cell checkpoint.
pub const CELL_FORMAT: &str = "naps-ablation-cell/1";

/// The folder of the cell checkpoints inside an ablation's output directory.
pub const CELLS_DIR: &str = ".cells";

/// The output files of an ablation, in the order written.
pub const ABLATION_OUTPUTS: [&str; 3] = ["ablation.csv", "ablation.md", "ablation.svg"];

/// The header of a cell checkpoint.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CellHeader {
    /// [`CELL_FORMAT`].
    pub format: String,
    /// The row's name.
    pub row: String,
    /// The measure's name.
    pub measure: String,
    /// [`cell_key`] of the cell.
    pub cell_key: String,
    /// Master seed.
    pub seed: u64,
    /// Missions per scorer.
    pub n: u64,
    /// Rows in the file (missions × scorers).
    pub rows: u64,
}

/// Where an ablation keeps its files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AblationDir {
    out: PathBuf,
}

impl AblationDir {
    /// The files of an ablation in the directory `out`.
    pub fn new(out: &Path) -> Self {
        Self { out: out.to_path_buf() }
    }

    /// The output directory.
    pub fn out(&self) -> &Path {
        &self.out
    }

    /// The folder of the cell checkpoints, `DIR/.cells`.
    pub fn cells_dir(&self) -> PathBuf {
        self.out.join(CELLS_DIR)
    }

    /// The checkpoint of the cell whose key is `key`.
    pub fn checkpoint(&self, key: &str) -> PathBuf {
        self.cells_dir().join(format!("cell-{key}.missions.csv"))
    }

    /// The outputs ([`ABLATION_OUTPUTS`]).
    pub fn outputs(&self) -> [PathBuf; 3] {
        ABLATION_OUTPUTS.map(|n| self.out.join(n))
    }

    /// What the outputs are, for a message: `DIR/ablation.{csv,md,svg}`.
    pub fn outputs_pattern(&self) -> String {
        format!("{}/ablation.{{csv,md,svg}}", self.out.display())
    }

    /// Writes the three outputs of `cells` (each whole or not at all).
    ///
    /// # Errors
    /// [`AblationError::Write`] naming the file.
    pub fn write_outputs(&self, spec: &AblationSpec, cells: &[Cell]) -> Result<(), AblationError> {
        let texts = [super::to_csv(spec, cells), super::to_markdown(spec, cells), super::to_svg(spec, cells)];
        for (path, text) in self.outputs().iter().zip(texts) {
            write_file(path, text.as_bytes()).map_err(AblationError::from_sweep)?;
        }
        Ok(())
    }
}

/// The key of cell `(row, measure)`: a hash of everything its records depend on.
pub fn cell_key(
    spec: &AblationSpec,
    scorers: &[Estimator],
    n: u64,
    row: usize,
    measure: usize,
    fingerprint: &str,
) -> String {
    let names: Vec<&str> = scorers.iter().map(|s| s.name()).collect();
    let text = format!(
        "seed={}\nn={n}\nscorers={}\nrow={}\nmeasure={}\nconfig={fingerprint}\n",
        spec.seed,
        names.join(","),
        spec.row[row].name,
        spec.measure[measure].name
    );
    fnv1a64(text.as_bytes())
}

/// What a resumable ablation tells its caller as it goes.
#[derive(Debug, Clone, Copy)]
pub enum CellEvent<'a> {
    /// Cell `index` of `total` (`what`: "row × measure") is flown next.
    Start {
        /// Its index in run order (measures outer, rows inner), from 0.
        index: usize,
        /// Cells in all.
        total: usize,
        /// "row × measure".
        what: &'a str,
    },
    /// Cell `index` was taken from its checkpoint.
    Resumed {
        /// Its index in run order.
        index: usize,
        /// Cells in all.
        total: usize,
        /// "row × measure".
        what: &'a str,
    },
    /// The checkpoint `path` cannot be used (`why`): the cell is flown again.
    Refly {
        /// The checkpoint.
        path: &'a Path,
        /// Why not.
        why: &'a str,
    },
}

/// A resumable ablation's request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AblationRun {
    /// Missions per cell and scorer.
    pub n: u64,
    /// Take every cell checkpoint that matches this run instead of flying it.
    pub resume: bool,
}

/// Flies every cell of `spec` into `dir`: [`super::run`], with each finished
/// cell kept in its checkpoint and summarised from it. With `run.resume` a
/// cell whose checkpoint matches is taken from it instead of flown. Raising
/// `stop` ends the run between missions: the cell in flight is discarded,
/// the finished ones stay, and [`AblationError::Interrupted`] says how many.
///
/// # Errors
/// As [`super::run`]; [`AblationError::Interrupted`]; [`AblationError::Write`]
/// for a checkpoint that cannot be written.
pub fn run_resumable(
    spec: &AblationSpec,
    scorers: &[Estimator],
    run: AblationRun,
    origin: &str,
    dir: &AblationDir,
    progress: &dyn Fn(CellEvent<'_>),
    stop: &AtomicBool,
) -> Result<Vec<Cell>, AblationError> {
    let cells_dir = dir.cells_dir();
    std::fs::create_dir_all(&cells_dir).map_err(|e| {
        AblationError::from_sweep(crate::SweepError::Create {
            path: cells_dir.display().to_string(),
            reason: e.to_string(),
        })
    })?;
    let total = spec.row.len() * spec.measure.len();
    let mut cells = Vec::with_capacity(total);
    for m in 0..spec.measure.len() {
        for r in 0..spec.row.len() {
            let index = cells.len();
            let interrupted = || AblationError::Interrupted { kept: index, cells: total, dir: cells_dir.clone() };
            if stop.load(Ordering::SeqCst) {
                return Err(interrupted());
            }
            let what = format!("{} × {}", spec.row[r].name, spec.measure[m].name);
            let prep = Prepared::new(cell_config(spec, r, m, origin)?)?;
            let plan = RunPlan { seed: spec.seed, first: 0, count: run.n, scorers: scorers.to_vec() };
            let key = cell_key(spec, scorers, run.n, r, m, &prep.config.fingerprint());
            let path = dir.checkpoint(&key);
            let header = CellHeader {
                format: CELL_FORMAT.to_string(),
                row: spec.row[r].name.clone(),
                measure: spec.measure[m].name.clone(),
                cell_key: key,
                seed: spec.seed,
                n: run.n,
                rows: run.n * scorers.len() as u64,
            };
            let mut records = None;
            if run.resume && path.exists() {
                match std::fs::read_to_string(&path)
                    .map_err(|e| e.to_string())
                    .and_then(|text| read_cell(&header, scorers, &text))
                {
                    Ok(found) => {
                        progress(CellEvent::Resumed { index, total, what: &what });
                        records = Some(found);
                    }
                    Err(why) => progress(CellEvent::Refly { path: &path, why: &why }),
                }
            }
            let records = match records {
                Some(r) => r,
                None => {
                    progress(CellEvent::Start { index, total, what: &what });
                    let flown = fly_cell(&prep, &plan, stop)?.ok_or_else(interrupted)?;
                    let text = cell_file(&header, index, &flown)?;
                    write_file(&path, text.as_bytes()).map_err(AblationError::from_sweep)?;
                    // Read back, so that every summary comes from the text a resume reads.
                    read_cell(&header, scorers, &text)
                        .map_err(|message| AblationError::Spec { origin: path.display().to_string(), message })?
                }
            };
            cells.push(Cell { row: r, measure: m, summary: summarize(&prep, &plan, &records) });
        }
    }
    Ok(cells)
}

/// The missions of `plan`, as `run::fly_missions` flies them, or `None` when
/// `stop` was raised before every mission was flown.
fn fly_cell(
    prep: &Prepared,
    plan: &RunPlan,
    stop: &AtomicBool,
) -> Result<Option<Vec<Vec<MissionRecord>>>, AblationError> {
    let flown: Vec<Option<Result<Vec<MissionRecord>, naps_experiment::ExperimentError>>> = (plan.first
        ..plan.first + plan.count)
        .into_par_iter()
        .map(|i| {
            (!stop.load(Ordering::Relaxed))
                .then(|| fly_paired(prep, &MissionSeed { master: plan.seed, mission: i }, &plan.scorers))
        })
        .collect();
    if flown.iter().any(Option::is_none) {
        return Ok(None);
    }
    Ok(Some(flown.into_iter().flatten().collect::<Result<Vec<_>, _>>()?))
}

/// A cell checkpoint: the header line, then the per-mission CSV (mission by
/// mission, the scorers of each in order).
fn cell_file(header: &CellHeader, index: usize, records: &[Vec<MissionRecord>]) -> Result<String, AblationError> {
    let rows: Vec<MissionRow> = records
        .iter()
        .flatten()
        .map(|record| MissionRow {
            point: index,
            x: index.to_string(),
            series: record.scorer.name().to_string(),
            record: record.clone(),
        })
        .collect();
    let json = serde_json::to_string(header)
        .map_err(|e| AblationError::Spec { origin: header.cell_key.clone(), message: e.to_string() })?;
    Ok(format!("# {json}\n{}", missions_csv(&rows).map_err(AblationError::from_sweep)?))
}

/// The records of a cell checkpoint written for `expected`, or why it cannot be used.
fn read_cell(expected: &CellHeader, scorers: &[Estimator], text: &str) -> Result<Vec<Vec<MissionRecord>>, String> {
    let first = text.lines().next().unwrap_or("");
    let json = first.strip_prefix("# ").ok_or("no header line")?;
    let header: CellHeader = serde_json::from_str(json).map_err(|e| format!("unreadable header: {e}"))?;
    if header != *expected {
        return Err(format!("written for another run (key {}, now {})", header.cell_key, expected.cell_key));
    }
    let rows = parse_missions_csv(text, "cell checkpoint").map_err(|e| e.to_string())?;
    if rows.len() as u64 != expected.rows {
        return Err(format!(
            "{} rows, expected {} ({} columns each)",
            rows.len(),
            expected.rows,
            MISSION_COLUMNS.len()
        ));
    }
    let mut records = Vec::with_capacity(expected.n as usize);
    for (i, mission) in rows.chunks(scorers.len().max(1)).enumerate() {
        let mut paired = Vec::with_capacity(scorers.len());
        for (row, &scorer) in mission.iter().zip(scorers) {
            if row.record.mission != i as u64 || row.record.scorer != scorer {
                return Err(format!("a row is not mission {i} of {}", scorer.name()));
            }
            paired.push(row.record.clone());
        }
        records.push(paired);
    }
    Ok(records)
}
