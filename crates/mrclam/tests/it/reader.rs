//! The reader on the excerpt fixture and on constructed files.

use crate::support;

use naps_mrclam::read::{parse_barcodes, parse_groundtruth, parse_landmarks, parse_measurements, parse_odometry};
use naps_mrclam::{Dataset, MrclamError, Subject};
use support::{BARCODES, LANDMARKS, excerpt, scratch};

#[test]
fn excerpt_counts_times_and_robots() {
    let d = Dataset::from_dir(excerpt()).unwrap();
    assert_eq!(d.name, "dataset6-excerpt");
    assert_eq!(d.robots.iter().map(|r| r.id).collect::<Vec<_>>(), [1, 2], "robots discovered from the file names");
    assert_eq!(d.landmarks.len(), 15);
    assert_eq!(d.barcodes.len(), 20);
    // (ground truth, odometry, measurements) records; first and last times (fixture README).
    for (id, counts, first, last) in [
        (
            1,
            [3139, 3617, 260],
            [1248444835.103, 1248444835.108, 1248444835.281],
            [1248444885.102, 1248444885.098, 1248444884.892],
        ),
        (
            2,
            [3296, 3840, 393],
            [1248444835.103, 1248444835.104, 1248444835.141],
            [1248444885.102, 1248444885.098, 1248444883.689],
        ),
    ] {
        let r = d.robot(id).unwrap();
        let gt = r.groundtruth.samples();
        assert_eq!([gt.len(), r.odometry.len(), r.measurements.len()], counts, "robot {id}");
        assert_eq!([r.reports[0].records, r.reports[1].records, r.reports[2].records], counts);
        assert!(r.reports.iter().all(|f| f.comment_lines == 4 && f.out_of_order == 0 && f.dropped == 0));
        assert_eq!(r.groundtruth.span().unwrap(), (first[0], last[0]));
        assert_eq!([r.odometry[0].time, r.measurements[0].time], [first[1], first[2]]);
        assert_eq!([r.odometry.last().unwrap().time, r.measurements.last().unwrap().time], [last[1], last[2]]);
    }
    // Measurements share stamps within a frame: 150 and 208 repeats (kept).
    assert_eq!(d.robot(1).unwrap().reports[2].repeated_times, 150);
    assert_eq!(d.robot(2).unwrap().reports[2].repeated_times, 208);
    let first = d.robot(1).unwrap().measurements[0];
    assert_eq!((first.barcode, first.range, first.bearing), (36, 6.498, -0.128));
}

#[test]
fn barcodes_are_not_subjects() {
    let d = Dataset::from_dir(excerpt()).unwrap();
    assert_eq!(d.barcodes.subject_of(14), Some(2));
    assert_eq!(d.barcodes.barcode_of(14), Some(61));
    assert_eq!(d.subject_of(14), Subject::Robot(2), "barcode 14 is robot 2");
    assert_eq!(d.subject_of(61), Subject::Landmark(14), "subject 14 (barcode 61) is a tube");
    assert_eq!(d.subject_of(5), Subject::Robot(1), "barcode 5 is robot 1, not subject 5");
    assert_eq!(d.subject_of(23), Subject::Robot(5), "robot 5 has no files here and is still a robot");
    assert_eq!(d.subject_of(43), Subject::Unknown { barcode: 43 });
    let l6 = d.landmark(6).unwrap();
    assert_eq!((l6.x, l6.y), (0.58831396, -4.28264845));
}

#[test]
fn repeated_and_out_of_order_times() {
    let (odo, rep) = parse_odometry("3.0 0.1 0.0\n1.0 0.2 0.0\n2.0 0.3 0.0\n2.0 0.4 0.5\n", "o").unwrap();
    assert_eq!(odo.iter().map(|o| (o.time, o.v)).collect::<Vec<_>>(), [(1.0, 0.2), (2.0, 0.4), (3.0, 0.1)]);
    assert_eq!(
        (rep.out_of_order, rep.repeated_times, rep.dropped, rep.records),
        (1, 1, 1, 3),
        "odometry keeps the last"
    );
    let (gt, rep) = parse_groundtruth("1.0 0 0 0\n1.0 5 5 0\n2.0 1 1 1\n", "g").unwrap();
    assert_eq!(gt.iter().map(|g| g.pose.x).collect::<Vec<_>>(), [0.0, 1.0], "ground truth keeps the first");
    assert_eq!((rep.repeated_times, rep.dropped), (1, 1));
    let (m, rep) = parse_measurements("2.0 63 1.0 0.1\n1.0 81 2.0 0.2\n1.0 5 3.0 0.3\n", "m").unwrap();
    assert_eq!(m.iter().map(|r| r.barcode).collect::<Vec<_>>(), [81, 5, 63], "stable: file order within a time");
    assert_eq!((rep.out_of_order, rep.repeated_times, rep.dropped), (1, 1, 0));
}

#[test]
fn malformed_tables_are_named() {
    let e = parse_barcodes("# h\n1 5\n2 5\n", "Barcodes.dat").unwrap_err();
    assert_eq!(e, MrclamError::Duplicate { file: "Barcodes.dat".into(), line: 3, first: 2, what: "barcode", key: 5 });
    let e = parse_landmarks("6 1.0 2.0 0.1\n", "L.dat").unwrap_err();
    assert!(e.to_string().starts_with("L.dat:1: line: 4 fields, expected 5"), "{e}");
    let e = parse_measurements("# a\n\n1.0 14 -2.0 0.1\n", "Robot1_Measurement.dat").unwrap_err();
    assert!(matches!(&e, MrclamError::Parse { line: 3, field: "range", .. }), "{e}");
    let e = parse_odometry("1.0 nan 0.0\n", "o").unwrap_err();
    assert!(matches!(&e, MrclamError::Parse { line: 1, field: "forward_velocity", .. }), "{e}");
    let e = parse_measurements("1.0 14.0 2.0 0.1\n", "m").unwrap_err();
    assert!(e.to_string().contains("barcode: \"14.0\" is not a non-negative integer"), "{e}");
}

#[test]
fn missing_files_are_errors_not_panics() {
    let dir = scratch("missing", &[("Barcodes.dat", BARCODES), ("Landmark_Groundtruth.dat", LANDMARKS)]);
    let e = Dataset::from_dir(&dir).unwrap_err();
    assert!(matches!(&e, MrclamError::Missing { .. }) && e.to_string().contains("no Robot{i}_*.dat"), "{e}");
    let dir = scratch(
        "half-robot",
        &[("Barcodes.dat", BARCODES), ("Landmark_Groundtruth.dat", LANDMARKS), ("Robot3_Groundtruth.dat", "1 0 0 0\n")],
    );
    let e = Dataset::from_dir(&dir).unwrap_err();
    assert!(e.to_string().contains("Robot3_Odometry.dat"), "{e}");
    // A directory that is not there is named itself, not by its first file.
    let e = Dataset::from_dir(dir.join("nowhere")).unwrap_err();
    assert!(
        matches!(&e, MrclamError::Missing { .. }) && e.to_string().contains("nowhere: missing (the dataset directory"),
        "{e}"
    );
}
