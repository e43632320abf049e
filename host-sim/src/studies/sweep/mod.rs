//! `host-sim sweep`: scenarios × controllers × trajectory speed scales (× gravity scales), each
//! run with its certificates (the paper's; the SDP one with `--sdp`), in parallel (rayon), shardable (`--shard K/N`, point `i` belongs to shard
//! `i mod N + 1`) so a batch scheduler's job array can spread a big sweep, then merged
//! (`host-sim sweep-merge`) into one CSV, plots and the certified speed limits.

use crate::studies::demo;
use crate::scenario::{FeedforwardName, ScenarioError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One point of the sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPoint {
    /// Shipped scenario name or path.
    pub scenario: String,
    /// Controller.
    pub controller: FeedforwardName,
    /// Trajectory speed scale.
    pub speed_scale: f64,
    /// Gravity scale (plant and model): `γ_R` of FF7 is proportional to it.
    pub gravity_scale: f64,
}

/// Every point, in a fixed order (scenario, controller, gravity, speed).
pub fn points(
    scenarios: &[String],
    controllers: &[FeedforwardName],
    speeds: &[f64],
    gravity_scales: &[f64],
) -> Vec<SweepPoint> {
    let mut out = Vec::new();
    for s in scenarios {
        for &c in controllers {
            for &g in gravity_scales {
                for &v in speeds {
                    out.push(SweepPoint { scenario: s.clone(), controller: c, speed_scale: v, gravity_scale: g });
                }
            }
        }
    }
    out
}

/// `K/N` (1-based) as given on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `1..=count`.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (k, n) = s.split_once('/').ok_or_else(|| format!("--shard {s}: expected K/N, e.g. 3/8"))?;
        let parse = |v: &str| v.trim().parse::<usize>().map_err(|e| format!("--shard {s}: {e}"));
        let (index, count) = (parse(k)?, parse(n)?);
        if count == 0 || index == 0 || index > count {
            return Err(format!("--shard {s}: need 1 ≤ K ≤ N"));
        }
        Ok(Self { index, count })
    }
}

impl Shard {
    /// The whole sweep in one shard.
    pub const ALL: Self = Self { index: 1, count: 1 };

    /// This shard's points (round robin, so shards get a similar mix of cheap and costly runs).
    pub fn select(&self, points: Vec<SweepPoint>) -> Vec<SweepPoint> {
        points.into_iter().enumerate().filter(|(i, _)| i % self.count + 1 == self.index).map(|(_, p)| p).collect()
    }
}

/// One CSV row: a run and its best certificate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// Scenario.
    pub scenario: String,
    /// Arm.
    pub arm: String,
    /// Controller label.
    pub controller: String,
    /// Speed scale.
    pub speed_scale: f64,
    /// Gravity scale.
    pub gravity_scale: f64,
    /// Largest link error over joints and time, rad.
    pub max_link_error_rad: f64,
    /// Largest per-joint RMS link error, rad.
    pub rms_link_error_rad: f64,
    /// Largest final link error, rad.
    pub final_link_error_rad: f64,
    /// Decay rate of `‖Δθ_l‖` once the reference is at rest (least-squares slope of `−ln‖Δθ_l‖`
    /// over the final hold), 1/s; empty if the error does not decay there (rest error, or the
    /// hold is too short).
    pub settling_rate_per_s: Option<f64>,
    /// Ultimate link error (second half), rad; empty without a certificate.
    pub measured_ultimate_link_error_rad: Option<f64>,
    /// Some joint hit its torque limit during the run.
    pub saturated: bool,
    /// The paper's certificate holds in at least one coordinate system *and* its hypotheses
    /// (no saturation, perturbation bound, region, deflection range) held along this run.
    pub paper_certified: Option<bool>,
    /// Coordinates of the best paper variant.
    pub paper_coordinates: Option<String>,
    /// Its ultimate bound on `‖Δθ_l‖`, rad (infinite when not certified).
    pub paper_bound_rad: Option<f64>,
    /// Its worst condition, and by how many decades it fails.
    pub paper_worst_condition: Option<String>,
    /// Decades of the worst condition.
    pub paper_worst_decades: Option<f64>,
    /// The a-posteriori bound (paper route, V̇_2 along the run), rad.
    pub a_posteriori_bound_rad: Option<f64>,
    /// The SDP certificate was found, verified, *and* its hypotheses held along this run (empty:
    /// not searched).
    pub sdp_certified: Option<bool>,
    /// Its ultimate bound on `‖Δθ_l‖`, rad.
    pub sdp_bound_rad: Option<f64>,
    /// Its decay rate `σ`, 1/s.
    pub sdp_sigma_per_s: Option<f64>,
    /// Seconds for the run and its certificate.
    pub elapsed_s: f64,
}

