//! The `[supervision]` and `[faults]` sections of a scenario: fw-core's optional monitors
//! (`fw_core::Supervision`) and the faults host-sim injects around the loop
//! (`plant::faults`), both checked at the edge against the arm and the run.
//!
//! ```toml
//! [supervision]                        # every key optional, off if absent
//! max_motor_step_rad = [0.05, 0.05]
//! max_measurement_age_ticks = 3
//! [faults]
//! seed = 7
//! [[faults.sensor]]
//! kind = "encoder_jump"                # encoder_jump | drop | repeat | delay | noise_burst | quantize | nan_burst | stuck
//! joint = "joint1"                     # absent: every joint
//! signal = "motor_angle"               # motor_angle | motor_velocity | link_angle | link_velocity; absent: all four
//! start_s = 0.5
//! duration_s = 0.01                    # absent: to the end of the run; 0: one tick
//! size = 0.2                           # jump | noise std | quantum (signal units) | extra delay (ticks)
//! [faults.plant]
//! link_mass_error = 0.3                # relative, every link, or one per joint
//! coulomb_friction_nm = [0.5, 0.2]
//! torque_limit_nm = [2.0, 1.0]
//! ```
//!
//! Nothing here is imported through `scenario`'s facade: the caller hands in what the checks
//! need ([`RunFacts`]).

use super::error::FieldError;
use fw_core::{ConfigError, Field, Supervision};
use plant::faults::{FaultPlan, MAX_RELATIVE_ERROR, PlantFaults, SensorFault, SensorFaultKind, Signal};
use serde::Deserialize;

/// `[supervision]`: fw-core's optional monitors and the torque slew limit
/// (`fw_core::Supervision`, docs/faults.md). Per-joint lists have one entry per joint.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SupervisionSection {
    /// Largest `|θ_m(k) − θ_m(k−1)|`, rad (code 11 beyond).
    pub max_motor_step_rad: Option<Vec<f64>>,
    /// Largest `|θ_l(k) − θ_l(k−1)|`, rad (code 12; FF8 only).
    pub max_link_step_rad: Option<Vec<f64>>,
    /// Rated link-side spring twist, rad (code 51; FF8 only).
    pub max_link_side_deflection_rad: Option<Vec<f64>>,
    /// Motor over-speed limit, rad/s (code 52).
    pub max_motor_speed_rad_per_s: Option<Vec<f64>>,
    /// Largest measurement age, ticks (code 41).
    pub max_measurement_age_ticks: Option<u32>,
    /// Largest reference age, ticks (code 42).
    pub max_reference_age_ticks: Option<u32>,
    /// Torque slew limit, N·m/s.
    pub torque_rate_limit_nm_per_s: Option<Vec<f64>>,
}

/// `[faults]`: what to inject, deterministic from `seed`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FaultsSection {
    /// Seed of the injected noise (default 1).
    #[serde(default = "one")]
    pub seed: u64,
    /// `[[faults.sensor]]`, applied in the file's order.
    #[serde(default)]
    pub sensor: Vec<SensorFaultEntry>,
    /// `[faults.plant]`.
    #[serde(default)]
    pub plant: PlantFaultSection,
}

fn one() -> u64 {
    1
}

/// One `[[faults.sensor]]` entry.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SensorFaultEntry {
    /// What the fault does.
    pub kind: SensorFaultKind,
    /// A joint name of the arm (absent: every joint).
    pub joint: Option<String>,
    /// The signal (absent: all four of the joint).
    pub signal: Option<Signal>,
    /// When it starts, s.
    pub start_s: f64,
    /// How long it lasts, s (absent: to the end of the run; 0: one tick).
    pub duration_s: Option<f64>,
    /// Jump, noise standard deviation or quantum (signal units), extra delay (ticks); only for
    /// the kinds that take one.
    pub size: Option<f64>,
}

/// A value for every joint, or one per joint.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum PerJoint {
    /// The same for every joint.
    All(f64),
    /// One per joint.
    Each(Vec<f64>),
}

/// `[faults.plant]`: the plant's parameters off the controller's model, and the actuator.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlantFaultSection {
    /// Relative link mass error, `|e| ≤ 0.3`.
    pub link_mass_error: Option<PerJoint>,
    /// Relative link inertia error (about the centre of mass), `|e| ≤ 0.3`.
    pub link_inertia_error: Option<PerJoint>,
    /// Relative spring stiffness error, `|e| ≤ 0.3`.
    pub stiffness_error: Option<PerJoint>,
    /// Relative viscous friction error (link and motor side), `|e| ≤ 0.3`.
    pub viscous_friction_error: Option<PerJoint>,
    /// Unmodelled link-side Coulomb friction, N·m (≥ 0).
    pub coulomb_friction_nm: Option<PerJoint>,
    /// Actuator saturation on the motor torque, N·m (> 0).
    pub torque_limit_nm: Option<PerJoint>,
}

