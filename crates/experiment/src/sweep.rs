//! Parameter sweeps: a thesis figure as data.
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

use crate::mission::{Ending, MissionRecord, fly};
use crate::run::{PairedSummary, SeriesSummary, compare, summarize_series};
use crate::svg::{LineChart, Marker, PALETTE, Series, XAxis, fixed};
use crate::tree_config::Prepared;
use naps_hypotheses::{Diagnostics, ScoreTerms, Scorer};
pub use naps_scenario::fnv1a64;
use naps_scenario::{Config, MissionSeed, sample_world};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use toml::{Table, Value};

/// The override value that stands for the swept value of the point.
pub const SWEPT_VALUE: &str = "$x";

/// Tables a series may not override: they make or move the world, which the
/// series at a point share.
pub const FORBIDDEN_SERIES_TABLES: [&str; 3] = ["world", "robot", "sensor"];

/// Keys outside [`FORBIDDEN_SERIES_TABLES`] that a series may not override
/// either: they shape the survey, which is part of the world.
pub const FORBIDDEN_SERIES_KEYS: [&str; 2] = ["mission.waypoint_spacing", "mission.survey_overshoot"];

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
        source: Box<crate::ExperimentError>,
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
    pub scorer: Scorer,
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

/// The header of a point checkpoint file (`.points/fig4-4/point-03.missions.csv`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PointHeader {
    /// [`POINT_FORMAT`].
    pub format: String,
    /// The sweep's name.
    pub figure: String,
    /// FNV-1a hash of the sweep file (informational: resuming compares `point_key`).
    pub sweep_hash: String,
    /// Point index.
    pub point: usize,
    /// Swept value.
    pub x: String,
    /// Hash of what determines the point's records: seed, swept value, each
    /// series' name, scorer and configuration fingerprint.
    pub point_key: String,
    /// Configuration fingerprint of each series.
    pub fingerprints: Vec<String>,
    /// Master seed.
    pub seed: u64,
    /// Missions per point and series of the whole sweep.
    pub n: u64,
    /// The share of the missions.
    pub shard: Shard,
    /// Rows in the file.
    pub rows: u64,
}

/// The header of a shard's output (`fig4-4.shard-1-of-3.json`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardHeader {
    /// [`SHARD_FORMAT`].
    pub format: String,
    /// The sweep's name (output stem).
    pub figure: String,
    /// The sweep file's name.
    pub sweep_file: String,
    /// FNV-1a hash of the sweep file.
    pub sweep_hash: String,
    /// Missions per point and series.
    pub n: u64,
    /// Master seed.
    pub seed: u64,
    /// The share.
    pub shard: Shard,
    /// Points of the sweep.
    pub points: usize,
    /// Rows of the shard's per-mission CSV.
    pub rows: u64,
    /// File name of the shard's per-mission CSV (same directory).
    pub missions_csv: String,
    /// The sweep file itself, so that a merge needs nothing else.
    pub sweep_text: String,
    /// [`Sweep::run_key`] of the run (empty in headers written before it existed).
    #[serde(default)]
    pub run_key: String,
}

/// One shard given to [`merge`].
#[derive(Debug, Clone, PartialEq)]
pub struct ShardInput {
    /// Where it came from (for messages).
    pub origin: String,
    /// Its header.
    pub header: ShardHeader,
    /// Its per-mission CSV.
    pub missions_csv: String,
}

/// `fig4-4.json`: what a sweep ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepInfo {
    /// [`INFO_FORMAT`].
    pub format: String,
    /// The sweep's name.
    pub figure: String,
    /// The sweep file's name.
    pub sweep_file: String,
    /// FNV-1a hash of the sweep file.
    pub sweep_hash: String,
    /// The plot's title.
    pub title: String,
    /// Master seed.
    pub seed: u64,
    /// Missions per point and series.
    pub n: u64,
    /// Error-bar multiple `k` (bars span ±k standard errors).
    pub error_bars: f64,
    /// Swept configuration paths.
    pub swept: Vec<String>,
    /// The reference series.
    pub reference: String,
    /// Series: name and scorer.
    pub series: Vec<InfoSeries>,
    /// Points.
    pub points: Vec<InfoPoint>,
    /// Missions flown in all (points × series × n).
    pub missions_flown: u64,
    /// [`Sweep::run_key`]: what an output directory's results depend on.
    pub run_key: String,
}

/// A series of [`SweepInfo`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InfoSeries {
    /// Display name.
    pub name: String,
    /// Scorer.
    pub scorer: Scorer,
}

/// A point of [`SweepInfo`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InfoPoint {
    /// Point index.
    pub point: usize,
    /// Swept value.
    pub x: String,
    /// Fingerprint of the point's configuration (the worlds).
    pub config_fingerprint: String,
    /// Fingerprint of each series' configuration.
    pub series_fingerprints: Vec<String>,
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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileToml {
    figure: String,
    title: String,
    #[serde(default)]
    caption: String,
    x_label: String,
    #[serde(default = "default_y_label")]
    y_label: String,
    seed: u64,
    n: u64,
    quick_n: u64,
    error_bars: f64,
    reference: String,
    #[serde(default)]
    chart: Option<String>,
    sweep: SweptToml,
    #[serde(default)]
    base: Table,
    #[serde(default)]
    series: Vec<SeriesToml>,
}

