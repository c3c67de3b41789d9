//! # naps-sweep — thesis figure sweeps, their files, ablations
//!
//! The crate of the long runs: a thesis figure as a parameter sweep of
//! paired missions, everything a sweep writes to disk and reads back
//! (per-mission CSV, point checkpoints, shard headers, summaries, the
//! directory layout of [`SweepDir`]), the resumable run of a whole sweep
//! ([`Sweep::run_resumable`]), the flight cache shared by sweeps, and the
//! ablation table ([`ablation`]). It flies missions only through
//! `naps-experiment` (`mission::fly`, `run::fly_missions`) and draws only
//! through `naps-plot`'s SVG writer. The `naps` command line parses
//! arguments, shows progress and prints messages; it names no file.
//!
//! ## Parameter sweeps: a thesis figure as data
//!
//!
//! A sweep file (`fixtures/figures/fig4-4.toml`) names the configuration
//! path(s) it sweeps, their values, the series flown at every value (a
//! display name, a scorer, optional configuration overrides), the number of
//! missions per point (the thesis' n, and a quick n), the master seed, the
//! error-bar multiple and the labels of the plot. [`Sweep::from_toml_str`]
//! reads and checks it; every error names the file, the key and the value.
//!
//! ```toml
//! title = "POS (blue) and NAPS (red) success plot (n={n})"   # {n}: missions per point
//! figure = "Figure 4-4"            # names the figure in the caption
//! x_label = "Feature Offset Coefficient D_offset"
//! seed = 1
//! n = 5000                      # thesis n per point and series
//! quick_n = 30                  # `naps sweep --quick`
//! error_bars = 2.0              # ± k·σ
//! reference = "POS"             # the series the others are paired against
//!
//! [sweep]
//! paths = ["world.offset"]      # one or more paths, all set to each value
//! values = [0.0, 0.1, 0.2]      # numbers, or strings for a categorical sweep
//!
//! [base]                        # optional: overrides of every point
//! estimator.max_hypotheses = 30
//!
//! [[series]]
//! name = "POS"
//! scorer = "pos"
//!
//! [[series]]
//! name = "NAPS (v_ap = v)"
//! scorer = "naps"
//! overrides = { negative_info.prior_visibility = "$x" }   # "$x": the swept value
//! ```
//!
//! ## Pairing and determinism
//!
//! Mission `i` of every point and series uses `MissionSeed { master: seed,
//! mission: i }` (common random numbers across points and series). The
//! world is sampled once per mission from the point's configuration (base +
//! swept value), and each series flies it with its own [`Prepared`]
//! (the point's configuration + the series' overrides, built once per point
//! and series). A series may therefore not override the tables that make or
//! move the world (`world`, `robot`, `sensor`, the survey's
//! `mission.waypoint_spacing` and `mission.survey_overshoot`).
//!
//! Missions run in parallel, but their records are collected per mission
//! and summarised in (point, series, mission) order, so every output is the
//! same bytes for any thread count and any split into shards: shard `K/N`
//! flies the missions `i` with `i % N == K` at every point, and
//! [`merge`] puts shards back together into exactly the bytes of one run.
//! The per-mission CSV writes every float in Rust's shortest round-trip
//! form, so reading it back gives the same records bit for bit; every
//! summary is computed from records read back this way.
//!
//! ## Where negative information pays
//!
//! [`regime`] computes, from the per-mission records of finished sweeps and flying nothing,
//! the regime maps (NAPS − POS over a 2-D grid of situations), the compute-matched front
//! (success against cost, paired differences at equal cost) and why missions fail
//! (docs/REGIME.md).
//!
//! ## Layout
//!
//! This file holds the types; `dir.rs` names every file of a sweep's
//! directory and runs a whole sweep resumably; `spec.rs` reads and checks a sweep file,
//! `run.rs` flies the points and summarises them, `io.rs` writes and reads
//! every file of a sweep (per-mission CSV, point checkpoints, shard headers,
//! summary CSV, information JSON), `merge.rs` puts shards back together, `flights.rs` keeps flown missions
//! for reuse across sweeps ([`FlightCache`]: each distinct configuration,
//! mission and scorer flown once per reproduction).

