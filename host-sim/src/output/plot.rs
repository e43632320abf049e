//! The one line-chart helper: every SVG plot (run outputs, sweep plots) is drawn here.

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::ops::Range;

/// A named line.
pub type Series = (String, Vec<(f64, f64)>);

/// How an axis maps its values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Linear, plotters' own ticks.
    Linear,
    /// Logarithmic (plotters' log coordinates), widened to whole decades, ticks at the decades.
    Log,
}

/// A chart's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Chart<'a> {
    /// Caption.
    pub title: &'a str,
    /// Pixels, width × height (the legend panel on the right included).
    pub size: (u32, u32),
    /// Horizontal range.
    pub x: Range<f64>,
    /// Vertical range.
    pub y: Range<f64>,
    /// Horizontal axis label, with its unit.
    pub x_desc: &'a str,
    /// Vertical axis label, with its unit.
    pub y_desc: &'a str,
    /// Horizontal scale.
    pub x_scale: Scale,
    /// Vertical scale.
    pub y_scale: Scale,
}

/// How a curve is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// A solid line.
    Line,
    /// A solid line with a filled circle at every point (the only circles a chart draws).
    Markers,
    /// A dashed line.
    Dashed,
}

/// A named curve in a palette colour.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Legend text.
    pub name: String,
    /// Points; non-finite ones (and non-positive ones on a log axis) are left out.
    pub points: Vec<(f64, f64)>,
    /// Drawing.
    pub style: Style,
    /// Palette index ([`Palette99`]).
    pub color: usize,
}

/// A shaded region between two curves over the same abscissae, e.g. from the measured error up
/// to its certified bound.
#[derive(Clone, Debug, PartialEq)]
pub struct Band {
    /// Legend text.
    pub name: String,
    /// `(x, low, high)` per abscissa.
    pub points: Vec<(f64, f64, f64)>,
    /// Palette index.
    pub color: usize,
}

/// Width of the legend panel beside the data area, px.
const LEGEND_PX: u32 = 250;

fn io(e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

/// A range plotters can lay out: finite ends, `start < end`, and a width that is not lost in
/// the ends' rounding (plotters' tick search does not terminate on a non-finite or empty range);
/// on a log axis also `start > 0`.
fn drawable(r: &Range<f64>, scale: Scale) -> bool {
    r.start.is_finite()
        && r.end.is_finite()
        && r.start < r.end
        && (r.end - r.start).is_finite()
        && (scale == Scale::Linear || r.start > 0.0)
}

/// The whole decades `[10^a, 10^b]` around `r` and the exponents of the ticks (at most about
/// ten: every decade, or every k-th one).
pub fn decades(r: &Range<f64>) -> (Range<f64>, Vec<i32>) {
    let a = r.start.log10().floor() as i32;
    let b = (r.end.log10().ceil() as i32).max(a + 1);
    let step = ((b - a) as usize).div_ceil(10).max(1);
    let ticks = (a..=b).step_by(step).collect();
    (10f64.powi(a)..10f64.powi(b), ticks)
}

/// `1e-3`: the label of the decade `v` (the nearest one).
fn decade_label(v: &f64) -> String {
    format!("1e{}", v.log10().round() as i32)
}

/// Draw on one axis pair; `X`, `Y` are linear or log coordinates.
fn draw<X, Y>(chart: &Chart<'_>, x: X, y: Y, curves: &[Curve], bands: &[Band]) -> std::io::Result<String>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let keep = |scale: Scale, v: f64| v.is_finite() && (scale == Scale::Linear || v > 0.0);
    let kept = |p: &(f64, f64)| keep(chart.x_scale, p.0) && keep(chart.y_scale, p.1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, chart.size).into_drawing_area();
        root.fill(&WHITE).map_err(io)?;
        let root = root.titled(chart.title, ("sans-serif", 20)).map_err(io)?;
        let (data_area, legend_area) = root.split_horizontally(chart.size.0.saturating_sub(LEGEND_PX));
        let mut c = ChartBuilder::on(&data_area)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(x, y)
            .map_err(io)?;
        let mut mesh = c.configure_mesh();
        mesh.x_desc(chart.x_desc).y_desc(chart.y_desc);
        if chart.x_scale == Scale::Log {
            mesh.x_label_formatter(&decade_label);
        }
        if chart.y_scale == Scale::Log {
            mesh.y_label_formatter(&decade_label);
        }
        mesh.draw().map_err(io)?;
        for b in bands {
            let color = Palette99::pick(b.color).to_rgba();
            let pts: Vec<(f64, f64, f64)> =
                b.points.iter().copied().filter(|&(x, lo, hi)| kept(&(x, lo)) && kept(&(x, hi))).collect();
            if pts.len() >= 2 {
                let outline: Vec<(f64, f64)> =
                    pts.iter().map(|&(x, lo, _)| (x, lo)).chain(pts.iter().rev().map(|&(x, _, hi)| (x, hi))).collect();
                c.draw_series(std::iter::once(Polygon::new(outline, color.mix(0.15).filled()))).map_err(io)?;
            }
        }
        for curve in curves {
            let color = Palette99::pick(curve.color).to_rgba();
            let pts: Vec<(f64, f64)> = curve.points.iter().copied().filter(kept).collect();
            match curve.style {
                Style::Line | Style::Markers => {
                    c.draw_series(LineSeries::new(pts.clone(), color.stroke_width(2))).map_err(io)?;
                }
                Style::Dashed => {
                    c.draw_series(DashedLineSeries::new(pts.clone(), 6, 4, color.stroke_width(2))).map_err(io)?;
                }
            }
            if curve.style == Style::Markers {
                c.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled()))).map_err(io)?;
            }
        }
        // The legend in its own panel, outside the data area.
        let font = ("sans-serif", 13).into_font();
        let mut y_px = 40;
        for b in bands {
            let color = Palette99::pick(b.color).to_rgba();
            legend_area.draw(&Rectangle::new([(8, y_px - 6), (32, y_px + 6)], color.mix(0.15).filled())).map_err(io)?;
            legend_area.draw(&Text::new(b.name.clone(), (40, y_px - 7), font.clone())).map_err(io)?;
            y_px += 22;
        }
        for curve in curves {
            let color = Palette99::pick(curve.color).to_rgba();
            legend_area.draw(&PathElement::new(vec![(8, y_px), (32, y_px)], color.stroke_width(2))).map_err(io)?;
            if curve.style == Style::Markers {
                legend_area.draw(&Rectangle::new([(17, y_px - 3), (23, y_px + 3)], color.filled())).map_err(io)?;
            }
            legend_area.draw(&Text::new(curve.name.clone(), (40, y_px - 7), font.clone())).map_err(io)?;
            y_px += 22;
        }
        root.present().map_err(io)?;
    }
    Ok(svg)
}

