//! `naps ablate`: which modelling choice moves which result.

use super::common::Failure;
use super::common::{interrupt_flag, write_atomic};
use naps_sweep::ablation::{self, AblationDir, AblationError, AblationRun, CellEvent};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `naps ablate`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Every cell (a row's overrides, then a measure's, over the embedded baseline) flies the same
missions with every scorer, so differences between scorers and between rows are paired.
Writes ablation.csv, ablation.md (a table per measure) and ablation.svg (a forest plot of the
first paired difference) into --out. The format of FILE is in crates/sweep/src/ablation.rs.

Each finished cell is kept in DIR/.cells/ (written atomically); after an interruption, --resume
reuses every cell whose file matches (seed, n, scorers, the cell's configuration) and ends with
the same bytes as an uninterrupted run. Ctrl-C (or SIGTERM) stops cleanly: the missions in
flight finish, the unfinished cell is discarded, and the command prints how to resume; exit
code 130. A second Ctrl-C quits at once.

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
    /// Reuse the finished cells in DIR/.cells that match this run.
    #[arg(long, conflicts_with = "replot")]
    resume: bool,
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    if args.out.exists() && !args.out.is_dir() {
        return Err(Failure::config(format!("--out {}: not a directory", args.out.display())));
    }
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
        let [csv, _, svg] = AblationDir::new(&args.out).outputs();
        let text = std::fs::read_to_string(&csv).map_err(|e| Failure::config(format!("{}: {e}", csv.display())))?;
        let dots = ablation::dots_from_csv(&spec, &text, &csv.display().to_string()).map_err(Failure::config)?;
        let label = match scorers.get(1) {
            Some(&s) => ablation::difference_label(s, scorers[0]),
            None => String::from("difference"),
        };
        write_atomic(&svg, ablation::plot(&spec, &dots, &label).as_bytes())?;
        eprintln!("ablate: redrew {} from {} dots", svg.display(), dots.len());
        return Ok(());
    }
    let n = args.missions.unwrap_or(spec.n);
    if n == 0 {
        return Err(Failure::config("--missions = 0: must be >= 1"));
    }
    let dir = AblationDir::new(&args.out);
    let stop = interrupt_flag();
    let start = Instant::now();
    let progress = |event: CellEvent<'_>| match event {
        CellEvent::Start { index, total, what } => {
            eprintln!("ablate: cell {}/{total} ({what}), {:.0} s so far", index + 1, start.elapsed().as_secs_f64());
        }
        CellEvent::Resumed { index, total, what } => eprintln!("ablate: cell {}/{total} ({what}) resumed", index + 1),
        CellEvent::Refly { path, why } => eprintln!("{}: flying this cell again: {why}", path.display()),
    };
    std::fs::create_dir_all(&args.out).map_err(|e| Failure::runtime(format!("{}: {e}", args.out.display())))?;
    let run = AblationRun { n, resume: args.resume };
    let cells = match ablation::run_resumable(&spec, &scorers, run, &origin, &dir, &progress, &stop) {
        Ok(cells) => cells,
        Err(e @ AblationError::Interrupted { .. }) => {
            return Err(Failure {
                code: 130,
                message: format!(
                    "interrupted: {e}; no output file was left half-written. Finish with: {}",
                    resume_command(&args)
                ),
            });
        }
        Err(e) => return Err(Failure::runtime(e)),
    };
    dir.write_outputs(&spec, &cells).map_err(Failure::runtime)?;
    eprintln!(
        "ablate: {} cells × {} scorers × {n} missions in {:.0} s; wrote {}",
        cells.len(),
        scorers.len(),
        start.elapsed().as_secs_f64(),
        dir.outputs_pattern()
    );
    Ok(())
}

/// The command that finishes this run: the same file, output, n and measure, with --resume.
fn resume_command(args: &Args) -> String {
    let mut c = format!("naps ablate {} --out {}", args.file.display(), args.out.display());
    if let Some(n) = args.missions {
        c.push_str(&format!(" --missions {n}"));
    }
    if let Some(m) = &args.measure {
        c.push_str(&format!(" --measure '{m}'"));
    }
    c.push_str(" --resume");
    c
}
