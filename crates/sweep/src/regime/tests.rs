//! The regime module against hand-computed values on hand-built records.
#![allow(clippy::unwrap_used, clippy::panic)]

use super::draw::heatmap_svg;
use super::front::{Cost, equal_cost, front, parse_costs};
use super::map::{MapSpec, cells, cells_csv};
use super::{Outcome, taxonomy};
use crate::{MISSION_COLUMNS, MissionRow, parse_missions_csv};

/// One per-mission CSV line: point, x, series, scorer, mission, success and consistent rank
/// (`""` = none) set; every other column a plausible constant.
fn line(point: usize, x: &str, series: &str, scorer: &str, mission: u64, success: bool, consistent: &str) -> String {
    format!(
        "{point},{x},{series},{scorer},{mission},{},1.0,59,15,arrived,30,30,0,,{consistent},59,110.0,58,0,6288,1,0,402,0,0,0,3013,0,2009,0,35,24,44,22",
        u8::from(success)
    )
}

fn records(lines: &[String]) -> Vec<MissionRow> {
    let mut text = MISSION_COLUMNS.join(",");
    text.push('\n');
    for l in lines {
        text.push_str(l);
        text.push('\n');
    }
    parse_missions_csv(&text, "test").unwrap()
}

/// A row of two points; at each, NAPS and POS succeed as the patterns say (mission i: char i).
fn two_point_row(naps: [&str; 2], pos: [&str; 2]) -> Vec<MissionRow> {
    let mut lines = Vec::new();
    for (p, x) in ["0.5", "1"].iter().enumerate() {
        for (series, scorer, pattern) in [("POS", "pos", pos[p]), ("NAPS", "naps", naps[p])] {
            for (m, c) in pattern.chars().enumerate() {
                lines.push(line(p, x, series, scorer, m as u64, c == '1', "0"));
            }
        }
    }
    records(&lines)
}

#[test]
fn a_cell_is_the_paired_difference_of_its_missions() {
    // Point 0: NAPS wins missions 0, 1, 2 alone (b = 3), POS wins mission 9 alone (c = 1), both
    // win 3, 4 over n = 10: d = (3 − 1)/10 = 0.2, SE = √(b + c − (b − c)²/n)/n = √3.6/10.
    let row = two_point_row(["1111100000", "1111111111"], ["0001100001", "1111111111"]);
    let cs = cells(&[("v = 1".into(), row)], "POS", "NAPS").unwrap();
    assert_eq!(cs.len(), 2);
    let c = &cs[0];
    assert_eq!((c.paired.only_a, c.paired.only_b, c.paired.both, c.paired.n()), (3, 1, 2, 10));
    let se = 3.6f64.sqrt() / 10.0;
    let (d, lo, hi) = c.difference_points();
    assert!((d - 20.0).abs() < 1e-12);
    assert!((lo - 100.0 * (0.2 - 1.959_963_984_540_054 * se)).abs() < 1e-9);
    assert!((hi - 100.0 * (0.2 + 1.959_963_984_540_054 * se)).abs() < 1e-9);
    assert!(!c.significant(), "0.2 ± 1.96·0.19 straddles 0");
    assert_eq!(cs[1].paired.difference(), 0.0);
    let csv = cells_csv(&cs);
    let first = csv.lines().nth(1).unwrap();
    assert!(first.starts_with("0,v = 1,0,0.5,10,0.300000,0.500000,0.200000,"), "{first}");
    assert!(first.ends_with(",3,1,false"), "{first}");
}

#[test]
fn cells_refuse_unpaired_series_and_mismatched_columns() {
    let mut lines: Vec<String> = (0..4).map(|m| line(0, "1", "POS", "pos", m, true, "0")).collect();
    lines.extend((1..5).map(|m| line(0, "1", "NAPS", "naps", m, true, "0")));
    let e = cells(&[("r".into(), records(&lines))], "POS", "NAPS").unwrap_err().to_string();
    assert!(e.contains("row 'r'") && e.contains("different missions"), "{e}");
    let a = two_point_row(["11", "11"], ["11", "11"]);
    let b: Vec<MissionRow> = a.iter().filter(|r| r.point == 0).cloned().collect();
    let e = cells(&[("a".into(), a), ("b".into(), b)], "POS", "NAPS").unwrap_err().to_string();
    assert!(e.contains("row 'b'") && e.contains("[0.5]"), "{e}");
}

#[test]
fn the_heat_map_outlines_significant_cells_and_marks_large_gains() {
    // 100 missions: NAPS alone wins 20 (d = +20 points, SE = √(20 − 4)/100 = 0.04: significant,
    // ≥ +5: thick and ▲); at the other point nothing differs.
    let naps: String = "1".repeat(20) + &"0".repeat(80);
    let row = two_point_row([&naps, &naps], ["0".repeat(100).as_str(), &naps]);
    let cs = cells(&[("0.9".into(), row)], "POS", "NAPS").unwrap();
    let spec = MapSpec::from_toml_str(
        "title = \"t\"\nx_label = \"x\"\ny_label = \"y\"\nreference = \"POS\"\nseries = \"NAPS\"\n[[row]]\nlabel = \"0.9\"\nmissions = \"m.csv\"\n",
        "m.toml",
    )
    .unwrap();
    let svg = heatmap_svg(&spec, &cs);
    assert_eq!(svg.matches("stroke-width=\"3.50\"").count(), 1, "one thick outline");
    assert_eq!(svg.matches("stroke-width=\"1.50\"").count(), 0, "the n.s. cell is not outlined");
    assert!(svg.contains("+20.0 ▲"), "the large gain is marked");
    assert!(svg.contains(">+0.0<"), "the null cell shows its zero");
}

