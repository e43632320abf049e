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
    #[error("{}: {source}", file.display())]
    File {
        /// The file.
        file: PathBuf,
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
    #[error("controller configuration: {0}")]
    Controller(fw_core::ConfigError),
    /// FF1 cannot be built for this arm.
    #[error("{0}")]
    ExactInverse(ExactInverseError),
    /// The run failed.
    #[error("run: {0}")]
    Run(RunError),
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
            Self::Field(source) => Self::File { file: file.to_path_buf(), source },
            other => other,
        }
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
