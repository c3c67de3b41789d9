//! Parsers of the five MRCLAM file kinds, from text (so that every behaviour
//! is testable without files); [`crate::Dataset::from_dir`] calls them.
//!
//! Common rules: a line whose first non-blank character is `#` is a comment
//! (the files open with four); blank lines are skipped; fields are separated
//! by any whitespace (the files use a tab and spaces); the number of fields
//! is exact; numbers must be finite; integers (subjects, barcodes) are plain
//! non-negative decimals. A violation is a [`MrclamError::Parse`] naming the
//! file, the 1-based line, the field and the text — the first one met.

use crate::MrclamError;
use naps_geometry::Pose2;
use std::collections::BTreeMap;

/// How a time-stamped file was read: what was kept, reordered or dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FileReport {
    /// Data records kept.
    pub records: usize,
    /// Comment lines (`#`) skipped.
    pub comment_lines: usize,
    /// Records whose time is earlier than the previous record's: the file is
    /// re-sorted by time (stable), so they are kept.
    pub out_of_order: usize,
    /// Records whose time equals the previous record's. Ground truth keeps
    /// the first of them, odometry the last (the later command supersedes a
    /// command held for 0 s); measurements keep all (one camera frame).
    pub repeated_times: usize,
    /// Records dropped because of a repeated time (ground truth, odometry).
    pub dropped: usize,
}

/// One landmark of `Landmark_Groundtruth.dat` (Vicon survey).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landmark {
    /// Subject number (not its barcode).
    pub subject: u32,
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Standard deviation of `x`, metres.
    pub sigma_x: f64,
    /// Standard deviation of `y`, metres.
    pub sigma_y: f64,
}

/// One ground-truth pose of `Robot{i}_Groundtruth.dat`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruthPose {
    /// UNIX time, seconds.
    pub time: f64,
    /// The pose (heading as logged).
    pub pose: Pose2,
}

/// One velocity command of `Robot{i}_Odometry.dat`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryRecord {
    /// UNIX time, seconds.
    pub time: f64,
    /// Forward speed, m/s.
    pub v: f64,
    /// Turn rate, rad/s.
    pub omega: f64,
}

/// One detection of `Robot{i}_Measurement.dat`, with its barcode: the
/// ground-truth association. Only the scoring side may read this record
/// ([`crate::split`] separates it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasurementRecord {
    /// UNIX time, seconds.
    pub time: f64,
    /// The barcode read (column 2; the files' header calls it "Subject #", but
    /// it is a barcode — map it through `Barcodes.dat`).
    pub barcode: u32,
    /// Range, metres (> 0).
    pub range: f64,
    /// Bearing, radians, counter-clockwise from the robot's heading.
    pub bearing: f64,
}

/// `Barcodes.dat`: subject ↔ barcode, both one-to-one.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct BarcodeTable {
    by_barcode: BTreeMap<u32, u32>,
    by_subject: BTreeMap<u32, u32>,
}

impl BarcodeTable {
    /// The subject carrying `barcode`, if the table has it.
    pub fn subject_of(&self, barcode: u32) -> Option<u32> {
        self.by_barcode.get(&barcode).copied()
    }

    /// The barcode of `subject`, if the table has it.
    pub fn barcode_of(&self, subject: u32) -> Option<u32> {
        self.by_subject.get(&subject).copied()
    }

    /// The pairs `(subject, barcode)` by subject.
    pub fn iter(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.by_subject.iter().map(|(s, b)| (*s, *b))
    }

    /// The number of entries.
    pub fn len(&self) -> usize {
        self.by_subject.len()
    }

    /// Whether the table is empty.
    pub fn is_empty(&self) -> bool {
        self.by_subject.is_empty()
    }
}

/// One data line: its 1-based number, its text, its fields.
type DataLine<'a> = (usize, &'a str, Vec<&'a str>);

