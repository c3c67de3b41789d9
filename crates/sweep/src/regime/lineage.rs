//! Why no consistent hypothesis survived: class (i) of the failure taxonomy, by the rule that
//! removed the last consistent lineage (`naps_experiment::mission::fly_lineage`).
//!
//! The taxonomy reads its classes from records; this part has to fly again, because a record
//! keeps only whether a consistent hypothesis was alive at the end, not how the last one died.
//! [`Sweep::diagnose_point`] flies a point's missions as [`Sweep::run_point`] does — the same
//! worlds, seeds and records, so its class (i) counts are the committed records' — and adds,
//! per mission whose lineage died, the step and the rule. [`lineage_csv`] counts them.

use super::{Outcome, csv_field, groups, taxonomy_fields, taxonomy_header};
use crate::run::series_major;
use crate::{MissionRow, Sweep, SweepError};
use naps_experiment::mission::{LostBy, TrueLost, fly_lineage};
use naps_scenario::{MissionSeed, sample_world};
use rayon::prelude::*;
use std::fmt::Write as _;

/// One mission flown with the lineage diagnosis.
#[derive(Debug, Clone, PartialEq)]
pub struct LineageRow {
    /// The mission's row, the same value [`Sweep::run_point`] gives.
    pub row: MissionRow,
    /// When and why the last consistent hypothesis died (`None`: one was alive at the end).
    pub lost: Option<TrueLost>,
}

impl Sweep {
    /// Flies `missions` of point `point` with every series, as [`Sweep::run_point`] does, and
    /// says for each mission why its last consistent hypothesis died, if it did. Rows come
    /// back series by series, missions in the order given, whatever the threads.
    /// `progress(k)`: `k` more flights are done.
    ///
    /// # Errors
    /// As [`Sweep::run_point`].
    pub fn diagnose_point(
        &self,
        point: usize,
        missions: &[u64],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<LineageRow>, SweepError> {
        let (p, preps) = self.prepared(point)?;
        let per_mission: Vec<Vec<(naps_experiment::mission::MissionRecord, Option<TrueLost>)>> = missions
            .par_iter()
            .map(|&m| {
                let seed = MissionSeed { master: self.seed, mission: m };
                let world = sample_world(&p.config, &seed);
                let out = self
                    .series
                    .iter()
                    .zip(&preps)
                    .enumerate()
                    .map(|(s, (spec, prep))| {
                        fly_lineage(prep, &world, &seed, spec.scorer).map_err(|e| self.mission_error(point, s, e))
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                progress(self.series.len() as u64);
                Ok(out)
            })
            .collect::<Result<_, SweepError>>()?;
        let x = p.x.to_string();
        let mut rows = Vec::with_capacity(missions.len() * self.series.len());
        for (spec, flights) in self.series.iter().zip(series_major(per_mission, self.series.len())) {
            for (record, lost) in flights {
                let row = MissionRow { point, x: x.clone(), series: spec.name.clone(), record };
                rows.push(LineageRow { row, lost });
            }
        }
        Ok(rows)
    }
}

/// The CSV's columns: where, how many, the taxonomy's classes, then class (i) by rule.
pub fn lineage_columns() -> Vec<String> {
    let mut c: Vec<String> = taxonomy_header().split(',').map(String::from).collect();
    c.extend(LostBy::ALL.iter().map(|b| format!("lost_by_{}", b.as_str())));
    c.push("median_step_lost".into());
    c.push("successes_without_consistent".into());
    c
}

/// What one (point, series) of [`lineage_csv`] counts.
#[derive(Default)]
struct Cell {
    /// Missions per [`Outcome`].
    outcomes: [u64; 4],
    /// Class-(i) missions per [`LostBy`].
    by: [u64; LostBy::ALL.len()],
    /// The steps at which the class-(i) missions lost their lineage.
    steps: Vec<u32>,
    /// Successful missions that had lost it too.
    lucky: u64,
}

/// The median of `steps` as the CSV writes it (empty when there are none).
fn median(steps: &mut [u32]) -> String {
    steps.sort_unstable();
    match steps.len() {
        0 => String::new(),
        k if k % 2 == 1 => steps[k / 2].to_string(),
        k => format!("{}", f64::from(steps[k / 2 - 1] + steps[k / 2]) / 2.0),
    }
}

/// Per point and series: the taxonomy's four classes ([`Outcome`]; the same columns and values
/// as [`super::taxonomy`]), then the missions of class (i) split by the rule that removed their
/// last consistent hypothesis (`lost_by_*`, summing to `no_consistent_alive`), the median step
/// at which they died (empty when none did) and the successful missions that had lost theirs too.
pub fn lineage_csv(rows: &[LineageRow]) -> String {
    let mut groups = groups(
        rows,
        |r| &r.row,
        |c: &mut Cell, r| {
            let outcome = Outcome::of(&r.row);
            c.outcomes[outcome.index()] += 1;
            match (&r.lost, outcome) {
                (Some(l), Outcome::NoConsistent) => {
                    if let Some(i) = LostBy::ALL.iter().position(|&b| b == l.by) {
                        c.by[i] += 1;
                    }
                    c.steps.push(l.step);
                }
                (Some(_), Outcome::Success) => c.lucky += 1,
                _ => {}
            }
        },
    );
    let mut out = lineage_columns().join(",");
    out.push('\n');
    for g in &mut groups {
        let _ = write!(out, "{}", taxonomy_fields(g, &g.value.outcomes));
        for v in &g.value.by {
            let _ = write!(out, ",{v}");
        }
        let _ = writeln!(out, ",{},{}", median(&mut g.value.steps), g.value.lucky);
    }
    out
}

/// One line per mission whose last consistent hypothesis died: `point,x,series,scorer,mission,
/// success,step,lost_by,detail` (the detail in words, quoted), in the rows' order.
pub fn lost_missions_csv(rows: &[LineageRow]) -> String {
    let mut out = String::from("point,x,series,scorer,mission,success,step,lost_by,detail\n");
    for r in rows {
        if let Some(l) = &r.lost {
            let m = &r.row;
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{}",
                m.point,
                csv_field(&m.x),
                csv_field(&m.series),
                m.record.scorer.name(),
                m.record.mission,
                m.record.success,
                l.step,
                l.by.as_str(),
                csv_field(&l.detail)
            );
        }
    }
    out
}
