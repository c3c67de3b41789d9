//! The pictures: a regime map as a heat map ([`heatmap_svg`]) and the compute-matched front
//! ([`front_svg`]). Deterministic text, like every plot of the crate (`naps_plot::svg`).

use super::first_seen;
use super::front::FrontPoint;
use super::map::{Cell, MapSpec};
use naps_experiment::stats::Z95;
use naps_plot::svg::{
    Anchor, Canvas, LegendEntry, Margins, Marker, PALETTE, Style, fixed, nice_step, tick_decimals, ticks,
};

/// The difference, in points, drawn with the full colour; larger ones are clamped.
const FULL_SCALE: f64 = 10.0;

/// A diverging colour for a difference in points: white at 0, red for NAPS ahead, blue behind.
fn colour(points: f64) -> String {
    let t = (points / FULL_SCALE).clamp(-1.0, 1.0);
    let (r, g, b) = if t >= 0.0 { (214.0, 39.0, 40.0) } else { (31.0, 119.0, 180.0) };
    let a = t.abs();
    let mix = |c: f64| (255.0 + (c - 255.0) * a).round() as u8;
    format!("#{:02x}{:02x}{:02x}", mix(r), mix(g), mix(b))
}

fn signed(v: f64) -> String {
    let s = fixed(v, 1);
    if v >= 0.05 || s == "0.0" { format!("+{s}") } else { s }
}

/// The heat map of a regime map: one cell per (row, column), coloured by the paired
/// difference; the difference and its 95 % interval written in the cell; a cell whose interval
/// excludes 0 outlined in black, and one that is also at or above `spec.gain_mark` points
/// outlined thickly and marked `▲`.
pub fn heatmap_svg(spec: &MapSpec, cells: &[Cell]) -> String {
    let rows = cells.iter().map(|c| c.row + 1).max().unwrap_or(1);
    let cols = cells.iter().map(|c| c.column + 1).max().unwrap_or(1);
    let (cw, ch) = (118.0, 64.0);
    let notes = spec.notes.len() as f64 * 15.0;
    let margins = Margins { left: 90.0, right: 20.0, top: 56.0, bottom: 116.0 + notes };
    let (w, h) = (margins.left + margins.right + cw * cols as f64, margins.top + margins.bottom + ch * rows as f64);
    let mut cv = Canvas::new(w, h, margins, (0.0, cols as f64), (0.0, rows as f64));
    cv.title(&spec.title);
    cv.begin_group("cells");
    for c in cells {
        let (x, y) = (c.column as f64, c.row as f64);
        let (d, lo, hi) = c.difference_points();
        let square = [(x, y), (x + 1.0, y), (x + 1.0, y + 1.0), (x, y + 1.0)];
        cv.polygon(&square, &Style::fill(&colour(d)));
        let big = c.significant() && d >= spec.gain_mark;
        if c.significant() {
            let inset = if big { 0.03 } else { 0.015 };
            let inner = [
                (x + inset, y + inset),
                (x + 1.0 - inset, y + inset),
                (x + 1.0 - inset, y + 1.0 - inset),
                (x + inset, y + 1.0 - inset),
            ];
            cv.polygon(&inner, &Style::stroke("#000000", if big { 3.5 } else { 1.5 }));
        }
        let mark = if big { " ▲" } else { "" };
        cv.text((x + 0.5, y + 0.5), (0.0, -4.0), &format!("{}{mark}", signed(d)), 15.0, Anchor::Middle, "#000000");
        cv.text(
            (x + 0.5, y + 0.5),
            (0.0, 14.0),
            &format!("[{}, {}]", signed(lo), signed(hi)),
            11.0,
            Anchor::Middle,
            "#333333",
        );
    }
    cv.end_group();
    let mut xs: Vec<(f64, String)> = Vec::new();
    for c in cells.iter().filter(|c| c.row == 0) {
        xs.push((c.column as f64 + 0.5, c.x.clone()));
    }
    let (left, _, _, bottom) = cv.plot_area();
    for c in cells.iter().filter(|c| c.column == 0) {
        let (_, py) = cv.transform().apply(0.0, c.row as f64 + 0.5);
        cv.text_px((left - 10.0, py + 4.0), &c.row_label, 13.0, Anchor::End, "#333333");
    }
    cv.axes_grid(&spec.x_label, &spec.y_label, &xs, &[], 0, naps_plot::svg::XGrid::None);
    let n = cells.iter().map(|c| c.paired.n()).min().unwrap_or(0);
    let mut y = bottom + 64.0;
    let legend = format!(
        "{} − {}, points; paired over the same missions (n ≥ {n} per cell), 95 % interval. Outlined: the interval excludes 0; thick with ▲: also ≥ +{} points. Colour saturates at ±{} points.",
        spec.series,
        spec.reference,
        fixed(spec.gain_mark, 0),
        fixed(FULL_SCALE, 0)
    );
    for line in naps_plot::svg::wrap(&legend, (w / 6.6) as usize).iter().chain(spec.notes.iter()) {
        cv.text_px((16.0, y), line, 11.0, Anchor::Start, "#333333");
        y += 15.0;
    }
    cv.finish()
}

