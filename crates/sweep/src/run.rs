//! Flying a sweep and summarising it: points, series, missions, records.

use super::*;

impl Sweep {
    /// Point `point` and each series' prepared configuration there.
    ///
    /// # Errors
    /// [`SweepError::Records`] for a point the sweep does not have; [`SweepError::Mission`] for
    /// a series whose configuration cannot be prepared.
    pub(crate) fn prepared(&self, point: usize) -> Result<(&Point, Vec<Prepared>), SweepError> {
        let p = self.points.get(point).ok_or_else(|| SweepError::Records {
            origin: self.origin.clone(),
            message: format!("no point {point}: the sweep has {} points", self.points.len()),
        })?;
        let mut preps = Vec::with_capacity(self.series.len());
        for (s, config) in p.series.iter().enumerate() {
            preps.push(Prepared::new(config.clone()).map_err(|e| self.mission_error(point, s, e))?);
        }
        Ok((p, preps))
    }

    /// A mission's failure at point `point`, series `series`.
    pub(crate) fn mission_error(
        &self,
        point: usize,
        series: usize,
        source: naps_experiment::ExperimentError,
    ) -> SweepError {
        SweepError::Mission {
            file: self.origin.clone(),
            point,
            x: self.points.get(point).map(|p| p.x.to_string()).unwrap_or_default(),
            series: self.series.get(series).map(|s| s.name.clone()).unwrap_or_default(),
            source: Box::new(source),
        }
    }

    /// Missions flown (one per mission, point and series) for `n` missions
    /// per point, shard `shard`, at `points` points.
    pub fn flights(&self, points: usize, n: u64, shard: Shard) -> u64 {
        shard.missions(n).len() as u64 * points as u64 * self.series.len() as u64
    }

