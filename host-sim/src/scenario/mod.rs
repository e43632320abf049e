//! Scenarios: arm, controller, trajectory, duration, rates, sensors and integrator in one TOML
//! file, and running one end to end.

use crate::controllers::qemu::{Link, QemuController, QemuError, QemuOptions};
use fw_core::{Config, ConfigError, Controller, FeedforwardSpec, Limits, Q16, Q32, Real, VelocityFeedbackSpec};
use plant::arm::Arm;
use plant::closed_loop::{self, Integrator, RunError, Sensors, Summary, Timing, TraceRow};
use plant::load::{self, LoadError};
use plant::plant::{Plant, PlantError};
use plant::trajectory::{PointToPoint, Sinusoid, Trajectory};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A scenario file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Shipped arm name or a directory with `arm.urdf` and `drives.toml` (relative to the file).
    pub arm: String,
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

/// Feedforward choice.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum FeedforwardName {
    /// Rigid-joint baseline (`θ_md = N θ_ld`, no feedforward torque).
    Rigid,
    /// FF7.
    Ff7,
    /// FF8 with `R` the springs' linear part.
    Ff8,
    /// Not fw-core: the cascaded P → PI motor loop with gravity feedforward of today's drive
    /// firmware ([`crate::controllers::cascaded`]), tuned from the same `K_p`, `K_v`.
    Cascaded,
    /// Not fw-core: FF1, the exact inverse for arms without gyroscopic coupling
    /// ([`crate::controllers::ff1`]), around fw-core's feedback — the sweep's reference.
    Ff1,
}

impl FeedforwardName {
    /// Report label.
    pub fn label(self) -> &'static str {
        match self {
            Self::Rigid => "rigid",
            Self::Ff7 => "FF7",
            Self::Ff8 => "FF8",
            Self::Cascaded => "cascaded",
            Self::Ff1 => "FF1",
        }
    }

    /// Host-side controllers with no firmware and no Section 8 certificate.
    pub fn host_only(self) -> bool {
        matches!(self, Self::Cascaded | Self::Ff1)
    }
}

/// Controller scalar.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ScalarName {
    /// `f32`, as on an M4F.
    #[default]
    F32,
    /// `f64`.
    F64,
    /// Fixed point `I32F32` (fw-core's `Q32`), as on a Cortex-M0+/M3 without an FPU.
    #[serde(rename = "i32f32")]
    I32F32,
    /// Fixed point `I16F16` (`Q16`): too coarse for the shipped arms' gains, kept for comparison.
    #[serde(rename = "i16f16")]
    I16F16,
}

/// `[controller]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// rigid | ff7 | ff8
    pub feedforward: FeedforwardName,
    /// f32 | f64 | i32f32 | i16f16
    #[serde(default)]
    pub scalar: ScalarName,
    /// Controller rate, Hz.
    pub sample_rate_hz: f64,
    /// `K_p` per joint, N·m/rad (motor side).
    pub position_gain_nm_per_rad: Vec<f64>,
    /// `C_v` per joint.
    pub velocity_feedback: Vec<VelocityFeedbackSpec>,
    /// Largest |θ_l| accepted, rad (default 2π for every joint).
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

