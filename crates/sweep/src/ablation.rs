//! Ablation: which modelling choice moves which result (docs/ABLATION.md).
//!
//! An ablation file names *rows* — each a set of configuration overrides
//! applied to the baseline, typically one [choice] toggled alone — and
//! *measures* — each a further set of overrides that puts the model in the
//! situation of one contested thesis result (low visibility, high feature σ,
//! another plan, …). Every cell `row ∘ measure` flies the same missions
//! (`MissionSeed { master: seed, mission: i }`, `i < n`) with every scorer,
//! so every comparison is paired: across scorers within a cell, and across
//! rows for a measure. Cells run one after another, missions in parallel;
//! the output bytes depend only on the file, `n` and the seed.
//! [`run_resumable`] keeps each finished cell on disk (`ablation/resume.rs`),
//! so an interrupted ablation resumes into the same bytes.
//!
//! ```toml
//! seed = 1
//! n = 2000
//! scorers = ["pos", "naps"]
//! [[row]]
//! name = "half-angle 11.25°"
//! overrides = { sensor.half_angle_deg = 11.25 }
//! [[measure]]
//! name = "v = 0.2"
//! overrides = { world.visibility = 0.2 }
//! ```

mod resume;

pub use resume::{
    ABLATION_OUTPUTS, AblationDir, AblationRun, CELL_FORMAT, CELLS_DIR, CellEvent, CellHeader, cell_key, run_resumable,
};

use naps_experiment::estimator::Estimator;
use naps_experiment::run::{RunPlan, RunSummary, fly_missions, summarize};
use naps_experiment::tree_config::Prepared;
use naps_scenario::{Config, ConfigError};
use serde::Deserialize;
use std::fmt::Write as _;
use toml::{Table, Value};

/// An ablation file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AblationSpec {
    /// A title for the report.
    #[serde(default)]
    pub title: String,
    /// Master seed.
    pub seed: u64,
    /// Missions per cell and scorer.
    pub n: u64,
    /// Scorers flown in every cell (the first is the reference of the differences).
    pub scorers: Vec<String>,
    /// The rows: choices toggled from the baseline.
    pub row: Vec<Variant>,
    /// The measures: situations of the contested results.
    pub measure: Vec<Variant>,
}

/// A named set of overrides.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Its name.
    pub name: String,
    /// Dotted key paths and values, e.g. `{ sensor.sweeps = 1 }`.
    #[serde(default)]
    pub overrides: Table,
}

