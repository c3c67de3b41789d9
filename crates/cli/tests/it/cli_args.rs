//! Argument shapes: every flag takes one value per occurrence (a list is one
//! comma-separated value), and the forms the documentation shows parse —
//! `naps ni --mean 12,2 --cov 1.2,0.3,0.8` once exited 2 because `--mean`
//! wanted two separate words. Errors name the flag and the value, exit 2.
#![allow(clippy::unwrap_used)]

use crate::excerpt_run;
use std::process::{Command, Output};

fn naps(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_naps")).args(args).output().expect("the naps binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A refusal: exit 2, every fragment on stderr, nothing on stdout, no panic.
fn refused(args: &[&str], fragments: &[&str]) {
    let o = naps(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "naps {}: {err}", args.join(" "));
    for f in fragments {
        assert!(err.contains(f), "naps {}: stderr lacks {f:?}: {err}", args.join(" "));
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(o.stdout.is_empty(), "{}", stdout(&o));
    assert!(err.len() < 1000, "a bounded message: {err}");
}

#[test]
fn every_flag_takes_one_value_per_occurrence() {
    // `num_args = 2` made `--mean` want two words and its usage read
    // `--mean <X,Y> <X,Y>`; a list is one value split at commas instead.
    let mut bad = Vec::new();
    for sub in naps_cli::command().get_subcommands() {
        for arg in sub.get_arguments().filter(|a| !a.is_positional()) {
            let Some(range) = arg.get_num_args() else { continue };
            if range.max_values() > 1 {
                bad.push(format!("naps {} --{}: {range:?} values", sub.get_name(), arg.get_id()));
            }
        }
    }
    assert!(bad.is_empty(), "flags that take several words:\n{}", bad.join("\n"));
}

#[test]
fn ni_takes_comma_separated_mean_and_covariance() {
    let o =
        naps(&["ni", "--mean", "12,2", "--cov", "1.2,0.3,0.8", "--half-angle", "11.25", "--method", "exact", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(json["mean"], serde_json::json!([12.0, 2.0]));
    assert_eq!(json["cov"], serde_json::json!([1.2, 0.3, 0.8]));
    let p = json["results"][0]["probability"].as_f64().unwrap();
    assert!((0.6..0.75).contains(&p), "P_f of the help's example: {p}");

    // Negative coordinates, with or without `=`, and spaces after commas.
    for args in [["--mean", "-3,2"], ["--mean=-3,2", "--json"], ["--mean", "-3, 2"]] {
        let mut all = vec!["ni", "--cov", "1,0,1", "--method", "exact"];
        all.extend(args);
        let o = naps(&all);
        assert!(o.status.success(), "naps {}: {}", all.join(" "), stderr(&o));
        assert!(stdout(&o).contains("-3"), "{}", stdout(&o));
    }
    let usage = stderr(&naps(&["ni"]));
    assert!(usage.contains("--mean <X,Y> --cov <SXX,SXY,SYY>"), "{usage}");
}

#[test]
fn ni_errors_name_the_flag_and_the_value() {
    refused(
        &["ni", "--mean", "12", "2", "--cov", "1,0,1"],
        &["'12'", "--mean <X,Y>", "expected 2 comma-separated numbers, found 1", "commas, not spaces"],
    );
    refused(&["ni", "--mean", "12,2", "--cov", "1,0"], &["'1,0'", "--cov", "expected 3", "found 2"]);
    refused(&["ni", "--mean", "12,x", "--cov", "1,0,1"], &["'12,x'", "--mean", "'x' is not a number"]);
    refused(&["ni", "--mean", "nan,1", "--cov", "1,0,1"], &["--mean", "'nan' must be finite"]);
    refused(&["ni", "--mean", "--cov", "1,0,1"], &["--mean", "'--cov' is not a number"]);
    refused(&["ni", "--mean", "1,2", "--cov", "1,5,1"], &["--cov 1,5,1", "not positive definite"]);
    refused(&["ni", "--mean", "1,2", "--cov", "1,0,1", "stray"], &["unexpected argument 'stray'", "--mean 12,2"]);
    refused(
        &["ni", "--mean", "1,2", "--cov", "1,0,1", "--visibility", "-0.5"],
        &["--visibility -0.5", "negative_info.prior_visibility = -0.5", "within [0, 1]"],
    );
    // The configuration's own rules, naming the flag, the value in the user's unit and the key.
    refused(
        &["ni", "--mean", "1,2", "--cov", "1,0,1", "--confirm", "0"],
        &["--confirm 0", "negative_info.grid_confirm_detections = 0", "must be >= 1"],
    );
    refused(
        &["ni", "--mean", "1,2", "--cov", "1,0,1", "--half-angle", "200"],
        &["--half-angle 200 (degrees)", "sensor.half_angle_deg = 200"],
    );
    refused(&["ni", "--mean", "1,2", "--cov", "1,0,1", "--range", "-1"], &["--range -1 (metres)", "sensor.range = -1"]);
    refused(
        &["ni", "--mean", "1,2", "--cov", "1,0,1", "--range", "1e308"],
        &["--range 1e308 (metres)", "sensor.range = 1e308"],
    );
    // A grid that cannot be held is a usage error with a bounded message.
    refused(
        &["ni", "--mean", "12,2", "--cov", "1e300,0,1e300", "--method", "grid"],
        &["--method grid", "--cov 1e300,0,1e300", "at most 4000000"],
    );
}

#[test]
fn lists_are_one_comma_separated_value_and_negative_numbers_are_named() {
    let o = naps(&["run", "--missions", "2", "--scorers", "pos,naps", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(json["series"].as_array().map(Vec::len), Some(2));
    refused(
        &["run", "--scorers", "pos,bogus"],
        &["'bogus'", "--scorers", "expected one of pos, naps, ums, nn, jcbb, pf, pf_naps"],
    );
    refused(&["run", "--missions", "-5"], &["'-5'", "--missions"]);
    refused(&["mission", "--seed", "-1"], &["'-1'", "--seed"]);
    refused(&["sweep", "f.toml", "--points", "1,a"], &["'a'", "--points"]);
    refused(&["sweep", "f.toml", "--shard", "3"], &["'3'", "--shard <K/N>"]);
}

/// A cheap, valid invocation of each subcommand with integer flags, to which
/// one flag at its maximum (or one past it) is added.
fn base_invocation(sub: &str) -> Option<Vec<&'static str>> {
    let data = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/mrclam/dataset6-excerpt");
    let sweep = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/figures/fig4-4.toml");
    let ablation = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/ablation.toml");
    Some(match sub {
        "run" => vec!["run", "--missions", "1", "--scorers", "pos"],
        "mission" => vec!["mission", "--scorer", "pos"],
        "ni" => vec!["ni", "--mean", "12,2", "--cov", "1,0,1"],
        "world" => vec!["world"],
        "sweep" => vec!["sweep", sweep, "--dry-run", "--missions", "1"],
        "regime lost" => vec!["regime", "lost", sweep, "--dry-run", "--missions", "1"],
        "ablate" => vec!["ablate", ablation, "--measure", "baseline", "--missions", "1", "--out", "abl"],
        "mrclam calibrate" => vec!["mrclam", "calibrate", "--data", data],
        "mrclam reliability" => vec!["mrclam", "reliability", "--data", data, "--robots", "2"],
        "mrclam run" => excerpt_run::short_run(data, &["--estimators", "dr"]),
        _ => return None,
    })
}

/// The largest value of an integer flag's type, and one past it, or `None` for a non-integer flag.
fn integer_bounds(arg: &clap::Arg) -> Option<(String, String)> {
    use std::any::TypeId;
    let t = arg.get_value_parser().type_id();
    let max: u128 = if t == TypeId::of::<u64>() || t == TypeId::of::<usize>() {
        u128::from(u64::MAX)
    } else if t == TypeId::of::<u32>() {
        u128::from(u32::MAX)
    } else {
        return None;
    };
    Some((max.to_string(), (max + 1).to_string()))
}

/// Runs `naps args` in `dir`, killed after `limit`; `None` if it had to be killed.
fn naps_within(args: &[&str], dir: &std::path::Path, limit: std::time::Duration) -> Option<Output> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_naps"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the naps binary starts");
    let started = std::time::Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return Some(child.wait_with_output().expect("output"));
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn every_integer_flag_at_its_maximum_and_one_past_it_ends_without_a_panic() {
    // `naps run --missions 1 --first 18446744073709551615` panicked (exit 101):
    // `--first + --missions` overflowed. Every integer flag of every command is
    // given its type's largest value, then one more: the command must end
    // (within a minute) with 0, 1 or 2 and never panic; one past the maximum
    // is a usage error naming the flag.
    let dir = std::env::temp_dir().join(format!("naps-int-flags-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // ablate.rs belongs to the ablation work (its --missions is bounded there).
    let skip_max = ["ablate --missions"];
    let mut cases = 0;
    let mut problems = Vec::new();
    let mut commands: Vec<(String, clap::Command)> = Vec::new();
    for sub in naps_cli::command().get_subcommands() {
        if sub.has_subcommands() {
            for inner in sub.get_subcommands() {
                commands.push((format!("{} {}", sub.get_name(), inner.get_name()), inner.clone()));
            }
        } else {
            commands.push((sub.get_name().to_string(), sub.clone()));
        }
    }
    for (name, sub) in &commands {
        for arg in sub.get_arguments().filter(|a| !a.is_positional()) {
            let Some((max, past)) = integer_bounds(arg) else { continue };
            let Some(base) = base_invocation(name) else {
                problems
                    .push(format!("naps {name}: integer flag --{} but no base invocation in this test", arg.get_id()));
                continue;
            };
            let flag = format!("--{}", arg.get_long().unwrap());
            for (value, must_refuse) in [(past.as_str(), true), (max.as_str(), false)] {
                if !must_refuse && skip_max.contains(&format!("{name} {flag}").as_str()) {
                    continue;
                }
                let mut args: Vec<&str> = base.clone();
                // A flag of the base invocation is replaced, not repeated.
                if let Some(i) = args.iter().position(|a| *a == flag) {
                    args.drain(i..i + 2);
                }
                args.extend([flag.as_str(), value]);
                cases += 1;
                let line = format!("naps {}", args.join(" "));
                let Some(o) = naps_within(&args, &dir, std::time::Duration::from_secs(60)) else {
                    problems.push(format!("{line}: still running after 60 s"));
                    continue;
                };
                let err = stderr(&o);
                let code = o.status.code();
                if err.contains("panicked") || !matches!(code, Some(0..=2)) {
                    problems.push(format!("{line}: exit {code:?}: {err}"));
                } else if must_refuse && (code != Some(2) || !err.contains(&flag)) {
                    problems.push(format!("{line}: expected exit 2 naming {flag}, got {code:?}: {err}"));
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(cases >= 20, "only {cases} cases");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn first_plus_missions_beyond_the_last_index_is_refused() {
    refused(&["run", "--missions", "1", "--first", "18446744073709551615"], &["--first", "--missions", "2^64 - 1"]);
    refused(&["run", "--missions", "2", "--first", "18446744073709551614"], &["--first = 18446744073709551614"]);
    refused(&["run", "--missions", "18446744073709551615"], &["--missions = 18446744073709551615", "<= 1000000000"]);
}
