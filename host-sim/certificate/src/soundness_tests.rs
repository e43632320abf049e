//! Issue 12's soundness fixes on planar2 (the certificate crate's own fixture): linear springs
//! decided from the law, a model mismatch refused, the sample period taken from the run.

use crate::error_system::{ErrorSystem, FeedforwardKind, NotApplicable, desired_along, model_mismatch};
use crate::paper::constants::{Knowledge, configuration_bounds};
use crate::sdp::{SdpError, SdpInitial, SdpOptions, certify, disturbance_and_velocity_bounds};
use crate::testing::{planar2_scenario, short_run};
use crate::{CertifyError, Options, certify_run};
use fw_core::SpringSpec;
use plant::plant::Plant;

/// The harmonic drive: K1 = 54 kN·m/rad, T1 = 29 N·m at N = 120, first corner beyond
/// 0.05 motor-rad.
fn late_corner() -> SpringSpec {
    SpringSpec::HarmonicDrive {
        k1_link_side_nm_per_rad: 54e3,
        k2_link_side_nm_per_rad: 67e3,
        k3_link_side_nm_per_rad: 86e3,
        t1_link_side_nm: 29.0,
        t2_link_side_nm: 108.0,
    }
}

#[test]
fn a_harmonic_drive_with_a_late_corner_is_not_taken_for_a_linear_spring_it_gets_a_stated_range_and_sector() {
    let mut arm = plant::load::load_named("planar2").unwrap();
    arm.joints[1].drive.gear_ratio = 120.0;
    arm.joints[1].drive.spring = late_corner();
    let plant = Plant::<2>::new(&arm).unwrap();
    let (_, mut config, trajectory) = planar2_scenario(FeedforwardKind::Ff7);
    config.model = arm.arm_model_spec::<2>().unwrap();
    config.limits.motor_angle_limit_rad[1] = 120.0 * (config.limits.link_angle_limit_rad[1] + 1.0);
    config.limits.motor_velocity_limit_rad_per_s[1] = 240.0 * config.limits.link_velocity_limit_rad_per_s[1];
    let spring = plant.model().springs()[1];
    // What the old sampled test saw: no remainder at ±1e-3 and ±0.05 rad.
    assert!([-0.05, -1e-3, 1e-3, 0.05].iter().all(|d| spring.nonlinear_remainder(*d).0 == 0.0));
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let desired = desired_along(&mut system, &trajectory, 1e-2);
    // Not taken for linear: the SDP states a deflection range for joint 2 (and none for joint 1),
    // and its sector is that of the law over the range (zero width inside the linear part).
    let (w_bar, _) = disturbance_and_velocity_bounds(
        &system,
        &desired,
        &crate::sampled::SampledData::continuous(2),
        &SdpOptions::default(),
    )
    .unwrap();
    assert!(w_bar.iter().all(|w| w.is_finite()));
    let initial = SdpInitial::zero(desired[0].angle.clone());
    let setup_ranges = |options: &SdpOptions| {
        let cert = certify(&system, &desired, &crate::sampled::SampledData::continuous(2), &initial, options)
            .unwrap_or_else(|e| panic!("{e}"));
        let ranges = cert.motor_error_hypotheses.deflection_rad.clone().expect("a nonlinear spring states a range");
        (cert, ranges)
    };
    let (cert, ranges) = setup_ranges(&SdpOptions::default());
    assert!(ranges[0].is_infinite() && ranges[1].is_finite() && ranges[1] > 0.0, "{ranges:?}");
    assert_eq!(cert.springs.len(), 1);
    let sector = &cert.springs[0];
    assert_eq!(sector.joint, 1);
    assert_eq!(sector.stiffness_range_nm_per_rad, spring.stiffness_range_nm_per_rad(sector.range_rad));
    assert!(cert.assumptions.iter().any(|a| a.contains("stated deflection range")), "{:?}", cert.assumptions);
    // A range reaching past the first corner widens the sector and adds its box parameter.
    let wide = SdpOptions {
        motor_error_hypotheses: Some(crate::sdp::MotorErrorBounds {
            deflection_rad: Some(vec![f64::INFINITY, 2.0 * spring.linear_range_rad()]),
            ..cert.motor_error_hypotheses.bounds()
        }),
        ..SdpOptions::default()
    };
    match certify(&system, &desired, &crate::sampled::SampledData::continuous(2), &initial, &wide) {
        Ok(c) => {
            let (lo, hi) = c.springs[0].stiffness_range_nm_per_rad;
            assert!(hi > lo, "[{lo}, {hi}]");
            assert!(c.parameters.iter().any(|p| p.starts_with("κ̄2")), "{:?}", c.parameters);
        }
        Err(e) => assert!(matches!(e, SdpError::Infeasible { .. }), "{e}"),
    }
    // The paper certificate states a finite deflection range for that joint (checked along the
    // run), and none for the linear one.
    let c = crate::coordinates::Coordinates::link_side(plant.model().gear_ratio());
    let range = configuration_bounds(&system, &c, 8).deflection_range_rad;
    assert!(range[1].is_finite() && range[1] > 0.0, "{range:?}");
    assert!(range[0].is_infinite(), "{range:?}");
}

