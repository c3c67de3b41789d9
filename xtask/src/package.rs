//! `cargo xtask package` — package every publishable crate as crates.io would
//! receive it, and build the out-of-tree example that uses three of them.
//!
//! `cargo package --workspace` (cargo ≥ 1.90) packages the crates in
//! dependency order and resolves the not-yet-published path dependencies
//! from a local overlay of the crates it has just packaged, so the whole
//! stack can be checked before anything is published. Verification (the
//! default) then builds each `.crate` on its own, with only what is inside
//! it. This needs the crates.io index (reachable from every NAPS machine),
//! not a network beyond it; `--no-verify` skips the builds and checks the
//! manifests, file lists and dependency resolution only.
//!
//! `cargo xtask standalone` builds and runs `examples/standalone`, a crate
//! outside the workspace that depends on naps-geometry, naps-ekf and
//! naps-negative-info by path and on nothing else (nalgebra and faer through
//! their re-exports): what a user of those three crates compiles.

use crate::util::{Failure, cargo, human_duration, target_dir, workspace_root};
use std::path::Path;
use std::process::Command;
use std::time::Instant;

pub(crate) const HELP: &str = "\
cargo xtask package — package and verify every publishable crate; build the standalone example

USAGE:
    cargo xtask package [OPTIONS]
    cargo xtask standalone

OPTIONS:
    --no-verify        Do not build the packaged crates (manifests, file lists and resolution only)
    --allow-dirty      Package uncommitted changes too
    --skip-standalone  Do not build examples/standalone
    -h, --help         Print this help

`cargo package --workspace --exclude xtask --exclude naps-devsupport --locked` packages
naps-geometry, naps-ekf, naps-negative-info, naps-scenario, naps-mrclam, naps-hypotheses,
naps-baselines, naps-particle, naps-experiment, naps-plot, naps-sweep, naps-realdata, naps and
naps-cli in dependency order (naps-devsupport, the benchmarks' support, is never published), each against the others' just-packaged `.crate` files; the packages are left in
TARGET/package-verify/package. Verification builds each of them from its `.crate` alone, in
TARGET/package-verify (minutes the first time; `--no-verify` takes seconds).
";

/// The options of `cargo xtask package`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Options {
    verify: bool,
    allow_dirty: bool,
    standalone: bool,
}

/// Parses `cargo xtask package`'s options, or `None` after printing the help.
pub(crate) fn parse(args: &[String]) -> Result<Option<Options>, Failure> {
    let mut o = Options { verify: true, allow_dirty: false, standalone: true };
    for a in args {
        match a.as_str() {
            "-h" | "--help" => {
                print!("{HELP}");
                return Ok(None);
            }
            "--no-verify" => o.verify = false,
            "--allow-dirty" => o.allow_dirty = true,
            "--skip-standalone" => o.standalone = false,
            other => return Err(Failure::usage(format!("unknown option '{other}'\n\n{HELP}"))),
        }
    }
    Ok(Some(o))
}

/// Parses `cargo xtask standalone`'s options (none), or `None` after printing the help.
pub(crate) fn parse_standalone(args: &[String]) -> Result<Option<()>, Failure> {
    match args.first().map(String::as_str) {
        None => Ok(Some(())),
        Some("-h" | "--help") => {
            print!("{HELP}");
            Ok(None)
        }
        Some(other) => Err(Failure::usage(format!("unknown option '{other}'\n\n{HELP}"))),
    }
}

