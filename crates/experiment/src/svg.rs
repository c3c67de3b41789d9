//! A tiny, deterministic SVG writer.
//!
//! No external crate: a [`Canvas`] maps data coordinates (metres, percent,
//! …) to pixels through a [`Transform`] and appends SVG elements to a
//! string. Every number is written with a fixed number of decimals (two for
//! coordinates), so the same drawing gives the same bytes on every run and
//! platform — the pictures can be committed and diffed.
//!
//! Maps use [`Canvas::new_equal_aspect`] (one metre is as long across as up);
//! charts use [`Canvas::new`] with independent axes, or the ready-made
//! [`LineChart`] (numeric or categorical x, error bars, legend).

use std::fmt::Write as _;

/// Writes a pixel coordinate: two decimals, no negative zero.
pub fn num(v: f64) -> String {
    fixed(v, 2)
}

/// Writes `v` with `decimals` decimals; `-0.00` becomes `0.00`, a non-finite value `0`.
pub fn fixed(v: f64, decimals: usize) -> String {
    if !v.is_finite() {
        return "0".to_string();
    }
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') { s[1..].to_string() } else { s }
}

/// Escapes text for SVG content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Pixel margins around the plot area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Left, pixels.
    pub left: f64,
    /// Right, pixels.
    pub right: f64,
    /// Top, pixels.
    pub top: f64,
    /// Bottom, pixels.
    pub bottom: f64,
}

impl Default for Margins {
    fn default() -> Self {
        Margins { left: 70.0, right: 20.0, top: 50.0, bottom: 60.0 }
    }
}

/// The affine map from data `(x, y)` to pixels (y grows downward in SVG).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Data x at the left edge of the plot area.
    pub x0: f64,
    /// Data y at the bottom edge of the plot area.
    pub y0: f64,
    /// Pixel x of the plot area's left edge.
    pub px0: f64,
    /// Pixel y of the plot area's bottom edge.
    pub py0: f64,
    /// Pixels per data unit along x.
    pub sx: f64,
    /// Pixels per data unit along y.
    pub sy: f64,
}

impl Transform {
    /// Data to pixels.
    #[inline]
    pub fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        (self.px0 + (x - self.x0) * self.sx, self.py0 - (y - self.y0) * self.sy)
    }
}

/// How a shape is stroked and filled.
#[derive(Debug, Clone, PartialEq)]
pub struct Style {
    /// Stroke colour (`none` for no stroke).
    pub stroke: String,
    /// Stroke width, pixels.
    pub stroke_width: f64,
    /// Fill colour (`none` for no fill).
    pub fill: String,
    /// Opacity of the fill, 0–1.
    pub fill_opacity: f64,
    /// A dash pattern (`"6 4"`), or empty for a solid line.
    pub dash: String,
}

impl Style {
    /// A solid stroke without fill.
    pub fn stroke(color: &str, width: f64) -> Style {
        Style { stroke: color.into(), stroke_width: width, fill: "none".into(), fill_opacity: 1.0, dash: String::new() }
    }

    /// A fill without stroke.
    pub fn fill(color: &str) -> Style {
        Style { stroke: "none".into(), stroke_width: 0.0, fill: color.into(), fill_opacity: 1.0, dash: String::new() }
    }

    /// This style with a dash pattern.
    pub fn dashed(mut self, pattern: &str) -> Style {
        self.dash = pattern.into();
        self
    }

    /// This style with a fill of the given colour and opacity.
    pub fn filled(mut self, color: &str, opacity: f64) -> Style {
        self.fill = color.into();
        self.fill_opacity = opacity;
        self
    }

    fn attrs(&self) -> String {
        let mut s = format!("stroke=\"{}\" fill=\"{}\"", escape(&self.stroke), escape(&self.fill));
        if self.stroke != "none" {
            let _ = write!(s, " stroke-width=\"{}\"", num(self.stroke_width));
        }
        if self.fill != "none" && self.fill_opacity < 1.0 {
            let _ = write!(s, " fill-opacity=\"{}\"", fixed(self.fill_opacity, 3));
        }
        if !self.dash.is_empty() {
            let _ = write!(s, " stroke-dasharray=\"{}\"", escape(&self.dash));
        }
        s
    }
}

