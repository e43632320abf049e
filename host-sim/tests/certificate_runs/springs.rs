//! Nonlinear springs in the SDP certificate (issue 13 item 2): spong1 with a harmonic drive whose
//! corners the gravity load crosses is certified on the loop as it runs, with a stated deflection
//! range the run's deflection stays inside; a range the run leaves is caught by the run check.

use super::sampled::run_rows_with;
use certificate::error_system::{ErrorSystem, desired_along};
use certificate::sdp::{
    MotorErrorBasis, SdpInitial, SdpOptions, certify_a_priori, check_sdp_run, deflection_rad, reverify,
};
use certificate::{LoopScalar, ticks};
use fw_core::SpringSpec;
use host_sim::controllers::ControllerKind;
use host_sim::scenario::{Experiment, Scenario};
use plant::closed_loop::Sensors;

/// spong1's 15 kN·m/rad joint as a harmonic drive whose first corner (2 N·m) and second (5 N·m)
/// lie below the arm's 5.9 N·m peak gravity torque.
fn harmonic_drive() -> SpringSpec {
    SpringSpec::HarmonicDrive {
        k1_link_side_nm_per_rad: 15e3,
        k2_link_side_nm_per_rad: 24e3,
        k3_link_side_nm_per_rad: 30e3,
        t1_link_side_nm: 2.0,
        t2_link_side_nm: 5.0,
    }
}

fn options() -> SdpOptions {
    SdpOptions {
        sigma_grid_per_s: vec![3.0, 10.0, 30.0],
        golden_iterations: 2,
        region_factors: vec![12.0, 4.0],
        ..SdpOptions::default()
    }
}

#[test]
fn spong1_with_a_harmonic_drive_is_certified_and_its_deflection_stays_in_the_stated_range() {
    let mut arm = plant::load::load_named("spong1").unwrap();
    arm.joints[0].drive.spring = harmonic_drive();
    let path = host_sim::scenario::scenario_path("spong1");
    for ff in [ControllerKind::Ff7, ControllerKind::Rigid] {
        let mut s = Scenario::from_file(&path).unwrap();
        s.controller.kind = ff;
        let Experiment { plant, config, trajectory, .. } = s.build::<1>(&arm).unwrap();
        let spring = plant.model().springs()[0];
        assert!(!spring.is_linear());
        let mut system = ErrorSystem::new(&plant, &config).unwrap();
        let sensors = Sensors { quantize: true, delay_samples: 1, ..Sensors::default() };
        let mut controller = config.validate::<f32>().unwrap();
        let duration_s = trajectory.duration_s();
        let (rows, held) = run_rows_with(&plant, &config, &trajectory, &mut controller, duration_s, &sensors);
        let rows = ticks::with_hold(ticks::ticks(&mut system, &rows, 1), &held);
        let desired = desired_along(&mut system, &trajectory, 1e-4);
        let sampled =
            certificate::LoopModel::new(&plant, &sensors, config.sample_period_s, LoopScalar::F32, &trajectory)
                .sampled_data()
                .unwrap();
        let t0 = &rows[0];
        let initial = SdpInitial {
            configuration_rad: &t0.desired.angle + &t0.angle_error,
            angle_error: t0.angle_error.clone(),
            velocity_error: t0.velocity_error.clone(),
        };
        let cert = certify_a_priori(&system, &desired, &sampled, &initial, &options())
            .unwrap_or_else(|e| panic!("{ff:?}: {e}"));
        let sector = &cert.springs[0];
        let range = cert.motor_error_hypotheses.deflection_rad.as_ref().unwrap()[0];
        assert_eq!(sector.range_rad, range);
        let measured = rows
            .iter()
            .map(|t| deflection_rad((&t.desired.angle + &t.angle_error).as_slice(), 1, 0, 100.0).abs())
            .fold(0.0, f64::max);
        let check = check_sdp_run(&system, &cert, &rows).unwrap_or_else(|e| panic!("{ff:?}: {e}"));
        eprintln!(
            "spong1 HD {ff:?}: range {range:.4e} rad (sup|δ_d| {:.4e}), k' ∈ {:?}, measured |δ| ≤ {measured:.4e}, \
             bound {:.3e} rad, measured {:.3e}, ratio {:.2}, basis {}, {:?}",
            sector.desired_deflection_rad,
            sector.stiffness_range_nm_per_rad,
            cert.ultimate_link_error_bound_rad,
            check.measured_ultimate_link_error_rad,
            check.conservatism_ratio,
            cert.basis_label(),
            cert.motor_error_basis,
        );
        // The load crosses the first corner: the sector is not the linear one.
        let (lo, hi) = sector.stiffness_range_nm_per_rad;
        assert!(hi > lo * 1.2, "{ff:?}: sector [{lo}, {hi}]");
        assert!(measured <= range, "{ff:?}: deflection {measured} left the range {range}");
        assert_eq!(check.deflection_range_violations, 0);
        assert!(check.hypotheses_hold, "{ff:?}: {check:?}");
        assert!(check.min_envelope_margin >= -1e-9, "{ff:?}: {check:?}");
        if let MotorErrorBasis::Derived { derived, .. } = &cert.motor_error_basis {
            let d = derived.deflection_rad.as_ref().unwrap()[0];
            assert!(measured <= d && d < range, "{ff:?}: measured {measured}, derived {d}, stated {range}");
        }
        reverify(&system, &desired, &sampled, &initial, &cert, &options()).unwrap();
        // A range the run leaves: the run check sees it and the hypotheses fail.
        let mut narrow = cert.clone();
        narrow.motor_error_hypotheses.deflection_rad = Some(vec![0.5 * measured]);
        let narrow_check = check_sdp_run(&system, &narrow, &rows).unwrap();
        assert!(narrow_check.deflection_range_violations > 0 && !narrow_check.hypotheses_hold, "{narrow_check:?}");
    }
}
