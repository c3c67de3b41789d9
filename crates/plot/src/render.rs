//! Pictures of worlds: Figure 4-1 of the thesis ("typical a priori
//! simulation setup") for any sampled [`World`].

use crate::svg::{Anchor, Canvas, LegendEntry, Margins, Marker, Style};
use naps_experiment::mission::Trace;
use naps_geometry::{Gaussian2, Vec2, chi2_quantile};
use naps_scenario::{Config, World, survey_corners};

/// Colour of the true features.
pub const TRUE_COLOR: &str = "#d62728";
/// Colour of the a-priori means and their ellipses.
pub const PRIOR_COLOR: &str = "#1f77b4";
/// Colour of the planned survey.
pub const PATH_COLOR: &str = "#2ca02c";
/// Colour of the start marks.
pub const START_COLOR: &str = "#ff7f0e";

/// `χ²₂(0.95) = −2 ln 0.05`, the squared radius of a 95 % ellipse (the closed
/// form, used should the quantile function fail).
const K95_CLOSED_FORM: f64 = 5.991_464_547_107_979;

/// An 800 × 800 equal-aspect canvas whose data box holds every finite point
/// of `pts` with a 4 % margin, with its axes drawn and room for a legend on
/// the right.
fn map_canvas(pts: &[Vec2], x_label: &str, y_label: &str) -> Canvas {
    let finite: Vec<&Vec2> = pts.iter().filter(|p| p[0].is_finite() && p[1].is_finite()).collect();
    let fold = |f: fn(f64, f64) -> f64, i: usize, init: f64| finite.iter().map(|p| p[i]).fold(init, f);
    let (mut x_lo, mut x_hi) = (fold(f64::min, 0, f64::INFINITY), fold(f64::max, 0, f64::NEG_INFINITY));
    let (mut y_lo, mut y_hi) = (fold(f64::min, 1, f64::INFINITY), fold(f64::max, 1, f64::NEG_INFINITY));
    if !(x_lo.is_finite() && x_hi.is_finite() && y_lo.is_finite() && y_hi.is_finite()) {
        (x_lo, x_hi, y_lo, y_hi) = (-1.0, 1.0, -1.0, 1.0);
    }
    let pad = 0.04 * (x_hi - x_lo).max(y_hi - y_lo).max(1.0);
    let margins = Margins { left: 70.0, right: 230.0, top: 50.0, bottom: 60.0 };
    let mut c = Canvas::new_equal_aspect(800.0, 800.0, margins, (x_lo - pad, x_hi + pad), (y_lo - pad, y_hi + pad));
    c.axes(x_label, y_label);
    c
}

