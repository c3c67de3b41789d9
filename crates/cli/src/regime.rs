//! `naps regime`: where negative information pays, from the sweeps' per-mission records
//! (`naps_sweep::regime`; nothing is flown, except by `naps regime lost`).

use super::Failure;
use super::common::write_atomic;
use naps_experiment::stats::Z95;
use naps_sweep::regime::{self, draw, front, lineage, map};
use std::path::{Path, PathBuf};

/// Arguments of `naps regime`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
map, front and why fly nothing: every output is computed from the per-mission CSVs that
`naps sweep` wrote (docs/OUTPUT.md), so it can be recomputed from committed records. lost flies
a sweep's missions again (the same worlds, seeds and records as `naps sweep`), because a record
keeps whether a consistent hypothesis survived, not how the last one died. docs/REGIME.md shows
the results and how they were made.

Examples:
  naps regime map fixtures/regime/visibility.map.toml --out docs/regime/visibility
  naps regime front --missions pareto.missions.csv --costs docs/regime/cpu-per-mission.csv --out front
  naps regime why --missions docs/regime/pareto/pareto-hypotheses.missions.csv
  naps regime lost fixtures/sweeps/pareto-hypotheses.toml -n 20 --points 0 --out lost")]
pub(crate) struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, clap::Subcommand)]
enum What {
    /// A regime map: NAPS − POS per cell of a 2-D grid (one sweep per row); writes OUT.csv and OUT.svg.
    Map {
        /// The map file (TOML): title, axis labels, the two series, one [[row]] per sweep's missions CSV.
        file: PathBuf,
        /// Output stem: OUT.csv (one line per cell) and OUT.svg (the heat map).
        #[arg(long)]
        out: PathBuf,
    },
    /// The compute-matched front: success against cost per mission, and paired differences at equal cost.
    Front {
        /// The sweep's per-mission CSV (a sweep over the hypothesis cap, one series per scorer).
        #[arg(long)]
        missions: PathBuf,
        /// A cost CSV with columns scorer, KEY and VALUE (repetitions are reduced to their median).
        #[arg(long)]
        costs: PathBuf,
        /// The cost CSV's column that matches the sweep's swept value.
        #[arg(long, default_value = "max_hypotheses")]
        key_column: String,
        /// The cost CSV's column of cost per mission.
        #[arg(long, default_value = "ms_per_mission")]
        value_column: String,
        /// The cost axis' label.
        #[arg(long, default_value = "CPU per mission [ms], one thread")]
        cost_label: String,
        /// Output stem: OUT.csv (the front), OUT.equal-cost.csv and OUT.svg.
        #[arg(long)]
        out: PathBuf,
    },
    /// Why missions fail: per point and series, successes and the three causes of failure.
    Why {
        /// A sweep's per-mission CSV.
        #[arg(long)]
        missions: PathBuf,
        /// Also write the table as CSV here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Why no consistent hypothesis survived: flies a sweep again and splits the taxonomy's
    /// class (i) by the rule of the tree that removed the last consistent hypothesis (never
    /// made, the assignment cap, the minimum score, the Bhattacharyya test, the cap H).
    Lost {
        /// The sweep file (e.g. fixtures/sweeps/pareto-hypotheses.toml).
        #[arg(value_name = "SWEEP.toml")]
        file: PathBuf,
        /// Missions per point and series (default: the file's n).
        #[arg(long, short = 'n', value_name = "N")]
        missions: Option<u64>,
        /// Only these points (comma-separated indices from 0).
        #[arg(long, value_delimiter = ',', value_name = "i,j")]
        points: Option<Vec<usize>>,
        /// Output stem: OUT.csv (per point and series: the classes, class (i) by rule, the
        /// median step lost) and OUT.missions.csv (one line per mission whose lineage died).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print what would be flown (a last line `missions N`: points × series × missions) and exit.
        #[arg(long)]
        dry_run: bool,
    },
}

fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(ext);
    PathBuf::from(s)
}

