//! Figures of a study: the band of a recorded channel over time (mean ± sd
//! and the outer quantile band, with the median) and a tornado chart of the
//! standardised regression coefficients of each summary.

use super::finished::{Report, Series};
use super::{Accum, SUMMARIES, SUMMARY_UNITS};
use crate::error::Result;
use crate::plot::{
    colour, draw_err, draw_legend, line_key, linear_axes, padded_range, write_png, FONT,
};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// The polygon between the curves `a` (forward in time) and `b` (back),
/// leaving out non-finite points.
fn band_polygon(t: &[f64], a: &[f64], b: &[f64]) -> Vec<(f64, f64)> {
    let fwd = t.iter().zip(a).map(|(x, y)| (*x, *y));
    let back = t.iter().zip(b).rev().map(|(x, y)| (*x, *y));
    fwd.chain(back).filter(|p| p.1.is_finite()).collect()
}

/// Draws a channel's spread on `chart`: the outer quantile band and mean ±
/// sd, with their legend entries (the band figure and the Sobol' figure).
fn draw_spread(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    path: &Path,
    r: &Report,
    c: &Series,
) -> Result<()> {
    let t = &r.times;
    let nq = r.levels.len();
    let (qlo, qhi) = (&c.quantiles[0], &c.quantiles[nq - 1]);
    let lo: Vec<f64> = c.mean.iter().zip(&c.sd).map(|(m, s)| m - s).collect();
    let hi: Vec<f64> = c.mean.iter().zip(&c.sd).map(|(m, s)| m + s).collect();
    let (qc, sc) = (colour(0), colour(1));
    chart
        .draw_series(std::iter::once(Polygon::new(
            band_polygon(t, qlo, qhi),
            qc.mix(0.25).filled(),
        )))
        .map_err(|e| draw_err(path, e))?
        .label(format!(
            "{:.0}–{:.0} % quantiles",
            r.levels[0] * 100.0,
            r.levels[nq - 1] * 100.0
        ))
        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], qc.mix(0.25).filled()));
    chart
        .draw_series(std::iter::once(Polygon::new(
            band_polygon(t, &lo, &hi),
            sc.mix(0.35).filled(),
        )))
        .map_err(|e| draw_err(path, e))?
        .label("mean ± sd")
        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], sc.mix(0.35).filled()));
    Ok(())
}

/// Writes the band figure of one channel.
pub fn band_png(path: &Path, r: &Report, c: &Series, acc: &Accum) -> Result<()> {
    let t = &r.times;
    let nq = r.levels.len();
    let (qlo, qhi) = (&c.quantiles[0], &c.quantiles[nq - 1]);
    let lo: Vec<f64> = c.mean.iter().zip(&c.sd).map(|(m, s)| m - s).collect();
    let hi: Vec<f64> = c.mean.iter().zip(&c.sd).map(|(m, s)| m + s).collect();
    let (x0, x1) = padded_range(t.iter());
    let (y0, y1) = padded_range(
        qlo.iter()
            .chain(qhi.iter())
            .chain(lo.iter())
            .chain(hi.iter()),
    );
    let unit = crate::results::EngineId::from_id(&acc.model)
        .and_then(|m| m.channel_unit(&c.name))
        .unwrap_or("");
    write_png(path, (900, 560), |root| {
        let title = format!(
            "{}: {} over {} muscles ({} valid)",
            acc.model,
            c.name,
            acc.n_done(),
            acc.n_ok
        );
        let y_desc = format!("{} [{unit}]", c.name);
        let desc = ("time [s]", y_desc.as_str());
        let mut chart = linear_axes(root, path, &title, (42, 80), (x0..x1, y0..y1), desc)?;
        let sc = colour(1);
        draw_spread(&mut chart, path, r, c)?;
        let line = |v: &[f64]| -> Vec<(f64, f64)> {
            t.iter()
                .zip(v)
                .map(|(x, y)| (*x, *y))
                .filter(|p| p.1.is_finite())
                .collect()
        };
        chart
            .draw_series(LineSeries::new(line(&c.mean), sc.stroke_width(2)))
            .map_err(|e| draw_err(path, e))?
            .label("mean")
            .legend(line_key(sc.stroke_width(2)));
        if let Some(k) = r.levels.iter().position(|&q| (q - 0.5).abs() < 1e-12) {
            chart
                .draw_series(LineSeries::new(
                    line(&c.quantiles[k]),
                    BLACK.stroke_width(1),
                ))
                .map_err(|e| draw_err(path, e))?
                .label("median")
                .legend(line_key(BLACK.stroke_width(1)));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.85, path)
    })
}

