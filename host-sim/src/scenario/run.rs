//! Running a scenario: the controller's site (in process, or the firmware in QEMU) and scalar
//! pick the stepper, the closed loop runs, the certificate policy certifies, and the trace comes
//! back joint count erased.

use super::build::Experiment;
use super::certify::{certify, sdp_lyapunov};
use super::error::{FieldError, ScenarioError};
use super::schema::{ScalarName, Scenario};
use crate::controllers::ControllerKind;
use crate::controllers::cascaded::Cascaded;
use crate::controllers::ff1::ExactInverse;
use crate::controllers::qemu::{Link, QemuController, QemuOptions};
use crate::trace::Trace;
use fw_core::{Controller, Q16, Q32, Real};
use plant::arm::Arm;
use plant::closed_loop::{RunError, Summary, TraceRow};
use std::path::PathBuf;

/// Where the controller runs.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum ControllerSite {
    /// In this process (fw-core's `Controller` in the scenario's scalar, or a host-side one).
    #[default]
    InProcess,
    /// The `closed_loop` firmware on QEMU's Cortex-M4F, in lock-step (`f32`, fw-core kinds only).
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
    /// Every tick, and the joint names.
    pub trace: Trace,
    /// Figures.
    pub summary: Summary,
    /// The Section 8 certificates and their checks (when enabled and applicable).
    pub certificate: Option<certificate::RunCertificate>,
    /// Why there is no certificate, when there is none.
    pub certificate_note: Option<String>,
    /// `(t [s], V)` of the SDP certificate at about [`super::certify::LYAPUNOV_SAMPLES`] ticks,
    /// for its plot (the check evaluated every checked tick); empty unless the SDP certified
    /// the run.
    pub sdp_lyapunov: Vec<(f64, f64)>,
}

impl RunOutput {
    /// The run's first controller fault in words, with the joint's name, e.g. `controller fault
    /// at t = 0.5 s: fault 4 (reference out of range) on joint 'joint2' (index 1)`.
    pub fn fault_text(&self) -> Option<String> {
        let (t, code, joint) = self.summary.first_fault?;
        let what = match fw_core::FaultCode::from_code(code) {
            Some(code) => {
                let text = fw_core::Fault { code, joint }.to_string();
                text.strip_suffix(&format!(" on joint {joint}")).map(str::to_string).unwrap_or(text)
            }
            None => format!("fault {code}"),
        };
        let name = self.trace.joint_names().get(usize::from(joint)).map_or("?", String::as_str);
        Some(format!("controller fault at t = {t} s: {what} on joint '{name}' (index {joint})"))
    }
}

impl Scenario {
    /// Run the scenario on `arm` with the controller in this process. `progress` receives the
    /// fraction done.
    pub fn run(&self, arm: &Arm, progress: impl FnMut(f64)) -> Result<RunOutput, ScenarioError> {
        self.run_on(arm, &ControllerSite::InProcess, progress)
    }

    /// Check the scenario against `arm` without running it (every field, the tick count, the
    /// plant): what [`Scenario::run_on`] would reject before its first tick, minus the
    /// controller's own validation.
    pub fn validate(&self, arm: &Arm) -> Result<(), ScenarioError> {
        fn go<const M: usize>(s: &Scenario, arm: &Arm) -> Result<(), ScenarioError> {
            s.build::<M>(arm).map(|_| ())
        }
        let n = arm.joint_count();
        plant::with_joint_count!(n, Err(FieldError::JointCount(n).into()), go(self, arm))
    }

    /// Run the scenario on `arm` with the controller at `site`.
    pub fn run_on(
        &self,
        arm: &Arm,
        site: &ControllerSite,
        progress: impl FnMut(f64),
    ) -> Result<RunOutput, ScenarioError> {
        fn go<const M: usize>(
            s: &Scenario,
            arm: &Arm,
            site: &ControllerSite,
            progress: impl FnMut(f64),
        ) -> Result<RunOutput, ScenarioError> {
            let experiment = s.build::<M>(arm)?;
            let (rows, summary) = experiment.run(site, progress)?;
            let (certificate, certificate_note) = certify(&experiment, &rows, &s.certificate)?;
            let sdp_lyapunov = sdp_lyapunov(&experiment, &rows, certificate.as_ref());
            let names = arm.joints.iter().map(|j| j.name.clone()).collect();
            Ok(RunOutput {
                arm: arm.name.clone(),
                trace: Trace::from_rows(names, &rows),
                summary,
                certificate,
                certificate_note,
                sdp_lyapunov,
            })
        }
        let n = arm.joint_count();
        plant::with_joint_count!(n, Err(FieldError::JointCount(n).into()), go(self, arm, site, progress))
    }
}