/// What a sweep produced: a row per point run, and the points that do not apply (FF1 on an arm
/// with gyroscopic coupling), each with the reason.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SweepResult {
    /// Rows.
    pub rows: Vec<SweepRow>,
    /// Points left out, and why.
    pub skipped: Vec<String>,
}

/// Run every point (in parallel), calling `progress` after each; `sdp` also searches the SDP
/// certificate at every point.
pub fn run(points: &[SweepPoint], sdp: bool, progress: impl Fn() + Sync) -> Result<SweepResult, String> {
    use rayon::prelude::*;
    let results: Vec<Result<Result<SweepRow, String>, String>> = points
        .par_iter()
        .map(|p| {
            let start = std::time::Instant::now();
            let what = format!("{} {} ×{} g×{}", p.scenario, p.controller.label(), p.speed_scale, p.gravity_scale);
            let variant = demo::Variant { speed_scale: p.speed_scale, gravity_scale: p.gravity_scale, sdp };
            let run = match demo::run_variant_with(&p.scenario, p.controller, &variant, |_| {}) {
                Ok(run) => run,
                Err(ScenarioError::ExactInverse(e)) => {
                    progress();
                    return Ok(Err(format!("{what}: {e}")));
                }
                Err(e) => return Err(format!("{what}: {e}")),
            };
            let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
            let best = run.certificate.as_ref().and_then(|c| c.best());
            let sdp_outcome = run.certificate.as_ref().and_then(|c| c.sdp.as_ref());
            let sdp_found = sdp_outcome.and_then(|o| o.certificate.as_ref().zip(o.check.as_ref()));
            let row = SweepRow {
                scenario: p.scenario.clone(),
                arm: run.arm.clone(),
                controller: p.controller.label().into(),
                speed_scale: p.speed_scale,
                gravity_scale: p.gravity_scale,
                max_link_error_rad: max(&run.summary.max_link_error_rad),
                rms_link_error_rad: max(&run.summary.rms_link_error_rad),
                final_link_error_rad: max(&run.summary.final_link_error_rad),
                settling_rate_per_s: settling_rate_per_s(&run),
                measured_ultimate_link_error_rad: best.map(|b| b.check.measured_ultimate_link_error_rad),
                saturated: run.summary.saturation_time_s.iter().any(|t| *t > 0.0),
                paper_certified: run
                    .certificate
                    .as_ref()
                    .map(|c| c.variants.iter().any(|v| v.variant.certificate.certified && v.check.hypotheses_hold)),
                paper_coordinates: best.map(|b| b.variant.certificate.coordinates.clone()),
                paper_bound_rad: best.map(|b| b.variant.certificate.ultimate_link_error_bound_rad),
                paper_worst_condition: best
                    .and_then(|b| b.variant.certificate.worst_condition().map(|w| w.name.to_string())),
                paper_worst_decades: best.and_then(|b| b.variant.certificate.worst_condition().map(|w| w.decades())),
                a_posteriori_bound_rad: best.map(|b| b.check.a_posteriori_link_error_bound_rad),
                sdp_certified: sdp_outcome.map(|_| sdp_found.is_some_and(|(_, k)| k.hypotheses_hold)),
                sdp_bound_rad: sdp_found.map(|(c, _)| c.ultimate_link_error_bound_rad),
                sdp_sigma_per_s: sdp_found.map(|(c, _)| c.sigma_per_s),
                elapsed_s: start.elapsed().as_secs_f64(),
            };
            progress();
            Ok(Ok(row))
        })
        .collect();
    let mut out = SweepResult::default();
    for r in results {
        match r? {
            Ok(row) => out.rows.push(row),
            Err(skipped) => out.skipped.push(skipped),
        }
    }
    Ok(out)
}

/// Length of the window, from the moment the reference stops, over which the rate at rest is
/// fitted: the same at every speed scale, so the rates compare (the final hold is at least the
/// scenario's extra 0.5 s).
pub const SETTLING_WINDOW_S: f64 = 0.5;

