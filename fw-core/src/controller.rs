//! The per-tick controller:
//! `u = sat( u_ff − K_p (θ_m − θ_md) − C_v(θ̇_m − θ̇_md) )` — feedforward (Section 5) plus the
//! strictly passive motor-state feedback of (6.1)–(6.8) — and [`Config::validate`], which
//! builds it.

use crate::config::{Assumption81, Config, Limits, ValidationReport};
use crate::error::{ConfigError, Fault, FaultCode, Field, PdBlock};
use crate::feedback::{DiscreteFilter, VelocityFilter};
use crate::feedforward::{self, Feedforward, FeedforwardOutput, FeedforwardSpec};
use crate::linalg;
use crate::model::ArmModel;
use crate::scalar::{Real, SIN_COS_F32_ACCURATE_RANGE_RAD};
use crate::supervision::{self, InputAge, Monitors};
use crate::validate::{coefficient, fits, non_negative, positive};

/// Sensor readings of one tick. Link-side fields are read only by FF8.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement<S, const M: usize> {
    /// `θ_l`, rad (link side of the spring).
    pub link_angle_rad: [S; M],
    /// `θ̇_l`, rad/s.
    pub link_velocity_rad_per_s: [S; M],
    /// `θ_m`, rad (motor side, relative to the stator).
    pub motor_angle_rad: [S; M],
    /// `θ̇_m`, rad/s.
    pub motor_velocity_rad_per_s: [S; M],
}

/// The desired link trajectory sampled at this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference<S, const M: usize> {
    /// `θ_ld`, rad.
    pub link_angle_rad: [S; M],
    /// `θ̇_ld`, rad/s.
    pub link_velocity_rad_per_s: [S; M],
}

impl<S: Real, const M: usize> Default for Measurement<S, M> {
    fn default() -> Self {
        let z = [S::ZERO; M];
        Self { link_angle_rad: z, link_velocity_rad_per_s: z, motor_angle_rad: z, motor_velocity_rad_per_s: z }
    }
}

impl<S: Real, const M: usize> Default for Reference<S, M> {
    fn default() -> Self {
        Self { link_angle_rad: [S::ZERO; M], link_velocity_rad_per_s: [S::ZERO; M] }
    }
}

/// A set of joints, bit `i` = joint `i`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct JointMask(pub u8);

impl JointMask {
    /// Whether joint `i` is in the set.
    pub fn contains(self, joint: usize) -> bool {
        joint < 8 && self.0 & (1 << joint) != 0
    }
    /// Whether the set is non-empty.
    pub fn any(self) -> bool {
        self.0 != 0
    }
}

/// Everything a host needs to log and certify a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<S, const M: usize> {
    /// Commanded motor torque `u` after saturation, N·m — hand this to the current loop.
    pub torque_nm: [S; M],
    /// Feedforward torque `u_ff`, N·m (zero while faulted).
    pub feedforward_torque_nm: [S; M],
    /// Desired motor angle `θ_md`, rad (zero while faulted).
    pub motor_angle_desired_rad: [S; M],
    /// Desired motor velocity `θ̇_md`, rad/s (zero while faulted).
    pub motor_velocity_desired_rad_per_s: [S; M],
    /// Joints whose torque hit the limit this tick.
    pub saturated: JointMask,
    /// Joints whose torque the slew limit held back this tick
    /// ([`crate::Supervision::torque_rate_limit_nm_per_s`]; always empty when it is off).
    pub rate_limited: JointMask,
    /// Joints whose FF7 spring inverse missed its residual tolerance this tick (the best
    /// iterate is used; cannot happen for the shipped spring laws, whose solve is bracketed).
    pub feedforward_inexact: JointMask,
    /// The latched fault, if any. While set, `torque_nm` is the safe torque (see
    /// [`Controller::step`]).
    pub fault: Option<Fault>,
}

