//! The facade `naps` is a library only: `cargo tree -p naps -e normal` holds
//! none of the command line's dependencies (clap, indicatif, ctrlc, mimalloc),
//! while `naps-cli`'s tree holds all four — so the check is known to see them.
//!
//! A third test checks that the crates split out of the experiment stack
//! without an upward arrow.
//!
//! It asks cargo itself (the `$CARGO` that runs the tests), for every target
//! platform, with `--locked`: a new dependency path that pulls one of them
//! into the facade, on any platform, fails here. About 0.2 s.
#![allow(clippy::unwrap_used)]

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// The command line's own dependencies, which the facade must not compile.
const CLI_ONLY: [&str; 4] = ["clap", "indicatif", "ctrlc", "mimalloc"];

/// The library crates the facade re-exports.
const LIBRARIES: [&str; 13] = [
    "naps-geometry",
    "naps-ekf",
    "naps-negative-info",
    "naps-hypotheses",
    "naps-scenario",
    "naps-baselines",
    "naps-particle",
    "naps-mrclam",
    "naps-experiment",
    "naps-sweep",
    "naps-realdata",
    "naps-plot",
    "naps",
];

/// The package names in `cargo tree -p PACKAGE -e normal` on every platform.
fn normal_dependencies(package: &str) -> BTreeSet<String> {
    tree(package, &[])
}

/// The packages `package` depends on directly (and itself).
fn direct_dependencies(package: &str) -> BTreeSet<String> {
    tree(package, &["--depth", "1"])
}

/// The package names of `cargo tree -p PACKAGE -e normal EXTRA` on every platform.
fn tree(package: &str, extra: &[&str]) -> BTreeSet<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let out = Command::new(cargo)
        .current_dir(&root)
        .args(["tree", "-p", package, "-e", "normal", "--target", "all", "--prefix", "none", "--locked"])
        .args(["--format", "{p}"])
        .args(extra)
        .output()
        .expect("cargo runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "cargo tree -p {package} failed: {stderr}");
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|line| line.split_whitespace().next())
        .map(str::to_string)
        .collect()
}

#[test]
fn the_facade_compiles_no_command_line_dependency() {
    let facade = normal_dependencies("naps");
    // The tree is the real one: the facade re-exports every library crate.
    for lib in LIBRARIES {
        assert!(facade.contains(lib), "cargo tree -p naps lacks {lib}: {facade:?}");
    }
    assert!(!facade.contains("naps-devsupport"), "the facade must not depend on the benchmarks' support");
    let leaked: Vec<&str> = CLI_ONLY.iter().copied().filter(|d| facade.contains(*d)).collect();
    assert!(
        leaked.is_empty(),
        "`naps` (the facade) depends on {leaked:?}; only naps-cli may \
         (`cargo tree -p naps -e normal -i {}` shows the path)",
        leaked.first().copied().unwrap_or_default()
    );
    assert!(!facade.contains("naps-cli"), "the facade must not depend on the command line");
}

#[test]
fn the_command_line_has_them_all() {
    let cli = normal_dependencies("naps-cli");
    for dep in CLI_ONLY {
        assert!(cli.contains(dep), "naps-cli's tree lacks {dep}, so the facade check could not see it: {cli:?}");
    }
}

/// The crates stack without an upward arrow: the mission loop depends on
/// none of the crates built on it, the pictures on neither the sweeps nor
/// the recorded data (and on no estimator crate directly), and no library
/// on the command line or the benchmarks' support.
#[test]
fn the_split_crates_only_depend_downward() {
    let below = |package: &str, above: &[&str]| {
        let deps = normal_dependencies(package);
        for a in above {
            assert!(!deps.contains(*a), "{package} depends on {a}, a crate above it: {deps:?}");
        }
    };
    below("naps-experiment", &["naps-sweep", "naps-realdata", "naps-plot", "naps-mrclam", "naps-cli", "naps"]);
    below("naps-plot", &["naps-sweep", "naps-realdata", "naps-cli", "naps"]);
    // The pictures know no estimator: none is a direct dependency (the record
    // types come through naps-experiment and naps-hypotheses).
    let plot = direct_dependencies("naps-plot");
    for estimator in ["naps-baselines", "naps-particle", "naps-ekf", "naps-negative-info"] {
        assert!(!plot.contains(estimator), "naps-plot depends on {estimator} directly: {plot:?}");
    }
    assert!(plot.contains("naps-experiment"), "the direct check sees nothing: {plot:?}");
    below("naps-sweep", &["naps-realdata", "naps-mrclam", "naps-cli", "naps"]);
    below("naps-realdata", &["naps-sweep", "naps-cli", "naps"]);
    for lib in LIBRARIES {
        below(lib, &["naps-devsupport", "naps-cli", "clap", "indicatif", "ctrlc"]);
    }
    // And the check sees what it looks for: the sweeps do stand on the plots and the loop.
    let sweep = normal_dependencies("naps-sweep");
    assert!(sweep.contains("naps-plot") && sweep.contains("naps-experiment"), "{sweep:?}");
}
