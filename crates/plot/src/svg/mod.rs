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
//!
//! This file holds the primitives (number formatting, styles, markers,
//! ticks); `canvas.rs` the [`Canvas`], `chart.rs` the [`LineChart`].

use std::fmt::Write as _;

mod canvas;
mod chart;
#[cfg(test)]
mod tests;

pub use canvas::Canvas;
pub use chart::{LineChart, PALETTE, Series, XAxis, wrap};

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
