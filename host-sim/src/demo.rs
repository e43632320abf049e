//! The shipped demo: each demo scenario run with the rigid-joint baseline, FF7 and FF8, the
//! `f32` controller at its scenario rate, on the full plant built from the arm's URDF.

use crate::scenario::{FeedforwardName, RunOutput, Scenario, ScenarioError};
use std::path::{Path, PathBuf};

/// Directory of the shipped scenarios.
pub const SCENARIOS_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios");

/// The scenarios the demo runs.
pub const DEMO_SCENARIOS: &[&str] = &["spong1", "planar2", "puma6"];

/// Path of a shipped scenario.
pub fn scenario_path(name: &str) -> PathBuf {
    Path::new(SCENARIOS_DIR).join(format!("{name}.toml"))
}

/// One line of the demo table.
#[derive(Clone, Debug, PartialEq)]
pub struct DemoRow {
    /// Scenario.
    pub scenario: String,
    /// Feedforward.
    pub feedforward: FeedforwardName,
    /// The run.
    pub run: RunOutput,
}

/// Run `scenario` (a shipped scenario's name, or a path) with `feedforward` at `speed_scale`.
pub fn run_variant(
    scenario: &str,
    feedforward: FeedforwardName,
    speed_scale: f64,
    progress: impl FnMut(f64),
) -> Result<RunOutput, ScenarioError> {
    run_variant_with(scenario, feedforward, speed_scale, false, progress)
}

/// [`run_variant`], optionally with the SDP certificate.
pub fn run_variant_with(
    scenario: &str,
    feedforward: FeedforwardName,
    speed_scale: f64,
    sdp: bool,
    progress: impl FnMut(f64),
) -> Result<RunOutput, ScenarioError> {
    let path = if scenario_path(scenario).exists() { scenario_path(scenario) } else { PathBuf::from(scenario) };
    let mut s = Scenario::from_file(&path)?;
    s.controller.feedforward = feedforward;
    s.trajectory.scale_speed(speed_scale);
    s.certificate.sdp = sdp;
    let base = path.parent().unwrap_or(Path::new("."));
    let arm = s.load_arm(base)?;
    s.run(&arm, &path, progress)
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
            r.feedforward.label(),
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
/// certificate assumes.
pub fn certificate_table(rows: &[DemoRow]) -> String {
    let mut out = crate::certificate::report::header();
    for r in rows {
        match (&r.run.certificate, &r.run.certificate_note) {
            (Some(c), _) => out += &crate::certificate::report::lines(&r.scenario, c),
            (None, note) => {
                out += &format!("{:<9} {:?}: {}\n", r.scenario, r.feedforward, note.as_deref().unwrap_or("-"))
            }
        }
    }
    out += crate::certificate::report::ASSUMPTIONS;
    out
}
