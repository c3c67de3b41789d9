//! The calibrated sensor profile and its commented TOML form.
//!
//! [`SensorProfile::to_toml`] writes every number with Rust's shortest
//! round-trip formatting, so [`SensorProfile::from_toml`] gives back the
//! same value exactly; the comments (the dataset, `n` and `P_D` per cell,
//! readable tables) are for people and are ignored when read.

use crate::MrclamError;
use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// Detections out of opportunities.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Count {
    /// Opportunities (frames × landmarks in the cell).
    pub n: u64,
    /// Of which detected.
    pub detected: u64,
}

impl Count {
    /// `detected / n` (0 for `n = 0`).
    pub fn p(&self) -> f64 {
        if self.n == 0 { 0.0 } else { self.detected as f64 / self.n as f64 }
    }

    pub(crate) fn add(&mut self, detected: bool) {
        self.n += 1;
        self.detected += u64::from(detected);
    }
}

/// Two-state detection statistics of one landmark in view in consecutive frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Burst {
    /// Frames following a detection: `P(detect | detected before) = after_detect.p()`.
    pub after_detect: Count,
    /// Frames following a miss: `P(detect | missed before) = after_miss.p()`.
    pub after_miss: Count,
}

/// Residuals of landmark detections against the ground truth (gross ones excluded).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NoiseStats {
    /// Detections.
    pub n: u64,
    /// Median of `r_measured − r_true`, metres.
    pub range_bias: f64,
    /// Robust σ of the range residual, `1.4826·MAD`, metres.
    pub range_sigma: f64,
    /// Sample standard deviation of the range residual, metres.
    pub range_sd: f64,
    /// Mean of the range residual, metres (differs from the median: the residual is skewed).
    pub range_mean: f64,
    /// Median of the wrapped bearing residual, radians.
    pub bearing_bias: f64,
    /// Robust σ of the bearing residual, radians.
    pub bearing_sigma: f64,
    /// Sample standard deviation of the bearing residual, radians.
    pub bearing_sd: f64,
    /// Mean of the bearing residual, radians.
    pub bearing_mean: f64,
}

/// Noise of one range bin `[range_lo, range_hi)` (true range).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NoiseBin {
    /// Lower edge, metres.
    pub range_lo: f64,
    /// Upper edge, metres.
    pub range_hi: f64,
    /// The statistics.
    pub stats: NoiseStats,
}

/// The envelope of the detections used (non-gross landmark detections).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FieldOfView {
    /// Smallest measured bearing, radians.
    pub bearing_min: f64,
    /// Largest measured bearing, radians.
    pub bearing_max: f64,
    /// Smallest measured range, metres.
    pub range_min: f64,
    /// Largest measured range, metres.
    pub range_max: f64,
    /// The 0.5 % and 99.5 % quantiles of the bearings (the core without the soft edges).
    pub bearing_core: [f64; 2],
    /// The 0.5 % and 99.5 % quantiles of the ranges.
    pub range_core: [f64; 2],
    /// Detections in the envelope.
    pub n: u64,
}

impl FieldOfView {
    /// Whether `(range, bearing)` is inside the envelope.
    pub fn contains(&self, range: f64, bearing: f64) -> bool {
        (self.bearing_min..=self.bearing_max).contains(&bearing) && (self.range_min..=self.range_max).contains(&range)
    }
}

/// The error of the velocity commands against the ground truth, as a random
/// walk in time: over windows of about [`OdometryNoise::window`] seconds,
/// `e = (x_GT,a⁻¹ ⊕ x_GT,b) ⊖ Δ_odometry` in the window's start frame, and
/// `σ² = Σ e² / Σ Δt` per component (so a prediction over `Δt` seconds has
/// variance `σ²·Δt`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct OdometryNoise {
    /// Windows measured.
    pub windows: u64,
    /// Target window length, seconds.
    pub window: f64,
    /// Total time covered, seconds.
    pub seconds: f64,
    /// Along-track σ, metres per √s.
    pub along: f64,
    /// Cross-track σ, metres per √s.
    pub across: f64,
    /// Heading σ, radians per √s.
    pub heading: f64,
}