/// Horizontal text anchoring.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// Text starts at the point.
    Start,
    /// Text is centred on the point.
    Middle,
    /// Text ends at the point.
    End,
}

impl Anchor {
    fn as_str(self) -> &'static str {
        match self {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        }
    }
}

/// A point marker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Marker {
    /// A filled disc.
    Dot,
    /// An open circle.
    Ring,
    /// A `×`.
    Cross,
    /// A `+` inside a circle (the thesis' target mark).
    CircledCross,
    /// A filled square.
    Square,
    /// A triangle pointing along `heading` (radians, counter-clockwise from +x in data space).
    Triangle {
        /// Direction the triangle points to.
        heading: f64,
    },
}

/// One legend line: a marker or a line sample, and its label.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    /// The label.
    pub label: String,
    /// The sample: a marker, or `None` for a line.
    pub marker: Option<Marker>,
    /// Style of the sample.
    pub style: Style,
}

/// A "nice" tick step (1, 2 or 5 × 10ᵏ) giving about `target` ticks over `span`.
pub fn nice_step(span: f64, target: usize) -> f64 {
    if !(span > 0.0 && span.is_finite()) {
        return 1.0;
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// The ticks `k·step` within `[lo, hi]`.
pub fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    if !(step > 0.0 && lo.is_finite() && hi.is_finite() && hi >= lo) {
        return Vec::new();
    }
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).take(1000).map(|k| k as f64 * step).collect()
}

/// The decimals needed to write ticks of `step` exactly.
pub fn tick_decimals(step: f64) -> usize {
    if !(step > 0.0 && step.is_finite()) || step >= 1.0 { 0 } else { (-step.log10().floor()).max(0.0) as usize }
}

/// Whether [`Canvas::axes_grid`] draws vertical grid lines at the x ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum XGrid {
    /// Grid lines at every x tick.
    Lines,
    /// None (under bars, where they would cut through them).
    None,
}

/// A drawing surface with a data→pixel transform.
#[derive(Debug, Clone)]
pub struct Canvas {
    width: f64,
    height: f64,
    xf: Transform,
    /// The plot area in pixels: left, top, right, bottom.
    area: (f64, f64, f64, f64),
    /// The data range shown: x_lo, x_hi, y_lo, y_hi.
    range: (f64, f64, f64, f64),
    body: String,
}

impl Canvas {
    /// A `width × height` pixel canvas whose plot area (inside `margins`)
    /// shows `x_range × y_range`, each axis scaled independently.
    pub fn new(width: f64, height: f64, margins: Margins, x_range: (f64, f64), y_range: (f64, f64)) -> Canvas {
        let (left, top) = (margins.left, margins.top);
        let (right, bottom) = (width - margins.right, height - margins.bottom);
        let sx = (right - left) / span(x_range);
        let sy = (bottom - top) / span(y_range);
        let xf = Transform { x0: x_range.0, y0: y_range.0, px0: left, py0: bottom, sx, sy };
        Canvas {
            width,
            height,
            xf,
            area: (left, top, right, bottom),
            range: (x_range.0, x_range.0 + span(x_range), y_range.0, y_range.0 + span(y_range)),
            body: String::new(),
        }
    }

    /// As [`Canvas::new`], but with one scale for both axes (a map): the data
    /// box is centred in the plot area and the shown ranges grow along the
    /// axis that has room to spare.
    pub fn new_equal_aspect(
        width: f64,
        height: f64,
        margins: Margins,
        x_range: (f64, f64),
        y_range: (f64, f64),
    ) -> Canvas {
        let (aw, ah) = (width - margins.left - margins.right, height - margins.top - margins.bottom);
        let (dx, dy) = (span(x_range), span(y_range));
        let s = (aw / dx).min(ah / dy);
        let (cx, cy) = (x_range.0 + dx / 2.0, y_range.0 + dy / 2.0);
        let (hx, hy) = (aw / s / 2.0, ah / s / 2.0);
        Canvas::new(width, height, margins, (cx - hx, cx + hx), (cy - hy, cy + hy))
    }

    /// The data→pixel transform.
    pub fn transform(&self) -> Transform {
        self.xf
    }

