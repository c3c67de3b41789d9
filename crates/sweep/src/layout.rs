//! The names in a sweep's output directory, with nothing but the standard
//! library: [`crate::SweepDir`] builds every path from them, and
//! `cargo xtask reproduce` (which depends on no NAPS crate: it drives the
//! release binary) compiles this same file, so no name is spelled twice.

/// The name of the folder of point checkpoints inside an output directory.
pub const POINTS_DIR: &str = ".points";

/// The extensions of a whole sweep's outputs, in the order they are written:
/// `NAME.csv` (summary), `NAME.svg` (the figure), `NAME.missions.csv` (one
/// row per mission), `NAME.json` (what was run).
pub const OUTPUT_EXTENSIONS: [&str; 4] = ["csv", "svg", "missions.csv", "json"];

/// The file names of sweep `name`'s outputs ([`OUTPUT_EXTENSIONS`]).
pub fn output_names(name: &str) -> [String; 4] {
    OUTPUT_EXTENSIONS.map(|ext| format!("{name}.{ext}"))
}

/// Whether `file_name` is a shard header, `NAME.shard-K-of-N.json`.
pub fn is_shard_header(file_name: &str) -> bool {
    file_name.strip_suffix(".json").and_then(|s| s.rsplit_once(".shard-")).is_some_and(|(_, tag)| {
        tag.split_once("-of-").is_some_and(|(k, n)| k.parse::<u64>().is_ok() && n.parse::<u64>().is_ok())
    })
}
