//! The certified speed limits: per scenario, controller and certificate, the largest swept
//! speed scale up to which every run is certified.

use super::run::{SweepRow, sort_rows};
use crate::controllers::ControllerKind;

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

/// The certified speed limit of one scenario and controller.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedLimit {
    /// Scenario.
    pub scenario: String,
    /// Controller.
    pub controller: ControllerKind,
    /// The largest certified speed scale (`None`: not certified even at the slowest).
    pub speed_scale: Option<f64>,
    /// `a priori` or `a posteriori`, from the rows' certificates (FF8: a posteriori).
    pub basis: Option<String>,
}

impl SpeedLimit {
    /// `×v`, `none`, with the basis when it is a posteriori (`×1 (a posteriori)`).
    pub fn shown(&self) -> String {
        let v = self.speed_scale.map_or("none".into(), |v| format!("×{v}"));
        match self.basis.as_deref() {
            Some(b) if b != "a priori" => format!("{v} ({b})"),
            _ => v,
        }
    }
}

/// The largest swept speed scale up to which every point of (scenario, controller) is certified
/// by `method` at gravity scale 1 (`None`: not certified even at the slowest). Controllers without
/// that certificate are left out. Ordered as the CSV (scenario, controller label).
pub fn certified_speed_limits(rows: &[SweepRow], method: Method) -> Vec<SpeedLimit> {
    let mut sorted: Vec<SweepRow> = rows.iter().filter(|r| r.gravity_scale == 1.0).cloned().collect();
    sort_rows(&mut sorted);
    let mut out: Vec<SpeedLimit> = Vec::new();
    let mut stopped = false;
    for r in &sorted {
        let Some(certified) = method.certified(r) else { continue };
        let same = out.last().is_some_and(|l| l.scenario == r.scenario && l.controller == r.controller);
        if !same {
            out.push(SpeedLimit {
                scenario: r.scenario.clone(),
                controller: r.controller,
                speed_scale: None,
                basis: r.certificate_basis.clone(),
            });
            stopped = false;
        }
        if let Some(limit) = out.last_mut().map(|l| &mut l.speed_scale) {
            if certified && !stopped {
                *limit = Some(r.speed_scale);
            } else {
                stopped = true;
            }
        }
    }
    out
}

/// The limit of (`scenario`, `controller`) in `limits`.
pub fn limit_of<'a>(limits: &'a [SpeedLimit], scenario: &str, controller: ControllerKind) -> Option<&'a SpeedLimit> {
    limits.iter().find(|l| l.scenario == scenario && l.controller == controller)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(scenario: &str, controller: ControllerKind, speed: f64, certified: Option<bool>) -> SweepRow {
        SweepRow {
            scenario: scenario.into(),
            arm: scenario.into(),
            controller,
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
            certificate_basis: certified
                .map(|_| if controller == ControllerKind::Ff8 { "a posteriori" } else { "a priori" }.to_string()),
        }
    }

    #[test]
    fn speed_limit_is_the_last_certified_speed_before_the_first_failure() {
        use ControllerKind::{Cascaded, Ff7, Ff8, Rigid};
        let rows = vec![
            row("s", Ff8, 2.0, Some(false)),
            row("s", Ff8, 0.5, Some(true)),
            row("s", Ff8, 1.0, Some(true)),
            row("s", Ff8, 4.0, Some(true)), // certified again past a failure: not counted
            row("s", Ff7, 0.5, Some(false)),
            row("s", Cascaded, 0.5, None),
            // Another gravity scale is not part of the speed limit.
            SweepRow { gravity_scale: 2.0, ..row("s", Ff8, 2.0, Some(true)) },
            SweepRow { sdp_certified: Some(true), ..row("s", Rigid, 1.0, Some(false)) },
        ];
        let limit = |controller, speed_scale| SpeedLimit {
            scenario: "s".into(),
            controller,
            speed_scale,
            basis: Some(if controller == Ff8 { "a posteriori" } else { "a priori" }.into()),
        };
        let limits = certified_speed_limits(&rows, Method::Paper);
        assert_eq!(limits, vec![limit(Ff7, None), limit(Ff8, Some(1.0)), limit(Rigid, None)]);
        assert_eq!(certified_speed_limits(&rows, Method::Sdp), vec![limit(Rigid, Some(1.0))]);
        // FF8's limit is printed as a posteriori, the others bare (a priori).
        assert_eq!(limits[1].shown(), "×1 (a posteriori)");
        assert_eq!(limits[0].shown(), "none");
        assert_eq!(limit(Ff7, Some(0.5)).shown(), "×0.5");
    }
}
