//! Pieces shared by the commands: loading the configuration, progress bars,
//! the check of every output path before any work, atomic file output, the
//! interrupt flag, the output-directory guard, and the [`Failure`] every
//! command returns.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use naps_scenario::Config;
use naps_sweep::Sweep;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// A failure to report: the message is printed on stderr, the code is the exit code.
#[derive(Debug)]
pub(crate) struct Failure {
    pub code: u8,
    pub message: String,
}

impl Failure {
    /// A usage or configuration error (exit code 2).
    pub fn config(message: impl std::fmt::Display) -> Self {
        Self { code: 2, message: message.to_string() }
    }

    /// A runtime failure (exit code 1).
    pub fn runtime(message: impl std::fmt::Display) -> Self {
        Self { code: 1, message: message.to_string() }
    }
}

/// A float as a message shows it: `Display` (`-3`, `0.25`), but in exponent
/// form (`1e300`, `1e-14`) when that would be long — the rule of the
/// configuration errors (docs/CLI.md), so that no message is unbounded.
pub(crate) fn num(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-5..1e16).contains(&v.abs()) { format!("{v:e}") } else { format!("{v}") }
}

/// The configuration of `--config FILE`, or the embedded baseline.
pub(crate) fn load_config(path: Option<&Path>) -> Result<Config, Failure> {
    match path {
        Some(p) => Config::from_file(p).map_err(Failure::config),
        None => Ok(Config::baseline()),
    }
}

/// Progress of a long command on stderr: a bar with an ETA when stderr is a
/// terminal; otherwise (a Slurm log, `nohup`, a pipe) one plain line each
/// time another tenth of the work is done, and the lines a command adds with
/// [`Progress::line`] (e.g. one per sweep point). Stdout is never touched.
pub(crate) struct Progress {
    bar: ProgressBar,
    /// Whether stderr is a log rather than a terminal.
    log: bool,
    what: String,
    started: std::time::Instant,
    /// The last tenth reported in log mode.
    tenth: std::sync::atomic::AtomicU64,
}

/// A progress report on stderr for `len` units of work ([`Progress`]).
pub(crate) fn progress_bar(len: u64, what: &str) -> Progress {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    let log = !std::io::stderr().is_terminal();
    if log {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    if let Ok(style) =
        ProgressStyle::with_template("{msg} [{elapsed_precise}] {wide_bar} {pos}/{len} ({per_sec}, ETA {eta})")
    {
        bar.set_style(style);
    }
    bar.set_message(what.to_string());
    Progress {
        bar,
        log,
        what: what.to_string(),
        started: std::time::Instant::now(),
        tenth: std::sync::atomic::AtomicU64::new(0),
    }
}

impl Progress {
    /// In log mode, a line when `pos` has passed another tenth of the length.
    fn report(&self, pos: u64) {
        let len = self.bar.length().unwrap_or(0).max(1);
        let tenth = pos.min(len).saturating_mul(10) / len;
        if self.log && self.tenth.fetch_max(tenth, Ordering::Relaxed) < tenth {
            eprintln!(
                "{}: {}/{len} ({}%) after {:.0} s",
                self.what,
                pos.min(len),
                10 * tenth,
                self.started.elapsed().as_secs_f64()
            );
        }
    }

    /// The work done so far.
    pub(crate) fn set_position(&self, pos: u64) {
        self.bar.set_position(pos);
        self.report(pos);
    }

    /// `k` more units done.
    pub(crate) fn inc(&self, k: u64) {
        self.bar.inc(k);
        self.report(self.bar.position());
    }

    /// `k` units less to do (they were resumed, not flown).
    pub(crate) fn dec_length(&self, k: u64) {
        self.bar.dec_length(k);
    }

    /// The bar's label.
    pub(crate) fn set_message(&self, msg: String) {
        self.bar.set_message(msg);
    }

    /// Prints `line` on stderr without tearing the bar.
    pub(crate) fn suspend(&self, f: impl FnOnce()) {
        self.bar.suspend(f);
    }

    /// A line for a log only (a terminal has the bar).
    pub(crate) fn line(&self, line: &str) {
        if self.log {
            eprintln!("{line}");
        }
    }

    /// Removes the bar.
    pub(crate) fn finish_and_clear(&self) {
        self.bar.finish_and_clear();
    }
}

/// What an output path must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum OutKind {
    /// A file (or a device or FIFO, written in place).
    File,
    /// A directory, created if missing.
    Dir,
}