/// What can go wrong reading or running an ablation.
#[derive(Debug, thiserror::Error)]
pub enum AblationError {
    /// The file is not a valid ablation.
    #[error("{origin}: {message}")]
    Spec {
        /// The file.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// An override does not make a valid configuration.
    #[error("{origin}: {variant} '{name}': {source}")]
    Config {
        /// The file.
        origin: String,
        /// `row` or `measure`.
        variant: &'static str,
        /// Its name.
        name: String,
        /// The configuration error (boxed: it is large, and every `Result`
        /// of this module would carry its size).
        source: Box<ConfigError>,
    },
    /// Flying a cell failed.
    #[error(transparent)]
    Experiment(#[from] naps_experiment::ExperimentError),
    /// A cell checkpoint or an output could not be written or read.
    #[error(transparent)]
    Files(Box<crate::SweepError>),
    /// The stop flag was raised ([`run_resumable`]): the cell in flight was
    /// discarded, the `kept` cells before it are in their checkpoints.
    #[error("{kept} of {cells} cells finished and kept in {}", dir.display())]
    Interrupted {
        /// Cells finished and kept.
        kept: usize,
        /// Cells in all.
        cells: usize,
        /// Where they are kept.
        dir: std::path::PathBuf,
    },
}

impl AblationError {
    fn from_sweep(e: crate::SweepError) -> Self {
        Self::Files(Box::new(e))
    }
}

/// One cell's result.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Row index.
    pub row: usize,
    /// Measure index.
    pub measure: usize,
    /// The run's summary (series per scorer, paired differences against the first).
    pub summary: RunSummary,
}

/// Parses an ablation file and checks that every cell is a valid configuration.
///
/// # Errors
/// [`AblationError::Spec`] naming the file for bad TOML, an unknown scorer,
/// no rows or measures, or `n = 0`; [`AblationError::Config`] naming the
/// row or measure whose override breaks a rule.
pub fn parse(text: &str, origin: &str) -> Result<(AblationSpec, Vec<Estimator>), AblationError> {
    let spec_err = |message: String| AblationError::Spec { origin: origin.to_string(), message };
    let spec: AblationSpec = toml::from_str(text).map_err(|e| spec_err(e.to_string()))?;
    if spec.n == 0 || spec.row.is_empty() || spec.measure.is_empty() {
        return Err(spec_err("n must be >= 1, with at least one [[row]] and one [[measure]]".into()));
    }
    let scorers = spec
        .scorers
        .iter()
        .map(|s| s.parse::<Estimator>().map_err(|e| spec_err(format!("scorers: {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    if scorers.is_empty() {
        return Err(spec_err("scorers must name at least one scorer".into()));
    }
    for r in 0..spec.row.len() {
        for m in 0..spec.measure.len() {
            cell_config(&spec, r, m, origin)?;
        }
    }
    Ok((spec, scorers))
}

/// The configuration of cell `(row, measure)`: the baseline, the row's
/// overrides, then the measure's.
///
/// # Errors
/// [`AblationError::Config`] for an override that does not apply.
pub fn cell_config(spec: &AblationSpec, row: usize, measure: usize, origin: &str) -> Result<Config, AblationError> {
    let mut config = Config::baseline();
    for (variant, v) in [("row", &spec.row[row]), ("measure", &spec.measure[measure])] {
        let mut paths = Vec::new();
        flatten(&v.overrides, String::new(), &mut paths);
        for (path, value) in paths {
            config = config.with_override(&path, value).map_err(|source| AblationError::Config {
                origin: origin.to_string(),
                variant,
                name: v.name.clone(),
                source: Box::new(source),
            })?;
        }
    }
    Ok(config)
}

fn flatten(table: &Table, prefix: String, out: &mut Vec<(String, Value)>) {
    for (k, v) in table {
        let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            Value::Table(t) => flatten(t, path, out),
            other => out.push((path, other.clone())),
        }
    }
}

/// Flies every cell with `n` missions (the file's unless given); `progress`
/// is told each cell as it starts.
///
/// # Errors
/// As [`cell_config`], or the first mission failure.
pub fn run(
    spec: &AblationSpec,
    scorers: &[Estimator],
    n: u64,
    origin: &str,
    progress: &dyn Fn(usize, usize, &str),
) -> Result<Vec<Cell>, AblationError> {
    let mut cells = Vec::new();
    for m in 0..spec.measure.len() {
        for r in 0..spec.row.len() {
            progress(
                cells.len(),
                spec.row.len() * spec.measure.len(),
                &format!("{} × {}", spec.row[r].name, spec.measure[m].name),
            );
            let prep = Prepared::new(cell_config(spec, r, m, origin)?)?;
            let plan = RunPlan { seed: spec.seed, first: 0, count: n, scorers: scorers.to_vec() };
            let records = fly_missions(&prep, &plan, &|_| {})?;
            cells.push(Cell { row: r, measure: m, summary: summarize(&prep, &plan, &records) });
        }
    }
    Ok(cells)
}

/// The columns of the ablation CSV.
pub const CSV_COLUMNS: [&str; 14] = [
    "measure",
    "row",
    "scorer",
    "n",
    "successes",
    "rate",
    "wilson_low",
    "wilson_high",
    "difference",
    "difference_low",
    "difference_high",
    "mcnemar_p",
    "survey_seeing_rate",
    "config_fingerprint",
];

/// One line per cell and scorer; the difference columns are against the
/// first scorer (empty for it).
pub fn to_csv(spec: &AblationSpec, cells: &[Cell]) -> String {
    let mut out = CSV_COLUMNS.join(",") + "\n";
    let quote = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    for c in cells {
        for s in &c.summary.series {
            let paired = c.summary.paired.iter().find(|p| p.scorer == s.scorer);
            let (d, lo, hi, p) = paired.map_or((String::new(), String::new(), String::new(), String::new()), |p| {
                (
                    p.difference.to_string(),
                    p.interval_low.to_string(),
                    p.interval_high.to_string(),
                    p.mcnemar_p.to_string(),
                )
            });
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{d},{lo},{hi},{p},{},{}",
                quote(&spec.measure[c.measure].name),
                quote(&spec.row[c.row].name),
                s.scorer.name(),
                s.n,
                s.successes,
                s.rate,
                s.wilson_low,
                s.wilson_high,
                s.survey_seeing_rate,
                c.summary.config_fingerprint
            );
        }
    }
    out
}

/// A Markdown table per measure: each row's rate per scorer, the paired
/// differences against the first scorer with 95 % intervals, and the share
/// of survey steps that saw a feature.
pub fn to_markdown(spec: &AblationSpec, cells: &[Cell]) -> String {
    let mut out = String::new();
    for (m, measure) in spec.measure.iter().enumerate() {
        let _ = writeln!(out, "### {}\n", measure.name);
        let Some(first) = cells.iter().find(|c| c.measure == m) else { continue };
        let names: Vec<&str> = first.summary.series.iter().map(|s| s.scorer.name()).collect();
        let mut header = String::from("| row |");
        let mut rule = String::from("|---|");
        for n in &names {
            let _ = write!(header, " {n} |");
            rule.push_str("---|");
        }
        for p in &first.summary.paired {
            let _ = write!(header, " {} − {} [95 % CI] |", p.scorer.name(), p.reference.name());
            rule.push_str("---|");
        }
        header.push_str(" survey steps seeing |");
        rule.push_str("---|");
        let _ = writeln!(out, "{header}\n{rule}");
        for c in cells.iter().filter(|c| c.measure == m) {
            let mut line = format!("| {} |", spec.row[c.row].name);
            for s in &c.summary.series {
                let _ = write!(line, " {:.1} % |", 100.0 * s.rate);
            }
            for p in &c.summary.paired {
                let _ = write!(
                    line,
                    " {:+.1} [{:+.1}, {:+.1}] |",
                    100.0 * p.difference,
                    100.0 * p.interval_low,
                    100.0 * p.interval_high
                );
            }
            let seeing = c.summary.series.first().map_or(0.0, |s| s.survey_seeing_rate);
            let _ = write!(line, " {:.0} % |", 100.0 * seeing);
            let _ = writeln!(out, "{line}");
        }
        let _ = writeln!(out, "\nn = {} missions per cell and scorer, seed {}.\n", first.summary.missions, spec.seed);
    }
    out
}

/// One dot of the forest plot: a cell's first paired difference and its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dot {
    /// Row index.
    pub row: usize,
    /// Measure index.
    pub measure: usize,
    /// The difference (fraction).
    pub difference: f64,
    /// Low end of its interval.
    pub low: f64,
    /// High end of its interval.
    pub high: f64,
}

/// The dots of the cells: each cell's first paired difference.
pub fn dots(cells: &[Cell]) -> Vec<Dot> {
    cells
        .iter()
        .filter_map(|c| {
            let p = c.summary.paired.first()?;
            Some(Dot {
                row: c.row,
                measure: c.measure,
                difference: p.difference,
                low: p.interval_low,
                high: p.interval_high,
            })
        })
        .collect()
}

/// The dots of an `ablation.csv` written by [`to_csv`] for `spec` (the
/// lines with a difference; names matched to the spec's rows and measures),
/// so a plot can be redrawn without flying again.
///
/// # Errors
/// [`AblationError::Spec`] naming the line that does not fit the spec.
pub fn dots_from_csv(spec: &AblationSpec, text: &str, origin: &str) -> Result<Vec<Dot>, AblationError> {
    let fail = |line: u64, message: String| AblationError::Spec {
        origin: origin.to_string(),
        message: format!("line {line}: {message}"),
    };
    let mut reader = csv::ReaderBuilder::new().has_headers(true).from_reader(text.as_bytes());
    let mut out = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| fail(e.position().map_or(0, csv::Position::line), e.to_string()))?;
        let line = record.position().map_or(0, csv::Position::line);
        let get = |i: usize| record.get(i).unwrap_or("");
        if get(8).is_empty() {
            continue;
        }
        let measure = spec
            .measure
            .iter()
            .position(|m| m.name == get(0))
            .ok_or_else(|| fail(line, format!("unknown measure '{}'", get(0))))?;
        let row = spec
            .row
            .iter()
            .position(|r| r.name == get(1))
            .ok_or_else(|| fail(line, format!("unknown row '{}'", get(1))))?;
        let num = |i: usize| {
            get(i).parse::<f64>().map_err(|_| fail(line, format!("{} = '{}' is not a number", CSV_COLUMNS[i], get(i))))
        };
        out.push(Dot { row, measure, difference: num(8)?, low: num(9)?, high: num(10)? });
    }
    Ok(out)
}

