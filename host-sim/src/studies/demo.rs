//! The shipped demo: each demo scenario run with the rigid-joint baseline, the cascaded drive
//! loop, FF1 (where it applies), FF7 and FF8, the `f32` controller at its scenario rate, on the
//! full plant built from the arm's URDF; its tables; then (in the binary) the speed sweep for
//! the certified speed limits.

use crate::controllers::ControllerKind;
use crate::controllers::ff1::ExactInverseError;
use crate::output::write_run;
use crate::scenario::{RunOutput, ScenarioError, Variant, run_variant_with};
use crate::studies::sweep::{Method, SpeedLimit, SweepRow, certified_speed_limits, limit_of};
use std::path::PathBuf;

/// The scenarios the demo runs.
pub const DEMO_SCENARIOS: &[&str] = &["spong1", "planar2", "puma6"];

/// One line of the demo table.
#[derive(Clone, Debug, PartialEq)]
pub struct DemoRow {
    /// Scenario.
    pub scenario: String,
    /// Controller.
    pub controller: ControllerKind,
    /// The run.
    pub run: RunOutput,
}

/// What the demo runs.
#[derive(Clone, Debug, PartialEq)]
pub struct DemoOptions {
    /// Scenarios (shipped names or files).
    pub scenarios: Vec<String>,
    /// Trajectory speed scale.
    pub speed_scale: f64,
    /// Also search the SDP certificate.
    pub sdp: bool,
    /// Write every run's outputs under this directory (`<scenario>-<controller>/`).
    pub out: Option<PathBuf>,
}

impl Default for DemoOptions {
    fn default() -> Self {
        Self {
            scenarios: DEMO_SCENARIOS.iter().map(|s| s.to_string()).collect(),
            speed_scale: 1.0,
            sdp: false,
            out: None,
        }
    }
}

/// What the demo reports while it runs.
#[derive(Debug)]
pub enum DemoEvent<'a> {
    /// A run starts.
    Started {
        /// Scenario.
        scenario: &'a str,
        /// Controller.
        controller: ControllerKind,
    },
    /// Fraction of the current run done.
    Progress(f64),
    /// The current run ended.
    Finished,
    /// FF1 does not apply to this scenario's arm: no row.
    Skipped {
        /// Scenario.
        scenario: &'a str,
        /// Why.
        reason: &'a ExactInverseError,
    },
}

/// Why the demo stopped.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// A run failed.
    #[error("{0}")]
    Run(ScenarioError),
    /// A run's outputs could not be written.
    #[error("{0}")]
    Output(std::io::Error),
}

/// Run every scenario with every controller ([`ControllerKind::COMPARED`]); `observe` hears of
/// each run's start, progress and end, and of the FF1 rows skipped.
pub fn run(options: &DemoOptions, mut observe: impl FnMut(DemoEvent<'_>)) -> Result<Vec<DemoRow>, DemoError> {
    let variant = Variant { speed_scale: options.speed_scale, sdp: options.sdp, ..Variant::default() };
    let mut rows = Vec::new();
    for name in &options.scenarios {
        for controller in ControllerKind::COMPARED {
            observe(DemoEvent::Started { scenario: name, controller });
            let run = run_variant_with(name, controller, &variant, |f| observe(DemoEvent::Progress(f)));
            observe(DemoEvent::Finished);
            // FF1 is built before the first tick: where it does not apply, say so and go on.
            let run = match run {
                Err(ScenarioError::ExactInverse(reason)) => {
                    observe(DemoEvent::Skipped { scenario: name, reason: &reason });
                    continue;
                }
                other => other.map_err(DemoError::Run)?,
            };
            if let Some(dir) = &options.out {
                write_run(&run, &dir.join(format!("{name}-{}", controller.name()))).map_err(DemoError::Output)?;
            }
            rows.push(DemoRow { scenario: name.clone(), controller, run });
        }
    }
    Ok(rows)
}

/// Format the demo table.
pub fn table(rows: &[DemoRow]) -> String {
    let mut out = format!(
        "{:<9} {:<6} {:>13} {:>12} {:>13} {:>10} {:>8}\n",
        "arm", "ff", "max |e| mrad", "rms e mrad", "final e mrad", "max |u| N·m", "sat s"
    );
    for r in rows {
        let s = &r.run.summary;
        let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        out += &format!(
            "{:<9} {:<6} {:>13.3} {:>12.3} {:>13.4} {:>10.3} {:>8.3}{}\n",
            r.scenario,
            r.controller.label(),
            1e3 * max(&s.max_link_error_rad),
            1e3 * max(&s.rms_link_error_rad),
            1e3 * max(&s.final_link_error_rad),
            max(&s.max_torque_nm),
            max(&s.saturation_time_s),
            s.first_fault.map_or(String::new(), |(t, code, joint)| format!("  fault {code} joint {joint} at {t:.3} s")),
        );
    }
    out
}

/// The certificate table of the demo rows: one line per coordinate system, plus what the
/// certificate assumes; with a sweep, each line also gets its method's certified speed limit.
pub fn certificate_table(rows: &[DemoRow], sweep: Option<&[SweepRow]>) -> String {
    let limits = sweep.map(|s| (certified_speed_limits(s, Method::Paper), certified_speed_limits(s, Method::Sdp)));
    let shown = |all: &[SpeedLimit], scenario: &str, controller: ControllerKind| {
        limit_of(all, scenario, controller)
            .map_or("-".to_string(), |l| l.speed_scale.map_or("none".into(), |v| format!("×{v}")))
    };
    let mut out = certificate::report::header();
    for r in rows {
        match (&r.run.certificate, &r.run.certificate_note) {
            (Some(c), _) => {
                let speed_limits = match &limits {
                    Some((paper, sdp)) => certificate::report::SpeedLimits {
                        paper: shown(paper, &r.scenario, r.controller),
                        sdp: shown(sdp, &r.scenario, r.controller),
                    },
                    None => certificate::report::SpeedLimits::unknown(),
                };
                out += &certificate::report::lines_with_limits(&r.scenario, c, &speed_limits)
            }
            (None, note) => {
                out += &format!("{:<9} {:<6} {}\n", r.scenario, r.controller.label(), note.as_deref().unwrap_or("-"))
            }
        }
    }
    out += &certificate::report::assumptions(rows.iter().filter_map(|r| r.run.certificate.as_ref()));
    out
}
