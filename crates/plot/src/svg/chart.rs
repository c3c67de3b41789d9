//! [`LineChart`]: the figure plots (success against the swept value, error
//! bars, legend; numeric or categorical x, lines or grouped bars).

use super::{Anchor, Canvas, Margins, Marker, Style, XGrid, nice_step, num, tick_decimals, ticks};

/// The x axis of a [`LineChart`].
#[derive(Debug, Clone, PartialEq)]
pub enum XAxis {
    /// Numeric x values.
    Numeric,
    /// Categories: point `x = i` is drawn at the `i`-th label.
    Categorical(Vec<String>),
}

/// One series of a [`LineChart`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Colour; `None` takes the next of the palette.
    pub color: Option<String>,
    /// Point marker; `None` draws a dot.
    pub marker: Option<Marker>,
    /// Points `(x, y, error)`; the error bar spans `y ± error` (0 for none).
    pub points: Vec<(f64, f64, f64)>,
}

/// A line (or grouped-bar) chart with error bars: the figure plots
/// (docs/OUTPUT.md, "Sweep plot").
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    /// Title above the plot.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label (e.g. `success [%]`).
    pub y_label: String,
    /// Numeric or categorical x.
    pub x_axis: XAxis,
    /// The y range; `None` fits the data and error bars.
    pub y_range: Option<(f64, f64)>,
    /// Limits of a fitted y range (e.g. `(0, 100)` for a percentage); `None` for none.
    pub y_bounds: Option<(f64, f64)>,
    /// Draw grouped bars instead of lines (categorical x only; the thesis'
    /// Figure 4-5). Bars rise from the bottom of the y range.
    pub bars: bool,
    /// Lines of small print under the x axis label (a caption), wrapped to the width.
    pub notes: Vec<String>,
    /// The series.
    pub series: Vec<Series>,
}

/// The default series colours.
pub const PALETTE: [&str; 6] = ["#1f77b4", "#d62728", "#000000", "#2ca02c", "#9467bd", "#ff7f0e"];

/// Height of one line of a chart's notes, pixels.
const NOTE_LINE: f64 = 15.0;

/// Splits `text` into lines of at most `width` characters at spaces (a
/// longer word stands on its own line).
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

impl LineChart {
    /// The fitted data range along y: data ± error bars, widened to nice
    /// ticks, clipped to [`LineChart::y_bounds`].
    pub(super) fn fit_y(&self, all: &[(f64, f64, f64)]) -> (f64, f64) {
        if let Some(r) = self.y_range {
            return r;
        }
        let finite = |v: &f64| v.is_finite();
        let lo = all.iter().map(|p| p.1 - p.2.abs()).filter(finite).fold(f64::INFINITY, f64::min);
        let hi = all.iter().map(|p| p.1 + p.2.abs()).filter(finite).fold(f64::NEG_INFINITY, f64::max);
        let (mut lo, mut hi) = if lo.is_finite() && hi > lo {
            let step = nice_step(hi - lo, 6);
            ((lo / step).floor() * step, (hi / step).ceil() * step)
        } else if lo.is_finite() {
            (lo - 1.0, lo + 1.0)
        } else {
            (0.0, 1.0)
        };
        if let Some((b_lo, b_hi)) = self.y_bounds {
            lo = lo.max(b_lo);
            hi = hi.min(b_hi);
            if hi <= lo {
                (lo, hi) = (b_lo, b_hi);
            }
        }
        (lo, hi)
    }

