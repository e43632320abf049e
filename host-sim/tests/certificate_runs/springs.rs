//! Nonlinear springs in the SDP certificate (issue 13 item 2): spong1 with a harmonic drive whose
//! corners the gravity load crosses is certified on the loop as it runs, with a stated deflection
//! range the run's deflection stays inside; a range the run leaves is caught by the run check.

use super::apriori::options;
use super::sampled::f32_loop_as_it_runs;
use certificate::error_system::ErrorSystem;
use certificate::sdp::{MotorErrorBasis, certify_a_priori, check_sdp_run, deflection_rad, reverify};
use fw_core::SpringSpec;
use host_sim::controllers::ControllerKind;
use host_sim::scenario::{Experiment, Scenario};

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

/// `name` with joint `joint`'s spring replaced by the nonlinear `spring`, under `ff`: certified on the quantized,
/// delayed f32 loop; its stated range holds the run's deflection; a range the run leaves is caught.
fn harmonic_drive_certified<const M: usize>(name: &str, joint: usize, spring: SpringSpec, ff: ControllerKind) {
    let mut arm = plant::load::load_named(name).unwrap();
    arm.joints[joint].drive.spring = spring;
    let mut s = Scenario::from_file(&host_sim::scenario::scenario_path(name)).unwrap();
    s.controller.kind = ff;
    let Experiment { plant, config, trajectory, .. } = s.build::<M>(&arm).unwrap();
    assert!(!plant.model().springs()[joint].is_linear());
    let gear = plant.model().gear_ratio()[joint];
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let (rows, desired, sampled, initial) = f32_loop_as_it_runs(&plant, &config, &trajectory, &mut system);
    let cert = certify_a_priori(&system, &desired, &sampled, &initial, &options())
        .unwrap_or_else(|e| panic!("{name} {ff:?}: {e}"));
    let sector = cert.springs.iter().find(|s| s.joint == joint).expect("a sector for the nonlinear joint");
    let range = cert.motor_error_hypotheses.deflection_rad.as_ref().unwrap()[joint];
    assert_eq!(sector.range_rad, range);
    let measured = rows
        .iter()
        .map(|t| deflection_rad((&t.desired.angle + &t.angle_error).as_slice(), M, joint, gear).abs())
        .fold(0.0, f64::max);
    let check = check_sdp_run(&system, &cert, &rows).unwrap_or_else(|e| panic!("{name} {ff:?}: {e}"));
    eprintln!(
        "{name} nonlinear spring at joint {} {ff:?}: range {range:.4e} rad (sup|δ_d| {:.4e}), k' ∈ {:?}, measured |δ| ≤ {measured:.4e}, \
         bound {:.3e} rad (per joint {:?}), measured {:.3e} ({:?}), ratio {:.2}, basis {}, closed {}, {:.1} s",
        joint + 1,
        sector.desired_deflection_rad,
        sector.stiffness_range_nm_per_rad,
        cert.ultimate_link_error_bound_rad,
        cert.ultimate_joint_error_bound_rad,
        check.measured_ultimate_link_error_rad,
        check.measured_ultimate_joint_error_rad,
        check.conservatism_ratio,
        cert.basis_label(),
        matches!(cert.motor_error_basis, MotorErrorBasis::Derived { .. }),
        cert.solve_time_s,
    );
    // The load crosses the first corner: the sector is not the linear one.
    let (lo, hi) = sector.stiffness_range_nm_per_rad;
    assert!(hi > lo * 1.2, "{name} {ff:?}: sector [{lo}, {hi}]");
    assert!(measured <= range, "{name} {ff:?}: deflection {measured} left the range {range}");
    assert_eq!(check.deflection_range_violations, 0);
    assert!(check.hypotheses_hold, "{name} {ff:?}: {check:?}");
    assert!(check.min_envelope_margin >= -1e-9, "{name} {ff:?}: {check:?}");
    if let MotorErrorBasis::Derived { derived, .. } = &cert.motor_error_basis {
        let d = derived.deflection_rad.as_ref().unwrap()[joint];
        assert!(measured <= d && d < range, "{name} {ff:?}: measured {measured}, derived {d}, stated {range}");
    }
    reverify(&system, &desired, &sampled, &initial, &cert, &options()).unwrap();
    // A range the run leaves: the run check sees it and the hypotheses fail.
    let mut narrow = cert.clone();
    let ranges = narrow.motor_error_hypotheses.deflection_rad.as_mut().unwrap();
    ranges[joint] = 0.5 * measured;
    let narrow_check = check_sdp_run(&system, &narrow, &rows).unwrap();
    assert!(narrow_check.deflection_range_violations > 0 && !narrow_check.hypotheses_hold, "{narrow_check:?}");
}

#[test]
fn spong1_with_a_harmonic_drive_is_certified_and_its_deflection_stays_in_the_stated_range() {
    for ff in [ControllerKind::Ff7, ControllerKind::Rigid] {
        harmonic_drive_certified::<1>("spong1", 0, harmonic_drive(), ff);
    }
}

/// planar2's elbow (10 kN·m/rad, 80:1, 5.9 N·m peak gravity) as a harmonic drive with corners at
/// 1.5 and 4 N·m: FF7 certified (a posteriori where the fixed point does not close, as planar2's
/// linear one), its hypotheses, the deflection range among them, holding on the run.
#[test]
fn planar2_with_a_harmonic_drive_elbow_is_certified_and_its_deflection_stays_in_the_stated_range() {
    let elbow = SpringSpec::HarmonicDrive {
        k1_link_side_nm_per_rad: 10e3,
        k2_link_side_nm_per_rad: 16e3,
        k3_link_side_nm_per_rad: 20e3,
        t1_link_side_nm: 1.5,
        t2_link_side_nm: 4.0,
    };
    harmonic_drive_certified::<2>("planar2", 1, elbow, ControllerKind::Ff7);
}

/// spong1's joint as a hardening cubic `τ = Kφ + K_3φ³` (link side) stiffening by half at the
/// static deflection: certified like the harmonic drive.
#[test]
fn spong1_with_a_cubic_spring_is_certified_and_its_deflection_stays_in_the_stated_range() {
    // φ_static ≈ 5.9 N·m / 15 kN·m/rad = 3.9e-4 rad; 3K_3φ² = K/2 there.
    let cubic =
        SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad: 15e3, cubic_link_side_nm_per_rad3: 3.2e10 };
    harmonic_drive_certified::<1>("spong1", 0, cubic, ControllerKind::Ff7);
}
