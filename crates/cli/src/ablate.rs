//! `naps ablate`: which modelling choice moves which result.

use super::Failure;
use super::common::write_atomic;
use naps_experiment::ablation;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `naps ablate`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Every cell (a row's overrides, then a measure's, over the embedded baseline) flies the same
missions with every scorer, so differences between scorers and between rows are paired.
Writes ablation.csv, ablation.md (a table per measure) and ablation.svg (a forest plot of the
first paired difference) into --out. The format of FILE is in crates/experiment/src/ablation.rs.

Examples:
  naps ablate fixtures/ablation.toml --out docs/ablation
  naps ablate fixtures/ablation.toml --missions 300 --out /tmp/ablation   # a quick look
  naps ablate fixtures/ablation.toml --measure baseline --missions 1000 --out docs/ablation/baseline")]
pub(crate) struct Args {
    /// The ablation file (TOML): seed, n, scorers, [[row]] and [[measure]] tables.
    file: PathBuf,
    /// Missions per cell and scorer (default: the file's n).
    #[arg(long, short = 'n')]
    missions: Option<u64>,
    /// Output directory.
    #[arg(long, default_value = "ablation")]
    out: PathBuf,
    /// Fly only the measure of this name (e.g. "baseline"), to spend more missions on it.
    #[arg(long, value_name = "NAME")]
    measure: Option<String>,
    /// Fly nothing: redraw DIR/ablation.svg from DIR/ablation.csv (DIR = --out).
    #[arg(long)]
    replot: bool,
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    let origin = args.file.display().to_string();
    let text = std::fs::read_to_string(&args.file).map_err(|e| Failure::config(format!("{origin}: {e}")))?;
    let (mut spec, scorers) = ablation::parse(&text, &origin).map_err(Failure::config)?;
    if let Some(name) = &args.measure {
        let known: Vec<String> = spec.measure.iter().map(|m| format!("'{}'", m.name)).collect();
        spec.measure.retain(|m| &m.name == name);
        if spec.measure.is_empty() {
            return Err(Failure::config(format!("--measure '{name}': the file's measures are {}", known.join(", "))));
        }
    }
    if args.replot {
        let csv = args.out.join("ablation.csv");
        let text = std::fs::read_to_string(&csv).map_err(|e| Failure::config(format!("{}: {e}", csv.display())))?;
        let dots = ablation::dots_from_csv(&spec, &text, &csv.display().to_string()).map_err(Failure::config)?;
        let label = match scorers.get(1) {
            Some(&s) => ablation::difference_label(s, scorers[0]),
            None => String::from("difference"),
        };
        write_atomic(&args.out.join("ablation.svg"), ablation::plot(&spec, &dots, &label).as_bytes())?;
        eprintln!("ablate: redrew {}/ablation.svg from {} dots", args.out.display(), dots.len());
        return Ok(());
    }
    let n = args.missions.unwrap_or(spec.n);
    if n == 0 {
        return Err(Failure::config("--missions = 0: must be >= 1"));
    }
    let start = Instant::now();
    let cells = ablation::run(&spec, &scorers, n, &origin, &|i, total, what| {
        eprintln!("ablate: cell {}/{total} ({what}), {:.0} s so far", i + 1, start.elapsed().as_secs_f64());
    })
    .map_err(Failure::runtime)?;
    std::fs::create_dir_all(&args.out).map_err(|e| Failure::runtime(format!("{}: {e}", args.out.display())))?;
    write_atomic(&args.out.join("ablation.csv"), ablation::to_csv(&spec, &cells).as_bytes())?;
    write_atomic(&args.out.join("ablation.md"), ablation::to_markdown(&spec, &cells).as_bytes())?;
    write_atomic(&args.out.join("ablation.svg"), ablation::to_svg(&spec, &cells).as_bytes())?;
    eprintln!(
        "ablate: {} cells × {} scorers × {n} missions in {:.0} s; wrote {}/ablation.{{csv,md,svg}}",
        cells.len(),
        scorers.len(),
        start.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}