    /// The data range shown: `(x_lo, x_hi, y_lo, y_hi)`.
    pub fn data_range(&self) -> (f64, f64, f64, f64) {
        self.range
    }

    /// The plot area in pixels: `(left, top, right, bottom)`.
    pub fn plot_area(&self) -> (f64, f64, f64, f64) {
        self.area
    }

    /// Pixels per data unit along x.
    pub fn scale_x(&self) -> f64 {
        self.xf.sx
    }

    fn p(&self, x: f64, y: f64) -> (String, String) {
        let (px, py) = self.xf.apply(x, y);
        (num(px), num(py))
    }

    /// Appends raw SVG (for what the methods do not cover).
    pub fn raw(&mut self, svg: &str) {
        self.body.push_str(svg);
        if !svg.ends_with('\n') {
            self.body.push('\n');
        }
    }

    /// Opens a group `<g>` with an id (for structure and tests); close it with [`Canvas::end_group`].
    pub fn begin_group(&mut self, id: &str) {
        let _ = writeln!(self.body, "<g id=\"{}\">", escape(id));
    }

    /// Closes the group opened last.
    pub fn end_group(&mut self) {
        self.body.push_str("</g>\n");
    }

    /// A circle at a data point with a radius in pixels.
    pub fn circle(&mut self, center: (f64, f64), radius_px: f64, style: &Style) {
        let (x, y) = self.p(center.0, center.1);
        let _ = writeln!(self.body, "<circle cx=\"{x}\" cy=\"{y}\" r=\"{}\" {}/>", num(radius_px), style.attrs());
    }

