//! Fault injection around the closed loop, in the style of smoltcp's fault-injecting device: a
//! [`FaultInjector`] sits between the sensors and the controller (and between the controller and
//! the actuator) and corrupts what passes — encoder jumps, dropped, repeated and delayed frames,
//! noise bursts, coarse quantization, NaN bursts, stuck sensors, torque saturation — while
//! [`PlantFaults`] changes the plant's parameters (link masses and inertias, spring stiffness,
//! viscous friction, unmodelled Coulomb friction) and leaves the controller's model nominal.
//!
//! Everything is deterministic from [`FaultPlan::seed`], and every injection is recorded as a
//! [`FaultEvent`] (tick, joint, kind), so a test or a Monte Carlo run can measure how many ticks
//! the controller took to flag it. docs/faults.md ("Injecting faults in host-sim") has the table.

use crate::arm::Arm;
use crate::plant::{Plant, PlantError};
use fw_core::{InputAge, Measurement, SpringSpec};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use std::collections::VecDeque;

/// Largest relative parameter error a plan may carry (±30 %).
pub const MAX_RELATIVE_ERROR: f64 = 0.3;

/// One sensor signal of a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Signal {
    /// `θ_m`, rad.
    MotorAngle,
    /// `θ̇_m`, rad/s.
    MotorVelocity,
    /// `θ_l`, rad.
    LinkAngle,
    /// `θ̇_l`, rad/s.
    LinkVelocity,
}

impl Signal {
    /// Every signal, in the order the injector visits them.
    pub const ALL: [Signal; 4] = [Signal::MotorAngle, Signal::MotorVelocity, Signal::LinkAngle, Signal::LinkVelocity];

    /// The name in scenario files and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::MotorAngle => "motor_angle",
            Self::MotorVelocity => "motor_velocity",
            Self::LinkAngle => "link_angle",
            Self::LinkVelocity => "link_velocity",
        }
    }

    /// A link-side signal.
    pub fn is_link(self) -> bool {
        matches!(self, Self::LinkAngle | Self::LinkVelocity)
    }

    fn index(self) -> usize {
        self as usize
    }

    fn get<const M: usize>(self, m: &Measurement<f64, M>, joint: usize) -> f64 {
        match self {
            Self::MotorAngle => m.motor_angle_rad[joint],
            Self::MotorVelocity => m.motor_velocity_rad_per_s[joint],
            Self::LinkAngle => m.link_angle_rad[joint],
            Self::LinkVelocity => m.link_velocity_rad_per_s[joint],
        }
    }

    fn set<const M: usize>(self, m: &mut Measurement<f64, M>, joint: usize, value: f64) {
        match self {
            Self::MotorAngle => m.motor_angle_rad[joint] = value,
            Self::MotorVelocity => m.motor_velocity_rad_per_s[joint] = value,
            Self::LinkAngle => m.link_angle_rad[joint] = value,
            Self::LinkVelocity => m.link_velocity_rad_per_s[joint] = value,
        }
    }
}

/// What a sensor fault does to the signals it covers while it is active.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorFaultKind {
    /// Adds `size` (signal units) from the start: lost counts, a slipped magnet (a finite
    /// duration is a glitch that jumps back at its end).
    EncoderJump,
    /// The frame does not arrive: the controller gets the last delivered value and the
    /// measurement's age grows by one per tick.
    Drop,
    /// The last delivered value arrives again as if it were new (no sequence counter): age 0.
    Repeat,
    /// The value sampled `size` ticks earlier arrives, stamped with its age (`size` ticks).
    Delay,
    /// Adds Gaussian noise of standard deviation `size` (signal units).
    NoiseBurst,
    /// Rounds to a multiple of `size` (signal units).
    Quantize,
    /// The value is NaN.
    NanBurst,
    /// The value stays at what it was at the start (caught only by what the release does).
    Stuck,
}

impl SensorFaultKind {
    /// The name in scenario files and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::EncoderJump => "encoder_jump",
            Self::Drop => "drop",
            Self::Repeat => "repeat",
            Self::Delay => "delay",
            Self::NoiseBurst => "noise_burst",
            Self::Quantize => "quantize",
            Self::NanBurst => "nan_burst",
            Self::Stuck => "stuck",
        }
    }

    /// Whether the kind takes a `size` (jump, noise std, quantum, extra delay in ticks).
    pub fn takes_size(self) -> bool {
        matches!(self, Self::EncoderJump | Self::Delay | Self::NoiseBurst | Self::Quantize)
    }
}