#[test]
fn a_map_file_names_what_is_wrong() {
    let e = MapSpec::from_toml_str("title = \"t\"\nx_label = \"x\"\ny_label = \"y\"\nreference = \"A\"\nseries = \"A\"\n[[row]]\nlabel = \"1\"\nmissions = \"m\"\n", "f.toml")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("f.toml: series = 'A'"), "{e}");
    let e = MapSpec::from_toml_str(
        "title = \"t\"\nx_label = \"x\"\ny_label = \"y\"\nreference = \"A\"\nseries = \"B\"\nrow = []\n",
        "f.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("at least one [[row]]"), "{e}");
}

#[test]
fn equal_cost_interpolates_the_other_series_mission_by_mission() {
    // NAPS at H = 10 costs 15; POS at H = 10 and 20 cost 10 and 20: w = (20 − 15)/(20 − 10) = ½.
    // Missions (naps, pos10, pos20): (1,0,0) → 1, (1,1,0) → ½, (0,1,1) → −1, (1,1,1) → 0.
    // Mean X = ½/4 = 0.125; sd² = Σ(X − 0.125)²/3 = (0.765625 + 0.140625 + 1.265625 + 0.015625)/3.
    let mut lines = Vec::new();
    let pattern = [("NAPS", "naps", 0, "10", "1101"), ("POS", "pos", 0, "10", "0111"), ("POS", "pos", 1, "20", "0011")];
    for (series, scorer, point, x, p) in pattern {
        for (m, c) in p.chars().enumerate() {
            lines.push(line(point, x, series, scorer, m as u64, c == '1', "0"));
        }
    }
    // NAPS at H = 20 costs 40, beyond POS's range: no comparison.
    for m in 0..4 {
        lines.push(line(1, "20", "NAPS", "naps", m, true, "0"));
    }
    let rows = records(&lines);
    let cost = |s: &str, x: &str, c: f64| Cost { scorer: s.into(), x: x.into(), per_mission: c };
    let costs = [cost("naps", "10", 15.0), cost("pos", "10", 10.0), cost("pos", "20", 20.0), cost("naps", "20", 40.0)];
    let f = front(&rows, &costs, "t").unwrap();
    let pairs = equal_cost(&f, "t").unwrap();
    let naps10 = pairs.iter().find(|e| f[e.a].series == "NAPS" && f[e.a].x == "10").unwrap();
    assert!((naps10.weight - 0.5).abs() < 1e-15);
    assert!((naps10.difference - 0.125).abs() < 1e-15);
    let sd2 = (0.765_625 + 0.140_625 + 1.265_625 + 0.015_625) / 3.0;
    assert!((naps10.standard_error - (sd2 / 4.0f64).sqrt()).abs() < 1e-15);
    assert!(!pairs.iter().any(|e| f[e.a].series == "NAPS" && f[e.a].x == "20"), "no extrapolation");
    // A POS point exactly at a NAPS cost would pair with weight 1; POS at 10 and 20 lie below
    // and at the ends of NAPS's range [15, 40]: POS 20 (cost 20) compares with NAPS 10/20.
    let pos20 = pairs.iter().find(|e| f[e.a].series == "POS" && f[e.a].x == "20").unwrap();
    assert!((pos20.weight - 0.8).abs() < 1e-12, "w = (40 − 20)/(40 − 15)");
    let e = front(&rows, &costs[..3], "t").unwrap_err().to_string();
    assert!(e.contains("no cost for scorer 'naps' at x = 20"), "{e}");
}

#[test]
fn costs_are_the_median_of_their_repetitions_and_bad_values_name_their_line() {
    let text = "scorer,max_hypotheses,repetition,ms_per_mission\npos,10,1,3\npos,10,2,1\npos,10,3,2\nnaps,10,1,4\nnaps,10,2,6\n";
    let c = parse_costs(text, "c.csv", "max_hypotheses", "ms_per_mission").unwrap();
    assert_eq!(c.len(), 2);
    assert_eq!((c[0].scorer.as_str(), c[0].x.as_str(), c[0].per_mission), ("pos", "10", 2.0));
    assert_eq!(c[1].per_mission, 5.0);
    let e =
        parse_costs("scorer,max_hypotheses,ms_per_mission\npos,10,x\n", "c.csv", "max_hypotheses", "ms_per_mission")
            .unwrap_err()
            .to_string();
    assert!(e.starts_with("c.csv:2: ms_per_mission = 'x'"), "{e}");
    let e = parse_costs("scorer,h\n", "c.csv", "max_hypotheses", "ms").unwrap_err().to_string();
    assert!(e.contains("no column 'max_hypotheses'"), "{e}");
}

#[test]
fn every_failure_has_exactly_one_cause() {
    let rows = records(&[
        line(0, "b", "POS", "pos", 0, true, ""),
        line(0, "b", "POS", "pos", 1, false, ""),
        line(0, "b", "POS", "pos", 2, false, "3"),
        line(0, "b", "POS", "pos", 3, false, "0"),
        line(0, "b", "POS", "pos", 4, false, "0"),
    ]);
    let got: Vec<Outcome> = rows.iter().map(Outcome::of).collect();
    assert_eq!(
        got,
        [Outcome::Success, Outcome::NoConsistent, Outcome::ConsistentNotMl, Outcome::SeekMissed, Outcome::SeekMissed]
    );
    let t = taxonomy(&rows);
    assert_eq!(t.lines().nth(1).unwrap(), "0,b,POS,pos,5,1,1,1,2");
}