/// Checks, before any work, that every output of a command can be written:
/// each `(flag, path, kind)` — a file whose directory exists and takes a new
/// file (probed by creating and removing a temporary one), or a device or
/// FIFO; a directory that is one or can be created. So that a command that
/// fails on its outputs does it before flying anything, with nothing on
/// stdout and no file left (docs/CLI.md). Two outputs naming the same path
/// are refused too.
pub(crate) fn check_outputs(outputs: &[(&str, &Path, OutKind)]) -> Result<(), Failure> {
    for (k, (flag, path, kind)) in outputs.iter().enumerate() {
        if let Some((other, _, _)) = outputs[..k].iter().find(|(_, p, _)| p == path) {
            return Err(Failure::config(format!("{flag} {}: {other} names the same path", path.display())));
        }
        let bad = |why: String| Failure::runtime(format!("{flag} {}: {why}", path.display()));
        match kind {
            OutKind::File => match std::fs::metadata(path) {
                Ok(m) if m.is_dir() => return Err(bad("is a directory; give a file name".into())),
                // A device or FIFO is written in place (write_atomic).
                Ok(m) if !m.is_file() => {}
                Ok(_) => {
                    let target = std::fs::canonicalize(path).map_err(|e| bad(e.to_string()))?;
                    probe_dir(&parent_of(&target)).map_err(bad)?;
                }
                Err(_) => {
                    let parent = parent_of(path);
                    match std::fs::metadata(&parent) {
                        Ok(m) if m.is_dir() => probe_dir(&parent).map_err(bad)?,
                        Ok(_) => return Err(bad(format!("'{}' is not a directory", parent.display()))),
                        Err(e) => return Err(bad(format!("its directory '{}': {e}", parent.display()))),
                    }
                }
            },
            OutKind::Dir => {
                // The nearest existing ancestor must be a directory that takes a file.
                let mut dir = path.to_path_buf();
                loop {
                    match std::fs::metadata(&dir) {
                        Ok(m) if m.is_dir() => break,
                        Ok(_) => return Err(bad(format!("'{}' is not a directory", dir.display()))),
                        Err(_) if dir.parent().is_some_and(|p| !p.as_os_str().is_empty()) => {
                            dir = parent_of(&dir);
                        }
                        Err(_) => {
                            dir = PathBuf::from(".");
                            break;
                        }
                    }
                }
                probe_dir(&dir).map_err(bad)?;
            }
        }
    }
    Ok(())
}

/// The directory a relative or absolute file path lives in (`.` for a bare name).
fn parent_of(path: &Path) -> PathBuf {
    path.parent().filter(|d| !d.as_os_str().is_empty()).map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Whether a new file can be created in `dir` (one is made and removed).
fn probe_dir(dir: &Path) -> Result<(), String> {
    let probe = dir.join(format!(".naps-output-check.{}", std::process::id()));
    match std::fs::OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(f) => {
            drop(f);
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(format!("cannot create a file in '{}': {e}", dir.display())),
    }
}

/// Writes `contents` to `path` whole or not at all
/// ([`naps_experiment::write_atomic`]: a device such as `/dev/null` is
/// written in place, never replaced).
pub(crate) fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Failure> {
    naps_experiment::write_atomic(path, contents)
        .map_err(|e| Failure::runtime(format!("cannot write '{}': {e}", path.display())))
}

/// Writes `value` as pretty-printed JSON to `path` ([`write_atomic`]).
pub(crate) fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(value).map_err(Failure::runtime)?;
    write_atomic(path, text.as_bytes())
}

/// The process' interrupt flag: raised by the first Ctrl-C (or SIGTERM);
/// a second one exits at once with code 130. Long commands check it between
/// missions and stop with what is whole (docs/OUTPUT.md, "Interruption").
pub(crate) fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let seen = Arc::clone(&flag);
        // Without a handler (one already set, or no signal support) Ctrl-C
        // keeps its default: the process ends, and atomic writes still
        // leave no truncated file.
        let _ = ctrlc::set_handler(move || {
            if seen.swap(true, Ordering::SeqCst) {
                eprintln!("\nsecond interrupt: quitting now (finished points are kept)");
                std::process::exit(130);
            }
            eprintln!("\ninterrupt: finishing the missions in flight, then stopping (Ctrl-C again to quit now)");
        });
        flag
    })
    .clone()
}

/// A run as the output guard names it.
fn describe_run(run_key: &str, n: &str, seed: &str, sweep_hash: &str) -> String {
    format!("configuration hash {run_key}, n = {n}, seed = {seed}, sweep file hash {sweep_hash}")
}

/// Refuses to write over the results of another run. `manifest` is the JSON
/// file of an earlier run in the output directory (`NAME.json`, or a shard's
/// header); its `run_key` must equal this run's [`Sweep::run_key`] for `n`
/// missions, unless `force`. No file there: nothing to mix, fine.
pub(crate) fn guard_output(manifest: &Path, sweep: &Sweep, n: u64, force: bool) -> Result<(), Failure> {
    let Ok(text) = std::fs::read_to_string(manifest) else { return Ok(()) };
    let run_key = sweep.run_key(n);
    let old: serde_json::Value = serde_json::from_str(&text).unwrap_or(serde_json::Value::Null);
    let field = |k: &str| old.get(k).map_or_else(|| "?".to_string(), |v| v.to_string().trim_matches('"').to_string());
    let old_key = old.get("run_key").and_then(serde_json::Value::as_str);
    if old_key == Some(run_key.as_str()) {
        return Ok(());
    }
    let was = describe_run(
        old_key.unwrap_or("none (written by an older naps)"),
        &field("n"),
        &field("seed"),
        &field("sweep_hash"),
    );
    let now = describe_run(&run_key, &n.to_string(), &sweep.seed.to_string(), &sweep.hash);
    if force {
        eprintln!("--force: replacing the results in {} ({was}) with this run's ({now})", manifest.display());
        return Ok(());
    }
    Err(Failure::config(format!(
        "{} holds the results of a different run ({was}); this run is {now}. \
         Refusing to mix them: choose another --out, or add --force to replace them",
        manifest.display()
    )))
}
