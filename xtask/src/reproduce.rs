//! `cargo xtask reproduce` — regenerate every figure dataset of the thesis.
//!
//! 1. Builds the release `naps` binary (`cargo build --release -p naps-cli`).
//! 2. Asks `naps sweep FILE --dry-run` how many missions each sweep file of
//!    `fixtures/figures/` flies, for the overall progress and ETA.
//! 3. Draws Figure 4-1 (`naps world --seed 1 --svg DIR/fig4-1.svg`).
//! 4. Runs `naps sweep FILE --out DIR` for each figure (the thesis' n, or
//!    the file's quick n with `--quick`); each prints its own progress bar.
//! 5. Writes `DIR/manifest.json`: per figure the sweep file, its hash, the
//!    configuration fingerprints, seed, n per point and wall time; globally
//!    the git revision, the naps and rustc versions, the machine's cores and
//!    the start time. Each figure's entry is kept in `DIR/.manifest/`, so a
//!    run of one figure (`--figure 4-4`) updates its entry and keeps the others.

use crate::layout;
use crate::util::{
    Failure, build_naps, human_duration, iso8601_utc, json_string, output_of, target_dir, workspace_root,
};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime};

pub(crate) const HELP: &str = "\
cargo xtask reproduce — regenerate every figure dataset of the thesis (CSV, SVG, manifest)

USAGE:
    cargo xtask reproduce [OPTIONS]

OPTIONS:
    --quick          Each sweep file's quick n (the whole set, 14 480 missions) instead of the
                     full n (474 000 missions: the thesis' 432 000 and the active-planning figure's
                     42 000); measured times in docs/PERFORMANCE.md
    --figure ID      Only this figure: 4-1 (the world picture), 4-2, 4-4 … 4-8, table4-1, active
                     (also accepted: fig4-4, a file stem of fixtures/figures/)
    --missions N     Missions per point and series for every sweep (overrides --quick)
    --out DIR        Output directory (default out/reproduce)
    --resume         Reuse the finished points of an interrupted run in DIR
    --force          Replace results of a different run (another configuration hash) in DIR
    --no-flight-cache
                     Fly every point of every sweep; by default the sweeps share DIR/.flights,
                     so a (configuration, mission, scorer) that several figures use (the
                     baseline point of each) is flown once — the same output bytes either way
    -h, --help       Print this help

Writes DIR/fig4-1.svg, and per sweep DIR/NAME.{csv,svg,missions.csv,json}, then
DIR/manifest.json. The committed quick datasets are refreshed with
    cargo xtask reproduce --quick --out docs/figures
Large runs belong on a cluster: docs/CLUSTER.md (naps sweep --shard K/N, naps merge).

Ctrl-C stops cleanly: the running sweep finishes its missions in flight and keeps every finished
point; this task then prints the command that resumes (exit code 130). A DIR holding results
of a different run (say quick data, when this run is the full n) is refused unless --force.
";

pub(crate) struct Options {
    quick: bool,
    figure: Option<String>,
    missions: Option<u64>,
    out: PathBuf,
    resume: bool,
    force: bool,
    /// Share flown missions between the sweeps (OUT/.flights); `--no-flight-cache` flies every point.
    flight_cache: bool,
}

pub(crate) fn parse(args: &[String]) -> Result<Option<Options>, Failure> {
    let mut o = Options {
        quick: false,
        figure: None,
        missions: None,
        out: PathBuf::from("out/reproduce"),
        resume: false,
        force: false,
        flight_cache: true,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value =
            |name: &str| it.next().cloned().ok_or_else(|| Failure::usage(format!("{name} needs a value\n\n{HELP}")));
        match a.as_str() {
            "-h" | "--help" => {
                print!("{HELP}");
                return Ok(None);
            }
            "--quick" => o.quick = true,
            "--resume" => o.resume = true,
            "--force" => o.force = true,
            "--no-flight-cache" => o.flight_cache = false,
            "--figure" => o.figure = Some(value("--figure")?),
            "--out" => o.out = PathBuf::from(value("--out")?),
            "--missions" => {
                let v = value("--missions")?;
                let n: u64 =
                    v.parse().map_err(|_| Failure::usage(format!("--missions {v}: expected a whole number >= 1")))?;
                if n == 0 {
                    return Err(Failure::usage("--missions 0: must be >= 1"));
                }
                o.missions = Some(n);
            }
            other => return Err(Failure::usage(format!("unknown option '{other}'\n\n{HELP}"))),
        }
    }
    Ok(Some(o))
}

/// A figure's id as `--figure` takes it: `fig4-4` → `4-4`, `table4-1` stays.
fn figure_id(stem: &str) -> &str {
    stem.strip_prefix("fig").unwrap_or(stem)
}