    /// Renders the chart as an SVG document `width` pixels wide and
    /// `height` pixels tall, plus one line per line of notes.
    pub fn render(&self, width: f64, height: f64) -> String {
        let all: Vec<(f64, f64, f64)> = self.series.iter().flat_map(|s| s.points.iter().copied()).collect();
        let finite = |v: &f64| v.is_finite();
        let categorical = matches!(self.x_axis, XAxis::Categorical(_));
        let (x_lo, x_hi) = match &self.x_axis {
            XAxis::Categorical(labels) => (-0.5, labels.len().max(1) as f64 - 0.5),
            XAxis::Numeric => {
                let xs: Vec<f64> = all.iter().map(|p| p.0).filter(finite).collect();
                let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if lo.is_finite() && hi > lo {
                    let pad = 0.04 * (hi - lo);
                    (lo - pad, hi + pad)
                } else if lo.is_finite() {
                    (lo - 1.0, lo + 1.0)
                } else {
                    (0.0, 1.0)
                }
            }
        };
        let (y_lo, y_hi) = self.fit_y(&all);
        let chars_per_line = ((width - 40.0) / 6.0).max(20.0) as usize;
        let notes: Vec<String> = self.notes.iter().flat_map(|n| wrap(n, chars_per_line)).collect();
        let extra = if notes.is_empty() { 0.0 } else { 10.0 + NOTE_LINE * notes.len() as f64 };
        let margins = Margins { left: 70.0, right: 20.0, top: 50.0, bottom: 60.0 + extra };
        let mut c = Canvas::new(width, height + extra, margins, (x_lo, x_hi), (y_lo, y_hi));
        let ys = nice_step(y_hi - y_lo, 8);
        let y_ticks = ticks(y_lo, y_hi, ys);
        match &self.x_axis {
            XAxis::Categorical(labels) => {
                let xt: Vec<(f64, String)> = labels.iter().enumerate().map(|(i, l)| (i as f64, l.clone())).collect();
                let x_grid = if self.bars { XGrid::None } else { XGrid::Lines };
                c.axes_grid(&self.x_label, &self.y_label, &xt, &y_ticks, tick_decimals(ys), x_grid);
            }
            XAxis::Numeric => {
                let xs = nice_step(x_hi - x_lo, 8);
                c.axes_with(
                    &self.x_label,
                    &self.y_label,
                    &ticks(x_lo, x_hi, xs),
                    &y_ticks,
                    tick_decimals(xs),
                    tick_decimals(ys),
                );
            }
        }
        c.title(&self.title);
        let n = self.series.len().max(1) as f64;
        let bars = self.bars && categorical;
        // Bars share 70 % of a category; categorical lines are spread a
        // little so that their error bars do not overlap.
        let bar_width = 0.7 / n;
        // Numeric lines are spread by 4 pixels per series, so that error
        // bars at one x stay apart.
        let px_per_x = c.scale_x().abs().max(1e-12);
        let dodge = |i: usize| {
            let offset = i as f64 - (n - 1.0) / 2.0;
            if bars {
                offset * bar_width
            } else if categorical {
                offset * 0.06
            } else {
                offset * 4.0 / px_per_x
            }
        };
        // Pixel samples of everything drawn, for placing the legend.
        let mut occupied: Vec<(f64, f64)> = Vec::new();
        let xf = c.transform();
        let mut legend = Vec::new();
        for (i, s) in self.series.iter().enumerate() {
            let color = s.color.clone().unwrap_or_else(|| PALETTE[i % PALETTE.len()].to_string());
            let line = Style::stroke(&color, 2.0);
            let marker = s.marker.unwrap_or(Marker::Dot);
            let shown: Vec<(f64, f64, f64)> = s
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .map(|p| (p.0 + dodge(i), p.1, if p.2.is_finite() { p.2.abs() } else { 0.0 }))
                .collect();
            c.begin_group(&format!("series-{i}"));
            if bars {
                for &(x, y, _) in &shown {
                    let (l, t) = xf.apply(x - 0.45 * bar_width, y.max(y_lo));
                    let (r, b) = xf.apply(x + 0.45 * bar_width, y_lo);
                    c.raw(&format!(
                        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" {}/>",
                        num(l),
                        num(t),
                        num(r - l),
                        num((b - t).max(0.0)),
                        Style::stroke("#333333", 1.0).filled(&color, 0.85).attrs()
                    ));
                    let (cx, _) = xf.apply(x, y);
                    let steps = 8;
                    for k in 0..=steps {
                        occupied.push((cx, t + (b - t) * k as f64 / steps as f64));
                    }
                }
            } else {
                let pts: Vec<(f64, f64)> = shown.iter().map(|p| (p.0, p.1)).collect();
                c.polyline(&pts, &line);
                for w in pts.windows(2) {
                    let (a, b) = (xf.apply(w[0].0, w[0].1), xf.apply(w[1].0, w[1].1));
                    for k in 0..=8 {
                        let t = k as f64 / 8.0;
                        occupied.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
                    }
                }
            }
            let bar_color = if bars { "#000000".to_string() } else { color.clone() };
            let cap = 4.0 / c.scale_x();
            for &(x, y, e) in &shown {
                if e > 0.0 {
                    // Clipped to the plot area; a clipped end has no cap.
                    let (lo, hi) = ((y - e).max(y_lo), (y + e).min(y_hi));
                    if bars {
                        // A white halo keeps the bar visible on a dark fill.
                        c.line((x, lo), (x, hi), &Style::stroke("#ffffff", 3.2));
                    }
                    let bar = Style::stroke(&bar_color, 1.2);
                    c.line((x, lo), (x, hi), &bar);
                    if y - e >= y_lo {
                        c.line((x - cap, lo), (x + cap, lo), &bar);
                    }
                    if y + e <= y_hi {
                        c.line((x - cap, hi), (x + cap, hi), &bar);
                    }
                    occupied.push(xf.apply(x, lo));
                    occupied.push(xf.apply(x, hi));
                }
                if !bars {
                    c.marker((x, y), marker, 8.0, &marker_style(marker, &color));
                }
                occupied.push(xf.apply(x, y));
            }
            c.end_group();
            legend.push((s.name.clone(), color, if bars { Marker::Square } else { marker }, !bars));
        }
        self.draw_legend(&mut c, &legend, &occupied);
        if !notes.is_empty() {
            let (left, _, _, bottom) = c.plot_area();
            for (k, line) in notes.iter().enumerate() {
                let y = bottom + 60.0 + NOTE_LINE * (k as f64 + 0.5);
                c.text_px((left - 50.0, y), line, 11.0, Anchor::Start, "#444444");
            }
        }
        c.finish()
    }