/// Per-tick state (everything `step` mutates).
#[derive(Clone, Copy, Debug, PartialEq)]
struct State<S, const M: usize> {
    filter: [S; M],
    deflection_guess_rad: [S; M],
    fault: Option<Fault>,
    /// The previous tick's motor angles, for the motor-step monitor (`None` after start-up or
    /// reset, or when that sample was not finite; always `None` with the monitor off).
    previous_motor_angle_rad: Option<[S; M]>,
    /// The same for the link angles and the link-step monitor (`None` also after a tick that
    /// did not read the link sensors).
    previous_link_angle_rad: Option<[S; M]>,
    /// The previous tick's commanded torque, for the slew limit (zero at start-up).
    previous_torque_nm: [S; M],
}

impl<S: Real, const M: usize> State<S, M> {
    const INITIAL: Self = Self {
        filter: [S::ZERO; M],
        deflection_guess_rad: [S::ZERO; M],
        fault: None,
        previous_motor_angle_rad: None,
        previous_link_angle_rad: None,
        previous_torque_nm: [S::ZERO; M],
    };
}

/// A validated controller: configuration (immutable) plus state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller<S, const M: usize> {
    model: ArmModel<S, M>,
    feedforward: Feedforward<S, M>,
    position_gain_nm_per_rad: [S; M],
    velocity_feedback: [VelocityFilter<S>; M],
    limits: Limits<S, M>,
    monitors: Monitors<S, M>,
    report: ValidationReport<M>,
    state: State<S, M>,
}

impl<const M: usize> Config<M> {
    /// Every limit and gain fits `S` and resolves to [`COEFFICIENT_MAX_RELATIVE_ROUNDING`], and
    /// so do the worst-case magnitudes of the step's signals for inputs inside the limits:
    /// `θ_md`, `θ̇_md` (`N θ_l,max`, `N θ̇_l,max`, plus the gravity deflection `ḡ/(N k_min)` and
    /// its rate), the gravity torque bound `ḡ` and its rate `ḡ Σ θ̇_l,max`, the position-error
    /// torque `K_p (θ_m,max + θ_md,max)` and the velocity-feedback output
    /// `‖h‖₁ (θ̇_m,max + θ̇_md,max)`. Beyond these the arithmetic saturates, never wraps.
    ///
    /// [`COEFFICIENT_MAX_RELATIVE_ROUNDING`]: crate::scalar::COEFFICIENT_MAX_RELATIVE_ROUNDING
    fn check_signal_ranges<S: Real>(
        &self,
        model: &ArmModel<f64, M>,
        filters: &[DiscreteFilter; M],
    ) -> Result<(), ConfigError> {
        let l = &self.limits;
        let gravity_nm = model.gravity().torque_bound_nm();
        let link_speed_sum: f64 = l.link_velocity_limit_rad_per_s.iter().sum();
        fits::<S>(gravity_nm * (1.0 + link_speed_sum), Field::GravityVector, 0)?;
        for i in 0..M {
            coefficient::<S>(self.position_gain_nm_per_rad[i], Field::PositionGain, i)?;
            coefficient::<S>(l.torque_limit_nm[i], Field::TorqueLimit, i)?;
            coefficient::<S>(l.link_angle_limit_rad[i], Field::LinkAngleLimit, i)?;
            coefficient::<S>(l.link_velocity_limit_rad_per_s[i], Field::LinkVelocityLimit, i)?;
            coefficient::<S>(l.motor_angle_limit_rad[i], Field::MotorAngleLimit, i)?;
            coefficient::<S>(l.motor_velocity_limit_rad_per_s[i], Field::MotorVelocityLimit, i)?;
            let n = model.gear_ratio()[i];
            let deflection = gravity_nm / (n * model.springs()[i].min_stiffness_nm_per_rad());
            let motor_angle_desired = n * l.link_angle_limit_rad[i] + deflection;
            let motor_velocity_desired = n * l.link_velocity_limit_rad_per_s[i] + deflection * link_speed_sum;
            fits::<S>(motor_angle_desired, Field::LinkAngleLimit, i)?;
            fits::<S>(motor_velocity_desired, Field::LinkVelocityLimit, i)?;
            let position_error = l.motor_angle_limit_rad[i] + motor_angle_desired;
            fits::<S>(position_error, Field::MotorAngleLimit, i)?;
            fits::<S>(self.position_gain_nm_per_rad[i] * position_error, Field::PositionGain, i)?;
            let velocity_error = l.motor_velocity_limit_rad_per_s[i] + motor_velocity_desired;
            fits::<S>(velocity_error, Field::MotorVelocityLimit, i)?;
            fits::<S>(filters[i].l1_gain_nm_s_per_rad() * velocity_error, Field::VelocityGain, i)?;
        }
        Ok(())
    }

