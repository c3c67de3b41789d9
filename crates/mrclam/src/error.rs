//! The crate's one error type.

use std::path::PathBuf;

/// What can go wrong reading a dataset or a profile; every variant names the
/// file and, for a bad line, its 1-based number, the field and the text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MrclamError {
    /// A file could not be read.
    #[error("{file}: cannot read: {reason}", file = file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating system's message.
        reason: String,
    },
    /// A file the layout requires is absent.
    #[error("{file}: missing ({why})", file = file.display())]
    Missing {
        /// The file (or directory) looked for.
        file: PathBuf,
        /// Why it is required.
        why: String,
    },
    /// A data line that does not parse.
    #[error("{file}:{line}: {field}: {reason} in {text:?}")]
    Parse {
        /// The file's name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// Which field (`time`, `barcode`, `range`, …) or `line` for the field count.
        field: &'static str,
        /// What is wrong.
        reason: String,
        /// The offending line (at most 200 characters).
        text: String,
    },
    /// A table with two entries for one key (`Barcodes.dat`, `Landmark_Groundtruth.dat`).
    #[error("{file}:{line}: {what} {key} appears twice (first at line {first})")]
    Duplicate {
        /// The file's name.
        file: String,
        /// 1-based line of the second entry.
        line: usize,
        /// 1-based line of the first entry.
        first: usize,
        /// What is duplicated (`subject`, `barcode`).
        what: &'static str,
        /// The duplicated key.
        key: u32,
    },
    /// An option or input outside its allowed range.
    #[error("{what} = {value}: {rule}")]
    Invalid {
        /// Which value.
        what: String,
        /// Its value, as text.
        value: String,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// A sensor profile whose TOML does not parse or does not hold together.
    #[error("{file}: {reason}")]
    Profile {
        /// The file (or `<string>`).
        file: String,
        /// What is wrong.
        reason: String,
    },
}

impl MrclamError {
    /// A parse error; the line's text is cut to 200 characters.
    pub(crate) fn parse(file: &str, line: usize, field: &'static str, reason: impl Into<String>, text: &str) -> Self {
        Self::Parse {
            file: file.to_string(),
            line,
            field,
            reason: reason.into(),
            text: text.chars().take(200).collect(),
        }
    }
}