/// One scheduled sensor fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorFault {
    /// What it does.
    pub kind: SensorFaultKind,
    /// The joint (`None`: every joint).
    pub joint: Option<usize>,
    /// The signal (`None`: every signal of the joint).
    pub signal: Option<Signal>,
    /// First tick it acts on.
    pub start_tick: usize,
    /// First tick it no longer acts on (`None`: to the end of the run).
    pub end_tick: Option<usize>,
    /// Jump (signal units), noise standard deviation, quantum, or extra delay in ticks; 0 for
    /// the kinds without a size.
    pub size: f64,
}

impl SensorFault {
    fn active(&self, tick: usize) -> bool {
        tick >= self.start_tick && self.end_tick.is_none_or(|end| tick < end)
    }

    fn covers(&self, joint: usize, signal: Signal) -> bool {
        self.joint.is_none_or(|j| j == joint) && self.signal.is_none_or(|s| s == signal)
    }

    fn delay_ticks(&self) -> usize {
        if self.kind == SensorFaultKind::Delay { self.size as usize } else { 0 }
    }
}

/// The plant's parameters as they differ from the controller's model, per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantFaults<const M: usize> {
    /// Relative error of each link's mass (the plant's is `(1 + e)` times the model's).
    pub link_mass_error: [f64; M],
    /// Relative error of each link's rotational inertia about its centre of mass.
    pub link_inertia_error: [f64; M],
    /// Relative error of each spring: the plant's torque at every deflection is `(1 + e)` times
    /// the model's (slopes and harmonic-drive torque breakpoints scaled alike).
    pub stiffness_error: [f64; M],
    /// Relative error of the viscous friction, link and motor side.
    pub viscous_friction_error: [f64; M],
    /// Link-side Coulomb friction added to the plant, N·m.
    pub coulomb_friction_nm: [f64; M],
    /// Actuator saturation: the motor torque reaching the plant is clamped to `±limit`, N·m
    /// (`None`: the controller's own limit is the only one).
    pub torque_limit_nm: Option<[f64; M]>,
}

/// Which plant fault an event records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantFaultKind {
    /// [`PlantFaults::link_mass_error`].
    LinkMassError,
    /// [`PlantFaults::link_inertia_error`].
    LinkInertiaError,
    /// [`PlantFaults::stiffness_error`].
    StiffnessError,
    /// [`PlantFaults::viscous_friction_error`].
    ViscousFrictionError,
    /// [`PlantFaults::coulomb_friction_nm`].
    CoulombFriction,
    /// [`PlantFaults::torque_limit_nm`].
    TorqueLimit,
}

impl PlantFaultKind {
    /// The name (the scenario key).
    pub fn name(self) -> &'static str {
        match self {
            Self::LinkMassError => "link_mass_error",
            Self::LinkInertiaError => "link_inertia_error",
            Self::StiffnessError => "stiffness_error",
            Self::ViscousFrictionError => "viscous_friction_error",
            Self::CoulombFriction => "coulomb_friction_nm",
            Self::TorqueLimit => "torque_limit_nm",
        }
    }
}

impl<const M: usize> PlantFaults<M> {
    /// No parameter error, no added friction, no actuator limit.
    pub const NONE: Self = Self {
        link_mass_error: [0.0; M],
        link_inertia_error: [0.0; M],
        stiffness_error: [0.0; M],
        viscous_friction_error: [0.0; M],
        coulomb_friction_nm: [0.0; M],
        torque_limit_nm: None,
    };

    /// The non-zero entries, as `(kind, joint, value)`.
    pub fn entries(&self) -> Vec<(PlantFaultKind, usize, f64)> {
        let mut out = Vec::new();
        let lists = [
            (PlantFaultKind::LinkMassError, &self.link_mass_error),
            (PlantFaultKind::LinkInertiaError, &self.link_inertia_error),
            (PlantFaultKind::StiffnessError, &self.stiffness_error),
            (PlantFaultKind::ViscousFrictionError, &self.viscous_friction_error),
            (PlantFaultKind::CoulombFriction, &self.coulomb_friction_nm),
        ];
        for (kind, values) in lists {
            out.extend(values.iter().enumerate().filter(|(_, v)| **v != 0.0).map(|(i, v)| (kind, i, *v)));
        }
        if let Some(limits) = &self.torque_limit_nm {
            out.extend(limits.iter().enumerate().map(|(i, v)| (PlantFaultKind::TorqueLimit, i, *v)));
        }
        out
    }

