//! The files of a sweep: per-mission CSV, point checkpoints, shard headers,
//! the summary CSV and the information JSON, and the keys that name a run.

use super::*;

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
    /// Estimator.
    pub scorer: Estimator,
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
        ]
        .into_iter()
        .chain(r.diagnostics.values().iter().map(u64::to_string))
        .chain([
            r.survey_detections.to_string(),
            r.seek_detections.to_string(),
            r.survey_steps.to_string(),
            r.survey_steps_seeing.to_string(),
        ])
        .collect()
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
        let scorer: Estimator = get(3).parse().map_err(|e: String| bad(3, &e))?;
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
            diagnostics: {
                let mut values = [0u64; Diagnostics::COUNT];
                for (k, v) in values.iter_mut().enumerate() {
                    *v = num!(DIAGNOSTICS_FROM + k, u64);
                }
                Diagnostics::from_values(values)
            },
        };
        rows.push(MissionRow { point: num!(0, usize), x: get(1).to_string(), series: get(2).to_string(), record });
    }
    Ok(rows)
}

impl Sweep {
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
