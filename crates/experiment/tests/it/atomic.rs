//! `write_atomic` replaces files and nothing else: a FIFO (standing in for
//! `/dev/null`, which a wrong answer here would destroy on the machine
//! running the test) is written in place and stays a FIFO; a link keeps
//! pointing at the file it named, which now holds the new bytes; a regular
//! file is replaced with no temporary left behind.
#![cfg(unix)]

use naps_experiment::write_atomic;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("naps-atomic-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("the scratch directory can be made");
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("the scratch directory can be listed")
        .map(|e| e.expect("an entry can be read").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn a_fifo_is_written_in_place_and_stays_a_fifo() {
    let dir = scratch("fifo");
    let fifo = dir.join("pipe");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().expect("mkfifo runs");
    assert!(made.success(), "mkfifo {} failed", fifo.display());
    // The reader blocks in open() until a writer opens the FIFO. Were the FIFO
    // renamed away instead, it would block for ever: the assertions below do
    // not wait for it, so the test fails rather than hangs.
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(&fifo).unwrap())
    };
    write_atomic(&fifo, b"through the pipe").unwrap();
    let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(kind.is_fifo(), "the FIFO was replaced: it is now {kind:?}");
    assert_eq!(reader.join().unwrap(), b"through the pipe");
    assert_eq!(entries(&dir), ["pipe"], "a temporary file was left behind");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_link_keeps_naming_its_file_which_is_replaced() {
    let dir = scratch("link");
    let file = dir.join("data.csv");
    let link = dir.join("latest.csv");
    std::fs::write(&file, "old").unwrap();
    std::os::unix::fs::symlink(&file, &link).unwrap();
    write_atomic(&link, b"new").unwrap();
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link was replaced by a file");
    assert_eq!(std::fs::read_link(&link).unwrap(), file);
    assert_eq!(std::fs::read(&file).unwrap(), b"new");
    assert_eq!(entries(&dir), ["data.csv", "latest.csv"], "a temporary file was left behind");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_regular_file_is_replaced_and_a_new_one_created() {
    let dir = scratch("file");
    let old = dir.join("old.json");
    std::fs::write(&old, "a longer old content").unwrap();
    write_atomic(&old, b"{}").unwrap();
    write_atomic(&dir.join("new.json"), b"[]").unwrap();
    assert_eq!(std::fs::read(&old).unwrap(), b"{}");
    assert_eq!(std::fs::read(dir.join("new.json")).unwrap(), b"[]");
    assert_eq!(entries(&dir), ["new.json", "old.json"], "a temporary file was left behind");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_missing_directory_is_an_error_not_a_panic() {
    let dir = scratch("missing");
    let err = write_atomic(&dir.join("no/such/dir/out.csv"), b"x").unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::NotFound);
    assert_eq!(entries(&dir), Vec::<String>::new());
    std::fs::remove_dir_all(&dir).unwrap();
}