use naps_experiment::estimator::Estimator;
use naps_experiment::mission::{Ending, MissionRecord, fly};
use naps_experiment::run::{PairedSummary, SeriesSummary, compare, summarize_series};
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::{Diagnostics, ScoreTerms};
use naps_plot::svg::{LineChart, Marker, PALETTE, Series, XAxis, fixed};
pub use naps_scenario::fnv1a64;
use naps_scenario::{Config, MissionSeed, sample_world};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use toml::{Table, Value};

pub mod ablation;
mod dir;
mod flights;
mod io;
mod layout;
mod merge;
pub mod regime;
mod run;
mod spec;

pub use dir::{
    Completed, Finished, OUTPUT_EXTENSIONS, POINTS_DIR, Progress, RunRequest, Stopped, SweepDir, is_shard_header,
    output_names,
};
pub use flights::{CacheUse, FLIGHT_FORMAT, FlightCache, FlightKey, Flights};
pub use io::{
    InfoPoint, InfoSeries, PointHeader, ShardHeader, ShardInput, SweepInfo, missions_csv, parse_missions_csv,
};
pub use merge::merge;
pub use spec::MARKERS;

/// The override value that stands for the swept value of the point.
pub const SWEPT_VALUE: &str = "$x";

/// Tables a series may not override: they make or move the world, which the
/// series at a point share.
pub const FORBIDDEN_SERIES_TABLES: [&str; 3] = ["world", "robot", "sensor"];

/// Keys outside [`FORBIDDEN_SERIES_TABLES`] that a series may not override
/// either: they shape the survey, its ingress or the approach point, which
/// are part of the world.
pub const FORBIDDEN_SERIES_KEYS: [&str; 5] = [
    "mission.waypoint_spacing",
    "mission.survey_overshoot",
    "mission.ingress",
    "mission.approach",
    "mission.approach_distance",
];

/// Format tag of a point checkpoint file.
pub const POINT_FORMAT: &str = "naps-sweep-point/1";
/// Format tag of a shard header.
pub const SHARD_FORMAT: &str = "naps-sweep-shard/1";
/// Format tag of a sweep's information file.
pub const INFO_FORMAT: &str = "naps-sweep-info/1";

/// Width of a sweep plot, pixels.
pub const PLOT_WIDTH: f64 = 720.0;
/// Height of a sweep plot without its caption, pixels.
pub const PLOT_HEIGHT: f64 = 480.0;

/// Where the tree's counters begin among [`MISSION_COLUMNS`]: columns
/// `DIAGNOSTICS_FROM ..` are `Diagnostics::NAMES`, in order (a test checks).
pub const DIAGNOSTICS_FROM: usize = 19;

/// The columns of the per-mission CSV (`fig4-4.missions.csv`), in order.
pub const MISSION_COLUMNS: [&str; 34] = [
    "point",
    "x",
    "series",
    "scorer",
    "mission",
    "success",
    "final_distance",
    "steps",
    "seek_steps",
    "ending",
    "max_hypotheses",
    "final_hypotheses",
    "true_survived",
    "true_rank",
    "consistent_rank",
    "detections",
    "ml_mahalanobis",
    "ml_matches",
    "ml_negative",
    "children",
    "gate_failures",
    "joint_failures",
    "joint_rejections",
    "assignment_cap_hits",
    "non_finite_scores",
    "min_score_prunes",
    "bhattacharyya_prunes",
    "bhattacharyya_failures",
    "cap_prunes",
    "update_failures",
    "survey_detections",
    "seek_detections",
    "survey_steps",
    "survey_steps_seeing",
];

