//! fw-core's controller in closed loop with host-sim's full plant, built from the shipped URDFs.

use host_sim::controllers::ControllerKind;
use host_sim::scenario::{Experiment, SCENARIOS_DIR, ScalarName, Scenario, run_variant, scenario_path};
use plant::closed_loop::{self, Integrator, Sensors, Timing};
use plant::load::load_named;

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

#[test]
fn ff7_and_ff8_remove_the_static_error_the_rigid_baseline_leaves() {
    for arm in ["spong1", "planar2"] {
        let run = |ff| run_variant(arm, ff, 1.0, |_| {}).unwrap().summary;
        let (rigid, ff7, ff8) = (run(ControllerKind::Rigid), run(ControllerKind::Ff7), run(ControllerKind::Ff8));
        // At rest FF7/FF8 compensate gravity and spring exactly: the final error converges to 0.
        // The rigid reference leaves the spring's gravity deflection plus the PD's static
        // offset g/(N² K_p) (≈ 1.3 mrad on spong1).
        assert!(max(&rigid.final_link_error_rad) > 1e-3, "{arm}: {rigid:?}");
        assert!(max(&ff7.final_link_error_rad) < 1e-5, "{arm}: {ff7:?}");
        assert!(max(&ff8.final_link_error_rad) < 1e-5, "{arm}: {ff8:?}");
        // During motion the missing inertial terms leave a bounded error, smaller than rigid's.
        for s in [&ff7, &ff8] {
            assert!(max(&s.max_link_error_rad) < 0.8 * max(&rigid.max_link_error_rad), "{arm}: {s:?} vs {rigid:?}");
            assert!(s.first_fault.is_none() && max(&s.saturation_time_s) == 0.0);
        }
    }
}

#[test]
fn tracking_error_grows_with_trajectory_speed() {
    // Section 8: FF7/FF8 omit M θ̈_d and C θ̇_d, so the error scales with the desired velocity
    // and acceleration bounds γ_d, γ_dd.
    let errors: Vec<f64> = [0.5, 1.0, 2.0]
        .iter()
        .map(|&speed| {
            max(&run_variant("spong1", ControllerKind::Ff7, speed, |_| {}).unwrap().summary.max_link_error_rad)
        })
        .collect();
    assert!(errors[0] < errors[1] && errors[1] < errors[2], "{errors:?}");
    // Acceleration-dominated: doubling the speed multiplies the error by roughly four.
    let ratio = errors[2] / errors[1];
    assert!((2.0..6.0).contains(&ratio), "{errors:?}");
}

#[test]
fn f32_and_f64_controllers_give_the_same_closed_loop() {
    let path = scenario_path("planar2");
    let mut s = Scenario::from_file(&path).unwrap();
    s.controller.kind = ControllerKind::Ff8;
    s.duration_s = Some(1.5);
    let arm = s.load_arm(path.parent().unwrap()).unwrap();
    let a = s.run(&arm, |_| {}).unwrap();
    s.controller.scalar = ScalarName::F64;
    let b = s.run(&arm, |_| {}).unwrap();
    let worst = (0..a.trace.len().min(b.trace.len()))
        .flat_map(|k| (0..2).map(move |j| (k, j)))
        .map(|(k, j)| (a.trace.link_angle_rad(k, j) - b.trace.link_angle_rad(k, j)).abs())
        .fold(0.0, f64::max);
    assert!(worst < 5e-6, "closed-loop link angle difference f32 vs f64: {worst:e} rad");
}

#[test]
fn quantized_noisy_delayed_sensors_keep_the_loop_stable() {
    let s = Scenario::from_file(&scenario_path("planar2")).unwrap();
    let arm = load_named("planar2").unwrap();
    let Experiment { plant, config, trajectory, mut timing, .. } = s.build::<2>(&arm).unwrap();
    timing.duration_s = 2.5;
    let run = |sensors: Sensors| {
        let mut c: fw_core::Controller<f32, 2> = config.validate().unwrap();
        closed_loop::run(&plant, &mut c, &trajectory, &timing, &sensors, |_| {}).unwrap().1
    };
    let ideal = run(Sensors::default());
    let real = run(Sensors {
        quantize: true,
        angle_noise_rad: 1e-5,
        velocity_noise_rad_per_s: 0.05,
        delay_samples: 1,
        seed: 7,
        ..Sensors::default()
    });
    assert!(real.first_fault.is_none());
    // Same order of tracking error; not identical (the sensors do act).
    let (a, b) = (max(&ideal.max_link_error_rad), max(&real.max_link_error_rad));
    assert!(b < 2.0 * a && (a - b).abs() > 1e-9, "ideal {a}, real {b}");
}