impl<const M: usize> Experiment<M> {
    /// Run with the controller at `site`: fw-core's controller in the experiment's scalar, a
    /// host-side controller, or the firmware.
    pub fn run(
        &self,
        site: &ControllerSite,
        progress: impl FnMut(f64),
    ) -> Result<(Vec<TraceRow<M>>, Summary), ScenarioError> {
        if !self.controller.is_fw_core() && *site != ControllerSite::InProcess {
            return Err(FieldError::HostOnly(self.controller).into());
        }
        match (site, self.scalar) {
            (ControllerSite::InProcess, ScalarName::F32) => self.run_in_process::<f32>(progress),
            (ControllerSite::InProcess, ScalarName::F64) => self.run_in_process::<f64>(progress),
            (ControllerSite::InProcess, ScalarName::I32F32) => self.run_in_process::<Q32>(progress),
            (ControllerSite::InProcess, ScalarName::I16F16) => self.run_in_process::<Q16>(progress),
            (ControllerSite::Qemu { .. }, ScalarName::F64 | ScalarName::I32F32 | ScalarName::I16F16) => {
                Err(FieldError::FirmwareNeedsF32.into())
            }
            (ControllerSite::Qemu { firmware, link }, ScalarName::F32) => {
                let ticks = (self.timing.duration_s / self.timing.sample_period_s).round() as usize;
                self.run_on_qemu(&QemuOptions::for_ticks(firmware.clone(), *link, ticks), progress)
            }
        }
    }

    /// fw-core's controller in scalar `S`, or a host-side controller (the cascaded baseline, FF1)
    /// built from the same configuration.
    fn run_in_process<S: Real>(&self, progress: impl FnMut(f64)) -> Result<(Vec<TraceRow<M>>, Summary), ScenarioError> {
        let run = match self.controller {
            ControllerKind::Cascaded => {
                let mut c = Cascaded::<S, M>::from_config(&self.config).map_err(|e| self.config_error(e))?;
                self.closed_loop(&mut c, progress)
            }
            ControllerKind::Ff1 => {
                let mut c = ExactInverse::<S, M>::new(&self.plant, &self.config, &self.trajectory)
                    .map_err(ScenarioError::ExactInverse)?;
                self.closed_loop(&mut c, progress)
            }
            ControllerKind::Rigid | ControllerKind::Ff7 | ControllerKind::Ff8 => {
                let mut c: Controller<S, M> = self.config.validate().map_err(|e| self.config_error(e))?;
                self.closed_loop(&mut c, progress)
            }
        };
        run.map_err(|e| self.run_error(e))
    }

    /// fw-core's rejection of the configuration, with the joints' names.
    fn config_error(&self, error: fw_core::ConfigError) -> ScenarioError {
        ScenarioError::Controller { file: None, error, joints: self.joint_names.clone() }
    }

    /// A failed run; a diverged one with what the integration step says about it.
    fn run_error(&self, e: RunError) -> ScenarioError {
        match e {
            RunError::Diverged { time_s } => ScenarioError::Diverged { file: None, time_s, hint: self.step_hint() },
            other => ScenarioError::Run(other),
        }
    }

    /// The closed loop with the firmware in QEMU as the controller; the firmware validates the
    /// configuration.
    fn run_on_qemu(
        &self,
        options: &QemuOptions,
        progress: impl FnMut(f64),
    ) -> Result<(Vec<TraceRow<M>>, Summary), ScenarioError> {
        let failed =
            |c: &QemuController<M>, time_s, error| ScenarioError::Qemu { time_s, error, stderr: c.stderr_text() };
        let mut c = QemuController::<M>::launch(options).map_err(|error| ScenarioError::Qemu {
            time_s: None,
            error,
            stderr: String::new(),
        })?;
        c.configure(&self.config).map_err(|e| failed(&c, None, e))?;
        let done = match self.closed_loop(&mut c, progress) {
            Ok(done) => done,
            Err(RunError::Controller { time_s, error }) => return Err(failed(&c, Some(time_s), error)),
            Err(RunError::Integrator(e)) => return Err(self.run_error(RunError::Integrator(e))),
            Err(RunError::Diverged { time_s }) => return Err(self.run_error(RunError::Diverged { time_s })),
        };
        let stderr = c.stderr_text();
        c.stop().map_err(|error| ScenarioError::Qemu { time_s: None, error, stderr })?;
        Ok(done)
    }
}
