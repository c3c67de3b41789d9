//! Shared by the integration tests: the fixture and scratch datasets.
#![allow(dead_code, clippy::unwrap_used)]

use std::path::{Path, PathBuf};

/// `fixtures/mrclam/dataset6-excerpt` of the repository.
pub fn excerpt() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/mrclam/dataset6-excerpt")
}

pub const HEADER: &str =
    "# UTIAS Multi-Robot Cooperative Localization and Mapping Dataset\n# produced by test\n# Format:\n# columns\n";

/// A scratch dataset directory named `name` holding `files` (name, data lines without header).
pub fn scratch(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mrclam").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (f, body) in files {
        std::fs::write(dir.join(f), format!("{HEADER}{body}")).unwrap();
    }
    dir
}

pub const BARCODES: &str = "1 5\n2 14\n6 63\n7 81\n";
pub const LANDMARKS: &str = "6 2.0 0.0 0.0001 0.0001\n7 2.0 1.0 0.0001 0.0001\n";