/// Why a scenario could not run.
#[derive(Debug)]
pub enum ScenarioError {
    /// The scenario file (unreadable, bad TOML, inconsistent with the arm).
    File {
        /// The file.
        file: PathBuf,
        /// What was wrong.
        message: String,
    },
    /// The arm files.
    Arm(LoadError),
    /// The plant.
    Plant(PlantError),
    /// fw-core rejected the controller configuration.
    Controller(ConfigError),
    /// FF1 cannot be built for this arm.
    ExactInverse(crate::controllers::ff1::ExactInverseError),
    /// The run failed.
    Run(RunError),
    /// A certified run crossed its envelope (a bug in the certificate).
    Certificate(certificate::CertifyError),
    /// The firmware in QEMU failed (including a configuration the target rejected).
    Qemu {
        /// Simulated time of the failing tick (`None`: while starting or stopping).
        time_s: Option<f64>,
        /// What failed.
        error: QemuError,
        /// QEMU's and the firmware's standard error, for diagnosis.
        stderr: String,
    },
}

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ScenarioError::File { file, message } => write!(f, "{}: {message}", file.display()),
            ScenarioError::Arm(e) => write!(f, "{e}"),
            ScenarioError::Plant(e) => write!(f, "{e}"),
            ScenarioError::Controller(e) => write!(f, "controller configuration: {e}"),
            ScenarioError::ExactInverse(e) => write!(f, "{e}"),
            ScenarioError::Run(e) => write!(f, "run: {e}"),
            ScenarioError::Certificate(e) => write!(f, "{e}"),
            ScenarioError::Qemu { time_s, error, stderr } => {
                match time_s {
                    Some(t) => write!(f, "firmware at t = {t} s: {error}")?,
                    None => write!(f, "firmware: {error}")?,
                }
                match stderr.trim() {
                    "" => Ok(()),
                    text => write!(f, "\nQEMU stderr:\n{text}"),
                }
            }
        }
    }
}
impl std::error::Error for ScenarioError {}

/// Where the controller runs.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum ControllerSite {
    /// fw-core's `Controller` in this process (`f32` or `f64`, as the scenario says).
    #[default]
    InProcess,
    /// The `closed_loop` firmware on QEMU's Cortex-M4F, in lock-step (`f32` only).
    Qemu {
        /// The firmware ELF.
        firmware: PathBuf,
        /// The byte stream.
        link: Link,
    },
}

/// The outcome of a run, joint count erased.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOutput {
    /// The arm.
    pub arm: String,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Trace rows flattened: per tick `[t, θ_ld.., θ_l.., θ_m.., θ_md.., u.., u_ff.., saturated, fault]`.
    pub trace: Vec<Vec<f64>>,
    /// Column names of `trace`.
    pub columns: Vec<String>,
    /// Figures.
    pub summary: Summary,
    /// The Section 8 certificates and their checks (when enabled and applicable).
    pub certificate: Option<certificate::RunCertificate>,
    /// Why there is no certificate, when there is none.
    pub certificate_note: Option<String>,
}

