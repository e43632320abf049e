//! The scenario file's TOML schema: what a user writes, checked by serde only (field-level
//! checks against the arm are made when the scenario is built, in `build.rs`).

use super::faults::{FaultsSection, SupervisionSection};
use crate::controllers::ControllerKind;
use plant::closed_loop::Sensors;
use serde::Deserialize;

/// A scenario file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A directory with `arm.urdf` and `drives.toml` relative to the scenario file, else a
    /// shipped arm of that name, else a directory relative to the working directory.
    pub arm: String,
    /// First link of the arm's chain in its URDF (default: the drives file's `[chain]`, else
    /// the URDF's root).
    pub base: Option<String>,
    /// Last link of the chain (default: the drives file's `[chain]`, else the end of the one
    /// branch with revolute joints).
    pub tip: Option<String>,
    /// Override the arm's rotor mounting: `"inertial"` is Spong's model without gyroscopic
    /// coupling (`M_12 = 0`, Section 3.2.4), where the exact inverse FF1 applies.
    pub rotor_mounting: Option<plant::arm::RotorMounting>,
    /// Run length, s (default: the trajectory plus 0.5 s).
    pub duration_s: Option<f64>,
    /// The controller.
    pub controller: ControllerSection,
    /// The reference.
    pub trajectory: TrajectorySection,
    /// Plant integration.
    #[serde(default)]
    pub integrator: IntegratorSection,
    /// Sensors.
    #[serde(default)]
    pub sensors: Sensors,
    /// The Section 8 certificate of the run.
    #[serde(default)]
    pub certificate: CertificateSection,
    /// fw-core's optional supervision (`[supervision]`; off if absent).
    pub supervision: Option<SupervisionSection>,
    /// Faults to inject (`[faults]`; none if absent: the run is bit for bit the same as
    /// without the section).
    pub faults: Option<FaultsSection>,
}

/// `[certificate]`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CertificateSection {
    /// Compute the certificate and check it along the run (where Proposition 8.1 applies).
    pub enabled: bool,
    /// Grid points per joint axis for the configuration suprema (default by joint count).
    pub points_per_joint: Option<usize>,
    /// Search a diagonal scaling of the coordinates besides motor- and link-side.
    pub search_scaling: bool,
    /// Also search the matrix-weighted SDP certificate (seconds to minutes; planar arms).
    pub sdp: bool,
}

impl Default for CertificateSection {
    fn default() -> Self {
        Self { enabled: true, points_per_joint: None, search_scaling: true, sdp: false }
    }
}

/// Controller scalar (`controller.scalar`, `host-sim fixed-point --scalar`).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ScalarName {
    /// `f32`, as on an M4F.
    #[default]
    F32,
    /// `f64`.
    F64,
    /// Fixed point `I32F32` (fw-core's `Q32`), as on a Cortex-M0+/M3 without an FPU.
    #[serde(rename = "i32f32")]
    #[value(name = "i32f32")]
    I32F32,
    /// Fixed point `I16F16` (`Q16`): too coarse for the shipped arms' gains, kept for comparison.
    #[serde(rename = "i16f16")]
    #[value(name = "i16f16")]
    I16F16,
}

impl ScalarName {
    /// The name in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::F32 => "f32",
            Self::F64 => "f64",
            Self::I32F32 => "i32f32",
            Self::I16F16 => "i16f16",
        }
    }

    /// Fixed point (`Q32`, `Q16`) rather than floating point.
    pub fn is_fixed_point(self) -> bool {
        matches!(self, Self::I32F32 | Self::I16F16)
    }
}