/// The columns of the summary CSV (`fig4-4.csv`), in order.
pub const SUMMARY_COLUMNS: [&str; 29] = [
    "figure",
    "point",
    "x",
    "series",
    "scorer",
    "n",
    "successes",
    "rate",
    "standard_error",
    "wilson_low",
    "wilson_high",
    "error_bar",
    "mean_final_distance",
    "mean_steps",
    "mean_max_hypotheses",
    "true_survival_rate",
    "true_ml_rate",
    "consistent_survival_rate",
    "consistent_ml_rate",
    "reference",
    "difference",
    "difference_se",
    "difference_low",
    "difference_high",
    "mcnemar_p",
    "only_series",
    "only_reference",
    "config_fingerprint",
    "seed",
];

/// What can go wrong with a sweep. Every message names the file (or the
/// records) it is about, the key and the value.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A file could not be read.
    #[error("cannot read '{path}': {reason}")]
    Read {
        /// The path as given.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// A file could not be written.
    #[error("cannot write '{path}': {reason}")]
    Write {
        /// The path.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// A directory could not be created.
    #[error("cannot create '{path}': {reason}")]
    Create {
        /// The path.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// The sweep file is not TOML, or has an unknown key or a wrong type
    /// (the message names line and column).
    #[error("{file}: {message}")]
    Syntax {
        /// The sweep file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A value of the sweep file breaks a rule: `fig.toml: n = 0: must be >= 1`.
    #[error("{file}: {key} = {value}: {rule}")]
    Invalid {
        /// The sweep file.
        file: String,
        /// The key in the sweep file (`sweep.values[3]`, `series[1].overrides.world.visibility`).
        key: String,
        /// The offending value, as TOML.
        value: String,
        /// The rule it breaks (for a configuration error, the configuration's message).
        rule: String,
    },
    /// A mission could not be flown.
    #[error("{file}: point {point} (x = {x}), series '{series}': {source}")]
    Mission {
        /// The sweep file.
        file: String,
        /// The point index.
        point: usize,
        /// Its swept value.
        x: String,
        /// The series.
        series: String,
        /// What failed.
        source: Box<naps_experiment::ExperimentError>,
    },
    /// Per-mission records that cannot be read or do not fit the sweep.
    #[error("{origin}: {message}")]
    Records {
        /// Where the records came from.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// Shards that do not belong together or do not cover the sweep.
    #[error("{0}")]
    Merge(String),
    /// The stop flag was raised while point `point` was being flown
    /// ([`Sweep::run_point_until`]); its missions were discarded.
    #[error("point {point} interrupted after {flown} of {missions} missions (discarded)")]
    Interrupted {
        /// The point index.
        point: usize,
        /// Missions of the point finished before the stop was seen.
        flown: u64,
        /// Missions of the point.
        missions: u64,
    },
}

/// A swept value.
#[derive(Debug, Clone, PartialEq)]
pub enum XValue {
    /// A number (the axis is numeric).
    Number(f64),
    /// A category (a string, or a boolean in its TOML spelling).
    Category(String),
}

impl fmt::Display for XValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            XValue::Number(v) => write!(f, "{v}"),
            XValue::Category(s) => f.write_str(s),
        }
    }
}

/// How a sweep is plotted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChartKind {
    /// A line per series (the thesis' Figures 4-2, 4-4, 4-6 to 4-8).
    Lines,
    /// Grouped bars (the thesis' Figure 4-5).
    Bars,
}

/// One series override.
#[derive(Debug, Clone, PartialEq)]
pub enum Override {
    /// A fixed value.
    Value(Value),
    /// The point's swept value (`"$x"`).
    Swept,
}

/// One series of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesSpec {
    /// Display name (legend, CSV).
    pub name: String,
    /// The scorer.
    pub scorer: Estimator,
    /// Plot colour.
    pub color: String,
    /// Plot marker.
    pub marker: Marker,
    /// Configuration overrides `(path, value)`, applied over the point's configuration.
    pub overrides: Vec<(String, Override)>,
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Index within the sweep.
    pub index: usize,
    /// The swept value.
    pub x: XValue,
    /// Its label on a categorical axis.
    pub label: String,
    /// The point's configuration: baseline + `[base]` + the swept value. The
    /// world of every mission of the point is sampled from it.
    pub config: Config,
    /// Each series' configuration: the point's + the series' overrides.
    pub series: Vec<Config>,
}

