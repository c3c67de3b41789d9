//! The committed quick datasets (`docs/figures/`) are what the code computes.
//!
//! 1. A slice of missions is flown again — the first 5 missions of point 0
//!    of Figure 4-5, both series — and compared byte for byte with the
//!    committed per-mission CSV, so any change to the numerics is noticed.
//! 2. Every committed summary CSV, plot and information file is recomputed
//!    from the committed per-mission CSV (no mission flown), so the
//!    committed set is consistent with the current sweep files and code.
#![allow(clippy::unwrap_used, clippy::panic)]

use naps_sweep::{Sweep, parse_missions_csv};
use std::path::{Path, PathBuf};

const REGENERATE: &str = "if the change is intended, regenerate the committed quick datasets with \
                          `cargo xtask reproduce --quick --out docs/figures` and commit them";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn committed(name: &str) -> String {
    let path = root().join("docs/figures").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}; {REGENERATE}", path.display()))
}

#[test]
fn a_slice_of_figure_4_5_is_reproduced_bit_for_bit() {
    let sweep = Sweep::from_file(&root().join("fixtures/figures/fig4-5.toml")).unwrap();
    let text = committed("fig4-5.missions.csv");
    let rows = sweep.run_point(0, &[0, 1, 2, 3, 4], &|_| {}).unwrap();
    assert_eq!(rows.len(), 10);
    for row in &rows {
        let key = format!("{},{},{},{},{},", row.point, row.x, row.series, row.record.scorer, row.record.mission);
        let expected = text
            .lines()
            .find(|l| l.starts_with(&key))
            .unwrap_or_else(|| panic!("docs/figures/fig4-5.missions.csv has no line '{key}…'; {REGENERATE}"));
        let got = row.csv_line().unwrap();
        assert!(
            got == expected,
            "mission {} of point 0 (plan standard), series {}, no longer gives the committed record:\n  committed: {expected}\n  now:       {got}\n\
             The numerics changed; {REGENERATE} (docs/REPRODUCIBILITY.md: a change of values is a breaking change).",
            row.record.mission,
            row.series
        );
    }
}

#[test]
fn committed_summaries_and_plots_follow_from_the_committed_missions() {
    let dir = root().join("fixtures/figures");
    let mut stems: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(Result::ok)
        .filter_map(|e| e.file_name().to_string_lossy().strip_suffix(".toml").map(str::to_string))
        .collect();
    stems.sort();
    assert!(stems.len() >= 7, "{stems:?}");
    for stem in stems {
        let sweep = Sweep::from_file(&dir.join(format!("{stem}.toml"))).unwrap();
        let rows = parse_missions_csv(&committed(&format!("{stem}.missions.csv")), &stem).unwrap();
        let out = sweep.outputs(sweep.quick_n, rows).unwrap_or_else(|e| {
            panic!("docs/figures/{stem}.missions.csv does not fit fixtures/figures/{stem}.toml: {e}; {REGENERATE}")
        });
        for (name, now) in [
            (format!("{stem}.csv"), &out.summary_csv),
            (format!("{stem}.svg"), &out.svg),
            (format!("{stem}.json"), &out.info_json),
        ] {
            assert!(
                committed(&name) == *now,
                "docs/figures/{name} is not what the current code makes of docs/figures/{stem}.missions.csv; {REGENERATE}"
            );
        }
        assert!(committed("manifest.json").contains(&format!("\"figure\": \"{stem}\"")), "manifest lacks {stem}");
    }
    assert!(committed("fig4-1.svg").starts_with("<svg "));
}
