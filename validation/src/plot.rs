//! Plot helpers over `plotters` (bitmap PNG/GIF backend, text through `ab_glyph` with the
//! bundled DejaVu Sans, so no system font libraries are needed).

use std::path::Path;
use std::sync::Once;

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

/// DejaVu Sans (Bitstream Vera / DejaVu licence, see `assets/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers the bundled font as `sans-serif` (idempotent).
pub fn init_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            panic!("bundled font does not parse");
        }
    });
}

/// A colour palette (colour-blind friendly, Okabe–Ito).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// Solid line of the given width.
    Line(u32),
    /// Dashed line (drawn as short segments).
    Dashed,
    /// Circle markers of the given size.
    Points(u32),
}

/// One data series.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub style: Style,
}

impl Series {
    /// A solid line.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Series {
        Series {
            label: label.into(),
            points,
            color,
            style: Style::Line(2),
        }
    }
    /// A dashed line.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Series {
        Series {
            label: label.into(),
            points,
            color,
            style: Style::Dashed,
        }
    }
    /// Markers.
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Series {
        Series {
            label: label.into(),
            points,
            color,
            style: Style::Points(4),
        }
    }
}

/// Axis scaling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    #[default]
    Linear,
    /// Log10 (values ≤ 0 are dropped).
    Log,
}

/// One chart panel.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub x_scale: Scale,
    pub y_scale: Scale,
    /// Vertical marker lines (x, label).
    pub vlines: Vec<(f64, String)>,
    /// Horizontal marker lines (y, label).
    pub hlines: Vec<(f64, String)>,
    /// Put the legend in the upper-left corner (default upper right).
    pub legend_left: bool,
}

impl Panel {
    /// A panel with title and axis labels.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Panel {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Panel::default()
        }
    }
    /// Adds a series.
    #[must_use]
    pub fn with(mut self, s: Series) -> Panel {
        self.series.push(s);
        self
    }
}

