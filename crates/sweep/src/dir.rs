//! The directory protocol of a sweep: every file name and the layout of an
//! output directory, and the resumable run that reads and writes them.
//!
//! ```text
//! DIR/NAME.{csv,svg,missions.csv,json}            a whole sweep's outputs
//! DIR/NAME.shard-K-of-N.{missions.csv,json}       one shard's rows and header
//! DIR/.points/NAME/point-NN.missions.csv          a finished point (whole sweep)
//! DIR/.points/NAME/point-NN.shard-K-of-N.missions.csv   … of a shard
//! ```
//!
//! [`SweepDir`] owns these names: the command line, `naps merge` and
//! `cargo xtask reproduce` ask it instead of spelling them.
//! [`Sweep::run_resumable`] flies the selected points of a sweep, keeping
//! each finished point in its checkpoint (written atomically) and, when
//! resuming, taking every checkpoint that matches this run instead of
//! flying it; [`SweepDir::finish`] writes the outputs. Together they are
//! what `naps sweep` does, minus the arguments, the progress bar and the
//! messages, so a library user can run a sweep that survives interruption.

use super::*;
use naps_experiment::write_atomic;
use std::path::{Path, PathBuf};

pub use crate::layout::{OUTPUT_EXTENSIONS, POINTS_DIR, is_shard_header, output_names};

/// Where one sweep (or one shard of it) keeps its files in an output directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepDir {
    out: PathBuf,
    name: String,
    shard: Shard,
}

/// What [`SweepDir::finish`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub enum Finished {
    /// A whole sweep: its outputs (the summary per point among them).
    Whole(SweepOutputs),
    /// A shard: the number of rows in its per-mission CSV.
    Shard {
        /// Rows written.
        rows: usize,
    },
}

impl SweepDir {
    /// The files of `sweep`'s shard `shard` in the directory `out`.
    pub fn new(out: &Path, sweep: &Sweep, shard: Shard) -> Self {
        Self::named(out, &sweep.name, shard)
    }

    /// The files of the sweep named `name` (a sweep file's stem).
    pub fn named(out: &Path, name: &str, shard: Shard) -> Self {
        Self { out: out.to_path_buf(), name: name.to_string(), shard }
    }

    /// The output directory.
    pub fn out(&self) -> &Path {
        &self.out
    }

    /// The sweep's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The shard.
    pub fn shard(&self) -> Shard {
        self.shard
    }

    /// The stem of this run's outputs: `NAME`, or `NAME.shard-K-of-N`.
    pub fn stem(&self) -> String {
        if self.shard.is_whole() { self.name.clone() } else { format!("{}.{}", self.name, self.shard.tag()) }
    }

    /// The folder of the point checkpoints, `DIR/.points/NAME`.
    pub fn points_dir(&self) -> PathBuf {
        self.out.join(POINTS_DIR).join(&self.name)
    }

    /// The checkpoint of point `point`: `point-NN[.shard-K-of-N].missions.csv`.
    pub fn checkpoint(&self, point: usize) -> PathBuf {
        if self.shard.is_whole() {
            self.points_dir().join(format!("point-{point:02}.missions.csv"))
        } else {
            self.points_dir().join(format!("point-{point:02}.{}.missions.csv", self.shard.tag()))
        }
    }

    /// The JSON that says which run the directory holds: `NAME.json`, or the
    /// shard's header `NAME.shard-K-of-N.json`.
    pub fn manifest(&self) -> PathBuf {
        self.out.join(format!("{}.json", self.stem()))
    }

    /// A whole sweep's outputs ([`output_names`]), in the order written.
    pub fn outputs(&self) -> [PathBuf; 4] {
        output_names(&self.name).map(|n| self.out.join(n))
    }

    /// A shard's per-mission CSV, `NAME.shard-K-of-N.missions.csv`.
    pub fn shard_missions_csv(&self) -> PathBuf {
        self.out.join(format!("{}.missions.csv", self.stem()))
    }

