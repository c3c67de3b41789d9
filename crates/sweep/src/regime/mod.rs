//! # Where negative information pays: regime maps, the compute-matched front, why missions fail
//!
//! A user who asks "should I add NI to my tracker, and where does it pay?" needs three answers
//! that no single sweep gives. This module computes them from the per-mission records that
//! `naps sweep` writes (`NAME.missions.csv`, docs/OUTPUT.md), flying nothing itself, so every
//! number it prints can be recomputed from committed files.
//!
//! - **A regime map** ([`map`]): NAPS − POS, paired, over a 2-D grid of situations — one sweep
//!   per row, the sweep's points the columns. Every cell's difference is paired over the same
//!   missions (`d = (b − c)/n`, its interval and McNemar's p: `naps_experiment::stats`); drawn as a
//!   heat map with the cells whose interval excludes 0 outlined and the cells of a large gain
//!   marked ([`draw::heatmap_svg`]).
//! - **The compute-matched front** ([`front`]): success against CPU per mission for each
//!   scorer at several hypothesis caps `H`. A sceptic asks whether POS with more hypotheses
//!   beats NAPS at the same CPU; the answer is a paired difference *at equal cost*: for a point
//!   `a` of one scorer at cost `c`, the other scorer's success is interpolated between its two
//!   points whose costs bracket `c`, `ŝ_i = w·s1_i + (1 − w)·s2_i` with `w = (c2 − c)/(c2 − c1)`,
//!   mission by mission, so `X_i = a_i − ŝ_i` is a paired sample whose mean and standard error
//!   give the interval ([`front::equal_cost`]). No extrapolation: a cost outside the other
//!   scorer's range gets no comparison.
//! - **Why missions fail** ([`taxonomy`]): every failed mission falls into exactly one of
//!   (i) no consistent hypothesis alive at the end, (ii) a consistent one alive but not the ML,
//!   (iii) the ML consistent but the seek missed — read from the record's
//!   `consistent_rank` (a hypothesis that never matched a detection to a feature it did not come
//!   from; `naps_experiment::mission::MissionRecord`); and class (i) split by the rule of the
//!   tree that removed the last consistent hypothesis ([`lineage`], which flies the missions
//!   again: a record does not keep how its lineage died).
//!
//! The CLI's `naps regime` writes these files; docs/REGIME.md reads them.

use crate::{MissionRow, SweepError, parse_missions_csv};
use naps_experiment::stats::{PairedComparison, Proportion};
use std::collections::BTreeMap;
use std::fmt::Write as _;

pub mod draw;
pub mod front;
pub mod lineage;
pub mod map;
#[cfg(test)]
mod tests;

/// What can go wrong reading or combining the records.
#[derive(Debug, thiserror::Error)]
pub enum RegimeError {
    /// A regime file is not TOML or breaks a rule.
    #[error("{file}: {message}")]
    Spec {
        /// The file as given.
        file: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A file could not be read.
    #[error("cannot read '{path}': {reason}")]
    Read {
        /// The path as given.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// A per-mission CSV could not be parsed.
    #[error(transparent)]
    Records(#[from] SweepError),
    /// The records do not hold what the computation needs.
    #[error("{origin}: {message}")]
    Data {
        /// The file (or files) the records came from.
        origin: String,
        /// What is missing or inconsistent, with the offending values.
        message: String,
    },
}

/// Reads and parses one per-mission CSV.
pub fn read_missions(path: &str) -> Result<Vec<MissionRow>, RegimeError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| RegimeError::Read { path: path.to_string(), reason: e.to_string() })?;
    Ok(parse_missions_csv(&text, path)?)
}

/// The points of a sweep in point order: `(point index, x as written)`.
pub fn points(rows: &[MissionRow]) -> Vec<(usize, String)> {
    let mut seen: BTreeMap<usize, String> = BTreeMap::new();
    for r in rows {
        seen.entry(r.point).or_insert_with(|| r.x.clone());
    }
    seen.into_iter().collect()
}

/// The distinct values of `names`, in order of first appearance (the series of a sweep or a
/// front, as they were written).
pub fn first_seen<'a>(names: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for n in names {
        if !out.contains(&n) {
            out.push(n);
        }
    }
    out
}

/// Success per mission index of one series at one point.
pub fn successes(rows: &[MissionRow], point: usize, series: &str) -> BTreeMap<u64, bool> {
    rows.iter()
        .filter(|r| r.point == point && r.series == series)
        .map(|r| (r.record.mission, r.record.success))
        .collect()
}

/// The paired comparison of series `a` against series `b` at one point: the two must have
/// flown exactly the same missions.
pub fn paired(
    a: &BTreeMap<u64, bool>,
    b: &BTreeMap<u64, bool>,
    origin: &str,
    what: &str,
) -> Result<PairedComparison, RegimeError> {
    if a.is_empty() {
        return Err(RegimeError::Data { origin: origin.to_string(), message: format!("{what}: no missions") });
    }
    if a.len() != b.len() || a.keys().ne(b.keys()) {
        return Err(RegimeError::Data {
            origin: origin.to_string(),
            message: format!("{what}: the two series flew different missions ({} and {})", a.len(), b.len()),
        });
    }
    let mut p = PairedComparison::default();
    for (m, &sa) in a {
        p.record(sa, b[m]);
    }
    Ok(p)
}