/// What the checks need to know about the arm, the controller and the run.
#[derive(Clone, Copy, Debug)]
pub struct RunFacts<'a> {
    /// The arm's name.
    pub arm: &'a str,
    /// Its joint names, in order.
    pub joint_names: &'a [String],
    /// The controller's name (`controller.kind`).
    pub controller: &'static str,
    /// Whether the controller is fw-core's (runs the supervision).
    pub supervised: bool,
    /// Whether it reads the link sensors (FF8).
    pub reads_link_sensors: bool,
    /// `sensors.link_sensors`.
    pub link_sensors: bool,
    /// The run's length, s, and its ticks.
    pub duration_s: f64,
    /// Ticks of the run.
    pub ticks: usize,
    /// Controller sample period, s.
    pub sample_period_s: f64,
    /// The longest delay accepted, ticks.
    pub max_delay_ticks: usize,
}

fn range(field: &str, value: impl std::fmt::Display, need: &str) -> FieldError {
    FieldError::Range { field: field.to_string(), value: value.to_string(), need: need.to_string() }
}

impl RunFacts<'_> {
    fn per_joint<const M: usize>(&self, field: &str, values: &[f64]) -> Result<[f64; M], FieldError> {
        if values.len() != M {
            return Err(FieldError::PerJoint {
                field: field.to_string(),
                len: values.len(),
                arm: self.arm.to_string(),
                joints: M,
            });
        }
        Ok(core::array::from_fn(|i| values[i]))
    }

    /// `values` per joint, each passing `ok` (else a range error saying `need`, naming the
    /// entry of a list).
    fn checked<const M: usize>(
        &self,
        field: &str,
        values: &PerJoint,
        ok: impl Fn(f64) -> bool,
        need: &str,
    ) -> Result<[f64; M], FieldError> {
        match values {
            PerJoint::All(v) if ok(*v) => Ok([*v; M]),
            PerJoint::All(v) => Err(range(field, v, need)),
            PerJoint::Each(list) => {
                let values = self.per_joint::<M>(field, list)?;
                match values.iter().position(|v| !ok(*v)) {
                    Some(i) => Err(range(&format!("{field}[{i}]"), values[i], need)),
                    None => Ok(values),
                }
            }
        }
    }
}

impl SupervisionSection {
    /// fw-core's `Supervision` for an `M`-joint arm: lists of `M` finite, positive limits; the
    /// link-side monitors only for a controller that reads the link sensors (fw-core's
    /// `ConfigError::LinkSensorsNotRead`, here with the field); only fw-core's controllers run it.
    pub fn supervision<const M: usize>(&self, facts: &RunFacts<'_>) -> Result<Supervision<M>, FieldError> {
        if !facts.supervised && *self != Self::default() {
            return Err(FieldError::NotSupervised { controller: facts.controller });
        }
        let link_monitors = [
            ("supervision.max_link_step_rad", self.max_link_step_rad.is_some(), Field::MaxLinkStep),
            (
                "supervision.max_link_side_deflection_rad",
                self.max_link_side_deflection_rad.is_some(),
                Field::MaxLinkSideDeflection,
            ),
        ];
        for (name, set, field) in link_monitors {
            if set && !facts.reads_link_sensors {
                return Err(FieldError::LinkMonitor {
                    field: name.to_string(),
                    controller: facts.controller,
                    error: ConfigError::LinkSensorsNotRead { field },
                });
            }
        }
        let limits = |field: &str, values: &Option<Vec<f64>>| -> Result<Option<[f64; M]>, FieldError> {
            let Some(values) = values else { return Ok(None) };
            let each = PerJoint::Each(values.clone());
            facts.checked::<M>(field, &each, |v| v.is_finite() && v > 0.0, "finite and > 0").map(Some)
        };
        Ok(Supervision {
            max_motor_step_rad: limits("supervision.max_motor_step_rad", &self.max_motor_step_rad)?,
            max_link_step_rad: limits("supervision.max_link_step_rad", &self.max_link_step_rad)?,
            max_link_side_deflection_rad: limits(
                "supervision.max_link_side_deflection_rad",
                &self.max_link_side_deflection_rad,
            )?,
            max_motor_speed_rad_per_s: limits(
                "supervision.max_motor_speed_rad_per_s",
                &self.max_motor_speed_rad_per_s,
            )?,
            max_measurement_age_ticks: self.max_measurement_age_ticks,
            max_reference_age_ticks: self.max_reference_age_ticks,
            torque_rate_limit_nm_per_s: limits(
                "supervision.torque_rate_limit_nm_per_s",
                &self.torque_rate_limit_nm_per_s,
            )?,
        })
    }
}

