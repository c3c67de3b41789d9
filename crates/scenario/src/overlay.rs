//! Reading a configuration through key paths and merging a user's table over
//! it: the part of the TOML handling that knows the schema (its tables'
//! order, its optional keys). It sits above both `config.rs` (the types) and
//! `toml_tree.rs` (schema-free TOML helpers), so neither imports the other's
//! dependents.

use crate::config::*;
use crate::error::ConfigError;
use crate::text::printable_line;
use crate::toml_tree::{Source, set_leaf, split_path, unknown};
use toml::{Table, Value};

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

impl Config {
    /// The value at a dotted key path: `"world.visibility"`, a whole table
    /// `"world"`, or an array element `"robot.odometry_sigma[2]"`.
    ///
    /// # Errors
    /// [`ConfigError::UnknownKey`] naming the path; [`ConfigError::Unset`]
    /// for an optional key ([`OPTIONAL_KEYS`]) the configuration does not set.
    pub fn get_path(&self, path: &str) -> Result<Value, ConfigError> {
        let (keys, index) = split_path(path)?;
        let root = self.to_table();
        let value = match lookup(&root, &keys, path) {
            Err(_) if let Some(o) = optional_key(&keys) => {
                if o.defaulted
                    && let Ok(t) = format!("v = {}", o.example).parse::<Table>()
                    && let Some(v) = t.get("v")
                {
                    return Ok(v.clone());
                }
                return Err(ConfigError::Unset { path: path.to_string() });
            }
            other => other?,
        };
        match index {
            None => Ok(value.clone()),
            Some(i) => match value {
                Value::Array(a) => a.get(i).cloned().ok_or_else(|| unknown(path, Vec::new())),
                _ => Err(unknown(path, Vec::new())),
            },
        }
    }

    /// A copy with the value at `path` (as for [`Config::get_path`]) replaced by
    /// `value`, re-read and validated. An integer is accepted for a float key;
    /// a table replaces only the keys it names.
    ///
    /// # Errors
    /// [`ConfigError::UnknownKey`] for a path the configuration does not have,
    /// [`ConfigError::WrongType`] for a value of the wrong type,
    /// [`ConfigError::Invalid`] when the result breaks a rule.
    pub fn with_override(&self, path: &str, value: Value) -> Result<Config, ConfigError> {
        let (keys, index) = split_path(path)?;
        let root = self.to_table();
        let value = match (index, optional_key(&keys)) {
            // An optional key may be set whether or not it is present.
            (None, Some(_)) => value,
            (None, None) => {
                lookup(&root, &keys, path)?;
                value
            }
            (Some(i), _) => match lookup(&root, &keys, path)? {
                Value::Array(a) if i < a.len() => {
                    let mut a = a.clone();
                    a[i] = value;
                    Value::Array(a)
                }
                _ => return Err(unknown(path, Vec::new())),
            },
        };
        let mut user = Table::new();
        let mut slot = &mut user;
        for (n, key) in keys.iter().enumerate() {
            if n + 1 == keys.len() {
                slot.insert(key.clone(), value);
                break;
            }
            let next = slot.entry(key.clone()).or_insert_with(|| Value::Table(Table::new()));
            match next {
                Value::Table(t) => slot = t,
                _ => return Err(unknown(path, Vec::new())),
            }
        }
        self.merge_table(&user, None)
    }

    /// Merges `user` over `self`: checks keys against the canonical key set,
    /// replaces the named leaves, deserializes and validates.
    pub(crate) fn merge_table(&self, user: &Table, source: Option<&Source<'_>>) -> Result<Config, ConfigError> {
        let mut merged = self.to_table();
        let mut leaves = Vec::new();
        merge_into(&mut merged, user, &mut Vec::new(), source, &mut leaves)?;
        let config = match Value::Table(merged).try_into::<Config>() {
            Ok(c) => c,
            Err(whole) => return Err(self.find_wrong_type(&leaves, source, whole.message())),
        };
        config.validate()?;
        Ok(config)
    }

    /// Finds the user leaf that fails to deserialize, by trying each one alone over `self`.
    fn find_wrong_type(
        &self,
        leaves: &[(Vec<String>, Value)],
        source: Option<&Source<'_>>,
        fallback: &str,
    ) -> ConfigError {
        for (path, value) in leaves {
            let mut candidate = self.to_table();
            set_leaf(&mut candidate, path, value.clone());
            if let Err(e) = Value::Table(candidate).try_into::<Config>() {
                return ConfigError::WrongType {
                    origin: None,
                    path: printable_line(&path.join(".")),
                    location: source.and_then(|s| s.locate(path, false)),
                    message: printable_line(e.message()),
                };
            }
        }
        ConfigError::WrongType { origin: None, path: String::new(), location: None, message: printable_line(fallback) }
    }
}
