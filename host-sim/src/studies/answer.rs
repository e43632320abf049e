//! The demo's first screen: one row per arm and controller with the measured max link error,
//! the certified bound (or why there is none, in words), the bound's basis as its certificate's
//! own assumption list states it, and the certified speed limit from the sweep.

use crate::controllers::ControllerKind;
use crate::studies::demo::DemoRow;
use crate::studies::sweep::{Method, SpeedLimit, SweepRow, certified_speed_limits, limit_of};
use certificate::RunCertificate;
use certificate::paper::constants::Knowledge;
use certificate::sdp::BasisReason;

/// A hypothesis a certified bound takes from the run, or checks only along it (then the bound
/// is a posteriori: a check of that run, not a guarantee for others).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunChecked {
    /// A reason of the certificate crate's basis ([`certificate::sdp::SdpCertificate::basis_reasons`]):
    /// FF8's own ticks, time-sampled suprema, motor-error margins not derived.
    Basis(BasisReason),
    /// The paper certificate: configuration suprema sampled on a grid (an estimate), spring
    /// deflections inside the stated range checked along the run.
    GridSuprema,
}

impl RunChecked {
    /// Tag in the basis column.
    pub fn tag(self) -> &'static str {
        match self {
            Self::Basis(r) => r.tag(),
            Self::GridSuprema => "grid, δ range",
        }
    }

    /// What the tag means (the legend under the table).
    pub fn meaning(self) -> &'static str {
        match self {
            Self::Basis(r) => r.meaning(),
            Self::GridSuprema => {
                "paper certificate: configuration suprema sampled on a grid (an estimate), deflections checked on the run"
            }
        }
    }
}

/// Which certificate gave a bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// The SDP certificate: bound on `‖Δθ_l‖` for all `t ≥ 0`.
    Sdp,
    /// The paper's Section 8 certificate: ultimate bound on `‖Δθ_l‖`.
    Paper,
}

/// A row's verdict.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Certified, with its hypotheses holding along the run.
    Certified {
        /// Bound on `‖Δθ_l‖`, rad.
        bound_rad: f64,
        /// Which certificate.
        source: Source,
        /// Hypotheses from or checked only on the run (empty: a priori).
        run_checked: Vec<RunChecked>,
    },
    /// Why not, in words.
    NotCertified(String),
}

/// One row of the first screen.
#[derive(Clone, Debug, PartialEq)]
pub struct AnswerRow {
    /// Scenario.
    pub scenario: String,
    /// Controller.
    pub controller: ControllerKind,
    /// Largest link error over joints and time, rad.
    pub max_link_error_rad: f64,
    /// Certified or why not.
    pub verdict: Verdict,
    /// Certified speed limits, e.g. `SDP ×2, paper ×2`, `SDP not swept, paper none`.
    pub speed_limit: String,
}

/// The basis of the SDP certificate of `c`: its own, from its fields.
fn sdp_basis(c: &certificate::sdp::SdpCertificate) -> Vec<RunChecked> {
    c.basis_reasons().into_iter().map(RunChecked::Basis).collect()
}

/// The certified bound of a run's certificates (the SDP's where it holds, else the paper's
/// smallest certified one), or why there is none.
fn verdict(c: &RunCertificate, sdp_skipped: Option<&str>) -> Verdict {
    if let Some(sdp) = &c.sdp
        && let (Some(cert), Some(check)) = (&sdp.certificate, &sdp.check)
        && check.hypotheses_hold
    {
        return Verdict::Certified {
            bound_rad: cert.link_error_bound_rad,
            source: Source::Sdp,
            run_checked: sdp_basis(cert),
        };
    }
    let paper = c
        .variants
        .iter()
        .filter(|v| v.variant.certificate.certified && v.check.hypotheses_hold)
        .map(|v| v.variant.certificate.ultimate_link_error_bound_rad)
        .fold(f64::INFINITY, f64::min);
    if paper.is_finite() {
        let mut run_checked = vec![RunChecked::GridSuprema];
        if c.knowledge == Knowledge::APosteriori {
            run_checked.insert(0, RunChecked::Basis(BasisReason::OwnTicks));
        }
        return Verdict::Certified { bound_rad: paper, source: Source::Paper, run_checked };
    }
    let sdp_why = match (&c.sdp, sdp_skipped) {
        (_, Some(why)) => why.to_string(),
        (None, None) => "SDP certificate not searched".into(),
        (Some(s), None) => match (&s.certificate, &s.check) {
            (Some(_), Some(k)) => format!("the SDP bound's hypotheses failed on the run ({})", failed_hypotheses(k)),
            _ => s.note.clone().unwrap_or_else(|| "no SDP certificate".into()),
        },
    };
    let paper_why = c.best().map_or("no paper certificate".to_string(), |b| {
        let cert = &b.variant.certificate;
        match cert.worst_condition() {
            Some(w) if w.decades().is_finite() => {
                format!("paper: {} fails by ×{:.1e}", w.name, 10f64.powf(w.decades()))
            }
            Some(w) => format!("paper: {} fails", w.name),
            None => "paper: its hypotheses failed on the run".into(),
        }
    });
    Verdict::NotCertified(format!("{sdp_why}; {paper_why}"))
}

/// The SDP run check's failed hypotheses, in words.
fn failed_hypotheses(k: &certificate::sdp::SdpRunCheck) -> String {
    let all = [
        (k.saturated_ticks, "torque saturated"),
        (k.disturbance_violations, "|w| > w̄"),
        (k.region_violations, "left the region"),
        (k.velocity_box_violations, "θ̇_d outside its box"),
        (k.motor_hypothesis_violations, "motor error beyond E, Γ, A"),
        (k.link_tube_violations, "link error beyond the tube"),
        (k.deflection_range_violations, "spring deflection beyond its stated range"),
        (k.hold_violations, "hold bound exceeded"),
    ];
    let failed: Vec<String> =
        all.iter().filter(|(n, _)| *n > 0).map(|(n, what)| format!("{what} at {n} rows")).collect();
    if failed.is_empty() { "none listed".into() } else { failed.join(", ") }
}

