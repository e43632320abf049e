//! The shipped single-joint demo: one link in a vertical plane on a harmonic-drive-like joint,
//! tracked by fw-core with the rigid baseline, FF7 and FF8.

use crate::closed_loop::{Summary, run_single_joint};
use crate::single_joint::SingleJointPlant;
use crate::trajectory::PointToPoint;
use fw_core::*;

/// Gear ratio of the demo joint.
pub const GEAR_RATIO: f64 = 100.0;
/// Control rate of the demo, Hz.
pub const CONTROL_RATE_HZ: f64 = 10_000.0;

/// The demo arm: 2 kg link, centre of mass 0.3 m from the axis, angle from the horizontal.
pub fn arm(spring: SpringSpec) -> ArmModelSpec<1> {
    ArmModelSpec {
        gear_ratio: [GEAR_RATIO],
        springs: [spring],
        gravity: GravitySpec {
            gravity_m_per_s2: [0.0, 0.0, -9.81],
            joints: [JointGravitySpec {
                link_mass_kg: 2.0,
                link_com_m: [0.3, 0.0, 0.0],
                ..JointGravitySpec::revolute([0.0; 3], [0.0, -1.0, 0.0])
            }],
        },
    }
}

/// Link-side stiffness of the demo joint, N·m/rad (a CSF-20-class harmonic drive).
pub const STIFFNESS_LINK_SIDE_NM_PER_RAD: f64 = 1.5e4;

/// The demo plant: link inertia 0.2 kg·m² (0.18 from m·l_c², 0.02 about the centre of mass),
/// rotor 3.5e-5 kg·m², link damping 0.05 N·m·s/rad, motor damping 1e-5 N·m·s/rad.
pub fn plant(spring: SpringSpec) -> SingleJointPlant {
    SingleJointPlant::new(&arm(spring), 0.2, 3.5e-5, 0.05, 1e-5).expect("the demo arm is valid")
}

/// Controller configuration of the demo for feedforward `ff`.
pub fn config(spring: SpringSpec, ff: FeedforwardSpec<1>) -> Config<1> {
    Config {
        model: arm(spring),
        feedforward: ff,
        position_gain_nm_per_rad: [0.4],
        velocity_feedback: [VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.006 }],
        sample_period_s: 1.0 / CONTROL_RATE_HZ,
        limits: Limits {
            torque_limit_nm: [0.5],
            link_angle_limit_rad: [3.5],
            link_velocity_limit_rad_per_s: [20.0],
            motor_angle_limit_rad: [400.0],
            motor_velocity_limit_rad_per_s: [2000.0],
        },
        plant_link_damping_nm_s_per_rad: Some([0.05]),
    }
}

/// Up 1.2 rad, back to −0.4 rad, up to 0.8 rad; 0.8 s moves, 0.4 s holds (scaled by `speed`).
pub fn trajectory(speed_scale: f64) -> PointToPoint<1> {
    PointToPoint { waypoints_rad: vec![[0.0], [1.2], [-0.4], [0.8]], move_s: 0.8, hold_s: 0.4, speed_scale }
}

/// One demo run: `(feedforward name, summary)` with the f32 controller, as the firmware runs it.
pub fn run(spring: SpringSpec, ff: FeedforwardSpec<1>, speed_scale: f64) -> Result<Summary, ConfigError> {
    let mut controller: Controller<f32, 1> = config(spring, ff).validate()?;
    let p = plant(spring);
    let traj = trajectory(speed_scale);
    let (_, summary) = run_single_joint(&p, &mut controller, &traj, traj.duration_s() + 0.5, 1.0 / CONTROL_RATE_HZ, 10);
    Ok(summary)
}