#[test]
fn a_plant_whose_link_2_is_10_percent_heavier_than_the_model_is_refused() {
    let (plant, config, trajectory) = planar2_scenario(FeedforwardKind::Ff7);
    assert_eq!(model_mismatch(&plant, &config), Ok(()));
    let mut arm = plant::load::load_named("planar2").unwrap();
    arm.joints[1].link.mass_kg *= 1.1;
    let heavy = Plant::<2>::new(&arm).unwrap();
    let want = NotApplicable::ModelMismatch { field: "link_mass_kg", joint: Some(1) };
    assert_eq!(ErrorSystem::new(&heavy, &config).unwrap_err(), want);
    let trace = short_run(&heavy, &config, &trajectory, 0.05);
    let options = Options { points_per_joint: 8, search_points_per_joint: 4, scaling_search_rounds: 0, sdp: true };
    assert_eq!(
        certify_run(&heavy, &config, &trace, &crate::testing::short_run_loop(&heavy, &config, &trajectory), &options)
            .unwrap_err(),
        CertifyError::NotApplicable(want)
    );
    // Every other field of the model is compared too, and named.
    let refused = |edit: &dyn Fn(&mut plant::arm::Arm)| {
        let mut arm = plant::load::load_named("planar2").unwrap();
        edit(&mut arm);
        model_mismatch(&Plant::<2>::new(&arm).unwrap(), &config).unwrap_err()
    };
    let field = |e: NotApplicable| match e {
        NotApplicable::ModelMismatch { field, joint } => (field, joint),
        e => panic!("{e}"),
    };
    assert_eq!(field(refused(&|a| a.joints[0].drive.gear_ratio *= 1.01)), ("gear_ratio", Some(0)));
    assert_eq!(
        field(refused(&|a| a.joints[1].drive.spring = SpringSpec::Linear { stiffness_link_side_nm_per_rad: 1e3 })),
        ("springs", Some(1))
    );
    assert_eq!(field(refused(&|a| a.joints[1].link.com_m[0] += 1e-3)), ("link_com_m", Some(1)));
    assert_eq!(field(refused(&|a| a.joints[1].drive.rotor_mass_kg *= 1.1)), ("rotor_mass_kg", Some(1)));
    assert_eq!(field(refused(&|a| a.joints[1].origin_xyz_m[0] += 0.01)), ("origin_xyz_m", Some(1)));
    assert_eq!(
        field(refused(&|a| a.joints[0].drive.link_viscous_nm_s_per_rad *= 2.0)),
        ("plant_link_damping_nm_s_per_rad", Some(0))
    );
    assert_eq!(field(refused(&|a| a.gravity_m_per_s2[1] += 0.1)), ("gravity_m_per_s2", None));
}

#[test]
fn the_run_states_its_own_sample_rate_and_a_trace_at_another_rate_is_refused() {
    let (plant, mut config, trajectory) = planar2_scenario(FeedforwardKind::Ff8);
    config.sample_period_s = 1e-3;
    let trace = short_run(&plant, &config, &trajectory, 0.05);
    let options = Options { points_per_joint: 8, search_points_per_joint: 4, scaling_search_rounds: 0, sdp: false };
    let run =
        certify_run(&plant, &config, &trace, &crate::testing::short_run_loop(&plant, &config, &trajectory), &options)
            .unwrap();
    assert_eq!(run.sample_period_s, 1e-3);
    assert_eq!(run.knowledge, Knowledge::APosteriori);
    let text = crate::report::assumptions([&run]);
    assert!(text.contains("run's 1 kHz") && !text.contains("10 kHz"), "{text}");
    let lines = crate::report::lines("planar2", &run);
    assert!(lines.lines().all(|l| l.contains(" a posteriori ")), "{lines}");
    // The same trace claimed for a 10 kHz controller.
    config.sample_period_s = 1e-4;
    match certify_run(&plant, &config, &trace, &crate::testing::short_run_loop(&plant, &config, &trajectory), &options)
        .unwrap_err()
    {
        CertifyError::NotApplicable(NotApplicable::SamplePeriodMismatch { config_s, trace_s }) => {
            assert_eq!(config_s, 1e-4);
            assert!((trace_s - 1e-3).abs() < 1e-12, "{trace_s}");
        }
        e => panic!("{e}"),
    }
}
