//! The shipped scenarios by name, and runs that depart from their file in controller, speed,
//! gravity or certificate search (what the demo, the sweep and the tests vary).

use super::error::ScenarioError;
use super::run::RunOutput;
use super::schema::Scenario;
use crate::controllers::ControllerKind;
use std::path::{Path, PathBuf};

/// Directory of the shipped scenarios.
pub const SCENARIOS_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios");

/// Path of a shipped scenario.
pub fn scenario_path(name: &str) -> PathBuf {
    Path::new(SCENARIOS_DIR).join(format!("{name}.toml"))
}

/// A shipped scenario's file if `scenario` names one, else `scenario` as a path.
pub fn resolve(scenario: &str) -> PathBuf {
    if scenario_path(scenario).exists() { scenario_path(scenario) } else { PathBuf::from(scenario) }
}

/// The arm `scenario` ([`resolve`]d) runs on, loaded as its runs load it (gravity scale 1).
pub fn scenario_arm(scenario: &str) -> Result<plant::arm::Arm, ScenarioError> {
    let path = resolve(scenario);
    let s = Scenario::from_file(&path)?;
    s.load_arm(path.parent().unwrap_or(Path::new(".")))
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

/// Run `scenario` (a shipped scenario's name, or a path) with `controller` at `speed_scale`.
pub fn run_variant(
    scenario: &str,
    controller: ControllerKind,
    speed_scale: f64,
    progress: impl FnMut(f64),
) -> Result<RunOutput, ScenarioError> {
    run_variant_with(scenario, controller, &Variant { speed_scale, ..Variant::default() }, progress)
}

/// [`run_variant`] with every [`Variant`] knob. Errors in the file's fields name the file.
pub fn run_variant_with(
    scenario: &str,
    controller: ControllerKind,
    variant: &Variant,
    progress: impl FnMut(f64),
) -> Result<RunOutput, ScenarioError> {
    let path = resolve(scenario);
    let mut s = Scenario::from_file(&path)?;
    s.controller.kind = controller;
    s.trajectory.scale_speed(variant.speed_scale);
    s.certificate.sdp = variant.sdp;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut arm = s.load_arm(base)?;
    arm.gravity_m_per_s2 = arm.gravity_m_per_s2.map(|g| g * variant.gravity_scale);
    s.run(&arm, progress).map_err(|e| e.in_file(&path))
}
