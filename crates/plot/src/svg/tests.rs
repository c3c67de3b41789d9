//! The SVG writer's tests: number formatting, ticks, canvases, charts.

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
