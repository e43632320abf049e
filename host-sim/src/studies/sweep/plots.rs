//! The sweep's plots: per scenario, error and bounds against speed, both axes logarithmic.

use super::error::SweepError;
use super::run::SweepRow;
use crate::output::plot::{Band, Chart, Curve, Figure, Scale, Style, figure};
use crate::output::write_figure;
use std::path::Path;

/// The chart of one scenario's gravity-1 rows: per controller (one colour each) the measured
/// max link error with a marker at every swept speed; where certified, the SDP ultimate bound
/// as a line over a band from the measured ultimate error up to it, the paper's ultimate bound
/// (dashed); and the a-posteriori route's bound (dashed). `None` without a positive error.
pub fn scenario_chart(rows: &[SweepRow], scenario: &str) -> Option<std::io::Result<Figure>> {
    let mine: Vec<&SweepRow> = rows.iter().filter(|r| r.scenario == scenario && r.gravity_scale == 1.0).collect();
    let mut controllers: Vec<_> = mine.iter().map(|r| r.controller).collect();
    controllers.sort_by_key(|c| c.label());
    controllers.dedup();
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let (mut curves, mut bands) = (Vec::new(), Vec::new());
    for (k, c) in controllers.into_iter().enumerate() {
        let of_c: Vec<&&SweepRow> = mine.iter().filter(|r| r.controller == c).collect();
        let pts = |f: &dyn Fn(&SweepRow) -> Option<f64>| -> Vec<(f64, f64)> {
            of_c.iter().filter_map(|r| f(r).filter(|v| positive(*v)).map(|v| (r.speed_scale, v))).collect()
        };
        let c = c.label();
        let mut add = |name: String, points: Vec<(f64, f64)>, style| {
            if !points.is_empty() {
                curves.push(Curve { name, points, style, color: k });
            }
        };
        add(format!("{c} measured max |e|"), pts(&|r| Some(r.max_link_error_rad)), Style::Markers);
        let sdp = |r: &SweepRow| r.sdp_bound_rad.filter(|_| r.sdp_certified == Some(true));
        add(format!("{c} SDP bound (ultimate)"), pts(&sdp), Style::Line);
        add(
            format!("{c} paper bound (ultimate, estimate)"),
            pts(&|r| r.paper_bound_rad.filter(|_| r.paper_certified == Some(true))),
            Style::Dashed,
        );
        add(format!("{c} a-posteriori check"), pts(&|r| r.a_posteriori_bound_rad), Style::Dashed);
        let band: Vec<(f64, f64, f64)> = of_c
            .iter()
            .filter_map(|r| Some((r.speed_scale, r.measured_ultimate_link_error_rad?, sdp(r)?)))
            .filter(|&(_, lo, hi)| positive(lo) && positive(hi))
            .collect();
        if !band.is_empty() {
            bands.push(Band { name: format!("{c} measured → SDP bound"), points: band, color: k });
        }
    }
    let (mut xlo, mut xhi, mut ylo, mut yhi) = (f64::INFINITY, 0.0_f64, f64::INFINITY, 0.0_f64);
    for &(x, y) in curves.iter().flat_map(|c| &c.points) {
        (xlo, xhi, ylo, yhi) = (xlo.min(x), xhi.max(x), ylo.min(y), yhi.max(y));
    }
    for &(x, lo, hi) in bands.iter().flat_map(|b| &b.points) {
        (xlo, xhi, ylo, yhi) = (xlo.min(x), xhi.max(x), ylo.min(lo), yhi.max(hi));
    }
    if !(xlo.is_finite() && ylo.is_finite()) {
        return None;
    }
    let title = format!("{scenario}: link error and certified bounds vs trajectory speed");
    let chart = Chart {
        title: &title,
        size: (1160, 560),
        x: xlo..xhi.max(xlo * 1.01),
        y: ylo..yhi.max(ylo * 1.01),
        x_desc: "trajectory speed scale [×, 1 = the scenario's]",
        y_desc: "link error ‖Δθ_l‖ [rad]",
        x_scale: Scale::Log,
        y_scale: Scale::Log,
    };
    Some(figure(&chart, &curves, &bands))
}

/// One figure per scenario ([`scenario_chart`]), `sweep-<scenario>.svg` and `.png`.
pub fn write_plots(rows: &[SweepRow], dir: &Path) -> Result<(), SweepError> {
    let mut scenarios: Vec<&str> = rows.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.dedup();
    for scenario in scenarios {
        let Some(figure) = scenario_chart(rows, scenario) else { continue };
        let figure = figure.map_err(SweepError::Plot)?;
        let name = Path::new(scenario).file_stem().and_then(|s| s.to_str()).unwrap_or("sweep");
        write_figure(dir, &format!("sweep-{name}"), &figure).map_err(SweepError::Plot)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controllers::ControllerKind;
    use crate::output::plot::svg_texts;
    use crate::studies::sweep::SweepPoint;

    fn row(controller: ControllerKind, speed_scale: f64, error_rad: f64) -> SweepRow {
        let p = SweepPoint { scenario: "s".into(), controller, speed_scale, gravity_scale: 1.0 };
        SweepRow { max_link_error_rad: error_rad, error: None, ..SweepRow::failed(&p, String::new()) }
    }

    #[test]
    fn sweep_plot_has_decade_ticks_and_one_marker_per_swept_point() {
        use ControllerKind::{Ff7, Ff8, Rigid};
        let mut rows = Vec::new();
        for (c, e0) in [(Rigid, 3e-3), (Ff7, 1e-3), (Ff8, 1e-3)] {
            for v in [0.25, 0.5, 1.0, 2.0, 4.0] {
                let mut r = row(c, v, e0 * v * v);
                if c == Ff7 && v <= 1.0 {
                    (r.sdp_certified, r.sdp_bound_rad, r.measured_ultimate_link_error_rad) =
                        (Some(true), Some(20.0 * e0 * v), Some(0.5 * e0 * v));
                }
                rows.push(r);
            }
        }
        // A failed point (NaN error) and another gravity scale are not swept points of the plot.
        rows.push(row(Ff8, 8.0, f64::NAN));
        rows.push(SweepRow { gravity_scale: 2.0, ..row(Rigid, 1.0, 1e-2) });
        let svg = scenario_chart(&rows, "s").unwrap().unwrap().svg;
        assert_eq!(svg.matches("<circle").count(), 15);
        let texts = svg_texts(&svg);
        let ticks: Vec<&String> = texts.iter().filter(|t| t.parse::<f64>().is_ok()).collect();
        // Every numeric label is a decade: 1e-1 … 1e1 on x, 1e-5 … 1e-1 on y.
        assert!(ticks.iter().all(|t| t.starts_with("1e")), "{ticks:?}");
        for want in ["1e-1", "1e0", "1e1", "1e-5", "1e-4", "1e-3", "1e-2", "1e-1"] {
            assert!(ticks.iter().any(|t| *t == want), "{want} not in {ticks:?}");
        }
        assert!(texts.iter().any(|t| t.contains("FF7 measured → SDP bound")), "{texts:?}");
    }
}
