//! Argument shapes: every flag takes one value per occurrence (a list is one
//! comma-separated value), and the forms the documentation shows parse —
//! `naps ni --mean 12,2 --cov 1.2,0.3,0.8` once exited 2 because `--mean`
//! wanted two separate words. Errors name the flag and the value, exit 2.
#![allow(clippy::unwrap_used)]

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
    let o = naps(&["ni", "--mean", "12,2", "--cov", "1.2,0.3,0.8", "--method", "exact", "--json"]);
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
    refused(&["ni", "--mean", "1,2", "--cov", "1,0,1", "--visibility", "-0.5"], &["--visibility = -0.5"]);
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
