//! Figures as SVG, drawn with `plotters` (SVG backend, line series, no
//! font feature).
//!
//! Without a font feature plotters lays text out with its built-in
//! estimate (0.7 em per byte, `plotters::style::font::naive`) and the SVG
//! backend writes each label as a `<text>` element with an anchor, which
//! the viewer sets in its own sans-serif. So no font file is read or
//! shipped, a fresh machine without fonts draws the same bytes, and the
//! estimate only affects how much room the label areas and the legend
//! box get; the sizes below leave that room.
//!
//! Output is deterministic: coordinates are whole pixels, colours come in
//! a fixed order, and long lines are decimated by a fixed rule.

use anyhow::anyhow;
use plotters::prelude::*;

/// One line of a panel, in plot coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PanelData {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// x is time: the axis spans the data exactly, without margins.
    pub x_is_time: bool,
    pub series: Vec<Series>,
}

const WIDTH: u32 = 900;
const PANEL_HEIGHT: u32 = 300;
const TITLE_HEIGHT: u32 = 40;

/// Points kept per line: twice the plot's width in pixels keeps every
/// pixel column's extremes, and a 12 s run at 1 ms (12 001 samples) stays
/// a ~15 kB polyline.
pub const MAX_POINTS: usize = 1600;

/// Okabe-Ito colours: distinguishable with the common colour-vision
/// deficiencies, and in print.
const COLOURS: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// Reduces a line to at most `max_points` points, keeping its first and
/// last points and, in each of equal index buckets, the points of least
/// and greatest y in their original order: peaks and chattering bands
/// survive, unlike with every-k-th sampling.
pub fn decimate(points: &[(f64, f64)], max_points: usize) -> Vec<(f64, f64)> {
    let n = points.len();
    if n <= max_points || max_points < 4 {
        return points.to_vec();
    }
    let inner = &points[1..n - 1];
    let buckets = (max_points - 2) / 2;
    let mut out = Vec::with_capacity(max_points);
    out.push(points[0]);
    for b in 0..buckets {
        let chunk = &inner[b * inner.len() / buckets..(b + 1) * inner.len() / buckets];
        if chunk.is_empty() {
            continue;
        }
        let (mut lo, mut hi) = (0, 0);
        for (k, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = k;
            }
            if p.1 > chunk[hi].1 {
                hi = k;
            }
        }
        out.push(chunk[lo.min(hi)]);
        if lo != hi {
            out.push(chunk[lo.max(hi)]);
        }
    }
    out.push(points[n - 1]);
    out
}

/// The range of `values` with 5 % margins; a flat line gets a unit-sized
/// (or 10 %) band so that the axis still has ticks.
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()).max(1.0) {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// A tick label for an axis spanning `span`: enough decimals to tell
/// ticks about a fifth of the span apart, trailing zeros dropped, and no
/// "-0" for a tick that lands a rounding error below zero.
fn tick_label(v: f64, span: f64) -> String {
    let decimals =
        (3 - span.abs().max(f64::MIN_POSITIVE).log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".to_string()
    } else {
        s
    }
}

/// The corner for the legend where the lines pass least: the one whose
/// quarter-sized box holds the fewest points.
fn legend_corner(panel: &PanelData, x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let count = |right: bool, upper: bool| {
        let fx = |v: f64| (v - x.0) / (x.1 - x.0);
        let fy = |v: f64| (v - y.0) / (y.1 - y.0);
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(px, py)| {
                let (u, w) = (fx(*px), fy(*py));
                (if right { u >= 0.6 } else { u <= 0.4 })
                    && (if upper { w >= 0.65 } else { w <= 0.35 })
            })
            .count()
    };
    corners
        .into_iter()
        .enumerate()
        // Fewest points; on a tie, the earlier corner (upper right first).
        .min_by_key(|(k, c)| (count(c.1, c.2), *k))
        .map(|(_, c)| c.0)
        .unwrap_or(SeriesLabelPosition::UpperRight)
}

