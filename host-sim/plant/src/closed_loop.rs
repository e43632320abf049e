//! Sampled-data closed loop: the plant integrated between controller ticks with the torque held
//! (zero-order hold), the controller being fw-core's real `step` — in this process, or on the
//! emulated MCU (host-sim's `qemu` module) — sensors in between, and optionally a
//! [`FaultInjector`] between the sensors and the controller and before the actuator.

use crate::faults::{FaultInjector, InjectionSummary};
use crate::integrate::{Dopri54, StepTooSmall, rk4_step};
use crate::plant::{Held, Plant, PlantState};
use crate::trajectory::Trajectory;
use fw_core::{Controller, InputAge, Measurement, Output, Real, Reference};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::convert::Infallible;

/// One control tick: what the loop needs from a controller, so the same loop drives fw-core's
/// `Controller` in this process and the firmware in QEMU.
pub trait Stepper<const M: usize> {
    /// The controller's scalar.
    type Scalar: Real;
    /// Why a tick could not be computed (never, in process; a link failure for the firmware).
    type Error;
    /// The output for this tick's measurement and reference.
    fn step(
        &mut self,
        measurement: &Measurement<Self::Scalar, M>,
        reference: &Reference<Self::Scalar, M>,
    ) -> Result<Output<Self::Scalar, M>, Self::Error>;

    /// The output for inputs `age` ticks old (fw-core's watchdog reads it). Controllers without
    /// a watchdog ignore the age: the default is [`Self::step`].
    fn step_with_age(
        &mut self,
        measurement: &Measurement<Self::Scalar, M>,
        reference: &Reference<Self::Scalar, M>,
        age: &InputAge,
    ) -> Result<Output<Self::Scalar, M>, Self::Error> {
        let _ = age;
        self.step(measurement, reference)
    }
}

impl<S: Real, const M: usize> Stepper<M> for Controller<S, M> {
    type Scalar = S;
    type Error = Infallible;
    fn step(
        &mut self,
        measurement: &Measurement<S, M>,
        reference: &Reference<S, M>,
    ) -> Result<Output<S, M>, Infallible> {
        Ok(Controller::step(self, measurement, reference))
    }
    fn step_with_age(
        &mut self,
        measurement: &Measurement<S, M>,
        reference: &Reference<S, M>,
        age: &InputAge,
    ) -> Result<Output<S, M>, Infallible> {
        Ok(Controller::step_with_age(self, measurement, reference, age))
    }
}

/// How the plant is integrated over one sample period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// `substeps` classical RK4 steps per sample period.
    Rk4 {
        /// Steps per sample period.
        substeps: usize,
    },
    /// Adaptive Dormand–Prince 5(4), restarted at every tick (the held torque jumps there).
    Dopri54 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
}

/// Sensor model between plant and controller (the `[sensors]` table of a scenario).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensors {
    /// Round angles to the drives' encoder resolution (counts per revolution of the drive file).
    pub quantize: bool,
    /// Standard deviation of additive angle noise, rad (both sides).
    pub angle_noise_rad: f64,
    /// Standard deviation of additive velocity noise, rad/s (motor side; link side scaled by
    /// `1/N`). Velocities are what a drive's estimator delivers, modelled as the true velocity
    /// plus this noise.
    pub velocity_noise_rad_per_s: f64,
    /// Measurement delay in samples.
    pub delay_samples: usize,
    /// Seed of the noise.
    pub seed: u64,
    /// Whether link-side encoders exist. Without them the link fields of the measurement are NaN
    /// (FF7 and the rigid baseline do not read them; FF8 needs them and would fault).
    pub link_sensors: bool,
}

impl Default for Sensors {
    fn default() -> Self {
        Self {
            quantize: false,
            angle_noise_rad: 0.0,
            velocity_noise_rad_per_s: 0.0,
            delay_samples: 0,
            seed: 1,
            link_sensors: true,
        }
    }
}

/// One logged tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceRow<const M: usize> {
    /// s
    pub time_s: f64,
    /// θ_ld, rad
    pub link_angle_desired_rad: [f64; M],
    /// θ̇_ld, rad/s
    pub link_velocity_desired_rad_per_s: [f64; M],
    /// θ̈_ld, rad/s²
    pub link_acceleration_desired_rad_per_s2: [f64; M],
    /// θ_l (true), rad
    pub link_angle_rad: [f64; M],
    /// θ̇_l (true), rad/s
    pub link_velocity_rad_per_s: [f64; M],
    /// θ̇_m (true), rad/s
    pub motor_velocity_rad_per_s: [f64; M],
    /// θ_m (true), rad
    pub motor_angle_rad: [f64; M],
    /// θ_md, rad
    pub motor_angle_desired_rad: [f64; M],
    /// u, N·m: the torque the plant gets (the controller's, unless an injected actuator limit
    /// clamped it)
    pub torque_nm: [f64; M],
    /// u_ff, N·m
    pub feedforward_torque_nm: [f64; M],
    /// Saturated joints (bit mask): the controller's torque limit, its slew limit, or an injected
    /// actuator limit held the torque off the control law.
    pub saturated: u8,
    /// Fault code, 0 if none.
    pub fault_code: u8,
}