struct Figure {
    stem: String,
    file: PathBuf,
    flights: u64,
}

fn sweep_args(o: &Options) -> Vec<String> {
    let mut v = Vec::new();
    match (o.missions, o.quick) {
        (Some(n), _) => v.extend(["--missions".to_string(), n.to_string()]),
        (None, true) => v.push("--quick".to_string()),
        (None, false) => {}
    }
    v
}

/// Runs the task.
pub fn main(args: &[String]) -> Result<(), Failure> {
    let Some(o) = parse(args)? else { return Ok(()) };
    let root = workspace_root();
    let figures_dir = root.join("fixtures").join("figures");
    let mut stems: Vec<String> = std::fs::read_dir(&figures_dir)
        .map_err(|e| Failure::runtime(format!("cannot list '{}': {e}", figures_dir.display())))?
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter_map(|n| n.strip_suffix(".toml").map(str::to_string))
        .collect();
    stems.sort();
    let want = o.figure.as_deref().map(|f| figure_id(f).to_string());
    let world = want.as_deref().is_none_or(|f| f == "4-1");
    stems.retain(|s| want.as_deref().is_none_or(|f| f == figure_id(s)));
    if stems.is_empty() && !world {
        let mut known: Vec<String> = std::fs::read_dir(&figures_dir)
            .map(|d| {
                d.filter_map(Result::ok)
                    .filter_map(|e| {
                        e.file_name().to_string_lossy().strip_suffix(".toml").map(|s| figure_id(s).to_string())
                    })
                    .collect()
            })
            .unwrap_or_default();
        known.sort();
        return Err(Failure::usage(format!(
            "--figure {}: no such figure (known: 4-1, {})",
            o.figure.as_deref().unwrap_or(""),
            known.join(", ")
        )));
    }

    eprintln!("reproduce: building the release naps binary …");
    let naps = build_naps(&root)?;
    let extra = sweep_args(&o);

    // The plan: flights per figure.
    let mut figures = Vec::new();
    for stem in &stems {
        let file = figures_dir.join(format!("{stem}.toml"));
        let out = Command::new(&naps)
            .arg("sweep")
            .arg(&file)
            .args(&extra)
            .arg("--dry-run")
            .output()
            .map_err(|e| Failure::runtime(format!("cannot run {}: {e}", naps.display())))?;
        if !out.status.success() {
            return Err(Failure::runtime(format!(
                "naps sweep {} --dry-run failed:\n{}",
                file.display(),
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        let text = String::from_utf8_lossy(&out.stdout);
        let flights = text
            .lines()
            .find_map(|l| l.strip_prefix("missions ").and_then(|n| n.trim().parse::<u64>().ok()))
            .ok_or_else(|| Failure::runtime(format!("naps sweep --dry-run printed no 'missions N' line:\n{text}")))?;
        figures.push(Figure { stem: stem.clone(), file, flights });
    }
    let total: u64 = figures.iter().map(|f| f.flights).sum();
    std::fs::create_dir_all(o.out.join(".manifest"))
        .map_err(|e| Failure::runtime(format!("cannot create '{}': {e}", o.out.display())))?;

    let global = Global::collect(&root, &naps);
    let mode = match (o.missions, o.quick) {
        (Some(n), _) => format!("missions {n}"),
        (None, true) => "quick".to_string(),
        (None, false) => "full".to_string(),
    };
    eprintln!(
        "reproduce: {} sweeps, {total} missions in all ({mode}) into {}{}",
        figures.len(),
        o.out.display(),
        if o.resume { ", resuming" } else { "" }
    );
    // Fly each distinct (configuration, mission, scorer) once per run: the
    // sweeps share OUT/.flights, emptied unless resuming (its records are
    // only valid for the binary that flew them).
    let flights_dir = o.out.join(".flights");
    if o.flight_cache && !o.resume && flights_dir.exists() {
        std::fs::remove_dir_all(&flights_dir)
            .map_err(|e| Failure::runtime(format!("cannot empty '{}': {e}", flights_dir.display())))?;
    }
    let started = Instant::now();
    let interrupt = interrupt_flag();

    if world {
        let svg = o.out.join("fig4-1.svg");
        let t = Instant::now();
        let text = output_of(Command::new(&naps).args(["world", "--seed", "1", "--svg"]).arg(&svg))
            .ok_or_else(|| Failure::runtime("naps world --seed 1 --svg … failed"))?;
        let fingerprint = text
            .lines()
            .find_map(|l| l.split("(fingerprint ").nth(1).map(|s| s.trim_end_matches(')').to_string()))
            .unwrap_or_default();
        let entry = format!(
            "{{\n      \"figure\": \"fig4-1\",\n      \"command\": \"naps world --seed 1 --svg fig4-1.svg\",\n      \"outputs\": [\"fig4-1.svg\"],\n      \"seed\": 1,\n      \"mission\": 0,\n      \"config_fingerprint\": {},\n      \"wall_seconds\": {:.1},\n      \"started\": {},\n      \"git_revision\": {}\n    }}",
            json_string(&fingerprint),
            t.elapsed().as_secs_f64(),
            json_string(&global.started),
            json_string(&global.git_revision)
        );
        write(&o.out.join(".manifest").join("fig4-1.json"), &entry)?;
        eprintln!("reproduce: fig4-1 → {}", svg.display());
    }

    let mut done = 0u64;
    for (k, f) in figures.iter().enumerate() {
        if interrupt.load(Ordering::SeqCst) {
            return Err(interrupted(args, &o, &figures[..k]));
        }
        let elapsed = started.elapsed();
        let eta = if done > 0 {
            let rest = elapsed.as_secs_f64() * (total - done) as f64 / done as f64;
            format!(", ETA {}", human_duration(Duration::from_secs_f64(rest)))
        } else {
            String::new()
        };
        eprintln!(
            "reproduce: [{}/{}] {} ({} missions) — overall {done}/{total} done, {} elapsed{eta}",
            k + 1,
            figures.len(),
            f.stem,
            f.flights,
            human_duration(elapsed)
        );
        let t = Instant::now();
        let mut cmd = Command::new(&naps);
        cmd.arg("sweep").arg(&f.file).arg("--out").arg(&o.out).args(&extra);
        if o.flight_cache {
            cmd.arg("--flight-cache").arg(&flights_dir);
        }
        if o.resume {
            cmd.arg("--resume");
        }
        if o.force {
            cmd.arg("--force");
        }
        let status = cmd.status().map_err(|e| Failure::runtime(format!("cannot run {}: {e}", naps.display())))?;
        if status.code() == Some(130) || (!status.success() && interrupt.load(Ordering::SeqCst)) {
            return Err(interrupted(args, &o, &figures[..k]));
        }
        if status.code() == Some(2) {
            return Err(Failure::usage(format!(
                "naps sweep {} refused to run (its message is above)",
                f.file.display()
            )));
        }
        if !status.success() {
            return Err(Failure::runtime(format!(
                "naps sweep {} failed ({status}); finished points are kept: rerun with --resume",
                f.file.display()
            )));
        }
        let wall = t.elapsed().as_secs_f64();
        done += f.flights;
        let [.., info_name] = layout::output_names(&f.stem);
        let info_path = o.out.join(info_name);
        let info = std::fs::read_to_string(&info_path)
            .map_err(|e| Failure::runtime(format!("cannot read '{}': {e}", info_path.display())))?;
        let rel = format!("fixtures/figures/{}.toml", f.stem);
        let mut command = format!("naps sweep {rel}");
        for a in &extra {
            command.push(' ');
            command.push_str(a);
        }
        let entry = format!(
            "{{\n      \"figure\": {},\n      \"sweep_file\": {},\n      \"command\": {},\n      \"mode\": {},\n      \"outputs\": [{}],\n      \"missions_flown\": {},\n      \"wall_seconds\": {wall:.1},\n      \"started\": {},\n      \"git_revision\": {},\n      \"sweep\": {}\n    }}",
            json_string(&f.stem),
            json_string(&rel),
            json_string(&command),
            json_string(&mode),
            layout::output_names(&f.stem).iter().map(|name| json_string(name)).collect::<Vec<_>>().join(", "),
            f.flights,
            json_string(&global.started),
            json_string(&global.git_revision),
            indent(info.trim_end(), "      ")
        );
        write(&o.out.join(".manifest").join(format!("{}.json", f.stem)), &entry)?;
    }
    let wall = started.elapsed();
    write_manifest(&o.out, &global, &mode, wall)?;
    eprintln!(
        "reproduce: {total} missions in {} ({:.1} s); wrote {}",
        human_duration(wall),
        wall.as_secs_f64(),
        o.out.join("manifest.json").display()
    );
    Ok(())
}

/// Raised by Ctrl-C or SIGTERM. The running `naps sweep` gets the signal
/// too (same process group) and stops by itself; this process only waits
/// for it and then says how to resume.
fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let seen = Arc::clone(&flag);
    // Without a handler Ctrl-C keeps its default (this process ends; the
    // sweep still stops cleanly on its own).
    let _ = ctrlc::set_handler(move || seen.store(true, Ordering::SeqCst));
    flag
}

/// The failure of an interrupted reproduction (exit code 130).
fn interrupted(args: &[String], o: &Options, finished: &[Figure]) -> Failure {
    let mut again: Vec<String> = args.iter().filter(|a| *a != "--resume").cloned().collect();
    again.push("--resume".to_string());
    let kept = if finished.is_empty() {
        String::new()
    } else {
        format!(" finished figures: {};", finished.iter().map(|f| f.stem.as_str()).collect::<Vec<_>>().join(", "))
    };
    Failure {
        code: 130,
        message: format!(
            "reproduce interrupted;{kept} every finished point is kept in {}/{}. Finish with: cargo xtask reproduce {}",
            o.out.display(),
            layout::POINTS_DIR,
            again.join(" ")
        ),
    }
}

/// What the manifest says about the machine and the source.
struct Global {
    started: String,
    git_revision: String,
    git_dirty: Option<bool>,
    naps_version: String,
    rustc_version: String,
    cores: usize,
    rayon_threads: Option<String>,
    target_dir: String,
}

impl Global {
    fn collect(root: &Path, naps: &Path) -> Global {
        let git = |args: &[&str]| output_of(Command::new("git").args(args).current_dir(root));
        Global {
            started: iso8601_utc(SystemTime::now()),
            git_revision: git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".to_string()),
            git_dirty: git(&["status", "--porcelain", "--untracked-files=no"]).map(|s| !s.is_empty()),
            naps_version: output_of(Command::new(naps).arg("--version")).unwrap_or_else(|| "unknown".to_string()),
            rustc_version: output_of(Command::new("rustc").arg("--version")).unwrap_or_else(|| "unknown".to_string()),
            cores: std::thread::available_parallelism().map_or(1, std::num::NonZero::get),
            rayon_threads: std::env::var("RAYON_NUM_THREADS").ok(),
            target_dir: target_dir(root).display().to_string(),
        }
    }
}

fn indent(text: &str, pad: &str) -> String {
    text.lines()
        .enumerate()
        .map(|(i, l)| if i == 0 { l.to_string() } else { format!("{pad}{l}") })
        .collect::<Vec<_>>()
        .join("\n")
}

fn write(path: &Path, text: &str) -> Result<(), Failure> {
    crate::util::write_atomic(path, text.as_bytes())
}

/// `DIR/manifest.json`: the machine and source of this run, and every
/// figure entry in `DIR/.manifest/` (this run's and earlier runs').
fn write_manifest(out: &Path, g: &Global, mode: &str, wall: Duration) -> Result<(), Failure> {
    let dir = out.join(".manifest");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .map_err(|e| Failure::runtime(format!("cannot list '{}': {e}", dir.display())))?
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json"))
        .collect();
    names.sort();
    let mut entries = Vec::new();
    for n in &names {
        let p = dir.join(n);
        entries.push(
            std::fs::read_to_string(&p).map_err(|e| Failure::runtime(format!("cannot read '{}': {e}", p.display())))?,
        );
    }
    let opt_bool = |b: Option<bool>| b.map_or_else(|| "null".to_string(), |b| b.to_string());
    let opt_str = |s: &Option<String>| s.as_deref().map_or_else(|| "null".to_string(), json_string);
    let text = format!(
        "{{\n  \"format\": \"naps-reproduce-manifest/1\",\n  \"started\": {},\n  \"mode\": {},\n  \"wall_seconds\": {:.1},\n  \"git_revision\": {},\n  \"git_dirty\": {},\n  \"naps_version\": {},\n  \"rustc_version\": {},\n  \"cores\": {},\n  \"rayon_num_threads\": {},\n  \"target_dir\": {},\n  \"figures\": [\n    {}\n  ]\n}}\n",
        json_string(&g.started),
        json_string(mode),
        wall.as_secs_f64(),
        json_string(&g.git_revision),
        opt_bool(g.git_dirty),
        json_string(&g.naps_version),
        json_string(&g.rustc_version),
        g.cores,
        opt_str(&g.rayon_threads),
        json_string(&g.target_dir),
        entries.iter().map(|e| e.trim_end().to_string()).collect::<Vec<_>>().join(",\n    ")
    );
    write(&out.join("manifest.json"), &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn options_parse_and_reject() {
        let o = parse(&args(&["--quick", "--figure", "4-4", "--out", "x", "--resume"])).ok().flatten();
        let o = o.expect("options");
        assert!(o.quick && o.resume);
        assert_eq!(o.figure.as_deref(), Some("4-4"));
        assert_eq!(o.out, PathBuf::from("x"));
        assert!(parse(&args(&["--missions", "0"])).is_err());
        assert!(parse(&args(&["--missions"])).is_err());
        assert!(parse(&args(&["--bogus"])).is_err());
        assert_eq!(
            sweep_args(&parse(&args(&["--quick", "--missions", "7"])).ok().flatten().expect("o")),
            ["--missions", "7"]
        );
    }

    #[test]
    fn figure_ids() {
        assert_eq!(figure_id("fig4-4"), "4-4");
        assert_eq!(figure_id("table4-1"), "table4-1");
    }
}