/// What was measured for one robot.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RobotProfile {
    /// Subject number.
    pub id: u32,
    /// The estimated camera period, seconds.
    pub period: f64,
    /// Frames with ≥ 1 detection.
    pub frames_logged: u64,
    /// Empty frames synthesised on the clock.
    pub frames_synthesized: u64,
    /// Frames without ground truth (outside it or in a gap): not used.
    pub frames_without_groundtruth: u64,
    /// Detections labelled landmark (with ground truth).
    pub landmark_detections: u64,
    /// Of which gross (beyond the gross thresholds; label noise and outliers).
    pub gross: u64,
    /// Detections labelled robot: clutter to a landmark estimator.
    pub robot_detections: u64,
    /// Detections with a barcode `Barcodes.dat` lacks.
    pub unknown_detections: u64,
    /// Bearing intervals where this robot is blind, radians `[lo, hi]`.
    pub blind: Vec<[f64; 2]>,
    /// Unoccluded landmarks in view (envelope, outside `blind`), all clock frames.
    pub in_view: Count,
    /// The same over logged frames only (what a reader of the files alone sees).
    pub in_view_logged: Count,
    /// Consecutive clock frames.
    pub burst: Burst,
    /// Residuals over all range bins.
    pub noise: NoiseStats,
}

/// The detection-probability table: counts by range bin (rows) and bearing bin (columns).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DetectionTable {
    /// Range bin edges, metres (rows: `len − 1`).
    pub range_edges: Vec<f64>,
    /// Bearing bin edges, radians (columns: `len − 1`).
    pub bearing_edges: Vec<f64>,
    /// Opportunities per cell.
    pub n: Vec<Vec<u64>>,
    /// Detections per cell.
    pub detected: Vec<Vec<u64>>,
}

impl DetectionTable {
    /// The bin of `x` among `edges` (`[e_k, e_{k+1})`).
    pub fn bin(edges: &[f64], x: f64) -> Option<usize> {
        let k = edges.partition_point(|e| *e <= x);
        (k >= 1 && k < edges.len()).then(|| k - 1)
    }

    /// The counts of the cell holding `(range, bearing)`.
    pub fn cell(&self, range: f64, bearing: f64) -> Option<Count> {
        let (i, j) = (Self::bin(&self.range_edges, range)?, Self::bin(&self.bearing_edges, bearing)?);
        Some(Count { n: *self.n.get(i)?.get(j)?, detected: *self.detected.get(i)?.get(j)? })
    }

    /// The counts of range row `i` summed over the bearing columns that lie
    /// inside `[lo, hi]`.
    pub fn row_within(&self, i: usize, lo: f64, hi: f64) -> Count {
        let mut c = Count::default();
        for (j, w) in self.bearing_edges.windows(2).enumerate() {
            if w[0] >= lo && w[1] <= hi {
                c.n += self.n.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0);
                c.detected += self.detected.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0);
            }
        }
        c
    }
}

/// The options the profile was computed with (recorded for reproduction).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ProfileOptions {
    /// Frame grouping window, seconds.
    pub merge_within: f64,
    /// Largest ground-truth gap interpolated over, seconds.
    pub max_groundtruth_gap: f64,
    /// A residual beyond this range error (m) is gross.
    pub gross_range: f64,
    /// Or beyond this bearing error (rad).
    pub gross_bearing: f64,
    /// Radius of a tube or robot as an occluder, metres.
    pub occluder_radius: f64,
    /// A bearing bin is blind when its P_D is below this fraction of the other robots'.
    pub blind_ratio: f64,
    /// Fewest opportunities for that test (this robot's and the others').
    pub blind_min_n: u64,
}

