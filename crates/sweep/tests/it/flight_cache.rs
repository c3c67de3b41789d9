//! The flight cache (`sweep/flights.rs`): a reproduction-like run of
//! sweeps that share points gives the same bytes with and without it, and
//! the shared flights are in fact reused.
#![allow(clippy::unwrap_used, clippy::panic)]

use naps_sweep::{CacheUse, FlightCache, MissionRow, Shard, Sweep, SweepOutputs, parse_missions_csv};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// A cheap sweep of the visibility (0.5, 0.9) on a 2 × 3 field, POS and NAPS.
const VISIBILITY: &str = r#"
figure = "Test A"
title = "visibility (n={n})"
x_label = "v"
seed = 7
n = 5
quick_n = 2
error_bars = 2.0
reference = "POS"

[sweep]
paths = ["world.visibility"]
values = [0.5, 0.9]

[base]
world.rows = 2
world.cols = 3
estimator.max_hypotheses = 6

[[series]]
name = "POS"
scorer = "pos"

[[series]]
name = "NAPS"
scorer = "naps"
"#;

/// Another sweep whose first point is the visibility sweep's second (the
/// same configuration: visibility 0.9, cap 6), with more missions: its
/// first five missions of both series are the other sweep's.
const CAP: &str = r#"
figure = "Test B"
title = "cap (n={n})"
x_label = "H"
seed = 7
n = 7
quick_n = 2
error_bars = 1.0
reference = "POS"

[sweep]
paths = ["estimator.max_hypotheses"]
values = [6, 4]

[base]
world.rows = 2
world.cols = 3
world.visibility = 0.9

[[series]]
name = "POS"
scorer = "pos"

[[series]]
name = "NAPS"
scorer = "naps"
"#;

fn sweeps() -> Vec<Sweep> {
    vec![
        Sweep::from_toml_str(VISIBILITY, "vis", "vis.toml").unwrap(),
        Sweep::from_toml_str(CAP, "cap", "cap.toml").unwrap(),
    ]
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("naps-flight-cache-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// One sweep as `naps sweep` runs it: point by point, each point's rows
/// through its checkpoint text and back, then the outputs.
fn run_like_the_cli(s: &Sweep, cache: Option<&FlightCache>) -> (SweepOutputs, CacheUse) {
    let missions = Shard::WHOLE.missions(s.n);
    let mut rows: Vec<MissionRow> = Vec::new();
    let mut total = CacheUse::default();
    for point in 0..s.points.len() {
        let (flown, used) = s.run_point_cached(point, &missions, &|_| {}, &AtomicBool::new(false), cache).unwrap();
        let text = s.point_file(point, s.n, Shard::WHOLE, &flown).unwrap();
        rows.extend(parse_missions_csv(&text, "checkpoint").unwrap());
        total.flown += used.flown;
        total.reused += used.reused;
    }
    (s.outputs(s.n, rows).unwrap(), total)
}

fn assert_same_bytes(a: &SweepOutputs, b: &SweepOutputs, what: &str) {
    assert_eq!(a.summary_csv, b.summary_csv, "{what}: summary CSV");
    assert_eq!(a.missions_csv, b.missions_csv, "{what}: missions CSV");
    assert_eq!(a.svg, b.svg, "{what}: SVG");
    assert_eq!(a.info_json, b.info_json, "{what}: information JSON");
}

#[test]
fn a_cached_reproduction_writes_the_uncached_bytes_and_flies_shared_points_once() {
    let dir = scratch("repro");
    let cache = FlightCache::new(&dir).unwrap();
    let sweeps = sweeps();
    // The two sweeps do share a point configuration.
    assert_eq!(sweeps[0].points[1].config.fingerprint(), sweeps[1].points[0].config.fingerprint());
    for (k, s) in sweeps.iter().enumerate() {
        // Uncached: the plain in-memory run, no checkpoint round trip.
        let plain = s.outputs(s.n, s.run(s.n, Shard::WHOLE, &|_| {}).unwrap()).unwrap();
        let (cached, used) = run_like_the_cli(s, Some(&cache));
        assert_same_bytes(&plain, &cached, &s.name);
        let flights = s.flights(s.points.len(), s.n, Shard::WHOLE);
        assert_eq!(used.flown + used.reused, flights, "{}", s.name);
        // The first sweep finds nothing; the second reuses the shared
        // point's first five missions of both series (2 × 5) and flies the rest.
        let expected_reuse = if k == 0 { 0 } else { 2 * 5 };
        assert_eq!(used.reused, expected_reuse, "{}", s.name);
    }
    // Everything is in the cache now: a second pass flies nothing, same bytes.
    for s in &sweeps {
        let plain = s.outputs(s.n, s.run(s.n, Shard::WHOLE, &|_| {}).unwrap()).unwrap();
        let (again, used) = run_like_the_cli(s, Some(&cache));
        assert_eq!(used.flown, 0, "{}", s.name);
        assert_same_bytes(&plain, &again, &s.name);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unreadable_cache_file_is_flown_again_with_the_same_bytes() {
    let dir = scratch("broken");
    let cache = FlightCache::new(&dir).unwrap();
    let s = &sweeps()[0];
    let (first, _) = run_like_the_cli(s, Some(&cache));
    let files: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(files.len(), s.points.len() * s.series.len(), "one file per point configuration and series");
    // Spoil one file's header, truncate another.
    std::fs::write(&files[0], "# naps-flights/1 world=0 series=0 scorer=pos seed=7\n").unwrap();
    let text = std::fs::read_to_string(&files[1]).unwrap();
    std::fs::write(&files[1], &text[..text.len() / 2]).unwrap();
    let (second, used) = run_like_the_cli(s, Some(&cache));
    assert_same_bytes(&first, &second, "after spoiling the cache");
    assert!(used.flown >= s.n, "the spoiled keys were flown again: {used:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_cache_file_cut_at_any_byte_is_not_used() {
    let dir = scratch("cut");
    let cache = FlightCache::new(&dir).unwrap();
    let s = &sweeps()[0];
    let (first, _) = run_like_the_cli(s, Some(&cache));
    let path = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).min().unwrap();
    let whole = std::fs::read_to_string(&path).unwrap();
    // Cut anywhere (the seal line's own newline aside), or with the last
    // field one digit shorter — it would parse as another number — under
    // the old seal: the seal refuses it.
    let seal_at = whole.rfind("\n# end").unwrap();
    let edited = format!("{}{}", &whole[..seal_at - 1], &whole[seal_at..]);
    let cuts = [whole.len() - 2, seal_at + 1, seal_at - 1, whole.len() / 2, 10];
    for (cut, text) in cuts.iter().map(|&c| (c, whole[..c].to_string())).chain([(0, edited)]) {
        std::fs::write(&path, &text).unwrap();
        let (again, used) = run_like_the_cli(s, Some(&cache));
        assert!(used.flown >= s.n, "cut at {cut}: {used:?}");
        assert_same_bytes(&first, &again, &format!("cut at {cut}"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
