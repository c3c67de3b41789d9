//! `cargo xtask bench --criterion`: the results criterion left under
//! `target/criterion/` (its `new/estimates.json` per benchmark), as one
//! Markdown table per group — the tables of `docs/PERFORMANCE.md`.

use super::bench_json::Json;
use std::path::{Path, PathBuf};

/// One benchmark's estimate.
struct Estimate {
    group: String,
    id: String,
    median_ns: f64,
    mean_ns: f64,
    lo_ns: f64,
    hi_ns: f64,
    modified: std::time::SystemTime,
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n == "new") {
                if p.join("estimates.json").is_file() && p.join("benchmark.json").is_file() {
                    out.push(p);
                }
            } else {
                walk(&p, out);
            }
        }
    }
}

/// A duration in ns, printed with a unit that keeps 3–4 significant digits.
pub fn duration(ns: f64) -> String {
    if !ns.is_finite() {
        "–".into()
    } else if ns < 1e3 {
        format!("{ns:.1} ns")
    } else if ns < 1e6 {
        format!("{:.2} µs", ns / 1e3)
    } else if ns < 1e9 {
        format!("{:.2} ms", ns / 1e6)
    } else {
        format!("{:.2} s", ns / 1e9)
    }
}

/// The Markdown tables of every criterion result under `target_dir/criterion`
/// whose benchmark id starts with one of `filters` (all when empty).
pub fn tables(target_dir: &Path, filters: &[String]) -> Result<String, String> {
    let root = target_dir.join("criterion");
    let mut dirs = Vec::new();
    walk(&root, &mut dirs);
    if dirs.is_empty() {
        return Err(format!(
            "no criterion results under {} — run e.g. `cargo bench -p naps-ekf --bench ekf -- --warm-up-time 1 --measurement-time 2` first",
            root.display()
        ));
    }
    let mut all = Vec::new();
    for d in dirs {
        let read = |f: &str| std::fs::read_to_string(d.join(f)).map_err(|e| format!("{}: {e}", d.join(f).display()));
        let meta = Json::parse(&read("benchmark.json")?)?;
        let est = Json::parse(&read("estimates.json")?)?;
        let full = meta.get("full_id").str().unwrap_or("?").to_string();
        if !filters.is_empty() && !filters.iter().any(|f| full.starts_with(f.as_str())) {
            continue;
        }
        // `title` is unique (criterion appends " #2" to a repeated id).
        let title = meta.get("title").str().unwrap_or(&full).to_string();
        let grouped = meta.get("function_id") != &Json::Null || meta.get("value_str") != &Json::Null;
        let (group, id) = if grouped {
            let group = meta.get("group_id").str().unwrap_or("?").to_string();
            let id = title.strip_prefix(&format!("{group}/")).unwrap_or(&title).to_string();
            (group, id)
        } else {
            ("benchmarks outside a group".to_string(), title)
        };
        let ci = est.get("mean").get("confidence_interval");
        let modified = std::fs::metadata(d.join("estimates.json"))
            .and_then(|m| m.modified())
            .unwrap_or(std::time::SystemTime::UNIX_EPOCH);
        all.push(Estimate {
            group,
            id,
            median_ns: est.get("median").f("point_estimate"),
            mean_ns: est.get("mean").f("point_estimate"),
            lo_ns: ci.f("lower_bound"),
            hi_ns: ci.f("upper_bound"),
            modified,
        });
    }
    // Numeric ids (state sizes) sort as numbers.
    all.sort_by(|a, b| {
        a.group.cmp(&b.group).then_with(|| match (a.id.parse::<f64>(), b.id.parse::<f64>()) {
            (Ok(x), Ok(y)) => x.total_cmp(&y),
            _ => a.id.cmp(&b.id),
        })
    });
    let oldest = all.iter().map(|e| e.modified).min();
    let newest = all.iter().map(|e| e.modified).max();
    let mut out = String::new();
    if let (Some(o), Some(n)) = (oldest, newest) {
        let age = |t: std::time::SystemTime| t.elapsed().map(|d| d.as_secs() / 60).unwrap_or(0);
        out.push_str(&format!(
            "criterion results: {} benchmarks, measured between {} and {} minutes ago\n\n",
            all.len(),
            age(n),
            age(o)
        ));
    }
    let mut group = String::new();
    for e in &all {
        if e.group != group {
            group = e.group.clone();
            out.push_str(&format!("\n| {group} | median | mean [95 % CI] |\n|---|---:|---|\n"));
        }
        out.push_str(&format!(
            "| {} | {} | {} [{} – {}] |\n",
            e.id,
            duration(e.median_ns),
            duration(e.mean_ns),
            duration(e.lo_ns),
            duration(e.hi_ns)
        ));
    }
    Ok(out)
}