    /// Validate everything once and build the controller in scalar `S`.
    ///
    /// Checks, in order: the model; gains; the sample period; each `C_v` (strictly passive and
    /// stable after discretization); limits; that every number fits `S` and resolves to
    /// [`COEFFICIENT_MAX_RELATIVE_ROUNDING`] (model, filters — whose rounded coefficients must
    /// still be strictly passive —, gains, limits, and the worst-case signal magnitudes of
    /// `check_signal_ranges`); `R` (finite, symmetric; for FF8 `R_12` invertible, its products
    /// representable); Assumption 6.1 (`R + B K_p Bᵀ > 0`, with `K_p` rounded to `S`).
    ///
    /// [`COEFFICIENT_MAX_RELATIVE_ROUNDING`]: crate::scalar::COEFFICIENT_MAX_RELATIVE_ROUNDING
    pub fn validate<S: Real>(&self) -> Result<Controller<S, M>, ConfigError> {
        let model = self.model.validate()?;
        for (i, &kp) in self.position_gain_nm_per_rad.iter().enumerate() {
            non_negative(kp, Field::PositionGain, i)?;
        }
        let period = positive(self.sample_period_s, Field::SamplePeriod, 0)?;
        let mut filters = [DiscreteFilter {
            b0: 0.0,
            b1: 0.0,
            a1: 0.0,
            passivity_margin_nm_s_per_rad: 0.0,
            dc_gain_nm_s_per_rad: 0.0,
        }; M];
        for (i, (out, spec)) in filters.iter_mut().zip(self.velocity_feedback.iter()).enumerate() {
            *out = spec.discretize(period, i)?;
        }
        let l = &self.limits;
        for i in 0..M {
            positive(l.torque_limit_nm[i], Field::TorqueLimit, i)?;
            positive(l.link_angle_limit_rad[i], Field::LinkAngleLimit, i)?;
            positive(l.link_velocity_limit_rad_per_s[i], Field::LinkVelocityLimit, i)?;
            positive(l.motor_angle_limit_rad[i], Field::MotorAngleLimit, i)?;
            positive(l.motor_velocity_limit_rad_per_s[i], Field::MotorVelocityLimit, i)?;
            if l.link_angle_limit_rad[i] > SIN_COS_F32_ACCURATE_RANGE_RAD {
                return Err(ConfigError::LinkAngleLimitBeyondTrigRange { joint: i as u8 });
            }
        }
        model.check_fits::<S>()?;
        for i in 0..M {
            filters[i].check_fits::<S>(i)?;
        }
        self.check_signal_ranges::<S>(&model, &filters)?;
        let reads_link_sensors = matches!(self.feedforward, FeedforwardSpec::Ff8 { .. });
        let monitors = self.supervision.validate::<S>(model.gear_ratio(), period, reads_link_sensors)?;
        let r = self.r_matrix(&model);
        let feedforward = match self.feedforward {
            FeedforwardSpec::RigidNone => Feedforward::RigidNone,
            FeedforwardSpec::Ff7 => Feedforward::Ff7,
            FeedforwardSpec::Ff8 { .. } => Feedforward::Ff8(feedforward::build_ff8::<S, M>(&model, &r)?),
        };
        // Assumption 6.1 on the symmetric R: [[R11, R12], [R12ᵀ, R22 + K_p]] > 0, with the K_p
        // the step will use (rounded to S).
        let kp_rounded = self.position_gain_nm_per_rad.map(|k| S::from_f64(k).to_f64());
        let a22 = linalg::mat_sub(&r.r22, &linalg::diag(&kp_rounded.map(|k| -k)));
        linalg::is_block_positive_definite(&r.r11, &r.r12, &a22).map_err(|motor_block| {
            ConfigError::Assumption61Violated {
                block: if motor_block { PdBlock::MotorBlock } else { PdBlock::SchurComplement },
            }
        })?;
        let assumption_8_1 = match self.plant_link_damping_nm_s_per_rad {
            None => Assumption81::Unknown,
            Some(b) => {
                for (i, &bi) in b.iter().enumerate() {
                    non_negative(bi, Field::LinkDamping, i)?;
                }
                match b.iter().position(|&bi| bi <= 0.0) {
                    Some(j) => Assumption81::FailsNoLinkDamping { joint: j as u8 },
                    None => Assumption81::Holds,
                }
            }
        };
        let report = ValidationReport {
            assumption_8_1,
            velocity_passivity_margin_nm_s_per_rad: filters.map(|f| f.passivity_margin_nm_s_per_rad),
        };
        Ok(Controller::from_validated(
            model.cast(),
            feedforward,
            self.position_gain_nm_per_rad.map(S::from_f64),
            filters.map(|f| f.cast()),
            l.cast(),
            monitors,
            report,
        ))
    }
}