/// Runs `cargo xtask package`.
pub fn main(args: &[String]) -> Result<(), Failure> {
    let Some(o) = parse(args)? else { return Ok(()) };
    let root = workspace_root();
    let started = Instant::now();
    // Its own target directory: the verification builds the packaged crates
    // as registry packages, whose artifacts cargo never rebuilds for changed
    // sources at the same version; here they can be forgotten (below).
    let target = target_dir(&root).join("package-verify");
    if o.verify {
        forget_stale_packages(&target)?;
    }
    let mut cmd = Command::new(cargo());
    cmd.args(["package", "--workspace", "--exclude", "xtask", "--exclude", "naps-devsupport", "--locked"])
        .current_dir(&root);
    cmd.env("CARGO_TARGET_DIR", &target);
    if !o.verify {
        cmd.arg("--no-verify");
    }
    if o.allow_dirty {
        cmd.arg("--allow-dirty");
    }
    run(&mut cmd, "cargo package --workspace")?;
    eprintln!(
        "package: every crate packaged{} in {} (the .crate files are in {})",
        if o.verify { " and verified" } else { " (not verified)" },
        human_duration(started.elapsed()),
        target.join("package").display()
    );
    if o.standalone {
        build_standalone(&root)?;
    }
    Ok(())
}

/// Runs `cargo xtask standalone`.
pub fn standalone_main(args: &[String]) -> Result<(), Failure> {
    match parse_standalone(args)? {
        Some(()) => build_standalone(&workspace_root()),
        None => Ok(()),
    }
}

/// Makes cargo verify against this run's packages, not an earlier run's.
///
/// Verification unpacks each just-packaged dependency from the overlay (a
/// local registry in `TARGET/package/tmp-registry`) into
/// `CARGO_HOME/registry/src/-HASH/NAME-VERSION` and builds it as a registry
/// package. As for any registry, cargo takes a package of a given version to
/// be immutable: it reuses an unpacked directory that exists, and the built
/// artifacts whose fingerprint exists. Here the version stays 0.1.0 while
/// the code changes, so a second run verified against the first run's
/// naps-geometry (found when a type added to it was "missing" for
/// naps-negative-info). So the NAPS crates unpacked from local registries
/// (directories named `-HASH`) and the NAPS fingerprints of this task's own
/// target directory are removed first; cargo unpacks and builds them again.
fn forget_stale_packages(target: &Path) -> Result<(), Failure> {
    let remove = |path: &Path| {
        std::fs::remove_dir_all(path)
            .map_err(|e| Failure::runtime(format!("cannot remove the stale '{}': {e}", path.display())))
    };
    let home = match std::env::var_os("CARGO_HOME") {
        Some(h) if !h.is_empty() => Some(std::path::PathBuf::from(h)),
        _ => std::env::var_os("HOME").map(|h| Path::new(&h).join(".cargo")),
    };
    let local_registries = home
        .and_then(|h| std::fs::read_dir(h.join("registry").join("src")).ok())
        .into_iter()
        .flatten()
        .filter_map(Result::ok)
        .filter(|r| r.file_name().to_string_lossy().starts_with('-'))
        .map(|r| r.path());
    let fingerprints = ["debug", "release"].map(|profile| target.join(profile).join(".fingerprint"));
    for dir in local_registries.chain(fingerprints) {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for entry in entries.filter_map(Result::ok) {
            if entry.file_name().to_string_lossy().starts_with("naps") {
                remove(&entry.path())?;
            }
        }
    }
    Ok(())
}

/// Builds and runs `examples/standalone` with its own lock file (`--locked`:
/// a dependency it does not declare cannot slip in).
fn build_standalone(root: &Path) -> Result<(), Failure> {
    let started = Instant::now();
    let manifest = root.join("examples").join("standalone").join("Cargo.toml");
    let mut cmd = Command::new(cargo());
    cmd.arg("run").arg("--quiet").arg("--locked").arg("--manifest-path").arg(&manifest).current_dir(root);
    run(&mut cmd, "cargo run --manifest-path examples/standalone/Cargo.toml")?;
    eprintln!("standalone: built and ran in {}", human_duration(started.elapsed()));
    Ok(())
}

fn run(cmd: &mut Command, what: &str) -> Result<(), Failure> {
    let status = cmd.status().map_err(|e| Failure::runtime(format!("cannot run cargo: {e}")))?;
    if status.success() { Ok(()) } else { Err(Failure::runtime(format!("{what} failed ({status})"))) }
}
