//! The one line-chart helper: every figure (run outputs, sweep and Monte Carlo plots) is drawn
//! here, once as SVG and once as PNG from the same description ([`Figure`]), all text in the
//! bundled font ([`super::font`]).

use plotters::coord::Shift;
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

/// A figure in both formats, drawn twice from the same description: SVG text (the text as
/// `<text>` elements) and a PNG image (the text rasterized from the bundled font).
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// The SVG document.
    pub svg: String,
    /// The PNG file's bytes (8-bit RGB).
    pub png: Vec<u8>,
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

/// Draw on `root` (any backend) on one axis pair; `X`, `Y` are linear or log coordinates.
/// Every text element in `family`.
fn draw<DB, X, Y>(
    root: DrawingArea<DB, Shift>,
    family: &str,
    chart: &Chart<'_>,
    (x, y): (X, Y),
    curves: &[Curve],
    bands: &[Band],
) -> std::io::Result<()>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let keep = |scale: Scale, v: f64| v.is_finite() && (scale == Scale::Linear || v > 0.0);
    let kept = |p: &(f64, f64)| keep(chart.x_scale, p.0) && keep(chart.y_scale, p.1);
    root.fill(&WHITE).map_err(io)?;
    let root = root.titled(chart.title, (family, 20)).map_err(io)?;
    let (data_area, legend_area) = root.split_horizontally(chart.size.0.saturating_sub(LEGEND_PX));
    let mut c = ChartBuilder::on(&data_area)
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
        .map_err(io)?;
    let mut mesh = c.configure_mesh();
    mesh.x_desc(chart.x_desc).y_desc(chart.y_desc).label_style((family, 12)).axis_desc_style((family, 14));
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
    let font = (family, 13).into_font();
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
    root.present().map_err(io)
}

/// The drawing of [`draw`] as SVG and as PNG (axes from `axes`, called once per format).
fn render<X, Y>(
    chart: &Chart<'_>,
    axes: impl Fn() -> (X, Y),
    curves: &[Curve],
    bands: &[Band],
) -> std::io::Result<Figure>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let family = super::font::family()?;
    let mut svg = String::new();
    draw(SVGBackend::with_string(&mut svg, chart.size).into_drawing_area(), family, chart, axes(), curves, bands)?;
    let (w, h) = chart.size;
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    draw(BitMapBackend::with_buffer(&mut rgb, chart.size).into_drawing_area(), family, chart, axes(), curves, bands)?;
    Ok(Figure { svg, png: png_rgb(w, h, &rgb)? })
}

/// `rgb` (`w × h`, 8-bit RGB, row-major) as a PNG file.
fn png_rgb(w: u32, h: u32, rgb: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // Plots are flat colour: the fast filter-and-deflate compresses them well.
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header().map_err(io)?;
    writer.write_image_data(rgb).map_err(io)?;
    writer.finish().map_err(io)?;
    Ok(out)
}

/// `curves` over `bands` on `chart`, the legend in a panel right of the data, as SVG and PNG. A
/// non-finite or empty axis range (or one not above 0 on a log axis) is an error
/// ([`std::io::ErrorKind::InvalidInput`]), never handed to plotters.
pub fn figure(chart: &Chart<'_>, curves: &[Curve], bands: &[Band]) -> std::io::Result<Figure> {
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
    let (x, y) = (&chart.x, &chart.y);
    match (chart.x_scale, chart.y_scale) {
        (Scale::Linear, Scale::Linear) => render(chart, || (lin(x), lin(y)), curves, bands),
        (Scale::Linear, Scale::Log) => render(chart, || (lin(x), log(y)), curves, bands),
        (Scale::Log, Scale::Linear) => render(chart, || (log(x), lin(y)), curves, bands),
        (Scale::Log, Scale::Log) => render(chart, || (log(x), log(y)), curves, bands),
    }
}

