//! The interactive replay of one mission: the page's data ([`ReplayData`],
//! built from a [`LiveTrace`]) and the self-contained HTML page that shows it
//! ([`page::html`]).
//!
//! The page is one file — inline CSS and JavaScript (`replay.css`,
//! `replay.js`, `replay.html` beside this file, compiled in with
//! `include_str!`), the data as JSON in a `<script type="application/json">`
//! element — so it opens from disk with no network. Per step it draws the
//! true pose and path, the ML estimate, every live hypothesis' pose ellipse
//! coloured by rank, the swept footprint, and the detections with what the
//! selected hypothesis assigned them to; a click on a hypothesis shows its
//! score terms (`D`, `λ·N_f`, `C_neg`, this step and cumulated) and the
//! features whose `P_f` made its `C_neg` (docs/OUTPUT.md, "Mission replay").
//!
//! ## The data, and what it promises
//!
//! * **Source-agnostic.** Nothing in [`ReplayData`] is specific to the
//!   simulator: the truth (true pose, true features, detection sources) is
//!   optional, the footprint is a list of sweep apexes with one sector shape,
//!   detections are range–bearing with their sweep. [`ReplaySource`] says
//!   where the mission came from; a recorded run is one more variant.
//! * **Compact.** Numbers are rounded for drawing (positions to 1 mm,
//!   headings to 10⁻⁴ rad, covariances to 3 significant digits,
//!   probabilities to 4, `C_neg` terms to 10⁻⁵, scores to 10⁻³), bulky records are arrays (their layout is in
//!   each field's docs), and the maps of the hypotheses are complete only
//!   while they fit [`ReplayOptions::map_budget`]; past it each hypothesis
//!   keeps the features it used at the step ([`MapDetail::Involved`]).
//! * **Deterministic.** The same trace gives the same bytes.
//! * **Safe to embed.** [`page::html`] escapes `<`, `>` and `&` in the JSON,
//!   so no string of the data can close the script element.

pub mod page;
#[cfg(test)]
mod tests;

use naps_experiment::mission::{Evidence, LiveHypothesis, LiveStep, LiveTrace, TraceStep};
use naps_geometry::{Gaussian2, Pose2};
use naps_hypotheses::{Association, FeatureOrigin, ScoreTerms};
use naps_scenario::Config;
use serde::Serialize;

/// The layout version of [`ReplayData`] (the page refuses another).
pub const FORMAT: u32 = 1;

/// Where a replayed mission came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ReplaySource {
    /// A simulated mission: mission `mission` of master seed `seed` under
    /// the configuration with fingerprint `config`.
    Simulated {
        /// Master seed.
        seed: u64,
        /// Mission index.
        mission: u64,
        /// The configuration's fingerprint (`naps config --print` shows the values).
        config: String,
    },
}

/// What flew the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorKind {
    /// The hypothesis tree: every live hypothesis is drawn.
    Tree,
    /// A single-hypothesis filter (nn, jcbb): its one estimate.
    Single,
    /// A particle filter: its best particle (`alive` counts the particles),
    /// and the whole cloud ([`ReplayStep::particles`]).
    Particles,
}

/// How much of each hypothesis' map the data holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MapDetail {
    /// Every feature of every hypothesis.
    All,
    /// The ML hypothesis' whole map; the others, the features they matched
    /// or created at the step, those of their `C_neg` terms, and the target.
    Involved,
}

/// Choices of the data (not of the mission).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReplayOptions {
    /// Most feature estimates (summed over steps and hypotheses) kept with
    /// [`MapDetail::All`]; beyond it, [`MapDetail::Involved`].
    pub map_budget: usize,
}

impl Default for ReplayOptions {
    /// 4000 estimates: about 130 kB of the page.
    fn default() -> Self {
        ReplayOptions { map_budget: 4000 }
    }
}

/// The sensor's sector: every sweep of a footprint is this shape at its apex.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SensorShape {
    /// Range `R`, metres.
    pub range: f64,
    /// Half-angle `α`, radians.
    pub half_angle: f64,
}

/// How the mission ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// The true robot ended within `success_radius` of the true target.
    pub success: bool,
    /// Final distance to the true target, metres.
    pub final_distance: f64,
    /// `arrived`, `budget` or `extinct`.
    pub ending: String,
    /// Steps flown, and of them seeking.
    pub steps: u32,
    /// Steps flown while seeking.
    pub seek_steps: u32,
    /// Success radius, metres.
    pub success_radius: f64,
}