/// The data lines of `text`, and the number of comment lines.
fn data_lines(text: &str) -> (Vec<DataLine<'_>>, usize) {
    let mut comments = 0;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with('#') {
            comments += 1;
        } else if !t.is_empty() {
            out.push((k + 1, line, t.split_whitespace().collect()));
        }
    }
    (out, comments)
}

/// Checks the field count of one line.
fn arity(file: &str, line: usize, text: &str, fields: &[&str], names: &str, n: usize) -> Result<(), MrclamError> {
    if fields.len() == n {
        Ok(())
    } else {
        Err(MrclamError::parse(file, line, "line", format!("{} fields, expected {n} ({names})", fields.len()), text))
    }
}

fn real(file: &str, line: usize, text: &str, field: &'static str, tok: &str) -> Result<f64, MrclamError> {
    match tok.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(MrclamError::parse(file, line, field, format!("{v} is not finite"), text)),
        Err(_) => Err(MrclamError::parse(file, line, field, format!("{tok:?} is not a number"), text)),
    }
}

fn integer(file: &str, line: usize, text: &str, field: &'static str, tok: &str) -> Result<u32, MrclamError> {
    tok.parse::<u32>()
        .map_err(|_| MrclamError::parse(file, line, field, format!("{tok:?} is not a non-negative integer"), text))
}

/// Parses `Barcodes.dat` (`subject barcode`); a subject or barcode listed
/// twice is a [`MrclamError::Duplicate`].
pub fn parse_barcodes(text: &str, file: &str) -> Result<BarcodeTable, MrclamError> {
    let (lines, _) = data_lines(text);
    let mut table = BarcodeTable::default();
    let mut line_of_subject = BTreeMap::new();
    let mut line_of_barcode = BTreeMap::new();
    for (n, raw, f) in lines {
        arity(file, n, raw, &f, "subject barcode", 2)?;
        let subject = integer(file, n, raw, "subject", f[0])?;
        let barcode = integer(file, n, raw, "barcode", f[1])?;
        if let Some(first) = line_of_subject.insert(subject, n) {
            return Err(MrclamError::Duplicate { file: file.into(), line: n, first, what: "subject", key: subject });
        }
        if let Some(first) = line_of_barcode.insert(barcode, n) {
            return Err(MrclamError::Duplicate { file: file.into(), line: n, first, what: "barcode", key: barcode });
        }
        table.by_barcode.insert(barcode, subject);
        table.by_subject.insert(subject, barcode);
    }
    Ok(table)
}

/// Parses `Landmark_Groundtruth.dat` (`subject x y σx σy`), in file order; a
/// subject listed twice is a [`MrclamError::Duplicate`], a negative σ a
/// [`MrclamError::Parse`].
pub fn parse_landmarks(text: &str, file: &str) -> Result<Vec<Landmark>, MrclamError> {
    let (lines, _) = data_lines(text);
    let mut out = Vec::with_capacity(lines.len());
    let mut line_of = BTreeMap::new();
    for (n, raw, f) in lines {
        arity(file, n, raw, &f, "subject x y sigma_x sigma_y", 5)?;
        let subject = integer(file, n, raw, "subject", f[0])?;
        let x = real(file, n, raw, "x", f[1])?;
        let y = real(file, n, raw, "y", f[2])?;
        let sigma_x = real(file, n, raw, "sigma_x", f[3])?;
        let sigma_y = real(file, n, raw, "sigma_y", f[4])?;
        for (field, s) in [("sigma_x", sigma_x), ("sigma_y", sigma_y)] {
            if s < 0.0 {
                return Err(MrclamError::parse(file, n, field, format!("{s} is negative"), raw));
            }
        }
        if let Some(first) = line_of.insert(subject, n) {
            return Err(MrclamError::Duplicate { file: file.into(), line: n, first, what: "subject", key: subject });
        }
        out.push(Landmark { subject, x, y, sigma_x, sigma_y });
    }
    Ok(out)
}

