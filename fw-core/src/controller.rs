//! The per-tick controller:
//! `u = sat( u_ff − K_p (θ_m − θ_md) − C_v(θ̇_m − θ̇_md) )` — feedforward (Section 5) plus the
//! strictly passive motor-state feedback of (6.1)–(6.8).

use crate::config::ValidationReport;
use crate::error::{Fault, FaultCode};
use crate::feedback::VelocityFilter;
use crate::feedforward::{self, Feedforward, FeedforwardOutput};
use crate::model::ArmModel;
use crate::scalar::Real;

/// Range limits, motor side for torques and motor quantities, SI. Configured in `f64`
/// ([`crate::Config::limits`]), held by the controller in its scalar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits<S, const M: usize> {
    /// Saturation of the commanded motor torque `|u_i|`, N·m.
    pub torque_limit_nm: [S; M],
    /// Largest valid `|θ_l|` (measured and reference), rad; at most
    /// [`crate::scalar::SIN_COS_F32_ACCURATE_RANGE_RAD`] (the fixed-point sine is accurate over
    /// its whole range; the limit is the same for every scalar).
    pub link_angle_limit_rad: [S; M],
    /// Largest valid `|θ̇_l|`, rad/s.
    pub link_velocity_limit_rad_per_s: [S; M],
    /// Largest valid `|θ_m|`, rad (multi-turn, motor side). In `f32` the motor angle resolution
    /// at this magnitude is about `limit · 6e-8` rad: choose the encoder zero accordingly. In
    /// [`crate::Q32`] it is `2^-32` rad at any magnitude; the limit, and `N θ_l,max` plus the
    /// gravity deflection (the desired motor angle), must fit `±2^31` rad — validation checks.
    /// The link limit keeps the motor angle bounded: `θ_m = N θ_l` plus a twist.
    pub motor_angle_limit_rad: [S; M],
    /// Largest valid `|θ̇_m|`, rad/s.
    pub motor_velocity_limit_rad_per_s: [S; M],
}

impl<const M: usize> Limits<f64, M> {
    /// Convert to the controller's scalar.
    pub fn cast<S: Real>(&self) -> Limits<S, M> {
        let c = |a: &[f64; M]| a.map(S::from_f64);
        Limits {
            torque_limit_nm: c(&self.torque_limit_nm),
            link_angle_limit_rad: c(&self.link_angle_limit_rad),
            link_velocity_limit_rad_per_s: c(&self.link_velocity_limit_rad_per_s),
            motor_angle_limit_rad: c(&self.motor_angle_limit_rad),
            motor_velocity_limit_rad_per_s: c(&self.motor_velocity_limit_rad_per_s),
        }
    }
}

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
}

/// A validated controller: configuration (immutable) plus state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller<S, const M: usize> {
    model: ArmModel<S, M>,
    feedforward: Feedforward<S, M>,
    position_gain_nm_per_rad: [S; M],
    velocity_feedback: [VelocityFilter<S>; M],
    limits: Limits<S, M>,
    report: ValidationReport<M>,
    state: State<S, M>,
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
        report: ValidationReport<M>,
    ) -> Self {
        Self {
            model,
            feedforward,
            position_gain_nm_per_rad,
            velocity_feedback,
            limits,
            report,
            state: State { filter: [S::ZERO; M], deflection_guess_rad: [S::ZERO; M], fault: None },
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

    /// Clear the latched fault and all filter/solver state, as at start-up.
    pub fn reset(&mut self) {
        self.state = State { filter: [S::ZERO; M], deflection_guess_rad: [S::ZERO; M], fault: None };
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
    /// in range; zero torque on a joint whose motor velocity cannot be trusted.
    fn safe_output(&self, measurement: &Measurement<S, M>, fault: Fault) -> Output<S, M> {
        let mut torque = [S::ZERO; M];
        let mut saturated = 0u8;
        for i in 0..M {
            let v = measurement.motor_velocity_rad_per_s[i];
            if v.is_finite() && v.abs() <= self.limits.motor_velocity_limit_rad_per_s[i] {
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
            feedforward_inexact: JointMask(0),
            fault: Some(fault),
        }
    }

    /// One control tick. Never fails, never panics, never reads a clock.
    ///
    /// Non-finite or out-of-range inputs (reference always; motor sensors always; link sensors
    /// when FF8 uses them) latch a [`Fault`] until [`Self::reset`]; while latched the output is
    /// the damping-only safe torque described on `safe_output` (`u_i = −H_i(1) θ̇_m,i`, or zero
    /// if that velocity is itself bad), and the feedforward fields are zero.
    pub fn step(&mut self, measurement: &Measurement<S, M>, reference: &Reference<S, M>) -> Output<S, M> {
        if let Some(fault) = self.state.fault {
            return self.safe_output(measurement, fault);
        }
        if let Err(fault) = self.check_inputs(measurement, reference) {
            self.state.fault = Some(fault);
            return self.safe_output(measurement, fault);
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
        self.feedback(measurement, &ff)
    }

    /// The drive side of the deployment split (docs/DESIGN.md): the feedforward `(θ_md, θ̇_md, u_ff)`
    /// comes from elsewhere — a central computer running the arm model at a lower rate, or a
    /// host-side exact inverse — and this tick applies only the strictly passive motor-state
    /// feedback `u = sat(u_ff − K_p (θ_m − θ_md) − C_v(θ̇_m − θ̇_md))` with this controller's
    /// gains, filter state, limits and fault latch. The configured [`crate::FeedforwardSpec`] is
    /// not evaluated. A non-finite or out-of-range feedforward (`θ_md` beyond the motor angle
    /// limit, `θ̇_md` beyond the motor velocity limit) is a reference fault; `u_ff` need only be
    /// finite (the output is saturated).
    pub fn step_with_feedforward(
        &mut self,
        measurement: &Measurement<S, M>,
        feedforward: &FeedforwardOutput<S, M>,
    ) -> Output<S, M> {
        if let Some(fault) = self.state.fault {
            return self.safe_output(measurement, fault);
        }
        if let Err(fault) = self.check_external_feedforward(measurement, feedforward) {
            self.state.fault = Some(fault);
            return self.safe_output(measurement, fault);
        }
        self.feedback(measurement, feedforward)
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

    /// The motor-state feedback around a feedforward (6.1)–(6.8), saturated.
    fn feedback(&mut self, measurement: &Measurement<S, M>, ff: &FeedforwardOutput<S, M>) -> Output<S, M> {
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
                self.state.fault = Some(fault);
                return self.safe_output(measurement, fault);
            }
            let (u, sat) = u.clamp_symmetric(self.limits.torque_limit_nm[i]);
            torque[i] = u;
            if sat {
                saturated |= 1 << i;
            }
        }
        self.state.filter = filter;
        Output {
            torque_nm: torque,
            feedforward_torque_nm: ff.torque_nm,
            motor_angle_desired_rad: ff.motor_angle_desired_rad,
            motor_velocity_desired_rad_per_s: ff.motor_velocity_desired_rad_per_s,
            saturated: JointMask(saturated),
            feedforward_inexact: JointMask(ff.inexact_mask),
            fault: None,
        }
    }
}
