//! `naps merge`: combine the shards of sweeps into the outputs of one run.

use super::common::{Failure, OutKind, check_outputs, guard_output};
use super::sweep::print_summary;
use naps_sweep::{Shard, ShardHeader, ShardInput, SweepDir, is_shard_header, merge};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "\
Reads every shard header NAME.shard-K-of-N.json (and its NAME.shard-K-of-N.missions.csv) in the
given directories, groups them by sweep, checks that the shards of a sweep carry the same
sweep-file hash, n and seed and that together they hold every mission of every point and series
exactly once, and writes NAME.csv, NAME.svg, NAME.missions.csv and NAME.json into --out: the same
bytes as one unsharded `naps sweep`. The sweep file itself travels inside the shard headers.
An --out that already holds NAME.json of a different run (another configuration hash) is
refused (exit 2) unless --force.

Example (a Slurm array wrote out/shards/0 … out/shards/9):
  naps merge out/shards/* --out out/figures";

/// Arguments of `naps merge`.
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub(crate) struct Args {
    /// Directories holding shard outputs.
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Where to write the merged outputs (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Merge only this sweep (its name, e.g. fig4-4); default: every sweep found.
    #[arg(long, value_name = "NAME")]
    figure: Option<String>,
    /// Replace the results of a different run (another configuration hash) in --out.
    #[arg(long)]
    force: bool,
}

fn read(path: &Path) -> Result<String, Failure> {
    std::fs::read_to_string(path).map_err(|e| Failure::config(format!("cannot read '{}': {e}", path.display())))
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    check_outputs(&[("--out", &args.out, OutKind::Dir)])?;
    let mut dirs: Vec<PathBuf> = Vec::new();
    for d in &args.dirs {
        let canonical = d.canonicalize().map_err(|e| Failure::config(format!("'{}': {e}", d.display())))?;
        if !dirs.iter().any(|x| x.canonicalize().is_ok_and(|c| c == canonical)) {
            dirs.push(d.clone());
        }
    }
    let mut groups: BTreeMap<String, Vec<ShardInput>> = BTreeMap::new();
    for dir in &dirs {
        let entries =
            std::fs::read_dir(dir).map_err(|e| Failure::config(format!("cannot list '{}': {e}", dir.display())))?;
        let mut names: Vec<String> = entries
            .filter_map(Result::ok)
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| is_shard_header(n))
            .collect();
        names.sort();
        for name in names {
            let path = dir.join(&name);
            let header: ShardHeader = serde_json::from_str(&read(&path)?)
                .map_err(|e| Failure::config(format!("{}: not a shard header: {e}", path.display())))?;
            if args.figure.as_ref().is_some_and(|f| *f != header.figure) {
                continue;
            }
            let csv_path = dir.join(&header.missions_csv);
            let missions_csv = read(&csv_path)?;
            groups.entry(header.figure.clone()).or_default().push(ShardInput {
                origin: path.display().to_string(),
                header,
                missions_csv,
            });
        }
    }
    if groups.is_empty() {
        let which = args.figure.as_ref().map(|f| format!(" of {f}")).unwrap_or_default();
        return Err(Failure::config(format!(
            "no shard headers{which} (NAME.shard-K-of-N.json) in {}",
            dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")
        )));
    }
    // Every merge and guard first: a failed merge creates no directory and writes nothing.
    let mut merged = Vec::with_capacity(groups.len());
    for (figure, shards) in &groups {
        let (sweep, n, outputs) = merge(shards).map_err(Failure::config)?;
        let dir = SweepDir::named(&args.out, figure, Shard::WHOLE);
        guard_output(&dir.manifest(), &sweep, n, args.force)?;
        merged.push((figure, shards, sweep, n, outputs, dir));
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Failure::runtime(format!("cannot create '{}': {e}", args.out.display())))?;
    for (figure, shards, sweep, n, outputs, dir) in merged {
        dir.write_outputs(&outputs).map_err(Failure::runtime)?;
        let mut tags: Vec<String> = shards.iter().map(|s| s.header.shard.to_string()).collect();
        tags.sort();
        println!("{figure}: merged {} shards ({})", shards.len(), tags.join(", "));
        print_summary(&sweep, n, &outputs.points);
        println!("wrote {}", dir.outputs_pattern());
    }
    Ok(())
}