fn default_y_label() -> String {
    "Success Percent [%]".to_string()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweptToml {
    paths: Vec<String>,
    values: Vec<Value>,
    #[serde(default)]
    labels: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SeriesToml {
    name: String,
    scorer: String,
    #[serde(default)]
    color: Option<String>,
    #[serde(default)]
    marker: Option<String>,
    #[serde(default)]
    overrides: Table,
}

/// The leaves of a TOML table as `(dotted path, value)`, in key order.
fn flatten(prefix: &str, table: &Table, out: &mut Vec<(String, Value)>) {
    for (key, value) in table {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        match value {
            Value::Table(t) => flatten(&path, t, out),
            other => out.push((path, other.clone())),
        }
    }
}

fn is_swept(v: &Value) -> bool {
    matches!(v, Value::String(s) if s == SWEPT_VALUE)
}

fn marker_by_name(name: &str) -> Option<Marker> {
    Some(match name {
        "triangle" => Marker::Triangle { heading: std::f64::consts::FRAC_PI_2 },
        "dot" => Marker::Dot,
        "ring" => Marker::Ring,
        "square" => Marker::Square,
        "cross" => Marker::Cross,
        "circled_cross" => Marker::CircledCross,
        _ => return None,
    })
}

/// The marker names a series may use.
pub const MARKERS: [&str; 6] = ["triangle", "dot", "ring", "square", "cross", "circled_cross"];

fn ending_name(e: Ending) -> &'static str {
    match e {
        Ending::Arrived => "arrived",
        Ending::Budget => "budget",
        Ending::Extinct => "extinct",
    }
}

fn ending_by_name(s: &str) -> Option<Ending> {
    match s {
        "arrived" => Some(Ending::Arrived),
        "budget" => Some(Ending::Budget),
        "extinct" => Some(Ending::Extinct),
        _ => None,
    }
}

fn csv_writer() -> csv::Writer<Vec<u8>> {
    csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new())
}

fn csv_finish(w: csv::Writer<Vec<u8>>, origin: &str) -> Result<String, SweepError> {
    let bytes = w.into_inner().map_err(|e| SweepError::Records { origin: origin.into(), message: e.to_string() })?;
    String::from_utf8(bytes).map_err(|e| SweepError::Records { origin: origin.into(), message: e.to_string() })
}

fn opt(v: Option<usize>) -> String {
    v.map(|r| r.to_string()).unwrap_or_default()
}

impl MissionRow {
    /// The row's fields in [`MISSION_COLUMNS`] order. Floats are written in
    /// Rust's shortest round-trip form, so [`parse_missions_csv`] gives the
    /// record back bit for bit; a rank that does not exist is empty.
    pub fn fields(&self) -> Vec<String> {
        let r = &self.record;
        let ScoreTerms { mahalanobis, matches, negative } = r.ml_terms;
        let Diagnostics {
            children,
            gate_failures,
            joint_failures,
            joint_rejections,
            assignment_cap_hits,
            non_finite_scores,
            min_score_prunes,
            bhattacharyya_prunes,
            bhattacharyya_failures,
            cap_prunes,
            update_failures,
        } = r.diagnostics;
        vec![
            self.point.to_string(),
            self.x.clone(),
            self.series.clone(),
            r.scorer.name().to_string(),
            r.mission.to_string(),
            u8::from(r.success).to_string(),
            r.final_distance.to_string(),
            r.steps.to_string(),
            r.seek_steps.to_string(),
            ending_name(r.ending).to_string(),
            r.max_hypotheses.to_string(),
            r.final_hypotheses.to_string(),
            u8::from(r.true_hypothesis_survived).to_string(),
            opt(r.true_hypothesis_rank),
            opt(r.consistent_hypothesis_rank),
            r.detections.to_string(),
            mahalanobis.to_string(),
            matches.to_string(),
            negative.to_string(),
            children.to_string(),
            gate_failures.to_string(),
            joint_failures.to_string(),
            joint_rejections.to_string(),
            assignment_cap_hits.to_string(),
            non_finite_scores.to_string(),
            min_score_prunes.to_string(),
            bhattacharyya_prunes.to_string(),
            bhattacharyya_failures.to_string(),
            cap_prunes.to_string(),
            update_failures.to_string(),
            r.survey_detections.to_string(),
            r.seek_detections.to_string(),
            r.survey_steps.to_string(),
            r.survey_steps_seeing.to_string(),
        ]
    }

    /// The row as one CSV line (without the line end), as in the per-mission CSV.
    ///
    /// # Errors
    /// [`SweepError::Records`] should the CSV writer fail (it writes to memory).
    pub fn csv_line(&self) -> Result<String, SweepError> {
        let mut w = csv_writer();
        w.write_record(self.fields())
            .map_err(|e| SweepError::Records { origin: "row".into(), message: e.to_string() })?;
        Ok(csv_finish(w, "row")?.trim_end_matches('\n').to_string())
    }
}

/// Writes per-mission rows as CSV: the [`MISSION_COLUMNS`] header, then one line per row.
///
/// # Errors
/// [`SweepError::Records`] should the CSV writer fail.
pub fn missions_csv(rows: &[MissionRow]) -> Result<String, SweepError> {
    let mut w = csv_writer();
    let err = |e: csv::Error| SweepError::Records { origin: "missions".into(), message: e.to_string() };
    w.write_record(MISSION_COLUMNS).map_err(err)?;
    for row in rows {
        w.write_record(row.fields()).map_err(err)?;
    }
    csv_finish(w, "missions")
}