/// The world as the page draws it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayWorld {
    /// A-priori map: `[x, y, σxx, σxy, σyy]` per feature (m, m²).
    pub prior: Vec<[f64; 5]>,
    /// True feature positions, if known.
    pub truth: Option<Vec<[f64; 2]>>,
    /// The target's feature index, if there is one.
    pub target: Option<usize>,
    /// The planned path's waypoints.
    pub survey: Vec<[f64; 2]>,
    /// The believed start `[x, y, θ]`.
    pub nominal_start: [f64; 3],
    /// The true start, if known.
    pub true_start: Option<[f64; 3]>,
}

/// One detection of a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReplayDetection {
    /// Range, metres, from the apex of its sweep.
    pub range: f64,
    /// Bearing, radians, from the sweep's heading (the robot's).
    pub bearing: f64,
    /// The sweep of the step's footprint that took it.
    pub sweep: usize,
    /// The true feature it came from (`None`: clutter, or not known).
    pub source: Option<usize>,
}

/// One live hypothesis at one step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayHypothesis {
    /// Rank (0 = ML).
    pub rank: usize,
    /// Its parent's rank at the previous step.
    pub parent: Option<usize>,
    /// Pose `[x, y, θ]` (m, m, rad).
    pub pose: [f64; 3],
    /// Pose covariance `[xx, xy, yy, xθ, yθ, θθ]`.
    pub cov: [f64; 6],
    /// The score it is ranked by.
    pub score: f64,
    /// This step's terms `[D, N_f, C_neg]`.
    pub last: TermsRow,
    /// The cumulative terms `[ΣD, ΣN_f, ΣC_neg]`.
    pub total: TermsRow,
    /// Whether its association history is the true one.
    pub is_true: bool,
    /// Per detection of the step: `[feature, created]` (`created` 1: the
    /// detection made feature `feature`, 0: it was matched to it).
    pub assoc: Vec<[usize; 2]>,
    /// Feature estimates (see [`MapDetail`]); an a-priori feature whose
    /// estimate is still its a-priori Gaussian (never observed) is left out:
    /// the page reads it from [`ReplayWorld::prior`].
    pub features: Vec<FeatureRow>,
    /// Its `C_neg,t` feature by feature; `None` when
    /// [`ReplayData::evidence_unavailable`] says why.
    pub evidence: Option<Vec<EvidenceRow>>,
}

/// Score terms, serialised `[D, N_f, C_neg]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TermsRow(pub f64, pub u32, pub f64);

/// A feature estimate, serialised `[index, x, y, σxx, σxy, σyy]` (m, m²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeatureRow(pub usize, pub f64, pub f64, pub f64, pub f64, pub f64);

/// One term of `C_neg,t`, serialised `[feature, P_f, v̂, ln(1 − v̂·P_f), in_view]`
/// (`in_view` 1: the feature's mean was in the footprint, 0: only part of its
/// density was).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EvidenceRow(pub usize, pub f64, pub f64, pub f64, pub u8);

/// One step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayStep {
    /// The step (1-based).
    pub step: u32,
    /// Whether the robot was seeking the target.
    pub seeking: bool,
    /// The true pose after the step, if known.
    pub true_pose: Option<[f64; 3]>,
    /// The footprint: the apex `[x, y]` of each sweep in the robot's
    /// end-of-step frame, in the order taken (each a [`SensorShape`] sector
    /// along the robot's heading).
    pub sweeps: Vec<[f64; 2]>,
    /// The step's detections.
    pub detections: Vec<ReplayDetection>,
    /// Estimates alive (for a particle filter, particles; one is drawn).
    pub alive: usize,
    /// Rank of the hypothesis with the true association history, if alive.
    pub true_rank: Option<usize>,
    /// The hypotheses drawn, best first.
    pub hyps: Vec<ReplayHypothesis>,
    /// `mission.plan = "active"`: the planner's decision before this step, if it made one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan: Option<ReplayPlan>,
    /// A particle filter's cloud after the step, one `[x, y, θ, w]` per
    /// particle (m, m, rad, normalised weight to 3 significant digits), by
    /// particle index; absent for the other estimators.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub particles: Vec<[f64; 4]>,
}

