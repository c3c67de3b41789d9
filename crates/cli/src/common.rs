//! Pieces shared by the commands: loading the configuration, progress bars,
//! atomic file output, the interrupt flag, the output-directory guard, and
//! the [`Failure`] every command returns.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use naps_scenario::Config;
use naps_sweep::Sweep;
use std::io::IsTerminal;
use std::path::Path;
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

/// A progress bar on stderr when stderr is a terminal, hidden otherwise.
pub(crate) fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    if let Ok(style) =
        ProgressStyle::with_template("{msg} [{elapsed_precise}] {wide_bar} {pos}/{len} ({per_sec}, ETA {eta})")
    {
        bar.set_style(style);
    }
    bar.set_message(what.to_string());
    bar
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