fn check_range<S: Real, const M: usize>(
    values: &[S; M],
    limits: &[S; M],
    non_finite: FaultCode,
    out_of_range: FaultCode,
) -> Result<(), Fault> {
    // Fast path, branch-free: `|v| <= l` is false for NaN and ±∞ too (the limits are finite).
    let mut all_in_range = true;
    for (v, l) in values.iter().zip(limits.iter()) {
        all_in_range &= v.abs() <= *l;
    }
    if all_in_range {
        return Ok(());
    }
    classify(values, limits, non_finite, out_of_range)
}

/// The cold path of [`check_range`]: which joint failed, and how.
#[inline(never)]
#[cold]
fn classify<S: Real, const M: usize>(
    values: &[S; M],
    limits: &[S; M],
    non_finite: FaultCode,
    out_of_range: FaultCode,
) -> Result<(), Fault> {
    for (i, (v, l)) in values.iter().zip(limits.iter()).enumerate() {
        if !v.is_finite() {
            return Err(Fault { code: non_finite, joint: i as u8 });
        }
        if v.abs() > *l {
            return Err(Fault { code: out_of_range, joint: i as u8 });
        }
    }
    Ok(())
}

impl<S: Real, const M: usize> Controller<S, M> {
    pub(crate) fn from_validated(
        model: ArmModel<S, M>,
        feedforward: Feedforward<S, M>,
        position_gain_nm_per_rad: [S; M],
        velocity_feedback: [VelocityFilter<S>; M],
        limits: Limits<S, M>,
        monitors: Monitors<S, M>,
        report: ValidationReport<M>,
    ) -> Self {
        Self {
            model,
            feedforward,
            position_gain_nm_per_rad,
            velocity_feedback,
            limits,
            monitors,
            report,
            state: State::INITIAL,
        }
    }