/// A series' successes as a [`Proportion`].
pub fn proportion(s: &BTreeMap<u64, bool>) -> Proportion {
    Proportion { n: s.len() as u64, successes: s.values().filter(|&&v| v).count() as u64 }
}

/// The four outcomes of a mission, for [`taxonomy`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Outcome {
    /// The robot ended within the success radius.
    Success,
    /// (i) No consistent hypothesis was alive at the end.
    NoConsistent,
    /// (ii) A consistent hypothesis was alive at the end, but not the ML.
    ConsistentNotMl,
    /// (iii) The ML was consistent, yet the robot ended outside the success radius.
    SeekMissed,
}

impl Outcome {
    /// Every outcome, in the CSV's column order.
    pub const ALL: [Outcome; 4] =
        [Outcome::Success, Outcome::NoConsistent, Outcome::ConsistentNotMl, Outcome::SeekMissed];

    /// The CSV column name.
    pub fn as_str(&self) -> &'static str {
        match self {
            Outcome::Success => "success",
            Outcome::NoConsistent => "no_consistent_alive",
            Outcome::ConsistentNotMl => "consistent_not_ml",
            Outcome::SeekMissed => "ml_consistent_seek_missed",
        }
    }

    /// Its position in [`Outcome::ALL`] (the CSV's column order): its discriminant, which the
    /// assertion below keeps equal to it.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The outcome of one mission.
    pub fn of(row: &MissionRow) -> Outcome {
        match (row.record.success, row.record.consistent_hypothesis_rank) {
            (true, _) => Outcome::Success,
            (false, None) => Outcome::NoConsistent,
            (false, Some(0)) => Outcome::SeekMissed,
            (false, Some(_)) => Outcome::ConsistentNotMl,
        }
    }
}

// `Outcome::index` is the discriminant: `ALL` must list the variants in declaration order.
const _: () = {
    let mut i = 0;
    while i < Outcome::ALL.len() {
        assert!(Outcome::ALL[i] as usize == i, "Outcome::ALL is out of declaration order");
        i += 1;
    }
};

/// The rows of one (point, series), folded into a `C`.
pub(crate) struct Group<'a, C> {
    /// The point index.
    pub point: usize,
    /// The point's swept value, as written.
    pub x: &'a str,
    /// The series' display name.
    pub series: &'a str,
    /// The series' scorer.
    pub scorer: &'static str,
    /// What `add` made of the group's rows.
    pub value: C,
}

/// `items` grouped per (point, series) — points ascending, series in order of first appearance,
/// the tables' order — each group's items folded into a `C` by `add`.
pub(crate) fn groups<'a, T, C: Default>(
    items: &'a [T],
    row: impl Fn(&'a T) -> &'a MissionRow,
    mut add: impl FnMut(&mut C, &'a T),
) -> Vec<Group<'a, C>> {
    let order = first_seen(items.iter().map(|t| row(t).series.as_str()));
    let mut by_key: BTreeMap<(usize, usize), Group<'a, C>> = BTreeMap::new();
    for t in items {
        let r = row(t);
        let s = order.iter().position(|&o| o == r.series).unwrap_or(0);
        let g = by_key.entry((r.point, s)).or_insert_with(|| Group {
            point: r.point,
            x: &r.x,
            series: &r.series,
            scorer: r.record.scorer.name(),
            value: C::default(),
        });
        add(&mut g.value, t);
    }
    by_key.into_values().collect()
}

/// The taxonomy's columns of a group: `point,x,series,scorer,n,` then one count per [`Outcome`]
/// (no line break; `counts` in [`Outcome::ALL`] order).
pub(crate) fn taxonomy_fields<C>(g: &Group<'_, C>, counts: &[u64; 4]) -> String {
    let n: u64 = counts.iter().sum();
    let mut out = format!("{},{},{},{},{n}", g.point, csv_field(g.x), csv_field(g.series), g.scorer);
    for c in counts {
        let _ = write!(out, ",{c}");
    }
    out
}

/// The header of [`taxonomy_fields`].
pub(crate) fn taxonomy_header() -> String {
    let mut out = String::from("point,x,series,scorer,n");
    for o in Outcome::ALL {
        let _ = write!(out, ",{}", o.as_str());
    }
    out
}

/// The failure taxonomy of a sweep: per point and series, how many missions ended in each
/// [`Outcome`]. CSV columns: `point,x,series,scorer,n,` then one count per outcome.
pub fn taxonomy(rows: &[MissionRow]) -> String {
    let groups = groups(rows, |r| r, |c: &mut [u64; 4], r| c[Outcome::of(r).index()] += 1);
    let mut out = taxonomy_header();
    out.push('\n');
    for g in &groups {
        let _ = writeln!(out, "{}", taxonomy_fields(g, &g.value));
    }
    out
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}