    /// `arm` with these errors: what the plant is, while the controller keeps `arm`'s model.
    /// (The actuator limit acts in the loop, [`FaultInjector::actuate`].)
    pub fn apply(&self, arm: &Arm) -> Arm {
        let mut out = arm.clone();
        for (i, joint) in out.joints.iter_mut().enumerate().take(M) {
            let link = &mut joint.link;
            link.mass_kg *= 1.0 + self.link_mass_error[i];
            link.inertia_com_kg_m2 =
                link.inertia_com_kg_m2.map(|row| row.map(|v| v * (1.0 + self.link_inertia_error[i])));
            let d = &mut joint.drive;
            d.spring = scale_spring(d.spring, 1.0 + self.stiffness_error[i]);
            d.link_viscous_nm_s_per_rad *= 1.0 + self.viscous_friction_error[i];
            d.motor_viscous_nm_s_per_rad *= 1.0 + self.viscous_friction_error[i];
            d.link_coulomb_nm += self.coulomb_friction_nm[i];
        }
        out
    }
}

/// `spring` with its torque at every deflection times `factor`.
fn scale_spring(spring: SpringSpec, factor: f64) -> SpringSpec {
    match spring {
        SpringSpec::Linear { stiffness_link_side_nm_per_rad: k } => {
            SpringSpec::Linear { stiffness_link_side_nm_per_rad: k * factor }
        }
        SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad: k, cubic_link_side_nm_per_rad3: k3 } => {
            SpringSpec::CubicHardening {
                stiffness_link_side_nm_per_rad: k * factor,
                cubic_link_side_nm_per_rad3: k3 * factor,
            }
        }
        SpringSpec::HarmonicDrive {
            k1_link_side_nm_per_rad,
            k2_link_side_nm_per_rad,
            k3_link_side_nm_per_rad,
            t1_link_side_nm,
            t2_link_side_nm,
        } => SpringSpec::HarmonicDrive {
            k1_link_side_nm_per_rad: k1_link_side_nm_per_rad * factor,
            k2_link_side_nm_per_rad: k2_link_side_nm_per_rad * factor,
            k3_link_side_nm_per_rad: k3_link_side_nm_per_rad * factor,
            t1_link_side_nm: t1_link_side_nm * factor,
            t2_link_side_nm: t2_link_side_nm * factor,
        },
    }
}

/// Every fault of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultPlan<const M: usize> {
    /// Seed of the injector's noise (independent of the sensors' own noise stream).
    pub seed: u64,
    /// Scheduled sensor faults, applied in this order.
    pub sensor: Vec<SensorFault>,
    /// Plant parameter errors and the actuator limit.
    pub plant: PlantFaults<M>,
}

impl<const M: usize> FaultPlan<M> {
    /// Whether the plan injects anything at all (a plan with only a seed does not).
    pub fn injects_anything(&self) -> bool {
        !self.sensor.is_empty() || self.plant != PlantFaults::NONE
    }

    /// The names of what the plan injects, each once, in schedule order (sensor faults first).
    pub fn kinds(&self) -> Vec<&'static str> {
        let mut out: Vec<&'static str> = Vec::new();
        let plant = self.plant.entries();
        let names = self.sensor.iter().map(|f| f.kind.name()).chain(plant.iter().map(|e| e.0.name()));
        for name in names {
            if !out.contains(&name) {
                out.push(name);
            }
        }
        out
    }
}

/// A plan with the plant it perturbs: what a run with faults integrates.
#[derive(Clone, Debug, PartialEq)]
pub struct InjectedFaults<const M: usize> {
    /// The plan.
    pub plan: FaultPlan<M>,
    /// The plant of the nominal arm with [`FaultPlan::plant`] applied.
    pub plant: Plant<M>,
}

impl<const M: usize> InjectedFaults<M> {
    /// The plan and the plant of `nominal` with its parameter errors.
    pub fn new(plan: FaultPlan<M>, nominal: &Arm) -> Result<Self, PlantError> {
        let plant = Plant::new(&plan.plant.apply(nominal))?;
        Ok(Self { plan, plant })
    }
}

