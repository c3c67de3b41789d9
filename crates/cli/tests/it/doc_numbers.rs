//! Numbers and lists the documentation states, read from their one source
//! instead of checked by eye: the crate list (`cargo metadata`), the
//! subcommands (the binary's clap `Command`), `naps ni`'s defaults (the
//! baseline configuration), the README examples' dependencies (what their
//! code uses), the distance `D` (the baseline's `estimator.distance`), the
//! assignment cap (what a baseline run counts). Each of these was stale once
//! (the newcomer trial's D11, D15, D15b, D18, D19, D20, D21, D25).
#![allow(clippy::unwrap_used, clippy::panic)]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The workspace's packages, `(name, directory relative to the root)`, from `cargo metadata`.
fn packages() -> Vec<(String, String)> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["metadata", "--no-deps", "--format-version", "1", "--offline"])
        .current_dir(root())
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let root = root();
    json["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let manifest = PathBuf::from(p["manifest_path"].as_str().unwrap());
            let dir = manifest.parent().unwrap().strip_prefix(&root).unwrap().display().to_string();
            (p["name"].as_str().unwrap().to_string(), dir)
        })
        .collect()
}

/// The fenced blocks of `lang` in a Markdown text.
fn blocks(text: &str, lang: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        match &mut current {
            None if line.trim_start().starts_with("```") => {
                if line.trim_start().trim_start_matches('`').trim() == lang {
                    current = Some(String::new());
                } else {
                    current = Some("\u{0}skip".into());
                }
            }
            Some(b) if line.trim_start().starts_with("```") => {
                if !b.starts_with('\u{0}') {
                    out.push(std::mem::take(b));
                }
                current = None;
            }
            Some(b) => {
                b.push_str(line);
                b.push('\n');
            }
            None => {}
        }
    }
    out
}

/// The crates a Rust text names as path roots (`naps_geometry::…`, `use rand_pcg::…`),
/// among `known` (crate names with `_`).
fn used_crates(code: &str, known: &BTreeSet<String>) -> BTreeSet<String> {
    let bytes = code.as_bytes();
    let mut out = BTreeSet::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let starts = (c.is_ascii_lowercase() || c == b'_')
            && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_' || bytes[i - 1] == b':'));
        if starts {
            let mut j = i;
            while j < bytes.len() && (bytes[j].is_ascii_alphanumeric() || bytes[j] == b'_') {
                j += 1;
            }
            let word = &code[i..j];
            if code[j..].starts_with("::") && known.contains(word) {
                out.insert(word.to_string());
            }
            i = j.max(i + 1);
        } else {
            i += 1;
        }
    }
    out
}