/// Writes the tornado chart: one panel per summary, parameters sorted by
/// |SRC| (largest on top), bars coloured by sign.
pub fn tornado_png(path: &Path, r: &Report) -> Result<()> {
    let p = r.params.len();
    let h = (140 + 34 * p as u32).max(260);
    write_png(path, (1100, 2 * h + 40), |root| {
        let (top, rest) = root.split_vertically(40);
        top.draw(&Text::new(
            "Sensitivity: standardised regression coefficients (bars), Spearman ρ (dots)",
            (20, 10),
            (FONT, 20),
        ))
        .map_err(|e| draw_err(path, e))?;
        let panels = rest.split_evenly((2, 2));
        for (k, area) in panels.iter().enumerate() {
            let mut order: Vec<usize> = (0..p).collect();
            order.sort_by(|&a, &b| {
                r.src[k][a]
                    .abs()
                    .total_cmp(&r.src[k][b].abs())
                    .then(b.cmp(&a))
            });
            let lim = r.src[k]
                .iter()
                .chain(r.spearman[k].iter())
                .filter(|v| v.is_finite())
                .fold(0.1f64, |m, v| m.max(v.abs()))
                .min(1.0)
                * 1.1;
            let names: Vec<String> = order.iter().map(|&j| r.params[j].clone()).collect();
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{} [{}]", SUMMARIES[k], SUMMARY_UNITS[k]),
                    (FONT, 18),
                )
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(90)
                .build_cartesian_2d(-lim..lim, 0.0..p as f64)
                .map_err(|e| draw_err(path, e))?;
            chart
                .configure_mesh()
                .disable_y_mesh()
                .disable_y_axis()
                .label_style((FONT, 13))
                .draw()
                .map_err(|e| draw_err(path, e))?;
            // parameter names left of the plot, centred on their bars
            for (row, name) in names.iter().enumerate() {
                let (px, py) = chart.backend_coord(&(-lim, row as f64 + 0.5));
                let (ax, ay) = (area.get_base_pixel().0, area.get_base_pixel().1);
                area.draw(&Text::new(
                    name.clone(),
                    (px - ax - 8 - 8 * name.chars().count() as i32, py - ay - 7),
                    (FONT, 14),
                ))
                .map_err(|e| draw_err(path, e))?;
            }
            for (row, &j) in order.iter().enumerate() {
                let v = r.src[k][j];
                if v.is_finite() {
                    let c = if v >= 0.0 { colour(0) } else { colour(3) };
                    let y = row as f64;
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(0.0, y + 0.2), (v, y + 0.8)],
                            c.filled(),
                        )))
                        .map_err(|e| draw_err(path, e))?;
                }
                let s = r.spearman[k][j];
                if s.is_finite() {
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            (s, row as f64 + 0.5),
                            4,
                            BLACK.filled(),
                        )))
                        .map_err(|e| draw_err(path, e))?;
                }
            }
            chart
                .draw_series(LineSeries::new(
                    vec![(0.0, 0.0), (0.0, p as f64)],
                    BLACK.stroke_width(1),
                ))
                .map_err(|e| draw_err(path, e))?;
        }
        Ok(())
    })
}

/// Writes the Sobol' bar chart: one panel per summary, per parameter the
/// first-order (left, filled) and total (right, hatched lighter) index with
/// its interval.
pub fn sobol_png(path: &Path, r: &Report) -> Result<()> {
    let Some(so) = &r.sobol else {
        return Ok(());
    };
    let p = r.params.len();
    write_png(path, (1100, 760), |root| {
        let (top, rest) = root.split_vertically(40);
        top.draw(&Text::new(
            format!(
                "Sobol' indices: first order S1 (dark) and total ST (light), {:.0} % intervals; {} base samples",
                so.confidence * 100.0,
                so.groups_used
            ),
            (20, 10),
            (FONT, 20),
        ))
        .map_err(|e| draw_err(path, e))?;
        let panels = rest.split_evenly((2, 2));
        for (k, area) in panels.iter().enumerate() {
            let ix = &so.summaries[k];
            let hi = ix
                .st
                .iter()
                .zip(&ix.st_conf)
                .chain(ix.s1.iter().zip(&ix.s1_conf))
                .map(|(v, c)| v + if c.is_finite() { *c } else { 0.0 })
                .filter(|v| v.is_finite())
                .fold(1.0f64, f64::max)
                * 1.05;
            let lo = ix
                .s1
                .iter()
                .zip(&ix.s1_conf)
                .map(|(v, c)| v - if c.is_finite() { *c } else { 0.0 })
                .filter(|v| v.is_finite())
                .fold(0.0f64, f64::min)
                * 1.05;
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{} [{}]", SUMMARIES[k], SUMMARY_UNITS[k]),
                    (FONT, 18),
                )
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..p as f64, lo..hi)
                .map_err(|e| draw_err(path, e))?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(0)
                .label_style((FONT, 13))
                .draw()
                .map_err(|e| draw_err(path, e))?;
            // parameter names below their pair of bars
            for (j, name) in r.params.iter().enumerate() {
                let (px, py) = chart.backend_coord(&(j as f64 + 0.5, lo));
                let (ax, ay) = area.get_base_pixel();
                area.draw(&Text::new(
                    name.clone(),
                    (px - ax - 4 * name.chars().count() as i32, py - ay + 8),
                    (FONT, 14),
                ))
                .map_err(|e| draw_err(path, e))?;
            }
            for j in 0..p {
                let x = j as f64;
                let c = colour(j);
                for (v, e, x0, style) in [
                    (ix.s1[j], ix.s1_conf[j], x + 0.12, c.filled()),
                    (ix.st[j], ix.st_conf[j], x + 0.52, c.mix(0.4).filled()),
                ] {
                    if !v.is_finite() {
                        continue;
                    }
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(x0, 0.0), (x0 + 0.36, v)],
                            style,
                        )))
                        .map_err(|e| draw_err(path, e))?;
                    if e.is_finite() {
                        let xm = x0 + 0.18;
                        chart
                            .draw_series(std::iter::once(PathElement::new(
                                vec![(xm, v - e), (xm, v + e)],
                                BLACK.stroke_width(2),
                            )))
                            .map_err(|e| draw_err(path, e))?;
                    }
                }
            }
        }
        Ok(())
    })
}

