//! Why a scenario could not run. Problems with the file's content are [`FieldError`]s, found
//! without knowing the file's name; the one place that knows it (the caller that read the file)
//! names it once, with [`ScenarioError::in_file`].

use crate::controllers::ControllerKind;
use crate::controllers::ff1::ExactInverseError;
use crate::controllers::qemu::QemuError;
use plant::closed_loop::RunError;
use plant::load::LoadError;
use plant::plant::PlantError;
use std::path::{Path, PathBuf};

pub use plant::load_error::field_line;

/// A scenario field inconsistent with the arm, with another field, or with where the
/// controller runs.
#[derive(Debug, thiserror::Error)]
pub enum FieldError {
    /// A per-joint list of the wrong length.
    #[error("{field} has {len} entries; arm '{arm}' has {joints} joints")]
    PerJoint {
        /// The field, e.g. `controller.position_gain_nm_per_rad`.
        field: String,
        /// Its entries.
        len: usize,
        /// The arm.
        arm: String,
        /// The arm's joints.
        joints: usize,
    },
    /// `controller.sample_rate_hz` not positive.
    #[error("controller.sample_rate_hz = {0}: must be > 0")]
    SampleRate(f64),
    /// A numeric field outside its range.
    #[error("{field} = {value}: need {need}")]
    Range {
        /// The field, e.g. `integrator.substeps`.
        field: String,
        /// Its value.
        value: String,
        /// The range.
        need: String,
    },
    /// The run's length gives no tick, or more than `max` (`MAX_TICKS`).
    #[error(
        "duration_s = {duration_s} s at controller.sample_rate_hz = {sample_rate_hz} Hz is {ticks} ticks: need 1 to {max} \
         (at least half a sample period; at most {max} ticks, the trace's memory bound)"
    )]
    Ticks {
        /// The run length (the file's, `--duration`, or the trajectory's plus 0.5 s).
        duration_s: f64,
        /// The controller rate.
        sample_rate_hz: f64,
        /// `round(duration · rate)`.
        ticks: f64,
        /// The most ticks a run may have.
        max: usize,
    },
    /// An encoder with zero counts per revolution in the arm's drives file.
    #[error(
        "arm '{arm}' drives.toml: joint '{joint}' {side}_encoder_counts_per_rev = 0: need >= 1 (or leave it out: ideal)"
    )]
    EncoderCounts {
        /// The arm.
        arm: String,
        /// The joint's name.
        joint: String,
        /// `motor` or `link`.
        side: &'static str,
    },
    /// FF8 without link-side sensors.
    #[error("controller.kind = \"ff8\" reads link-side sensors, but sensors.link_sensors = false")]
    NeedsLinkSensors,
    /// A point-to-point trajectory without waypoints.
    #[error("trajectory.waypoints_rad is empty")]
    NoWaypoints,
    /// Point-to-point timing out of range.
    #[error("trajectory: need move_s > 0, hold_s >= 0, speed_scale > 0")]
    PointToPointTiming,
    /// Sinusoid timing out of range.
    #[error("trajectory: need speed_scale > 0, duration_s > 0")]
    SinusoidTiming,
    /// The arm's model does not have the joint count asked for.
    #[error("arm '{arm}' does not have {joints} joints")]
    ArmJoints {
        /// The arm.
        arm: String,
        /// Joints asked for.
        joints: usize,
    },
    /// A trajectory leaving a joint's limits (URDF, tightened by the drives file).
    #[error("{field} = {value} rad leaves joint '{joint}''s limits [{lower}, {upper}] rad")]
    BeyondJointLimit {
        /// Where in the trajectory, e.g. `trajectory.waypoints_rad[1][2]`.
        field: String,
        /// The URDF joint.
        joint: String,
        /// The value (for a sinusoid: its extreme).
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// An arm outside fw-core's 1 to 7 joints.
    #[error("{0} joints: 1 to 7 supported")]
    JointCount(usize),
    /// A host-side controller asked to run anywhere but in this process.
    #[error("{} is host-side, not fw-core, and has no firmware: run it in process", .0.label())]
    HostOnly(ControllerKind),
    /// A scalar other than `f32` asked of the firmware.
    #[error("the firmware runs the f32 controller: set controller.scalar = \"f32\"")]
    FirmwareNeedsF32,
    /// `[supervision]` for a controller that is not fw-core's.
    #[error("[supervision] is fw-core's supervision; controller.kind = \"{controller}\" does not run it")]
    NotSupervised {
        /// `controller.kind`.
        controller: &'static str,
    },
    /// A link-side monitor for a controller that never reads the link sensors.
    #[error("{field}: {error} (controller.kind = \"{controller}\")")]
    LinkMonitor {
        /// The field, e.g. `supervision.max_link_step_rad`.
        field: String,
        /// `controller.kind`.
        controller: &'static str,
        /// fw-core's `ConfigError::LinkSensorsNotRead`.
        error: fw_core::ConfigError,
    },
    /// A joint name the arm does not have.
    #[error("{field} = \"{name}\": no such joint (arm {known})")]
    UnknownJoint {
        /// The field, e.g. `faults.sensor[0].joint`.
        field: String,
        /// The name written.
        name: String,
        /// The arm and its joint names, `'planar2': shoulder, elbow`.
        known: String,
    },
    /// A fault on a link-side signal of an arm without link sensors.
    #[error("{field} = \"{signal}\", but sensors.link_sensors = false: there is no link-side signal to corrupt")]
    NoLinkSensors {
        /// The field, e.g. `faults.sensor[0].signal`.
        field: String,
        /// The signal.
        signal: &'static str,
    },
}

