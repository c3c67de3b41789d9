//! The compute-matched front: success against cost per mission, and paired differences at
//! equal cost ([`equal_cost`]; the derivation is in the module essay of [`super`]).

use super::{RegimeError, csv_field, first_seen, points, proportion, successes};
use crate::MissionRow;
use naps_experiment::stats::{Proportion, Z95};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The cost of one scorer at one hypothesis cap.
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    /// The scorer (`pos`, `naps`, `ums`).
    pub scorer: String,
    /// The swept value the cost belongs to (the cap `H`, as the sweep wrote it).
    pub x: String,
    /// Cost per mission (milliseconds of CPU, or instructions).
    pub per_mission: f64,
}

/// Reads a cost CSV with a header naming at least `scorer`, `key_column` and `value_column`;
/// several rows for the same (scorer, key) — repetitions — are reduced to their median.
pub fn parse_costs(text: &str, origin: &str, key_column: &str, value_column: &str) -> Result<Vec<Cost>, RegimeError> {
    let fail = |line: usize, message: String| RegimeError::Data { origin: format!("{origin}:{line}"), message };
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (hl, header) = lines.next().ok_or_else(|| fail(1, "empty: no header".into()))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |name: &str| {
        names
            .iter()
            .position(|&n| n == name)
            .ok_or_else(|| fail(hl + 1, format!("no column '{name}' in the header '{header}'")))
    };
    let (cs, ck, cv) = (col("scorer")?, col(key_column)?, col(value_column)?);
    let mut groups: BTreeMap<(String, String), Vec<f64>> = BTreeMap::new();
    let mut order: Vec<(String, String)> = Vec::new();
    for (i, line) in lines {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != names.len() {
            return Err(fail(i + 1, format!("{} fields, the header has {}", f.len(), names.len())));
        }
        let v: f64 = f[cv].parse().map_err(|_| fail(i + 1, format!("{value_column} = '{}': not a number", f[cv])))?;
        if !(v.is_finite() && v > 0.0) {
            return Err(fail(i + 1, format!("{value_column} = {v}: must be a finite number > 0")));
        }
        let key = (f[cs].to_string(), f[ck].to_string());
        if !groups.contains_key(&key) {
            order.push(key.clone());
        }
        groups.entry(key).or_default().push(v);
    }
    Ok(order
        .into_iter()
        .map(|key| {
            let mut v = groups.remove(&key).unwrap_or_default();
            v.sort_by(f64::total_cmp);
            let m = v.len();
            let median = if m % 2 == 1 { v[m / 2] } else { (v[m / 2 - 1] + v[m / 2]) / 2.0 };
            Cost { scorer: key.0, x: key.1, per_mission: median }
        })
        .collect())
}

/// One point of the front: a series at one swept value, its successes and its cost.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontPoint {
    /// The sweep's series name (`POS`).
    pub series: String,
    /// Its scorer (`pos`).
    pub scorer: String,
    /// The sweep's point index.
    pub point: usize,
    /// The swept value (`H`), as written.
    pub x: String,
    /// Cost per mission.
    pub cost: f64,
    /// Successes.
    pub success: Proportion,
    /// Success per mission index.
    pub missions: BTreeMap<u64, bool>,
}

/// The front of a sweep: every (series, point) with its cost. Every (scorer, x) of the sweep
/// must have a cost.
pub fn front(rows: &[MissionRow], costs: &[Cost], origin: &str) -> Result<Vec<FrontPoint>, RegimeError> {
    let mut series: Vec<(String, String)> = Vec::new();
    for r in rows {
        if !series.iter().any(|(s, _)| *s == r.series) {
            series.push((r.series.clone(), r.record.scorer.name().to_string()));
        }
    }
    let mut out = Vec::new();
    for (name, scorer) in &series {
        for (point, x) in points(rows) {
            let missions = successes(rows, point, name);
            if missions.is_empty() {
                continue;
            }
            let cost = costs.iter().find(|c| c.scorer == *scorer && c.x == x).ok_or_else(|| RegimeError::Data {
                origin: origin.to_string(),
                message: format!("no cost for scorer '{scorer}' at x = {x}"),
            })?;
            out.push(FrontPoint {
                series: name.clone(),
                scorer: scorer.clone(),
                point,
                x,
                cost: cost.per_mission,
                success: proportion(&missions),
                missions,
            });
        }
    }
    Ok(out)
}

/// A paired difference at equal cost: point `a` against the other series interpolated to
/// `a`'s cost between its points `low` and `high` (`weight` on `low`).
#[derive(Debug, Clone, PartialEq)]
pub struct EqualCost {
    /// Index of the point compared, in the front.
    pub a: usize,
    /// The other series.
    pub other: String,
    /// Index of the other series' bracketing point of lower (or equal) cost.
    pub low: usize,
    /// Index of its bracketing point of higher (or equal) cost.
    pub high: usize,
    /// `w = (c_high − c)/(c_high − c_low)` (1 when the costs are equal).
    pub weight: f64,
    /// Missions paired.
    pub n: u64,
    /// Mean of `X_i = a_i − (w·low_i + (1 − w)·high_i)`.
    pub difference: f64,
    /// Its standard error, `sd(X)/√n`.
    pub standard_error: f64,
}

