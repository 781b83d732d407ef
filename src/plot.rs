//! PNG figures (plotters, bitmap backend). The font (DejaVu Sans, see
//! `assets/fonts/DejaVuSans-LICENSE.txt`) is compiled in, so figures need no
//! system font library.

use crate::error::{Error, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path as FsPath;
use std::sync::Once;

/// Font family name every figure uses.
pub const FONT: &str = "sans-serif";

static FONT_INIT: Once = Once::new();

/// Registers the compiled-in font once per process.
pub fn ensure_font() {
    FONT_INIT.call_once(|| {
        // the font is a fixed, valid file: registration cannot fail at run time
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            include_bytes!("../assets/fonts/DejaVuSans.ttf"),
        );
    });
}

/// The linear axes of the line figures: `title` above, label areas of
/// `areas = (x, y)` pixels, the ranges `x`, `y`, and the mesh drawn with
/// the axis descriptions `desc = (x, y)`.
pub fn linear_axes<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    path: &FsPath,
    title: &str,
    areas: (u32, u32),
    (x, y): (std::ops::Range<f64>, std::ops::Range<f64>),
    desc: (&str, &str),
) -> Result<ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>> {
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 22))
        .margin(12)
        .x_label_area_size(areas.0)
        .y_label_area_size(areas.1)
        .build_cartesian_2d(x, y)
        .map_err(|e| draw_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc(desc.0)
        .y_desc(desc.1)
        .label_style((FONT, 14))
        .draw()
        .map_err(|e| draw_err(path, e))?;
    Ok(chart)
}

/// Turns a plotters drawing error into [`Error::Io`]-like text.
pub fn draw_err<E: std::fmt::Display>(path: &FsPath, e: E) -> Error {
    Error::Io {
        path: path.display().to_string(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// Writes a PNG of `size` pixels to `path` atomically: registers the font,
/// hands a white canvas to `draw`, and moves the file into place once `draw`
/// and the encoding succeed (a failed figure leaves no partial file).
pub fn write_png(
    path: &FsPath,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
) -> Result<()> {
    ensure_font();
    // drawn into an RGB buffer, encoded here with `png` (plotters' own
    // encoder brings the whole `image` crate: build time)
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        draw(&root)?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    let af = crate::atomic::AtomicFile::create(path)?;
    {
        let io = |e: png::EncodingError| draw_err(path, e);
        let mut out = af.writer()?;
        let mut enc = png::Encoder::new(&mut out, size.0, size.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(io)?;
        w.write_image_data(&rgb).map_err(io)?;
        w.finish().map_err(io)?;
        std::io::Write::flush(&mut out).map_err(|e| Error::Io {
            path: path.display().to_string(),
            source: e,
        })?;
    }
    af.commit().map(|_| ())
}

/// Draws the legend of `chart` at `pos`, framed as in every figure (black
/// border, white background of opacity `opacity`, 14 px labels).
pub fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    pos: SeriesLabelPosition,
    opacity: f64,
    path: &FsPath,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(opacity))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(|e| draw_err(path, e))
}

/// The legend key of a line: a 20-pixel stroke in `style`.
pub fn line_key(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style)
}

/// One line of a line chart.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend label.
    pub label: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values (same length as `x`).
    pub y: Vec<f64>,
}

/// A palette of distinguishable colours (cycled).
pub fn colour(k: usize) -> RGBColor {
    const P: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    P[k % P.len()]
}

/// Range of finite values with a 5 % margin (a degenerate range is widened).
pub fn padded_range<'a>(vals: impl IntoIterator<Item = &'a f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in vals {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * (1.0 + lo.abs()) {
        return (lo - 0.5 - 0.05 * lo.abs(), hi + 0.5 + 0.05 * hi.abs());
    }
    let m = 0.05 * (hi - lo);
    (lo - m, hi + m)
}

/// Writes a PNG line chart of `lines` (`width` × `height` pixels).
pub fn lines_png(
    path: &FsPath,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    size: (u32, u32),
) -> Result<()> {
    lines_png_ylim(path, title, x_label, y_label, lines, size, None)
}