/// Why a scenario could not run.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The scenario file could not be read.
    #[error("{}: {source}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The scenario file is not a scenario (TOML syntax, unknown or missing fields).
    #[error("{}: {source}", file.display())]
    Parse {
        /// The file.
        file: PathBuf,
        /// Why.
        source: toml::de::Error,
    },
    /// A field of this scenario file is inconsistent ([`ScenarioError::Field`] once the file is
    /// known).
    #[error("{}{}: {source}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    File {
        /// The file.
        file: PathBuf,
        /// The field's line in it, where it is written there (1-based).
        line: Option<usize>,
        /// What was wrong.
        source: FieldError,
    },
    /// A field of the scenario is inconsistent (file not named yet).
    #[error("{0}")]
    Field(FieldError),
    /// The arm files.
    #[error("{0}")]
    Arm(LoadError),
    /// The plant.
    #[error("{0}")]
    Plant(PlantError),
    /// fw-core rejected the controller configuration.
    #[error("{}", controller_message(file.as_deref(), error, joints))]
    Controller {
        /// The scenario file (once known, [`ScenarioError::in_file`]).
        file: Option<PathBuf>,
        /// What fw-core rejected.
        error: fw_core::ConfigError,
        /// The arm's joint names, in order (the error's joint index names one).
        joints: Vec<String>,
    },
    /// FF1 cannot be built for this arm.
    #[error("{0}")]
    ExactInverse(ExactInverseError),
    /// The run failed.
    #[error("run: {0}")]
    Run(RunError),
    /// The plant state became non-finite; `hint` weighs the integration step against the
    /// stiffest spring ([`Experiment::step_hint`](super::Experiment::step_hint)).
    #[error("{}run: plant state not finite at t = {time_s} s: {hint}", file.as_ref().map(|f| format!("{}: ", f.display())).unwrap_or_default())]
    Diverged {
        /// The scenario file (once known).
        file: Option<PathBuf>,
        /// When.
        time_s: f64,
        /// What the step says about it.
        hint: String,
    },
    /// A certified run crossed its envelope (a bug in the certificate).
    #[error("{0}")]
    Certificate(certificate::CertifyError),
    /// The firmware in QEMU failed (including a configuration the target rejected).
    #[error("{}", qemu_message(*time_s, error, stderr))]
    Qemu {
        /// Simulated time of the failing tick (`None`: while starting or stopping).
        time_s: Option<f64>,
        /// What failed.
        error: QemuError,
        /// QEMU's and the firmware's standard error, for diagnosis.
        stderr: String,
    },
}

