//! Optional supervision of a tick's inputs beyond their ranges — encoder jumps, stale data (a
//! watchdog), spring deflection, motor over-speed — and the optional torque slew limit.
//!
//! Everything here is off by default ([`Supervision::OFF`]): the step then does exactly what it
//! did without it. The clock stays outside the core: the watchdog reads the ages the caller
//! hands in with each tick ([`InputAge`]), in ticks, and the slew limit turns N·m/s into N·m per
//! tick with the configured sample period. docs/faults.md is the table of every fault.

use crate::error::{ConfigError, Fault, FaultCode, Field};
use crate::scalar::Real;
use crate::validate::{coefficient, positive};

/// Optional fault monitors and the torque slew limit, as the user writes them (SI, `f64`).
/// `None` disables a monitor; [`Supervision::OFF`] (the [`Default`]) disables all of them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Supervision<const M: usize> {
    /// Largest valid `|θ_m(k) − θ_m(k−1)|` per joint, rad: beyond it
    /// [`FaultCode::MotorEncoderJump`]. Compared with the previous tick's sample (none right
    /// after start-up or [`crate::Controller::reset`]).
    pub max_motor_step_rad: Option<[f64; M]>,
    /// Largest valid `|θ_l(k) − θ_l(k−1)|` per joint, rad: beyond it
    /// [`FaultCode::LinkEncoderJump`]. Needs a controller that reads the link sensors (FF8).
    pub max_link_step_rad: Option<[f64; M]>,
    /// The drive's rated link-side deflection `φ_max` (catalog data, link side), rad: beyond
    /// `|N θ_l − θ_m| > N φ_max` (motor side, the code's `δ`) [`FaultCode::SpringDeflectionExceeded`].
    /// Needs a controller that reads the link sensors (FF8).
    pub max_link_side_deflection_rad: Option<[f64; M]>,
    /// Motor over-speed limit on `|θ̇_m|`, rad/s: beyond it [`FaultCode::MotorOverspeed`]. (The
    /// motor velocity limit of [`crate::Limits`] is the sensor's valid range; this is the
    /// mechanical protection, normally tighter.)
    pub max_motor_speed_rad_per_s: Option<[f64; M]>,
    /// Largest measurement age, ticks: an older measurement is [`FaultCode::MeasurementStale`].
    pub max_measurement_age_ticks: Option<u32>,
    /// Largest reference (or external feedforward) age, ticks: older is
    /// [`FaultCode::ReferenceStale`].
    pub max_reference_age_ticks: Option<u32>,
    /// Slew limit of the commanded torque, N·m/s per joint: the tracking output moves by at
    /// most `rate · sample_period_s` per tick (reported in [`crate::Output::rate_limited`]).
    pub torque_rate_limit_nm_per_s: Option<[f64; M]>,
}

impl<const M: usize> Supervision<M> {
    /// Every monitor off.
    pub const OFF: Self = Self {
        max_motor_step_rad: None,
        max_link_step_rad: None,
        max_link_side_deflection_rad: None,
        max_motor_speed_rad_per_s: None,
        max_measurement_age_ticks: None,
        max_reference_age_ticks: None,
        torque_rate_limit_nm_per_s: None,
    };
}

impl<const M: usize> Default for Supervision<M> {
    fn default() -> Self {
        Self::OFF
    }
}

/// How old a tick's inputs are, in ticks (0: sampled or received for this tick). The caller
/// derives it from its own sequence counters or timestamps — e.g. the number of ticks since the
/// last reference frame with a new sequence number arrived; the core never reads a clock.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct InputAge {
    /// Ticks since the measurement was sampled.
    pub measurement_ticks: u32,
    /// Ticks since the reference (or the external feedforward frame) was received.
    pub reference_ticks: u32,
}

impl InputAge {
    /// Both inputs fresh this tick (what [`crate::Controller::step`] assumes).
    pub const FRESH: Self = Self { measurement_ticks: 0, reference_ticks: 0 };
}

/// [`Supervision`] validated and converted to the controller's scalar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Monitors<S, const M: usize> {
    /// Whether any input monitor (everything but the slew limit) is on: the step's one branch
    /// when supervision is off.
    pub(crate) any_input: bool,
    /// Whether the slew limit or a step monitor (which remembers the last sample) is on: the
    /// tracking output's one branch when supervision is off.
    pub(crate) any_output: bool,
    pub(crate) motor_step: Option<[S; M]>,
    pub(crate) link_step: Option<[S; M]>,
    /// Motor-side `N φ_max`.
    pub(crate) deflection: Option<[S; M]>,
    pub(crate) motor_speed: Option<[S; M]>,
    pub(crate) measurement_age: Option<u32>,
    pub(crate) reference_age: Option<u32>,
    /// Torque change per tick, `rate · T`, N·m.
    pub(crate) torque_step: Option<[S; M]>,
}

fn per_joint<S: Real, const M: usize>(
    values: &Option<[f64; M]>,
    field: Field,
    scale: impl Fn(usize, f64) -> f64,
) -> Result<Option<[S; M]>, ConfigError> {
    let Some(values) = values else { return Ok(None) };
    let mut out = [S::ZERO; M];
    for i in 0..M {
        positive(values[i], field, i)?;
        let scaled = scale(i, values[i]);
        coefficient::<S>(scaled, field, i)?;
        out[i] = S::from_f64(scaled);
    }
    Ok(Some(out))
}