/// The measured convergence rate at rest: over the first [`SETTLING_WINDOW_S`] after the
/// reference stops for good, the least-squares slope of `−ln‖Δθ_l(t)‖`, fitted while the error is
/// above a thousandth of its value when the reference stopped. `None` if that stretch is shorter
/// than 50 ms or the error does not fall by 10× over it (a rest error: the rigid and cascaded
/// loops).
pub fn settling_rate_per_s(run: &crate::scenario::RunOutput) -> Option<f64> {
    let m = run.joint_names.len();
    let col = |name: &str| run.columns.iter().position(|c| c.starts_with(name));
    let (desired, actual) = (col("link_angle_desired_rad.")?, col("link_angle_rad.")?);
    let rows = &run.trace;
    let last = rows.last()?;
    let at_rest = |r: &Vec<f64>| (0..m).all(|i| r[desired + i] == last[desired + i]);
    let start = rows.iter().rposition(|r| !at_rest(r)).map_or(0, |k| k + 1);
    let error = |r: &Vec<f64>| (0..m).map(|i| (r[actual + i] - r[desired + i]).powi(2)).sum::<f64>().sqrt();
    let t_stop = rows.get(start)?[0];
    let end = rows[start..].iter().position(|r| r[0] > t_stop + SETTLING_WINDOW_S).map_or(rows.len(), |k| start + k);
    let rest = &rows[start..end];
    let (first, final_row) = (rest.first()?, rest.last()?);
    if final_row[0] - first[0] < 0.05 || error(final_row) > 0.1 * error(first) {
        return None;
    }
    let floor = 1e-3 * error(first);
    let points: Vec<(f64, f64)> =
        rest.iter().filter(|r| error(r) > floor && error(r) > 0.0).map(|r| (r[0], error(r).ln())).collect();
    if points.len() < 10 {
        return None;
    }
    least_squares_slope(&points).map(|slope| -slope)
}

fn sort(rows: &mut [SweepRow]) {
    rows.sort_by(|a, b| {
        (&a.scenario, &a.controller)
            .cmp(&(&b.scenario, &b.controller))
            .then(a.gravity_scale.total_cmp(&b.gravity_scale))
            .then(a.speed_scale.total_cmp(&b.speed_scale))
    });
}

fn same_point(a: &SweepRow, b: &SweepRow) -> bool {
    a.scenario == b.scenario
        && a.controller == b.controller
        && a.speed_scale == b.speed_scale
        && a.gravity_scale == b.gravity_scale
}

/// Write rows as CSV (sorted), atomically.
pub fn write_csv(rows: &[SweepRow], path: &Path) -> Result<(), String> {
    let mut rows = rows.to_vec();
    sort(&mut rows);
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        w.serialize(r).map_err(|e| e.to_string())?;
    }
    let bytes = w.into_inner().map_err(|e| e.to_string())?;
    crate::output::write_atomic(path, &bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Read a CSV written by [`write_csv`].
pub fn read_csv(path: &Path) -> Result<Vec<SweepRow>, String> {
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    r.deserialize().map(|row| row.map_err(|e| format!("{}: {e}", path.display()))).collect()
}

/// Merge shard files; a point present twice (same scenario, controller, speed) is an error.
pub fn merge(files: &[impl AsRef<Path>]) -> Result<Vec<SweepRow>, String> {
    let mut rows = Vec::new();
    for f in files {
        rows.extend(read_csv(f.as_ref())?);
    }
    sort(&mut rows);
    for w in rows.windows(2) {
        if same_point(&w[0], &w[1]) {
            return Err(format!(
                "point {} {} ×{} g×{} appears in two shards",
                w[0].scenario, w[0].controller, w[0].speed_scale, w[0].gravity_scale
            ));
        }
    }
    Ok(rows)
}

/// Which certificate a speed limit is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The paper's Section 8 certificate (best coordinates).
    Paper,
    /// The SDP certificate.
    Sdp,
}

impl Method {
    /// Label.
    pub fn label(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Sdp => "SDP",
        }
    }

    fn certified(self, r: &SweepRow) -> Option<bool> {
        match self {
            Self::Paper => r.paper_certified,
            Self::Sdp => r.sdp_certified,
        }
    }
}