impl std::fmt::Display for ScalarName {
    /// The [`name`](Self::name).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `[controller]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Which controller: `rigid`, `ff7`, `ff8` (fw-core's, with that feedforward), `cascaded`
    /// (the drive loop baseline) or `ff1` (the exact inverse around fw-core's feedback); see
    /// [`ControllerKind`]. Files written before the field was renamed say `feedforward = "…"`,
    /// still accepted.
    #[serde(alias = "feedforward")]
    pub kind: ControllerKind,
    /// f32 | f64 | i32f32 | i16f16
    #[serde(default)]
    pub scalar: ScalarName,
    /// Controller rate, Hz.
    pub sample_rate_hz: f64,
    /// `K_p` per joint, N·m/rad (motor side).
    pub position_gain_nm_per_rad: Vec<f64>,
    /// `C_v` per joint.
    pub velocity_feedback: Vec<fw_core::VelocityFeedbackSpec>,
    /// Largest |θ_l| accepted, rad (default 2π; never looser than the URDF's joint limits).
    pub link_angle_limit_rad: Option<f64>,
    /// Largest |θ̇_l| accepted, rad/s (default 20).
    pub link_velocity_limit_rad_per_s: Option<f64>,
}

/// `[trajectory]`: rest-to-rest moves through waypoints, or sinusoids.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TrajectorySection {
    /// Septic rest-to-rest moves.
    PointToPoint {
        /// Start, then one configuration per move, rad.
        waypoints_rad: Vec<Vec<f64>>,
        /// Duration of each move at speed scale 1, s.
        move_s: f64,
        /// Hold after each move at speed scale 1, s.
        #[serde(default)]
        hold_s: f64,
        /// Time scaling (2 = twice as fast).
        #[serde(default = "one")]
        speed_scale: f64,
    },
    /// `center + amplitude sin(2π f s t + phase)` per joint.
    Sinusoid {
        /// rad
        center_rad: Vec<f64>,
        /// rad
        amplitude_rad: Vec<f64>,
        /// Hz
        frequency_hz: Vec<f64>,
        /// rad (default −π/2: start at rest)
        phase_rad: Option<Vec<f64>>,
        /// Time scaling.
        #[serde(default = "one")]
        speed_scale: f64,
        /// Length, s.
        duration_s: f64,
    },
}

impl TrajectorySection {
    /// Multiply the speed scale.
    pub fn scale_speed(&mut self, factor: f64) {
        match self {
            TrajectorySection::PointToPoint { speed_scale, .. } | TrajectorySection::Sinusoid { speed_scale, .. } => {
                *speed_scale *= factor
            }
        }
    }
}

fn one() -> f64 {
    1.0
}

/// `[integrator]`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(tag = "method", rename_all = "kebab-case", deny_unknown_fields)]
pub enum IntegratorSection {
    /// Fixed-step RK4.
    Rk4 {
        /// Steps per controller sample.
        substeps: usize,
    },
    /// Adaptive Dormand–Prince 5(4).
    Dopri54 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
}

impl Default for IntegratorSection {
    fn default() -> Self {
        IntegratorSection::Rk4 { substeps: 10 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    const FILE: &str = r#"
        arm = "spong1"
        [controller]
        kind = "cascaded"
        sample_rate_hz = 10000
        position_gain_nm_per_rad = [1.0]
        velocity_feedback = [{ type = "static", gain_nm_s_per_rad = 0.01 }]
        [trajectory]
        type = "point-to-point"
        waypoints_rad = [[0.0], [0.5]]
        move_s = 1.0
    "#;

    #[test]
    fn controller_kind_is_read_from_kind_and_from_the_old_feedforward_field() {
        let s: Scenario = toml::from_str(FILE).unwrap();
        assert_eq!(s.controller.kind, ControllerKind::Cascaded);
        let old: Scenario = toml::from_str(&FILE.replace("kind = \"cascaded\"", "feedforward = \"ff8\"")).unwrap();
        assert_eq!(old.controller.kind, ControllerKind::Ff8);
        let both = FILE.replace("kind = \"cascaded\"", "kind = \"ff7\"\nfeedforward = \"ff8\"");
        assert!(toml::from_str::<Scenario>(&both).is_err());
    }

    #[test]
    fn scalar_names_agree_between_serde_and_clap() {
        #[derive(Deserialize)]
        struct Named {
            scalar: ScalarName,
        }
        for scalar in ScalarName::value_variants() {
            assert_eq!(scalar.to_possible_value().unwrap().get_name(), scalar.name());
            let parsed: Named = toml::from_str(&format!("scalar = \"{}\"", scalar.name())).unwrap();
            assert_eq!(parsed.scalar, *scalar);
        }
    }
}