/// `curves` over `bands` on `chart`, the legend in a panel right of the data, as SVG. A
/// non-finite or empty axis range (or one not above 0 on a log axis) is an error
/// ([`std::io::ErrorKind::InvalidInput`]), never handed to plotters.
pub fn chart_svg(chart: &Chart<'_>, curves: &[Curve], bands: &[Band]) -> std::io::Result<String> {
    for (axis, r, scale) in [("horizontal", &chart.x, chart.x_scale), ("vertical", &chart.y, chart.y_scale)] {
        if !drawable(r, scale) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "plot '{}': {axis} range {:?} is not a finite, non-empty range for a {scale:?} axis",
                    chart.title, r
                ),
            ));
        }
    }
    let log = |r: &Range<f64>| {
        let (range, ticks) = decades(r);
        let light: Vec<f64> = if ticks.len() <= 7 {
            ticks
                .iter()
                .flat_map(|&k| (2..10).map(move |m| f64::from(m) * 10f64.powi(k)))
                .filter(|v| range.contains(v))
                .collect()
        } else {
            Vec::new()
        };
        range.log_scale().with_key_points(ticks.iter().map(|&k| 10f64.powi(k)).collect()).with_light_points(light)
    };
    let lin = |r: &Range<f64>| RangedCoordf64::from(r.clone());
    match (chart.x_scale, chart.y_scale) {
        (Scale::Linear, Scale::Linear) => draw(chart, lin(&chart.x), lin(&chart.y), curves, bands),
        (Scale::Linear, Scale::Log) => draw(chart, lin(&chart.x), log(&chart.y), curves, bands),
        (Scale::Log, Scale::Linear) => draw(chart, log(&chart.x), lin(&chart.y), curves, bands),
        (Scale::Log, Scale::Log) => draw(chart, log(&chart.x), log(&chart.y), curves, bands),
    }
}

/// `series` as solid lines on `chart`, each in its palette colour and named in the legend.
pub fn line_chart_svg(chart: &Chart<'_>, series: &[Series]) -> std::io::Result<String> {
    let curves: Vec<Curve> = series
        .iter()
        .enumerate()
        .map(|(k, (name, points))| Curve { name: name.clone(), points: points.clone(), style: Style::Line, color: k })
        .collect();
    chart_svg(chart, &curves, &[])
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
    let chart = Chart {
        title,
        size: (960, 480),
        x: 0.0..t_end,
        y: (lo - pad)..(hi + pad),
        x_desc: "t [s]",
        y_desc: unit,
        x_scale: Scale::Linear,
        y_scale: Scale::Linear,
    };
    line_chart_svg(&chart, &decimated(t, series))
}