impl Scenario {
    /// Read a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::File { file: path.to_path_buf(), message: e.to_string() })?;
        toml::from_str(&text).map_err(|e| ScenarioError::File { file: path.to_path_buf(), message: e.to_string() })
    }

    /// Load the scenario's arm (a shipped name, or a directory relative to `base_dir`).
    pub fn load_arm(&self, base_dir: &Path) -> Result<Arm, ScenarioError> {
        let spec = if load::SHIPPED_ARMS.contains(&self.arm.as_str()) {
            self.arm.clone()
        } else {
            base_dir.join(&self.arm).display().to_string()
        };
        let mut arm = load::load_named(&spec).map_err(ScenarioError::Arm)?;
        if let Some(mounting) = self.rotor_mounting {
            arm.mounting = mounting;
        }
        Ok(arm)
    }

    /// Controller configuration, trajectory, timing and sensors for an `M`-joint arm.
    pub fn build<const M: usize>(
        &self,
        arm: &Arm,
        file: &Path,
    ) -> Result<(Config<M>, Trajectory<M>, Timing, Sensors), ScenarioError> {
        let bad = |message: String| ScenarioError::File { file: file.to_path_buf(), message };
        let per_joint = |name: &str, len: usize| -> Result<(), ScenarioError> {
            if len == M {
                Ok(())
            } else {
                Err(bad(format!("{name} has {len} entries; arm '{}' has {M} joints", arm.name)))
            }
        };
        let c = &self.controller;
        per_joint("controller.position_gain_nm_per_rad", c.position_gain_nm_per_rad.len())?;
        per_joint("controller.velocity_feedback", c.velocity_feedback.len())?;
        if !(c.sample_rate_hz.is_finite() && c.sample_rate_hz > 0.0) {
            return Err(bad(format!("controller.sample_rate_hz = {}: must be > 0", c.sample_rate_hz)));
        }
        if c.feedforward == FeedforwardName::Ff8 && !self.sensors.link_sensors {
            return Err(bad(
                "controller.feedforward = \"ff8\" reads link-side sensors, but sensors.link_sensors = false".into(),
            ));
        }
        let fixed = |v: &[f64]| -> [f64; M] { core::array::from_fn(|i| v[i]) };
        let trajectory = match &self.trajectory {
            TrajectorySection::PointToPoint { waypoints_rad, move_s, hold_s, speed_scale } => {
                if waypoints_rad.is_empty() {
                    return Err(bad("trajectory.waypoints_rad is empty".into()));
                }
                for (k, w) in waypoints_rad.iter().enumerate() {
                    per_joint(&format!("trajectory.waypoints_rad[{k}]"), w.len())?;
                }
                if !(*move_s > 0.0 && *hold_s >= 0.0 && *speed_scale > 0.0) {
                    return Err(bad("trajectory: need move_s > 0, hold_s >= 0, speed_scale > 0".into()));
                }
                Trajectory::PointToPoint(PointToPoint {
                    waypoints_rad: waypoints_rad.iter().map(|w| fixed(w)).collect(),
                    move_s: *move_s,
                    hold_s: *hold_s,
                    speed_scale: *speed_scale,
                })
            }
            TrajectorySection::Sinusoid {
                center_rad,
                amplitude_rad,
                frequency_hz,
                phase_rad,
                speed_scale,
                duration_s,
            } => {
                per_joint("trajectory.center_rad", center_rad.len())?;
                per_joint("trajectory.amplitude_rad", amplitude_rad.len())?;
                per_joint("trajectory.frequency_hz", frequency_hz.len())?;
                if let Some(p) = phase_rad {
                    per_joint("trajectory.phase_rad", p.len())?;
                }
                if !(*speed_scale > 0.0 && *duration_s > 0.0) {
                    return Err(bad("trajectory: need speed_scale > 0, duration_s > 0".into()));
                }
                Trajectory::Sinusoid(Sinusoid {
                    center_rad: fixed(center_rad),
                    amplitude_rad: fixed(amplitude_rad),
                    frequency_hz: fixed(frequency_hz),
                    phase_rad: phase_rad.as_deref().map_or([-std::f64::consts::FRAC_PI_2; M], fixed),
                    speed_scale: *speed_scale,
                    duration_s: *duration_s,
                })
            }
        };
        let model =
            arm.arm_model_spec::<M>().ok_or_else(|| bad(format!("arm '{}' does not have {M} joints", arm.name)))?;
        let link_angle = c.link_angle_limit_rad.unwrap_or(std::f64::consts::TAU);
        let link_velocity = c.link_velocity_limit_rad_per_s.unwrap_or(20.0);
        let n = model.gear_ratio;
        let config = Config {
            model,
            feedforward: match c.feedforward {
                FeedforwardName::Rigid | FeedforwardName::Cascaded | FeedforwardName::Ff1 => FeedforwardSpec::RigidNone,
                FeedforwardName::Ff7 => FeedforwardSpec::Ff7,
                FeedforwardName::Ff8 => FeedforwardSpec::Ff8 { r: None },
            },
            position_gain_nm_per_rad: core::array::from_fn(|i| c.position_gain_nm_per_rad[i]),
            velocity_feedback: core::array::from_fn(|i| c.velocity_feedback[i]),
            sample_period_s: 1.0 / c.sample_rate_hz,
            limits: Limits {
                torque_limit_nm: core::array::from_fn(|i| arm.joints[i].drive.torque_limit_nm),
                link_angle_limit_rad: [link_angle; M],
                link_velocity_limit_rad_per_s: [link_velocity; M],
                motor_angle_limit_rad: core::array::from_fn(|i| n[i] * (link_angle + 1.0)),
                motor_velocity_limit_rad_per_s: core::array::from_fn(|i| 2.0 * n[i] * link_velocity),
            },
            plant_link_damping_nm_s_per_rad: Some(core::array::from_fn(|i| {
                arm.joints[i].drive.link_viscous_nm_s_per_rad
            })),
        };
        let timing = Timing {
            duration_s: self.duration_s.unwrap_or(trajectory.duration_s() + 0.5),
            sample_period_s: 1.0 / c.sample_rate_hz,
            integrator: match self.integrator {
                IntegratorSection::Rk4 { substeps } => Integrator::Rk4 { substeps },
                IntegratorSection::Dopri54 { rtol, atol } => Integrator::Dopri54 { rtol, atol },
            },
        };
        let sensors = self.sensors;
        Ok((config, trajectory, timing, sensors))
    }

    /// Run the scenario on `arm` with the controller in this process. `progress` receives the
    /// fraction done.
    pub fn run(&self, arm: &Arm, file: &Path, progress: impl FnMut(f64)) -> Result<RunOutput, ScenarioError> {
        self.run_on(arm, file, &ControllerSite::InProcess, progress)
    }

    /// Run the scenario on `arm` with the controller at `site`.
    pub fn run_on(
        &self,
        arm: &Arm,
        file: &Path,
        site: &ControllerSite,
        progress: impl FnMut(f64),
    ) -> Result<RunOutput, ScenarioError> {
        fn go<const M: usize>(
            s: &Scenario,
            arm: &Arm,
            file: &Path,
            site: &ControllerSite,
            progress: impl FnMut(f64),
        ) -> Result<RunOutput, ScenarioError> {
            s.run_m::<M>(arm, file, site, progress)
        }
        let n = arm.joint_count();
        plant::with_joint_count!(
            n,
            Err(ScenarioError::File { file: file.to_path_buf(), message: format!("{n} joints: 1 to 7 supported") }),
            go(self, arm, file, site, progress)
        )
    }

    fn run_m<const M: usize>(
        &self,
        arm: &Arm,
        file: &Path,
        site: &ControllerSite,
        progress: impl FnMut(f64),
    ) -> Result<RunOutput, ScenarioError> {
        let (config, trajectory, timing, sensors) = self.build::<M>(arm, file)?;
        let plant = Plant::<M>::new(arm).map_err(ScenarioError::Plant)?;
        let name = self.controller.feedforward;
        if name.host_only() && *site != ControllerSite::InProcess {
            return Err(ScenarioError::File {
                file: file.to_path_buf(),
                message: format!("{} is host-side, not fw-core, and has no firmware: run it in process", name.label()),
            });
        }
        let (trace, summary) = match (site, self.controller.scalar) {
            (ControllerSite::InProcess, ScalarName::F32) => {
                run_with::<f32, M>(&plant, &config, &trajectory, &timing, &sensors, name, progress)?
            }
            (ControllerSite::InProcess, ScalarName::F64) => {
                run_with::<f64, M>(&plant, &config, &trajectory, &timing, &sensors, name, progress)?
            }
            (ControllerSite::InProcess, ScalarName::I32F32) => {
                run_with::<Q32, M>(&plant, &config, &trajectory, &timing, &sensors, name, progress)?
            }
            (ControllerSite::InProcess, ScalarName::I16F16) => {
                run_with::<Q16, M>(&plant, &config, &trajectory, &timing, &sensors, name, progress)?
            }
            (ControllerSite::Qemu { .. }, ScalarName::F64 | ScalarName::I32F32 | ScalarName::I16F16) => {
                return Err(ScenarioError::File {
                    file: file.to_path_buf(),
                    message: "the firmware runs the f32 controller: set controller.scalar = \"f32\"".into(),
                });
            }
            (ControllerSite::Qemu { firmware, link }, ScalarName::F32) => {
                let ticks = (timing.duration_s / timing.sample_period_s).round() as usize;
                let options = QemuOptions::for_ticks(firmware.clone(), *link, ticks);
                run_on_qemu::<M>(&options, &plant, &config, &trajectory, &timing, &sensors, progress)?
            }
        };
        let (certificate, certificate_note) = if name == FeedforwardName::Cascaded {
            (None, Some("the cascaded baseline is not the paper's controller: no certificate".into()))
        } else if name == FeedforwardName::Ff1 {
            (None, Some("FF1 is the exact-inverse reference (e = 0 but for sampling): no certificate computed".into()))
        } else if self.certificate.enabled {
            let mut options = certificate::Options::for_joints(M);
            if let Some(p) = self.certificate.points_per_joint {
                options.points_per_joint = p.max(1);
            }
            if !self.certificate.search_scaling {
                options.scaling_search_rounds = 0;
            }
            options.sdp = self.certificate.sdp;
            match certificate::certify_run(&plant, &config, &trace, &options) {
                Ok(c) => (Some(c), None),
                Err(e @ (certificate::CertifyError::Envelope(_) | certificate::CertifyError::SdpEnvelope(_))) => {
                    return Err(ScenarioError::Certificate(e));
                }
                Err(e) => (None, Some(e.to_string())),
            }
        } else {
            (None, Some("certificate disabled in the scenario".into()))
        };
        let names: Vec<String> = arm.joints.iter().map(|j| j.name.clone()).collect();
        let mut columns = vec!["time_s".to_string()];
        for group in [
            "link_angle_desired_rad",
            "link_angle_rad",
            "motor_angle_rad",
            "motor_angle_desired_rad",
            "torque_nm",
            "feedforward_torque_nm",
        ] {
            columns.extend(names.iter().map(|n| format!("{group}.{n}")));
        }
        columns.push("saturated_mask".into());
        columns.push("fault_code".into());
        let rows = trace.iter().map(flatten).collect();
        Ok(RunOutput {
            arm: arm.name.clone(),
            joint_names: names,
            trace: rows,
            columns,
            summary,
            certificate,
            certificate_note,
        })
    }
}

