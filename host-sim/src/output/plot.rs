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

/// A range plotters can lay out: finite ends, `start < end`, and a width that is not lost in
/// the ends' rounding (plotters' tick search does not terminate on a non-finite or empty range).
fn drawable(r: &Range<f64>) -> bool {
    r.start.is_finite() && r.end.is_finite() && r.start < r.end && (r.end - r.start).is_finite()
}

/// `series` as lines on `chart`, each in its palette colour and named in the legend, as SVG.
/// A non-finite or empty axis range is an error ([`std::io::ErrorKind::InvalidInput`]), never
/// handed to plotters; non-finite points are left out of their line.
pub fn line_chart_svg(chart: &Chart<'_>, series: &[Series]) -> std::io::Result<String> {
    for (axis, r) in [("horizontal", &chart.x), ("vertical", &chart.y)] {
        if !drawable(r) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("plot '{}': {axis} range {:?} is not a finite, non-empty range", chart.title, r),
            ));
        }
    }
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
            let finite = points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite());
            c.draw_series(LineSeries::new(finite, color))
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
/// vertical range padded by 5 % of the finite values' span (−1 to 1 if there are none); each
/// series decimated to about 4000 points (plenty for a 960 px plot).
pub fn time_series_svg(title: &str, unit: &str, t: &[f64], series: &[(String, Vec<f64>)]) -> std::io::Result<String> {
    let t_end = t.last().copied().filter(|v| v.is_finite()).unwrap_or(1.0).max(1e-9);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, s) in series {
        for &v in s.iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (-1.0, 1.0);
    } else if hi - lo < 1e-12 * hi.abs().max(lo.abs()).max(1.0) {
        lo -= 1.0_f64.max(lo.abs() * 1e-6);
        hi += 1.0_f64.max(hi.abs() * 1e-6);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_or_empty_ranges_are_refused_not_drawn() {
        let frame = |x: Range<f64>, y: Range<f64>| Chart { title: "t", size: (200, 100), x, y, x_desc: "", y_desc: "" };
        for (x, y) in [
            (0.0..1.0, f64::INFINITY..f64::NEG_INFINITY),
            (0.0..1.0, f64::NAN..1.0),
            (0.0..f64::INFINITY, 0.0..1.0),
            (1.0..1.0, 0.0..1.0),
            (0.0..1.0, -f64::MAX..f64::MAX),
        ] {
            let e = line_chart_svg(&frame(x.clone(), y.clone()), &[]).unwrap_err();
            assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput, "{x:?} {y:?}");
        }
        assert!(line_chart_svg(&frame(0.0..1.0, 0.0..1.0), &[]).unwrap().starts_with("<svg"));
    }

    #[test]
    fn time_series_without_rows_or_with_non_finite_values_still_draw() {
        // No rows at all (what a zero-tick run used to hand over), and only non-finite values.
        assert!(time_series_svg("empty", "rad", &[], &[("a".into(), vec![])]).unwrap().contains("empty"));
        let t = [0.0, 0.1, 0.2];
        let s = vec![("a".to_string(), vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY])];
        assert!(time_series_svg("inf", "rad", &t, &s).unwrap().contains("inf"));
        let huge = vec![("a".to_string(), vec![1e300, 1e300, 1e300])];
        assert!(time_series_svg("huge", "rad", &t, &huge).is_ok());
    }
}