/// Writes the time-resolved Sobol' figure of one channel: its band (mean ±
/// sd and the outer quantiles) above, and below the first-order indices
/// stacked as bands (their sum is the additive share of the variance) with
/// each total index as a line.
pub fn sobol_time_png(path: &Path, r: &Report, c: &Series, acc: &Accum) -> Result<()> {
    let Some(so) = &r.sobol else {
        return Ok(());
    };
    let Some(ci) = r.channels.iter().position(|s| s.name == c.name) else {
        return Ok(());
    };
    let ix = &so.channels[ci];
    let t = &r.times;
    let p = r.params.len();
    let nq = r.levels.len();
    let unit = crate::results::EngineId::from_id(&acc.model)
        .and_then(|m| m.channel_unit(&c.name))
        .unwrap_or("");
    let (x0, x1) = padded_range(t.iter());
    write_png(path, (1000, 900), |root| {
        let (upper, lower) = root.split_vertically(400);
        let (qlo, qhi) = (&c.quantiles[0], &c.quantiles[nq - 1]);
        let (y0, y1) = padded_range(qlo.iter().chain(qhi.iter()));
        let title = format!(
            "{}: {} over {} muscles ({} base samples)",
            acc.model,
            c.name,
            acc.n_done(),
            so.groups_used
        );
        let y_desc = format!("{} [{unit}]", c.name);
        let mut chart = ChartBuilder::on(&upper)
            .caption(title, (FONT, 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .y_desc(y_desc)
            .label_style((FONT, 14))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        draw_spread(&mut chart, path, r, c)?;
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.85, path)?;

        let mut chart = ChartBuilder::on(&lower)
            .caption(
                "Sobol' indices over time: S1 stacked (bands), ST (lines)",
                (FONT, 18),
            )
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, 0.0..1.05)
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .y_desc("share of the variance [1]")
            .label_style((FONT, 14))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        let band = |a: &[f64], b: &[f64]| band_polygon(t, a, b);
        // stacked first-order bands: negative estimates count as 0, a time
        // whose output does not vary (NaN) as 0
        let mut base = vec![0.0f64; t.len()];
        for j in 0..p {
            let top: Vec<f64> = base
                .iter()
                .zip(ix)
                .map(|(b, x)| {
                    let v = x.s1[j];
                    b + if v.is_finite() { v.max(0.0) } else { 0.0 }
                })
                .collect();
            let col = colour(j);
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band(&base, &top),
                    col.mix(0.45).filled(),
                )))
                .map_err(|e| draw_err(path, e))?
                .label(format!("S1 {}", r.params[j]))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 20, y + 6)], col.mix(0.45).filled())
                });
            base = top;
        }
        for j in 0..p {
            let col = colour(j);
            let pts: Vec<(f64, f64)> = t
                .iter()
                .zip(ix)
                .map(|(x, s)| (*x, s.st[j]))
                .filter(|p| p.1.is_finite())
                .collect();
            chart
                .draw_series(LineSeries::new(pts, col.stroke_width(2)))
                .map_err(|e| draw_err(path, e))?
                .label(format!("ST {}", r.params[j]))
                .legend(line_key(col.stroke_width(2)));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.85, path)
    })
}
