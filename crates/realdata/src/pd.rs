//! The calibrated detection model of `naps_pd`: the thesis' NAPS tree with
//! its negative information taken from the profile instead of one scalar.
//!
//! | piece | from the profile | in the tree |
//! |---|---|---|
//! | `P_D(r, b)` | the `[detection]` table (clock frames, unoccluded tubes), clipped to the field of view | `DetectionTable`, `E_h[P_D]` by Monte Carlo over the thesis' point set (`DetectionFootprint`) |
//! | blind bearings | the robot's `blind` intervals | `DetectionTable::with_mask` (cells split at the mask edges) |
//! | bursty misses | `burst`: `P(d∣d₋)`, `P(d∣m₋)` | `TwoStateVisibility::from_markov`; the table scaled by `P(d∣d₋)/P(d)` (capped at 1) |
//!
//! So a miss right after a detection costs `ln(1 − P_D·P(d∣d₋)/P(d))`, a
//! miss after a miss `ln(1 − P_D·P(d∣m₋)/P(d))` — the Gilbert chain of the
//! measured misses instead of independent frames.

use super::RealDataError;
use naps_experiment::tree_config::Prepared;
use naps_hypotheses::{NiMethod, TreeConfig};
use naps_mrclam::SensorProfile;
use naps_mrclam::profile::DetectionTable as Counts;
use naps_negative_info::{DetectionFootprint, DetectionTable, ExpectedDetection, MonteCarlo, TwoStateVisibility};
use std::sync::Arc;

/// A cell with fewer opportunities than this takes its range row's P_D
/// (pooled over the bearing bins inside the core).
pub const MIN_CELL_N: u64 = 30;

fn ni(e: naps_negative_info::NiError) -> RealDataError {
    RealDataError::Experiment(Box::new(naps_experiment::ExperimentError::NegativeInfo(e)))
}

/// Edges `e` clipped to `[lo, hi]` with both ends inserted.
fn clip(e: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let mut out = vec![lo];
    out.extend(e.iter().copied().filter(|x| *x > lo && *x < hi));
    out.push(hi);
    out
}

/// P_D of the profile's cell holding `(r, b)`, with the small-cell rule.
fn cell_p(d: &Counts, core: [f64; 2], r: f64, b: f64) -> f64 {
    let (Some(i), Some(j)) = (Counts::bin(&d.range_edges, r), Counts::bin(&d.bearing_edges, b)) else { return 0.0 };
    let (n, k) = (d.n[i][j], d.detected[i][j]);
    if n >= MIN_CELL_N { k as f64 / n as f64 } else { d.row_within(i, core[0], core[1]).p() }
}

/// The detection table of `robot` on the camera clock, scaled by `scale`
/// (capped at 1): the profile's cells clipped to the field of view, small
/// cells pooled over their row, the robot's blind bearings masked.
pub fn table(profile: &SensorProfile, robot: u32, scale: f64) -> Result<DetectionTable, RealDataError> {
    let f = &profile.field_of_view;
    let d = &profile.detection;
    let re = clip(&d.range_edges, f.range_min, f.range_max);
    let be = clip(&d.bearing_edges, f.bearing_min, f.bearing_max);
    let mut values = Vec::with_capacity((re.len() - 1) * (be.len() - 1));
    for r in re.windows(2) {
        for b in be.windows(2) {
            let p = cell_p(d, f.bearing_core, 0.5 * (r[0] + r[1]), 0.5 * (b[0] + b[1]));
            values.push((p * scale).min(1.0));
        }
    }
    let t = DetectionTable::new(re, be, values).map_err(ni)?;
    let blind: Vec<(f64, f64)> = profile
        .robot
        .iter()
        .find(|r| r.id == robot)
        .map(|r| r.blind.iter().map(|b| (b[0], b[1])).collect())
        .unwrap_or_default();
    t.with_mask(&blind).map_err(ni)
}

/// The two-state visibility of the profile's pooled burst counts.
pub fn two_state(profile: &SensorProfile) -> Result<TwoStateVisibility, RealDataError> {
    TwoStateVisibility::from_markov(profile.burst.after_detect.p(), profile.burst.after_miss.p()).map_err(ni)
}

/// The factor `P(d∣d₋)/P(d)` the table is scaled by under `chain` (1 when
/// the chain never detects): `P(d)` is the chain's stationary rate,
/// `start · P(d∣d₋)`, on the same frames as the table.
pub fn burst_scale(profile: &SensorProfile, chain: &TwoStateVisibility) -> f64 {
    let p_dd = profile.burst.after_detect.p();
    let stationary = chain.start * p_dd;
    if stationary > 0.0 { p_dd / stationary } else { 1.0 }
}

/// The `naps_pd` tree configuration of `robot`: `naps` (the thesis' NAPS on
/// this camera, from `prep`) with the detection model above; the Monte
/// Carlo point set and gate are the configuration's (`negative_info.mc_*`).
///
/// # Errors
/// [`RealDataError::Experiment`] when the profile's numbers do not make a
/// valid table or chain (e.g. misses that are not bursty).
pub fn model(prep: &Prepared, profile: &SensorProfile, robot: u32) -> Result<TreeConfig, RealDataError> {
    let naps = &prep.tree_config(naps_hypotheses::Scorer::Naps);
    let c = &prep.config.negative_info;
    let chain = two_state(profile)?;
    let t = table(profile, robot, burst_scale(profile, &chain))?;
    let mc = match &naps.negative_info.method {
        NiMethod::PerScan(_) => MonteCarlo::new(c.mc_points, c.mc_seed, c.ellipse_probability).map_err(ni)?,
        NiMethod::Grid(_) => {
            return Err(RealDataError::Invalid {
                what: "negative_info.method",
                value: "grid".into(),
                rule: "naps_pd takes E[P_D] per scan: use monte_carlo or exact",
            });
        }
    };
    let mut cfg = naps.clone();
    if let Some(s) = t.bounding_sector() {
        cfg.sector = s;
    }
    cfg.negative_info.method =
        NiMethod::PerScan(Arc::new(DetectionFootprint::new(t, ExpectedDetection::MonteCarlo(mc))));
    cfg.negative_info.two_state = Some(chain);
    Ok(cfg)
}