impl ScenarioError {
    /// Name the scenario file a [`ScenarioError::Field`] is about (other errors unchanged).
    pub fn in_file(self, file: &Path) -> Self {
        match self {
            Self::Field(source) => {
                let line =
                    source.field().and_then(|f| std::fs::read_to_string(file).ok().and_then(|t| field_line(&t, &f)));
                Self::File { file: file.to_path_buf(), line, source }
            }
            Self::Controller { file: None, error, joints } => {
                Self::Controller { file: Some(file.to_path_buf()), error, joints }
            }
            Self::Diverged { file: None, time_s, hint } => {
                Self::Diverged { file: Some(file.to_path_buf()), time_s, hint }
            }
            other => other,
        }
    }
}

impl FieldError {
    /// The scenario field the error is about (`table.key`, the key's indices dropped; an
    /// array-of-tables entry keeps its index, `faults.sensor[2].size`), where one is.
    pub fn field(&self) -> Option<String> {
        let name = match self {
            Self::PerJoint { field, .. }
            | Self::Range { field, .. }
            | Self::LinkMonitor { field, .. }
            | Self::UnknownJoint { field, .. }
            | Self::NoLinkSensors { field, .. } => field.as_str(),
            Self::SampleRate(_) => "controller.sample_rate_hz",
            Self::Ticks { .. } => "duration_s",
            Self::NoWaypoints => "trajectory.waypoints_rad",
            _ => return None,
        };
        let (table, key) = name.rsplit_once('.').map_or(("", name), |(t, k)| (t, k));
        let key = key.split('[').next().unwrap_or(key);
        Some(if table.is_empty() { key.to_string() } else { format!("{table}.{key}") })
    }
}

impl From<FieldError> for ScenarioError {
    fn from(e: FieldError) -> Self {
        Self::Field(e)
    }
}

fn qemu_message(time_s: Option<f64>, error: &QemuError, stderr: &str) -> String {
    let mut out = match time_s {
        Some(t) => format!("firmware at t = {t} s: {error}"),
        None => format!("firmware: {error}"),
    };
    match stderr.trim() {
        "" => {}
        text => out += &format!("\nQEMU stderr:\n{text}"),
    }
    out
}

/// fw-core's configuration error with the file, and the joint its index names by name
/// (`joint 0` of a `joint1`, `joint2` arm reads `joint 'joint1'`). Arm-wide fields (gravity,
/// sample period, `R`) keep fw-core's wording.
fn controller_message(file: Option<&Path>, error: &fw_core::ConfigError, joints: &[String]) -> String {
    use fw_core::{ConfigError, Field};
    let mut text = error.to_string();
    let joint = match *error {
        ConfigError::NonFinite { field, joint }
        | ConfigError::NotPositive { field, joint }
        | ConfigError::Negative { field, joint }
        | ConfigError::OutOfScalarRange { field, joint }
        | ConfigError::BelowScalarResolution { field, joint } => {
            (!matches!(field, Field::GravityVector | Field::SamplePeriod | Field::RMatrix)).then_some(joint)
        }
        ConfigError::SpringBreakpointsNotIncreasing { joint }
        | ConfigError::ZeroAxis { joint }
        | ConfigError::LinkAngleLimitBeyondTrigRange { joint }
        | ConfigError::FilterNotStrictlyPassive { joint, .. } => Some(joint),
        _ => None,
    };
    if let Some((j, name)) = joint.and_then(|j| Some((j, joints.get(usize::from(j))?))) {
        let index = format!("joint {j}");
        // Only the whole number: `joint 1` must not match inside `joint 10`.
        if let Some(at) =
            text.find(&index).filter(|&at| !text[at + index.len()..].starts_with(|c: char| c.is_ascii_digit()))
        {
            text.replace_range(at..at + index.len(), &format!("joint '{name}' (index {j})"));
        }
    }
    match file {
        Some(f) => format!("{}: controller configuration: {text}", f.display()),
        None => format!("controller configuration: {text}"),
    }
}
