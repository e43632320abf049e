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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::demo;
    use crate::scenario::{FeedforwardName, Scenario};
    use plant::load::load_named;

    fn spong1_config() -> Config<1> {
        let arm = load_named("spong1").unwrap();
        let path = demo::scenario_path("spong1");
        Scenario::from_file(&path).unwrap().build::<1>(&arm, &path).unwrap().0
    }

    #[test]
    fn without_integrator_it_is_the_rigid_pd_plus_gravity_feedforward() {
        let config = spong1_config();
        let mut cascade = Cascaded::<f64, 1>::from_config(&config).unwrap();
        cascade.gains[0].velocity_integral_gain_nm_per_rad = 0.0;
        let mut rigid =
            Config { feedforward: fw_core::FeedforwardSpec::RigidNone, ..config }.validate::<f64>().unwrap();
        for k in 0..50 {
            let a = 0.1 * k as f64 - 2.0;
            let m = Measurement {
                link_angle_rad: [a],
                motor_angle_rad: [100.0 * (a + 0.01) + 0.2 * (k as f64).sin()],
                link_velocity_rad_per_s: [0.2],
                motor_velocity_rad_per_s: [25.0 + 5.0 * (k as f64).cos()],
            };
            let r = Reference { link_angle_rad: [a + 0.01], link_velocity_rad_per_s: [0.25] };
            let u_cascade = Stepper::step(&mut cascade, &m, &r).unwrap();
            let u_rigid = rigid.step(&m, &r);
            let g = rigid.model().gravity().torques(&r.link_angle_rad)[0] / 100.0;
            assert!(!u_rigid.saturated.any(), "{u_rigid:?}");
            let expected = (u_rigid.torque_nm[0] + g).clamp(-0.5, 0.5);
            assert!((u_cascade.torque_nm[0] - expected).abs() < 1e-12, "{u_cascade:?} vs {expected}");
        }
    }

    #[test]
    fn at_rest_it_leaves_the_spring_deflection_as_link_error() {
        // The integrator zeroes the motor error, so the link sits off by the gravity deflection of
        // the spring, g_l/K_l (link side): what a rigid-joint drive cannot see.
        let arm = load_named("spong1").unwrap();
        let path = demo::scenario_path("spong1");
        let mut s = Scenario::from_file(&path).unwrap();
        s.controller.feedforward = FeedforwardName::Cascaded;
        s.duration_s = Some(8.0);
        let run = s.run(&arm, &path, |_| {}).unwrap();
        let config = spong1_config();
        let model = config.model.validate().unwrap();
        let final_pose = [0.8];
        let g = model.gravity().torques(&final_pose)[0];
        let expected = g.abs() / 15000.0;
        let err = run.summary.final_link_error_rad[0];
        assert!((err - expected).abs() < 0.05 * expected, "final error {err} vs g/K_l = {expected}");
        assert!(run.certificate.is_none() && run.certificate_note.is_some());
    }
}
