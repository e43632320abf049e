//! The sweep's plots: per scenario, error and bounds against speed.

use super::error::SweepError;
use super::run::SweepRow;
use crate::output::plot::{Chart, Series, line_chart_svg};
use crate::output::write_atomic;
use std::path::Path;

/// One SVG per scenario: measured max error, the paper bound (where finite) and the
/// a-posteriori bound against speed scale, log10 axes.
pub fn write_plots(rows: &[SweepRow], dir: &Path) -> Result<(), SweepError> {
    let mut scenarios: Vec<&str> = rows.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.dedup();
    for scenario in scenarios {
        let mine: Vec<&SweepRow> = rows.iter().filter(|r| r.scenario == scenario && r.gravity_scale == 1.0).collect();
        let mut series: Vec<Series> = Vec::new();
        let mut controllers: Vec<_> = mine.iter().map(|r| r.controller).collect();
        controllers.sort_by_key(|c| c.label());
        controllers.dedup();
        for c in controllers {
            let pts = |f: &dyn Fn(&SweepRow) -> Option<f64>| -> Vec<(f64, f64)> {
                mine.iter()
                    .filter(|r| r.controller == c)
                    .filter_map(|r| {
                        f(r).filter(|v| v.is_finite() && *v > 0.0).map(|v| (r.speed_scale.log10(), v.log10()))
                    })
                    .collect()
            };
            let c = c.label();
            series.push((format!("{c} measured max |e|"), pts(&|r| Some(r.max_link_error_rad))));
            series.push((format!("{c} paper bound"), pts(&|r| r.paper_bound_rad)));
            series.push((format!("{c} a-posteriori bound"), pts(&|r| r.a_posteriori_bound_rad)));
            series.push((format!("{c} SDP bound"), pts(&|r| r.sdp_bound_rad)));
        }
        series.retain(|(_, p)| !p.is_empty());
        let (mut xlo, mut xhi, mut ylo, mut yhi) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for (_, p) in &series {
            for &(x, y) in p {
                (xlo, xhi, ylo, yhi) = (xlo.min(x), xhi.max(x), ylo.min(y), yhi.max(y));
            }
        }
        if !(xlo.is_finite() && ylo.is_finite()) {
            continue;
        }
        let (xhi, yhi) = (xhi.max(xlo + 1e-3), yhi.max(ylo + 1e-3));
        let title = format!("{scenario}: link error and bounds vs trajectory speed");
        let chart = Chart {
            title: &title,
            size: (960, 560),
            x: xlo..xhi,
            y: (ylo - 0.2)..(yhi + 0.2),
            x_desc: "log10 speed scale",
            y_desc: "log10 rad",
        };
        let svg = line_chart_svg(&chart, &series).map_err(SweepError::Plot)?;
        let name = Path::new(scenario).file_stem().and_then(|s| s.to_str()).unwrap_or("sweep");
        write_atomic(&dir.join(format!("sweep-{name}.svg")), svg.as_bytes()).map_err(SweepError::Plot)?;
    }
    Ok(())
}
