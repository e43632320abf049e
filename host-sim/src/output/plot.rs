//! The one line-chart helper: every SVG plot (run outputs, sweep plots) is drawn here.

use plotters::prelude::*;
use std::ops::Range;

/// A named line.
pub type Series = (String, Vec<(f64, f64)>);

/// A chart's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Chart<'a> {
    /// Caption.
    pub title: &'a str,
    /// Pixels, width × height.
    pub size: (u32, u32),
    /// Horizontal range.
    pub x: Range<f64>,
    /// Vertical range.
    pub y: Range<f64>,
    /// Horizontal axis label.
    pub x_desc: &'a str,
    /// Vertical axis label.
    pub y_desc: &'a str,
}

fn io(e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

/// `series` as lines on `chart`, each in its palette colour and named in the legend, as SVG.
pub fn line_chart_svg(chart: &Chart<'_>, series: &[Series]) -> std::io::Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, chart.size).into_drawing_area();
        root.fill(&WHITE).map_err(io)?;
        let mut c = ChartBuilder::on(&root)
            .caption(chart.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(chart.x.clone(), chart.y.clone())
            .map_err(io)?;
        c.configure_mesh().x_desc(chart.x_desc).y_desc(chart.y_desc).draw().map_err(io)?;
        for (k, (name, points)) in series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            c.draw_series(LineSeries::new(points.iter().copied(), color))
                .map_err(io)?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
        }
        c.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.8)).draw().map_err(io)?;
        root.present().map_err(io)?;
    }
    Ok(svg)
}

/// Time series `series` (values at the times `t`) against `t [s]` from 0 to the last time, the
/// vertical range padded by 5 % of the values' span; each series decimated to about 4000 points
/// (plenty for a 960 px plot).
pub fn time_series_svg(title: &str, unit: &str, t: &[f64], series: &[(String, Vec<f64>)]) -> std::io::Result<String> {
    let t_end = t.last().copied().unwrap_or(1.0).max(1e-9);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, s) in series {
        for &v in s {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) || hi - lo < 1e-12 {
        lo -= 1.0;
        hi += 1.0;
    }
    let pad = 0.05 * (hi - lo);
    let lines: Vec<Series> = series
        .iter()
        .map(|(name, s)| {
            let stride = (s.len() / 4000).max(1);
            (name.clone(), t.iter().zip(s).step_by(stride).map(|(a, b)| (*a, *b)).collect())
        })
        .collect();
    let chart =
        Chart { title, size: (960, 480), x: 0.0..t_end, y: (lo - pad)..(hi + pad), x_desc: "t [s]", y_desc: unit };
    line_chart_svg(&chart, &lines)
}