/// Per-joint tracking figures of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// max |θ_l − θ_ld| per joint, rad
    pub max_link_error_rad: Vec<f64>,
    /// RMS of θ_l − θ_ld per joint, rad
    pub rms_link_error_rad: Vec<f64>,
    /// |θ_l − θ_ld| at the end per joint, rad
    pub final_link_error_rad: Vec<f64>,
    /// max |u| per joint, N·m
    pub max_torque_nm: Vec<f64>,
    /// Time spent saturated per joint, s
    pub saturation_time_s: Vec<f64>,
    /// First fault, as `(time, code, joint)`.
    pub first_fault: Option<(f64, u8, u8)>,
    /// What was injected ([`run_with_faults`]; `None` for a run without an injector).
    pub injected_faults: Option<InjectionSummary>,
}

/// A run could not be completed. `E` is the controller's error ([`Stepper::Error`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunError<E = Infallible> {
    /// The adaptive integrator failed.
    Integrator(StepTooSmall),
    /// The plant state became non-finite (unstable loop or too large a step).
    Diverged {
        /// s
        time_s: f64,
    },
    /// The controller could not answer a tick.
    Controller {
        /// s
        time_s: f64,
        /// Why.
        error: E,
    },
}

impl<E: std::fmt::Display> std::fmt::Display for RunError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Integrator(e) => write!(f, "{e}"),
            RunError::Diverged { time_s } => write!(f, "plant state not finite at t = {time_s} s"),
            RunError::Controller { time_s, error } => write!(f, "controller failed at t = {time_s} s: {error}"),
        }
    }
}
impl<E: std::fmt::Debug + std::fmt::Display> std::error::Error for RunError<E> {}

/// Timing of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Run length, s.
    pub duration_s: f64,
    /// Controller sample period, s.
    pub sample_period_s: f64,
    /// Plant integration.
    pub integrator: Integrator,
}

fn quantize(x: f64, counts_per_rev: Option<u32>) -> f64 {
    match counts_per_rev {
        Some(c) if c > 0 => {
            let res = std::f64::consts::TAU / f64::from(c);
            (x / res).round() * res
        }
        _ => x,
    }
}

/// Run `controller` against `plant` along `trajectory`. The plant starts at rest in the static
/// equilibrium of the trajectory's start. `progress` is called with the fraction done.
pub fn run<C: Stepper<M>, const M: usize>(
    plant: &Plant<M>,
    controller: &mut C,
    trajectory: &Trajectory<M>,
    timing: &Timing,
    sensors: &Sensors,
    progress: impl FnMut(f64),
) -> Result<(Vec<TraceRow<M>>, Summary), RunError<C::Error>> {
    run_observed(plant, controller, trajectory, timing, sensors, progress, |_, _, _| {})
}

/// [`run`], also handing `observe` what the controller saw and answered at every tick (for
/// replaying the same streams through the firmware).
pub fn run_observed<C: Stepper<M>, const M: usize>(
    plant: &Plant<M>,
    controller: &mut C,
    trajectory: &Trajectory<M>,
    timing: &Timing,
    sensors: &Sensors,
    progress: impl FnMut(f64),
    observe: impl FnMut(&Measurement<C::Scalar, M>, &Reference<C::Scalar, M>, &Output<C::Scalar, M>),
) -> Result<(Vec<TraceRow<M>>, Summary), RunError<C::Error>> {
    run_impl(plant, controller, trajectory, timing, sensors, None, progress, observe, None::<fn(TraceRow<M>)>)
}

/// [`run_observed`] with `injector` between the sensors and the controller (and before the
/// actuator): `plant` is the plant to integrate (with its parameter errors, see
/// [`crate::faults::InjectedFaults`]); the controller steps with the age the injector reports.
/// The summary carries what was injected.
#[allow(clippy::too_many_arguments)]
pub fn run_with_faults<C: Stepper<M>, const M: usize>(
    plant: &Plant<M>,
    controller: &mut C,
    trajectory: &Trajectory<M>,
    timing: &Timing,
    sensors: &Sensors,
    injector: &mut FaultInjector<M>,
    progress: impl FnMut(f64),
    observe: impl FnMut(&Measurement<C::Scalar, M>, &Reference<C::Scalar, M>, &Output<C::Scalar, M>),
) -> Result<(Vec<TraceRow<M>>, Summary), RunError<C::Error>> {
    let injector = Some(injector);
    run_impl(plant, controller, trajectory, timing, sensors, injector, progress, observe, None::<fn(TraceRow<M>)>)
}

