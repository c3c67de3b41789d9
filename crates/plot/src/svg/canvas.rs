//! [`Canvas`]: a drawing surface with a data→pixel transform, and the
//! primitives it draws (lines, polylines, markers, ellipses, text, axes,
//! legends).

use super::{
    Anchor, LegendEntry, Margins, Marker, Style, Transform, XGrid, escape, fixed, nice_step, num, tick_decimals, ticks,
};
use std::fmt::Write as _;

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
