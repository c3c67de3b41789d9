//! Fly each configuration once: a store of flown missions shared by the
//! sweeps of one reproduction.
//!
//! Every figure of the thesis repeats the baseline point (same worlds, same
//! series), and other points coincide across figures. A flight is a pure
//! function of what this module keys it by:
//!
//! | input | key part |
//! |---|---|
//! | the world of mission `i` (`sample_world(point config, (seed, i))`) | the point configuration's fingerprint, the seed, `i` |
//! | the estimate flown in it (`fly(Prepared::new(series config), …)`) | the series configuration's fingerprint, the scorer |
//!
//! so a record found under the same key is the record a flight would make.
//! [`FlightCache`] keeps, per (point fingerprint, series fingerprint,
//! scorer, seed), one file of records `DIR/<key>.missions.csv` in the
//! per-mission CSV format, whose floats round-trip bit for bit
//! ([`super::MissionRow::fields`]); the point, x and series columns there are
//! placeholders (a reused record takes the columns of the sweep that reads
//! it). A sweep looks every (series, mission) of a point up before flying,
//! flies only the missing ones and adds them to the file, so each distinct
//! (configuration, mission, scorer) is flown once per cache directory —
//! mission ranges of different `n` share their common missions.
//!
//! The cache is only as valid as the code that filled it: the records are
//! those of the binary that flew them. `cargo xtask reproduce` therefore
//! empties its cache directory at the start of every run that does not
//! `--resume` (as it keeps point checkpoints only with `--resume`).
//! Writes are atomic (a temporary file renamed over the old one); two
//! processes writing one key at once lose missions, never corrupt the file.
//! A file's first line names its key, its last seals its rows (their byte
//! count and hash); a file that fails either check is ignored, its missions
//! flown again and the file rewritten.

use super::{MissionRow, SweepError, missions_csv, parse_missions_csv};
use naps_experiment::estimator::Estimator;
use naps_experiment::mission::MissionRecord;
use naps_scenario::{Config, fnv1a64};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Format tag of a flight-cache file (its first line).
pub const FLIGHT_FORMAT: &str = "naps-flights/1";

/// What determines a flight, less the mission index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FlightKey {
    /// Fingerprint of the configuration the worlds are sampled from (the point's).
    pub world: String,
    /// Fingerprint of the configuration flown (the point's + the series' overrides).
    pub series: String,
    /// The estimator.
    pub scorer: Estimator,
    /// The master seed of the missions.
    pub seed: u64,
}

impl FlightKey {
    /// The key of series configuration `series` flown on the worlds of `world`.
    pub fn new(world: &Config, series: &Config, scorer: Estimator, seed: u64) -> Self {
        FlightKey { world: world.fingerprint(), series: series.fingerprint(), scorer, seed }
    }

    /// The first line of the key's file: format, fingerprints, scorer, seed.
    fn header(&self) -> String {
        format!(
            "# {FLIGHT_FORMAT} world={} series={} scorer={} seed={}",
            self.world,
            self.series,
            self.scorer.name(),
            self.seed
        )
    }

    /// The key's file name.
    fn file_name(&self) -> String {
        format!("{}.missions.csv", fnv1a64(self.header().as_bytes()))
    }
}

/// The records of one key, by mission.
pub type Flights = BTreeMap<u64, MissionRecord>;

/// A directory of flown missions (see the module docs).
#[derive(Debug, Clone)]
pub struct FlightCache {
    dir: PathBuf,
}

impl FlightCache {
    /// A cache in `dir` (created if missing).
    ///
    /// # Errors
    /// [`SweepError::Read`] when the directory cannot be created.
    pub fn new(dir: &Path) -> Result<Self, SweepError> {
        std::fs::create_dir_all(dir)
            .map_err(|e| SweepError::Read { path: dir.display().to_string(), reason: e.to_string() })?;
        Ok(FlightCache { dir: dir.to_path_buf() })
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn path(&self, key: &FlightKey) -> PathBuf {
        self.dir.join(key.file_name())
    }

    /// The records stored under `key` (none when there is no file).
    ///
    /// # Errors
    /// [`SweepError::Read`] for a file that cannot be read;
    /// [`SweepError::Records`] for one that is not this key's (another
    /// format or key in its header line), or whose rows do not parse or
    /// belong to another scorer.
    pub fn load(&self, key: &FlightKey) -> Result<Flights, SweepError> {
        let path = self.path(key);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Flights::new()),
            Err(e) => return Err(SweepError::Read { path: path.display().to_string(), reason: e.to_string() }),
        };
        let origin = path.display().to_string();
        let fail = |message: String| SweepError::Records { origin: origin.clone(), message };
        let first = text.lines().next().unwrap_or("");
        if first != key.header() {
            return Err(fail(format!("the header is '{first}', expected '{}'", key.header())));
        }
        // The last line seals the rows: a file cut short or edited is not used.
        let rest = text.strip_prefix(first).and_then(|r| r.strip_prefix('\n')).unwrap_or("");
        let body = rest.strip_suffix('\n').unwrap_or(rest);
        let (csv, seal) = match body.rfind('\n') {
            Some(i) => (&body[..=i], &body[i + 1..]),
            None => ("", body),
        };
        if seal != seal_of(csv) {
            return Err(fail(format!("the last line is '{seal}', expected '{}'", seal_of(csv))));
        }
        let mut flights = Flights::new();
        for row in parse_missions_csv(csv, &origin)? {
            if row.record.scorer != key.scorer {
                return Err(fail(format!("a record of {}, the key says {}", row.record.scorer, key.scorer)));
            }
            flights.insert(row.record.mission, row.record);
        }
        Ok(flights)
    }

    /// Writes `flights` as everything stored under `key`, atomically.
    ///
    /// # Errors
    /// [`SweepError::Read`] when the file cannot be written.
    pub fn store(&self, key: &FlightKey, flights: &Flights) -> Result<(), SweepError> {
        let rows: Vec<MissionRow> = flights
            .values()
            .map(|record| MissionRow { point: 0, x: "-".into(), series: "-".into(), record: record.clone() })
            .collect();
        let csv = missions_csv(&rows)?;
        let text = format!("{}\n{csv}{}\n", key.header(), seal_of(&csv));
        let path = self.path(key);
        naps_experiment::write_atomic(&path, text.as_bytes())
            .map_err(|e| SweepError::Read { path: path.display().to_string(), reason: e.to_string() })
    }
}

/// The closing line of a cache file: the number of bytes and the FNV-1a
/// hash of the CSV before it.
fn seal_of(csv: &str) -> String {
    format!("# end bytes={} fnv={}", csv.len(), fnv1a64(csv.as_bytes()))
}

/// What a cached run of a point did: flights made and flights reused.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CacheUse {
    /// Flights flown (and added to the cache).
    pub flown: u64,
    /// Flights taken from the cache.
    pub reused: u64,
}
