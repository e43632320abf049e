//! The sweep's Markdown reports: certified speed limits and error ratios (`summary.md`'s
//! first part), and the paper's Tables 1–2 from measurements.

use super::fit::log_log_slope;
use super::limits::{Method, certified_speed_limits, limit_of};
use super::run::SweepRow;
use crate::controllers::ControllerKind;

/// `summary.md`: [`summary_markdown`], then the measured Tables 1–2 ([`tables_markdown`]).
pub fn summary_md(rows: &[SweepRow]) -> String {
    summary_markdown(rows) + "\n## Tables 1–2, measured\n" + &tables_markdown(rows)
}

/// Markdown: the certified speed limit per scenario, controller and method, and the max-error
/// ratios of the cascaded baseline and of FF7/FF8 to the exact inverse FF1 (where it applies).
pub fn summary_markdown(rows: &[SweepRow]) -> String {
    use ControllerKind::{Cascaded, Ff1, Ff7, Ff8};
    let mut out = String::from(
        "| scenario | controller | basis | certified speed limit, paper | certified speed limit, SDP |\n|---|---|---|---|---|\n",
    );
    let paper = certified_speed_limits(rows, Method::Paper);
    let sdp = certified_speed_limits(rows, Method::Sdp);
    let show = |l: Option<&Option<f64>>| match l {
        None => "not searched".to_string(),
        Some(None) => "none in the sweep".to_string(),
        Some(Some(v)) => format!("×{v}"),
    };
    for l in &paper {
        let other = limit_of(&sdp, &l.scenario, l.controller).map(|l| &l.speed_scale);
        out += &format!(
            "| {} | {} | {} | {} | {} |\n",
            l.scenario,
            l.controller.label(),
            l.basis.as_deref().unwrap_or("-"),
            show(Some(&l.speed_scale)),
            show(other)
        );
    }
    let find = |s: &str, c: ControllerKind, v: f64| {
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
        let ratio = |a: ControllerKind, b: ControllerKind| match (find(scenario, a, speed), find(scenario, b, speed)) {
            (Some(x), Some(y)) if y > 0.0 => format!("{:.3}", x / y),
            _ => "–".into(),
        };
        let ff1 = find(scenario, Ff1, speed).map_or("–".into(), |e| format!("{e:.2e}"));
        out += &format!(
            "| {scenario} | ×{speed} | {} | {} | {} | {} | {ff1} |\n",
            ratio(Cascaded, Ff7),
            ratio(Cascaded, Ff8),
            ratio(Ff7, Ff1),
            ratio(Ff8, Ff1)
        );
    }
    out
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
        let mut controllers: Vec<ControllerKind> =
            rows.iter().filter(|r| r.scenario == scenario).map(|r| r.controller).collect();
        controllers.sort_by_key(|c| c.label());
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
                ControllerKind::Ff1 => "local exponential",
                ControllerKind::Ff7 => "Lagrange; small enough (γ_d, γ_R)",
                ControllerKind::Ff8 => "Lagrange; small enough (γ_d)",
                ControllerKind::Rigid => "(not in the paper: u_ff = 0)",
                ControllerKind::Cascaded => "(not in the paper)",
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
                "| {} | {paper} | {observed} | {} | {} | {} | {nominal} | {} | {} | {sat} | {cert} |\n",
                c.label(),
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
