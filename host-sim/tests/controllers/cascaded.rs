//! The cascaded drive-loop baseline on the shipped spong1 scenario.

use fw_core::{Config, Measurement, Reference};
use host_sim::controllers::ControllerKind;
use host_sim::controllers::cascaded::Cascaded;
use host_sim::scenario::{Scenario, scenario_path};
use plant::closed_loop::Stepper;
use plant::load::load_named;

fn spong1_config() -> Config<1> {
    let arm = load_named("spong1").unwrap();
    Scenario::from_file(&scenario_path("spong1")).unwrap().build::<1>(&arm).unwrap().config
}

#[test]
fn without_integrator_it_is_the_rigid_pd_plus_gravity_feedforward() {
    let config = spong1_config();
    let cascade = Cascaded::<f64, 1>::from_config(&config).unwrap();
    let mut gains = *cascade.gains();
    gains[0].velocity_integral_gain_nm_per_rad = 0.0;
    let mut cascade = cascade.with_gains(gains);
    let mut rigid = Config { feedforward: fw_core::FeedforwardSpec::RigidNone, ..config }.validate::<f64>().unwrap();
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
    let mut s = Scenario::from_file(&scenario_path("spong1")).unwrap();
    s.controller.kind = ControllerKind::Cascaded;
    s.duration_s = Some(8.0);
    let run = s.run(&arm, |_| {}).unwrap();
    let config = spong1_config();
    let model = config.model.validate().unwrap();
    let final_pose = [0.8];
    let g = model.gravity().torques(&final_pose)[0];
    let expected = g.abs() / 15000.0;
    let err = run.summary.final_link_error_rad[0];
    assert!((err - expected).abs() < 0.05 * expected, "final error {err} vs g/K_l = {expected}");
    assert!(run.certificate.is_none() && run.certificate_note.is_some());
}
