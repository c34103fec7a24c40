//! PNG line plots (work-precision diagrams, profiles) rendered with plotters into an in-memory RGB
//! buffer, encoded as PNG and written atomically. Text uses the DejaVu Sans font embedded from
//! `assets/DejaVuSans.ttf`, so no system fonts are needed.

use super::atomic::write_atomic;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::io;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/DejaVuSans.ttf"
));
static REGISTER: Once = Once::new();

fn ensure_font() {
    REGISTER.call_once(|| {
        if register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            panic!("embedded DejaVuSans.ttf is not a valid font");
        }
    });
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A polyline through the points in the given order.
    Line,
    /// A filled circle at each point.
    Markers,
    /// Both.
    LineMarkers,
}

/// One named series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
}

impl Series {
    pub fn new(name: &str, points: Vec<(f64, f64)>, style: Style) -> Self {
        Series {
            name: name.to_string(),
            points,
            style,
        }
    }
}

/// Image size in pixels.
pub const WIDTH: u32 = 1000;
pub const HEIGHT: u32 = 700;

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn other<E: std::fmt::Display>(e: E) -> io::Error {
    io::Error::other(format!("plot: {e}"))
}

/// Data range of the usable values, padded; on a log axis only positive values count.
fn axis_range(values: impl Iterator<Item = f64>, log: bool) -> io::Result<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "plot: no finite (positive, on a log axis) values to plot",
        ));
    }
    if log {
        let (l, h) = (lo.log10(), hi.log10());
        let pad = if h > l { 0.05 * (h - l) } else { 0.5 };
        Ok((10f64.powf(l - pad), 10f64.powf(h + pad)))
    } else {
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else if lo != 0.0 {
            0.1 * lo.abs()
        } else {
            1.0
        };
        Ok((lo - pad, hi + pad))
    }
}

fn usable(p: &(f64, f64), log_x: bool, log_y: bool) -> bool {
    p.0.is_finite() && p.1.is_finite() && (!log_x || p.0 > 0.0) && (!log_y || p.1 > 0.0)
}

macro_rules! draw_chart {
    ($root:expr, $title:expr, $xl:expr, $yl:expr, $series:expr, $xr:expr, $yr:expr, $lx:expr, $ly:expr, $xspan:expr, $yspan:expr) => {{
        let mut chart = ChartBuilder::on($root)
            .caption($title, ("sans-serif", 28))
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .build_cartesian_2d($xr, $yr)
            .map_err(other)?;
        chart
            .configure_mesh()
            .x_desc($xl)
            .y_desc($yl)
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 22))
            .x_label_formatter(&|v| fmt_tick(*v, $xspan))
            .y_label_formatter(&|v| fmt_tick(*v, $yspan))
            .draw()
            .map_err(other)?;
        for (i, s) in $series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| usable(p, $lx, $ly))
                .collect();
            let with_line = matches!(s.style, Style::Line | Style::LineMarkers);
            let with_markers = matches!(s.style, Style::Markers | Style::LineMarkers);
            if with_line {
                let ann = chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                    .map_err(other)?;
                ann.label(s.name.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
                });
            }
            if with_markers {
                let ann = chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                    .map_err(other)?;
                if !with_line {
                    ann.label(s.name.as_str())
                        .legend(move |(x, y)| Circle::new((x + 12, y), 4, color.filled()));
                }
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 18))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(other)?;
    }};
}

/// A tick label with enough significant digits to tell ticks `span / 10` apart (linear axes;
/// `span` = 0 for log axes).
fn fmt_tick(v: f64, span: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        return "0".to_string();
    }
    // Digits after the leading one needed to resolve span/10 at this magnitude.
    let extra = if span > 0.0 && span.is_finite() {
        ((a / (0.1 * span)).log10().ceil().max(0.0) as usize).min(12)
    } else {
        0
    };
    if (1e-3..1e4).contains(&a) && extra <= 4 {
        let decimals = (extra as i32 - a.log10().floor() as i32).clamp(0, 8) as usize;
        let s = format!("{v:.*}", decimals.max(if a < 1.0 { 4 } else { 0 }).min(8));
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        s
    } else {
        format!("{v:.*e}", extra.max(1))
    }
}

/// Renders the plot into an RGB buffer of `WIDTH x HEIGHT` pixels.
pub fn render_rgb(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_x: bool,
    log_y: bool,
) -> io::Result<Vec<u8>> {
    ensure_font();
    let usable_pts = || {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| usable(p, log_x, log_y))
    };
    let (x0, x1) = axis_range(usable_pts().map(|p| p.0), log_x)?;
    let (y0, y1) = axis_range(usable_pts().map(|p| p.1), log_y)?;
    let mut buf = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(other)?;
        match (log_x, log_y) {
            (false, false) => {
                draw_chart!(
                    &root,
                    title,
                    x_label,
                    y_label,
                    series,
                    x0..x1,
                    y0..y1,
                    false,
                    false,
                    x1 - x0,
                    y1 - y0
                )
            }
            (true, false) => draw_chart!(
                &root,
                title,
                x_label,
                y_label,
                series,
                (x0..x1).log_scale(),
                y0..y1,
                true,
                false,
                0.0,
                y1 - y0
            ),
            (false, true) => draw_chart!(
                &root,
                title,
                x_label,
                y_label,
                series,
                x0..x1,
                (y0..y1).log_scale(),
                false,
                true,
                x1 - x0,
                0.0
            ),
            (true, true) => draw_chart!(
                &root,
                title,
                x_label,
                y_label,
                series,
                (x0..x1).log_scale(),
                (y0..y1).log_scale(),
                true,
                true,
                0.0,
                0.0
            ),
        }
        root.present().map_err(other)?;
    }
    Ok(buf)
}

/// Encodes an RGB8 buffer as PNG bytes.
pub fn encode_png(rgb: &[u8], width: u32, height: u32) -> io::Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(other)?;
        w.write_image_data(rgb).map_err(other)?;
    }
    Ok(out)
}

/// Writes a PNG line plot to `path` atomically. Points that are non-finite (or non-positive on a
/// log axis) are skipped; it is an error if no point at all can be drawn.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_x: bool,
    log_y: bool,
) -> io::Result<()> {
    let rgb = render_rgb(title, x_label, y_label, series, log_x, log_y)?;
    let png = encode_png(&rgb, WIDTH, HEIGHT)?;
    write_atomic(path, &png)
}