/// The calibrated sensor of one dataset.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SensorProfile {
    /// The dataset's name (directory name, e.g. `dataset6`).
    pub dataset: String,
    /// The robots used.
    pub robots: Vec<u32>,
    /// The options.
    pub options: ProfileOptions,
    /// The envelope of the detections used.
    pub field_of_view: FieldOfView,
    /// P_D by range and bearing: pooled robots, unoccluded landmarks, blind bins excluded.
    pub detection: DetectionTable,
    /// Occluded landmarks (by a nearer tube or robot) in view.
    pub occluded: Count,
    /// Pooled consecutive clock frames.
    pub burst: Burst,
    /// Pooled consecutive *logged* frames (both logged, one period apart).
    pub burst_logged: Burst,
    /// Residuals by true range.
    pub noise: Vec<NoiseBin>,
    /// The velocity commands' error (pooled robots; absent in profiles
    /// written before it was measured: zeros).
    #[serde(default)]
    pub odometry: OdometryNoise,
    /// Per robot.
    pub robot: Vec<RobotProfile>,
}

fn num(v: f64) -> String {
    // TOML needs a fraction or exponent on a float: `1` would read back as an integer.
    let s = format!("{v:?}");
    if s == "NaN" { "nan".into() } else { s }
}

fn nums(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", "))
}

fn count(c: &Count) -> String {
    format!("{{ n = {}, detected = {} }}", c.n, c.detected)
}

fn burst(c: &Burst) -> String {
    format!("{{ after_detect = {}, after_miss = {} }}", count(&c.after_detect), count(&c.after_miss))
}

fn stats(s: &NoiseStats) -> String {
    let fields = [
        ("range_bias", s.range_bias),
        ("range_sigma", s.range_sigma),
        ("range_sd", s.range_sd),
        ("range_mean", s.range_mean),
        ("bearing_bias", s.bearing_bias),
        ("bearing_sigma", s.bearing_sigma),
        ("bearing_sd", s.bearing_sd),
        ("bearing_mean", s.bearing_mean),
    ];
    let body: Vec<String> = fields.iter().map(|(k, v)| format!("{k} = {}", num(*v))).collect();
    format!("{{ n = {}, {} }}", s.n, body.join(", "))
}

fn rows(v: &[Vec<u64>]) -> String {
    let r: Vec<String> =
        v.iter().map(|row| format!("  [{}],", row.iter().map(u64::to_string).collect::<Vec<_>>().join(", "))).collect();
    format!("[\n{}\n]", r.join("\n"))
}

