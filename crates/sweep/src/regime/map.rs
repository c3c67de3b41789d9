//! A regime map: one sweep per row, paired NAPS − POS per cell ([`cells`]), its CSV
//! ([`cells_csv`]); the file that names the rows ([`MapSpec`], `fixtures/regime/*.map.toml`).

use super::{RegimeError, csv_field, paired, points, proportion, read_missions, successes};
use crate::MissionRow;
use naps_experiment::stats::{PairedComparison, Proportion, Z95};
use serde::Deserialize;
use std::fmt::Write as _;

/// A regime-map file: the plot's labels, the two series compared and one per-mission CSV per
/// row (paths relative to the working directory, as `naps sweep --out` wrote them).
///
/// ```toml
/// title = "NAPS − POS: visibility × initial σ"
/// x_label = "Initial Position σ coefficient"
/// y_label = "Feature visibility v"
/// reference = "POS"
/// series = "NAPS"
/// [[row]]
/// label = "0.2"
/// missions = "docs/regime/visibility-0.2/visibility-0.2.missions.csv"
/// ```
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    /// Title above the map.
    pub title: String,
    /// The columns' quantity (the rows' sweeps' swept value).
    pub x_label: String,
    /// The rows' quantity.
    pub y_label: String,
    /// The series subtracted (its name in the sweeps, e.g. `POS`).
    pub reference: String,
    /// The series compared against it (e.g. `NAPS`).
    pub series: String,
    /// A difference, in points, at or above which a significant cell is marked as a large gain.
    #[serde(default = "default_gain_mark")]
    pub gain_mark: f64,
    /// Lines of small print under the map.
    #[serde(default)]
    pub notes: Vec<String>,
    /// The rows, bottom to top.
    #[serde(rename = "row")]
    pub rows: Vec<MapRow>,
}

fn default_gain_mark() -> f64 {
    5.0
}

/// One row of a [`MapSpec`].
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapRow {
    /// The row's value, as drawn.
    pub label: String,
    /// Its sweep's per-mission CSV.
    pub missions: String,
}

impl MapSpec {
    /// Parses and checks a regime-map file.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<MapSpec, RegimeError> {
        let spec: MapSpec =
            toml::from_str(text).map_err(|e| RegimeError::Spec { file: origin.to_string(), message: e.to_string() })?;
        let bad = |message: String| RegimeError::Spec { file: origin.to_string(), message };
        if spec.rows.is_empty() {
            return Err(bad("row: at least one [[row]] is needed".into()));
        }
        if spec.reference == spec.series {
            return Err(bad(format!("series = '{}': must differ from reference", spec.series)));
        }
        if !(spec.gain_mark.is_finite() && spec.gain_mark > 0.0) {
            return Err(bad(format!("gain_mark = {}: must be a finite number > 0 (points)", spec.gain_mark)));
        }
        Ok(spec)
    }

    /// Reads every row's records.
    pub fn read_rows(&self) -> Result<Vec<(String, Vec<MissionRow>)>, RegimeError> {
        self.rows.iter().map(|r| Ok((r.label.clone(), read_missions(&r.missions)?))).collect()
    }
}

/// One cell of a regime map.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Row index (0 = bottom).
    pub row: usize,
    /// The row's label.
    pub row_label: String,
    /// Column index (the sweep's point).
    pub column: usize,
    /// The column's swept value, as written by the sweep.
    pub x: String,
    /// The reference series' successes.
    pub reference: Proportion,
    /// The compared series' successes.
    pub series: Proportion,
    /// The compared series against the reference, mission by mission.
    pub paired: PairedComparison,
}

impl Cell {
    /// The paired difference in points, with its 95 % interval.
    pub fn difference_points(&self) -> (f64, f64, f64) {
        let (lo, hi) = self.paired.interval(Z95);
        (100.0 * self.paired.difference(), 100.0 * lo, 100.0 * hi)
    }

    /// Whether the 95 % interval excludes 0.
    pub fn significant(&self) -> bool {
        let (_, lo, hi) = self.difference_points();
        lo > 0.0 || hi < 0.0
    }
}

/// The cells of a map: for every row and every point of its sweep, `series − reference`. Every
/// row must have the same columns (the same x values in the same order).
pub fn cells(rows: &[(String, Vec<MissionRow>)], reference: &str, series: &str) -> Result<Vec<Cell>, RegimeError> {
    let mut out = Vec::new();
    let mut first: Option<Vec<String>> = None;
    for (ri, (label, records)) in rows.iter().enumerate() {
        let pts = points(records);
        let xs: Vec<String> = pts.iter().map(|(_, x)| x.clone()).collect();
        match &first {
            None => first = Some(xs.clone()),
            Some(f) if *f != xs => {
                return Err(RegimeError::Data {
                    origin: format!("row '{label}'"),
                    message: format!("its columns are [{}], the first row's [{}]", xs.join(", "), f.join(", ")),
                });
            }
            Some(_) => {}
        }
        for (ci, (point, x)) in pts.iter().enumerate() {
            let a = successes(records, *point, series);
            let b = successes(records, *point, reference);
            let what = format!("row '{label}', x = {x}: '{series}' against '{reference}'");
            let p = paired(&a, &b, &format!("row '{label}'"), &what)?;
            out.push(Cell {
                row: ri,
                row_label: label.clone(),
                column: ci,
                x: x.clone(),
                reference: proportion(&b),
                series: proportion(&a),
                paired: p,
            });
        }
    }
    Ok(out)
}

/// The columns of [`cells_csv`].
pub const CELL_COLUMNS: [&str; 14] = [
    "row",
    "row_label",
    "column",
    "x",
    "n",
    "reference_rate",
    "series_rate",
    "difference",
    "difference_low",
    "difference_high",
    "mcnemar_p",
    "only_series",
    "only_reference",
    "significant",
];

/// One line per cell: rates and differences as fractions (like the sweeps' CSVs), the 95 %
/// paired interval, McNemar's exact p, the discordant counts, and whether the interval
/// excludes 0.
pub fn cells_csv(cells: &[Cell]) -> String {
    let mut out = CELL_COLUMNS.join(",");
    out.push('\n');
    for c in cells {
        let (lo, hi) = c.paired.interval(Z95);
        let _ = writeln!(
            out,
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6e},{},{},{}",
            c.row,
            csv_field(&c.row_label),
            c.column,
            csv_field(&c.x),
            c.paired.n(),
            c.reference.rate(),
            c.series.rate(),
            c.paired.difference(),
            lo,
            hi,
            c.paired.mcnemar_p_value(),
            c.paired.only_a,
            c.paired.only_b,
            c.significant()
        );
    }
    out
}
