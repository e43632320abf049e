//! The shipped demo: each demo scenario run with the rigid-joint baseline, the cascaded drive
//! loop, FF1 (where it applies), FF7 and FF8, the `f32` controller at its scenario rate, on the
//! full plant built from the arm's URDF; then the speed sweep for the certified speed limits.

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
    run_variant_with(scenario, feedforward, &Variant { speed_scale, ..Variant::default() }, progress)
}

/// How a run departs from its scenario file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    /// Trajectory speed scale (2 = twice as fast: `γ_d ×2`, `γ_dd ×4`).
    pub speed_scale: f64,
    /// Gravity scale, plant and controller model alike (`γ_R` of FF7 scales with it).
    pub gravity_scale: f64,
    /// Also search the SDP certificate.
    pub sdp: bool,
}

impl Default for Variant {
    fn default() -> Self {
        Self { speed_scale: 1.0, gravity_scale: 1.0, sdp: false }
    }
}

/// [`run_variant`] with every [`Variant`] knob.
pub fn run_variant_with(
    scenario: &str,
    feedforward: FeedforwardName,
    variant: &Variant,
    progress: impl FnMut(f64),
) -> Result<RunOutput, ScenarioError> {
    let path = if scenario_path(scenario).exists() { scenario_path(scenario) } else { PathBuf::from(scenario) };
    let mut s = Scenario::from_file(&path)?;
    s.controller.feedforward = feedforward;
    s.trajectory.scale_speed(variant.speed_scale);
    s.certificate.sdp = variant.sdp;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut arm = s.load_arm(base)?;
    arm.gravity_m_per_s2 = arm.gravity_m_per_s2.map(|g| g * variant.gravity_scale);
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
/// certificate assumes; with a sweep, each line also gets its method's certified speed limit.
pub fn certificate_table(rows: &[DemoRow], sweep: Option<&[crate::studies::sweep::SweepRow]>) -> String {
    use crate::studies::sweep::{Method, certified_speed_limits};
    let limits = sweep.map(|s| (certified_speed_limits(s, Method::Paper), certified_speed_limits(s, Method::Sdp)));
    let limit_of = |all: &[(String, String, Option<f64>)], scenario: &str, ff: &str| {
        all.iter()
            .find(|(s, c, _)| s == scenario && c == ff)
            .map_or("-".to_string(), |(_, _, l)| l.map_or("none".into(), |v| format!("×{v}")))
    };
    let mut out = certificate::report::header();
    for r in rows {
        match (&r.run.certificate, &r.run.certificate_note) {
            (Some(c), _) => {
                let ff = r.feedforward.label();
                let shown = match &limits {
                    Some((paper, sdp)) => certificate::report::SpeedLimits {
                        paper: limit_of(paper, &r.scenario, ff),
                        sdp: limit_of(sdp, &r.scenario, ff),
                    },
                    None => certificate::report::SpeedLimits::unknown(),
                };
                out += &certificate::report::lines_with_limits(&r.scenario, c, &shown)
            }
            (None, note) => {
                out += &format!("{:<9} {:<6} {}\n", r.scenario, r.feedforward.label(), note.as_deref().unwrap_or("-"))
            }
        }
    }
    out += certificate::report::ASSUMPTIONS;
    out
}
