//! Controller configuration as the user writes it ([`Config`], [`Limits`]) and the facts its
//! validation reports ([`ValidationReport`]). [`Config::validate`] (in [`crate::controller`],
//! next to the [`crate::Controller`] it builds) checks it once.

use crate::feedback::VelocityFeedbackSpec;
use crate::feedforward::{FeedforwardSpec, RMatrix};
use crate::model::{ArmModel, ArmModelSpec};
use crate::scalar::Real;
use crate::supervision::Supervision;

pub use crate::scalar::COEFFICIENT_MAX_RELATIVE_ROUNDING;

/// Everything the controller needs, as the user writes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config<const M: usize> {
    /// Arm model (gear ratios, springs, gravity).
    pub model: ArmModelSpec<M>,
    /// Feedforward mode.
    pub feedforward: FeedforwardSpec<M>,
    /// `K_p` (diagonal: each joint's drive feeds back its own motor angle error), N·m/rad, ≥ 0.
    pub position_gain_nm_per_rad: [f64; M],
    /// `C_v` per joint.
    pub velocity_feedback: [VelocityFeedbackSpec; M],
    /// Control sample period, s (the only time quantity the step depends on).
    pub sample_period_s: f64,
    /// Measurement/reference ranges and torque saturation.
    pub limits: Limits<f64, M>,
    /// The plant's linear link-side damping `b_l`, N·m·s/rad, if known: only used to report
    /// Assumption 8.1 (`D_0 + B K_v Bᵀ > 0`), which depends on the plant, not the controller.
    pub plant_link_damping_nm_s_per_rad: Option<[f64; M]>,
    /// Optional fault monitors (encoder jumps, watchdog, deflection, over-speed) and torque
    /// slew limit; [`Supervision::OFF`] keeps the step exactly as without them.
    pub supervision: Supervision<M>,
}

/// Assumption 8.1, `D_0 + B K_v Bᵀ > 0`: with `B = [0; I]` and `K_v > 0` it holds iff every
/// link has positive viscous damping. Reported, never enforced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Assumption81 {
    /// All links damped.
    Holds,
    /// This joint's link damping is zero: the Section 8 analysis does not apply as written.
    FailsNoLinkDamping {
        /// Zero-based joint index.
        joint: u8,
    },
    /// No plant damping was given.
    Unknown,
}

/// Facts established by validation, for logging and for the host's certificate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidationReport<const M: usize> {
    /// Assumption 8.1 status.
    pub assumption_8_1: Assumption81,
    /// `η_i`, the strict-passivity constant (6.11) of each discretized `C_v`, N·m·s/rad.
    pub velocity_passivity_margin_nm_s_per_rad: [f64; M],
}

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
            // Rounded down, so that the clamp never exceeds the configured limit.
            torque_limit_nm: self.torque_limit_nm.map(S::from_f64_not_above),
            link_angle_limit_rad: c(&self.link_angle_limit_rad),
            link_velocity_limit_rad_per_s: c(&self.link_velocity_limit_rad_per_s),
            motor_angle_limit_rad: c(&self.motor_angle_limit_rad),
            motor_velocity_limit_rad_per_s: c(&self.motor_velocity_limit_rad_per_s),
        }
    }
}

impl<const M: usize> Config<M> {
    /// The `R` that FF8 uses and that Assumption 6.1 is checked with: the user's, or the
    /// springs' linear part (also for FF7 and the rigid baseline, whose analysis uses it).
    pub fn r_matrix(&self, model: &ArmModel<f64, M>) -> RMatrix<M> {
        match self.feedforward {
            FeedforwardSpec::Ff8 { r: Some(r) } => r,
            _ => RMatrix::spring_linear_part(model),
        }
    }
}