fn flatten<const M: usize>(r: &TraceRow<M>) -> Vec<f64> {
    let mut v = Vec::with_capacity(3 + 6 * M);
    v.push(r.time_s);
    for group in [
        &r.link_angle_desired_rad,
        &r.link_angle_rad,
        &r.motor_angle_rad,
        &r.motor_angle_desired_rad,
        &r.torque_nm,
        &r.feedforward_torque_nm,
    ] {
        v.extend_from_slice(group);
    }
    v.push(f64::from(r.saturated));
    v.push(f64::from(r.fault_code));
    v
}

/// The closed loop with the firmware in QEMU as the controller; the firmware validates `config`.
fn run_on_qemu<const M: usize>(
    options: &QemuOptions,
    plant: &Plant<M>,
    config: &Config<M>,
    trajectory: &Trajectory<M>,
    timing: &Timing,
    sensors: &Sensors,
    progress: impl FnMut(f64),
) -> Result<(Vec<TraceRow<M>>, Summary), ScenarioError> {
    let failed = |c: &QemuController<M>, time_s, error| ScenarioError::Qemu { time_s, error, stderr: c.stderr_text() };
    let mut c = QemuController::<M>::launch(options).map_err(|error| ScenarioError::Qemu {
        time_s: None,
        error,
        stderr: String::new(),
    })?;
    c.configure(config).map_err(|e| failed(&c, None, e))?;
    let result = closed_loop::run(plant, &mut c, trajectory, timing, sensors, progress);
    let done = match result {
        Ok(done) => done,
        Err(RunError::Controller { time_s, error }) => return Err(failed(&c, Some(time_s), error)),
        Err(RunError::Integrator(e)) => return Err(ScenarioError::Run(RunError::Integrator(e))),
        Err(RunError::Diverged { time_s }) => return Err(ScenarioError::Run(RunError::Diverged { time_s })),
    };
    let stderr = c.stderr_text();
    c.stop().map_err(|error| ScenarioError::Qemu { time_s: None, error, stderr })?;
    Ok(done)
}

