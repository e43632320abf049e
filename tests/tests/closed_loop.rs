//! fw-core's f32 controller in closed loop with the single-joint plant.

use fw_core::{Controller, FeedforwardSpec, SpringSpec};
use host_sim::closed_loop::run_single_joint;
use host_sim::demo;

const LINEAR: SpringSpec = SpringSpec::Linear { stiffness_link_side_nm_per_rad: demo::STIFFNESS_LINK_SIDE_NM_PER_RAD };
const HARMONIC: SpringSpec = SpringSpec::HarmonicDrive {
    k1_link_side_nm_per_rad: 1.0e4,
    k2_link_side_nm_per_rad: 1.5e4,
    k3_link_side_nm_per_rad: 1.8e4,
    t1_link_side_nm: 2.0,
    t2_link_side_nm: 6.0,
};

#[test]
fn ff7_and_ff8_remove_the_static_error_the_rigid_baseline_leaves() {
    for spring in [LINEAR, HARMONIC] {
        let rigid = demo::run(spring, FeedforwardSpec::RigidNone, 1.0).unwrap();
        let ff7 = demo::run(spring, FeedforwardSpec::Ff7, 1.0).unwrap();
        let ff8 = demo::run(spring, FeedforwardSpec::Ff8 { r: None }, 1.0).unwrap();
        // At rest FF7/FF8 are exact (gravity and spring compensated): the error converges to 0.
        // The rigid reference leaves the gravity deflection plus the PD's static offset,
        // g/(N K_p) / N + g/K_l ≈ 1.3 mrad at the final pose.
        assert!(rigid.final_link_error_rad > 1e-3, "{rigid:?}");
        assert!(ff7.final_link_error_rad < 1e-5, "{ff7:?}");
        assert!(ff8.final_link_error_rad < 1e-5, "{ff8:?}");
        // During motion the missing inertial terms leave a bounded error, smaller than rigid's.
        for s in [ff7, ff8] {
            assert!(s.max_link_error_rad < 0.8 * rigid.max_link_error_rad, "{s:?} vs {rigid:?}");
            assert!(!s.faulted && s.saturated_fraction == 0.0);
        }
    }
}

#[test]
fn tracking_error_grows_with_trajectory_speed() {
    // Section 8: FF7/FF8 omit M θ̈_d and C θ̇_d, so the ultimate error scales with the desired
    // velocity and acceleration bounds γ_d, γ_dd.
    let errors: Vec<f64> = [0.5, 1.0, 2.0]
        .iter()
        .map(|&speed| demo::run(LINEAR, FeedforwardSpec::Ff7, speed).unwrap().max_link_error_rad)
        .collect();
    assert!(errors[0] < errors[1] && errors[1] < errors[2], "{errors:?}");
    // Acceleration-dominated: doubling speed multiplies the error by roughly four (within 2..6).
    let ratio = errors[2] / errors[1];
    assert!((2.0..6.0).contains(&ratio), "{errors:?}");
}

#[test]
fn f32_and_f64_controllers_give_the_same_closed_loop() {
    let cfg = demo::config(HARMONIC, FeedforwardSpec::Ff8 { r: None });
    let plant = demo::plant(HARMONIC);
    let traj = demo::trajectory(1.0);
    let mut c32: Controller<f32, 1> = cfg.validate().unwrap();
    let mut c64: Controller<f64, 1> = cfg.validate().unwrap();
    let period = 1.0 / demo::CONTROL_RATE_HZ;
    let (a, _) = run_single_joint(&plant, &mut c32, &traj, 2.0, period, 10);
    let (b, _) = run_single_joint(&plant, &mut c64, &traj, 2.0, period, 10);
    let worst = a.iter().zip(&b).map(|(x, y)| (x.link_angle_rad - y.link_angle_rad).abs()).fold(0.0, f64::max);
    assert!(worst < 2e-6, "closed-loop link angle difference f32 vs f64: {worst:e} rad");
}