impl SensorProfile {
    /// The profile as commented TOML (see the module docs).
    pub fn to_toml(&self) -> String {
        let mut s = String::new();
        let p = |c: &Count| format!("{:.3} (n {})", c.p(), c.n);
        let _ = writeln!(
            s,
            "# NAPS sensor profile calibrated on UTIAS MRCLAM {} (Leung, Halpern, Barfoot, Liu,",
            self.dataset
        );
        let _ = writeln!(
            s,
            "# IJRR 30(8) 2011) against its Vicon ground truth by `naps mrclam calibrate`; docs/REALDATA.md."
        );
        let _ =
            writeln!(s, "# P_D = detected / n: n opportunities = frames x landmarks in the cell, on the camera clock");
        let _ = writeln!(s, "# with the unlogged empty frames synthesised.\n");
        let _ = writeln!(s, "dataset = {:?}", self.dataset);
        let _ = writeln!(s, "robots = [{}]\n", self.robots.iter().map(u32::to_string).collect::<Vec<_>>().join(", "));
        let _ = writeln!(
            s,
            "# Occluded (a nearer tube or robot within the occluder's angular radius): P_D {}",
            p(&self.occluded)
        );
        let _ = writeln!(s, "occluded = {}", count(&self.occluded));
        let b = &self.burst;
        let _ = writeln!(
            s,
            "# Clock frames: P(detect | detected before) {}, P(detect | missed before) {}",
            p(&b.after_detect),
            p(&b.after_miss)
        );
        let _ = writeln!(s, "burst = {}", burst(b));
        let b = &self.burst_logged;
        let _ = writeln!(
            s,
            "# Logged frames only: P(detect | detected before) {}, P(detect | missed before) {}",
            p(&b.after_detect),
            p(&b.after_miss)
        );
        let _ = writeln!(s, "burst_logged = {}\n", burst(b));
        let o = &self.options;
        let _ = writeln!(s, "[options]");
        let _ =
            writeln!(s, "merge_within = {}\nmax_groundtruth_gap = {}", num(o.merge_within), num(o.max_groundtruth_gap));
        let _ = writeln!(s, "gross_range = {}\ngross_bearing = {}", num(o.gross_range), num(o.gross_bearing));
        let _ = writeln!(
            s,
            "occluder_radius = {}\nblind_ratio = {}\nblind_min_n = {}\n",
            num(o.occluder_radius),
            num(o.blind_ratio),
            o.blind_min_n
        );
        let f = &self.field_of_view;
        let _ =
            writeln!(s, "# The envelope of the {} non-gross landmark detections; the core drops 0.5 % each side.", f.n);
        let _ = writeln!(s, "[field_of_view]");
        let _ = writeln!(s, "bearing_min = {}\nbearing_max = {}", num(f.bearing_min), num(f.bearing_max));
        let _ = writeln!(s, "range_min = {}\nrange_max = {}", num(f.range_min), num(f.range_max));
        let _ = writeln!(
            s,
            "bearing_core = {}\nrange_core = {}\nn = {}\n",
            nums(&f.bearing_core),
            nums(&f.range_core),
            f.n
        );
        let d = &self.detection;
        let [lo, hi] = f.bearing_core;
        let _ = writeln!(s, "# P_D of unoccluded landmarks by true range, over the bearing bins inside the core");
        let _ = writeln!(s, "# [{lo:.3}, {hi:.3}] rad (blind bins of robots excluded):");
        for i in 0..d.range_edges.len().saturating_sub(1) {
            let c = d.row_within(i, lo, hi);
            let _ = writeln!(s, "#   r {:>4.1}-{:<4.1} m: {}", d.range_edges[i], d.range_edges[i + 1], p(&c));
        }
        let _ = writeln!(s, "# P_D by bearing bin (columns), rows as above; '.' = n < 20:");
        let _ = writeln!(
            s,
            "#   b from {}",
            d.bearing_edges.windows(2).map(|w| format!("{:+.2}", w[0])).collect::<Vec<_>>().join(" ")
        );
        for (i, (rn, rd)) in d.n.iter().zip(&d.detected).enumerate() {
            let cells: Vec<String> = rn
                .iter()
                .zip(rd)
                .map(|(n, k)| if *n < 20 { "  .  ".into() } else { format!("{:.2} ", *k as f64 / *n as f64) })
                .collect();
            let _ = writeln!(s, "#   r {:>4.1}: {}", d.range_edges[i], cells.join(""));
        }
        let _ = writeln!(s, "[detection]");
        let _ = writeln!(s, "range_edges = {}\nbearing_edges = {}", nums(&d.range_edges), nums(&d.bearing_edges));
        let _ = writeln!(s, "n = {}\ndetected = {}\n", rows(&d.n), rows(&d.detected));
        for bin in &self.noise {
            let _ = writeln!(s, "# true range {}-{} m: n {}", bin.range_lo, bin.range_hi, bin.stats.n);
            let _ = writeln!(
                s,
                "[[noise]]\nrange_lo = {}\nrange_hi = {}\nstats = {}\n",
                num(bin.range_lo),
                num(bin.range_hi),
                stats(&bin.stats)
            );
        }
        let o = &self.odometry;
        let _ = writeln!(
            s,
            "# Velocity commands against the ground truth over {} windows of ~{} s ({:.0} s): a random walk,",
            o.windows, o.window, o.seconds
        );
        let _ = writeln!(s, "# variance sigma^2 * dt per component (along, across: m/sqrt(s); heading: rad/sqrt(s)).");
        let _ = writeln!(
            s,
            "[odometry]\nwindows = {}\nwindow = {}\nseconds = {}\nalong = {}\nacross = {}\nheading = {}\n",
            o.windows,
            num(o.window),
            num(o.seconds),
            num(o.along),
            num(o.across),
            num(o.heading)
        );
        for r in &self.robot {
            let _ = writeln!(
                s,
                "# robot {}: P_D in view {} (logged frames only {}); {} blind interval(s)",
                r.id,
                p(&r.in_view),
                p(&r.in_view_logged),
                r.blind.len()
            );
            let _ = writeln!(s, "[[robot]]\nid = {}\nperiod = {}", r.id, num(r.period));
            let _ = writeln!(
                s,
                "frames_logged = {}\nframes_synthesized = {}\nframes_without_groundtruth = {}",
                r.frames_logged, r.frames_synthesized, r.frames_without_groundtruth
            );
            let _ = writeln!(
                s,
                "landmark_detections = {}\ngross = {}\nrobot_detections = {}\nunknown_detections = {}",
                r.landmark_detections, r.gross, r.robot_detections, r.unknown_detections
            );
            let _ = writeln!(s, "blind = [{}]", r.blind.iter().map(|b| nums(b)).collect::<Vec<_>>().join(", "));
            let _ = writeln!(s, "in_view = {}\nin_view_logged = {}", count(&r.in_view), count(&r.in_view_logged));
            let _ = writeln!(s, "burst = {}\nnoise = {}\n", burst(&r.burst), stats(&r.noise));
        }
        s
    }