/// A share of the missions: shard `index` of `count` takes mission `i` when
/// `i % count == index`, at every point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Shard {
    /// `K`, from 0.
    pub index: u64,
    /// `N`, at least 1.
    pub count: u64,
}

impl Shard {
    /// All the missions (`0/1`).
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Whether mission `i` belongs to this shard.
    pub fn contains(&self, mission: u64) -> bool {
        self.count > 0 && mission % self.count == self.index
    }

    /// The missions of this shard among `0 .. n`, ascending.
    pub fn missions(&self, n: u64) -> Vec<u64> {
        if self.count == 0 {
            return Vec::new();
        }
        (self.index..n).step_by(usize::try_from(self.count).unwrap_or(usize::MAX)).collect()
    }

    /// Whether this is the whole sweep (`0/1`).
    pub fn is_whole(&self) -> bool {
        *self == Shard::WHOLE
    }

    /// The file-name tag `shard-K-of-N`.
    pub fn tag(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;
    /// Parses `K/N` with `0 ≤ K < N`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("shard '{s}': expected K/N with 0 <= K < N (e.g. 3/10)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u64 = k.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// The outcome of one mission of a sweep: where it belongs and its record.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionRow {
    /// Point index.
    pub point: usize,
    /// The point's swept value, as written in the CSV.
    pub x: String,
    /// Series display name.
    pub series: String,
    /// The record (its `mission` and `scorer` fields say which mission and scorer).
    pub record: MissionRecord,
}

/// The statistics of one point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointSummary {
    /// Point index.
    pub point: usize,
    /// The swept value.
    pub x: XValue,
    /// Per series, in the sweep's order.
    pub series: Vec<SeriesSummary>,
    /// Per series, the paired comparison against the reference (`None` for the reference).
    pub paired: Vec<Option<PairedSummary>>,
}

/// Everything an unsharded sweep (or a merge) writes.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutputs {
    /// `fig4-4.csv`: one row per point and series (see [`SUMMARY_COLUMNS`]).
    pub summary_csv: String,
    /// `fig4-4.missions.csv`: one row per point, series and mission (see [`MISSION_COLUMNS`]).
    pub missions_csv: String,
    /// `fig4-4.svg`: the plot.
    pub svg: String,
    /// `fig4-4.json`: what was run (see [`SweepInfo`]).
    pub info_json: String,
    /// The statistics.
    pub points: Vec<PointSummary>,
}

/// A parsed, checked sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// Name of the outputs (`fig4-4`): the file's stem.
    pub name: String,
    /// The file as given (for messages).
    pub origin: String,
    /// The file's name without directories.
    pub file_name: String,
    /// The file's text.
    pub text: String,
    /// FNV-1a hash of the text, 16 hex digits.
    pub hash: String,
    /// The thesis' figure or table (`Figure 4-4`), first words of the caption.
    pub figure: String,
    /// Plot title; `{n}` stands for the missions per point.
    pub title: String,
    /// Caption (drawn under the plot).
    pub caption: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Master seed.
    pub seed: u64,
    /// Missions per point and series (the thesis' n).
    pub n: u64,
    /// Missions per point and series of a quick run.
    pub quick_n: u64,
    /// Error-bar multiple `k` (±k·σ).
    pub error_bars: f64,
    /// Lines or bars.
    pub chart: ChartKind,
    /// Swept paths.
    pub paths: Vec<String>,
    /// Index of the reference series.
    pub reference: usize,
    /// Series.
    pub series: Vec<SeriesSpec>,
    /// Baseline + `[base]`.
    pub base: Config,
    /// Points.
    pub points: Vec<Point>,
}