impl FaultsSection {
    /// The injector's plan for an `M`-joint arm: joint names resolved, times in ticks, every
    /// size and error in range, each problem naming its field.
    pub fn plan<const M: usize>(&self, facts: &RunFacts<'_>) -> Result<FaultPlan<M>, FieldError> {
        let sensor = self.sensor.iter().enumerate().map(|(k, e)| e.fault(k, facts)).collect::<Result<_, _>>()?;
        Ok(FaultPlan { seed: self.seed, sensor, plant: self.plant.faults::<M>(facts)? })
    }
}

impl SensorFaultEntry {
    fn fault(&self, k: usize, facts: &RunFacts<'_>) -> Result<SensorFault, FieldError> {
        let field = |key: &str| format!("faults.sensor[{k}].{key}");
        let joint = match &self.joint {
            None => None,
            Some(name) => {
                Some(facts.joint_names.iter().position(|j| j == name).ok_or_else(|| FieldError::UnknownJoint {
                    field: field("joint"),
                    name: name.clone(),
                    known: format!("'{}': {}", facts.arm, facts.joint_names.join(", ")),
                })?)
            }
        };
        if let Some(signal) = self.signal.filter(|s| s.is_link() && !facts.link_sensors) {
            return Err(FieldError::NoLinkSensors { field: field("signal"), signal: signal.name() });
        }
        let period = facts.sample_period_s;
        if !(self.start_s.is_finite() && self.start_s >= 0.0) {
            return Err(range(&field("start_s"), self.start_s, "finite and >= 0"));
        }
        let start_tick = (self.start_s / period).round() as usize;
        if start_tick >= facts.ticks {
            let need = format!("< the run's {} s ({} ticks)", facts.duration_s, facts.ticks);
            return Err(range(&field("start_s"), self.start_s, &need));
        }
        let end_tick = match self.duration_s {
            None => None,
            Some(d) if d.is_finite() && d >= 0.0 => {
                Some(start_tick.saturating_add(((d / period).round() as usize).max(1)))
            }
            Some(d) => return Err(range(&field("duration_s"), d, "finite and >= 0")),
        };
        let kind = self.kind.name();
        let size = match (self.kind.takes_size(), self.size) {
            (false, None) => 0.0,
            (false, Some(v)) => return Err(range(&field("size"), v, &format!("no size: {kind} takes none"))),
            (true, None) => return Err(range(&field("size"), "absent", &format!("a size for {kind}"))),
            (true, Some(v)) => {
                let (ok, need) = match self.kind {
                    SensorFaultKind::EncoderJump => {
                        (v.is_finite() && v != 0.0, "finite and != 0 (signal units)".into())
                    }
                    SensorFaultKind::Delay => (
                        v.fract() == 0.0 && v >= 1.0 && v <= facts.max_delay_ticks as f64,
                        format!("a whole number of ticks, 1 to {}", facts.max_delay_ticks),
                    ),
                    _ => (v.is_finite() && v > 0.0, "finite and > 0 (signal units)".into()),
                };
                if !ok {
                    return Err(range(&field("size"), v, &need));
                }
                v
            }
        };
        Ok(SensorFault { kind: self.kind, joint, signal: self.signal, start_tick, end_tick, size })
    }
}

impl PlantFaultSection {
    fn faults<const M: usize>(&self, facts: &RunFacts<'_>) -> Result<PlantFaults<M>, FieldError> {
        let relative = |key: &str, v: &Option<PerJoint>| -> Result<[f64; M], FieldError> {
            let Some(v) = v else { return Ok([0.0; M]) };
            let need = format!("finite, |error| <= {MAX_RELATIVE_ERROR} (relative: ±30 %)");
            facts.checked::<M>(
                &format!("faults.plant.{key}"),
                v,
                |e| e.is_finite() && e.abs() <= MAX_RELATIVE_ERROR,
                &need,
            )
        };
        let coulomb = match &self.coulomb_friction_nm {
            None => [0.0; M],
            Some(v) => facts.checked::<M>(
                "faults.plant.coulomb_friction_nm",
                v,
                |c| c.is_finite() && c >= 0.0,
                "finite and >= 0 N·m",
            )?,
        };
        let torque_limit_nm = match &self.torque_limit_nm {
            None => None,
            Some(v) => Some(facts.checked::<M>(
                "faults.plant.torque_limit_nm",
                v,
                |c| c.is_finite() && c > 0.0,
                "finite and > 0 N·m",
            )?),
        };
        Ok(PlantFaults {
            link_mass_error: relative("link_mass_error", &self.link_mass_error)?,
            link_inertia_error: relative("link_inertia_error", &self.link_inertia_error)?,
            stiffness_error: relative("stiffness_error", &self.stiffness_error)?,
            viscous_friction_error: relative("viscous_friction_error", &self.viscous_friction_error)?,
            coulomb_friction_nm: coulomb,
            torque_limit_nm,
        })
    }
}