    /// What the outputs are, for a message: `DIR/NAME.{csv,svg,missions.csv,json}`
    /// (a shard: `DIR/NAME.shard-K-of-N.{missions.csv,json}`).
    pub fn outputs_pattern(&self) -> String {
        if self.shard.is_whole() {
            format!("{}/{}.{{{}}}", self.out.display(), self.name, OUTPUT_EXTENSIONS.join(","))
        } else {
            format!("{}/{}.{{missions.csv,json}}", self.out.display(), self.stem())
        }
    }

    /// Writes a whole sweep's outputs (every file whole or not at all).
    ///
    /// # Errors
    /// [`SweepError::Write`] naming the file that could not be written.
    pub fn write_outputs(&self, outputs: &SweepOutputs) -> Result<(), SweepError> {
        let texts = [&outputs.summary_csv, &outputs.svg, &outputs.missions_csv, &outputs.info_json];
        for (path, text) in self.outputs().iter().zip(texts) {
            write_file(path, text.as_bytes())?;
        }
        Ok(())
    }

    /// Writes the outputs of a finished run of `sweep` from every point's
    /// `rows` (point order): a whole sweep's four files, or a shard's
    /// per-mission CSV and header (`naps merge` puts shards together).
    ///
    /// # Errors
    /// As [`Sweep::outputs`], and [`SweepError::Write`].
    pub fn finish(&self, sweep: &Sweep, n: u64, rows: Vec<MissionRow>) -> Result<Finished, SweepError> {
        if self.shard.is_whole() {
            let outputs = sweep.outputs(n, rows)?;
            self.write_outputs(&outputs)?;
            Ok(Finished::Whole(outputs))
        } else {
            let csv = missions_csv(&rows)?;
            let header = sweep.shard_header(n, self.shard, rows.len() as u64);
            let json = serde_json::to_string_pretty(&header)
                .map_err(|e| SweepError::Records { origin: sweep.origin.clone(), message: e.to_string() })?
                + "\n";
            write_file(&self.shard_missions_csv(), csv.as_bytes())?;
            write_file(&self.manifest(), json.as_bytes())?;
            Ok(Finished::Shard { rows: rows.len() })
        }
    }
}

/// Writes `bytes` to `path` atomically, or names the file that failed.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    write_atomic(path, bytes).map_err(|e| SweepError::Write { path: path.display().to_string(), reason: e.to_string() })
}

/// What a resumable run tells its caller as it goes (every method does
/// nothing by default). `flown` is called from any thread.
pub trait Progress: Sync {
    /// Point `point` (the `k`-th of the selected, from 0) is next.
    fn point(&self, _k: usize, _point: usize) {}
    /// Point `point` was taken from its checkpoint instead of flown.
    fn resumed(&self, _point: usize) {}
    /// The checkpoint `path` of point `point` cannot be used (`why`): flying it again.
    fn refly(&self, _path: &Path, _point: usize, _why: &str) {}
    /// `k` more flights (series × missions) are done.
    fn flown(&self, _k: u64) {}
}

/// A progress that says nothing.
impl Progress for () {}

/// What to fly in a [`Sweep::run_resumable`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunRequest {
    /// Missions per point and series of the whole sweep (the shard flies its share).
    pub n: u64,
    /// The points to fly, ascending, without repeats.
    pub points: Vec<usize>,
    /// Take every checkpoint that matches this run instead of flying its point.
    pub resume: bool,
}

/// A resumable run that ended: every selected point is in `rows`.
#[derive(Debug, Clone, PartialEq)]
pub struct Completed {
    /// Per point of the sweep, its rows (as read back from its checkpoint),
    /// `None` for a point not selected.
    pub rows: Vec<Option<Vec<MissionRow>>>,
    /// Points taken from their checkpoints.
    pub resumed: usize,
    /// Flights flown and reused from the flight cache.
    pub cache_use: CacheUse,
}

