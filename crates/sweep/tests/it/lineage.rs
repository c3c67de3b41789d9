//! `Sweep::diagnose_point` (why the last consistent hypothesis died) flies the missions
//! `Sweep::run_point` flies: the same records, so the same failure taxonomy, whatever the
//! threads; and its rules sum to the taxonomy's class (i).

use naps_sweep::Sweep;
use naps_sweep::regime::lineage::{lineage_csv, lost_missions_csv};
use naps_sweep::regime::taxonomy;
use std::path::Path;

fn pareto() -> Sweep {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    Sweep::from_file(&root.join("fixtures/sweeps/pareto-hypotheses.toml")).unwrap()
}

#[test]
fn the_diagnosis_flies_the_sweeps_missions_and_splits_class_i() {
    let sweep = pareto();
    // Point 0 is H = 10, where about a quarter of the missions lose every consistent
    // hypothesis (docs/REGIME.md: 539 of 2000 for POS), so 12 missions exercise the split.
    let missions: Vec<u64> = (0..12).collect();
    let plain = sweep.run_point(0, &missions, &|_| {}).unwrap();
    let in_pool = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| sweep.diagnose_point(0, &missions, &|_| {}).unwrap())
    };
    let one = in_pool(1);
    assert_eq!(one, in_pool(2), "the diagnosis depends on the thread count");
    let rows: Vec<_> = one.iter().map(|r| r.row.clone()).collect();
    assert_eq!(rows, plain, "the diagnosis must fly the sweep's own missions");

    // Its table starts with the taxonomy's columns and values, line for line.
    let table = lineage_csv(&one);
    let why = taxonomy(&plain);
    assert_eq!(table.lines().count(), why.lines().count());
    for (a, b) in table.lines().zip(why.lines()) {
        assert!(a.starts_with(&format!("{b},")), "{a}\nshould start with\n{b}");
    }
    // The rules of class (i) sum to it, and a death is diagnosed for every class-(i) mission.
    let mut class_i = 0;
    for line in table.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let no_consistent: u64 = f[6].parse().unwrap();
        let by: u64 = f[9..16].iter().map(|v| v.parse::<u64>().unwrap()).sum();
        assert_eq!(by, no_consistent, "{line}");
        class_i += no_consistent;
    }
    assert!(class_i >= 1, "no mission of point 0 lost its consistent lineage: the split is untested");
    let lost = lost_missions_csv(&one);
    let failed_lost = lost.lines().skip(1).filter(|l| l.split(',').nth(5) == Some("false")).count() as u64;
    assert_eq!(failed_lost, class_i, "{lost}");
}