/// A decision of the active planner, as the page draws it: each candidate leg from the ML
/// position, its value and the detection and miss parts of its expected gap.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayPlan {
    /// The ML position the legs start from.
    pub origin: [f64; 2],
    /// `P̂₀`, the belief that the target is within d_s of the ML estimate.
    pub region_mass: f64,
    /// The chosen candidate, if any.
    pub chosen: Option<usize>,
    /// Why the robot seeks now (`threshold`, `budget`), if it does.
    pub seek: Option<String>,
    /// The candidates.
    pub candidates: Vec<ReplayCandidate>,
}

/// One candidate leg of a [`ReplayPlan`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayCandidate {
    /// `survey`, `target`, or the heading offset (`+30°`).
    pub label: String,
    /// The ML positions after each step of the leg.
    pub path: Vec<[f64; 2]>,
    /// `P̂(a)` under the planner's objective.
    pub value: f64,
    /// Its detection part (nats).
    pub detection: f64,
    /// Its miss part (nats).
    pub miss: f64,
}

fn replay_plan(d: &naps_experiment::planner::Decision) -> ReplayPlan {
    use naps_experiment::planner::{Leg, SeekReason};
    ReplayPlan {
        origin: metres(d.origin),
        region_mass: round_to(d.region_mass, 4),
        chosen: d.chosen,
        seek: d.seek.map(|r| match r {
            SeekReason::Threshold => "threshold".to_string(),
            SeekReason::Budget => "budget".to_string(),
        }),
        candidates: d
            .candidates
            .iter()
            .map(|c| ReplayCandidate {
                label: match c.leg {
                    Leg::Survey => "survey".to_string(),
                    Leg::Target => "target".to_string(),
                    Leg::Heading { offset_deg, .. } => format!("{offset_deg:+}°"),
                },
                path: c.path.iter().map(|p| metres(*p)).collect(),
                value: round_to(c.value, 4),
                detection: round_to(c.detection, 3),
                miss: round_to(c.miss, 3),
            })
            .collect(),
    }
}

/// Everything the page shows of one mission.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayData {
    /// [`FORMAT`].
    pub format: u32,
    /// The page's title.
    pub title: String,
    /// Where the mission came from.
    pub source: ReplaySource,
    /// The estimator's name (`naps`, `pos`, …).
    pub estimator: String,
    /// What kind of estimator it is.
    pub kind: EstimatorKind,
    /// `λ`, the score per match (the page shows `λ·N_f`).
    pub match_weight: f64,
    /// The sensor's sector.
    pub sensor: SensorShape,
    /// How the mission ended.
    pub outcome: Outcome,
    /// The world.
    pub world: ReplayWorld,
    /// How much of the maps the hypotheses hold.
    pub maps: MapDetail,
    /// The first step without the true association history alive (pruned,
    /// or never generated because a gate rejected a true pairing).
    pub true_lost_step: Option<u32>,
    /// Why it was lost at that step, by which rule (a tree only; `None`
    /// otherwise): `{"step", "by", "detail"}`, `by` one of `gated`,
    /// `assignment_cap`, `min_score`, `bhattacharyya`, `hypothesis_cap`, `pruning`.
    pub true_lost_why: Option<naps_experiment::mission::TrueLost>,
    /// Why no hypothesis has `evidence` (POS, the grid method, a baseline …).
    pub evidence_unavailable: Option<String>,
    /// Every step.
    pub steps: Vec<ReplayStep>,
}

/// What the page data cannot be built from.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReplayError {
    /// The trace's steps and the live steps do not pair up.
    #[error("trace step {trace:?} against live step {live:?} at position {index}: the two must be one mission's")]
    Mismatch {
        /// Position in the step lists.
        index: usize,
        /// The trace's step number there (`None`: the list ended).
        trace: Option<u32>,
        /// The live step's number there.
        live: Option<u32>,
    },
}

/// `x` rounded to `decimals` decimals (non-finite as it is).
fn round_to(x: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    let r = (x * scale).round() / scale;
    if r.is_finite() { r } else { x }
}

/// `x` rounded to `digits` significant digits (non-finite as it is).
fn significant(x: f64, digits: usize) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return x;
    }
    format!("{x:.*e}", digits.saturating_sub(1)).parse().unwrap_or(x)
}