impl Completed {
    /// Every row, point by point (the input of [`SweepDir::finish`]).
    pub fn into_rows(self) -> Vec<MissionRow> {
        self.rows.into_iter().flatten().flatten().collect()
    }
}

/// A resumable run that stopped before the end: the points whose
/// checkpoints are on disk, and why it stopped.
#[derive(Debug)]
pub struct Stopped {
    /// Points finished and kept in their checkpoints (in the order done).
    pub kept: Vec<usize>,
    /// [`SweepError::Interrupted`] when the stop flag was raised while a
    /// point was being flown; `None` when it was raised between points;
    /// any other error when a point failed.
    pub cause: Option<SweepError>,
}

impl Stopped {
    /// Whether the run stopped because the stop flag was raised.
    pub fn interrupted(&self) -> bool {
        matches!(self.cause, None | Some(SweepError::Interrupted { .. }))
    }
}

impl Sweep {
    /// Flies the points of `request` into `dir`, each finished point kept in
    /// its checkpoint (written atomically, then read back, so every later
    /// summary comes from the text a resume or a merge reads). With
    /// `request.resume` a point whose checkpoint matches this run (seed, n,
    /// shard, configurations) is taken from it; one that does not is flown
    /// again ([`Progress::refly`]). Raising `stop` ends the run between
    /// missions; the points already finished stay on disk, so a later run
    /// with `resume` ends with the same bytes as one that was never stopped.
    ///
    /// # Errors
    /// [`Stopped`] with the points kept: interrupted, a point that failed,
    /// or a checkpoint that could not be read or written.
    pub fn run_resumable(
        &self,
        dir: &SweepDir,
        request: &RunRequest,
        progress: &dyn Progress,
        stop: &AtomicBool,
        cache: Option<&FlightCache>,
    ) -> Result<Completed, Stopped> {
        let shard = dir.shard();
        let missions = shard.missions(request.n);
        let mut done = Completed { rows: vec![None; self.points.len()], resumed: 0, cache_use: CacheUse::default() };
        let mut kept: Vec<usize> = Vec::new();
        let points_dir = dir.points_dir();
        std::fs::create_dir_all(&points_dir).map_err(|e| Stopped {
            kept: Vec::new(),
            cause: Some(SweepError::Create { path: points_dir.display().to_string(), reason: e.to_string() }),
        })?;
        for (k, &point) in request.points.iter().enumerate() {
            if stop.load(Ordering::SeqCst) {
                return Err(Stopped { kept, cause: None });
            }
            progress.point(k, point);
            let path = dir.checkpoint(point);
            if request.resume && path.exists() {
                let text = std::fs::read_to_string(&path).map_err(|e| Stopped {
                    kept: kept.clone(),
                    cause: Some(SweepError::Read { path: path.display().to_string(), reason: e.to_string() }),
                })?;
                match self.read_point_file(point, request.n, shard, &text) {
                    Ok(rows) => {
                        done.rows[point] = Some(rows);
                        kept.push(point);
                        done.resumed += 1;
                        progress.resumed(point);
                        continue;
                    }
                    Err(why) => progress.refly(&path, point, &why),
                }
            }
            let fail = |kept: &[usize], e: SweepError| Stopped { kept: kept.to_vec(), cause: Some(e) };
            let (rows, used) = self
                .run_point_cached(point, &missions, &|k| progress.flown(k), stop, cache)
                .map_err(|e| fail(&kept, e))?;
            done.cache_use.flown += used.flown;
            done.cache_use.reused += used.reused;
            let text = self.point_file(point, request.n, shard, &rows).map_err(|e| fail(&kept, e))?;
            write_file(&path, text.as_bytes()).map_err(|e| fail(&kept, e))?;
            let rows = parse_missions_csv(&text, &path.display().to_string()).map_err(|e| fail(&kept, e))?;
            done.rows[point] = Some(rows);
            kept.push(point);
        }
        Ok(done)
    }
}
