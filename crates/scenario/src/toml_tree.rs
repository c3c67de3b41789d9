//! The TOML tree under a configuration: merging a user's table over the
//! canonical one (with the source text, to point at a line and column),
//! dotted key paths, canonical float formatting and the fingerprint hash.

use crate::config::*;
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

/// Recursively merges `user` into `base` (the canonical tree), rejecting keys
/// `base` does not have, and collecting the replaced leaves.
pub(crate) fn merge_into(
    base: &mut Table,
    user: &Table,
    path: &mut Vec<String>,
    source: Option<&Source<'_>>,
    leaves: &mut Vec<(Vec<String>, Value)>,
) -> Result<(), ConfigError> {
    for (key, value) in user {
        path.push(key.clone());
        let mut known: Vec<String> = base.keys().cloned().collect();
        if base.get(key).is_none() && optional_key(path).is_some() {
            base.insert(key.clone(), value.clone());
            leaves.push((path.clone(), value.clone()));
            path.pop();
            continue;
        }
        if let [table] = path.as_slice().split_last().map_or(&[][..], |(_, up)| up) {
            let absent = OPTIONAL_KEYS.iter().filter(|o| o.table == table && !base.contains_key(o.key));
            known.extend(absent.map(|o| o.key.to_string()));
        }
        match base.get_mut(key) {
            None => {
                return Err(ConfigError::UnknownKey {
                    origin: None,
                    path: printable_line(&path.join(".")),
                    location: source.and_then(|s| s.locate(path, true)),
                    known: canonical_order(known),
                });
            }
            Some(Value::Table(base_table)) => match value {
                Value::Table(user_table) => merge_into(base_table, user_table, path, source, leaves)?,
                other => {
                    return Err(ConfigError::WrongType {
                        origin: None,
                        path: printable_line(&path.join(".")),
                        location: source.and_then(|s| s.locate(path, false)),
                        message: format!("invalid type: {}, expected a table", other.type_str()),
                    });
                }
            },
            Some(slot) => {
                *slot = value.clone();
                leaves.push((path.clone(), value.clone()));
            }
        }
        path.pop();
    }
    Ok(())
}

/// Lists table names in canonical order, other keys as given.
pub(crate) fn canonical_order(mut known: Vec<String>) -> Vec<String> {
    let rank = |k: &String| TABLES.iter().position(|(t, _)| t == k).unwrap_or(usize::MAX);
    if known.iter().all(|k| rank(k) != usize::MAX) {
        known.sort_by_key(rank);
    } else {
        let order: Vec<String> = Config::baseline().keys().iter().map(|k| k.key.to_string()).collect();
        known.sort_by_key(|k| order.iter().position(|o| o == k).unwrap_or(usize::MAX));
    }
    known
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

pub(crate) fn lookup<'t>(root: &'t Table, keys: &[String], path: &str) -> Result<&'t Value, ConfigError> {
    let Some((first, rest)) = keys.split_first() else {
        return Err(unknown(path, Vec::new()));
    };
    let mut value = root.get(first).ok_or_else(|| unknown(path, canonical_order(root.keys().cloned().collect())))?;
    for key in rest {
        let Value::Table(t) = value else {
            return Err(unknown(path, Vec::new()));
        };
        value = t.get(key).ok_or_else(|| unknown(path, canonical_order(t.keys().cloned().collect())))?;
    }
    Ok(value)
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

/// The 64-bit FNV-1a hash of `bytes`, as 16 lower-case hex digits: the hash
/// of [`Config::fingerprint`], and of the sweep files and run keys of
/// `naps-experiment`.
pub fn fnv1a64(bytes: &[u8]) -> String {
    let hash =
        bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3));
    format!("{hash:016x}")
}