/// [`run`], also returning the plant between the ticks: one row per RK4 substep end (so the
/// last of each period is the state at the next tick, still under the held torque), with the
/// torque held over that period, the reference at that time and the tick's saturation flags.
/// The run itself is the same, bit for bit. (The adaptive integrator records no substeps.)
pub fn run_substeps<C: Stepper<M>, const M: usize>(
    plant: &Plant<M>,
    controller: &mut C,
    trajectory: &Trajectory<M>,
    timing: &Timing,
    sensors: &Sensors,
) -> Result<SubstepRun<M>, RunError<C::Error>> {
    let mut substeps = Vec::new();
    let (trace, summary) = run_impl(
        plant,
        controller,
        trajectory,
        timing,
        sensors,
        None,
        |_| {},
        |_, _, _| {},
        Some(|row| substeps.push(row)),
    )?;
    Ok((trace, summary, substeps))
}

/// A run's ticks, summary and substep rows ([`run_substeps`]).
pub type SubstepRun<const M: usize> = (Vec<TraceRow<M>>, Summary, Vec<TraceRow<M>>);

#[allow(clippy::too_many_arguments)]
fn run_impl<C: Stepper<M>, const M: usize>(
    plant: &Plant<M>,
    controller: &mut C,
    trajectory: &Trajectory<M>,
    timing: &Timing,
    sensors: &Sensors,
    mut faults: Option<&mut FaultInjector<M>>,
    mut progress: impl FnMut(f64),
    mut observe: impl FnMut(&Measurement<C::Scalar, M>, &Reference<C::Scalar, M>, &Output<C::Scalar, M>),
    mut substep: Option<impl FnMut(TraceRow<M>)>,
) -> Result<(Vec<TraceRow<M>>, Summary), RunError<C::Error>> {
    let period = timing.sample_period_s;
    let ticks = (timing.duration_s / period).round() as usize;
    let mut x: PlantState = plant.equilibrium(&trajectory.sample(0.0).angle_rad);
    let mut rng = rand::rngs::StdRng::seed_from_u64(sensors.seed);
    let angle_noise = Normal::new(0.0, sensors.angle_noise_rad.max(0.0)).ok();
    let velocity_noise = Normal::new(0.0, sensors.velocity_noise_rad_per_s.max(0.0)).ok();
    let drives = plant.drives();
    let n = plant.model().gear_ratio();
    let mut history: std::collections::VecDeque<Measurement<f64, M>> = std::collections::VecDeque::new();
    let mut trace = Vec::with_capacity(ticks);
    let mut summary = Summary {
        max_link_error_rad: vec![0.0; M],
        rms_link_error_rad: vec![0.0; M],
        final_link_error_rad: vec![0.0; M],
        max_torque_nm: vec![0.0; M],
        saturation_time_s: vec![0.0; M],
        first_fault: None,
        injected_faults: None,
    };
    let mut h_guess = 0.0;
    let mut first_fault_tick = None;
    for k in 0..ticks {
        let t = k as f64 * period;
        let r = trajectory.sample(t);
        let mut noise = |d: &Option<Normal<f64>>, scale: f64| d.as_ref().map_or(0.0, |d| d.sample(&mut rng) * scale);
        // The sensors in f64 (converted to the controller's scalar once, after any injected fault).
        let mut measured = Measurement::<f64, M>::default();
        for i in 0..M {
            let (ql, qm, vl, vm) = (x[i], x[M + i], x[2 * M + i], x[3 * M + i]);
            let (cl, cm) = if sensors.quantize {
                (drives[i].link_encoder_counts_per_rev, drives[i].motor_encoder_counts_per_rev)
            } else {
                (None, None)
            };
            measured.link_angle_rad[i] = quantize(ql + noise(&angle_noise, 1.0), cl);
            measured.motor_angle_rad[i] = quantize(qm + noise(&angle_noise, 1.0), cm);
            measured.link_velocity_rad_per_s[i] = vl + noise(&velocity_noise, 1.0 / n[i]);
            if !sensors.link_sensors {
                measured.link_angle_rad[i] = f64::NAN;
                measured.link_velocity_rad_per_s[i] = f64::NAN;
            }
            measured.motor_velocity_rad_per_s[i] = vm + noise(&velocity_noise, 1.0);
        }
        history.push_back(measured);
        let delayed =
            if history.len() > sensors.delay_samples { history.pop_front() } else { history.front().copied() };
        let sensed = delayed.unwrap_or(measured);
        let (sensed, age) = match faults.as_mut() {
            Some(injector) => injector.sense(k, &sensed),
            None => (sensed, InputAge::FRESH),
        };
        let m = Measurement {
            link_angle_rad: sensed.link_angle_rad.map(C::Scalar::from_f64),
            link_velocity_rad_per_s: sensed.link_velocity_rad_per_s.map(C::Scalar::from_f64),
            motor_angle_rad: sensed.motor_angle_rad.map(C::Scalar::from_f64),
            motor_velocity_rad_per_s: sensed.motor_velocity_rad_per_s.map(C::Scalar::from_f64),
        };
        let reference = Reference {
            link_angle_rad: r.angle_rad.map(C::Scalar::from_f64),
            link_velocity_rad_per_s: r.velocity_rad_per_s.map(C::Scalar::from_f64),
        };
        let out = if faults.is_some() {
            controller.step_with_age(&m, &reference, &age)
        } else {
            controller.step(&m, &reference)
        };
        let out = out.map_err(|error| RunError::Controller { time_s: t, error })?;
        observe(&m, &reference, &out);
        let u: [f64; M] = out.torque_nm.map(|v| v.to_f64());
        let (u, clamped) = match faults.as_mut() {
            Some(injector) => injector.actuate(u),
            None => (u, 0),
        };
        // Every way the torque left the law counts as saturation for the run's figures and
        // the certificate's hypotheses (the slew limit is never on without supervision).
        let saturated = out.saturated.0 | out.rate_limited.0 | clamped;
        for i in 0..M {
            let e = (x[i] - r.angle_rad[i]).abs();
            summary.max_link_error_rad[i] = summary.max_link_error_rad[i].max(e);
            summary.rms_link_error_rad[i] += e * e;
            summary.final_link_error_rad[i] = e;
            summary.max_torque_nm[i] = summary.max_torque_nm[i].max(u[i].abs());
            if fw_core::JointMask(saturated).contains(i) {
                summary.saturation_time_s[i] += period;
            }
        }
        if let (None, Some(f)) = (summary.first_fault, out.fault) {
            summary.first_fault = Some((t, f.code as u8, f.joint));
            first_fault_tick = Some(k);
        }
        trace.push(TraceRow {
            time_s: t,
            link_angle_desired_rad: r.angle_rad,
            link_velocity_desired_rad_per_s: r.velocity_rad_per_s,
            link_acceleration_desired_rad_per_s2: r.acceleration_rad_per_s2,
            link_angle_rad: core::array::from_fn(|i| x[i]),
            link_velocity_rad_per_s: core::array::from_fn(|i| x[2 * M + i]),
            motor_velocity_rad_per_s: core::array::from_fn(|i| x[3 * M + i]),
            motor_angle_rad: core::array::from_fn(|i| x[M + i]),
            motor_angle_desired_rad: out.motor_angle_desired_rad.map(|v| v.to_f64()),
            torque_nm: u,
            feedforward_torque_nm: out.feedforward_torque_nm.map(|v| v.to_f64()),
            saturated,
            fault_code: out.fault.map_or(0, |f| f.code as u8),
        });
        let held = Held { plant, torque_nm: u };
        match timing.integrator {
            Integrator::Rk4 { substeps } => {
                let h = period / substeps.max(1) as f64;
                let tick_row = *trace.last().expect("pushed above");
                for s in 0..substeps.max(1) {
                    rk4_step(&held, t + s as f64 * h, &mut x, h);
                    let Some(substep) = substep.as_mut() else { continue };
                    let ts = t + (s + 1) as f64 * h;
                    let r = trajectory.sample(ts);
                    substep(TraceRow {
                        time_s: ts,
                        link_angle_desired_rad: r.angle_rad,
                        link_velocity_desired_rad_per_s: r.velocity_rad_per_s,
                        link_acceleration_desired_rad_per_s2: r.acceleration_rad_per_s2,
                        link_angle_rad: core::array::from_fn(|i| x[i]),
                        link_velocity_rad_per_s: core::array::from_fn(|i| x[2 * M + i]),
                        motor_velocity_rad_per_s: core::array::from_fn(|i| x[3 * M + i]),
                        motor_angle_rad: core::array::from_fn(|i| x[M + i]),
                        ..tick_row
                    });
                }
            }
            Integrator::Dopri54 { rtol, atol } => {
                let dp = Dopri54 { rtol, atol, max_step_s: period, min_step_s: period * 1e-9 };
                let stats = dp.integrate(&held, t, t + period, &mut x, h_guess).map_err(RunError::Integrator)?;
                h_guess = stats.last_step_s;
            }
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(RunError::Diverged { time_s: t + period });
        }
        if k % 256 == 0 {
            progress(k as f64 / ticks.max(1) as f64);
        }
    }
    for v in &mut summary.rms_link_error_rad {
        *v = (*v / ticks.max(1) as f64).sqrt();
    }
    summary.injected_faults =
        faults.map(|i| InjectionSummary { first_fault_tick, sample_period_s: period, ..i.summary().clone() });
    progress(1.0);
    Ok((trace, summary))
}