/// `series` as solid lines on `chart`, each in its palette colour and named in the legend.
pub fn line_figure(chart: &Chart<'_>, series: &[Series]) -> std::io::Result<Figure> {
    let curves: Vec<Curve> = series
        .iter()
        .enumerate()
        .map(|(k, (name, points))| Curve { name: name.clone(), points: points.clone(), style: Style::Line, color: k })
        .collect();
    figure(chart, &curves, &[])
}

/// Time series `series` (values at the times `t`) against `t [s]` from 0 to the last time, the
/// vertical range padded by 5 % of the finite values' span (−1 to 1 if there are none); each
/// series decimated to about 4000 points (plenty for a 960 px plot).
pub fn time_series(title: &str, unit: &str, t: &[f64], series: &[(String, Vec<f64>)]) -> std::io::Result<Figure> {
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
    line_figure(&chart, &decimated(t, series))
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

/// Decades a logarithmic time series spans at most below its largest value.
const LOG_SPAN_DECADES: i32 = 9;

/// [`time_series`] on a logarithmic vertical axis (whole decades around the positive finite
/// values, at most [`LOG_SPAN_DECADES`] below the largest, smaller values drawn on the bottom
/// edge; 1 to 10 if there are none): for values spanning decades, such as `V(t)` and its
/// envelope, where a run starting on its reference has `V(0)` at round-off (~1e-31).
pub fn log_time_series(title: &str, unit: &str, t: &[f64], series: &[(String, Vec<f64>)]) -> std::io::Result<Figure> {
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
    let lo = lo.max(hi * 10f64.powi(-LOG_SPAN_DECADES));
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
    // The bottom edge is the whole decade at or below `lo` (plotters draws outside its range).
    let floor = decades(&chart.y).0.start;
    let mut series = decimated(t, series);
    for (_, points) in &mut series {
        for p in points.iter_mut().filter(|p| p.1 > 0.0) {
            p.1 = p.1.max(floor);
        }
    }
    line_figure(&chart, &series)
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
        let svg = figure(&chart, &curves, &[band]).unwrap().svg;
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
        assert!(figure(&Chart { y: 0.0..1.0, ..chart.clone() }, &curves, &[]).is_err());
    }

    #[test]
    fn lyapunov_plot_is_on_a_log_axis() {
        let t: Vec<f64> = (0..100).map(|k| 0.01 * f64::from(k)).collect();
        let v: Vec<f64> = t.iter().map(|s| 1e-2 * (-5.0 * s).exp() + 1e-6).collect();
        let svg = log_time_series("V_2", "V_2", &t, &[("V_2(t)".into(), v)]).unwrap().svg;
        let labels = svg_texts(&svg);
        assert!(["1e-5", "1e-3", "1e-1"].iter().all(|l| labels.iter().any(|x| x == l)), "{labels:?}");
        // From round-off at a zero error: the axis spans about 9 decades below the top, the rest is
        // drawn on its bottom edge, and no tick goes below it.
        let from_rest: Vec<f64> =
            t.iter().map(|s| if *s == 0.0 { 1e-31 } else { 1e-3 * (1.0 - (-5.0 * s).exp()) }).collect();
        let labels = svg_texts(&log_time_series("V", "V [J]", &t, &[("V(t)".into(), from_rest)]).unwrap().svg);
        // (1e-3 · 1e-9 is just below 1e-12: the axis starts at 1e-13, every decade labelled.)
        assert!(labels.iter().any(|l| l == "1e-12") && !labels.iter().any(|l| l == "1e-14"), "{labels:?}");
        // Nothing positive: still drawn, on 1 to 10.
        assert!(log_time_series("none", "V", &t, &[("zero".into(), vec![0.0; 100])]).is_ok());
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
            let e = line_figure(&frame(x.clone(), y.clone()), &[]).unwrap_err();
            assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput, "{x:?} {y:?}");
        }
        assert!(line_figure(&frame(0.0..1.0, 0.0..1.0), &[]).unwrap().svg.starts_with("<svg"));
    }

    #[test]
    fn time_series_without_rows_or_with_non_finite_values_still_draw() {
        // No rows at all (what a zero-tick run used to hand over), and only non-finite values.
        assert!(time_series("empty", "rad", &[], &[("a".into(), vec![])]).unwrap().svg.contains("empty"));
        let t = [0.0, 0.1, 0.2];
        let s = vec![("a".to_string(), vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY])];
        assert!(time_series("inf", "rad", &t, &s).unwrap().svg.contains("inf"));
        let huge = vec![("a".to_string(), vec![1e300, 1e300, 1e300])];
        assert!(time_series("huge", "rad", &t, &huge).is_ok());
    }

    /// The chart of the first test, with a band and a marker curve.
    fn sample() -> (Chart<'static>, Vec<Curve>, Vec<Band>) {
        let chart = Chart {
            title: "PNG and SVG",
            size: (900, 500),
            x: 0.25..4.0,
            y: 2e-4..3e-2,
            x_desc: "speed scale [×]",
            y_desc: "link error [rad]",
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        };
        let pts = vec![(0.25, 2e-4), (1.0, 2e-3), (4.0, 3e-2)];
        let band = Band { name: "bound".into(), points: pts.iter().map(|&(x, y)| (x, y, 3.0 * y)).collect(), color: 1 };
        (chart, vec![Curve { name: "measured".into(), points: pts, style: Style::Markers, color: 0 }], vec![band])
    }

    #[test]
    fn the_png_is_written_beside_the_svg_and_decodes_at_the_chart_size() {
        let (chart, curves, bands) = sample();
        let png = figure(&chart, &curves, &bands).unwrap().png;
        // Signature, then the IHDR chunk first: length 13, width, height, 8-bit RGB (type 2).
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(&png[8..16], b"\0\0\0\x0dIHDR");
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        assert_eq!((be(&png[16..20]), be(&png[20..24]), png[24], png[25]), (900, 500, 8, 2));
        // It decodes, every pixel.
        let mut reader = png::Decoder::new(std::io::Cursor::new(&png)).read_info().unwrap();
        let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut rgb).unwrap();
        assert_eq!((info.width, info.height, rgb.len()), (900, 500, 900 * 500 * 3));
        let px = |x: usize, y: usize| &rgb[3 * (y * 900 + x)..3 * (y * 900 + x) + 3];
        // White paper; the legend's text (x from 40 px into the 250 px panel) is drawn in dark ink.
        assert_eq!(px(0, 0), [255, 255, 255]);
        let ink =
            (650 + 40..900).flat_map(|x| (0..500).map(move |y| (x, y))).filter(|&(x, y)| px(x, y)[0] < 100).count();
        assert!(ink > 50, "{ink} dark pixels in the legend text");
    }

    #[test]
    fn every_text_is_laid_out_and_named_in_the_bundled_font() {
        use ab_glyph::{Font, FontRef, ScaleFont};
        let (chart, curves, bands) = sample();
        let svg = figure(&chart, &curves, &bands).unwrap().svg;
        let texts = svg.matches("<text").count();
        assert!(texts > 10, "{svg}");
        let family = format!("font-family=\"{}\"", super::super::font::FONT_FAMILY);
        assert_eq!(svg.matches(&family).count(), texts, "a text element in another font:\n{svg}");
        // plotters measures text with the font registered under the family: the bundled one's
        // advance widths (another font, or plotters' font-less estimate, gives other widths).
        let family = super::super::font::family().unwrap();
        let bundled = FontRef::try_from_slice(super::super::font::FONT_TTF).unwrap();
        for (text, size) in [("link error ‖Δθ_l‖ [rad]", 14.0), ("FF7 measured → SDP bound", 13.0), ("1e-3", 12.0)]
        {
            let font = bundled.as_scaled(size as f32);
            let mut width = 0.0_f32;
            let mut prev = None;
            for c in text.chars() {
                let g = font.glyph_id(c);
                assert_ne!(g.0, 0, "{c:?} is not in the bundled font");
                width += font.h_advance(g) + prev.map_or(0.0, |p| font.kern(p, g));
                prev = Some(g);
            }
            let (w, _) = (family, size).into_font().box_size(text).unwrap();
            assert_eq!(w, width as u32, "{text}");
        }
    }
}