/// Each series paired with `t`, decimated to about 4000 points.
fn decimated(t: &[f64], series: &[(String, Vec<f64>)]) -> Vec<Series> {
    series
        .iter()
        .map(|(name, s)| {
            let stride = (s.len() / 4000).max(1);
            (name.clone(), t.iter().zip(s).step_by(stride).map(|(a, b)| (*a, *b)).collect())
        })
        .collect()
}

/// [`time_series_svg`] on a logarithmic vertical axis (whole decades around the positive finite
/// values; 1 to 10 if there are none): for values spanning decades, such as `V_2(t)` and its
/// envelope.
pub fn log_time_series_svg(
    title: &str,
    unit: &str,
    t: &[f64],
    series: &[(String, Vec<f64>)],
) -> std::io::Result<String> {
    let t_end = t.last().copied().filter(|v| v.is_finite()).unwrap_or(1.0).max(1e-9);
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for (_, s) in series {
        for &v in s.iter().filter(|v| v.is_finite() && **v > 0.0) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !(lo.is_finite() && hi > 0.0) {
        (lo, hi) = (1.0, 10.0);
    }
    let chart = Chart {
        title,
        size: (960, 480),
        x: 0.0..t_end,
        y: lo..hi.max(lo * 10.0),
        x_desc: "t [s]",
        y_desc: unit,
        x_scale: Scale::Linear,
        y_scale: Scale::Log,
    };
    line_chart_svg(&chart, &decimated(t, series))
}

/// The text of every `<text>` element of `svg` (tick labels, legend, caption), in order.
#[cfg(test)]
pub(crate) fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|s| Some(s.split_once('>')?.1.split_once("</text>")?.0.trim().to_string()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_axes_tick_at_decades_and_each_marker_point_is_one_circle() {
        let chart = Chart {
            title: "log",
            size: (900, 500),
            x: 0.25..4.0,
            y: 2e-4..3e-2,
            x_desc: "speed scale",
            y_desc: "rad",
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        };
        let pts = vec![(0.25, 2e-4), (0.5, 1e-3), (1.0, 2e-3), (2.0, 9e-3), (4.0, 3e-2)];
        let curves = vec![
            Curve { name: "measured".into(), points: pts.clone(), style: Style::Markers, color: 0 },
            Curve {
                name: "bound".into(),
                points: pts.iter().map(|&(x, y)| (x, 3.0 * y)).collect(),
                style: Style::Line,
                color: 1,
            },
        ];
        let band =
            Band { name: "certified".into(), points: pts.iter().map(|&(x, y)| (x, y, 3.0 * y)).collect(), color: 1 };
        let svg = chart_svg(&chart, &curves, &[band]).unwrap();
        assert_eq!(svg.matches("<circle").count(), pts.len());
        let labels: Vec<String> = svg_texts(&svg).into_iter().filter(|t| t.starts_with("1e")).collect();
        // x: 1e-1 … 1e1, y: 1e-4 … 1e-1 (3e-2 · 3 = 9e-2 is inside), every label a decade.
        for want in ["1e-1", "1e0", "1e1", "1e-4", "1e-3", "1e-2"] {
            assert!(labels.iter().any(|l| l == want), "{want} missing from {labels:?}");
        }
        let other = svg_texts(&svg).into_iter().filter(|t| !t.starts_with("1e") && t.parse::<f64>().is_ok()).count();
        assert_eq!(other, 0, "a non-decade tick label");
        assert_eq!(decades(&(2e-4..3e-2)), (1e-4..1e-1, vec![-4, -3, -2, -1]));
        // A log axis needs a positive range.
        assert!(chart_svg(&Chart { y: 0.0..1.0, ..chart.clone() }, &curves, &[]).is_err());
    }

    #[test]
    fn lyapunov_plot_is_on_a_log_axis() {
        let t: Vec<f64> = (0..100).map(|k| 0.01 * f64::from(k)).collect();
        let v: Vec<f64> = t.iter().map(|s| 1e-2 * (-5.0 * s).exp() + 1e-6).collect();
        let svg = log_time_series_svg("V_2", "V_2", &t, &[("V_2(t)".into(), v)]).unwrap();
        let labels = svg_texts(&svg);
        assert!(["1e-5", "1e-3", "1e-1"].iter().all(|l| labels.iter().any(|x| x == l)), "{labels:?}");
        // Nothing positive: still drawn, on 1 to 10.
        assert!(log_time_series_svg("none", "V", &t, &[("zero".into(), vec![0.0; 100])]).is_ok());
    }

    #[test]
    fn non_finite_or_empty_ranges_are_refused_not_drawn() {
        let frame = |x: Range<f64>, y: Range<f64>| Chart {
            title: "t",
            size: (400, 100),
            x,
            y,
            x_desc: "",
            y_desc: "",
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
        };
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
