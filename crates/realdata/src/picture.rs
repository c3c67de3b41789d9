//! One run as a picture: the true path, the estimator's ML path, the
//! known-association path, the tubes, and every detection drawn from the
//! true pose, coloured by what the estimator's final ML history made of it.

use super::fly::{Assigned, Flown};
use super::score::RunData;
use super::setup::{Draw, Truth};
use naps_geometry::Pose2;
use naps_plot::svg::{Canvas, LegendEntry, Margins, Marker, Style};

/// What a detection was to the estimator.
fn colour(a: Assigned, t: Truth, draw: &Draw) -> Option<&'static str> {
    match (a, t) {
        (Assigned::Removed, _) | (_, Truth::NoTruth | Truth::Unreliable(_)) => None,
        (Assigned::Map(f), Truth::Tube(k)) if draw.map_tubes[f] == Some(k) => Some("#1a9850"),
        (Assigned::Map(_), Truth::Tube(_)) => Some("#d73027"),
        (Assigned::Map(_), _) => Some("#f46d43"),
        (_, Truth::Robot | Truth::Unknown) => Some("#bbbbbb"),
        (_, Truth::Tube(_)) => Some("#4575b4"),
    }
}

/// The SVG of one run: `flown` (named `name`) and `known` on the run's segment.
pub fn run_svg(run: &RunData<'_>, flown: &Flown, name: &str, known: Option<&Flown>) -> String {
    let RunData { dataset, field, input, truth, segment, draw, max_gap, .. } = *run;
    let frames = segment.frames(input);
    let log = dataset.robot(input.robot);
    let gt: Vec<Option<Pose2>> =
        frames.iter().map(|f| log.and_then(|l| l.groundtruth.pose_at(f.time, max_gap))).collect();
    let mut xs: Vec<f64> = field.positions.iter().map(|p| p[0]).collect();
    let mut ys: Vec<f64> = field.positions.iter().map(|p| p[1]).collect();
    for p in gt.iter().flatten().chain(flown.poses.iter().flatten()) {
        xs.push(p.x);
        ys.push(p.y);
    }
    let lo_hi = |v: &[f64]| v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
    let ((x0, x1), (y0, y1)) = (lo_hi(&xs), lo_hi(&ys));
    let mut c = Canvas::new_equal_aspect(900.0, 640.0, Margins::default(), (x0 - 0.5, x1 + 0.5), (y0 - 0.5, y1 + 0.5));
    c.axes("x (m)", "y (m)");
    c.title(&format!(
        "robot {}, segment {} (t = {:.0}–{:.0} s of the log): {name} against the truth",
        segment.robot,
        segment.index,
        input.frames[segment.start_frame].time - input.start_time,
        frames.last().map_or(0.0, |f| f.time - input.start_time)
    ));
    // Detections first, so the paths lie on top.
    c.begin_group("detections");
    for ((frame, pose), (a, t)) in
        frames.iter().zip(&gt).zip(flown.final_.iter().zip(&truth[segment.start_frame + 1..]))
    {
        let Some(pose) = pose else { continue };
        for ((d, a), t) in frame.detections.iter().zip(a).zip(t) {
            let Some(col) = colour(*a, *t, draw) else { continue };
            let b = pose.theta + d.bearing;
            let p = (pose.x + d.range * b.cos(), pose.y + d.range * b.sin());
            c.circle(p, 1.6, &Style::fill(col));
        }
    }
    c.end_group();
    let path = |poses: &[Option<Pose2>]| poses.iter().flatten().map(|p| (p.x, p.y)).collect::<Vec<_>>();
    c.polyline(&path(&gt), &Style::stroke("#000000", 2.0));
    if let Some(k) = known {
        c.polyline(&path(&k.poses), &Style::stroke("#7b3294", 1.5).dashed("6 4"));
    }
    c.polyline(&path(&flown.poses), &Style::stroke("#e08214", 1.5));
    for p in &field.positions {
        c.marker((p[0], p[1]), Marker::Square, 7.0, &Style::fill("#000000"));
    }
    for g in &draw.map {
        c.marker((g.mean[0], g.mean[1]), Marker::Ring, 9.0, &Style::stroke("#666666", 1.0));
    }
    let entry = |label: &str, marker: Option<Marker>, style: Style| LegendEntry { label: label.into(), marker, style };
    // Top right: the room's tubes lie along the left and the bottom of the view.
    c.legend(
        (606.0, 60.0),
        &[
            entry("truth (Vicon)", None, Style::stroke("#000000", 2.0)),
            entry(&format!("{name}, ML"), None, Style::stroke("#e08214", 1.5)),
            entry("known association (barcodes)", None, Style::stroke("#7b3294", 1.5).dashed("6 4")),
            entry("tube (surveyed) / a-priori map", Some(Marker::Square), Style::fill("#000000")),
            entry("matched to the right tube", Some(Marker::Dot), Style::fill("#1a9850")),
            entry("matched to a wrong tube", Some(Marker::Dot), Style::fill("#d73027")),
            entry("robot (clutter) matched to a tube", Some(Marker::Dot), Style::fill("#f46d43")),
            entry("tube detection left unmatched", Some(Marker::Dot), Style::fill("#4575b4")),
            entry("clutter left unmatched", Some(Marker::Dot), Style::fill("#bbbbbb")),
        ],
    );
    c.finish()
}