/// The speed limits shown for `row`, per method: `SDP ×2, paper none`; `SDP not swept` where
/// the sweep ran the row's arm and controller without the SDP; `not swept` where it did not run
/// them at all.
fn speed_limit(row: &DemoRow, limits: Option<&[(Method, Vec<SpeedLimit>)]>) -> String {
    let Some(limits) = limits else { return "- (no sweep)".into() };
    if row.run.certificate.is_none() {
        return "-".into();
    }
    let mut parts: Vec<String> = Vec::new();
    for (m, all) in limits {
        match limit_of(all, &row.scenario, row.controller) {
            Some(l) => {
                parts.push(format!("{} {}", m.label(), l.speed_scale.map_or("none".into(), |v| format!("×{v}"))))
            }
            None => parts.push(format!("{} not swept", m.label())),
        }
    }
    if parts.iter().all(|p| p.ends_with("not swept")) { "not swept".into() } else { parts.join(", ") }
}

/// The first screen's rows, in the demo's order; `sweep`'s rows give the speed limits.
pub fn answer_rows(rows: &[DemoRow], sweep: Option<&[SweepRow]>) -> Vec<AnswerRow> {
    let limits = sweep.map(|s| {
        [Method::Sdp, Method::Paper].into_iter().map(|m| (m, certified_speed_limits(s, m))).collect::<Vec<_>>()
    });
    rows.iter()
        .map(|r| {
            let verdict = match (&r.run.certificate, &r.run.certificate_note) {
                (Some(c), _) => verdict(c, r.sdp_skipped.as_deref()),
                (None, note) => Verdict::NotCertified(note.clone().unwrap_or_else(|| "no certificate".into())),
            };
            AnswerRow {
                scenario: r.scenario.clone(),
                controller: r.controller,
                max_link_error_rad: r.run.summary.max_link_error_rad.iter().copied().fold(0.0, f64::max),
                verdict,
                speed_limit: speed_limit(r, limits.as_deref()),
            }
        })
        .collect()
}

impl Verdict {
    /// `bound mrad`, `certificate`, `basis` cells (or the reason in the first).
    fn cells(&self) -> (String, String, String) {
        match self {
            Self::Certified { bound_rad, source, run_checked } => {
                let what = match source {
                    Source::Sdp => "SDP, all t",
                    Source::Paper => "paper, ultimate",
                };
                let basis = if run_checked.is_empty() {
                    "a priori".to_string()
                } else {
                    let tags: Vec<&str> = run_checked.iter().map(|r| r.tag()).collect();
                    format!("a posteriori ({})", tags.join("; "))
                };
                (format!("{:.3}", 1e3 * bound_rad), what.to_string(), basis)
            }
            Self::NotCertified(why) => (format!("not certified: {why}"), String::new(), String::new()),
        }
    }
}

/// The first screen: the table, then one line per basis tag used.
pub fn answer_table(rows: &[AnswerRow]) -> String {
    let mut out = format!(
        "{:<9} {:<8} {:>9} {:>10}  {:<15} {:<28} {}\n",
        "arm", "ctrl", "max |e|", "bound", "certificate", "basis", "speed limit"
    );
    out += &format!("{:<9} {:<8} {:>9} {:>10}\n", "", "", "mrad", "mrad");
    for r in rows {
        let e = format!("{:.3}", 1e3 * r.max_link_error_rad);
        match r.verdict.cells() {
            (bound, what, basis) if !what.is_empty() => {
                out += &format!(
                    "{:<9} {:<8} {:>9} {:>10}  {:<15} {:<28} {}\n",
                    r.scenario,
                    r.controller.label(),
                    e,
                    bound,
                    what,
                    basis,
                    r.speed_limit
                )
            }
            (why, _, _) => {
                let limit =
                    if r.speed_limit.starts_with('-') { String::new() } else { format!(" [limit {}]", r.speed_limit) };
                out += &format!("{:<9} {:<8} {:>9}  {why}{limit}\n", r.scenario, r.controller.label(), e)
            }
        }
    }
    out += &legend(rows);
    out
}

/// The tags used in `rows`, each with its meaning.
pub fn legend(rows: &[AnswerRow]) -> String {
    let mut used: Vec<RunChecked> = Vec::new();
    for r in rows {
        if let Verdict::Certified { run_checked, .. } = &r.verdict {
            for t in run_checked {
                if !used.contains(t) {
                    used.push(*t);
                }
            }
        }
    }
    let mut out = String::from(
        "bound: on ‖Δθ_l‖, with every hypothesis of its certificate checked along the run. a priori: from the\n\
         reference and the model alone; a posteriori: relies on what the run showed (a check of that run):\n",
    );
    for t in used {
        out += &format!("  {}: {}\n", t.tag(), t.meaning());
    }
    out += "speed limit: per method, the largest swept speed scale up to which every run is certified.\n";
    out
}

/// The first screen as a Markdown table (report.md).
pub fn answer_markdown(rows: &[AnswerRow]) -> String {
    let mut out = String::from(
        "| arm | controller | max \\|e\\| mrad | certified bound mrad | certificate | basis | speed limit |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let (bound, what, basis) = r.verdict.cells();
        out += &format!(
            "| {} | {} | {:.3} | {bound} | {what} | {basis} | {} |\n",
            r.scenario,
            r.controller.label(),
            1e3 * r.max_link_error_rad,
            r.speed_limit
        );
    }
    out
}