/// Draws a figure: its title, then its panels stacked top to bottom.
pub fn figure_svg(title: &str, panels: &[PanelData]) -> anyhow::Result<String> {
    let mut svg = String::new();
    {
        let height = TITLE_HEIGHT + PANEL_HEIGHT * panels.len() as u32;
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let body = root
            .titled(title, ("sans-serif", 22))
            .map_err(|e| anyhow!("{e}"))?;
        for (area, panel) in body.split_evenly((panels.len(), 1)).iter().zip(panels) {
            draw_panel(area, panel).map_err(|e| anyhow!("panel {:?}: {e}", panel.title))?;
        }
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    Ok(svg)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &PanelData,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let all = || panel.series.iter().flat_map(|s| s.points.iter());
    let x = padded_range(all().map(|p| p.0));
    // Time axes start and end with the data; only value axes get margins.
    let x = if panel.x_is_time {
        let (lo, hi) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
        if lo < hi {
            (lo, hi)
        } else {
            x
        }
    } else {
        x
    };
    let y = padded_range(all().map(|p| p.1));
    let x_tick = |v: &f64| tick_label(*v, x.1 - x.0);
    let y_tick = |v: &f64| tick_label(*v, y.1 - y.0);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 17))
        .margin(8)
        .margin_right(20)
        .x_label_area_size(42)
        .y_label_area_size(78)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(210, 210, 210))
        .x_labels(10)
        .y_labels(6)
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .draw()?;
    for (i, s) in panel.series.iter().enumerate() {
        let style = ShapeStyle {
            color: COLOURS[i % COLOURS.len()].to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), style))?
            .label(s.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
    }
    chart
        .configure_series_labels()
        .position(legend_corner(panel, x, y))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(160, 160, 160))
        .label_font(("sans-serif", 14))
        .margin(12)
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_ends_and_extremes_and_bounds_the_length() {
        let points: Vec<(f64, f64)> = (0..12_001)
            .map(|k| {
                let t = k as f64 * 1e-3;
                // A chattering band (±1 every sample) on a slow sine, with
                // one narrow spike.
                let spike = if k == 7_777 { 50.0 } else { 0.0 };
                (t, (t).sin() + if k % 2 == 0 { 1.0 } else { -1.0 } + spike)
            })
            .collect();
        let d = decimate(&points, MAX_POINTS);
        assert!(d.len() <= MAX_POINTS, "{}", d.len());
        assert_eq!(d.first(), points.first());
        assert_eq!(d.last(), points.last());
        assert!(d.contains(&points[7_777]), "the spike survives");
        let max = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(max(&d), max(&points));
        assert_eq!(min(&d), min(&points));
        // Time order is kept.
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        // Short lines are left alone.
        assert_eq!(decimate(&points[..100], MAX_POINTS), points[..100].to_vec());
    }

    #[test]
    fn tick_labels() {
        assert_eq!(tick_label(2.0, 12.0), "2");
        assert_eq!(tick_label(0.30000000000000004, 1.2), "0.3");
        assert_eq!(tick_label(-1e-17, 0.4), "0");
        assert_eq!(tick_label(-0.05, 0.3), "-0.05");
        assert_eq!(tick_label(2000.0, 3300.0), "2000");
        assert_eq!(tick_label(0.0125, 0.04), "0.0125");
    }

    #[test]
    fn flat_lines_get_a_usable_range() {
        assert_eq!(padded_range([0.0, 0.0].into_iter()), (-1.0, 1.0));
        let (lo, hi) = padded_range([2.0, 2.0].into_iter());
        assert!(lo < 2.0 && hi > 2.0);
        let (lo, hi) = padded_range([0.0, 10.0].into_iter());
        assert_eq!((lo, hi), (-0.5, 10.5));
    }

    #[test]
    fn svg_has_title_axes_ticks_and_legend_and_is_deterministic() {
        let panel = PanelData {
            title: "(a) Trolley position".into(),
            x_label: "t (s)".into(),
            y_label: "x (m)".into(),
            x_is_time: true,
            series: vec![
                Series {
                    label: "x".into(),
                    points: (0..=100)
                        .map(|k| (k as f64 * 0.1, (k as f64 * 0.1).tanh()))
                        .collect(),
                },
                Series {
                    label: "x_ref".into(),
                    points: vec![(0.0, 0.0), (10.0, 1.0)],
                },
            ],
        };
        let a = figure_svg("Fig. 4.3: test", &[panel.clone(), panel.clone()]).unwrap();
        let b = figure_svg("Fig. 4.3: test", &[panel.clone(), panel]).unwrap();
        assert_eq!(a, b);
        // The SVG backend writes each label as <text …>\nLABEL\n</text>.
        let texts: Vec<&str> = a
            .split("<text")
            .skip(1)
            .filter_map(|t| Some(t[t.find('>')? + 1..t.find("</text>")?].trim()))
            .collect();
        for text in [
            "Fig. 4.3: test",
            "(a) Trolley position",
            "t (s)",
            "x (m)",
            "x",
            "x_ref",
            "0.4",
            "10",
        ] {
            assert!(texts.contains(&text), "{text:?} missing from {texts:?}");
        }
        // Two lines per panel, each with its legend sample.
        assert!(a.matches("<polyline").count() >= 8);
    }
}
