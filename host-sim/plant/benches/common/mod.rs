//! The puma6 closed loop of the shipped scenario, shared by the bench and the
//! `solver_agreement` example.

use fw_core::{Config, FeedforwardSpec, Limits, VelocityFeedbackSpec};
use plant::closed_loop::{Integrator, Timing};
use plant::load::load_named;
use plant::trajectory::{PointToPoint, Trajectory};

/// puma6's controller, trajectory and integrator, read from its shipped scenario.
pub fn puma6_loop(duration_s: f64) -> (Config<6>, Trajectory<6>, Timing) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/puma6.toml");
    let s: toml::Table = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let arm = load_named(s["arm"].as_str().unwrap()).unwrap();
    let c = s["controller"].as_table().unwrap();
    let floats = |v: &toml::Value| -> Vec<f64> {
        v.as_array().unwrap().iter().map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap()).collect()
    };
    let kp = floats(&c["position_gain_nm_per_rad"]);
    let kv: Vec<VelocityFeedbackSpec> = c["velocity_feedback"].clone().try_into().unwrap();
    let rate = c["sample_rate_hz"].as_integer().map(|i| i as f64).or(c["sample_rate_hz"].as_float()).unwrap();
    let t = s["trajectory"].as_table().unwrap();
    let waypoints: Vec<[f64; 6]> =
        t["waypoints_rad"].as_array().unwrap().iter().map(|w| floats(w).try_into().unwrap()).collect();
    let trajectory = Trajectory::PointToPoint(PointToPoint {
        waypoints_rad: waypoints,
        move_s: t["move_s"].as_float().unwrap(),
        hold_s: t["hold_s"].as_float().unwrap(),
        speed_scale: 1.0,
    });
    let substeps = s["integrator"]["substeps"].as_integer().unwrap() as usize;
    let model = arm.arm_model_spec::<6>().unwrap();
    let n = model.gear_ratio;
    let (angle, velocity) = (std::f64::consts::TAU, 20.0);
    let config = Config {
        model,
        feedforward: FeedforwardSpec::Ff7,
        position_gain_nm_per_rad: core::array::from_fn(|i| kp[i]),
        velocity_feedback: core::array::from_fn(|i| kv[i]),
        sample_period_s: 1.0 / rate,
        limits: Limits {
            torque_limit_nm: core::array::from_fn(|i| arm.joints[i].drive.torque_limit_nm),
            link_angle_limit_rad: [angle; 6],
            link_velocity_limit_rad_per_s: [velocity; 6],
            motor_angle_limit_rad: core::array::from_fn(|i| n[i] * (angle + 1.0)),
            motor_velocity_limit_rad_per_s: core::array::from_fn(|i| 2.0 * n[i] * velocity),
        },
        plant_link_damping_nm_s_per_rad: Some(core::array::from_fn(|i| arm.joints[i].drive.link_viscous_nm_s_per_rad)),
        supervision: fw_core::Supervision::OFF,
    };
    let timing = Timing { duration_s, sample_period_s: 1.0 / rate, integrator: Integrator::Rk4 { substeps } };
    (config, trajectory, timing)
}