/// Reads a per-mission CSV ([`MISSION_COLUMNS`]; lines starting with `#` are
/// skipped). `origin` names the text in messages.
///
/// # Errors
/// [`SweepError::Records`] naming the line, column and value that cannot be read.
pub fn parse_missions_csv(text: &str, origin: &str) -> Result<Vec<MissionRow>, SweepError> {
    let fail = |message: String| SweepError::Records { origin: origin.to_string(), message };
    let mut reader = csv::ReaderBuilder::new().comment(Some(b'#')).has_headers(true).from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| fail(e.to_string()))?.clone();
    if header.iter().ne(MISSION_COLUMNS.iter().copied()) {
        return Err(fail(format!(
            "the header is '{}', expected '{}'",
            header.iter().collect::<Vec<_>>().join(","),
            MISSION_COLUMNS.join(",")
        )));
    }
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| fail(e.to_string()))?;
        let line = record.position().map_or(0, csv::Position::line);
        let get = |i: usize| record.get(i).unwrap_or("");
        let bad = |i: usize, what: &str| fail(format!("line {line}: {} = '{}': {what}", MISSION_COLUMNS[i], get(i)));
        macro_rules! num {
            ($i:expr, $t:ty) => {
                get($i).parse::<$t>().map_err(|_| bad($i, concat!("expected ", stringify!($t))))?
            };
        }
        let flag = |i: usize| match get(i) {
            "0" => Ok(false),
            "1" => Ok(true),
            _ => Err(bad(i, "expected 0 or 1")),
        };
        let rank = |i: usize| match get(i) {
            "" => Ok(None),
            s => s.parse::<usize>().map(Some).map_err(|_| bad(i, "expected a rank or nothing")),
        };
        let scorer: Scorer = get(3).parse().map_err(|e: String| bad(3, &e))?;
        let ending = ending_by_name(get(9)).ok_or_else(|| bad(9, "expected arrived, budget or extinct"))?;
        let record = MissionRecord {
            mission: num!(4, u64),
            scorer,
            success: flag(5)?,
            final_distance: num!(6, f64),
            steps: num!(7, u32),
            seek_steps: num!(8, u32),
            ending,
            max_hypotheses: num!(10, usize),
            final_hypotheses: num!(11, usize),
            true_hypothesis_survived: flag(12)?,
            true_hypothesis_rank: rank(13)?,
            consistent_hypothesis_rank: rank(14)?,
            detections: num!(15, u32),
            survey_detections: num!(30, u32),
            seek_detections: num!(31, u32),
            survey_steps: num!(32, u32),
            survey_steps_seeing: num!(33, u32),
            ml_terms: ScoreTerms { mahalanobis: num!(16, f64), matches: num!(17, u32), negative: num!(18, f64) },
            diagnostics: Diagnostics {
                children: num!(19, u64),
                gate_failures: num!(20, u64),
                joint_failures: num!(21, u64),
                joint_rejections: num!(22, u64),
                assignment_cap_hits: num!(23, u64),
                non_finite_scores: num!(24, u64),
                min_score_prunes: num!(25, u64),
                bhattacharyya_prunes: num!(26, u64),
                bhattacharyya_failures: num!(27, u64),
                cap_prunes: num!(28, u64),
                update_failures: num!(29, u64),
            },
        };
        rows.push(MissionRow { point: num!(0, usize), x: get(1).to_string(), series: get(2).to_string(), record });
    }
    Ok(rows)
}

