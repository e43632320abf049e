//! The controller a drive engineer would use instead: the cascaded motor loop of ODrive and
//! moteus — position P → velocity PI on the motor encoder, gravity torque feedforward, the joint
//! treated as rigid (`θ_md = N θ_ld`).
//!
//! `ω_cmd = N θ̇_ld + K_pos (N θ_ld − θ_m)`, `u = sat(g_l(θ_ld)/N + K_vel (ω_cmd − θ̇_m) + I)`,
//! `I += K_i (ω_cmd − θ̇_m) T` unless that would push further into saturation (anti-windup).
//!
//! Fair tuning rule, stated: the same stiffness and damping as the passivity controller it is
//! compared with (`K_vel = K_v`, `K_pos = K_p / K_v`, so with `K_i = 0` it *is* the rigid PD plus
//! gravity feedforward), plus the integrator a drive would add, its zero a quarter of the position
//! loop's bandwidth: `K_i / K_vel = K_pos / 4`, i.e. `K_i = K_p / 4`.

use fw_core::{
    ArmModel, Config, ConfigError, JointMask, Limits, Measurement, Output, Real, Reference, VelocityFeedbackSpec,
};
use plant::closed_loop::Stepper;
use std::convert::Infallible;

/// Gains of one joint's cascaded loop (motor side).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CascadedGains {
    /// Position loop, (rad/s)/rad.
    pub position_gain_per_s: f64,
    /// Velocity loop proportional gain, N·m·s/rad.
    pub velocity_gain_nm_s_per_rad: f64,
    /// Velocity loop integral gain, N·m/rad.
    pub velocity_integral_gain_nm_per_rad: f64,
}

impl CascadedGains {
    /// The fair tuning rule of the module docs from a PD's `K_p` (N·m/rad) and `K_v` (N·m·s/rad).
    pub fn matching_pd(kp_nm_per_rad: f64, kv_nm_s_per_rad: f64) -> Self {
        Self {
            position_gain_per_s: kp_nm_per_rad / kv_nm_s_per_rad,
            velocity_gain_nm_s_per_rad: kv_nm_s_per_rad,
            velocity_integral_gain_nm_per_rad: 0.25 * kp_nm_per_rad,
        }
    }
}

/// The cascaded baseline for `M` joints in scalar `S`.
#[derive(Clone, Debug, PartialEq)]
pub struct Cascaded<S, const M: usize> {
    model: ArmModel<S, M>,
    gains: [CascadedGains; M],
    limits: Limits<S, M>,
    sample_period_s: S,
    integral_nm: [S; M],
}

impl<S: Real, const M: usize> Cascaded<S, M> {
    /// From a passivity-controller configuration, tuned by [`CascadedGains::matching_pd`] (a
    /// lead/lag `C_v` contributes its DC gain as `K_v`).
    pub fn from_config(config: &Config<M>) -> Result<Self, ConfigError> {
        // Validation of the model, gains and limits is fw-core's (the rigid configuration).
        let validated = Config { feedforward: fw_core::FeedforwardSpec::RigidNone, ..*config }.validate::<f64>()?;
        let gains = core::array::from_fn(|i| {
            let kv = match config.velocity_feedback[i] {
                VelocityFeedbackSpec::Static { gain_nm_s_per_rad } => gain_nm_s_per_rad,
                VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad, zero_rad_per_s, pole_rad_per_s } => {
                    gain_nm_s_per_rad * zero_rad_per_s / pole_rad_per_s
                }
            };
            CascadedGains::matching_pd(config.position_gain_nm_per_rad[i], kv)
        });
        Ok(Self {
            model: validated.model().cast::<S>(),
            gains,
            limits: config.limits.cast(),
            sample_period_s: S::from_f64(config.sample_period_s),
            integral_nm: [S::ZERO; M],
        })
    }

    /// The same controller with other gains (a drive engineer's own tuning).
    pub fn with_gains(self, gains: [CascadedGains; M]) -> Self {
        Self { gains, ..self }
    }

    /// The gains in use.
    pub fn gains(&self) -> &[CascadedGains; M] {
        &self.gains
    }
}

impl<S: Real, const M: usize> Stepper<M> for Cascaded<S, M> {
    type Scalar = S;
    type Error = Infallible;

    fn step(&mut self, m: &Measurement<S, M>, r: &Reference<S, M>) -> Result<Output<S, M>, Infallible> {
        let n = self.model.gear_ratio();
        let gravity = self.model.gravity().torques(&r.link_angle_rad);
        let mut out = Output {
            torque_nm: [S::ZERO; M],
            feedforward_torque_nm: [S::ZERO; M],
            motor_angle_desired_rad: [S::ZERO; M],
            motor_velocity_desired_rad_per_s: [S::ZERO; M],
            saturated: JointMask(0),
            rate_limited: JointMask(0),
            feedforward_inexact: JointMask(0),
            fault: None,
        };
        for i in 0..M {
            let g = &self.gains[i];
            let theta_md = n[i] * r.link_angle_rad[i];
            let omega_ff = n[i] * r.link_velocity_rad_per_s[i];
            let omega_cmd = omega_ff + S::from_f64(g.position_gain_per_s) * (theta_md - m.motor_angle_rad[i]);
            let velocity_error = omega_cmd - m.motor_velocity_rad_per_s[i];
            let u_ff = gravity[i] * self.model.inv_gear_ratio()[i];
            let step = S::from_f64(g.velocity_integral_gain_nm_per_rad) * velocity_error * self.sample_period_s;
            let unclamped = u_ff + S::from_f64(g.velocity_gain_nm_s_per_rad) * velocity_error + self.integral_nm[i];
            let (u, saturated) = unclamped.clamp_symmetric(self.limits.torque_limit_nm[i]);
            // Conditional integration: integrate unless saturated and the step pushes further out.
            let pushes_out = saturated && ((unclamped > S::ZERO) == (step > S::ZERO));
            if !pushes_out {
                self.integral_nm[i] += step;
            }
            out.torque_nm[i] = u;
            out.feedforward_torque_nm[i] = u_ff;
            out.motor_angle_desired_rad[i] = theta_md;
            out.motor_velocity_desired_rad_per_s[i] = omega_cmd;
            if saturated {
                out.saturated.0 |= 1 << i;
            }
        }
        Ok(out)
    }
}