/// Run fw-core's controller in scalar `S`, or a host-side controller (the cascaded baseline, FF1)
/// built from the same config.
fn run_with<S: Real, const M: usize>(
    plant: &Plant<M>,
    config: &Config<M>,
    trajectory: &Trajectory<M>,
    timing: &Timing,
    sensors: &Sensors,
    name: FeedforwardName,
    progress: impl FnMut(f64),
) -> Result<(Vec<TraceRow<M>>, Summary), ScenarioError> {
    let run = if name == FeedforwardName::Cascaded {
        let mut c = crate::controllers::cascaded::Cascaded::<S, M>::from_config(config).map_err(ScenarioError::Controller)?;
        closed_loop::run(plant, &mut c, trajectory, timing, sensors, progress)
    } else if name == FeedforwardName::Ff1 {
        let mut c = crate::controllers::ff1::ExactInverse::<S, M>::new(plant, config, trajectory)
            .map_err(ScenarioError::ExactInverse)?;
        closed_loop::run(plant, &mut c, trajectory, timing, sensors, progress)
    } else {
        let mut c: Controller<S, M> = config.validate().map_err(ScenarioError::Controller)?;
        closed_loop::run(plant, &mut c, trajectory, timing, sensors, progress)
    };
    run.map_err(ScenarioError::Run)
}