impl Sweep {
    /// Reads and checks a sweep file; its stem names the outputs.
    ///
    /// # Errors
    /// [`SweepError::Read`] when it cannot be read; otherwise as [`Sweep::from_toml_str`].
    pub fn from_file(path: &Path) -> Result<Sweep, SweepError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SweepError::Read { path: path.display().to_string(), reason: e.to_string() })?;
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "sweep".into());
        Sweep::from_toml_str(&text, &name, &path.display().to_string())
    }

    /// Parses and checks a sweep. `name` names the outputs (`fig4-4`),
    /// `origin` the file in messages.
    ///
    /// # Errors
    /// [`SweepError::Syntax`] for bad TOML, an unknown key or a wrong type;
    /// [`SweepError::Invalid`] naming the key and value for: `n` or
    /// `quick_n` = 0, a non-positive `error_bars`, no series, an empty or
    /// duplicate series name, an unknown scorer or marker, a `reference`
    /// that names no series, empty or mixed `sweep.values`, an unknown
    /// swept path, a value the configuration rejects, a `[base]` or series
    /// override of a key the configuration does not have, a series override
    /// of `world`, `robot`, `sensor` or the survey, and `"$x"` where there
    /// is no swept value.
    pub fn from_toml_str(text: &str, name: &str, origin: &str) -> Result<Sweep, SweepError> {
        let file = origin.to_string();
        let invalid = |key: &str, value: &dyn fmt::Display, rule: &dyn fmt::Display| SweepError::Invalid {
            file: file.clone(),
            key: key.to_string(),
            value: value.to_string(),
            rule: rule.to_string(),
        };
        let raw: FileToml = toml::from_str(text)
            .map_err(|e| SweepError::Syntax { file: file.clone(), message: e.to_string().trim_end().to_string() })?;
        if raw.n == 0 {
            return Err(invalid("n", &0, &"must be >= 1"));
        }
        if raw.quick_n == 0 {
            return Err(invalid("quick_n", &0, &"must be >= 1"));
        }
        if !(raw.error_bars > 0.0 && raw.error_bars.is_finite()) {
            return Err(invalid("error_bars", &raw.error_bars, &"must be finite and > 0 (bars span ± error_bars·σ)"));
        }
        let chart = match raw.chart.as_deref() {
            None | Some("lines") => ChartKind::Lines,
            Some("bars") => ChartKind::Bars,
            Some(other) => return Err(invalid("chart", &Value::from(other), &"expected \"lines\" or \"bars\"")),
        };

        // The base configuration.
        let mut base_leaves = Vec::new();
        flatten("", &raw.base, &mut base_leaves);
        let mut base = Config::baseline();
        for (path, value) in base_leaves {
            let key = format!("base.{path}");
            if is_swept(&value) {
                return Err(invalid(&key, &value, &"\"$x\" (the swept value) is allowed in series overrides only"));
            }
            base = base.with_override(&path, value.clone()).map_err(|e| invalid(&key, &value, &e))?;
        }

        // The swept values.
        let sw = &raw.sweep;
        if sw.values.is_empty() {
            return Err(invalid("sweep.values", &"[]", &"must name at least one value"));
        }
        if sw.paths.is_empty() && sw.values.len() > 1 {
            return Err(invalid(
                "sweep.paths",
                &"[]",
                &format!("must name a configuration path to sweep {} values", sw.values.len()),
            ));
        }
        for (i, path) in sw.paths.iter().enumerate() {
            let key = format!("sweep.paths[{i}]");
            let v = Value::from(path.as_str());
            match base.get_path(path) {
                Ok(Value::Table(_)) => return Err(invalid(&key, &v, &"is a table; name one key of it")),
                Ok(_) => {}
                Err(e) => return Err(invalid(&key, &v, &e)),
            }
            if let Some(j) = sw.paths[..i].iter().position(|p| p == path) {
                return Err(invalid(&key, &v, &format!("repeats sweep.paths[{j}]")));
            }
        }
        if !sw.labels.is_empty() && sw.labels.len() != sw.values.len() {
            return Err(invalid(
                "sweep.labels",
                &format!("[{} labels]", sw.labels.len()),
                &format!("must have one label per value ({} values)", sw.values.len()),
            ));
        }
        let numeric = |v: &Value| matches!(v, Value::Integer(_) | Value::Float(_));
        let all_numeric = numeric(&sw.values[0]);
        let mut xs = Vec::with_capacity(sw.values.len());
        for (i, v) in sw.values.iter().enumerate() {
            let key = format!("sweep.values[{i}]");
            if numeric(v) != all_numeric {
                return Err(invalid(
                    &key,
                    v,
                    &"mixes numbers and categories; a sweep's values are all numbers or all categories",
                ));
            }
            let x = match v {
                Value::Integer(k) => XValue::Number(*k as f64),
                Value::Float(f) if f.is_finite() => XValue::Number(*f),
                Value::Float(_) => return Err(invalid(&key, v, &"must be finite")),
                Value::String(s) => XValue::Category(s.clone()),
                Value::Boolean(_) => XValue::Category(v.to_string()),
                _ => return Err(invalid(&key, v, &"must be a number, a string or a boolean")),
            };
            if let Some(j) = xs.iter().position(|y| *y == x) {
                return Err(invalid(&key, v, &format!("repeats sweep.values[{j}]")));
            }
            xs.push(x);
        }

        // The series.
        if raw.series.is_empty() {
            return Err(invalid("series", &"[]", &"must name at least one series ([[series]] name = …, scorer = …)"));
        }
        let mut series = Vec::with_capacity(raw.series.len());
        for (i, s) in raw.series.iter().enumerate() {
            let key = |k: &str| format!("series[{i}].{k}");
            if s.name.trim().is_empty() {
                return Err(invalid(&key("name"), &Value::from(s.name.as_str()), &"must not be empty"));
            }
            if let Some(j) = raw.series[..i].iter().position(|t| t.name == s.name) {
                return Err(invalid(&key("name"), &Value::from(s.name.as_str()), &format!("repeats series[{j}].name")));
            }
            let scorer: Scorer =
                s.scorer.parse().map_err(|e: String| invalid(&key("scorer"), &Value::from(s.scorer.as_str()), &e))?;
            let marker = match &s.marker {
                None => [Marker::Triangle { heading: std::f64::consts::FRAC_PI_2 }, Marker::Dot, Marker::Square][i % 3],
                Some(m) => marker_by_name(m).ok_or_else(|| {
                    invalid(
                        &key("marker"),
                        &Value::from(m.as_str()),
                        &format!("expected one of {}", MARKERS.join(", ")),
                    )
                })?,
            };
            let color = match &s.color {
                None => PALETTE[i % PALETTE.len()].to_string(),
                Some(c) if !c.is_empty() && c.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '#') => c.clone(),
                Some(c) => {
                    return Err(invalid(
                        &key("color"),
                        &Value::from(c.as_str()),
                        &"expected a colour like \"#d62728\" or \"red\"",
                    ));
                }
            };
            let mut leaves = Vec::new();
            flatten("", &s.overrides, &mut leaves);
            let mut overrides = Vec::with_capacity(leaves.len());
            for (path, value) in leaves {
                let k = key(&format!("overrides.{path}"));
                let table = path.split('.').next().unwrap_or("");
                if FORBIDDEN_SERIES_TABLES.contains(&table) || FORBIDDEN_SERIES_KEYS.contains(&path.as_str()) {
                    return Err(invalid(
                        &k,
                        &value,
                        &"a series may not change the world, robot, sensor or survey (the series at a point fly the same worlds); put it in [base] or sweep it",
                    ));
                }
                if let Err(e) = base.get_path(&path) {
                    return Err(invalid(&k, &value, &e));
                }
                if is_swept(&value) {
                    if sw.paths.is_empty() {
                        return Err(invalid(&k, &value, &"there is no swept value: [sweep] paths is empty"));
                    }
                    overrides.push((path, Override::Swept));
                } else {
                    overrides.push((path, Override::Value(value)));
                }
            }
            series.push(SeriesSpec { name: s.name.clone(), scorer, color, marker, overrides });
        }
        let reference = series.iter().position(|s| s.name == raw.reference).ok_or_else(|| {
            let names: Vec<&str> = series.iter().map(|s| s.name.as_str()).collect();
            invalid(
                "reference",
                &Value::from(raw.reference.as_str()),
                &format!("names no series (series: {})", names.join(", ")),
            )
        })?;

        // The points.
        let mut points = Vec::with_capacity(xs.len());
        for (i, (x, value)) in xs.into_iter().zip(&sw.values).enumerate() {
            let key = format!("sweep.values[{i}]");
            let mut config = base.clone();
            for path in &sw.paths {
                config = config.with_override(path, value.clone()).map_err(|e| invalid(&key, value, &e))?;
            }
            let mut configs = Vec::with_capacity(series.len());
            for (s, spec) in series.iter().enumerate() {
                let mut c = config.clone();
                for (path, ov) in &spec.overrides {
                    let v = match ov {
                        Override::Swept => value.clone(),
                        Override::Value(v) => v.clone(),
                    };
                    c = c.with_override(path, v.clone()).map_err(|e| {
                        invalid(&format!("series[{s}].overrides.{path}"), &v, &format!("at point {i} (x = {x}): {e}"))
                    })?;
                }
                configs.push(c);
            }
            let label = sw.labels.get(i).cloned().unwrap_or_else(|| x.to_string());
            points.push(Point { index: i, x, label, config, series: configs });
        }
        let file_name = Path::new(origin).file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        Ok(Sweep {
            name: name.to_string(),
            origin: file,
            file_name,
            text: text.to_string(),
            hash: fnv1a64(text.as_bytes()),
            figure: raw.figure,
            title: raw.title,
            caption: raw.caption,
            x_label: raw.x_label,
            y_label: raw.y_label,
            seed: raw.seed,
            n: raw.n,
            quick_n: raw.quick_n,
            error_bars: raw.error_bars,
            chart,
            paths: sw.paths.clone(),
            reference,
            series,
            base,
            points,
        })
    }

    /// Whether the swept values are categories.
    pub fn is_categorical(&self) -> bool {
        self.points.iter().any(|p| matches!(p.x, XValue::Category(_)))
    }

    /// The title with `{n}` replaced by `n`.
    pub fn title_for(&self, n: u64) -> String {
        self.title.replace("{n}", &n.to_string())
    }

    /// Missions flown (one per mission, point and series) for `n` missions
    /// per point, shard `shard`, at `points` points.
    pub fn flights(&self, points: usize, n: u64, shard: Shard) -> u64 {
        shard.missions(n).len() as u64 * points as u64 * self.series.len() as u64
    }

    /// Flies `missions` of point `point` with every series, in parallel.
    /// `progress(k)` is called (from any thread) each time `k` more flights
    /// are done. Rows come back series by series, missions in the order given.
    ///
    /// # Errors
    /// [`SweepError::Mission`] for the first failure in mission order (a
    /// configuration that passed [`Sweep::from_toml_str`] should not fail).
    pub fn run_point(
        &self,
        point: usize,
        missions: &[u64],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<MissionRow>, SweepError> {
        self.run_point_until(point, missions, progress, &AtomicBool::new(false))
    }

    /// [`Sweep::run_point`], stopping early once `stop` is raised (by a
    /// Ctrl-C handler, say): missions not yet started are skipped, those in
    /// flight finish, and the point's rows are dropped, so what a caller keeps
    /// is always whole points. The rows of a point that does finish are the
    /// same bytes as [`Sweep::run_point`]'s.
    ///
    /// # Errors
    /// As [`Sweep::run_point`], and [`SweepError::Interrupted`] when `stop`
    /// was raised before every mission was flown.
    pub fn run_point_until(
        &self,
        point: usize,
        missions: &[u64],
        progress: &(dyn Fn(u64) + Sync),
        stop: &AtomicBool,
    ) -> Result<Vec<MissionRow>, SweepError> {
        let p = self.points.get(point).ok_or_else(|| SweepError::Records {
            origin: self.origin.clone(),
            message: format!("no point {point}: the sweep has {} points", self.points.len()),
        })?;
        let fail = |s: usize, source: crate::ExperimentError| SweepError::Mission {
            file: self.origin.clone(),
            point,
            x: p.x.to_string(),
            series: self.series[s].name.clone(),
            source: Box::new(source),
        };
        let mut preps = Vec::with_capacity(self.series.len());
        for (s, config) in p.series.iter().enumerate() {
            preps.push(Prepared::new(config.clone()).map_err(|e| fail(s, e))?);
        }
        let flights = self.series.len() as u64;
        let flown = AtomicU64::new(0);
        let per_mission: Vec<Result<Vec<MissionRecord>, SweepError>> = missions
            .par_iter()
            .map(|&m| {
                if stop.load(Ordering::Relaxed) {
                    return Err(SweepError::Interrupted {
                        point,
                        flown: flown.load(Ordering::Relaxed),
                        missions: missions.len() as u64,
                    });
                }
                let seed = MissionSeed { master: self.seed, mission: m };
                let world = sample_world(&p.config, &seed);
                let mut out = Vec::with_capacity(self.series.len());
                for (s, (spec, prep)) in self.series.iter().zip(&preps).enumerate() {
                    out.push(fly(prep, &world, &seed, spec.scorer, false).map_err(|e| fail(s, e))?.0);
                }
                progress(flights);
                flown.fetch_add(1, Ordering::Relaxed);
                Ok(out)
            })
            .collect();
        if stop.load(Ordering::Relaxed) && per_mission.iter().any(Result::is_err) {
            // Report the interruption, not a mission error it may hide.
            return Err(SweepError::Interrupted {
                point,
                flown: flown.load(Ordering::Relaxed),
                missions: missions.len() as u64,
            });
        }
        let mut per_mission = per_mission.into_iter().collect::<Result<Vec<_>, _>>()?;
        let x = p.x.to_string();
        let mut rows = Vec::with_capacity(missions.len() * self.series.len());
        for (s, spec) in self.series.iter().enumerate() {
            for records in &mut per_mission {
                let record = std::mem::replace(&mut records[s], placeholder());
                rows.push(MissionRow { point, x: x.clone(), series: spec.name.clone(), record });
            }
        }
        Ok(rows)
    }

    /// Flies shard `shard` of `n` missions at every point ([`Sweep::run_point`] in turn).
    ///
    /// # Errors
    /// As [`Sweep::run_point`].
    pub fn run(&self, n: u64, shard: Shard, progress: &(dyn Fn(u64) + Sync)) -> Result<Vec<MissionRow>, SweepError> {
        let missions = shard.missions(n);
        let mut rows = Vec::new();
        for point in 0..self.points.len() {
            rows.extend(self.run_point(point, &missions, progress)?);
        }
        Ok(rows)
    }

    /// The key of a point checkpoint: a hash of everything its records
    /// depend on (seed, swept value, each series' name, scorer and
    /// configuration fingerprint).
    pub fn point_key(&self, point: usize) -> String {
        let Some(p) = self.points.get(point) else { return String::new() };
        let mut s = format!("seed={}\npoint={point}\nx={}\n", self.seed, p.x);
        for (spec, config) in self.series.iter().zip(&p.series) {
            s.push_str(&format!("series={}|{}|{}\n", spec.name, spec.scorer.name(), config.fingerprint()));
        }
        fnv1a64(s.as_bytes())
    }

    /// The header of point `point`'s checkpoint for `n` missions, shard `shard`, `rows` rows.
    pub fn point_header(&self, point: usize, n: u64, shard: Shard, rows: u64) -> PointHeader {
        let p = self.points.get(point);
        PointHeader {
            format: POINT_FORMAT.to_string(),
            figure: self.name.clone(),
            sweep_hash: self.hash.clone(),
            point,
            x: p.map(|p| p.x.to_string()).unwrap_or_default(),
            point_key: self.point_key(point),
            fingerprints: p.map(|p| p.series.iter().map(Config::fingerprint).collect()).unwrap_or_default(),
            seed: self.seed,
            n,
            shard,
            rows,
        }
    }

    /// A point checkpoint file: `# ` and the [`PointHeader`] as JSON on the
    /// first line, then the per-mission CSV of `rows`.
    ///
    /// # Errors
    /// [`SweepError::Records`] should writing fail.
    pub fn point_file(&self, point: usize, n: u64, shard: Shard, rows: &[MissionRow]) -> Result<String, SweepError> {
        let header = self.point_header(point, n, shard, rows.len() as u64);
        let json = serde_json::to_string(&header)
            .map_err(|e| SweepError::Records { origin: self.origin.clone(), message: e.to_string() })?;
        Ok(format!("# {json}\n{}", missions_csv(rows)?))
    }

    /// Reads a point checkpoint back for resuming: its rows when the file is
    /// complete and was written for this point, seed, `n`, shard and these
    /// series configurations; otherwise why not.
    ///
    /// # Errors
    /// A reason the file cannot be used (the point is then flown again).
    pub fn read_point_file(&self, point: usize, n: u64, shard: Shard, text: &str) -> Result<Vec<MissionRow>, String> {
        let first = text.lines().next().unwrap_or("");
        let json = first.strip_prefix("# ").ok_or("no header line")?;
        let header: PointHeader = serde_json::from_str(json).map_err(|e| format!("unreadable header: {e}"))?;
        let missions = shard.missions(n);
        let expected = self.point_header(point, n, shard, (missions.len() * self.series.len()) as u64);
        let differs = |what: &str, a: &dyn fmt::Display, b: &dyn fmt::Display| format!("{what} is {a}, now {b}");
        if header.format != expected.format {
            return Err(differs("format", &header.format, &expected.format));
        }
        if header.point != expected.point || header.figure != expected.figure {
            return Err(format!("written for {} point {}", header.figure, header.point));
        }
        if header.seed != expected.seed {
            return Err(differs("seed", &header.seed, &expected.seed));
        }
        if header.n != expected.n {
            return Err(differs("n", &header.n, &expected.n));
        }
        if header.shard != expected.shard {
            return Err(differs("shard", &header.shard, &expected.shard));
        }
        if header.point_key != expected.point_key {
            return Err("the series or their configurations changed".to_string());
        }
        let rows = parse_missions_csv(text, "checkpoint").map_err(|e| e.to_string())?;
        if rows.len() as u64 != expected.rows || header.rows != expected.rows {
            return Err(format!("{} rows, expected {}", rows.len(), expected.rows));
        }
        let p = &self.points[point];
        let x = p.x.to_string();
        let mut k = 0;
        for spec in &self.series {
            for &m in &missions {
                let r = &rows[k];
                if r.point != point
                    || r.x != x
                    || r.series != spec.name
                    || r.record.scorer != spec.scorer
                    || r.record.mission != m
                {
                    return Err(format!("row {} is not mission {m} of series '{}'", k + 1, spec.name));
                }
                k += 1;
            }
        }
        Ok(rows)
    }

    /// The file stem of shard `shard`'s outputs: `fig4-4.shard-1-of-3`.
    pub fn shard_stem(&self, shard: Shard) -> String {
        format!("{}.{}", self.name, shard.tag())
    }

    /// The header of shard `shard` with `rows` rows, `n` missions per point.
    pub fn shard_header(&self, n: u64, shard: Shard, rows: u64) -> ShardHeader {
        ShardHeader {
            format: SHARD_FORMAT.to_string(),
            figure: self.name.clone(),
            sweep_file: self.file_name.clone(),
            sweep_hash: self.hash.clone(),
            n,
            seed: self.seed,
            shard,
            points: self.points.len(),
            rows,
            missions_csv: format!("{}.missions.csv", self.shard_stem(shard)),
            sweep_text: self.text.clone(),
            run_key: self.run_key(n),
        }
    }

    /// The configuration hash of a run of `n` missions per point: a hash of
    /// `n` and every [`Sweep::point_key`] (seed, swept values, each series'
    /// name, scorer and configuration fingerprint). Two runs with the same
    /// key write the same bytes; an output directory holding another key's
    /// results is refused unless forced (`naps sweep --force`).
    pub fn run_key(&self, n: u64) -> String {
        let mut s = format!("n={n}\n");
        for point in 0..self.points.len() {
            s.push_str(&self.point_key(point));
            s.push('\n');
        }
        fnv1a64(s.as_bytes())
    }

    /// Sorts complete rows into `[point][series][mission]`, checking that
    /// each belongs to this sweep and that every mission `0 .. n` of every
    /// point and series is present exactly once.
    ///
    /// # Errors
    /// [`SweepError::Records`] for a row that does not fit, a duplicate or a missing mission.
    pub fn assemble(&self, n: u64, rows: Vec<MissionRow>) -> Result<Vec<Vec<Vec<MissionRecord>>>, SweepError> {
        let fail = |message: String| SweepError::Records { origin: self.name.clone(), message };
        let n_usize = usize::try_from(n).map_err(|_| fail(format!("n = {n} is too large")))?;
        let mut slots: Vec<Vec<Vec<Option<MissionRecord>>>> =
            self.points.iter().map(|_| self.series.iter().map(|_| vec![None; n_usize]).collect()).collect();
        for row in rows {
            let Some(p) = self.points.get(row.point) else {
                return Err(fail(format!("a row of point {}: the sweep has {} points", row.point, self.points.len())));
            };
            if row.x != p.x.to_string() {
                return Err(fail(format!("a row of point {} has x = {}, the sweep says {}", row.point, row.x, p.x)));
            }
            let Some(s) = self.series.iter().position(|s| s.name == row.series) else {
                return Err(fail(format!("a row of series '{}', which the sweep does not have", row.series)));
            };
            if row.record.scorer != self.series[s].scorer {
                return Err(fail(format!(
                    "series '{}' was flown with {}, the sweep says {}",
                    row.series, row.record.scorer, self.series[s].scorer
                )));
            }
            let m = row.record.mission;
            let slot = usize::try_from(m).ok().and_then(|i| slots[row.point][s].get_mut(i)).ok_or_else(|| {
                fail(format!(
                    "mission {m} of point {}, series '{}': only missions 0..{n} belong to the sweep",
                    row.point, row.series
                ))
            })?;
            if slot.is_some() {
                return Err(fail(format!(
                    "mission {m} of point {}, series '{}' is present twice",
                    row.point, row.series
                )));
            }
            *slot = Some(row.record);
        }
        let mut missing = Vec::new();
        let mut out = Vec::with_capacity(slots.len());
        for (p, per_point) in slots.into_iter().enumerate() {
            let mut series = Vec::with_capacity(per_point.len());
            for (s, per_series) in per_point.into_iter().enumerate() {
                let mut records = Vec::with_capacity(per_series.len());
                for (m, r) in per_series.into_iter().enumerate() {
                    match r {
                        Some(r) => records.push(r),
                        None => missing.push((p, s, m)),
                    }
                }
                series.push(records);
            }
            out.push(series);
        }
        if let Some(&(p, s, m)) = missing.first() {
            return Err(fail(format!(
                "{} missions are missing, the first mission {m} of point {p}, series '{}' (is a shard missing?)",
                missing.len(),
                self.series[s].name
            )));
        }
        Ok(out)
    }

    /// The statistics of assembled records ([`Sweep::assemble`]): per point
    /// and series [`summarize_series`], and each series paired against the
    /// reference with [`compare`].
    pub fn summarize(&self, records: &[Vec<Vec<MissionRecord>>]) -> Vec<PointSummary> {
        let reference = self.series[self.reference].scorer;
        records
            .iter()
            .zip(&self.points)
            .map(|(per_point, p)| {
                let refs: Vec<Vec<&MissionRecord>> = per_point.iter().map(|s| s.iter().collect()).collect();
                let series =
                    self.series.iter().zip(&refs).map(|(spec, rs)| summarize_series(spec.scorer, rs)).collect();
                let paired = self
                    .series
                    .iter()
                    .enumerate()
                    .map(|(s, spec)| {
                        (s != self.reference).then(|| compare(spec.scorer, &refs[s], reference, &refs[self.reference]))
                    })
                    .collect();
                PointSummary { point: p.index, x: p.x.clone(), series, paired }
            })
            .collect()
    }

    /// Everything an unsharded run writes, from complete rows (in any order).
    ///
    /// # Errors
    /// As [`Sweep::assemble`].
    pub fn outputs(&self, n: u64, rows: Vec<MissionRow>) -> Result<SweepOutputs, SweepError> {
        let records = self.assemble(n, rows)?;
        let points = self.summarize(&records);
        let mut sorted = Vec::with_capacity(
            records.len() * self.series.len() * records.first().map_or(0, |r| r.first().map_or(0, Vec::len)),
        );
        for (p, per_point) in records.into_iter().enumerate() {
            let x = self.points[p].x.to_string();
            for (s, per_series) in per_point.into_iter().enumerate() {
                for record in per_series {
                    sorted.push(MissionRow { point: p, x: x.clone(), series: self.series[s].name.clone(), record });
                }
            }
        }
        Ok(SweepOutputs {
            summary_csv: self.summary_csv(&points)?,
            missions_csv: missions_csv(&sorted)?,
            svg: self.svg(n, &points),
            info_json: self.info_json(n)?,
            points,
        })
    }

    /// The summary CSV: [`SUMMARY_COLUMNS`], one row per point and series;
    /// rates as fractions with 6 decimals, the McNemar p in `1.234567e-5`
    /// form, the paired columns empty on the reference's rows.
    ///
    /// # Errors
    /// [`SweepError::Records`] should the CSV writer fail.
    pub fn summary_csv(&self, points: &[PointSummary]) -> Result<String, SweepError> {
        let mut w = csv_writer();
        let err = |e: csv::Error| SweepError::Records { origin: self.name.clone(), message: e.to_string() };
        w.write_record(SUMMARY_COLUMNS).map_err(err)?;
        let f6 = |v: f64| fixed(v, 6);
        for ps in points {
            let p = &self.points[ps.point];
            for (s, (spec, sum)) in self.series.iter().zip(&ps.series).enumerate() {
                let mut row = vec![
                    self.name.clone(),
                    ps.point.to_string(),
                    ps.x.to_string(),
                    spec.name.clone(),
                    spec.scorer.name().to_string(),
                    sum.n.to_string(),
                    sum.successes.to_string(),
                    f6(sum.rate),
                    f6(sum.standard_error),
                    f6(sum.wilson_low),
                    f6(sum.wilson_high),
                    f6(self.error_bars * sum.standard_error),
                    f6(sum.mean_final_distance),
                    f6(sum.mean_steps),
                    f6(sum.mean_max_hypotheses),
                    f6(sum.true_survival_rate),
                    f6(sum.true_ml_rate),
                    f6(sum.consistent_survival_rate),
                    f6(sum.consistent_ml_rate),
                    self.series[self.reference].name.clone(),
                ];
                match ps.paired.get(s).and_then(Option::as_ref) {
                    Some(d) => row.extend([
                        f6(d.difference),
                        f6(d.standard_error),
                        f6(d.interval_low),
                        f6(d.interval_high),
                        format!("{:.6e}", d.mcnemar_p),
                        d.table.only_a.to_string(),
                        d.table.only_b.to_string(),
                    ]),
                    None => row.extend(std::iter::repeat_n(String::new(), 7)),
                }
                row.push(p.series[s].fingerprint());
                row.push(self.seed.to_string());
                w.write_record(&row).map_err(err)?;
            }
        }
        csv_finish(w, &self.name)
    }

    /// The plot: success [%] against the swept value, a line (or bars) per
    /// series with ±k·σ error bars, the legend, the title and the caption.
    pub fn svg(&self, n: u64, points: &[PointSummary]) -> String {
        let categorical = self.is_categorical();
        let x_axis = if categorical {
            XAxis::Categorical(self.points.iter().map(|p| p.label.clone()).collect())
        } else {
            XAxis::Numeric
        };
        let series = self
            .series
            .iter()
            .enumerate()
            .map(|(s, spec)| Series {
                name: spec.name.clone(),
                color: Some(spec.color.clone()),
                marker: Some(spec.marker),
                points: points
                    .iter()
                    .map(|ps| {
                        let x = match ps.x {
                            XValue::Number(v) => v,
                            XValue::Category(_) => ps.point as f64,
                        };
                        let sum = &ps.series[s];
                        (x, 100.0 * sum.rate, 100.0 * self.error_bars * sum.standard_error)
                    })
                    .collect(),
            })
            .collect();
        let sigma = format!("±{}σ", self.error_bars);
        let mut caption = self.figure.clone();
        if !self.caption.is_empty() {
            caption.push_str(": ");
            caption.push_str(self.caption.trim());
        }
        caption.push_str(&format!(
            " (error bars {sigma}; n = {n} missions per point and series on paired worlds; seed {}; {})",
            self.seed, self.file_name
        ));
        LineChart {
            title: self.title_for(n),
            x_label: self.x_label.clone(),
            y_label: self.y_label.clone(),
            x_axis,
            y_range: None,
            y_bounds: Some((0.0, 100.0)),
            bars: self.chart == ChartKind::Bars,
            notes: vec![caption],
            series,
        }
        .render(PLOT_WIDTH, PLOT_HEIGHT)
    }

    /// What was run, for `n` missions per point.
    pub fn info(&self, n: u64) -> SweepInfo {
        SweepInfo {
            format: INFO_FORMAT.to_string(),
            figure: self.name.clone(),
            sweep_file: self.file_name.clone(),
            sweep_hash: self.hash.clone(),
            title: self.title_for(n),
            seed: self.seed,
            n,
            error_bars: self.error_bars,
            swept: self.paths.clone(),
            reference: self.series[self.reference].name.clone(),
            series: self.series.iter().map(|s| InfoSeries { name: s.name.clone(), scorer: s.scorer }).collect(),
            points: self
                .points
                .iter()
                .map(|p| InfoPoint {
                    point: p.index,
                    x: p.x.to_string(),
                    config_fingerprint: p.config.fingerprint(),
                    series_fingerprints: p.series.iter().map(Config::fingerprint).collect(),
                })
                .collect(),
            missions_flown: self.flights(self.points.len(), n, Shard::WHOLE),
            run_key: self.run_key(n),
        }
    }

    /// [`Sweep::info`] as pretty JSON with a final newline.
    ///
    /// # Errors
    /// [`SweepError::Records`] should serialisation fail.
    pub fn info_json(&self, n: u64) -> Result<String, SweepError> {
        serde_json::to_string_pretty(&self.info(n))
            .map(|s| s + "\n")
            .map_err(|e| SweepError::Records { origin: self.name.clone(), message: e.to_string() })
    }
}