    /// A line between two data points.
    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), style: &Style) {
        let (x1, y1) = self.p(a.0, a.1);
        let (x2, y2) = self.p(b.0, b.1);
        let _ = writeln!(self.body, "<line x1=\"{x1}\" y1=\"{y1}\" x2=\"{x2}\" y2=\"{y2}\" {}/>", style.attrs());
    }

    /// A line between two pixel points.
    pub fn line_px(&mut self, a: (f64, f64), b: (f64, f64), style: &Style) {
        let _ = writeln!(
            self.body,
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" {}/>",
            num(a.0),
            num(a.1),
            num(b.0),
            num(b.1),
            style.attrs()
        );
    }

    /// A polyline through data points.
    pub fn polyline(&mut self, points: &[(f64, f64)], style: &Style) {
        let pts: Vec<String> = points
            .iter()
            .map(|&(x, y)| {
                let (px, py) = self.p(x, y);
                format!("{px},{py}")
            })
            .collect();
        let _ = writeln!(self.body, "<polyline points=\"{}\" {}/>", pts.join(" "), style.attrs());
    }

    /// A closed polygon through data points.
    pub fn polygon(&mut self, points: &[(f64, f64)], style: &Style) {
        let pts: Vec<String> = points
            .iter()
            .map(|&(x, y)| {
                let (px, py) = self.p(x, y);
                format!("{px},{py}")
            })
            .collect();
        let _ = writeln!(self.body, "<polygon points=\"{}\" {}/>", pts.join(" "), style.attrs());
    }

    /// An ellipse in data units: centre, semi-axes and the orientation of the
    /// first semi-axis (radians, counter-clockwise from +x). Drawn as a
    /// 72-gon so that it is exact under any transform, equal aspect or not.
    pub fn ellipse(&mut self, center: (f64, f64), semi_a: f64, semi_b: f64, orientation: f64, style: &Style) {
        let (s, c) = orientation.sin_cos();
        let pts: Vec<(f64, f64)> = (0..72)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 72.0;
                let (u, v) = (semi_a * t.cos(), semi_b * t.sin());
                (center.0 + c * u - s * v, center.1 + s * u + c * v)
            })
            .collect();
        self.polygon(&pts, style);
    }

    /// Text at a data point, offset by `(dx, dy)` pixels.
    pub fn text(
        &mut self,
        at: (f64, f64),
        offset_px: (f64, f64),
        text: &str,
        size_px: f64,
        anchor: Anchor,
        color: &str,
    ) {
        let (px, py) = self.xf.apply(at.0, at.1);
        self.text_px((px + offset_px.0, py + offset_px.1), text, size_px, anchor, color);
    }

    /// Text at a pixel point.
    pub fn text_px(&mut self, at: (f64, f64), text: &str, size_px: f64, anchor: Anchor, color: &str) {
        let _ = writeln!(
            self.body,
            "<text x=\"{}\" y=\"{}\" font-size=\"{}\" text-anchor=\"{}\" fill=\"{}\">{}</text>",
            num(at.0),
            num(at.1),
            num(size_px),
            anchor.as_str(),
            escape(color),
            escape(text)
        );
    }

    /// A marker of `size_px` (diameter) at a data point.
    pub fn marker(&mut self, at: (f64, f64), marker: Marker, size_px: f64, style: &Style) {
        let (px, py) = self.xf.apply(at.0, at.1);
        self.marker_px((px, py), marker, size_px, style);
    }

    /// A marker at a pixel point.
    pub fn marker_px(&mut self, at: (f64, f64), marker: Marker, size_px: f64, style: &Style) {
        let r = size_px / 2.0;
        let (x, y) = at;
        let circle = |body: &mut String, st: &Style| {
            let _ = writeln!(body, "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" {}/>", num(x), num(y), num(r), st.attrs());
        };
        let seg = |body: &mut String, a: (f64, f64), b: (f64, f64), st: &Style| {
            let _ = writeln!(
                body,
                "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" {}/>",
                num(a.0),
                num(a.1),
                num(b.0),
                num(b.1),
                st.attrs()
            );
        };
        match marker {
            Marker::Dot => circle(&mut self.body, style),
            Marker::Ring => {
                let mut st = style.clone();
                st.fill = "none".into();
                circle(&mut self.body, &st);
            }
            Marker::Square => {
                let _ = writeln!(
                    self.body,
                    "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" {}/>",
                    num(x - r),
                    num(y - r),
                    num(size_px),
                    num(size_px),
                    style.attrs()
                );
            }
            Marker::Cross => {
                let d = r * std::f64::consts::FRAC_1_SQRT_2;
                seg(&mut self.body, (x - d, y - d), (x + d, y + d), style);
                seg(&mut self.body, (x - d, y + d), (x + d, y - d), style);
            }
            Marker::CircledCross => {
                let mut st = style.clone();
                st.fill = "none".into();
                circle(&mut self.body, &st);
                seg(&mut self.body, (x - r, y), (x + r, y), &st);
                seg(&mut self.body, (x, y - r), (x, y + r), &st);
            }
            Marker::Triangle { heading } => {
                // In pixel space y points down, so a data heading h is -h on screen.
                let corner = |a: f64, len: f64| (x + len * a.cos(), y - len * a.sin());
                let tip = corner(heading, 1.4 * r);
                let left = corner(heading + 2.5, r);
                let right = corner(heading - 2.5, r);
                let _ = writeln!(
                    self.body,
                    "<polygon points=\"{},{} {},{} {},{}\" {}/>",
                    num(tip.0),
                    num(tip.1),
                    num(left.0),
                    num(left.1),
                    num(right.0),
                    num(right.1),
                    style.attrs()
                );
            }
        }
    }

    /// A frame around the plot area, with ticks and labels at "nice" steps
    /// on both axes and the axis labels.
    pub fn axes(&mut self, x_label: &str, y_label: &str) {
        let (x_lo, x_hi, y_lo, y_hi) = self.range;
        let xs = nice_step(x_hi - x_lo, 8);
        let ys = nice_step(y_hi - y_lo, 8);
        self.axes_with(
            x_label,
            y_label,
            &ticks(x_lo, x_hi, xs),
            &ticks(y_lo, y_hi, ys),
            tick_decimals(xs),
            tick_decimals(ys),
        );
    }

    /// As [`Canvas::axes`] with the given ticks and label decimals.
    pub fn axes_with(
        &mut self,
        x_label: &str,
        y_label: &str,
        x_ticks: &[f64],
        y_ticks: &[f64],
        x_decimals: usize,
        y_decimals: usize,
    ) {
        let labels_x: Vec<(f64, String)> = x_ticks.iter().map(|&t| (t, fixed(t, x_decimals))).collect();
        self.axes_labelled(x_label, y_label, &labels_x, y_ticks, y_decimals);
    }

    /// As [`Canvas::axes_with`] with explicit x tick labels (for categorical axes).
    pub fn axes_labelled(
        &mut self,
        x_label: &str,
        y_label: &str,
        x_ticks: &[(f64, String)],
        y_ticks: &[f64],
        y_decimals: usize,
    ) {
        self.axes_grid(x_label, y_label, x_ticks, y_ticks, y_decimals, XGrid::Lines);
    }

    /// As [`Canvas::axes_labelled`]; `x_grid` says whether vertical grid
    /// lines are drawn at the x ticks (not under bars).
    pub fn axes_grid(
        &mut self,
        x_label: &str,
        y_label: &str,
        x_ticks: &[(f64, String)],
        y_ticks: &[f64],
        y_decimals: usize,
        x_grid: XGrid,
    ) {
        let (left, top, right, bottom) = self.area;
        let grid = Style::stroke("#e6e6e6", 1.0);
        let tick = Style::stroke("#333333", 1.0);
        self.begin_group("axes");
        for (t, label) in x_ticks {
            let (px, _) = self.xf.apply(*t, 0.0);
            if x_grid == XGrid::Lines {
                self.line_px((px, top), (px, bottom), &grid);
            }
            self.line_px((px, bottom), (px, bottom + 5.0), &tick);
            self.text_px((px, bottom + 19.0), label, 12.0, Anchor::Middle, "#333333");
        }
        for t in y_ticks {
            let (_, py) = self.xf.apply(0.0, *t);
            self.line_px((left, py), (right, py), &grid);
            self.line_px((left - 5.0, py), (left, py), &tick);
            self.text_px((left - 8.0, py + 4.0), &fixed(*t, y_decimals), 12.0, Anchor::End, "#333333");
        }
        let _ = writeln!(
            self.body,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" stroke=\"#333333\" fill=\"none\" stroke-width=\"1.00\"/>",
            num(left),
            num(top),
            num(right - left),
            num(bottom - top)
        );
        self.text_px(((left + right) / 2.0, bottom + 42.0), x_label, 14.0, Anchor::Middle, "#000000");
        let (yx, yy) = (left - 48.0, (top + bottom) / 2.0);
        let _ = writeln!(
            self.body,
            "<text x=\"{}\" y=\"{}\" font-size=\"14.00\" text-anchor=\"middle\" fill=\"#000000\" transform=\"rotate(-90 {} {})\">{}</text>",
            num(yx),
            num(yy),
            num(yx),
            num(yy),
            escape(y_label)
        );
        self.end_group();
    }

    /// A title centred above the plot area.
    pub fn title(&mut self, title: &str) {
        let (left, top, right, _) = self.area;
        self.text_px(((left + right) / 2.0, top - 18.0), title, 16.0, Anchor::Middle, "#000000");
    }

    /// A legend box whose top-left corner is at pixel `at`.
    pub fn legend(&mut self, at: (f64, f64), entries: &[LegendEntry]) {
        let row = 20.0;
        let longest = entries.iter().map(|e| e.label.chars().count()).max().unwrap_or(0) as f64;
        let w = 44.0 + 6.6 * longest;
        let h = 10.0 + row * entries.len() as f64;
        self.begin_group("legend");
        let _ = writeln!(
            self.body,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" stroke=\"#999999\" fill=\"#ffffff\" fill-opacity=\"0.900\" stroke-width=\"1.00\"/>",
            num(at.0),
            num(at.1),
            num(w),
            num(h)
        );
        for (i, e) in entries.iter().enumerate() {
            let y = at.1 + 15.0 + row * i as f64;
            match e.marker {
                Some(m) => self.marker_px((at.0 + 18.0, y), m, 10.0, &e.style),
                None => self.line_px((at.0 + 6.0, y), (at.0 + 30.0, y), &e.style),
            }
            self.text_px((at.0 + 38.0, y + 4.0), &e.label, 12.0, Anchor::Start, "#000000");
        }
        self.end_group();
    }

    /// The finished document.
    pub fn finish(self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" font-family=\"Helvetica, Arial, sans-serif\">",
            fixed(self.width, 0),
            fixed(self.height, 0),
            fixed(self.width, 0),
            fixed(self.height, 0)
        );
        let _ = writeln!(
            out,
            "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>",
            fixed(self.width, 0),
            fixed(self.height, 0)
        );
        out.push_str(&self.body);
        out.push_str("</svg>\n");
        out
    }
}

