//! A scenario made concrete for an `M`-joint arm, once: the [`Experiment`] (plant, fw-core
//! configuration, trajectory, timing, sensors, controller kind and scalar) that every run of
//! the scenario uses.

use super::error::{FieldError, ScenarioError};
use super::faults::RunFacts;
use super::ranges::{MAX_DELAY_SAMPLES, tick_count};
use super::schema::{IntegratorSection, ScalarName, Scenario, TrajectorySection};
use crate::controllers::ControllerKind;
use fw_core::{Config, Limits};
use plant::arm::Arm;
use plant::closed_loop::{self, Integrator, RunError, Sensors, Stepper, Summary, Timing, TraceRow};
use plant::faults::{FaultInjector, InjectedFaults};
use plant::load;
use plant::plant::Plant;
use plant::trajectory::{PointToPoint, Sinusoid, Trajectory};
use std::path::Path;

/// Everything one run of a scenario needs for an `M`-joint arm, built once by
/// [`Scenario::build`].
#[derive(Clone, Debug, PartialEq)]
pub struct Experiment<const M: usize> {
    /// The full plant of the scenario's arm.
    pub plant: Plant<M>,
    /// fw-core's configuration (the host-side controllers take their gains, limits and period
    /// from it too).
    pub config: Config<M>,
    /// The reference.
    pub trajectory: Trajectory<M>,
    /// Run length, sample period, integrator.
    pub timing: Timing,
    /// Sensor model.
    pub sensors: Sensors,
    /// The controller.
    pub controller: ControllerKind,
    /// The controller's scalar.
    pub scalar: ScalarName,
    /// The arm's joint names, in order (for errors and faults).
    pub joint_names: Vec<String>,
    /// The faults injected (`[faults]`) and the plant they perturb; `plant` stays the nominal
    /// one, the controller's model. `None`: the loop runs exactly as without faults.
    pub faults: Option<InjectedFaults<M>>,
}

impl<const M: usize> Experiment<M> {
    /// The sampled-data closed loop of this experiment with `controller` closing it.
    pub fn closed_loop<C: Stepper<M>>(
        &self,
        controller: &mut C,
        progress: impl FnMut(f64),
    ) -> Result<(Vec<TraceRow<M>>, Summary), RunError<C::Error>> {
        self.closed_loop_observed(controller, progress, |_, _, _| {})
    }

    /// [`Self::closed_loop`], handing `observe` what the controller saw and answered each tick.
    pub fn closed_loop_observed<C: Stepper<M>>(
        &self,
        controller: &mut C,
        progress: impl FnMut(f64),
        observe: impl FnMut(
            &fw_core::Measurement<C::Scalar, M>,
            &fw_core::Reference<C::Scalar, M>,
            &fw_core::Output<C::Scalar, M>,
        ),
    ) -> Result<(Vec<TraceRow<M>>, Summary), RunError<C::Error>> {
        let (trajectory, timing, sensors) = (&self.trajectory, &self.timing, &self.sensors);
        match &self.faults {
            None => closed_loop::run_observed(&self.plant, controller, trajectory, timing, sensors, progress, observe),
            Some(faults) => {
                let mut injector = FaultInjector::new(&faults.plan, self.controller.reads_link_sensors());
                let plant = &faults.plant;
                closed_loop::run_with_faults(
                    plant,
                    controller,
                    trajectory,
                    timing,
                    sensors,
                    &mut injector,
                    progress,
                    observe,
                )
            }
        }
    }
}