/// What was injected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InjectedKind {
    /// A sensor fault (on `signal`, or every signal of the joint).
    Sensor {
        /// What.
        kind: SensorFaultKind,
        /// Where (`None`: all four signals).
        signal: Option<Signal>,
    },
    /// A plant fault, in force from the start.
    Plant(PlantFaultKind),
}

impl InjectedKind {
    /// The kind's name (`encoder_jump`, …, `link_mass_error`, …).
    pub fn name(self) -> &'static str {
        match self {
            Self::Sensor { kind, .. } => kind.name(),
            Self::Plant(kind) => kind.name(),
        }
    }
}

/// One injection: a fault became active on a joint at a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultEvent {
    /// The first tick it acted on (0 for plant faults).
    pub tick: usize,
    /// Zero-based joint.
    pub joint: usize,
    /// What.
    pub kind: InjectedKind,
    /// The first tick it no longer acted on (`None`: to the end of the run).
    pub end_tick: Option<usize>,
    /// Its size (jump, noise std, quantum, delay ticks, relative error, N·m; 0 where none).
    pub size: f64,
}

/// What a run with faults injected, for its summary.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InjectionSummary {
    /// [`FaultPlan::seed`].
    pub seed: u64,
    /// Every injection, in the order it happened.
    pub events: Vec<FaultEvent>,
    /// Ticks the actuator limit clamped the controller's torque, per joint.
    pub clamped_ticks: Vec<usize>,
    /// The tick of the controller's first fault, if it flagged one.
    pub first_fault_tick: Option<usize>,
    /// The controller's sample period, s (tick `k` is at `k` times it).
    pub sample_period_s: f64,
}

impl InjectionSummary {
    /// Ticks from the first sensor injection to the controller's first fault (`None` if it
    /// flagged none, or none after a sensor injection).
    pub fn ticks_until_flagged(&self) -> Option<usize> {
        let fault = self.first_fault_tick?;
        self.first_sensor_tick().filter(|&t| t <= fault).map(|t| fault - t)
    }

    /// The first tick a sensor fault acted on.
    pub fn first_sensor_tick(&self) -> Option<usize> {
        self.events.iter().filter(|e| matches!(e.kind, InjectedKind::Sensor { .. })).map(|e| e.tick).min()
    }
}

/// The fault-injecting wrapper of the sensor path and the actuator: one per run.
#[derive(Debug)]
pub struct FaultInjector<const M: usize> {
    plan: FaultPlan<M>,
    /// Whether link-side signals count for the measurement's age (the controller reads them).
    link_sensors_read: bool,
    rng: StdRng,
    /// The last healthy samples, newest last (as many as the longest delay needs).
    history: VecDeque<Measurement<f64, M>>,
    /// The last measurement handed on, and each of its signals' age in ticks.
    delivered: Option<Measurement<f64, M>>,
    age: [[u32; 4]; M],
    /// Per sensor fault: the values it holds (stuck), captured at its first tick.
    held: Vec<Option<Measurement<f64, M>>>,
    summary: InjectionSummary,
}

impl<const M: usize> FaultInjector<M> {
    /// An injector for `plan`; `link_sensors_read` says whether the controller reads the link
    /// sensors (only then do their frames count for the measurement's age).
    pub fn new(plan: &FaultPlan<M>, link_sensors_read: bool) -> Self {
        let events = plan
            .plant
            .entries()
            .into_iter()
            .map(|(kind, joint, size)| FaultEvent {
                tick: 0,
                joint,
                kind: InjectedKind::Plant(kind),
                end_tick: None,
                size,
            })
            .collect();
        Self {
            plan: plan.clone(),
            link_sensors_read,
            rng: StdRng::seed_from_u64(plan.seed),
            history: VecDeque::new(),
            delivered: None,
            age: [[0; 4]; M],
            held: vec![None; plan.sensor.len()],
            summary: InjectionSummary {
                seed: plan.seed,
                events,
                clamped_ticks: vec![0; M],
                first_fault_tick: None,
                sample_period_s: 0.0,
            },
        }
    }

