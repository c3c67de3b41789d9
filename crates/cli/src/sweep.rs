//! `naps sweep`: one thesis figure — a parameter sweep of paired missions.

use super::common::{Failure, OutKind, check_outputs, guard_output, interrupt_flag, progress_bar};
use naps_sweep::{Finished, FlightCache, PointSummary, Progress, RunRequest, Shard, Sweep, SweepDir, SweepError};
use std::path::{Path, PathBuf};
use std::time::Instant;

const AFTER_HELP: &str = "\
A sweep file (fixtures/figures/*.toml) names the swept configuration path(s) and values, the
series (scorer + overrides), n per point, the seed and the plot. At every point each series flies
the same worlds (mission i uses seed (S, i) at every point and in every series), so each series is
paired against the reference (McNemar's exact test, paired 95% interval).

Outputs in DIR (docs/OUTPUT.md describes every column):
  NAME.csv            one row per point and series: rate, SE, Wilson 95%, paired difference, ...
  NAME.svg            success [%] against the swept value, ±kσ error bars (the thesis' figure)
  NAME.missions.csv   one row per point, series and mission
  NAME.json           what was run: sweep-file hash, seed, n, configuration fingerprints
With --shard K/N only the missions i with i % N == K are flown and DIR gets
NAME.shard-K-of-N.missions.csv and NAME.shard-K-of-N.json; `naps merge` combines shards into
exactly the bytes of one unsharded run. Results are the same bytes for any thread count.

Each finished point is kept in DIR/.points/NAME/ (written atomically); after an interruption,
--resume reuses every point whose file matches (seed, n, shard, configurations) and ends with the
same bytes as an uninterrupted run.

Ctrl-C (or SIGTERM) stops cleanly: the missions in flight finish, the unfinished point is
discarded, every finished point stays in DIR/.points/NAME/, and the command prints how to resume;
exit code 130. A second Ctrl-C quits at once (no file is ever left half-written).

--flight-cache CDIR keeps every flown mission in CDIR, keyed by the point's and the series'
configuration fingerprints, scorer and seed, and takes from it every (series, mission) already
there instead of flying it: sweeps that share points (every figure repeats the baseline) fly them
once, with the same output bytes. `cargo xtask reproduce` uses OUT/.flights (emptied unless
--resume); a cache is only valid for the binary that filled it.

DIR/NAME.json records the run's configuration hash (n, seed, swept values, each series' scorer and
configuration fingerprint). A DIR that holds the results of a different run is refused (exit 2)
unless --force, so no directory silently mixes results.

Examples:
  naps sweep fixtures/figures/fig4-4.toml --quick --out out/quick
  naps sweep fixtures/figures/fig4-4.toml --shard 3/10 --out out/shards/3
  naps merge out/shards/* --out out/fig4-4";

/// Arguments of `naps sweep`.
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
// Negative numbers reach the value parser, which names the flag and the value.
#[command(allow_negative_numbers = true)]
pub(crate) struct Args {
    /// The sweep file (e.g. fixtures/figures/fig4-4.toml); its stem names the outputs.
    #[arg(value_name = "FIGURE.toml")]
    file: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out/sweeps")]
    out: PathBuf,
    /// Missions per point and series (default: the file's n, the thesis' n).
    #[arg(long, short = 'n', value_name = "N", conflicts_with = "quick")]
    missions: Option<u64>,
    /// Use the file's quick n (seconds per figure).
    #[arg(long)]
    quick: bool,
    /// Fly only shard K of N: the missions i with i % N == K, at every point.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// Reuse the finished points in DIR/.points that match this run.
    #[arg(long)]
    resume: bool,
    /// Replace the results of a different run (another configuration hash) in DIR.
    #[arg(long)]
    force: bool,
    /// Fly only these points (comma-separated indices from 0); the final
    /// outputs are written once every point is done (finish with --resume).
    #[arg(long, value_delimiter = ',', value_name = "i,j")]
    points: Option<Vec<usize>>,
    /// Print what would be flown (a last line `missions N`: points × series × missions) and exit.
    #[arg(long)]
    dry_run: bool,
    /// Take already flown missions from this directory and add the new ones
    /// (the same bytes as without it; see below).
    #[arg(long, value_name = "CDIR")]
    flight_cache: Option<PathBuf>,
}

/// The points `--points` names (every point without it), ascending and once each.
///
/// # Errors
/// A point the sweep `file` (of `all` points) does not have.
pub(crate) fn select_points(points: Option<&[usize]>, all: usize, file: &Path) -> Result<Vec<usize>, Failure> {
    let Some(list) = points else { return Ok((0..all).collect()) };
    if let Some(bad) = list.iter().find(|&&p| p >= all) {
        return Err(Failure::config(format!(
            "--points {bad}: {} has {all} points (0..{})",
            file.display(),
            all.saturating_sub(1)
        )));
    }
    let mut list = list.to_vec();
    list.sort_unstable();
    list.dedup();
    Ok(list)
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    let sweep = Sweep::from_file(&args.file).map_err(Failure::config)?;
    let n = match (args.missions, args.quick) {
        (Some(n), _) => n,
        (None, true) => sweep.quick_n,
        (None, false) => sweep.n,
    };
    super::run::check_missions(n, 0)?;
    let shard = args.shard.unwrap_or(Shard::WHOLE);
    let all = sweep.points.len();
    let selected = select_points(args.points.as_deref(), all, &args.file)?;
    let missions = shard.missions(n);
    let flights = sweep.flights(selected.len(), n, shard);
    if args.dry_run {
        println!(
            "sweep {} ({}, hash {}): {} of {all} points x {} series x {} missions (n = {n}, shard {shard})",
            sweep.name,
            args.file.display(),
            sweep.hash,
            selected.len(),
            sweep.series.len(),
            missions.len()
        );
        println!("missions {flights}");
        return Ok(());
    }
    let mut outputs = vec![("--out", args.out.as_path(), OutKind::Dir)];
    if let Some(cache) = &args.flight_cache {
        outputs.push(("--flight-cache", cache.as_path(), OutKind::Dir));
    }
    check_outputs(&outputs)?;
    let dir = SweepDir::new(&args.out, &sweep, shard);
    guard_output(&dir.manifest(), &sweep, n, args.force)?;
    let stop = interrupt_flag();
    let cache = args.flight_cache.as_deref().map(FlightCache::new).transpose().map_err(Failure::runtime)?;
    let started = Instant::now();
    let bar = Bar {
        bar: progress_bar(flights, &sweep.name),
        sweep: &sweep,
        of: selected.len(),
        per_point: sweep.flights(1, n, shard),
    };
    let request = RunRequest { n, points: selected.clone(), resume: args.resume };
    let done = match sweep.run_resumable(&dir, &request, &bar, &stop, cache.as_ref()) {
        Ok(done) => done,
        Err(stopped) => {
            bar.bar.finish_and_clear();
            return Err(if stopped.interrupted() {
                interrupted(&args, &dir, &stopped.kept, stopped.cause)
            } else {
                Failure::runtime(stopped.cause.map_or_else(String::new, |e| e.to_string()))
            });
        }
    };
    bar.bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let resumed = done.resumed;
    let mut note = if resumed > 0 { format!(", {resumed} points resumed") } else { String::new() };
    if let Some(c) = &cache {
        note.push_str(&format!(", {} flights reused from {}", done.cache_use.reused, c.dir().display()));
    }
    eprintln!(
        "{}: {} missions in {wall:.1} s on {} threads{note}",
        sweep.name,
        flights - bar.per_point * resumed as u64 - done.cache_use.reused,
        rayon::current_num_threads()
    );
    if selected.len() < all {
        println!(
            "{}: points {} done (kept in {}); finish with: {}",
            sweep.name,
            selected.iter().map(ToString::to_string).collect::<Vec<_>>().join(","),
            dir.points_dir().display(),
            resume_command(&args)
        );
        return Ok(());
    }
    match dir.finish(&sweep, n, done.into_rows()).map_err(Failure::runtime)? {
        Finished::Whole(outputs) => {
            print_summary(&sweep, n, &outputs.points);
            println!("wrote {}", dir.outputs_pattern());
        }
        Finished::Shard { rows } => println!(
            "{}: shard {shard}, {rows} rows; wrote {}; combine the shards with `naps merge DIR... --out DIR`",
            sweep.name,
            dir.outputs_pattern()
        ),
    }
    Ok(())
}

/// The progress bar of a sweep, told by the library's resumable run.
struct Bar<'a> {
    bar: super::common::Progress,
    sweep: &'a Sweep,
    /// Points selected.
    of: usize,
    /// Flights per point.
    per_point: u64,
}

impl Progress for Bar<'_> {
    fn point(&self, k: usize, point: usize) {
        let x = &self.sweep.points[point].x;
        let msg = format!("{} point {}/{} (x = {x})", self.sweep.name, k + 1, self.of);
        // A log (stderr not a terminal) gets one line per point, as it starts.
        self.bar.line(&format!("{}: point {}/{} (x = {x}) started", self.sweep.name, k + 1, self.of));
        self.bar.set_message(msg);
    }
    fn resumed(&self, _point: usize) {
        // Out of the count, so that the ETA is the remaining points'.
        self.bar.dec_length(self.per_point);
    }
    fn refly(&self, path: &Path, point: usize, why: &str) {
        self.bar.suspend(|| eprintln!("{}: flying point {point} again: {why}", path.display()));
    }
    fn flown(&self, k: u64) {
        self.bar.inc(k);
    }
}

/// The command that finishes this run: the same file, output, n and shard, with --resume.
fn resume_command(args: &Args) -> String {
    let mut c = format!("naps sweep {} --out {}", args.file.display(), args.out.display());
    match (args.missions, args.quick) {
        (Some(n), _) => c.push_str(&format!(" --missions {n}")),
        (None, true) => c.push_str(" --quick"),
        (None, false) => {}
    }
    if let Some(shard) = args.shard.filter(|s| !s.is_whole()) {
        c.push_str(&format!(" --shard {shard}"));
    }
    if let Some(cache) = &args.flight_cache {
        c.push_str(&format!(" --flight-cache {}", cache.display()));
    }
    c.push_str(" --resume");
    c
}

/// The failure of an interrupted sweep (exit code 130): what was kept, what
/// was discarded, and how to finish.
fn interrupted(args: &Args, dir: &SweepDir, kept: &[usize], during: Option<SweepError>) -> Failure {
    let kept_text = if kept.is_empty() {
        "no point was finished".to_string()
    } else {
        format!(
            "{} finished point(s) kept in {} (points {})",
            kept.len(),
            dir.points_dir().display(),
            kept.iter().map(ToString::to_string).collect::<Vec<_>>().join(",")
        )
    };
    let discarded = during.map(|e| format!("; {e}")).unwrap_or_default();
    Failure {
        code: 130,
        message: format!(
            "interrupted: {kept_text}{discarded}; no output file was left half-written. Finish with: {}",
            resume_command(args)
        ),
    }
}

/// Prints one line per point: each series' rate ± its error bar, and each
/// series against the reference.
pub(crate) fn print_summary(sweep: &Sweep, n: u64, points: &[PointSummary]) {
    let k = sweep.error_bars;
    println!("{}: {} — n = {n} per point and series, error bars ±{k}σ", sweep.name, sweep.title_for(n));
    let reference = &sweep.series[sweep.reference].name;
    for ps in points {
        let mut line = format!("  x = {:<22}", ps.x.to_string());
        for (spec, s) in sweep.series.iter().zip(&ps.series) {
            line.push_str(&format!("  {} {:5.1}% ± {:4.1}", spec.name, 100.0 * s.rate, 100.0 * k * s.standard_error));
        }
        for (spec, d) in sweep.series.iter().zip(&ps.paired) {
            if let Some(d) = d {
                line.push_str(&format!(
                    "  [{} − {reference}: {:+.1} pts, {}]",
                    spec.name,
                    100.0 * d.difference,
                    p_value(d.mcnemar_p)
                ));
            }
        }
        println!("{line}");
    }
}

/// A p-value for the console: two decimals, or `p < 0.001`.
fn p_value(p: f64) -> String {
    if p < 0.001 {
        "p < 0.001".to_string()
    } else if p < 0.01 {
        format!("p = {p:.3}")
    } else {
        format!("p = {p:.2}")
    }
}
