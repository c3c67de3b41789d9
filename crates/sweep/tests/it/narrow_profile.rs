//! The former model is one profile away: flying Figure 4-5's first missions
//! under `fixtures/profiles/narrow-11.25.toml` gives, bit for bit, the
//! records the project published before the fidelity revision
//! (`fixtures/regressions/narrow-profile-fig4-5.csv`, the committed quick
//! dataset of e4917dc). This pins that every new option at its former
//! setting — one sweep, D = ½·d², one odometry Q per step, ±11.25° — is the
//! old code path: the swept footprint with k = 1, the sensor mount at the
//! robot, the NI trait, the stepwise flight.
#![allow(clippy::unwrap_used, clippy::panic)]

use naps_experiment::tree_config::Prepared;
use naps_hypotheses::Scorer;
use naps_scenario::{Config, MissionSeed, sample_world};
use naps_sweep::MissionRow;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn the_narrow_profile_flies_the_former_records_bit_for_bit() {
    let config = Config::from_file(&root().join("fixtures/profiles/narrow-11.25.toml")).unwrap();
    let prep = Prepared::new(config).unwrap();
    let text = std::fs::read_to_string(root().join("fixtures/regressions/narrow-profile-fig4-5.csv")).unwrap();
    let expected: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).skip(1).collect();
    assert_eq!(expected.len(), 10);
    let mut checked = 0;
    for (series, scorer) in [("POS", Scorer::Pos), ("NAPS", Scorer::Naps)] {
        for mission in 0..5 {
            let seed = MissionSeed { master: 1, mission };
            let world = sample_world(&prep.config, &seed);
            let (record, _) = naps_experiment::mission::fly(&prep, &world, &seed, scorer, false).unwrap();
            let row = MissionRow { point: 0, x: "standard".into(), series: series.into(), record };
            let line = row.csv_line().unwrap();
            // The former format had the first 30 columns; the survey/seek counts came later.
            let got: Vec<&str> = line.split(',').take(30).collect();
            let key = format!("0,standard,{series},{},{mission},", scorer.name());
            let want = expected.iter().find(|l| l.starts_with(&key)).unwrap();
            assert_eq!(got.join(","), *want, "{series} mission {mission}");
            checked += 1;
        }
    }
    assert_eq!(checked, 10);
}