    /// The calibrated detection probability of an unoccluded landmark at true
    /// `(range, bearing)` seen by `robot`: 0 outside the field of view or in the
    /// robot's blind mask, else the table's cell (`None` for a cell without
    /// opportunities, or an unknown robot).
    pub fn p_detect(&self, robot: u32, range: f64, bearing: f64) -> Option<f64> {
        let r = self.robot.iter().find(|r| r.id == robot)?;
        if !self.field_of_view.contains(range, bearing) || r.blind.iter().any(|b| (b[0]..b[1]).contains(&bearing)) {
            return Some(0.0);
        }
        self.detection.cell(range, bearing).filter(|c| c.n > 0).map(|c| c.p())
    }

    /// Reads a profile written by [`SensorProfile::to_toml`]; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, MrclamError> {
        let p: Self =
            toml::from_str(text).map_err(|e| MrclamError::Profile { file: file.into(), reason: e.to_string() })?;
        let d = &p.detection;
        let (nr, nb) = (d.range_edges.len().saturating_sub(1), d.bearing_edges.len().saturating_sub(1));
        let shaped = |m: &Vec<Vec<u64>>| m.len() == nr && m.iter().all(|r| r.len() == nb);
        if !(shaped(&d.n) && shaped(&d.detected)) {
            return Err(MrclamError::Profile {
                file: file.into(),
                reason: format!("detection.n and detection.detected must be {nr} x {nb} (from the edges)"),
            });
        }
        // A degenerate calibration (an empty measurement file gave `period =
        // inf` and σ = 0) would make every likelihood infinite.
        for r in &p.robot {
            // σ is measured only when the robot saw a landmark (noise.n > 0).
            let sigmas = if r.noise.n > 0 { [r.noise.range_sigma, r.noise.bearing_sigma] } else { [1.0, 1.0] };
            for (what, v) in [("period", r.period), ("range_sigma", sigmas[0]), ("bearing_sigma", sigmas[1])] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(MrclamError::Profile {
                        file: file.into(),
                        reason: format!(
                            "robot {}: {what} = {v}: must be finite and > 0 (a calibration without measurements?)",
                            r.id
                        ),
                    });
                }
            }
        }
        if d.n.iter().flatten().zip(d.detected.iter().flatten()).any(|(n, k)| k > n) {
            return Err(MrclamError::Profile {
                file: file.into(),
                reason: "detection.detected exceeds detection.n in a cell".into(),
            });
        }
        Ok(p)
    }
}