/// The largest swept speed scale up to which every point of (scenario, controller) is certified
/// by `method` at gravity scale 1 (`None`: not certified even at the slowest). Controllers without
/// that certificate are left out.
pub fn certified_speed_limits(rows: &[SweepRow], method: Method) -> Vec<(String, String, Option<f64>)> {
    let mut sorted: Vec<SweepRow> = rows.iter().filter(|r| r.gravity_scale == 1.0).cloned().collect();
    sort(&mut sorted);
    let mut out: Vec<(String, String, Option<f64>)> = Vec::new();
    let mut stopped = false;
    for r in &sorted {
        let Some(certified) = method.certified(r) else { continue };
        let same = out.last().is_some_and(|(s, c, _)| *s == r.scenario && *c == r.controller);
        if !same {
            out.push((r.scenario.clone(), r.controller.clone(), None));
            stopped = false;
        }
        let last = out.last_mut().map(|(_, _, l)| l);
        if let Some(limit) = last {
            if certified && !stopped {
                *limit = Some(r.speed_scale);
            } else {
                stopped = true;
            }
        }
    }
    out
}

/// One SVG per scenario: measured max error, the paper bound (where finite) and the
/// a-posteriori bound against speed scale, log10 axes.
pub fn write_plots(rows: &[SweepRow], dir: &Path) -> Result<(), String> {
    use plotters::prelude::*;
    let io = |e: &dyn std::fmt::Display| e.to_string();
    let mut scenarios: Vec<&str> = rows.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.dedup();
    for scenario in scenarios {
        let mine: Vec<&SweepRow> = rows.iter().filter(|r| r.scenario == scenario && r.gravity_scale == 1.0).collect();
        let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        let mut controllers: Vec<&str> = mine.iter().map(|r| r.controller.as_str()).collect();
        controllers.sort();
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
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (960, 560)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| io(&e))?;
            let mut chart = ChartBuilder::on(&root)
                .caption(format!("{scenario}: link error and bounds vs trajectory speed"), ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(64)
                .build_cartesian_2d(xlo..xhi, (ylo - 0.2)..(yhi + 0.2))
                .map_err(|e| io(&e))?;
            chart.configure_mesh().x_desc("log10 speed scale").y_desc("log10 rad").draw().map_err(|e| io(&e))?;
            for (k, (name, p)) in series.iter().enumerate() {
                let color = Palette99::pick(k).to_rgba();
                chart
                    .draw_series(LineSeries::new(p.iter().copied(), color))
                    .map_err(|e| io(&e))?
                    .label(name.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
            }
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE.mix(0.8))
                .draw()
                .map_err(|e| io(&e))?;
            root.present().map_err(|e| io(&e))?;
        }
        let name = Path::new(scenario).file_stem().and_then(|s| s.to_str()).unwrap_or("sweep");
        crate::output::write_atomic(&dir.join(format!("sweep-{name}.svg")), svg.as_bytes()).map_err(|e| io(&e))?;
    }
    Ok(())
}

/// Markdown: the certified speed limit per scenario, controller and method, and the max-error
/// ratios of the cascaded baseline and of FF7/FF8 to the exact inverse FF1 (where it applies).
pub fn summary_markdown(rows: &[SweepRow]) -> String {
    let mut out = String::from(
        "| scenario | controller | certified speed limit, paper | certified speed limit, SDP |\n|---|---|---|---|\n",
    );
    let paper = certified_speed_limits(rows, Method::Paper);
    let sdp = certified_speed_limits(rows, Method::Sdp);
    let show = |l: Option<&Option<f64>>| match l {
        None => "not searched".to_string(),
        Some(None) => "none in the sweep".to_string(),
        Some(Some(v)) => format!("×{v}"),
    };
    for (s, c, l) in &paper {
        let other = sdp.iter().find(|(s2, c2, _)| s2 == s && c2 == c).map(|(_, _, l)| l);
        out += &format!("| {s} | {c} | {} | {} |\n", show(Some(l)), show(other));
    }
    let find = |s: &str, c: &str, v: f64| {
        rows.iter()
            .find(|r| r.scenario == s && r.controller == c && r.speed_scale == v && r.gravity_scale == 1.0)
            .map(|r| r.max_link_error_rad)
    };
    out += "\n| scenario | speed | max error cascaded / FF7 | cascaded / FF8 | FF7 / FF1 | FF8 / FF1 | FF1 max error rad |\n|---|---|---|---|---|---|---|\n";
    let mut keys: Vec<(&str, f64)> =
        rows.iter().filter(|r| r.gravity_scale == 1.0).map(|r| (r.scenario.as_str(), r.speed_scale)).collect();
    keys.sort_by(|a, b| a.0.cmp(b.0).then(a.1.total_cmp(&b.1)));
    keys.dedup();
    for (scenario, speed) in keys {
        let ratio = |a: &str, b: &str| match (find(scenario, a, speed), find(scenario, b, speed)) {
            (Some(x), Some(y)) if y > 0.0 => format!("{:.3}", x / y),
            _ => "–".into(),
        };
        let ff1 = find(scenario, "FF1", speed).map_or("–".into(), |e| format!("{e:.2e}"));
        out += &format!(
            "| {scenario} | ×{speed} | {} | {} | {} | {} | {ff1} |\n",
            ratio("cascaded", "FF7"),
            ratio("cascaded", "FF8"),
            ratio("FF7", "FF1"),
            ratio("FF8", "FF1")
        );
    }
    out
}

