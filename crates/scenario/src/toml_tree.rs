//! The TOML tree under a configuration: merging a user's table over the
//! canonical one (with the source text, to point at a line and column),
//! dotted key paths and canonical float formatting. It knows no
//! configuration: the schema's order and optional keys are `overlay.rs`'s.

use crate::error::{ConfigError, Location};
use crate::text::printable_line;
use toml::{Table, Value};

/// The user's text, for locating keys and values.
pub(crate) struct Source<'a> {
    pub(crate) text: &'a str,
    pub(crate) spans: Option<&'a toml::de::DeTable<'a>>,
}

impl Source<'_> {
    /// The location of the key (`key = true`) or of the value at `path`.
    pub(crate) fn locate(&self, path: &[String], key: bool) -> Option<Location> {
        let mut table = self.spans?;
        for (n, name) in path.iter().enumerate() {
            let (k, v) = table.iter().find(|(k, _)| k.get_ref().as_ref() == name.as_str())?;
            if n + 1 == path.len() {
                let span = if key { k.span() } else { v.span() };
                return Some(Location::of_offset(self.text, span.start));
            }
            match v.get_ref() {
                toml::de::DeValue::Table(t) => table = t,
                _ => return None,
            }
        }
        None
    }
}

pub(crate) fn set_leaf(root: &mut Table, path: &[String], value: Value) {
    let mut table = root;
    for (n, key) in path.iter().enumerate() {
        if n + 1 == path.len() {
            table.insert(key.clone(), value);
            return;
        }
        match table.get_mut(key) {
            Some(Value::Table(t)) => table = t,
            _ => return,
        }
    }
}

pub(crate) fn unknown(path: &str, known: Vec<String>) -> ConfigError {
    ConfigError::UnknownKey { origin: None, path: printable_line(path), location: None, known }
}

/// Splits `a.b[3]` into `(["a", "b"], Some(3))`.
pub(crate) fn split_path(path: &str) -> Result<(Vec<String>, Option<usize>), ConfigError> {
    let (body, index) = match path.strip_suffix(']').and_then(|p| p.rsplit_once('[')) {
        Some((body, i)) => (body, Some(i.parse::<usize>().map_err(|_| unknown(path, Vec::new()))?)),
        None => (path, None),
    };
    let keys: Vec<String> = body.split('.').map(str::to_string).collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(unknown(path, Vec::new()));
    }
    Ok((keys, index))
}

/// A TOML value in canonical form: floats in Rust's shortest round-trip
/// notation (`0.1`, `1e-6`, `10.0`), `nan`/`inf` as TOML spells them.
pub(crate) fn format_value(v: &Value) -> String {
    match v {
        Value::Float(f) => format_float(*f),
        Value::Integer(i) => i.to_string(),
        Value::Boolean(b) => b.to_string(),
        Value::String(s) => format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\"")),
        Value::Array(a) => format!("[{}]", a.iter().map(format_value).collect::<Vec<_>>().join(", ")),
        other => other.to_string(),
    }
}

pub(crate) fn format_float(f: f64) -> String {
    if f.is_nan() {
        "nan".into()
    } else if f.is_infinite() {
        if f > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{f:?}")
    }
}