    /// Flies `missions` of point `point` with every series, in parallel.
    /// `progress(k)` is called (from any thread) each time `k` more flights
    /// are done. Rows come back series by series, missions in the order given.
    ///
    /// # Errors
    /// [`SweepError::Mission`] for the first failure in mission order (a
    /// configuration that passed [`Sweep::from_toml_str`] should not fail).
    pub fn run_point(
        &self,
        point: usize,
        missions: &[u64],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<MissionRow>, SweepError> {
        self.run_point_until(point, missions, progress, &AtomicBool::new(false))
    }

    /// [`Sweep::run_point`], stopping early once `stop` is raised (by a
    /// Ctrl-C handler, say): missions not yet started are skipped, those in
    /// flight finish, and the point's rows are dropped, so what a caller keeps
    /// is always whole points. The rows of a point that does finish are the
    /// same bytes as [`Sweep::run_point`]'s.
    ///
    /// # Errors
    /// As [`Sweep::run_point`], and [`SweepError::Interrupted`] when `stop`
    /// was raised before every mission was flown.
    pub fn run_point_until(
        &self,
        point: usize,
        missions: &[u64],
        progress: &(dyn Fn(u64) + Sync),
        stop: &AtomicBool,
    ) -> Result<Vec<MissionRow>, SweepError> {
        Ok(self.run_point_cached(point, missions, progress, stop, None)?.0)
    }

    /// [`Sweep::run_point_until`] with a [`FlightCache`]: every (series,
    /// mission) found in the cache is taken from it instead of flown, the
    /// flights made are added to it, and the rows are those of an uncached
    /// run, bit for bit (flights.rs). A cache file that cannot be read is
    /// flown again and rewritten. Also says how many flights were flown and
    /// how many reused.
    ///
    /// # Errors
    /// As [`Sweep::run_point_until`], and [`SweepError::Read`] when the
    /// cache cannot be written.
    pub fn run_point_cached(
        &self,
        point: usize,
        missions: &[u64],
        progress: &(dyn Fn(u64) + Sync),
        stop: &AtomicBool,
        cache: Option<&FlightCache>,
    ) -> Result<(Vec<MissionRow>, CacheUse), SweepError> {
        let (p, preps) = self.prepared(point)?;
        let fail = |s: usize, e| self.mission_error(point, s, e);
        let keys: Vec<FlightKey> = p
            .series
            .iter()
            .zip(&self.series)
            .map(|(config, spec)| FlightKey::new(&p.config, config, spec.scorer, self.seed))
            .collect();
        let cached: Vec<Flights> =
            keys.iter().map(|k| cache.and_then(|c| c.load(k).ok()).unwrap_or_default()).collect();
        let flights = self.series.len() as u64;
        let flown = AtomicU64::new(0);
        let per_mission: Vec<Result<Vec<MissionRecord>, SweepError>> = missions
            .par_iter()
            .map(|&m| {
                if stop.load(Ordering::Relaxed) {
                    return Err(SweepError::Interrupted {
                        point,
                        flown: flown.load(Ordering::Relaxed),
                        missions: missions.len() as u64,
                    });
                }
                let seed = MissionSeed { master: self.seed, mission: m };
                let mut world = None;
                let mut out = Vec::with_capacity(self.series.len());
                for (s, (spec, prep)) in self.series.iter().zip(&preps).enumerate() {
                    let record = match cached[s].get(&m) {
                        Some(r) => r.clone(),
                        None => {
                            let world = world.get_or_insert_with(|| sample_world(&p.config, &seed));
                            fly(prep, world, &seed, spec.scorer, false).map_err(|e| fail(s, e))?.0
                        }
                    };
                    out.push(record);
                }
                progress(flights);
                flown.fetch_add(1, Ordering::Relaxed);
                Ok(out)
            })
            .collect();
        if stop.load(Ordering::Relaxed) && per_mission.iter().any(Result::is_err) {
            // Report the interruption, not a mission error it may hide.
            return Err(SweepError::Interrupted {
                point,
                flown: flown.load(Ordering::Relaxed),
                missions: missions.len() as u64,
            });
        }
        let per_mission = per_mission.into_iter().collect::<Result<Vec<_>, _>>()?;
        let mut used = CacheUse::default();
        for (s, (key, mut stored)) in keys.iter().zip(cached).enumerate() {
            let before = stored.len();
            for records in &per_mission {
                stored.entry(records[s].mission).or_insert_with(|| records[s].clone());
            }
            let added = (stored.len() - before) as u64;
            used.flown += added;
            used.reused += missions.len() as u64 - added;
            if let (Some(c), true) = (cache, added > 0) {
                c.store(key, &stored)?;
            }
        }
        let x = p.x.to_string();
        let mut rows = Vec::with_capacity(missions.len() * self.series.len());
        for (spec, records) in self.series.iter().zip(series_major(per_mission, self.series.len())) {
            for record in records {
                rows.push(MissionRow { point, x: x.clone(), series: spec.name.clone(), record });
            }
        }
        Ok((rows, used))
    }

    /// Flies shard `shard` of `n` missions at every point ([`Sweep::run_point`] in turn).
    ///
    /// # Errors
    /// As [`Sweep::run_point`].
    pub fn run(&self, n: u64, shard: Shard, progress: &(dyn Fn(u64) + Sync)) -> Result<Vec<MissionRow>, SweepError> {
        let missions = shard.missions(n);
        let mut rows = Vec::new();
        for point in 0..self.points.len() {
            rows.extend(self.run_point(point, &missions, progress)?);
        }
        Ok(rows)
    }

    /// Sorts complete rows into `[point][series][mission]`, checking that
    /// each belongs to this sweep and that every mission `0 .. n` of every
    /// point and series is present exactly once.
    ///
    /// # Errors
    /// [`SweepError::Records`] for a row that does not fit, a duplicate or a missing mission.
    pub fn assemble(&self, n: u64, rows: Vec<MissionRow>) -> Result<Vec<Vec<Vec<MissionRecord>>>, SweepError> {
        let fail = |message: String| SweepError::Records { origin: self.name.clone(), message };
        let n_usize = usize::try_from(n).map_err(|_| fail(format!("n = {n} is too large")))?;
        let mut slots: Vec<Vec<Vec<Option<MissionRecord>>>> =
            self.points.iter().map(|_| self.series.iter().map(|_| vec![None; n_usize]).collect()).collect();
        for row in rows {
            let Some(p) = self.points.get(row.point) else {
                return Err(fail(format!("a row of point {}: the sweep has {} points", row.point, self.points.len())));
            };
            if row.x != p.x.to_string() {
                return Err(fail(format!("a row of point {} has x = {}, the sweep says {}", row.point, row.x, p.x)));
            }
            let Some(s) = self.series.iter().position(|s| s.name == row.series) else {
                return Err(fail(format!("a row of series '{}', which the sweep does not have", row.series)));
            };
            if row.record.scorer != self.series[s].scorer {
                return Err(fail(format!(
                    "series '{}' was flown with {}, the sweep says {}",
                    row.series, row.record.scorer, self.series[s].scorer
                )));
            }
            let m = row.record.mission;
            let slot = usize::try_from(m).ok().and_then(|i| slots[row.point][s].get_mut(i)).ok_or_else(|| {
                fail(format!(
                    "mission {m} of point {}, series '{}': only missions 0..{n} belong to the sweep",
                    row.point, row.series
                ))
            })?;
            if slot.is_some() {
                return Err(fail(format!(
                    "mission {m} of point {}, series '{}' is present twice",
                    row.point, row.series
                )));
            }
            *slot = Some(row.record);
        }
        let mut missing = Vec::new();
        let mut out = Vec::with_capacity(slots.len());
        for (p, per_point) in slots.into_iter().enumerate() {
            let mut series = Vec::with_capacity(per_point.len());
            for (s, per_series) in per_point.into_iter().enumerate() {
                let mut records = Vec::with_capacity(per_series.len());
                for (m, r) in per_series.into_iter().enumerate() {
                    match r {
                        Some(r) => records.push(r),
                        None => missing.push((p, s, m)),
                    }
                }
                series.push(records);
            }
            out.push(series);
        }
        if let Some(&(p, s, m)) = missing.first() {
            return Err(fail(format!(
                "{} missions are missing, the first mission {m} of point {p}, series '{}' (is a shard missing?)",
                missing.len(),
                self.series[s].name
            )));
        }
        Ok(out)
    }

    /// The statistics of assembled records ([`Sweep::assemble`]): per point
    /// and series [`summarize_series`], and each series paired against the
    /// reference with [`compare`].
    pub fn summarize(&self, records: &[Vec<Vec<MissionRecord>>]) -> Vec<PointSummary> {
        let reference = self.series[self.reference].scorer;
        records
            .iter()
            .zip(&self.points)
            .map(|(per_point, p)| {
                let refs: Vec<Vec<&MissionRecord>> = per_point.iter().map(|s| s.iter().collect()).collect();
                let series =
                    self.series.iter().zip(&refs).map(|(spec, rs)| summarize_series(spec.scorer, rs)).collect();
                let paired = self
                    .series
                    .iter()
                    .enumerate()
                    .map(|(s, spec)| {
                        (s != self.reference).then(|| compare(spec.scorer, &refs[s], reference, &refs[self.reference]))
                    })
                    .collect();
                PointSummary { point: p.index, x: p.x.clone(), series, paired }
            })
            .collect()
    }

    /// Everything an unsharded run writes, from complete rows (in any order).
    ///
    /// # Errors
    /// As [`Sweep::assemble`].
    pub fn outputs(&self, n: u64, rows: Vec<MissionRow>) -> Result<SweepOutputs, SweepError> {
        let records = self.assemble(n, rows)?;
        let points = self.summarize(&records);
        let mut sorted = Vec::with_capacity(
            records.len() * self.series.len() * records.first().map_or(0, |r| r.first().map_or(0, Vec::len)),
        );
        for (p, per_point) in records.into_iter().enumerate() {
            let x = self.points[p].x.to_string();
            for (s, per_series) in per_point.into_iter().enumerate() {
                for record in per_series {
                    sorted.push(MissionRow { point: p, x: x.clone(), series: self.series[s].name.clone(), record });
                }
            }
        }
        Ok(SweepOutputs {
            summary_csv: self.summary_csv(&points)?,
            missions_csv: missions_csv(&sorted)?,
            svg: self.svg(n, &points),
            info_json: self.info_json(n)?,
            points,
        })
    }

    /// The plot: success [%] against the swept value, a line (or bars) per
    /// series with ±k·σ error bars, the legend, the title and the caption.
    pub fn svg(&self, n: u64, points: &[PointSummary]) -> String {
        let categorical = self.is_categorical();
        let x_axis = if categorical {
            XAxis::Categorical(self.points.iter().map(|p| p.label.clone()).collect())
        } else {
            XAxis::Numeric
        };
        let series = self
            .series
            .iter()
            .enumerate()
            .map(|(s, spec)| Series {
                name: spec.name.clone(),
                color: Some(spec.color.clone()),
                marker: Some(spec.marker),
                points: points
                    .iter()
                    .map(|ps| {
                        let x = match ps.x {
                            XValue::Number(v) => v,
                            XValue::Category(_) => ps.point as f64,
                        };
                        let sum = &ps.series[s];
                        (x, 100.0 * sum.rate, 100.0 * self.error_bars * sum.standard_error)
                    })
                    .collect(),
            })
            .collect();
        let sigma = format!("±{}σ", self.error_bars);
        let mut caption = self.figure.clone();
        if !self.caption.is_empty() {
            caption.push_str(": ");
            caption.push_str(self.caption.trim());
        }
        caption.push_str(&format!(
            " (error bars {sigma}; n = {n} missions per point and series on paired worlds; seed {}; {})",
            self.seed, self.file_name
        ));
        LineChart {
            title: self.title_for(n),
            x_label: self.x_label.clone(),
            y_label: self.y_label.clone(),
            x_axis,
            y_range: None,
            y_bounds: Some((0.0, 100.0)),
            bars: self.chart == ChartKind::Bars,
            notes: vec![caption],
            series,
        }
        .render(PLOT_WIDTH, PLOT_HEIGHT)
    }
}

/// Per-mission results (one per series each, in series order) regrouped series by series:
/// every mission of the first series, in mission order, then the second's, … — the order
/// every file of a point lists its rows in.
pub(crate) fn series_major<R>(per_mission: Vec<Vec<R>>, series: usize) -> Vec<Vec<R>> {
    let mut out: Vec<Vec<R>> = (0..series).map(|_| Vec::with_capacity(per_mission.len())).collect();
    for results in per_mission {
        for (list, r) in out.iter_mut().zip(results) {
            list.push(r);
        }
    }
    out
}