    /// The legend, in the corner of the plot area that covers the fewest of
    /// the `occupied` pixels (top right first on ties).
    fn draw_legend(&self, c: &mut Canvas, entries: &[(String, String, Marker, bool)], occupied: &[(f64, f64)]) {
        if entries.is_empty() {
            return;
        }
        let (left, top, right, bottom) = c.plot_area();
        let row = 20.0;
        let longest = entries.iter().map(|e| e.0.chars().count()).max().unwrap_or(0) as f64;
        let (w, h) = (50.0 + 6.8 * longest, 10.0 + row * entries.len() as f64);
        let inset = 8.0;
        let corners = [
            (right - inset - w, top + inset),
            (left + inset, top + inset),
            (right - inset - w, bottom - inset - h),
            (left + inset, bottom - inset - h),
        ];
        let covered = |(x, y): (f64, f64)| {
            occupied
                .iter()
                .filter(|p| p.0 >= x - 4.0 && p.0 <= x + w + 4.0 && p.1 >= y - 4.0 && p.1 <= y + h + 4.0)
                .count()
        };
        let mut at = corners[0];
        let mut best = covered(at);
        for &corner in &corners[1..] {
            let k = covered(corner);
            if k < best {
                (at, best) = (corner, k);
            }
        }
        c.begin_group("legend");
        c.raw(&format!(
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" stroke=\"#999999\" fill=\"#ffffff\" fill-opacity=\"0.900\" stroke-width=\"1.00\"/>",
            num(at.0),
            num(at.1),
            num(w),
            num(h)
        ));
        for (i, (label, color, marker, line)) in entries.iter().enumerate() {
            let y = at.1 + 15.0 + row * i as f64;
            if *line {
                c.line_px((at.0 + 6.0, y), (at.0 + 34.0, y), &Style::stroke(color, 2.0));
                c.marker_px((at.0 + 20.0, y), *marker, 8.0, &marker_style(*marker, color));
            } else {
                let st = Style::stroke("#333333", 1.0).filled(color, 0.85);
                c.marker_px((at.0 + 20.0, y), Marker::Square, 10.0, &st);
            }
            c.text_px((at.0 + 42.0, y + 4.0), label, 12.0, Anchor::Start, "#000000");
        }
        c.end_group();
    }
}

/// How a chart marker of `color` is drawn: filled shapes filled, line shapes stroked.
fn marker_style(marker: Marker, color: &str) -> Style {
    match marker {
        Marker::Dot | Marker::Square | Marker::Triangle { .. } => Style::stroke(color, 1.0).filled(color, 1.0),
        Marker::Ring | Marker::Cross | Marker::CircledCross => Style::stroke(color, 1.5),
    }
}