impl EqualCost {
    /// `difference ± z·SE`.
    pub fn interval(&self, z: f64) -> (f64, f64) {
        (self.difference - z * self.standard_error, self.difference + z * self.standard_error)
    }
}

/// For every point of every series, the paired difference against every other series at the
/// same cost (interpolated between the other's two bracketing points; none outside its cost
/// range).
pub fn equal_cost(front: &[FrontPoint], origin: &str) -> Result<Vec<EqualCost>, RegimeError> {
    let names = first_seen(front.iter().map(|p| p.series.as_str()));
    let mut out = Vec::new();
    for (ai, a) in front.iter().enumerate() {
        for other in names.iter().filter(|&&n| n != a.series) {
            let mut pts: Vec<usize> = (0..front.len()).filter(|&i| front[i].series == *other).collect();
            pts.sort_by(|&i, &j| front[i].cost.total_cmp(&front[j].cost));
            let Some(k) = pts.windows(2).position(|w| front[w[0]].cost <= a.cost && a.cost <= front[w[1]].cost) else {
                continue;
            };
            let (lo, hi) = (pts[k], pts[k + 1]);
            let (c1, c2) = (front[lo].cost, front[hi].cost);
            let w = if c2 > c1 { (c2 - a.cost) / (c2 - c1) } else { 1.0 };
            let xs = interpolated_differences(a, &front[lo], &front[hi], w, origin)?;
            let n = xs.len() as f64;
            let mean = xs.iter().sum::<f64>() / n;
            let var =
                if xs.len() > 1 { xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0) } else { 0.0 };
            out.push(EqualCost {
                a: ai,
                other: other.to_string(),
                low: lo,
                high: hi,
                weight: w,
                n: xs.len() as u64,
                difference: mean,
                standard_error: (var / n).sqrt(),
            });
        }
    }
    Ok(out)
}

/// `X_i = a_i − (w·low_i + (1 − w)·high_i)` over the missions all three flew (they must be
/// the same missions).
fn interpolated_differences(
    a: &FrontPoint,
    low: &FrontPoint,
    high: &FrontPoint,
    w: f64,
    origin: &str,
) -> Result<Vec<f64>, RegimeError> {
    let same = |p: &FrontPoint| p.missions.len() == a.missions.len() && p.missions.keys().eq(a.missions.keys());
    if !same(low) || !same(high) {
        return Err(RegimeError::Data {
            origin: origin.to_string(),
            message: format!(
                "'{}' at x = {} and '{}' at x = {} / {} flew different missions",
                a.series, a.x, low.series, low.x, high.x
            ),
        });
    }
    let b = |v: bool| if v { 1.0 } else { 0.0 };
    Ok(a.missions.iter().map(|(m, &s)| b(s) - (w * b(low.missions[m]) + (1.0 - w) * b(high.missions[m]))).collect())
}

/// The front as CSV: `series,scorer,x,cost_per_mission,n,successes,rate,wilson_low,wilson_high`.
pub fn front_csv(front: &[FrontPoint]) -> String {
    let mut out = String::from("series,scorer,x,cost_per_mission,n,successes,rate,wilson_low,wilson_high\n");
    for p in front {
        let (lo, hi) = p.success.wilson(Z95);
        let _ = writeln!(
            out,
            "{},{},{},{:.6},{},{},{:.6},{:.6},{:.6}",
            csv_field(&p.series),
            p.scorer,
            csv_field(&p.x),
            p.cost,
            p.success.n,
            p.success.successes,
            p.success.rate(),
            lo,
            hi
        );
    }
    out
}

/// The equal-cost comparisons as CSV (differences as fractions; 95 % interval).
pub fn equal_cost_csv(front: &[FrontPoint], pairs: &[EqualCost]) -> String {
    let mut out = String::from(
        "series,x,cost_per_mission,other,other_x_low,other_x_high,weight_low,n,difference,difference_low,difference_high\n",
    );
    for e in pairs {
        let a = &front[e.a];
        let (lo, hi) = e.interval(Z95);
        let _ = writeln!(
            out,
            "{},{},{:.6},{},{},{},{:.6},{},{:.6},{:.6},{:.6}",
            csv_field(&a.series),
            csv_field(&a.x),
            a.cost,
            csv_field(&e.other),
            csv_field(&front[e.low].x),
            csv_field(&front[e.high].x),
            e.weight,
            e.n,
            e.difference,
            lo,
            hi
        );
    }
    out
}