fn data(e: regime::RegimeError) -> Failure {
    Failure::config(e)
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    match args.what {
        What::Map { file, out } => {
            let origin = file.display().to_string();
            let text = std::fs::read_to_string(&file).map_err(|e| Failure::config(format!("{origin}: {e}")))?;
            let spec = map::MapSpec::from_toml_str(&text, &origin).map_err(data)?;
            let cells = map::cells(&spec.read_rows().map_err(data)?, &spec.reference, &spec.series).map_err(data)?;
            let (csv, svg) = (map::cells_csv(&cells), draw::heatmap_svg(&spec, &cells));
            write_atomic(&with_ext(&out, ".csv"), csv.as_bytes())?;
            write_atomic(&with_ext(&out, ".svg"), svg.as_bytes())?;
            println!(
                "{}: {} − {}, points [95 % CI] (* the interval excludes 0)",
                spec.title, spec.series, spec.reference
            );
            for c in &cells {
                let (d, lo, hi) = c.difference_points();
                let star = if c.significant() { "*" } else { " " };
                println!(
                    "  {} = {:>6}  x = {:>6}  {d:+6.1} [{lo:+6.1}, {hi:+6.1}]{star}  n = {}",
                    spec.y_label,
                    c.row_label,
                    c.x,
                    c.paired.n()
                );
            }
            Ok(())
        }
        What::Front { missions, costs, key_column, value_column, cost_label, out } => {
            let origin = missions.display().to_string();
            let rows = regime::read_missions(&origin).map_err(data)?;
            let cost_origin = costs.display().to_string();
            let text = std::fs::read_to_string(&costs).map_err(|e| Failure::config(format!("{cost_origin}: {e}")))?;
            let costs = front::parse_costs(&text, &cost_origin, &key_column, &value_column).map_err(data)?;
            let points = front::front(&rows, &costs, &origin).map_err(data)?;
            let pairs = front::equal_cost(&points, &origin).map_err(data)?;
            let title = "Success against cost per mission (Wilson 95 %)";
            write_atomic(&with_ext(&out, ".csv"), front::front_csv(&points).as_bytes())?;
            write_atomic(&with_ext(&out, ".equal-cost.csv"), front::equal_cost_csv(&points, &pairs).as_bytes())?;
            write_atomic(&with_ext(&out, ".svg"), draw::front_svg(title, &cost_label, &points).as_bytes())?;
            println!("front ({value_column} per mission, success %):");
            for p in &points {
                println!("  {:<6} H = {:>4}  {:>10.3}  {:5.1} %", p.series, p.x, p.cost, 100.0 * p.success.rate());
            }
            println!("at equal cost (the other series interpolated mission by mission), points [95 % CI]:");
            for e in &pairs {
                let a = &points[e.a];
                let (lo, hi) = e.interval(Z95);
                println!(
                    "  {} H = {} − {} at the same cost (between H = {} and {}): {:+.1} [{:+.1}, {:+.1}]",
                    a.series,
                    a.x,
                    e.other,
                    points[e.low].x,
                    points[e.high].x,
                    100.0 * e.difference,
                    100.0 * lo,
                    100.0 * hi
                );
            }
            Ok(())
        }
        What::Why { missions, out } => {
            let rows = regime::read_missions(&missions.display().to_string()).map_err(data)?;
            let table = regime::taxonomy(&rows);
            if let Some(path) = out {
                write_atomic(&path, table.as_bytes())?;
            }
            print!("{table}");
            Ok(())
        }
        What::Lost { file, missions, points, out, dry_run } => {
            lost(&file, missions, points.as_deref(), out.as_deref(), dry_run)
        }
    }
}

/// `naps regime lost`.
fn lost(
    file: &Path,
    missions: Option<u64>,
    points: Option<&[usize]>,
    out: Option<&Path>,
    dry_run: bool,
) -> Result<(), Failure> {
    let sweep = naps_sweep::Sweep::from_file(file).map_err(Failure::config)?;
    let n = missions.unwrap_or(sweep.n);
    super::run::check_missions(n, 0)?;
    let selected = super::sweep::select_points(points, sweep.points.len(), file)?;
    let flights = sweep.flights(selected.len(), n, naps_sweep::Shard::WHOLE);
    if dry_run {
        println!(
            "regime lost {} ({}): {} of {} points x {} series x {n} missions",
            sweep.name,
            file.display(),
            selected.len(),
            sweep.points.len(),
            sweep.series.len()
        );
        println!("missions {flights}");
        return Ok(());
    }
    let ids: Vec<u64> = (0..n).collect();
    let bar = super::common::progress_bar(flights, &sweep.name);
    let mut rows = Vec::new();
    for &p in &selected {
        bar.set_message(format!("{} point {}/{}", sweep.name, p + 1, sweep.points.len()));
        rows.extend(sweep.diagnose_point(p, &ids, &|k| bar.inc(k)).map_err(Failure::runtime)?);
    }
    bar.finish_and_clear();
    let table = lineage::lineage_csv(&rows);
    if let Some(stem) = out {
        write_atomic(&with_ext(stem, ".csv"), table.as_bytes())?;
        write_atomic(&with_ext(stem, ".missions.csv"), lineage::lost_missions_csv(&rows).as_bytes())?;
    }
    print!("{table}");
    Ok(())
}