/// Draws Figure 4-1 for `world` as an 800 × 800 SVG document: the true
/// features (red dots), the a-priori means (blue dots) with their 95 %
/// ellipses and indices, the planned survey (green polyline through its
/// corners, a dot per waypoint),
/// the target (circled cross on its true position, blue ring on its a-priori
/// mean), the nominal start with the 95 % ellipse of the initial position,
/// the true start (triangle along its heading), axes in metres, a legend and
/// `title`.
pub fn world_svg(world: &World, config: &Config, title: &str) -> String {
    let k95 = chi2_quantile(2, 0.95).unwrap_or(K95_CLOSED_FORM);
    let feature_ellipses: Vec<_> = world.prior_map.iter().map(|g| g.ellipse(k95)).collect();
    let start_cov = world.initial_cov.fixed_view::<2, 2>(0, 0).into_owned();
    let start_ellipse = Gaussian2::new_unchecked(world.nominal_start.position(), start_cov).ellipse(k95);
    let corners = survey_corners(config).map(|p| world.ingress.point(p));

    // The data box: everything drawn, plus a margin.
    let mut pts: Vec<Vec2> = Vec::new();
    for e in feature_ellipses.iter().chain(std::iter::once(&start_ellipse)) {
        let r = e.semi_major;
        pts.push(e.center + Vec2::new(r, r));
        pts.push(e.center - Vec2::new(r, r));
    }
    pts.extend(world.true_features.iter().copied());
    pts.extend(world.survey.iter().copied());
    pts.extend(corners.iter().copied());
    pts.push(world.true_start.position());
    let mut c = map_canvas(&pts, "East [m]", "North [m]");
    c.title(title);

    // The initial position's 95 % ellipse, under everything else.
    let start_style = Style::stroke(START_COLOR, 1.5).dashed("6 4").filled(START_COLOR, 0.06);
    c.begin_group("start-ellipse");
    c.ellipse(
        (start_ellipse.center[0], start_ellipse.center[1]),
        start_ellipse.semi_major,
        start_ellipse.semi_minor,
        start_ellipse.orientation,
        &start_style,
    );
    c.end_group();

    // A-priori ellipses, then the displacement from each mean to its true feature.
    let ellipse_style = Style::stroke(PRIOR_COLOR, 1.2).filled(PRIOR_COLOR, 0.05);
    c.begin_group("prior-ellipses");
    for e in &feature_ellipses {
        c.ellipse((e.center[0], e.center[1]), e.semi_major, e.semi_minor, e.orientation, &ellipse_style);
    }
    c.end_group();
    c.begin_group("displacements");
    let link = Style::stroke("#888888", 0.8);
    for (g, t) in world.prior_map.iter().zip(&world.true_features) {
        c.line((g.mean[0], g.mean[1]), (t[0], t[1]), &link);
    }
    c.end_group();

    // The planned survey.
    let path: Vec<(f64, f64)> = corners.iter().map(|p| (p[0], p[1])).collect();
    c.begin_group("survey");
    c.polyline(&path, &Style::stroke(PATH_COLOR, 2.0));
    for w in &world.survey {
        c.marker((w[0], w[1]), Marker::Dot, 4.0, &Style::fill(PATH_COLOR));
    }
    c.end_group();

    // Features.
    c.begin_group("prior-means");
    for (k, g) in world.prior_map.iter().enumerate() {
        c.marker((g.mean[0], g.mean[1]), Marker::Dot, 7.0, &Style::fill(PRIOR_COLOR));
        c.text((g.mean[0], g.mean[1]), (-6.0, 14.0), &k.to_string(), 10.0, Anchor::End, PRIOR_COLOR);
    }
    c.end_group();
    c.begin_group("true-features");
    for t in &world.true_features {
        c.marker((t[0], t[1]), Marker::Dot, 7.0, &Style::fill(TRUE_COLOR));
    }
    c.end_group();

    // The target: a ring on its a-priori mean, a circled cross on its true position.
    c.begin_group("target");
    if let (Some(prior), Some(truth)) = (world.target_prior(), world.target_true()) {
        c.marker((prior.mean[0], prior.mean[1]), Marker::Ring, 18.0, &Style::stroke(PRIOR_COLOR, 2.0));
        c.marker((truth[0], truth[1]), Marker::CircledCross, 16.0, &Style::stroke("#000000", 2.0));
        c.text((truth[0], truth[1]), (11.0, -9.0), "TARGET", 12.0, Anchor::Start, "#000000");
    }
    c.end_group();

    // Starts.
    c.begin_group("start");
    let ns = world.nominal_start;
    c.marker((ns.x, ns.y), Marker::Square, 9.0, &Style::fill("#000000"));
    c.text((ns.x, ns.y), (8.0, 18.0), "START", 12.0, Anchor::Start, "#000000");
    let ts = world.true_start;
    c.marker((ts.x, ts.y), Marker::Triangle { heading: ts.theta }, 16.0, &Style::fill(START_COLOR));
    c.end_group();

    let (_, top, right, _) = c.plot_area();
    let legend = vec![
        LegendEntry { label: "true feature".into(), marker: Some(Marker::Dot), style: Style::fill(TRUE_COLOR) },
        LegendEntry { label: "a-priori mean".into(), marker: Some(Marker::Dot), style: Style::fill(PRIOR_COLOR) },
        LegendEntry { label: "95% a-priori ellipse".into(), marker: None, style: Style::stroke(PRIOR_COLOR, 1.2) },
        LegendEntry { label: "planned survey".into(), marker: None, style: Style::stroke(PATH_COLOR, 2.0) },
        LegendEntry { label: "waypoint".into(), marker: Some(Marker::Dot), style: Style::fill(PATH_COLOR) },
        LegendEntry {
            label: "target (true)".into(),
            marker: Some(Marker::CircledCross),
            style: Style::stroke("#000000", 2.0),
        },
        LegendEntry {
            label: "target (a-priori)".into(),
            marker: Some(Marker::Ring),
            style: Style::stroke(PRIOR_COLOR, 2.0),
        },
        LegendEntry { label: "nominal start".into(), marker: Some(Marker::Square), style: Style::fill("#000000") },
        LegendEntry {
            label: "95% start ellipse".into(),
            marker: None,
            style: Style::stroke(START_COLOR, 1.5).dashed("6 4"),
        },
        LegendEntry {
            label: "true start, heading".into(),
            marker: Some(Marker::Triangle { heading: std::f64::consts::FRAC_PI_2 }),
            style: Style::fill(START_COLOR),
        },
    ];
    c.legend((right + 12.0, top), &legend);
    c.finish()
}