/// As [`lines_png`], with the y axis fixed to `ylim` (`(lo, hi)`) when given
/// instead of fitted to the data.
pub fn lines_png_ylim(
    path: &FsPath,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    (width, height): (u32, u32),
    ylim: Option<(f64, f64)>,
) -> Result<()> {
    let (x0, x1) = padded_range(lines.iter().flat_map(|l| l.x.iter()));
    let (y0, y1) = match ylim {
        Some((lo, hi)) if lo < hi => (lo, hi),
        _ => padded_range(lines.iter().flat_map(|l| l.y.iter())),
    };
    write_png(path, (width, height), |root| {
        let axes = (x0..x1, y0..y1);
        let mut chart = linear_axes(root, path, title, (40, 70), axes, (x_label, y_label))?;
        for (k, l) in lines.iter().enumerate() {
            let c = colour(k);
            chart
                .draw_series(LineSeries::new(
                    l.x.iter()
                        .zip(&l.y)
                        .filter(|(x, y)| x.is_finite() && y.is_finite())
                        .map(|(x, y)| (*x, *y)),
                    c.stroke_width(2),
                ))
                .map_err(|e| draw_err(path, e))?
                .label(l.label.clone())
                .legend(line_key(c.stroke_width(2)));
        }
        if lines.len() > 1 || lines.first().is_some_and(|l| !l.label.is_empty()) {
            draw_legend(&mut chart, SeriesLabelPosition::MiddleRight, 0.8, path)?;
        }
        Ok(())
    })
}

/// A marked point of a log–log chart (a crossover): a dashed vertical line
/// at `x` down to the x axis and a dot at `(x, y)`, labelled.
#[derive(Debug, Clone)]
pub struct Marker {
    /// Text next to the dot.
    pub label: String,
    /// x value (> 0).
    pub x: f64,
    /// y value (> 0).
    pub y: f64,
}

/// Range of the finite positive values, widened by a factor `1.5` on each
/// side for a log axis (a degenerate range spans a decade around the value).
pub fn log_range<'a>(vals: impl IntoIterator<Item = &'a f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in vals {
        if v.is_finite() && v > 0.0 {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (1.0, 10.0);
    }
    if hi <= lo * (1.0 + 1e-9) {
        return (lo / 3.16, hi * 3.16);
    }
    (lo / 1.5, hi * 1.5)
}

/// Writes a PNG line chart of `lines` with logarithmic x and y axes
/// (non-positive and non-finite points are left out), a second title line
/// `subtitle` (smaller) and the `markers` drawn over the lines.
#[allow(clippy::too_many_arguments)]
pub fn loglog_png(
    path: &FsPath,
    title: &str,
    subtitle: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    markers: &[Marker],
    (width, height): (u32, u32),
) -> Result<()> {
    let (x0, x1) = log_range(lines.iter().flat_map(|l| l.x.iter()));
    let (y0, y1) = log_range(lines.iter().flat_map(|l| l.y.iter()));
    write_png(path, (width, height), |root| {
        let area = root
            .titled(title, (FONT, 22))
            .map_err(|e| draw_err(path, e))?
            .titled(subtitle, (FONT, 14))
            .map_err(|e| draw_err(path, e))?;
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_label_formatter(&|x| format!("{x:.0e}"))
            .y_label_formatter(&|y| format!("{y:.0e}"))
            .label_style((FONT, 14))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        let ok = |x: f64, y: f64| x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0;
        for (k, l) in lines.iter().enumerate() {
            let c = colour(k);
            let pts: Vec<(f64, f64)> =
                l.x.iter()
                    .zip(&l.y)
                    .filter(|(x, y)| ok(**x, **y))
                    .map(|(x, y)| (*x, *y))
                    .collect();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                .map_err(|e| draw_err(path, e))?
                .label(l.label.clone())
                .legend(line_key(c.stroke_width(2)));
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(|e| draw_err(path, e))?;
        }
        for m in markers.iter().filter(|m| ok(m.x, m.y)) {
            chart
                .draw_series(DashedLineSeries::new(
                    [(m.x, y0), (m.x, m.y)],
                    6,
                    4,
                    BLACK.mix(0.6).stroke_width(1),
                ))
                .map_err(|e| draw_err(path, e))?;
            chart
                .draw_series([EmptyElement::at((m.x, m.y))
                    + Circle::new((0, 0), 6, BLACK.stroke_width(2))
                    + Text::new(m.label.clone(), (8, 6), (FONT, 13))])
                .map_err(|e| draw_err(path, e))?;
        }
        if !lines.is_empty() {
            draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 0.8, path)?;
        }
        Ok(())
    })
}
