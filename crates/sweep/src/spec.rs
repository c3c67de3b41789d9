//! Reading and checking a sweep file: [`Sweep::from_toml_str`].

use super::*;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileToml {
    figure: String,
    title: String,
    #[serde(default)]
    caption: String,
    x_label: String,
    #[serde(default = "default_y_label")]
    y_label: String,
    seed: u64,
    n: u64,
    quick_n: u64,
    error_bars: f64,
    reference: String,
    #[serde(default)]
    chart: Option<String>,
    sweep: SweptToml,
    #[serde(default)]
    base: Table,
    #[serde(default)]
    series: Vec<SeriesToml>,
}

fn default_y_label() -> String {
    "Success Percent [%]".to_string()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweptToml {
    paths: Vec<String>,
    values: Vec<Value>,
    #[serde(default)]
    labels: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SeriesToml {
    name: String,
    scorer: String,
    #[serde(default)]
    color: Option<String>,
    #[serde(default)]
    marker: Option<String>,
    #[serde(default)]
    overrides: Table,
}

/// The leaves of a TOML table as `(dotted path, value)`, in key order.
fn flatten(prefix: &str, table: &Table, out: &mut Vec<(String, Value)>) {
    for (key, value) in table {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        match value {
            Value::Table(t) => flatten(&path, t, out),
            other => out.push((path, other.clone())),
        }
    }
}

fn is_swept(v: &Value) -> bool {
    matches!(v, Value::String(s) if s == SWEPT_VALUE)
}

fn marker_by_name(name: &str) -> Option<Marker> {
    Some(match name {
        "triangle" => Marker::Triangle { heading: std::f64::consts::FRAC_PI_2 },
        "dot" => Marker::Dot,
        "ring" => Marker::Ring,
        "square" => Marker::Square,
        "cross" => Marker::Cross,
        "circled_cross" => Marker::CircledCross,
        _ => return None,
    })
}

/// The marker names a series may use.
pub const MARKERS: [&str; 6] = ["triangle", "dot", "ring", "square", "cross", "circled_cross"];

impl Sweep {
    /// Reads and checks a sweep file; its stem names the outputs.
    ///
    /// # Errors
    /// [`SweepError::Read`] when it cannot be read; otherwise as [`Sweep::from_toml_str`].
    pub fn from_file(path: &Path) -> Result<Sweep, SweepError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SweepError::Read { path: path.display().to_string(), reason: e.to_string() })?;
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "sweep".into());
        Sweep::from_toml_str(&text, &name, &path.display().to_string())
    }

    /// Parses and checks a sweep. `name` names the outputs (`fig4-4`),
    /// `origin` the file in messages.
    ///
    /// # Errors
    /// [`SweepError::Syntax`] for bad TOML, an unknown key or a wrong type;
    /// [`SweepError::Invalid`] naming the key and value for: `n` or
    /// `quick_n` = 0, a non-positive `error_bars`, no series, an empty or
    /// duplicate series name, an unknown scorer or marker, a `reference`
    /// that names no series, empty or mixed `sweep.values`, an unknown
    /// swept path, a value the configuration rejects, a `[base]` or series
    /// override of a key the configuration does not have, a series override
    /// of `world`, `robot`, `sensor` or the survey, and `"$x"` where there
    /// is no swept value.
    pub fn from_toml_str(text: &str, name: &str, origin: &str) -> Result<Sweep, SweepError> {
        let file = origin.to_string();
        let invalid = |key: &str, value: &dyn fmt::Display, rule: &dyn fmt::Display| SweepError::Invalid {
            file: file.clone(),
            key: key.to_string(),
            value: value.to_string(),
            rule: rule.to_string(),
        };
        let raw: FileToml = toml::from_str(text)
            .map_err(|e| SweepError::Syntax { file: file.clone(), message: e.to_string().trim_end().to_string() })?;
        if raw.n == 0 {
            return Err(invalid("n", &0, &"must be >= 1"));
        }
        if raw.quick_n == 0 {
            return Err(invalid("quick_n", &0, &"must be >= 1"));
        }
        if !(raw.error_bars > 0.0 && raw.error_bars.is_finite()) {
            return Err(invalid("error_bars", &raw.error_bars, &"must be finite and > 0 (bars span ± error_bars·σ)"));
        }
        let chart = match raw.chart.as_deref() {
            None | Some("lines") => ChartKind::Lines,
            Some("bars") => ChartKind::Bars,
            Some(other) => return Err(invalid("chart", &Value::from(other), &"expected \"lines\" or \"bars\"")),
        };

        // The base configuration.
        let mut base_leaves = Vec::new();
        flatten("", &raw.base, &mut base_leaves);
        let mut base = Config::baseline();
        for (path, value) in base_leaves {
            let key = format!("base.{path}");
            if is_swept(&value) {
                return Err(invalid(&key, &value, &"\"$x\" (the swept value) is allowed in series overrides only"));
            }
            base = base.with_override(&path, value.clone()).map_err(|e| invalid(&key, &value, &e))?;
        }

        // The swept values.
        let sw = &raw.sweep;
        if sw.values.is_empty() {
            return Err(invalid("sweep.values", &"[]", &"must name at least one value"));
        }
        if sw.paths.is_empty() && sw.values.len() > 1 {
            return Err(invalid(
                "sweep.paths",
                &"[]",
                &format!("must name a configuration path to sweep {} values", sw.values.len()),
            ));
        }
        for (i, path) in sw.paths.iter().enumerate() {
            let key = format!("sweep.paths[{i}]");
            let v = Value::from(path.as_str());
            match base.get_path(path) {
                Ok(Value::Table(_)) => return Err(invalid(&key, &v, &"is a table; name one key of it")),
                Ok(_) => {}
                Err(e) => return Err(invalid(&key, &v, &e)),
            }
            if let Some(j) = sw.paths[..i].iter().position(|p| p == path) {
                return Err(invalid(&key, &v, &format!("repeats sweep.paths[{j}]")));
            }
        }
        if !sw.labels.is_empty() && sw.labels.len() != sw.values.len() {
            return Err(invalid(
                "sweep.labels",
                &format!("[{} labels]", sw.labels.len()),
                &format!("must have one label per value ({} values)", sw.values.len()),
            ));
        }
        let numeric = |v: &Value| matches!(v, Value::Integer(_) | Value::Float(_));
        let all_numeric = numeric(&sw.values[0]);
        let mut xs = Vec::with_capacity(sw.values.len());
        for (i, v) in sw.values.iter().enumerate() {
            let key = format!("sweep.values[{i}]");
            if numeric(v) != all_numeric {
                return Err(invalid(
                    &key,
                    v,
                    &"mixes numbers and categories; a sweep's values are all numbers or all categories",
                ));
            }
            let x = match v {
                Value::Integer(k) => XValue::Number(*k as f64),
                Value::Float(f) if f.is_finite() => XValue::Number(*f),
                Value::Float(_) => return Err(invalid(&key, v, &"must be finite")),
                Value::String(s) => XValue::Category(s.clone()),
                Value::Boolean(_) => XValue::Category(v.to_string()),
                _ => return Err(invalid(&key, v, &"must be a number, a string or a boolean")),
            };
            if let Some(j) = xs.iter().position(|y| *y == x) {
                return Err(invalid(&key, v, &format!("repeats sweep.values[{j}]")));
            }
            xs.push(x);
        }

        // The series.
        if raw.series.is_empty() {
            return Err(invalid("series", &"[]", &"must name at least one series ([[series]] name = …, scorer = …)"));
        }
        let mut series = Vec::with_capacity(raw.series.len());
        for (i, s) in raw.series.iter().enumerate() {
            let key = |k: &str| format!("series[{i}].{k}");
            if s.name.trim().is_empty() {
                return Err(invalid(&key("name"), &Value::from(s.name.as_str()), &"must not be empty"));
            }
            if let Some(j) = raw.series[..i].iter().position(|t| t.name == s.name) {
                return Err(invalid(&key("name"), &Value::from(s.name.as_str()), &format!("repeats series[{j}].name")));
            }
            let scorer: Estimator =
                s.scorer.parse().map_err(|e: String| invalid(&key("scorer"), &Value::from(s.scorer.as_str()), &e))?;
            let marker = match &s.marker {
                None => [Marker::Triangle { heading: std::f64::consts::FRAC_PI_2 }, Marker::Dot, Marker::Square][i % 3],
                Some(m) => marker_by_name(m).ok_or_else(|| {
                    invalid(
                        &key("marker"),
                        &Value::from(m.as_str()),
                        &format!("expected one of {}", MARKERS.join(", ")),
                    )
                })?,
            };
            let color = match &s.color {
                None => PALETTE[i % PALETTE.len()].to_string(),
                Some(c) if !c.is_empty() && c.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '#') => c.clone(),
                Some(c) => {
                    return Err(invalid(
                        &key("color"),
                        &Value::from(c.as_str()),
                        &"expected a colour like \"#d62728\" or \"red\"",
                    ));
                }
            };
            let mut leaves = Vec::new();
            flatten("", &s.overrides, &mut leaves);
            let mut overrides = Vec::with_capacity(leaves.len());
            for (path, value) in leaves {
                let k = key(&format!("overrides.{path}"));
                let table = path.split('.').next().unwrap_or("");
                if FORBIDDEN_SERIES_TABLES.contains(&table) || FORBIDDEN_SERIES_KEYS.contains(&path.as_str()) {
                    return Err(invalid(
                        &k,
                        &value,
                        &"a series may not change the world, robot, sensor or survey (the series at a point fly the same worlds); put it in [base] or sweep it",
                    ));
                }
                if let Err(e) = base.get_path(&path) {
                    return Err(invalid(&k, &value, &e));
                }
                if is_swept(&value) {
                    if sw.paths.is_empty() {
                        return Err(invalid(&k, &value, &"there is no swept value: [sweep] paths is empty"));
                    }
                    overrides.push((path, Override::Swept));
                } else {
                    overrides.push((path, Override::Value(value)));
                }
            }
            series.push(SeriesSpec { name: s.name.clone(), scorer, color, marker, overrides });
        }
        let reference = series.iter().position(|s| s.name == raw.reference).ok_or_else(|| {
            let names: Vec<&str> = series.iter().map(|s| s.name.as_str()).collect();
            invalid(
                "reference",
                &Value::from(raw.reference.as_str()),
                &format!("names no series (series: {})", names.join(", ")),
            )
        })?;

        // The points.
        let mut points = Vec::with_capacity(xs.len());
        for (i, (x, value)) in xs.into_iter().zip(&sw.values).enumerate() {
            let key = format!("sweep.values[{i}]");
            let mut config = base.clone();
            for path in &sw.paths {
                config = config.with_override(path, value.clone()).map_err(|e| invalid(&key, value, &e))?;
            }
            let mut configs = Vec::with_capacity(series.len());
            for (s, spec) in series.iter().enumerate() {
                let mut c = config.clone();
                for (path, ov) in &spec.overrides {
                    let v = match ov {
                        Override::Swept => value.clone(),
                        Override::Value(v) => v.clone(),
                    };
                    c = c.with_override(path, v.clone()).map_err(|e| {
                        invalid(&format!("series[{s}].overrides.{path}"), &v, &format!("at point {i} (x = {x}): {e}"))
                    })?;
                }
                configs.push(c);
            }
            let label = sw.labels.get(i).cloned().unwrap_or_else(|| x.to_string());
            points.push(Point { index: i, x, label, config, series: configs });
        }
        let file_name = Path::new(origin).file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        Ok(Sweep {
            name: name.to_string(),
            origin: file,
            file_name,
            text: text.to_string(),
            hash: fnv1a64(text.as_bytes()),
            figure: raw.figure,
            title: raw.title,
            caption: raw.caption,
            x_label: raw.x_label,
            y_label: raw.y_label,
            seed: raw.seed,
            n: raw.n,
            quick_n: raw.quick_n,
            error_bars: raw.error_bars,
            chart,
            paths: sw.paths.clone(),
            reference,
            series,
            base,
            points,
        })
    }

    /// Whether the swept values are categories.
    pub fn is_categorical(&self) -> bool {
        self.points.iter().any(|p| matches!(p.x, XValue::Category(_)))
    }

    /// The title with `{n}` replaced by `n`.
    pub fn title_for(&self, n: u64) -> String {
        self.title.replace("{n}", &n.to_string())
    }
}