/// Colour of the true trajectory.
pub const TRUTH_COLOR: &str = "#000000";
/// Colour of the ML estimate.
pub const ML_COLOR: &str = "#9467bd";

/// Draws one mission's replay as an 800 × 800 SVG document: the a-priori
/// map (blue, with 95 % ellipses), the true features (red), the planned
/// survey (light green), the true path (black) and the ML hypothesis'
/// estimated path (purple, dashed), the detections (where each measurement
/// points from the true pose: red for a true feature, grey for clutter), the
/// final hypotheses' 95 % position ellipses (the ML one bold; the true
/// association history, if it survived, in green), the target, and the
/// outcome in the title.
pub fn mission_svg(trace: &Trace, config: &Config, title: &str) -> String {
    let k95 = chi2_quantile(2, 0.95).unwrap_or(K95_CLOSED_FORM);
    let w = &trace.world;
    let v = |p: &[f64; 2]| Vec2::new(p[0], p[1]);
    let feature_cov = config.world.feature_cov();
    let prior_ellipses: Vec<_> =
        w.prior_means.iter().map(|m| Gaussian2::new_unchecked(v(m), feature_cov).ellipse(k95)).collect();
    let pose_ellipse = |pose: &naps_geometry::Pose2, cov: &[f64; 9]| {
        let c2 = naps_geometry::Mat2::new(cov[0], cov[1], cov[3], cov[4]);
        Gaussian2::new_unchecked(pose.position(), c2).ellipse(k95)
    };
    let final_ellipses: Vec<_> = trace.final_hypotheses.iter().map(|h| pose_ellipse(&h.pose, &h.cov)).collect();
    let mut pts: Vec<Vec2> = Vec::new();
    pts.extend(w.prior_means.iter().map(v));
    pts.extend(w.true_features.iter().map(v));
    pts.extend(w.survey.iter().map(v));
    pts.push(w.true_start.position());
    pts.push(w.nominal_start.position());
    for s in &trace.steps {
        pts.push(s.true_pose.position());
        pts.push(s.ml_pose.position());
    }
    for e in &final_ellipses {
        let r = e.semi_major.min(50.0);
        pts.push(e.center + Vec2::new(r, r));
        pts.push(e.center - Vec2::new(r, r));
    }
    let mut c = map_canvas(&pts, "East [m]", "North [m]");
    c.title(title);

    c.begin_group("prior-ellipses");
    let ellipse_style = Style::stroke(PRIOR_COLOR, 1.0).filled(PRIOR_COLOR, 0.04);
    for e in &prior_ellipses {
        c.ellipse((e.center[0], e.center[1]), e.semi_major, e.semi_minor, e.orientation, &ellipse_style);
    }
    c.end_group();
    c.begin_group("survey");
    let survey: Vec<(f64, f64)> = w.survey.iter().map(|p| (p[0], p[1])).collect();
    c.polyline(&survey, &Style::stroke(PATH_COLOR, 1.0).dashed("2 3"));
    c.end_group();
    c.begin_group("prior-means");
    for (k, m) in w.prior_means.iter().enumerate() {
        c.marker((m[0], m[1]), Marker::Dot, 6.0, &Style::fill(PRIOR_COLOR));
        c.text((m[0], m[1]), (-6.0, 14.0), &k.to_string(), 10.0, Anchor::End, PRIOR_COLOR);
    }
    c.end_group();
    c.begin_group("true-features");
    for t in &w.true_features {
        c.marker((t[0], t[1]), Marker::Dot, 7.0, &Style::fill(TRUE_COLOR));
    }
    c.end_group();
    c.begin_group("detections");
    for s in &trace.steps {
        for d in &s.detections {
            let color = if d.source.is_some() { TRUE_COLOR } else { "#7f7f7f" };
            c.line((s.true_pose.x, s.true_pose.y), (d.world[0], d.world[1]), &Style::stroke(color, 0.4).dashed("1 2"));
            c.marker((d.world[0], d.world[1]), Marker::Cross, 5.0, &Style::stroke(color, 1.0));
        }
    }
    c.end_group();
    let mut truth: Vec<(f64, f64)> = vec![(w.true_start.x, w.true_start.y)];
    truth.extend(trace.steps.iter().map(|s| (s.true_pose.x, s.true_pose.y)));
    let mut ml: Vec<(f64, f64)> = vec![(w.nominal_start.x, w.nominal_start.y)];
    ml.extend(trace.steps.iter().map(|s| (s.ml_pose.x, s.ml_pose.y)));
    c.begin_group("true-path");
    c.polyline(&truth, &Style::stroke(TRUTH_COLOR, 1.8));
    c.end_group();
    c.begin_group("ml-path");
    c.polyline(&ml, &Style::stroke(ML_COLOR, 1.8).dashed("5 3"));
    c.end_group();
    c.begin_group("final-hypotheses");
    for (h, e) in trace.final_hypotheses.iter().zip(&final_ellipses).rev() {
        let color = if h.is_true { PATH_COLOR } else { ML_COLOR };
        let width = if h.rank == 0 { 2.5 } else { 0.8 };
        c.ellipse((e.center[0], e.center[1]), e.semi_major, e.semi_minor, e.orientation, &Style::stroke(color, width));
        c.marker((h.pose.x, h.pose.y), Marker::Triangle { heading: h.pose.theta }, 9.0, &Style::fill(color));
    }
    c.end_group();
    c.begin_group("target");
    let t = &w.true_features[w.target.min(w.true_features.len().saturating_sub(1))];
    c.marker((t[0], t[1]), Marker::CircledCross, 16.0, &Style::stroke("#000000", 2.0));
    c.text((t[0], t[1]), (11.0, -9.0), "TARGET", 12.0, Anchor::Start, "#000000");
    c.end_group();
    c.begin_group("start");
    c.marker(
        (w.true_start.x, w.true_start.y),
        Marker::Triangle { heading: w.true_start.theta },
        14.0,
        &Style::fill(START_COLOR),
    );
    c.end_group();
    let (_, top, right, _) = c.plot_area();
    let legend = vec![
        LegendEntry { label: "true feature".into(), marker: Some(Marker::Dot), style: Style::fill(TRUE_COLOR) },
        LegendEntry { label: "a-priori mean, 95%".into(), marker: Some(Marker::Dot), style: Style::fill(PRIOR_COLOR) },
        LegendEntry { label: "true path".into(), marker: None, style: Style::stroke(TRUTH_COLOR, 1.8) },
        LegendEntry { label: "ML estimate".into(), marker: None, style: Style::stroke(ML_COLOR, 1.8).dashed("5 3") },
        LegendEntry { label: "detection".into(), marker: Some(Marker::Cross), style: Style::stroke(TRUE_COLOR, 1.0) },
        LegendEntry { label: "clutter".into(), marker: Some(Marker::Cross), style: Style::stroke("#7f7f7f", 1.0) },
        LegendEntry { label: "final hypotheses".into(), marker: None, style: Style::stroke(ML_COLOR, 0.8) },
        LegendEntry { label: "final ML (bold)".into(), marker: None, style: Style::stroke(ML_COLOR, 2.5) },
        LegendEntry { label: "true association".into(), marker: None, style: Style::stroke(PATH_COLOR, 2.5) },
        LegendEntry {
            label: "target".into(),
            marker: Some(Marker::CircledCross),
            style: Style::stroke("#000000", 2.0),
        },
        LegendEntry {
            label: "true start".into(),
            marker: Some(Marker::Triangle { heading: std::f64::consts::FRAC_PI_2 }),
            style: Style::fill(START_COLOR),
        },
    ];
    c.legend((right + 12.0, top), &legend);
    c.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use naps_scenario::{MissionSeed, sample_world};

    #[test]
    fn figure_4_1_has_every_element() {
        let config = Config::baseline();
        let world = sample_world(&config, &MissionSeed::new(1, 0));
        let svg = world_svg(&world, &config, "GROUND TRUTH with planned path, features: 16");
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("GROUND TRUTH with planned path, features: 16"));
        for id in ["axes", "prior-ellipses", "survey", "prior-means", "true-features", "target", "start", "legend"] {
            assert!(svg.contains(&format!("<g id=\"{id}\">")), "missing group {id}");
        }
        // 16 a-priori ellipses plus the start ellipse, each a polygon.
        assert!(svg.matches("<polygon").count() >= 17);
        assert_eq!(svg, world_svg(&world, &config, "GROUND TRUTH with planned path, features: 16"));
    }
}