#[test]
fn readme_examples_list_exactly_the_dependencies_their_code_uses() {
    // The first out-of-tree build of the hypotheses README failed with E0432:
    // its example used naps_geometry, which the README never said to add.
    let root = root();
    let packages = packages();
    let lock = read(&root.join("Cargo.lock"));
    let mut known: BTreeSet<String> = lock
        .lines()
        .filter_map(|l| l.strip_prefix("name = \""))
        .map(|n| n.trim_end_matches('"').replace('-', "_"))
        .collect();
    known.retain(|n| n != "std" && n != "core");
    let workspace: toml::Table = read(&root.join("Cargo.toml")).parse().unwrap();
    let versions = workspace["workspace"]["dependencies"].as_table().unwrap();
    let mut readmes: Vec<(PathBuf, Option<String>)> = vec![(root.join("README.md"), None)];
    for (name, dir) in &packages {
        readmes.push((root.join(dir).join("README.md"), Some(name.clone())));
    }
    let mut problems = Vec::new();
    let mut checked = 0;
    for (path, own) in readmes {
        let Ok(text) = std::fs::read_to_string(&path) else { continue };
        let rust = blocks(&text, "rust").concat();
        if rust.is_empty() {
            continue;
        }
        checked += 1;
        let name = path.strip_prefix(&root).unwrap().display().to_string();
        let mut used = used_crates(&rust, &known);
        if let Some(own) = &own {
            used.insert(own.replace('-', "_"));
        }
        let listed: Vec<toml::Table> = blocks(&text, "toml").iter().filter_map(|b| b.parse().ok()).collect();
        let Some(deps) = listed.iter().find_map(|t| t.get("dependencies").and_then(toml::Value::as_table)) else {
            problems.push(format!("{name}: a Rust example but no ```toml [dependencies] block"));
            continue;
        };
        let names: BTreeSet<String> = deps.keys().map(|k| k.replace('-', "_")).collect();
        if names != used {
            problems.push(format!("{name}: [dependencies] lists {names:?}, the example uses {used:?}"));
        }
        for (dep, spec) in deps {
            match packages.iter().find(|(p, _)| p == dep) {
                Some((_, dir)) => {
                    let want = format!("../naps/{dir}");
                    let path = spec.get("path").and_then(toml::Value::as_str);
                    if path != Some(want.as_str()) {
                        problems.push(format!("{name}: {dep} = {spec}: expected path \"{want}\""));
                    }
                }
                None => {
                    let ws = versions.get(dep.as_str()).map(|v| v.get("version").unwrap_or(v).clone());
                    if ws.as_ref() != Some(spec) {
                        problems.push(format!("{name}: {dep} = {spec}, the workspace has {ws:?}"));
                    }
                }
            }
        }
        // The example is compiled: its crate's lib.rs includes the README as a doctest.
        if let Some(own) = &own {
            let dir = &packages.iter().find(|(p, _)| p == own).unwrap().1;
            let lib = read(&root.join(dir).join("src/lib.rs"));
            if !(lib.contains("#[doc = include_str!(\"../README.md\")]") && lib.contains("#[cfg(doctest)]")) {
                problems.push(format!("{name}: not compiled as a doctest by {dir}/src/lib.rs"));
            }
        } else {
            problems.push(format!("{name}: the top README has Rust code, which no crate compiles"));
        }
    }
    assert!(checked >= 9, "only {checked} READMEs with examples found");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn every_crate_has_a_readme_and_a_row_in_the_top_readme() {
    let root = root();
    let top = read(&root.join("README.md"));
    let table = &top[top.find("## Crates").unwrap()..top.find("## Documentation").unwrap()];
    let mut problems = Vec::new();
    for (name, dir) in packages() {
        // xtask is the project's automation, not a crate anyone takes.
        if dir != "xtask" && !root.join(&dir).join("README.md").is_file() {
            problems.push(format!("{name} ({dir}) has no README.md"));
        }
        if !table.contains(&format!("| [`{name}`]({dir}) |")) {
            problems.push(format!("README.md's crate table has no row | [`{name}`]({dir}) |"));
        }
    }
    assert!(!table.contains("not yet in the facade"), "naps-baselines is in the facade and the simulator");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn xtask_package_help_names_every_packaged_crate() {
    let root = root();
    let source = read(&root.join("xtask/src/package.rs"));
    let help = &source[source.find("const HELP").unwrap()..];
    let help = &help[..help.find("\";").unwrap()];
    let flat = help.split_whitespace().collect::<Vec<_>>().join(" ");
    let missing: Vec<String> = packages()
        .into_iter()
        .map(|(n, _)| n)
        .filter(|n| n != "xtask")
        .filter(|n| !flat.split([' ', ',']).any(|w| w == n))
        .collect();
    assert!(missing.is_empty(), "cargo xtask package --help does not name {missing:?}");
}

#[test]
fn cli_md_names_every_subcommand() {
    let text = read(&root().join("docs/CLI.md"));
    let first = text.lines().take(3).collect::<Vec<_>>().join(" ");
    let missing: Vec<String> = naps_cli::command()
        .get_subcommands()
        .map(|s| s.get_name().to_string())
        .filter(|s| !first.contains(&format!("`{s}`")))
        .collect();
    assert!(missing.is_empty(), "docs/CLI.md's list of commands lacks {missing:?}");
}

/// `about 40 s`, `3–7 ms`, `15 minutes`: a measured time stated in a help text.
fn timing_claims(text: &str) -> Vec<String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let mut out = Vec::new();
    for w in words.windows(2) {
        let number = w[0].trim_start_matches(['(', '≈']);
        let unit = w[1].trim_end_matches([',', '.', ')', ';', ':']);
        let is_number = !number.is_empty() && number.chars().all(|c| c.is_ascii_digit() || c == '.' || c == '–');
        if is_number && ["s", "ms", "min", "minutes", "minute", "seconds", "hours"].contains(&unit) {
            out.push(format!("{} {}", w[0], w[1]));
        }
    }
    out
}

#[test]
fn help_texts_state_no_measured_times() {
    // "--quick … about 40 s" stayed in the help after the quick set took 96–100 s;
    // measured times live in docs/PERFORMANCE.md, with their machine and date.
    let mut problems = Vec::new();
    for sub in naps_cli::command().get_subcommands_mut() {
        let name = sub.get_name().to_string();
        let help = sub.render_long_help().to_string();
        for claim in timing_claims(&help) {
            problems.push(format!("naps {name} --help: {claim}"));
        }
    }
    for file in ["package.rs", "reproduce.rs", "stress.rs", "bench.rs", "main.rs"] {
        let source = read(&root().join("xtask/src").join(file));
        let Some(start) = source.find("const HELP") else { continue };
        let help = &source[start..];
        let help = &help[..help.find("\";").unwrap_or(help.len())];
        for claim in timing_claims(help) {
            problems.push(format!("xtask/src/{file} HELP: {claim}"));
        }
    }
    assert!(problems.is_empty(), "times belong in docs/PERFORMANCE.md:\n{}", problems.join("\n"));
}

#[test]
fn naps_ni_defaults_are_the_baseline_and_its_methods_the_trees() {
    // `naps ni --help` said its default half-angle 11.25 was "the baseline's";
    // the baseline is 22.5°.
    let base = naps_scenario::Config::baseline();
    let o = Command::new(env!("CARGO_BIN_EXE_naps"))
        .args(["ni", "--mean", "12,2", "--cov", "1.2,0.3,0.8", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["range"].as_f64(), Some(base.sensor.range));
    assert_eq!(json["half_angle_deg"].as_f64(), Some(base.sensor.half_angle_deg));
    assert_eq!(json["visibility"].as_f64(), Some(base.negative_info.prior_visibility));
    // The Monte Carlo and exact P_f are the tree's methods' (tree_config), bit for bit.
    use naps_negative_info::FootprintProbability;
    let g = naps_geometry::Gaussian2::new(
        naps_geometry::Vec2::new(12.0, 2.0),
        naps_geometry::Mat2::new(1.2, 0.3, 0.3, 0.8),
    )
    .unwrap();
    let sector = base.sensor.sector().unwrap();
    let mc = naps_experiment::tree_config::monte_carlo(&base).unwrap().probability(&g, &sector);
    let exact = naps_experiment::tree_config::exact(&base).unwrap().estimate(&g, &sector).unwrap().value;
    let result = |m: &str| {
        json["results"].as_array().unwrap().iter().find(|r| r["method"] == m).unwrap()["probability"].as_f64().unwrap()
    };
    // To the last bits JSON keeps: serde_json's reader may round the last ulp.
    let same = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * b.abs();
    assert!(same(result("monte_carlo"), mc), "{} vs {mc}", result("monte_carlo"));
    assert!(same(result("exact"), exact), "{} vs {exact}", result("exact"));
    // The former defaults (11.25°, tolerance 1e-9) give another P_f: the test can tell.
    let narrow = naps_geometry::Sector::new(20.0, 11.25f64.to_radians()).unwrap();
    let old = naps_negative_info::exact::Exact::new(1e-9).unwrap().estimate(&g, &narrow).unwrap().value;
    assert!(!same(old, exact), "{old} vs {exact}");
    let help = naps_cli::command().find_subcommand_mut("ni").unwrap().render_long_help().to_string();
    assert!(!help.contains("11.25"), "a stale default in naps ni --help:\n{help}");
}

#[test]
fn the_distance_d_is_documented_as_the_baseline_computes_it() {
    // OUTPUT.md and ScoreTerms' rustdoc said D = ½·νᵀS⁻¹ν; the baseline is "squared".
    let base = naps_scenario::Config::baseline();
    assert_eq!(base.estimator.distance, naps_scenario::Distance::Squared, "update this test and the docs together");
    let output = read(&root().join("docs/OUTPUT.md"));
    let row = output.lines().find(|l| l.starts_with("| `ml_mahalanobis` |")).unwrap();
    assert!(row.contains("`νᵀS⁻¹ν` at the baseline"), "{row}");
    let source = read(&root().join("crates/hypotheses/src/hypothesis.rs"));
    let field = source.find("pub mahalanobis: f64").unwrap();
    let doc = &source[source[..field].rfind("/// `Σ D_h,t`").unwrap()..field];
    assert!(doc.contains("`νᵀS⁻¹ν` (`Squared`, the baseline)"), "{doc}");
}

#[test]
fn model_md_does_not_call_the_assignment_cap_unreached_when_a_baseline_run_hits_it() {
    // MODEL.md said the cap of 4096 joint assignments was "never reached";
    // 30 baseline missions of seed 1 hit it (the trial's D15b).
    let o = Command::new(env!("CARGO_BIN_EXE_naps"))
        .args(["run", "--missions", "30", "--scorers", "pos,naps", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let hits: u64 = json["series"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["diagnostics"]["assignment_cap_hits"].as_u64().unwrap())
        .sum();
    let model = read(&root().join("docs/MODEL.md"));
    if hits > 0 {
        for stale in ["never reached", "hit 0 times"] {
            let line = model.lines().find(|l| l.contains(stale) && l.contains("assignment"));
            assert!(line.is_none(), "{hits} cap hits in 30 baseline missions, but MODEL.md says: {line:?}");
        }
        let row = model.lines().find(|l| l.starts_with("| `estimator.max_assignments` | 4096")).unwrap();
        assert!(row.contains("**is** hit"), "{row}");
    } else {
        assert!(!model.contains("**is** hit"), "no cap hit in 30 baseline missions, but MODEL.md says it is hit");
    }
}