/// The plot's label for the difference of `scorer` against `reference`.
pub fn difference_label(scorer: Estimator, reference: Estimator) -> String {
    format!("{} − {}, points (95 % CI)", scorer.name(), reference.name())
}

/// A forest plot of the first paired difference (e.g. NAPS − POS) of every
/// row, one panel per measure, with 95 % intervals.
pub fn to_svg(spec: &AblationSpec, cells: &[Cell]) -> String {
    let label = cells
        .first()
        .and_then(|c| c.summary.paired.first())
        .map_or(String::from("difference"), |p| difference_label(p.scorer, p.reference));
    plot(spec, &dots(cells), &label)
}

/// The forest plot of `dots`, with `label` over it.
pub fn plot(spec: &AblationSpec, dots: &[Dot], label: &str) -> String {
    let rows = spec.row.len();
    let panels = spec.measure.len();
    // Labels at 12 px sans-serif: about 6.6 px per character.
    let longest = spec.row.iter().map(|r| r.name.chars().count()).max().unwrap_or(0);
    let left = 20.0 + 6.6 * longest as f64;
    let (panel_w, row_h, top) = (260.0, 22.0, 56.0);
    let width = left + panel_w * panels as f64 + 20.0;
    let height = top + row_h * rows as f64 + 50.0;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    let _ = writeln!(s, "<text x=\"10\" y=\"20\" font-size=\"14\">{}</text>", xml(&spec.title));
    let _ = writeln!(s, "<text x=\"10\" y=\"38\">{}</text>", xml(label));
    for (r, row) in spec.row.iter().enumerate() {
        let y = top + row_h * (r as f64 + 0.5);
        let _ = writeln!(s, "<text x=\"10\" y=\"{:.1}\">{}</text>", y + 4.0, xml(&row.name));
    }
    let span = 30.0; // ± points shown
    for (m, measure) in spec.measure.iter().enumerate() {
        let x0 = left + panel_w * m as f64;
        let to_x = |d: f64| x0 + 10.0 + (panel_w - 20.0) * ((100.0 * d).clamp(-span, span) + span) / (2.0 * span);
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            x0 + panel_w / 2.0,
            top - 6.0,
            xml(&measure.name)
        );
        let zero = to_x(0.0);
        let bottom = top + row_h * rows as f64;
        let _ =
            writeln!(s, "<line x1=\"{zero:.1}\" y1=\"{top}\" x2=\"{zero:.1}\" y2=\"{bottom:.1}\" stroke=\"#888\"/>");
        for tick in [-20.0, -10.0, 10.0, 20.0] {
            let x = to_x(tick / 100.0);
            let _ = writeln!(
                s,
                "<text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\" fill=\"#555\">{tick:+}</text>",
                bottom + 16.0
            );
        }
        for d in dots.iter().filter(|d| d.measure == m) {
            let y = top + row_h * (d.row as f64 + 0.5);
            let (a, b, x) = (to_x(d.low), to_x(d.high), to_x(d.difference));
            let color = if d.low > 0.0 {
                "#1a7f37"
            } else if d.high < 0.0 {
                "#cf222e"
            } else {
                "#444"
            };
            let _ = writeln!(
                s,
                "<line x1=\"{a:.1}\" y1=\"{y:.1}\" x2=\"{b:.1}\" y2=\"{y:.1}\" stroke=\"{color}\" stroke-width=\"2\"/>"
            );
            let _ = writeln!(s, "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"3.5\" fill=\"{color}\"/>");
        }
    }
    s.push_str("</svg>\n");
    s
}

fn xml(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}
