//! Configuration errors: every variant carries the values that caused it.

use std::fmt;
use std::path::PathBuf;

/// A position in a configuration file (1-based line and column, columns in characters).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    /// Line, counting from 1.
    pub line: usize,
    /// Column, counting from 1, in characters.
    pub column: usize,
}

impl Location {
    /// The location of byte `offset` in `text` (clamped to the text's length).
    pub fn of_offset(text: &str, offset: usize) -> Location {
        let mut end = offset.min(text.len());
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        let before = &text[..end];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        Location { line, column }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}, column {}", self.line, self.column)
    }
}

/// What can go wrong reading, merging, overriding or validating a [`crate::Config`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read: `cannot read config file 'x.toml': No such file or directory`.
    #[error("cannot read config file '{}': {reason}", path.display())]
    Read {
        /// The path as given.
        path: PathBuf,
        /// The operating system's reason, without its error number.
        reason: String,
    },
    /// The text is not TOML; `message` is the `toml` crate's report, which
    /// names the line and column and quotes the line.
    #[error("{origin}: {message}")]
    Syntax {
        /// Where the text came from (a file name).
        origin: String,
        /// The parser's message.
        message: String,
    },
    /// A key that the configuration does not have: `unknown key 'world.visibilty'`.
    #[error("{}unknown key '{path}'{}{}", prefix(origin), at(location), known_keys(known))]
    UnknownKey {
        /// Where the text came from, if from a file.
        origin: Option<String>,
        /// The full dotted key path.
        path: String,
        /// Where the key is in the file, if from a file.
        location: Option<Location>,
        /// The keys that are allowed at that level.
        known: Vec<String>,
    },
    /// A value of the wrong type (a string for a number, a float for an
    /// integer, an unknown enum name, an array of the wrong length).
    #[error("{}{}{path}: {message}", prefix(origin), parse_at(location))]
    WrongType {
        /// Where the text came from, if from a file.
        origin: Option<String>,
        /// The full dotted key path.
        path: String,
        /// Where the value is in the file, if from a file.
        location: Option<Location>,
        /// What was expected and found.
        message: String,
    },
    /// A configuration text larger than [`crate::MAX_CONFIG_BYTES`]:
    /// `c.toml: the configuration is 52428800 bytes; at most 1048576 are accepted`.
    #[error("{origin}: the configuration is {bytes} bytes; at most {limit} are accepted")]
    TooLarge {
        /// Where the text came from (a file name).
        origin: String,
        /// Its size in bytes (for a file, at least this many).
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// An optional key ([`crate::OPTIONAL_KEYS`]) that the configuration
    /// does not set, asked for by [`crate::Config::get_path`].
    #[error("'{path}' is not set (the key is optional; see `naps config --print` for what its absence means)")]
    Unset {
        /// The dotted key path.
        path: String,
    },
    /// A value that breaks a rule: `<toml path> = <value>: <rule>`,
    /// e.g. `sensor.range = -3: must be > 0`.
    #[error("{}{path} = {value}: {rule}", prefix(origin))]
    Invalid {
        /// Where the configuration came from, if from a file.
        origin: Option<String>,
        /// The dotted key path, with `[i]` for an array element.
        path: String,
        /// The offending value as written by Rust's `Display` (`-3`, `NaN`, `inf`).
        value: String,
        /// The rule it breaks.
        rule: String,
    },
}

impl ConfigError {
    /// The same error, attributed to `origin` (a file name) if it has none yet.
    pub fn with_origin(self, origin: &str) -> ConfigError {
        let set = |o: Option<String>| Some(o.unwrap_or_else(|| origin.to_string()));
        match self {
            ConfigError::UnknownKey { origin: o, path, location, known } => {
                ConfigError::UnknownKey { origin: set(o), path, location, known }
            }
            ConfigError::WrongType { origin: o, path, location, message } => {
                ConfigError::WrongType { origin: set(o), path, location, message }
            }
            ConfigError::Invalid { origin: o, path, value, rule } => {
                ConfigError::Invalid { origin: set(o), path, value, rule }
            }
            other => other,
        }
    }

    /// The dotted key path the error is about, when it is about one key.
    pub fn key_path(&self) -> Option<&str> {
        match self {
            ConfigError::UnknownKey { path, .. }
            | ConfigError::WrongType { path, .. }
            | ConfigError::Invalid { path, .. }
            | ConfigError::Unset { path } => Some(path),
            ConfigError::Read { .. } | ConfigError::Syntax { .. } | ConfigError::TooLarge { .. } => None,
        }
    }
}

fn prefix(origin: &Option<String>) -> String {
    origin.as_ref().map(|o| format!("{o}: ")).unwrap_or_default()
}

fn at(location: &Option<Location>) -> String {
    location.map(|l| format!(" at {l}")).unwrap_or_default()
}

fn parse_at(location: &Option<Location>) -> String {
    location.map(|l| format!("TOML parse error at {l}: ")).unwrap_or_default()
}

fn known_keys(known: &[String]) -> String {
    if known.is_empty() { String::new() } else { format!(" (expected one of: {})", known.join(", ")) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn location_counts_lines_and_characters() {
        let text = "a = 1\n[wörld]\nrows = x\n";
        let off = text.find('x').unwrap();
        assert_eq!(Location::of_offset(text, off), Location { line: 3, column: 8 });
        assert_eq!(Location::of_offset(text, 0), Location { line: 1, column: 1 });
        let off = text.find(']').unwrap();
        assert_eq!(Location::of_offset(text, off), Location { line: 2, column: 7 });
        assert_eq!(Location::of_offset(text, 10_000).line, 4);
    }

    #[test]
    fn messages_have_the_documented_shape() {
        let e = ConfigError::Invalid {
            origin: None,
            path: "sensor.range".into(),
            value: (-3.0f64).to_string(),
            rule: "must be > 0".into(),
        };
        assert_eq!(e.to_string(), "sensor.range = -3: must be > 0");
        assert_eq!(e.clone().with_origin("c.toml").to_string(), "c.toml: sensor.range = -3: must be > 0");
        let e = ConfigError::UnknownKey {
            origin: Some("c.toml".into()),
            path: "world.visibilty".into(),
            location: Some(Location { line: 2, column: 1 }),
            known: vec!["rows".into(), "cols".into()],
        };
        assert_eq!(
            e.to_string(),
            "c.toml: unknown key 'world.visibilty' at line 2, column 1 (expected one of: rows, cols)"
        );
        assert_eq!(e.key_path(), Some("world.visibilty"));
    }
}