#[test]
fn rk4_at_the_shipped_substeps_matches_the_adaptive_reference() {
    // The step each arm needs: the scenarios' RK4 substeps against Dormand–Prince at rtol 1e-10
    // over the first 0.3 s of the closed loop (FF7, f64 controller so only the plant differs).
    for name in ["spong1", "planar2", "puma6"] {
        let s = Scenario::from_file(&scenario_path(name)).unwrap();
        let arm = load_named(name).unwrap();
        macro_rules! check {
            ($m:literal) => {{
                let Experiment { plant, config, trajectory, mut timing, sensors, .. } = s.build::<$m>(&arm).unwrap();
                timing.duration_s = 0.3;
                let mut c1: fw_core::Controller<f64, $m> = config.validate().unwrap();
                let (fixed, _) = closed_loop::run(&plant, &mut c1, &trajectory, &timing, &sensors, |_| {}).unwrap();
                let mut c2: fw_core::Controller<f64, $m> = config.validate().unwrap();
                let reference_timing =
                    Timing { integrator: Integrator::Dopri54 { rtol: 1e-10, atol: 1e-12 }, ..timing };
                let (adaptive, _) =
                    closed_loop::run(&plant, &mut c2, &trajectory, &reference_timing, &sensors, |_| {}).unwrap();
                let worst = fixed
                    .iter()
                    .zip(&adaptive)
                    .flat_map(|(a, b)| (0..$m).map(move |j| (a.link_angle_rad[j] - b.link_angle_rad[j]).abs()))
                    .fold(0.0, f64::max);
                assert!(
                    worst < 1e-7,
                    "{name}: RK4 at {:?} differs from the reference by {worst:e} rad",
                    timing.integrator
                );
            }};
        }
        match arm.joint_count() {
            1 => check!(1),
            2 => check!(2),
            6 => check!(6),
            n => panic!("{n}"),
        }
    }
}

#[test]
fn firmware_arm_models_are_the_exported_current_ones() {
    // boards/board-common/src/arms/*.rs must equal `host-sim export` of the shipped arms.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../boards/board-common/src/arms");
    for name in ["spong1", "planar2", "puma6"] {
        let arm = load_named(name).unwrap();
        let expected = host_sim::export::rust_source(&arm).unwrap();
        let file = dir.join(format!("{name}.rs"));
        let found = std::fs::read_to_string(&file).unwrap();
        assert!(
            found == expected,
            "{} is out of date: run `cargo run -p host-sim -- export {name} --out {}`",
            file.display(),
            file.display()
        );
    }
    // And they are the models the plant uses.
    assert_eq!(board_common::arms::puma6::ARM_MODEL, load_named("puma6").unwrap().arm_model_spec::<6>().unwrap());
}

#[test]
fn every_shipped_scenario_builds_and_runs_briefly() {
    for entry in std::fs::read_dir(SCENARIOS_DIR).unwrap() {
        let path = entry.unwrap().path();
        let mut s = Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        s.duration_s = Some(0.05);
        // A fault example injects later than 0.05 s (host-sim/tests/faults.rs runs it whole):
        // here it runs healthy, its supervision on, and must not fault.
        s.faults = None;
        let arm = s.load_arm(path.parent().unwrap()).unwrap();
        let run = s.run(&arm, |_| {}).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(run.summary.first_fault.is_none(), "{}", path.display());
    }
}

#[test]
fn link_sensors_are_optional_for_ff7_and_required_for_ff8() {
    let path = scenario_path("planar2");
    let mut s = Scenario::from_file(&path).unwrap();
    s.duration_s = Some(0.2);
    s.sensors.link_sensors = false;
    let arm = s.load_arm(path.parent().unwrap()).unwrap();
    let run = s.run(&arm, |_| {}).unwrap();
    assert!(run.summary.first_fault.is_none());
    s.controller.kind = ControllerKind::Ff8;
    let e = s.run(&arm, |_| {}).unwrap_err().to_string();
    assert!(e.contains("link_sensors"), "{e}");
}