/// How two runs of the same scenario compare (e.g. the firmware in QEMU against the in-process
/// controller).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceComparison {
    /// Rows compared (the shorter trace's length).
    pub rows: usize,
    /// Whether both traces have the same number of rows.
    pub same_length: bool,
    /// First row where any column differs in its bits.
    pub first_difference_row: Option<usize>,
    /// `max |u_a − u_b|` over every row and joint, N·m.
    pub max_torque_difference_nm: f64,
    /// `max |θ_l,a − θ_l,b|` over every row and joint, rad.
    pub max_link_angle_difference_rad: f64,
}

impl TraceComparison {
    /// Same length and every value bit-identical.
    pub fn identical(&self) -> bool {
        self.same_length && self.first_difference_row.is_none()
    }
}

impl RunOutput {
    /// Compare with another run's trace, column for column and bit for bit.
    pub fn compare(&self, other: &RunOutput) -> TraceComparison {
        let columns = |prefix: &str| -> Vec<usize> {
            self.columns.iter().enumerate().filter(|(_, c)| c.starts_with(prefix)).map(|(i, _)| i).collect()
        };
        let (torque, link) = (columns("torque_nm."), columns("link_angle_rad."));
        let max_diff =
            |a: &[f64], b: &[f64], idx: &[usize]| idx.iter().map(|&i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
        let mut c = TraceComparison {
            rows: self.trace.len().min(other.trace.len()),
            same_length: self.trace.len() == other.trace.len() && self.columns == other.columns,
            first_difference_row: None,
            max_torque_difference_nm: 0.0,
            max_link_angle_difference_rad: 0.0,
        };
        for (k, (a, b)) in self.trace.iter().zip(&other.trace).enumerate() {
            let same = a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
            if !same && c.first_difference_row.is_none() {
                c.first_difference_row = Some(k);
            }
            if a.len() == b.len() {
                c.max_torque_difference_nm = c.max_torque_difference_nm.max(max_diff(a, b, &torque));
                c.max_link_angle_difference_rad = c.max_link_angle_difference_rad.max(max_diff(a, b, &link));
            }
        }
        c
    }
}