/// A record to fill a slot that is about to be overwritten.
fn placeholder() -> MissionRecord {
    MissionRecord {
        mission: 0,
        scorer: Scorer::Pos,
        success: false,
        final_distance: 0.0,
        steps: 0,
        seek_steps: 0,
        ending: Ending::Budget,
        max_hypotheses: 0,
        final_hypotheses: 0,
        true_hypothesis_survived: false,
        true_hypothesis_rank: None,
        consistent_hypothesis_rank: None,
        ml_terms: ScoreTerms::default(),
        detections: 0,
        survey_detections: 0,
        seek_detections: 0,
        survey_steps: 0,
        survey_steps_seeing: 0,
        diagnostics: Diagnostics::default(),
    }
}

/// Merges shards of one sweep into the outputs of one unsharded run.
///
/// The shards must carry the same figure, sweep-file hash, `n` and seed;
/// their sweep text must match its hash; each shard's rows must be missions
/// of its share; and together they must hold every mission of every point
/// and series exactly once. Shards may come from different splits (`0/2`
/// with `1/4` and `3/4`) as long as they cover the sweep exactly.
///
/// # Errors
/// [`SweepError::Merge`] naming the shards that disagree, or the duplicate
/// or missing missions; [`SweepError::Records`] for an unreadable CSV.
pub fn merge(shards: &[ShardInput]) -> Result<(Sweep, u64, SweepOutputs), SweepError> {
    let Some(first) = shards.first() else {
        return Err(SweepError::Merge("no shards to merge".to_string()));
    };
    let h0 = &first.header;
    for s in shards {
        let h = &s.header;
        if h.format != SHARD_FORMAT {
            return Err(SweepError::Merge(format!("{}: format '{}', expected '{SHARD_FORMAT}'", s.origin, h.format)));
        }
        let clash = |what: &str, a: &dyn fmt::Display, b: &dyn fmt::Display| {
            SweepError::Merge(format!(
                "{} and {} are not shards of one sweep: {what} {a} and {b}",
                first.origin, s.origin
            ))
        };
        if h.figure != h0.figure {
            return Err(clash("figure", &h0.figure, &h.figure));
        }
        if h.sweep_hash != h0.sweep_hash {
            return Err(clash("sweep-file hash", &h0.sweep_hash, &h.sweep_hash));
        }
        if h.n != h0.n {
            return Err(clash("n", &h0.n, &h.n));
        }
        if h.seed != h0.seed {
            return Err(clash("seed", &h0.seed, &h.seed));
        }
    }
    if fnv1a64(h0.sweep_text.as_bytes()) != h0.sweep_hash {
        return Err(SweepError::Merge(format!(
            "{}: the embedded sweep file does not match its hash {} (edited by hand?)",
            first.origin, h0.sweep_hash
        )));
    }
    let sweep = Sweep::from_toml_str(&h0.sweep_text, &h0.figure, &h0.sweep_file)?;
    let mut rows = Vec::new();
    for s in shards {
        let part = parse_missions_csv(&s.missions_csv, &s.origin)?;
        if part.len() as u64 != s.header.rows {
            return Err(SweepError::Merge(format!(
                "{}: {} rows, its header says {} (truncated?)",
                s.origin,
                part.len(),
                s.header.rows
            )));
        }
        if let Some(r) = part.iter().find(|r| !s.header.shard.contains(r.record.mission)) {
            return Err(SweepError::Merge(format!(
                "{}: mission {} does not belong to shard {}",
                s.origin, r.record.mission, s.header.shard
            )));
        }
        rows.extend(part);
    }
    let outputs = sweep.outputs(h0.n, rows).map_err(|e| SweepError::Merge(e.to_string()))?;
    Ok((sweep, h0.n, outputs))
}