    /// The validated model.
    pub fn model(&self) -> &ArmModel<S, M> {
        &self.model
    }
    /// What validation established (Assumption 8.1, passivity margins).
    pub fn report(&self) -> &ValidationReport<M> {
        &self.report
    }
    /// The validated limits.
    pub fn limits(&self) -> &Limits<S, M> {
        &self.limits
    }
    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.state.fault
    }
    /// Whether the feedforward reads link-side sensors (FF8).
    pub fn needs_link_sensors(&self) -> bool {
        matches!(self.feedforward, Feedforward::Ff8(_))
    }

    /// Clear the latched fault and all filter/solver/monitor state, as at start-up
    /// (unconditionally; [`Self::clear_fault`] refuses while the condition persists).
    pub fn reset(&mut self) {
        self.state = State::INITIAL;
    }

    /// Clear a latched fault only if this tick's inputs pass every check `step_with_age` makes
    /// (ranges, ages, encoder steps against the last tick's sample, deflection, over-speed);
    /// else keep it latched and return the fault the inputs show now. On success the filter
    /// and solver state restart from zero, as after [`Self::reset`], while the last sample and
    /// the last torque are kept: the encoder-step monitors stay armed and the slew limit ramps
    /// from the safe torque. Clearing an encoder-jump fault accepts the new reading as the
    /// truth (re-home first if counts were lost). `Ok` also when nothing was latched.
    pub fn clear_fault(
        &mut self,
        measurement: &Measurement<S, M>,
        reference: &Reference<S, M>,
        age: &InputAge,
    ) -> Result<(), Fault> {
        if self.state.fault.is_some() {
            self.check_tick(measurement, reference, age)?;
            self.clear(measurement, self.needs_link_sensors());
        }
        Ok(())
    }

    /// [`Self::clear_fault`] for the deployment split: the checks of
    /// [`Self::step_with_feedforward_and_age`].
    pub fn clear_fault_with_feedforward(
        &mut self,
        measurement: &Measurement<S, M>,
        feedforward: &FeedforwardOutput<S, M>,
        age: &InputAge,
    ) -> Result<(), Fault> {
        if self.state.fault.is_some() {
            self.check_feedforward_tick(measurement, feedforward, age)?;
            self.clear(measurement, false);
        }
        Ok(())
    }

    fn clear(&mut self, measurement: &Measurement<S, M>, link: bool) {
        self.state.filter = [S::ZERO; M];
        self.state.deflection_guess_rad = [S::ZERO; M];
        self.state.fault = None;
        self.remember_angles(measurement, link);
    }

    /// Keep this tick's angles for the encoder-step monitors that are on: `None` for a sample
    /// that is not finite, and for the link angles of a tick that did not read them (`link`).
    fn remember_angles(&mut self, m: &Measurement<S, M>, link: bool) {
        fn finite<S: Real, const M: usize>(a: &[S; M]) -> Option<[S; M]> {
            if a.iter().all(|v| v.is_finite()) { Some(*a) } else { None }
        }
        if self.monitors.motor_step.is_some() {
            self.state.previous_motor_angle_rad = finite(&m.motor_angle_rad);
        }
        if self.monitors.link_step.is_some() {
            self.state.previous_link_angle_rad = if link { finite(&m.link_angle_rad) } else { None };
        }
    }

    /// Every check of a `step` tick: ages (if watched), ranges, then the supervision monitors.
    fn check_tick(&self, m: &Measurement<S, M>, r: &Reference<S, M>, age: &InputAge) -> Result<(), Fault> {
        if self.monitors.any_input {
            self.monitors.check_age(age)?;
        }
        self.check_inputs(m, r)?;
        if self.monitors.any_input {
            self.check_monitors(m, self.needs_link_sensors())?;
        }
        Ok(())
    }

    /// Every check of a `step_with_feedforward` tick (the link sensors are not read).
    fn check_feedforward_tick(
        &self,
        m: &Measurement<S, M>,
        ff: &FeedforwardOutput<S, M>,
        age: &InputAge,
    ) -> Result<(), Fault> {
        if self.monitors.any_input {
            self.monitors.check_age(age)?;
        }
        self.check_external_feedforward(m, ff)?;
        if self.monitors.any_input {
            self.check_monitors(m, false)?;
        }
        Ok(())
    }

    fn check_monitors(&self, m: &Measurement<S, M>, link: bool) -> Result<(), Fault> {
        self.monitors.check_measurement(
            &m.motor_angle_rad,
            &m.motor_velocity_rad_per_s,
            &m.link_angle_rad,
            (self.state.previous_motor_angle_rad.as_ref(), self.state.previous_link_angle_rad.as_ref()),
            self.model.gear_ratio(),
            link,
        )
    }

    /// Latch `fault` and answer with the safe torque.
    fn latch(&mut self, measurement: &Measurement<S, M>, fault: Fault, link: bool) -> Output<S, M> {
        self.state.fault = Some(fault);
        self.faulted(measurement, fault, link)
    }

    /// A tick while latched: the safe torque, and the monitors' memory kept current (`link`:
    /// whether this kind of tick reads the link sensors).
    fn faulted(&mut self, measurement: &Measurement<S, M>, fault: Fault, link: bool) -> Output<S, M> {
        let out = self.safe_output(measurement, fault);
        self.remember_angles(measurement, link);
        if self.monitors.torque_step.is_some() {
            self.state.previous_torque_nm = out.torque_nm;
        }
        out
    }

    /// The motor encoder's angle and velocity, which every tick reads.
    fn check_motor_measurement(&self, m: &Measurement<S, M>) -> Result<(), Fault> {
        let l = &self.limits;
        use FaultCode::*;
        check_range(&m.motor_angle_rad, &l.motor_angle_limit_rad, MeasurementNonFinite, MeasurementOutOfRange)?;
        check_range(
            &m.motor_velocity_rad_per_s,
            &l.motor_velocity_limit_rad_per_s,
            MeasurementNonFinite,
            MeasurementOutOfRange,
        )
    }

    /// Validate the inputs of a tick.
    fn check_inputs(&self, m: &Measurement<S, M>, r: &Reference<S, M>) -> Result<(), Fault> {
        let l = &self.limits;
        use FaultCode::*;
        check_range(&r.link_angle_rad, &l.link_angle_limit_rad, ReferenceNonFinite, ReferenceOutOfRange)?;
        check_range(
            &r.link_velocity_rad_per_s,
            &l.link_velocity_limit_rad_per_s,
            ReferenceNonFinite,
            ReferenceOutOfRange,
        )?;
        self.check_motor_measurement(m)?;
        if self.needs_link_sensors() {
            check_range(&m.link_angle_rad, &l.link_angle_limit_rad, MeasurementNonFinite, MeasurementOutOfRange)?;
            check_range(
                &m.link_velocity_rad_per_s,
                &l.link_velocity_limit_rad_per_s,
                MeasurementNonFinite,
                MeasurementOutOfRange,
            )?;
        }
        Ok(())
    }

    /// The safe torque while faulted: damping only, `u_i = −sat(H_i(1) θ̇_m,i)` with `H_i(1)` the
    /// DC gain of joint `i`'s velocity feedback, where that joint's motor velocity is finite and
    /// in range; zero torque on a joint whose motor velocity cannot be trusted — also on the
    /// joint of a motor-encoder jump, and on every joint when the measurement is stale. Not
    /// slew-limited: stopping takes precedence.
    fn safe_output(&self, measurement: &Measurement<S, M>, fault: Fault) -> Output<S, M> {
        let distrusted: u8 = match fault.code {
            FaultCode::MeasurementStale => u8::MAX,
            FaultCode::MotorEncoderJump => 1u8.wrapping_shl(u32::from(fault.joint)),
            _ => 0,
        };
        let mut torque = [S::ZERO; M];
        let mut saturated = 0u8;
        for i in 0..M {
            let v = measurement.motor_velocity_rad_per_s[i];
            if distrusted & (1 << i) == 0 && v.is_finite() && v.abs() <= self.limits.motor_velocity_limit_rad_per_s[i] {
                let (u, sat) = (-(self.velocity_feedback[i].dc_gain_nm_s_per_rad() * v))
                    .clamp_symmetric(self.limits.torque_limit_nm[i]);
                torque[i] = u;
                if sat {
                    saturated |= 1 << i;
                }
            }
        }
        Output {
            torque_nm: torque,
            feedforward_torque_nm: [S::ZERO; M],
            motor_angle_desired_rad: [S::ZERO; M],
            motor_velocity_desired_rad_per_s: [S::ZERO; M],
            saturated: JointMask(saturated),
            rate_limited: JointMask(0),
            feedforward_inexact: JointMask(0),
            fault: Some(fault),
        }
    }

    /// One control tick with fresh inputs: [`Self::step_with_age`] with [`InputAge::FRESH`].
    /// Never fails, never panics, never reads a clock.
    #[inline]
    pub fn step(&mut self, measurement: &Measurement<S, M>, reference: &Reference<S, M>) -> Output<S, M> {
        self.step_with_age(measurement, reference, &InputAge::FRESH)
    }

    /// One control tick whose inputs are `age` ticks old (for the watchdog of
    /// [`crate::Supervision`]). Never fails, never panics, never reads a clock.
    ///
    /// Non-finite or out-of-range inputs (reference always; motor sensors always; link sensors
    /// when FF8 uses them), and whatever the configured supervision flags (stale inputs,
    /// encoder jumps, deflection, over-speed), latch a [`Fault`] until [`Self::reset`] or a
    /// successful [`Self::clear_fault`]; while latched the output is the damping-only safe
    /// torque described on `safe_output` (`u_i = −H_i(1) θ̇_m,i`, or zero where that velocity
    /// cannot be trusted), and the feedforward fields are zero. docs/faults.md tabulates it.
    pub fn step_with_age(
        &mut self,
        measurement: &Measurement<S, M>,
        reference: &Reference<S, M>,
        age: &InputAge,
    ) -> Output<S, M> {
        let link = self.needs_link_sensors();
        if let Some(fault) = self.state.fault {
            return self.faulted(measurement, fault, link);
        }
        if let Err(fault) = self.check_tick(measurement, reference, age) {
            return self.latch(measurement, fault, link);
        }
        let ff: FeedforwardOutput<S, M> = match &self.feedforward {
            Feedforward::RigidNone => {
                feedforward::rigid(&self.model, &reference.link_angle_rad, &reference.link_velocity_rad_per_s)
            }
            Feedforward::Ff7 => feedforward::ff7(
                &self.model,
                &reference.link_angle_rad,
                &reference.link_velocity_rad_per_s,
                &mut self.state.deflection_guess_rad,
            ),
            Feedforward::Ff8(p) => feedforward::ff8(
                &self.model,
                p,
                &measurement.link_angle_rad,
                &measurement.link_velocity_rad_per_s,
                &measurement.motor_angle_rad,
                &measurement.motor_velocity_rad_per_s,
                &reference.link_angle_rad,
                &reference.link_velocity_rad_per_s,
            ),
        };
        self.feedback(measurement, &ff, link)
    }

    /// The drive side of the deployment split (docs/DESIGN.md): the feedforward `(θ_md, θ̇_md, u_ff)`
    /// comes from elsewhere — a central computer running the arm model at a lower rate, or a
    /// host-side exact inverse — and this tick applies only the strictly passive motor-state
    /// feedback `u = sat(u_ff − K_p (θ_m − θ_md) − C_v(θ̇_m − θ̇_md))` with this controller's
    /// gains, filter state, limits and fault latch. The configured [`crate::FeedforwardSpec`] is
    /// not evaluated. A non-finite or out-of-range feedforward (`θ_md` beyond the motor angle
    /// limit, `θ̇_md` beyond the motor velocity limit) is a reference fault; `u_ff` need only be
    /// finite (the output is saturated). Inputs are taken as fresh; see
    /// [`Self::step_with_feedforward_and_age`].
    #[inline]
    pub fn step_with_feedforward(
        &mut self,
        measurement: &Measurement<S, M>,
        feedforward: &FeedforwardOutput<S, M>,
    ) -> Output<S, M> {
        self.step_with_feedforward_and_age(measurement, feedforward, &InputAge::FRESH)
    }

    /// [`Self::step_with_feedforward`] with the inputs' ages: the feedforward frame's age is
    /// the reference age the watchdog checks (a central computer that stops sending). The
    /// link-side monitors are not evaluated (this tick does not read the link sensors).
    pub fn step_with_feedforward_and_age(
        &mut self,
        measurement: &Measurement<S, M>,
        feedforward: &FeedforwardOutput<S, M>,
        age: &InputAge,
    ) -> Output<S, M> {
        if let Some(fault) = self.state.fault {
            return self.faulted(measurement, fault, false);
        }
        if let Err(fault) = self.check_feedforward_tick(measurement, feedforward, age) {
            return self.latch(measurement, fault, false);
        }
        self.feedback(measurement, feedforward, false)
    }

    fn check_external_feedforward(&self, m: &Measurement<S, M>, ff: &FeedforwardOutput<S, M>) -> Result<(), Fault> {
        let l = &self.limits;
        use FaultCode::*;
        self.check_motor_measurement(m)?;
        check_range(&ff.motor_angle_desired_rad, &l.motor_angle_limit_rad, ReferenceNonFinite, ReferenceOutOfRange)?;
        check_range(
            &ff.motor_velocity_desired_rad_per_s,
            &l.motor_velocity_limit_rad_per_s,
            ReferenceNonFinite,
            ReferenceOutOfRange,
        )?;
        match ff.torque_nm.iter().position(|u| !u.is_finite()) {
            Some(i) => Err(Fault { code: ReferenceNonFinite, joint: i as u8 }),
            None => Ok(()),
        }
    }

    /// After a tracking tick with supervision on: the slew limit on the saturated torque (the
    /// mask of limited joints is returned), then the memory of the slew limit and the step
    /// monitors.
    #[inline(never)]
    fn supervise_output(&mut self, torque: &mut [S; M], measurement: &Measurement<S, M>, link: bool) -> u8 {
        let mut rate_limited = 0u8;
        if let Some(step) = &self.monitors.torque_step {
            for i in 0..M {
                let (v, limited) = supervision::slew(torque[i], self.state.previous_torque_nm[i], step[i]);
                torque[i] = v;
                if limited {
                    rate_limited |= 1 << i;
                }
            }
            self.state.previous_torque_nm = *torque;
        }
        self.remember_angles(measurement, link);
        rate_limited
    }

    /// The motor-state feedback around a feedforward (6.1)–(6.8), saturated.
    /// `link`: whether this tick read the link sensors (for the link-step monitor's memory).
    fn feedback(&mut self, measurement: &Measurement<S, M>, ff: &FeedforwardOutput<S, M>, link: bool) -> Output<S, M> {
        let mut torque = [S::ZERO; M];
        let mut saturated = 0u8;
        let mut filter = self.state.filter;
        for i in 0..M {
            let position_error = measurement.motor_angle_rad[i] - ff.motor_angle_desired_rad[i];
            let velocity_error = measurement.motor_velocity_rad_per_s[i] - ff.motor_velocity_desired_rad_per_s[i];
            let damping = self.velocity_feedback[i].apply(&mut filter[i], velocity_error);
            let u = ff.torque_nm[i] - self.position_gain_nm_per_rad[i] * position_error - damping;
            if !u.is_finite() {
                let fault = Fault { code: FaultCode::OutputNonFinite, joint: i as u8 };
                return self.latch(measurement, fault, link);
            }
            let (u, sat) = u.clamp_symmetric(self.limits.torque_limit_nm[i]);
            torque[i] = u;
            if sat {
                saturated |= 1 << i;
            }
        }
        self.state.filter = filter;
        // One branch when supervision is off; the slew limit and the monitors' memory apart.
        let rate_limited =
            if self.monitors.any_output { self.supervise_output(&mut torque, measurement, link) } else { 0 };
        Output {
            torque_nm: torque,
            feedforward_torque_nm: ff.torque_nm,
            motor_angle_desired_rad: ff.motor_angle_desired_rad,
            motor_velocity_desired_rad_per_s: ff.motor_velocity_desired_rad_per_s,
            saturated: JointMask(saturated),
            rate_limited: JointMask(rate_limited),
            feedforward_inexact: JointMask(ff.inexact_mask),
            fault: None,
        }
    }
}