impl<const M: usize> Supervision<M> {
    /// Each set limit is finite, positive, fits `S` and resolves in it (after scaling: the
    /// deflection by `N`, the slew rate by the period); the link-side monitors need a controller
    /// that reads the link sensors.
    pub(crate) fn validate<S: Real>(
        &self,
        gear_ratio: &[f64; M],
        sample_period_s: f64,
        reads_link_sensors: bool,
    ) -> Result<Monitors<S, M>, ConfigError> {
        if !reads_link_sensors {
            if self.max_link_step_rad.is_some() {
                return Err(ConfigError::LinkSensorsNotRead { field: Field::MaxLinkStep });
            }
            if self.max_link_side_deflection_rad.is_some() {
                return Err(ConfigError::LinkSensorsNotRead { field: Field::MaxLinkSideDeflection });
            }
        }
        let m = Monitors {
            any_input: false,
            any_output: false,
            motor_step: per_joint(&self.max_motor_step_rad, Field::MaxMotorStep, |_, v| v)?,
            link_step: per_joint(&self.max_link_step_rad, Field::MaxLinkStep, |_, v| v)?,
            deflection: per_joint(&self.max_link_side_deflection_rad, Field::MaxLinkSideDeflection, |i, v| {
                v * gear_ratio[i]
            })?,
            motor_speed: per_joint(&self.max_motor_speed_rad_per_s, Field::MaxMotorSpeed, |_, v| v)?,
            measurement_age: self.max_measurement_age_ticks,
            reference_age: self.max_reference_age_ticks,
            torque_step: per_joint(&self.torque_rate_limit_nm_per_s, Field::TorqueRateLimit, |_, v| {
                v * sample_period_s
            })?,
        };
        let any_input = m.motor_step.is_some()
            || m.link_step.is_some()
            || m.deflection.is_some()
            || m.motor_speed.is_some()
            || m.measurement_age.is_some()
            || m.reference_age.is_some();
        let any_output = m.torque_step.is_some() || m.motor_step.is_some() || m.link_step.is_some();
        Ok(Monitors { any_input, any_output, ..m })
    }
}

/// The first joint where `|a_i − b_i| > limit_i`.
fn first_beyond<S: Real, const M: usize>(a: &[S; M], b: &[S; M], limit: &[S; M], code: FaultCode) -> Result<(), Fault> {
    for i in 0..M {
        // Inputs are finite and in range here; a saturated difference still compares above.
        if (a[i] - b[i]).abs() > limit[i] {
            return Err(Fault { code, joint: i as u8 });
        }
    }
    Ok(())
}

impl<S: Real, const M: usize> Monitors<S, M> {
    /// The watchdog: ages beyond their limits (checked before the values, which a stale input
    /// makes meaningless). `reference` is false for a tick whose reference is not checked.
    pub(crate) fn check_age(&self, age: &InputAge) -> Result<(), Fault> {
        if let Some(max) = self.measurement_age
            && age.measurement_ticks > max
        {
            return Err(Fault { code: FaultCode::MeasurementStale, joint: 0 });
        }
        if let Some(max) = self.reference_age
            && age.reference_ticks > max
        {
            return Err(Fault { code: FaultCode::ReferenceStale, joint: 0 });
        }
        Ok(())
    }

    /// The mechanical and glitch monitors on a measurement whose values passed their range
    /// checks: encoder steps against the previous samples (where there are), deflection, over-speed. The
    /// link-side ones only where `link` (the tick read the link sensors).
    pub(crate) fn check_measurement(
        &self,
        motor_angle: &[S; M],
        motor_velocity: &[S; M],
        link_angle: &[S; M],
        (previous_motor, previous_link): (Option<&[S; M]>, Option<&[S; M]>),
        gear_ratio: &[S; M],
        link: bool,
    ) -> Result<(), Fault> {
        if let (Some(limit), Some(previous)) = (&self.motor_step, previous_motor) {
            first_beyond(motor_angle, previous, limit, FaultCode::MotorEncoderJump)?;
        }
        if link && let (Some(limit), Some(previous)) = (&self.link_step, previous_link) {
            first_beyond(link_angle, previous, limit, FaultCode::LinkEncoderJump)?;
        }
        if link && let Some(limit) = &self.deflection {
            let link_motor_side: [S; M] = core::array::from_fn(|i| gear_ratio[i] * link_angle[i]);
            first_beyond(&link_motor_side, motor_angle, limit, FaultCode::SpringDeflectionExceeded)?;
        }
        if let Some(limit) = &self.motor_speed {
            first_beyond(motor_velocity, &[S::ZERO; M], limit, FaultCode::MotorOverspeed)?;
        }
        Ok(())
    }
}

/// Move `u` at most `step` away from `previous`: `(value, whether it was limited)`.
#[inline(always)]
pub(crate) fn slew<S: Real>(u: S, previous: S, step: S) -> (S, bool) {
    let (delta, limited) = (u - previous).clamp_symmetric(step);
    if limited { (previous + delta, true) } else { (u, false) }
}
