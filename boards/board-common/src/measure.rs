//! What the QEMU measurement firmware (instruction counts, footprint, stack) configures: one
//! definition, so the `f32` figures on the M4F and the fixed-point ones without an FPU are of the
//! same controller.

use fw_core::{ArmModelSpec, Config, FeedforwardSpec, Limits, VelocityFeedbackSpec};

/// The configuration measured for an arm: its exported model, `ff`, PD gains of the demo
/// scenarios' order (`K_p = 1`), static `K_v = 0.01` (a lead/lag would add ~10 instructions per
/// joint), 10 kHz.
pub fn config<const M: usize>(model: ArmModelSpec<M>, ff: FeedforwardSpec<M>) -> Config<M> {
    let n = model.gear_ratio;
    Config {
        model,
        feedforward: ff,
        position_gain_nm_per_rad: [1.0; M],
        velocity_feedback: [VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.01 }; M],
        sample_period_s: 1e-4,
        limits: Limits {
            torque_limit_nm: [3.0; M],
            link_angle_limit_rad: [6.3; M],
            link_velocity_limit_rad_per_s: [20.0; M],
            motor_angle_limit_rad: core::array::from_fn(|i| n[i] * 7.3),
            motor_velocity_limit_rad_per_s: core::array::from_fn(|i| n[i] * 40.0),
        },
        plant_link_damping_nm_s_per_rad: None,
        supervision: fw_core::Supervision::OFF,
    }
}

/// [`config`] with every supervision monitor on — limits the measured inputs never reach, the
/// link-side ones for FF8 only — and a torque slew limit: what the checks cost per step.
pub fn supervised<const M: usize>(model: ArmModelSpec<M>, ff: FeedforwardSpec<M>) -> Config<M> {
    let n = model.gear_ratio;
    let link = matches!(ff, FeedforwardSpec::Ff8 { .. });
    let supervision = fw_core::Supervision {
        max_motor_step_rad: Some(core::array::from_fn(|i| n[i] * 0.5)),
        max_link_step_rad: link.then_some([0.5; M]),
        max_link_side_deflection_rad: link.then_some([0.1; M]),
        max_motor_speed_rad_per_s: Some(core::array::from_fn(|i| n[i] * 30.0)),
        max_measurement_age_ticks: Some(2),
        max_reference_age_ticks: Some(20),
        torque_rate_limit_nm_per_s: Some([1.0e4; M]),
    };
    Config { supervision, ..config(model, ff) }
}
