//! Writing a file so that no reader ever sees half of it — without ever
//! replacing something that is not a file.
//!
//! The usual way (a temporary file beside the target, synced, then renamed
//! over it) is right for a regular file: a crash or a Ctrl-C leaves the old
//! file or the new one, never a truncated one. Renaming over anything else
//! is wrong, because rename replaces the directory entry, not the contents:
//!
//! - an output of `/dev/null` or `/dev/stdout` is a device. Run as root, a
//!   rename onto `/dev/null` turns it into a regular file, and from then on
//!   every program on the machine that reads `/dev/null` reads whatever was
//!   last written to it (this happened here: a compiler's warnings, read
//!   back by cargo as the source of its target probe, failed CI). Such a
//!   target is written in place: it has no "half" to hide;
//! - a FIFO: a rename would cut off the process reading it. Written in place;
//! - a symbolic link to a file: a rename would replace the link by a copy.
//!   The file it names is replaced atomically, and the link stays.
//!
//! `xtask` compiles this same file (`#[path]`): one place for the idea.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `contents` to `path`: atomically (temporary file, `sync_all`,
/// rename) when `path` is a regular file, a link to one, or does not exist
/// yet; in place when it exists and is anything else (a device, a FIFO).
///
/// # Errors
/// The I/O error of the first step that failed; a temporary file is removed
/// when the rename fails.
pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let target = match std::fs::metadata(path) {
        Ok(m) if !m.file_type().is_file() => {
            return std::fs::OpenOptions::new().write(true).open(path)?.write_all(contents);
        }
        // A link to a regular file: replace the file it names.
        Ok(_) if std::fs::symlink_metadata(path)?.file_type().is_symlink() => std::fs::canonicalize(path)?,
        _ => path.to_path_buf(),
    };
    let dir = target.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    let tmp: PathBuf = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let mut f = std::fs::File::create(&tmp)?;
    let written = f.write_all(contents).and_then(|()| f.sync_all());
    drop(f);
    written.and_then(|()| std::fs::rename(&tmp, &target)).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}