/// Probabilities and terms: 4 significant digits.
fn sig4(x: f64) -> f64 {
    significant(x, 4)
}

/// Covariance entries: 3 significant digits (an ellipse's axes to 0.05 %).
fn sig3(x: f64) -> f64 {
    significant(x, 3)
}

fn metres(p: [f64; 2]) -> [f64; 2] {
    [round_to(p[0], 3), round_to(p[1], 3)]
}

fn pose(p: &Pose2) -> [f64; 3] {
    [round_to(p.x, 3), round_to(p.y, 3), round_to(p.theta, 4)]
}

fn gaussian(g: &Gaussian2) -> [f64; 5] {
    let [x, y] = metres([g.mean[0], g.mean[1]]);
    [x, y, sig3(g.cov[(0, 0)]), sig3(0.5 * (g.cov[(0, 1)] + g.cov[(1, 0)])), sig3(g.cov[(1, 1)])]
}

fn terms(t: &ScoreTerms) -> TermsRow {
    TermsRow(round_to(t.mahalanobis, 4), t.matches, round_to(t.negative, 4))
}

/// The features a hypothesis used at the step: matched or created, in its
/// `C_neg` terms, and the target.
fn involved(h: &LiveHypothesis, target: Option<usize>) -> Vec<usize> {
    let mut out: Vec<usize> = h
        .associations
        .iter()
        .filter_map(|a| match a {
            Association::Matched(f) | Association::New(f) => Some(*f),
            Association::Clutter => None,
        })
        .collect();
    if let Evidence::Terms(ts) = &h.evidence {
        out.extend(ts.iter().map(|t| t.feature));
    }
    if let Some(t) = target {
        // A-priori feature k is feature k of every map.
        if h.features.get(t).is_some_and(|f| f.origin == FeatureOrigin::Prior(t)) {
            out.push(t);
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn hypothesis(h: &LiveHypothesis, prior: &[[f64; 5]], full_map: bool, target: Option<usize>) -> ReplayHypothesis {
    let c = &h.cov;
    let keep: Vec<usize> = if full_map { (0..h.features.len()).collect() } else { involved(h, target) };
    let row = |f: usize| -> Option<FeatureRow> {
        let e = h.features.get(f)?;
        let g = gaussian(&e.gaussian);
        // Never observed: still the a-priori Gaussian, which the page has.
        let unchanged = matches!(e.origin, FeatureOrigin::Prior(k) if prior.get(k) == Some(&g));
        (!unchanged).then_some(FeatureRow(f, g[0], g[1], g[2], g[3], g[4]))
    };
    ReplayHypothesis {
        rank: h.rank,
        parent: h.parent,
        pose: pose(&h.pose),
        cov: [c[0], c[1], c[4], c[2], c[5], c[8]].map(sig3),
        score: round_to(h.score, 3),
        last: terms(&h.last),
        total: terms(&h.total),
        is_true: h.is_true,
        assoc: h
            .associations
            .iter()
            .map(|a| match a {
                Association::Matched(f) => [*f, 0],
                Association::New(f) => [*f, 1],
                // No feature (the simulator's trees never use it; kind 2 for completeness).
                Association::Clutter => [0, 2],
            })
            .collect(),
        features: keep.into_iter().filter_map(row).collect(),
        evidence: match &h.evidence {
            Evidence::Terms(ts) => Some(
                ts.iter()
                    // Terms to 10⁻⁵, so that their shown sum is the step's C_neg.
                    .map(|t| {
                        EvidenceRow(
                            t.feature,
                            sig4(t.p_f),
                            sig4(t.visibility),
                            round_to(t.term, 5),
                            u8::from(t.in_view),
                        )
                    })
                    .collect(),
            ),
            Evidence::Unavailable(_) => None,
        },
    }
}

fn step(t: &TraceStep, l: &LiveStep, prior: &[[f64; 5]], full_maps: bool, target: Option<usize>) -> ReplayStep {
    ReplayStep {
        step: t.step,
        seeking: t.seeking,
        true_pose: Some(pose(&t.true_pose)),
        sweeps: l.footprint.apexes().iter().map(|a| metres([a[0], a[1]])).collect(),
        detections: t
            .detections
            .iter()
            .enumerate()
            .map(|(j, d)| ReplayDetection {
                range: round_to(d.z.range, 4),
                bearing: round_to(d.z.bearing, 5),
                sweep: l.detection_sweeps.get(j).copied().unwrap_or(0),
                source: d.source,
            })
            .collect(),
        alive: l.alive,
        true_rank: t.true_rank,
        hyps: l.hypotheses.iter().map(|h| hypothesis(h, prior, full_maps || h.rank == 0, target)).collect(),
        plan: t.decision.as_ref().map(replay_plan),
        particles: l
            .particles
            .iter()
            .map(|(p, w)| {
                let [x, y, th] = pose(p);
                [x, y, th, sig3(*w)]
            })
            .collect(),
    }
}

impl ReplayData {
    /// The page data of a simulated mission: `live` flown under `config`
    /// as mission `mission` of seed `seed`, titled `title`.
    ///
    /// # Errors
    /// [`ReplayError::Mismatch`] when `live.trace.steps` and `live.live`
    /// are not the same steps.
    pub fn simulated(
        live: &LiveTrace,
        config: &Config,
        (seed, mission): (u64, u64),
        title: &str,
        options: ReplayOptions,
    ) -> Result<Self, ReplayError> {
        let trace = &live.trace;
        let n = trace.steps.len().max(live.live.len());
        for index in 0..n {
            let (t, l) = (trace.steps.get(index).map(|s| s.step), live.live.get(index).map(|s| s.step));
            if t != l || t.is_none() {
                return Err(ReplayError::Mismatch { index, trace: t, live: l });
            }
        }
        let estimates: usize = live.live.iter().flat_map(|s| &s.hypotheses).map(|h| h.features.len()).sum();
        let maps = if estimates <= options.map_budget { MapDetail::All } else { MapDetail::Involved };
        let target = Some(trace.world.target);
        let record = &trace.record;
        let kind = match record.scorer {
            naps_experiment::Estimator::Pos | naps_experiment::Estimator::Naps | naps_experiment::Estimator::Ums => {
                EstimatorKind::Tree
            }
            naps_experiment::Estimator::Nn | naps_experiment::Estimator::Jcbb => EstimatorKind::Single,
            naps_experiment::Estimator::Pf | naps_experiment::Estimator::PfNaps => EstimatorKind::Particles,
        };
        let evidence_unavailable = live.live.iter().flat_map(|s| &s.hypotheses).find_map(|h| match &h.evidence {
            Evidence::Unavailable(why) => Some(why.clone()),
            Evidence::Terms(_) => None,
        });
        let w = &trace.world;
        let prior: Vec<[f64; 5]> = live.prior_map.iter().map(gaussian).collect();
        Ok(ReplayData {
            format: FORMAT,
            title: title.to_string(),
            source: ReplaySource::Simulated { seed, mission, config: config.fingerprint() },
            estimator: record.scorer.to_string(),
            kind,
            match_weight: config.estimator.match_weight,
            sensor: SensorShape { range: config.sensor.range, half_angle: config.sensor.half_angle_deg.to_radians() },
            outcome: Outcome {
                success: record.success,
                final_distance: round_to(record.final_distance, 3),
                ending: serde_json::to_value(record.ending)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default(),
                steps: record.steps,
                seek_steps: record.seek_steps,
                success_radius: config.mission.success_radius,
            },
            world: ReplayWorld {
                prior: prior.clone(),
                truth: Some(w.true_features.iter().map(|p| metres(*p)).collect()),
                target,
                survey: w.survey.iter().map(|p| metres(*p)).collect(),
                nominal_start: pose(&w.nominal_start),
                true_start: Some(pose(&w.true_start)),
            },
            maps,
            true_lost_step: trace.steps.iter().find(|s| s.true_rank.is_none()).map(|s| s.step),
            true_lost_why: live.true_lost.clone(),
            evidence_unavailable,
            steps: trace
                .steps
                .iter()
                .zip(&live.live)
                .map(|(t, l)| step(t, l, &prior, maps == MapDetail::All, target))
                .collect(),
        })
    }

    /// The data as JSON (compact), as the page embeds it before escaping.
    ///
    /// # Errors
    /// A serialisation failure (not expected: every field is plain data).
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string(self)
    }
}