/// Sorts by time (stable) and counts what [`FileReport`] counts; `keep_last`
/// chooses which record of a repeated time survives (`None`: keep all).
fn order<T: Copy>(
    mut v: Vec<T>,
    time: impl Fn(&T) -> f64,
    keep_last: Option<bool>,
    comments: usize,
) -> (Vec<T>, FileReport) {
    let mut report = FileReport { comment_lines: comments, ..FileReport::default() };
    report.out_of_order = v.windows(2).filter(|w| time(&w[1]) < time(&w[0])).count();
    if report.out_of_order > 0 {
        v.sort_by(|a, b| time(a).total_cmp(&time(b)));
    }
    report.repeated_times = v.windows(2).filter(|w| time(&w[1]) == time(&w[0])).count();
    if let Some(last) = keep_last {
        let mut kept: Vec<T> = Vec::with_capacity(v.len());
        for r in v {
            match kept.last_mut() {
                Some(prev) if time(prev) == time(&r) => {
                    if last {
                        *prev = r;
                    }
                    report.dropped += 1;
                }
                _ => kept.push(r),
            }
        }
        v = kept;
    }
    report.records = v.len();
    (v, report)
}

/// Parses `Robot{i}_Groundtruth.dat` (`time x y θ`), sorted by time; of
/// records with one time the first is kept.
pub fn parse_groundtruth(text: &str, file: &str) -> Result<(Vec<GroundTruthPose>, FileReport), MrclamError> {
    let (lines, comments) = data_lines(text);
    let mut out = Vec::with_capacity(lines.len());
    for (n, raw, f) in lines {
        arity(file, n, raw, &f, "time x y orientation", 4)?;
        let time = real(file, n, raw, "time", f[0])?;
        let x = real(file, n, raw, "x", f[1])?;
        let y = real(file, n, raw, "y", f[2])?;
        let theta = real(file, n, raw, "orientation", f[3])?;
        out.push(GroundTruthPose { time, pose: Pose2::new(x, y, theta) });
    }
    Ok(order(out, |r| r.time, Some(false), comments))
}

/// Parses `Robot{i}_Odometry.dat` (`time v ω`), sorted by time; of records
/// with one time the last is kept.
pub fn parse_odometry(text: &str, file: &str) -> Result<(Vec<OdometryRecord>, FileReport), MrclamError> {
    let (lines, comments) = data_lines(text);
    let mut out = Vec::with_capacity(lines.len());
    for (n, raw, f) in lines {
        arity(file, n, raw, &f, "time forward_velocity angular_velocity", 3)?;
        let time = real(file, n, raw, "time", f[0])?;
        let v = real(file, n, raw, "forward_velocity", f[1])?;
        let omega = real(file, n, raw, "angular_velocity", f[2])?;
        out.push(OdometryRecord { time, v, omega });
    }
    Ok(order(out, |r| r.time, Some(true), comments))
}

/// Parses `Robot{i}_Measurement.dat` (`time barcode range bearing`), sorted
/// by time (stable: the file's order within one time); every record is kept;
/// a range ≤ 0 is a [`MrclamError::Parse`].
pub fn parse_measurements(text: &str, file: &str) -> Result<(Vec<MeasurementRecord>, FileReport), MrclamError> {
    let (lines, comments) = data_lines(text);
    let mut out = Vec::with_capacity(lines.len());
    for (n, raw, f) in lines {
        arity(file, n, raw, &f, "time barcode range bearing", 4)?;
        let time = real(file, n, raw, "time", f[0])?;
        let barcode = integer(file, n, raw, "barcode", f[1])?;
        let range = real(file, n, raw, "range", f[2])?;
        let bearing = real(file, n, raw, "bearing", f[3])?;
        if range <= 0.0 {
            return Err(MrclamError::parse(file, n, "range", format!("{range} is not > 0"), raw));
        }
        out.push(MeasurementRecord { time, barcode, range, bearing });
    }
    Ok(order(out, |r| r.time, None, comments))
}