impl Scenario {
    /// Read a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let file = path.to_path_buf();
        let text =
            std::fs::read_to_string(path).map_err(|source| ScenarioError::Read { file: file.clone(), source })?;
        toml::from_str(&text).map_err(|source| ScenarioError::Parse { file, source })
    }

    /// Where the scenario's arm comes from: a directory `arm` beside the scenario file (in
    /// `base_dir`) first, then a shipped arm of that name ([`load::resolve`]).
    pub fn arm_source(&self, base_dir: &Path) -> load::ArmSource {
        load::resolve(&self.arm, Some(base_dir))
    }

    /// Load the scenario's arm from [`Self::arm_source`], with the scenario's `base`/`tip`.
    pub fn load_arm(&self, base_dir: &Path) -> Result<Arm, ScenarioError> {
        self.load_arm_reported(base_dir).map(|l| l.arm)
    }

    /// [`Self::load_arm`] with where the arm came from and how its URDF was reduced.
    pub fn load_arm_reported(&self, base_dir: &Path) -> Result<load::Loaded, ScenarioError> {
        let over = load::ChainOverride { base: self.base.clone(), tip: self.tip.clone() };
        let mut loaded = load::load_source(&self.arm_source(base_dir), &over).map_err(ScenarioError::Arm)?;
        if let Some(mounting) = self.rotor_mounting {
            loaded.arm.mounting = mounting;
        }
        Ok(loaded)
    }

    /// The experiment of this scenario on `arm`, an `M`-joint arm. Field errors are
    /// [`ScenarioError::Field`]: the caller that read the file names it
    /// ([`ScenarioError::in_file`]).
    pub fn build<const M: usize>(&self, arm: &Arm) -> Result<Experiment<M>, ScenarioError> {
        let per_joint = |field: &str, len: usize| -> Result<(), FieldError> {
            if len == M {
                Ok(())
            } else {
                Err(FieldError::PerJoint { field: field.to_string(), len, arm: arm.name.clone(), joints: M })
            }
        };
        let c = &self.controller;
        per_joint("controller.position_gain_nm_per_rad", c.position_gain_nm_per_rad.len())?;
        per_joint("controller.velocity_feedback", c.velocity_feedback.len())?;
        self.check_ranges(arm)?;
        if c.kind.reads_link_sensors() && !self.sensors.link_sensors {
            return Err(FieldError::NeedsLinkSensors.into());
        }
        let trajectory = self.trajectory(&per_joint)?;
        self.check_joint_limits(arm)?;
        let model =
            arm.arm_model_spec::<M>().ok_or_else(|| FieldError::ArmJoints { arm: arm.name.clone(), joints: M })?;
        // fw-core's limit is symmetric: the smallest one holding the URDF's range, never looser
        // than the scenario's.
        let asked = c.link_angle_limit_rad.unwrap_or(std::f64::consts::TAU);
        let link_angle: [f64; M] = core::array::from_fn(|i| {
            arm.joints[i].limits.position_rad.map_or(asked, |[lo, hi]| asked.min(lo.abs().max(hi.abs())))
        });
        let link_velocity = c.link_velocity_limit_rad_per_s.unwrap_or(20.0);
        let n = model.gear_ratio;
        let config = Config {
            model,
            feedforward: c.kind.feedforward(),
            position_gain_nm_per_rad: core::array::from_fn(|i| c.position_gain_nm_per_rad[i]),
            velocity_feedback: core::array::from_fn(|i| c.velocity_feedback[i]),
            sample_period_s: 1.0 / c.sample_rate_hz,
            limits: Limits {
                torque_limit_nm: core::array::from_fn(|i| arm.joints[i].drive.torque_limit_nm),
                link_angle_limit_rad: link_angle,
                link_velocity_limit_rad_per_s: [link_velocity; M],
                motor_angle_limit_rad: core::array::from_fn(|i| n[i] * (link_angle[i] + 1.0)),
                motor_velocity_limit_rad_per_s: core::array::from_fn(|i| 2.0 * n[i] * link_velocity),
            },
            plant_link_damping_nm_s_per_rad: Some(core::array::from_fn(|i| {
                arm.joints[i].drive.link_viscous_nm_s_per_rad
            })),
            supervision: fw_core::Supervision::OFF,
        };
        let duration_s = self.duration_s.unwrap_or(trajectory.duration_s() + 0.5);
        let ticks = tick_count(duration_s, c.sample_rate_hz)?;
        let joint_names: Vec<String> = arm.joints.iter().map(|j| j.name.clone()).collect();
        let facts = RunFacts {
            arm: &arm.name,
            joint_names: &joint_names,
            controller: c.kind.name(),
            supervised: c.kind != ControllerKind::Cascaded,
            reads_link_sensors: c.kind.reads_link_sensors(),
            link_sensors: self.sensors.link_sensors,
            duration_s,
            ticks,
            sample_period_s: 1.0 / c.sample_rate_hz,
            max_delay_ticks: MAX_DELAY_SAMPLES,
        };
        let config = match &self.supervision {
            Some(s) => Config { supervision: s.supervision::<M>(&facts)?, ..config },
            None => config,
        };
        let faults = match &self.faults {
            Some(f) => Some(InjectedFaults::new(f.plan::<M>(&facts)?, arm).map_err(ScenarioError::Plant)?),
            None => None,
        };
        let timing = Timing {
            duration_s,
            sample_period_s: 1.0 / c.sample_rate_hz,
            integrator: match self.integrator {
                IntegratorSection::Rk4 { substeps } => Integrator::Rk4 { substeps },
                IntegratorSection::Dopri54 { rtol, atol } => Integrator::Dopri54 { rtol, atol },
            },
        };
        Ok(Experiment {
            plant: Plant::<M>::new(arm).map_err(ScenarioError::Plant)?,
            config,
            trajectory,
            timing,
            sensors: self.sensors,
            controller: c.kind,
            scalar: c.scalar,
            joint_names,
            faults,
        })
    }

    /// Reject a trajectory that leaves a joint's limits, naming the joint. A point-to-point
    /// move is monotone between waypoints (septic rest-to-rest), so its waypoints are its
    /// extremes; a sinusoid's are `center ± |amplitude|`.
    fn check_joint_limits(&self, arm: &Arm) -> Result<(), FieldError> {
        let check = |field: String, i: usize, value: f64| -> Result<(), FieldError> {
            let Some(joint) = arm.joints.get(i) else { return Ok(()) };
            match joint.limits.position_rad {
                Some([lower, upper]) if !(lower..=upper).contains(&value) => {
                    Err(FieldError::BeyondJointLimit { field, joint: joint.name.clone(), value, lower, upper })
                }
                _ => Ok(()),
            }
        };
        match &self.trajectory {
            TrajectorySection::PointToPoint { waypoints_rad, .. } => {
                for (k, w) in waypoints_rad.iter().enumerate() {
                    for (i, &v) in w.iter().enumerate() {
                        check(format!("trajectory.waypoints_rad[{k}][{i}]"), i, v)?;
                    }
                }
            }
            TrajectorySection::Sinusoid { center_rad, amplitude_rad, .. } => {
                for (i, (&c, &a)) in center_rad.iter().zip(amplitude_rad).enumerate() {
                    check(format!("trajectory.center_rad[{i}] + |amplitude_rad[{i}]|"), i, c + a.abs())?;
                    check(format!("trajectory.center_rad[{i}] - |amplitude_rad[{i}]|"), i, c - a.abs())?;
                }
            }
        }
        Ok(())
    }

    fn trajectory<const M: usize>(
        &self,
        per_joint: &impl Fn(&str, usize) -> Result<(), FieldError>,
    ) -> Result<Trajectory<M>, FieldError> {
        let fixed = |v: &[f64]| -> [f64; M] { core::array::from_fn(|i| v[i]) };
        Ok(match &self.trajectory {
            TrajectorySection::PointToPoint { waypoints_rad, move_s, hold_s, speed_scale } => {
                if waypoints_rad.is_empty() {
                    return Err(FieldError::NoWaypoints);
                }
                for (k, w) in waypoints_rad.iter().enumerate() {
                    per_joint(&format!("trajectory.waypoints_rad[{k}]"), w.len())?;
                }
                if !(*move_s > 0.0 && *hold_s >= 0.0 && *speed_scale > 0.0) {
                    return Err(FieldError::PointToPointTiming);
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
                    return Err(FieldError::SinusoidTiming);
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
        })
    }
}