fn span(r: (f64, f64)) -> f64 {
    let s = r.1 - r.0;
    if s > 0.0 && s.is_finite() { s } else { 1.0 }
}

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

/// A line (or grouped-bar) chart with error bars: the figure plots of SPEC §8.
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
    fn fit_y(&self, all: &[(f64, f64, f64)]) -> (f64, f64) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_fixed_and_never_negative_zero() {
        assert_eq!(num(1.0), "1.00");
        assert_eq!(num(-0.001), "0.00");
        assert_eq!(num(-1.256), "-1.26");
        assert_eq!(fixed(f64::NAN, 2), "0");
        assert_eq!(fixed(2.5, 0), "2");
    }

    #[test]
    fn nice_steps_and_ticks() {
        assert_eq!(nice_step(100.0, 10), 10.0);
        assert_eq!(nice_step(60.0, 8), 10.0);
        assert_eq!(nice_step(1.0, 5), 0.2);
        assert_eq!(nice_step(0.0, 5), 1.0);
        assert_eq!(ticks(-3.0, 21.0, 10.0), vec![0.0, 10.0, 20.0]);
        assert_eq!(tick_decimals(0.2), 1);
        assert_eq!(tick_decimals(5.0), 0);
    }

    #[test]
    fn equal_aspect_has_one_scale() {
        let c = Canvas::new_equal_aspect(800.0, 600.0, Margins::default(), (0.0, 10.0), (0.0, 40.0));
        let t = c.transform();
        assert!((t.sx - t.sy).abs() < 1e-12);
        let (x_lo, x_hi, y_lo, y_hi) = c.data_range();
        assert!(x_lo < 0.0 && x_hi > 10.0);
        assert!((y_lo - 0.0).abs() < 1e-9 && (y_hi - 40.0).abs() < 1e-9);
        // Data y grows upward on screen.
        assert!(t.apply(0.0, 40.0).1 < t.apply(0.0, 0.0).1);
    }

    #[test]
    fn output_is_deterministic_and_escaped() {
        let draw = || {
            let mut c = Canvas::new(100.0, 100.0, Margins::default(), (0.0, 1.0), (0.0, 1.0));
            c.circle((0.5, 0.5), 3.0, &Style::fill("red"));
            c.ellipse((0.5, 0.5), 0.2, 0.1, 0.3, &Style::stroke("blue", 1.0));
            c.text((0.1, 0.1), (0.0, 0.0), "a < b & c", 10.0, Anchor::Start, "black");
            c.marker((0.2, 0.2), Marker::Triangle { heading: 1.0 }, 8.0, &Style::fill("orange"));
            c.finish()
        };
        let a = draw();
        assert_eq!(a, draw());
        assert!(a.starts_with("<svg "));
        assert!(a.contains("a &lt; b &amp; c"));
        assert!(a.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn line_chart_has_series_error_bars_and_legend() {
        let chart = LineChart {
            title: "Figure 4-5".into(),
            x_label: "plan".into(),
            y_label: "success [%]".into(),
            x_axis: XAxis::Categorical(vec!["standard".into(), "greedy".into(), "direct".into()]),
            y_range: Some((0.0, 100.0)),
            y_bounds: None,
            bars: false,
            notes: Vec::new(),
            series: vec![
                Series {
                    name: "POS".into(),
                    color: None,
                    marker: Some(Marker::Triangle { heading: std::f64::consts::FRAC_PI_2 }),
                    points: vec![(0.0, 50.0, 3.0), (1.0, 40.0, 3.0), (2.0, 30.0, 2.0)],
                },
                Series {
                    name: "NAPS".into(),
                    color: None,
                    marker: None,
                    points: vec![(0.0, 60.0, 3.0), (1.0, 45.0, 0.0), (2.0, 35.0, 2.0)],
                },
            ],
        };
        let svg = chart.render(640.0, 480.0);
        assert!(svg.contains("Figure 4-5"));
        assert!(svg.contains("series-0") && svg.contains("series-1"));
        assert!(svg.contains(">NAPS<") && svg.contains(">greedy<"));
        // Two series × (3 points − one without error) error bars, each 3 lines.
        assert_eq!(svg.matches("stroke-width=\"1.20\"").count(), 5 * 3);
        // Three triangles on the POS line, one in the legend.
        assert_eq!(svg.matches("<polygon").count(), 4);
        let numeric = LineChart { x_axis: XAxis::Numeric, y_range: None, ..chart.clone() };
        let svg2 = numeric.render(640.0, 480.0);
        assert!(svg2.contains("<polyline"));
        assert_eq!(svg2, numeric.render(640.0, 480.0));
        // Bars: one rectangle per point, no lines; error bars stay.
        let bars = LineChart { bars: true, ..chart };
        let svg3 = bars.render(640.0, 480.0);
        assert!(!svg3.contains("<polyline"));
        // 6 bars + the legend box, the plot frame and two legend squares.
        assert_eq!(svg3.matches("<rect").count(), 1 + 6 + 1 + 1 + 2);
        assert_eq!(svg3.matches("stroke-width=\"1.20\"").count(), 5 * 3);
    }

    #[test]
    fn fitted_y_range_respects_bounds_and_notes_add_height() {
        let chart = LineChart {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            x_axis: XAxis::Numeric,
            y_range: None,
            y_bounds: Some((0.0, 100.0)),
            bars: false,
            notes: vec!["word ".repeat(60)],
            series: vec![Series {
                name: "a".into(),
                color: Some("#123456".into()),
                marker: None,
                points: vec![(0.0, 95.0, 10.0), (1.0, 3.0, 10.0)],
            }],
        };
        assert_eq!(chart.fit_y(&chart.series[0].points), (0.0, 100.0));
        let svg = chart.render(600.0, 400.0);
        // 300 characters at ~93 per line: 4 lines of notes, each 15 px.
        assert_eq!(wrap(&chart.notes[0], 93).len(), 4);
        assert!(svg.contains("height=\"470\""), "{}", &svg[..200]);
        assert!(svg.contains("#123456"));
        // The error bar of 95 ± 10 is clipped at 100 %: nothing of the series
        // is drawn above the plot area (top margin 50 px), and the clipped
        // end has no cap; 3 ± 10 is clipped at 0 %: two lines each.
        let series = &svg[svg.find("<g id=\"series-0\">").unwrap_or(0)..svg.find("<g id=\"legend\">").unwrap_or(0)];
        for attr in ["y1=\"", "y2=\""] {
            for part in series.split(attr).skip(1) {
                let y: f64 = part.split('"').next().and_then(|v| v.parse().ok()).unwrap_or(-1.0);
                assert!(y >= 50.0 - 1e-9, "{attr}{y}");
            }
        }
        assert_eq!(series.matches("stroke-width=\"1.20\"").count(), 2 + 2);
    }

    #[test]
    fn wrap_breaks_at_spaces() {
        assert_eq!(wrap("aa bb cc", 5), vec!["aa bb", "cc"]);
        assert_eq!(wrap("  ", 5), Vec::<String>::new());
        assert_eq!(wrap("abcdefgh ij", 4), vec!["abcdefgh", "ij"]);
    }

    #[test]
    fn legend_avoids_the_data() {
        // Data high on the right: the legend must not go top right.
        let chart = LineChart {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            x_axis: XAxis::Numeric,
            y_range: Some((0.0, 100.0)),
            y_bounds: None,
            bars: false,
            notes: Vec::new(),
            series: vec![Series {
                name: "series".into(),
                color: None,
                marker: None,
                points: (0..=10).map(|i| (f64::from(i), 10.0 * f64::from(i), 2.0)).collect(),
            }],
        };
        let svg = chart.render(640.0, 480.0);
        let legend = &svg[svg.find("<g id=\"legend\">").unwrap_or(0)..];
        let x: f64 =
            legend.split("x=\"").nth(1).and_then(|s| s.split('"').next()).and_then(|s| s.parse().ok()).unwrap_or(-1.0);
        assert!(x < 200.0, "legend at x = {x}");
    }
}