fn data_range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (1e-3, 1.0) } else { (0.0, 1.0) };
    }
    if log {
        let (l, h) = (lo.log10().floor(), hi.log10().ceil());
        let h = if h <= l { l + 1.0 } else { h };
        return (10f64.powf(l), 10f64.powf(h));
    }
    if (hi - lo).abs() < 1e-12 * (1.0 + hi.abs()) {
        let d = if hi.abs() > 0.0 { 0.1 * hi.abs() } else { 1.0 };
        return (lo - d, hi + d);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn e<E: std::fmt::Debug>(err: E) -> anyhow::Error {
    anyhow!("plotting: {err:?}")
}

/// Draws the panels on a grid of `rows × cols` into a PNG of `size` pixels.
pub fn draw_panels(
    path: &Path,
    size: (u32, u32),
    rows: usize,
    cols: usize,
    panels: &[Panel],
) -> Result<()> {
    init_fonts();
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let areas = root.split_evenly((rows, cols));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Tick label of a log axis: `1e-6`, `2e-6`, `5e-3` (plotters' default prints the computed
/// tick values, e.g. `2.0000000004e-6`).
#[must_use]
pub fn log_tick(v: &f64) -> String {
    if !(v.is_finite() && *v > 0.0) {
        return format!("{v}");
    }
    let exp = v.log10().floor();
    let mant = v / 10f64.powf(exp);
    // Rounding can give 10.0 (v just below a power of ten).
    let (mant, exp) = if (mant - 10.0).abs() < 1e-6 {
        (1.0, exp + 1.0)
    } else {
        (mant, exp)
    };
    if (mant - mant.round()).abs() < 1e-6 {
        format!("{}e{}", mant.round() as i64, exp as i64)
    } else {
        format!("{mant:.1}e{}", exp as i64)
    }
}

/// Draws one panel into a drawing area.
pub fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let xlog = p.x_scale == Scale::Log;
    let ylog = p.y_scale == Scale::Log;
    let xr = p.x_range.unwrap_or_else(|| {
        data_range(
            p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)),
            xlog,
        )
    });
    let yr = p.y_range.unwrap_or_else(|| {
        data_range(
            p.series
                .iter()
                .flat_map(|s| s.points.iter().map(|q| q.1))
                .chain(p.hlines.iter().map(|h| h.0)),
            ylog,
        )
    });
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&p.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(65);
    macro_rules! body {
        ($chart:expr, $fx:expr, $fy:expr) => {{
            let mut chart = $chart;
            let mut mesh = chart.configure_mesh();
            mesh.x_desc(&p.x_label)
                .y_desc(&p.y_label)
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 14))
                .light_line_style(RGBColor(235, 235, 235));
            if xlog {
                mesh.x_label_formatter(&log_tick);
            }
            if ylog {
                mesh.y_label_formatter(&log_tick);
            }
            mesh.draw().map_err(e)?;
            let fx = $fx;
            let fy = $fy;
            for (x, label) in &p.vlines {
                let c = RGBColor(120, 120, 120);
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(fx(*x), fy(yr.0)), (fx(*x), fy(yr.1))],
                        6,
                        4,
                        c.stroke_width(1),
                    ))
                    .map_err(e)?;
                if !label.is_empty() {
                    chart
                        .draw_series(std::iter::once(Text::new(
                            label.clone(),
                            (fx(*x), fy(yr.1)),
                            ("sans-serif", 12).into_font().color(&c),
                        )))
                        .map_err(e)?;
                }
            }
            for (y, label) in &p.hlines {
                let c = RGBColor(120, 120, 120);
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(fx(xr.0), fy(*y)), (fx(xr.1), fy(*y))],
                        6,
                        4,
                        c.stroke_width(1),
                    ))
                    .map_err(e)?;
                if !label.is_empty() {
                    chart
                        .draw_series(std::iter::once(Text::new(
                            label.clone(),
                            (fx(xr.0), fy(*y)),
                            ("sans-serif", 12).into_font().color(&c),
                        )))
                        .map_err(e)?;
                }
            }
            let mut any_label = false;
            for s in &p.series {
                let pts: Vec<_> = s
                    .points
                    .iter()
                    .filter(|q| q.0.is_finite() && q.1.is_finite())
                    .filter(|q| (!xlog || q.0 > 0.0) && (!ylog || q.1 > 0.0))
                    .map(|q| (fx(q.0), fy(q.1)))
                    .collect();
                let c = s.color;
                let anno = match s.style {
                    Style::Line(w) => chart
                        .draw_series(LineSeries::new(pts, c.stroke_width(w)))
                        .map_err(e)?,
                    Style::Dashed => chart
                        .draw_series(DashedLineSeries::new(pts, 8, 5, c.stroke_width(2)))
                        .map_err(e)?,
                    Style::Points(r) => chart
                        .draw_series(pts.into_iter().map(|q| Circle::new(q, r, c.filled())))
                        .map_err(e)?,
                };
                if !s.label.is_empty() {
                    any_label = true;
                    let style = s.style;
                    // A legend sample is a solid stroke: name the dashed series' style.
                    let text = if matches!(style, Style::Dashed) {
                        format!("{} (dashed)", s.label)
                    } else {
                        s.label.clone()
                    };
                    anno.label(text).legend(move |(x, y)| match style {
                        Style::Points(r) => Circle::new((x + 10, y), r, c.filled()).into_dyn(),
                        _ => PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                            .into_dyn(),
                    });
                }
            }
            if any_label {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(180, 180, 180))
                    .label_font(("sans-serif", 12))
                    .position(if p.legend_left {
                        SeriesLabelPosition::UpperLeft
                    } else {
                        SeriesLabelPosition::UpperRight
                    })
                    .draw()
                    .map_err(e)?;
            }
        }};
    }
    match (xlog, ylog) {
        (false, false) => body!(
            builder
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(e)?,
            |x: f64| x,
            |y: f64| y
        ),
        (true, false) => body!(
            builder
                .build_cartesian_2d((xr.0..xr.1).log_scale(), yr.0..yr.1)
                .map_err(e)?,
            |x: f64| x,
            |y: f64| y
        ),
        (false, true) => body!(
            builder
                .build_cartesian_2d(xr.0..xr.1, (yr.0..yr.1).log_scale())
                .map_err(e)?,
            |x: f64| x,
            |y: f64| y
        ),
        (true, true) => body!(
            builder
                .build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())
                .map_err(e)?,
            |x: f64| x,
            |y: f64| y
        ),
    }
    Ok(())
}

/// Converts an `anyhow`-incompatible plotters error (for callers drawing directly).
pub fn perr<E: std::fmt::Debug>(err: E) -> anyhow::Error {
    e(err)
}

#[cfg(test)]
mod tests {
    use super::log_tick;

    #[test]
    fn log_ticks_are_short() {
        assert_eq!(log_tick(&2.0000000004e-6), "2e-6");
        assert_eq!(log_tick(&1e-15), "1e-15");
        assert_eq!(log_tick(&9.999999999e-4), "1e-3");
        assert_eq!(log_tick(&2.5e3), "2.5e3");
        assert_eq!(log_tick(&1.0), "1e0");
    }
}