/// The compute-matched front: success [%] (Wilson 95 % bars) against cost per mission, one line
/// per series through its points in order of the swept value, each point labelled with it.
pub fn front_svg(title: &str, x_label: &str, front: &[FrontPoint]) -> String {
    let names = first_seen(front.iter().map(|p| p.series.as_str()));
    let x_hi = front.iter().map(|p| p.cost).fold(0.0, f64::max) * 1.08;
    let lo_y = front.iter().map(|p| 100.0 * p.success.wilson(Z95).0).fold(100.0, f64::min);
    let hi_y = front.iter().map(|p| 100.0 * p.success.wilson(Z95).1).fold(0.0, f64::max);
    let ys = nice_step(hi_y - lo_y + 2.0, 8);
    let (y_lo, y_hi) = ((lo_y / ys).floor() * ys, (hi_y / ys).ceil() * ys);
    let xs = nice_step(x_hi, 8);
    let mut cv = Canvas::new(760.0, 520.0, Margins::default(), (0.0, x_hi), (y_lo, y_hi));
    cv.title(title);
    let x_ticks: Vec<(f64, String)> =
        ticks(0.0, x_hi, xs).into_iter().map(|t| (t, fixed(t, tick_decimals(xs)))).collect();
    cv.axes_grid(
        x_label,
        "Success Percent [%]",
        &x_ticks,
        &ticks(y_lo, y_hi, ys),
        tick_decimals(ys),
        naps_plot::svg::XGrid::Lines,
    );
    let markers = [Marker::Triangle { heading: std::f64::consts::FRAC_PI_2 }, Marker::Dot, Marker::Square];
    let mut legend = Vec::new();
    for (si, name) in names.iter().enumerate() {
        let color = PALETTE[[0, 1, 3, 4, 5, 2][si % 6]];
        let marker = markers[si % markers.len()];
        let pts: Vec<&FrontPoint> = front.iter().filter(|p| p.series == *name).collect();
        cv.begin_group(&format!("series-{name}"));
        let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.cost, 100.0 * p.success.rate())).collect();
        cv.polyline(&line, &Style::stroke(color, 1.8));
        for p in &pts {
            let (lo, hi) = p.success.wilson(Z95);
            cv.line((p.cost, 100.0 * lo), (p.cost, 100.0 * hi), &Style::stroke(color, 1.2));
            cv.marker((p.cost, 100.0 * p.success.rate()), marker, 9.0, &Style::fill(color));
            cv.text((p.cost, 100.0 * p.success.rate()), (6.0, -7.0), &format!("H={}", p.x), 10.0, Anchor::Start, color);
        }
        cv.end_group();
        legend.push(LegendEntry { label: name.to_string(), marker: Some(marker), style: Style::fill(color) });
    }
    let (_, top, right, _) = cv.plot_area();
    let longest = names.iter().map(|n| n.chars().count()).max().unwrap_or(0) as f64;
    cv.legend((right - 54.0 - 6.6 * longest, top + 10.0), &legend);
    cv.finish()
}