    /// The measurement the controller gets at `tick` for the sensors' `healthy` one, and its
    /// age (the oldest signal the controller reads). Frame faults (drop, repeat) hand on the
    /// last delivered value and skip the value faults; otherwise a delay picks an older healthy
    /// sample, then the value faults apply in the plan's order.
    pub fn sense(&mut self, tick: usize, healthy: &Measurement<f64, M>) -> (Measurement<f64, M>, InputAge) {
        let longest = self.plan.sensor.iter().map(SensorFault::delay_ticks).max().unwrap_or(0);
        self.history.push_back(*healthy);
        while self.history.len() > longest + 1 {
            self.history.pop_front();
        }
        for (f, fault) in self.plan.sensor.iter().enumerate() {
            if tick == fault.start_tick {
                let joints = fault.joint.map_or(0..M, |j| j..j + 1);
                let events = joints.map(|joint| FaultEvent {
                    tick,
                    joint,
                    kind: InjectedKind::Sensor { kind: fault.kind, signal: fault.signal },
                    end_tick: fault.end_tick,
                    size: fault.size,
                });
                self.summary.events.extend(events);
                self.held[f] = None;
            }
        }
        let mut out = *healthy;
        for joint in 0..M {
            for signal in Signal::ALL {
                let (value, age) = self.signal(tick, joint, signal);
                signal.set(&mut out, joint, value);
                self.age[joint][signal.index()] = age;
            }
        }
        for (f, fault) in self.plan.sensor.iter().enumerate() {
            if fault.kind == SensorFaultKind::Stuck && fault.active(tick) && self.held[f].is_none() {
                self.held[f] = Some(out);
            }
        }
        self.delivered = Some(out);
        let read = |s: Signal| self.link_sensors_read || !s.is_link();
        let age = (0..M).flat_map(|j| Signal::ALL.into_iter().filter(|s| read(*s)).map(move |s| (j, s)));
        let measurement_ticks = age.map(|(j, s)| self.age[j][s.index()]).max().unwrap_or(0);
        (out, InputAge { measurement_ticks, reference_ticks: 0 })
    }

    /// One signal at `tick`: its value and age.
    fn signal(&mut self, tick: usize, joint: usize, signal: Signal) -> (f64, u32) {
        let active = |f: &SensorFault| f.active(tick) && f.covers(joint, signal);
        let previous = self.delivered.map(|d| signal.get(&d, joint));
        let previous_age = self.age[joint][signal.index()];
        let frame = self.plan.sensor.iter().filter(|f| active(f)).find_map(|f| match f.kind {
            SensorFaultKind::Drop => Some(previous_age.saturating_add(1)),
            SensorFaultKind::Repeat => Some(0),
            _ => None,
        });
        if let (Some(age), Some(previous)) = (frame, previous) {
            return (previous, age);
        }
        let delay = self.plan.sensor.iter().filter(|f| active(f)).map(SensorFault::delay_ticks).max().unwrap_or(0);
        let delay = delay.min(self.history.len() - 1);
        let mut value = signal.get(&self.history[self.history.len() - 1 - delay], joint);
        for (f, fault) in self.plan.sensor.iter().enumerate() {
            if !active(fault) {
                continue;
            }
            value = match fault.kind {
                SensorFaultKind::EncoderJump => value + fault.size,
                SensorFaultKind::NoiseBurst => {
                    Normal::new(0.0, fault.size).map_or(value, |n| value + n.sample(&mut self.rng))
                }
                SensorFaultKind::Quantize => (value / fault.size).round() * fault.size,
                SensorFaultKind::NanBurst => f64::NAN,
                SensorFaultKind::Stuck => self.held[f].map_or(value, |h| signal.get(&h, joint)),
                SensorFaultKind::Drop | SensorFaultKind::Repeat | SensorFaultKind::Delay => value,
            };
        }
        (value, u32::try_from(delay).unwrap_or(u32::MAX))
    }

    /// The torque the actuator delivers for the controller's `torque_nm`, and the joints the
    /// plan's actuator limit clamped.
    pub fn actuate(&mut self, torque_nm: [f64; M]) -> ([f64; M], u8) {
        let Some(limit) = self.plan.plant.torque_limit_nm else { return (torque_nm, 0) };
        let mut mask = 0u8;
        let out = core::array::from_fn(|i| {
            let u = torque_nm[i].clamp(-limit[i], limit[i]);
            if u != torque_nm[i] {
                mask |= 1 << i;
                self.summary.clamped_ticks[i] += 1;
            }
            u
        });
        (out, mask)
    }

    /// What was injected so far.
    pub fn summary(&self) -> &InjectionSummary {
        &self.summary
    }

    /// What was injected.
    pub fn into_summary(self) -> InjectionSummary {
        self.summary
    }
}