/// Least-squares slope of `log y` against `log x` (the exponent of `y ∝ x^k`).
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> =
        points.iter().filter(|(x, y)| *x > 0.0 && *y > 0.0).map(|(x, y)| (x.ln(), y.ln())).collect();
    least_squares_slope(&pts)
}

/// Least-squares slope of `y` against `x` (`None` for fewer than two points or constant `x`).
fn least_squares_slope(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The paper's Tables 1–2 from measurements, one table per scenario: the stability type observed,
/// how the error scales with speed (`γ_d ∝ s`, `γ_dd ∝ s²`, so an exponent near 2 says the
/// omitted `M θ̈_d` dominates, near 1 that velocity terms do) and with gravity (`γ_R ∝` gravity
/// for FF7), the paper's prediction, and whether the paper's certificate holds anywhere in the
/// sweep. Speed fits use the gravity-1 runs; gravity fits the speed-1 runs.
pub fn tables_markdown(rows: &[SweepRow]) -> String {
    let mut out = String::new();
    let mut scenarios: Vec<&str> = rows.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.sort();
    scenarios.dedup();
    for scenario in scenarios {
        out += &format!(
            "\n### {scenario}\n\n| controller | paper (Table 1): stability | observed (unsaturated runs) | max error ∝ speed^k | final error ∝ speed^k | max error ∝ gravity^k (γ_R) | rate at rest 1/s, speed ×1 | rate ∝ speed^k | rate ∝ gravity^k | torque saturates from | paper certificate |\n|---|---|---|---|---|---|---|---|---|---|---|\n"
        );
        let mut controllers: Vec<&str> =
            rows.iter().filter(|r| r.scenario == scenario).map(|r| r.controller.as_str()).collect();
        controllers.sort();
        controllers.dedup();
        for c in controllers {
            let all: Vec<&SweepRow> = rows.iter().filter(|r| r.scenario == scenario && r.controller == c).collect();
            // The paper's analysis is of the unsaturated loop: fit and classify on those runs.
            let unsaturated: Vec<&SweepRow> = all.iter().copied().filter(|r| !r.saturated).collect();
            let mine: Vec<&SweepRow> = unsaturated.iter().copied().filter(|r| r.gravity_scale == 1.0).collect();
            let by_gravity: Vec<&SweepRow> = unsaturated.iter().copied().filter(|r| r.speed_scale == 1.0).collect();
            let saturates_from = all
                .iter()
                .filter(|r| r.saturated && r.gravity_scale == 1.0)
                .map(|r| r.speed_scale)
                .fold(f64::INFINITY, f64::min);
            let bounded = unsaturated.iter().all(|r| r.max_link_error_rad.is_finite() && r.max_link_error_rad < 1.0);
            let converges = unsaturated.iter().all(|r| r.final_link_error_rad < 1e-5);
            let observed = match (bounded, converges) {
                (true, true) => "bounded in motion (Lagrange), → 0 at rest",
                (true, false) => "bounded, non-zero error at rest",
                _ => "large error (> 1 rad)",
            };
            let paper = match c {
                "FF1" => "local exponential",
                "FF7" => "Lagrange; small enough (γ_d, γ_R)",
                "FF8" => "Lagrange; small enough (γ_d)",
                "rigid" => "(not in the paper: u_ff = 0)",
                _ => "(not in the paper)",
            };
            let fit = |set: &[&SweepRow], x: &dyn Fn(&SweepRow) -> f64, y: &dyn Fn(&SweepRow) -> f64| {
                log_log_slope(&set.iter().map(|r| (x(r), y(r))).collect::<Vec<_>>())
                    .map_or("–".into(), |k| format!("{k:.2}"))
            };
            let certified = mine.iter().filter_map(|r| r.paper_certified).collect::<Vec<_>>();
            let cert = if certified.is_empty() {
                "n/a".to_string()
            } else {
                format!("{}/{} speeds", certified.iter().filter(|c| **c).count(), certified.len())
            };
            let sat = if saturates_from.is_finite() { format!("×{saturates_from}") } else { "–".into() };
            fn rated<'r>(set: &[&'r SweepRow]) -> Vec<&'r SweepRow> {
                set.iter().copied().filter(|r| r.settling_rate_per_s.is_some_and(|v| v > 0.0)).collect()
            }
            let rate = |r: &SweepRow| r.settling_rate_per_s.unwrap_or(f64::NAN);
            let nominal = mine
                .iter()
                .find(|r| r.speed_scale == 1.0)
                .and_then(|r| r.settling_rate_per_s)
                .map_or("–".into(), |v| format!("{v:.1}"));
            out += &format!(
                "| {c} | {paper} | {observed} | {} | {} | {} | {nominal} | {} | {} | {sat} | {cert} |\n",
                fit(&mine, &|r| r.speed_scale, &|r| r.max_link_error_rad),
                fit(&mine, &|r| r.speed_scale, &|r| r.final_link_error_rad),
                fit(&by_gravity, &|r| r.gravity_scale, &|r| r.max_link_error_rad),
                fit(&rated(&mine), &|r| r.speed_scale, &rate),
                fit(&rated(&by_gravity), &|r| r.gravity_scale, &rate),
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_log_slope_recovers_the_exponent() {
        let pts: Vec<(f64, f64)> = [0.25, 0.5, 1.0, 2.0].iter().map(|&x| (x, 3e-3 * x * x)).collect();
        assert!((log_log_slope(&pts).unwrap() - 2.0).abs() < 1e-12);
        assert!(log_log_slope(&pts[..1]).is_none());
    }

    fn synthetic_run(error: impl Fn(f64) -> f64) -> crate::scenario::RunOutput {
        // One joint: the reference moves until t = 1 s, then rests at 0.5 rad for 1 s.
        let trace = (0..2000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let desired = if t < 1.0 { 0.5 * t } else { 0.5 };
                vec![t, desired, desired + error(t)]
            })
            .collect();
        crate::scenario::RunOutput {
            arm: "a".into(),
            joint_names: vec!["j".into()],
            trace,
            columns: vec!["time_s".into(), "link_angle_desired_rad.j".into(), "link_angle_rad.j".into()],
            summary: plant::closed_loop::Summary::default(),
            certificate: None,
            certificate_note: None,
        }
    }

    #[test]
    fn settling_rate_is_the_decay_rate_at_rest_and_none_for_a_rest_error() {
        let decaying = synthetic_run(|t| if t < 1.0 { 1e-3 } else { 1e-3 * (-7.0 * (t - 1.0)).exp() });
        let rate = settling_rate_per_s(&decaying).unwrap();
        assert!((rate - 7.0).abs() < 1e-6, "{rate}");
        // Only the first SETTLING_WINDOW_S counts: a slower tail after it does not change the rate.
        let two_rates = synthetic_run(|t| match t {
            t if t < 1.0 => 1e-3,
            t if t < 1.5 => 1e-3 * (-7.0 * (t - 1.0)).exp(),
            t => 1e-3 * (-3.5f64).exp() * (-(t - 1.5)).exp(),
        });
        let rate = settling_rate_per_s(&two_rates).unwrap();
        assert!((rate - 7.0).abs() < 0.05, "{rate}");
        // A rest error (the rigid loop's spring deflection) does not decay.
        assert_eq!(settling_rate_per_s(&synthetic_run(|_| 2e-3)), None);
    }

    #[test]
    fn shards_partition_the_points() {
        let p = points(
            &["a".into(), "b".into()],
            &[FeedforwardName::Ff7, FeedforwardName::Ff8],
            &[0.5, 1.0, 2.0],
            &[1.0, 2.0],
        );
        assert_eq!(p.len(), 24);
        let mut seen = Vec::new();
        for k in 1..=5 {
            let shard: Shard = format!("{k}/5").parse().unwrap();
            seen.extend(shard.select(p.clone()));
        }
        assert_eq!(seen.len(), p.len());
        for q in &p {
            assert_eq!(seen.iter().filter(|s| *s == q).count(), 1, "{q:?}");
        }
        assert!("0/3".parse::<Shard>().is_err() && "4/3".parse::<Shard>().is_err() && "x".parse::<Shard>().is_err());
    }

    fn row(scenario: &str, controller: &str, speed: f64, certified: Option<bool>) -> SweepRow {
        SweepRow {
            scenario: scenario.into(),
            arm: scenario.into(),
            controller: controller.into(),
            speed_scale: speed,
            gravity_scale: 1.0,
            max_link_error_rad: 1e-3 * speed,
            rms_link_error_rad: 0.0,
            final_link_error_rad: 0.0,
            settling_rate_per_s: None,
            measured_ultimate_link_error_rad: None,
            saturated: false,
            paper_certified: certified,
            paper_coordinates: None,
            paper_bound_rad: None,
            paper_worst_condition: None,
            paper_worst_decades: None,
            a_posteriori_bound_rad: None,
            sdp_certified: None,
            sdp_bound_rad: None,
            sdp_sigma_per_s: None,
            elapsed_s: 0.0,
        }
    }

    #[test]
    fn speed_limit_is_the_last_certified_speed_before_the_first_failure() {
        let rows = vec![
            row("s", "FF8", 2.0, Some(false)),
            row("s", "FF8", 0.5, Some(true)),
            row("s", "FF8", 1.0, Some(true)),
            row("s", "FF8", 4.0, Some(true)), // certified again past a failure: not counted
            row("s", "FF7", 0.5, Some(false)),
            row("s", "cascaded", 0.5, None),
            // Another gravity scale is not part of the speed limit.
            SweepRow { gravity_scale: 2.0, ..row("s", "FF8", 2.0, Some(true)) },
            SweepRow { sdp_certified: Some(true), ..row("s", "rigid", 1.0, Some(false)) },
        ];
        let limits = certified_speed_limits(&rows, Method::Paper);
        assert_eq!(
            limits,
            vec![
                ("s".into(), "FF7".into(), None),
                ("s".into(), "FF8".into(), Some(1.0)),
                ("s".into(), "rigid".into(), None)
            ]
        );
        assert_eq!(certified_speed_limits(&rows, Method::Sdp), vec![("s".into(), "rigid".into(), Some(1.0))]);
    }

    #[test]
    fn shard_files_merge_and_duplicates_are_rejected() {
        let dir = std::env::temp_dir().join(format!("host-sim-sweep-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let points = points(
            &["spong1".into(), "planar2".into()],
            &[FeedforwardName::Ff8, FeedforwardName::Cascaded, FeedforwardName::Ff1],
            &[0.5],
            &[1.0],
        );
        let a = Shard { index: 1, count: 2 }.select(points.clone());
        let b = Shard { index: 2, count: 2 }.select(points);
        let (fa, fb) = (dir.join("a.csv"), dir.join("b.csv"));
        let (ra, rb) = (run(&a, false, || {}).unwrap(), run(&b, false, || {}).unwrap());
        // FF1 does not apply to planar2 (its elbow rotor rides on link 1): skipped, with the reason.
        let skipped: Vec<&String> = ra.skipped.iter().chain(rb.skipped.iter()).collect();
        assert_eq!(skipped.len(), 1, "{skipped:?}");
        assert!(skipped[0].contains("planar2 FF1") && skipped[0].contains("M_12"), "{}", skipped[0]);
        write_csv(&ra.rows, &fa).unwrap();
        write_csv(&rb.rows, &fb).unwrap();
        let merged = merge(&[&fa, &fb]).unwrap();
        assert_eq!(merged.len(), 5);
        let ff1 = merged.iter().find(|r| r.controller == "FF1").unwrap();
        let ff8 = merged.iter().find(|r| r.controller == "FF8" && r.scenario == "spong1").unwrap();
        assert!(ff1.max_link_error_rad < ff8.max_link_error_rad / 10.0, "{ff1:?} vs {ff8:?}");
        assert!(summary_markdown(&merged).contains("| spong1 | ×0.5 |"));
        assert_eq!(ff8.paper_certified, Some(true), "{ff8:?}");
        assert!(merged.iter().filter(|r| r.controller == "cascaded").all(|r| r.paper_certified.is_none()));
        assert!(merge(&[&fa, &fa]).unwrap_err().contains("two shards"));
        write_plots(&merged, &dir).unwrap();
        assert!(dir.join("sweep-spong1.svg").exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
