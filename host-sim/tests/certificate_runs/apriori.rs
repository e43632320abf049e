//! The motor-error hypotheses of the sampled-data term derived from the certified set (issue 12
//! items 1, 6): FF7 and the rigid baseline certified a priori on the loop as it runs, a stated
//! hypothesis below its derived bound refused by `reverify`, saturation proven absent only when the
//! torque bound on the certified set is within the drive limit.

use super::sampled::{f32_loop_as_it_runs, scenario};
use certificate::error_system::{ErrorSystem, desired_along};
use certificate::sdp::{
    MotorErrorBasis, SdpCertificate, SdpError, SdpInitial, SdpOptions, certify_a_priori, check_sdp_run, reverify,
};
use host_sim::controllers::ControllerKind;

/// A short search (the fixed point re-solves at the σ it finds).
pub(super) fn options() -> SdpOptions {
    SdpOptions {
        sigma_grid_per_s: vec![3.0, 10.0, 30.0],
        golden_iterations: 2,
        region_factors: vec![12.0, 4.0],
        ..SdpOptions::default()
    }
}

fn a_priori_on_the_loop_as_it_runs<const M: usize>(name: &str, ff: ControllerKind) {
    let (plant, config, trajectory) = scenario::<M>(name, ff);
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let (rows, desired, sampled, initial) = f32_loop_as_it_runs(&plant, &config, &trajectory, &mut system);
    let duration_s = trajectory.duration_s();
    let cert = certify_a_priori(&system, &desired, &sampled, &initial, &options())
        .unwrap_or_else(|e| panic!("{name} {ff:?}: {e}"));
    let MotorErrorBasis::Derived { derived, iterations, .. } = &cert.motor_error_basis else {
        panic!("{name} {ff:?}: the fixed point did not close: {:?}", cert.motor_error_basis)
    };
    let check = check_sdp_run(&system, &cert, &rows).unwrap_or_else(|e| panic!("{name} {ff:?}: {e}"));
    eprintln!(
        "{name} {ff:?}: {iterations} re-solves, hypotheses {:?}, derived {derived:?}, bound {:.3e} rad, measured {:.3e}, \
         ratio {:.2}, min margin {:.3e}, {} rows",
        cert.motor_error_hypotheses.bounds(),
        cert.ultimate_link_error_bound_rad,
        check.measured_ultimate_link_error_rad,
        check.conservatism_ratio,
        check.min_envelope_margin,
        check.rows_checked
    );
    // The derived bounds hold on the run, at every substep row (they are what the proof uses).
    let worst = |f: &dyn Fn(&certificate::ticks::Tick) -> f64| rows.iter().map(f).fold(0.0, f64::max);
    for i in 0..M {
        let measured = [
            worst(&|t| t.angle_error[M + i].abs()),
            worst(&|t| t.velocity_error[M + i].abs()),
            worst(&|t| t.acceleration_error[M + i].abs()),
        ];
        let bound = [derived.angle_rad[i], derived.velocity_rad_per_s[i], derived.acceleration_rad_per_s2[i]];
        eprintln!("{name} {ff:?} joint {i}: measured |Δθ_m|, |Δθ̇_m|, |Δθ̈_m| {measured:.3?} within derived {bound:.3?}");
        assert!(measured.iter().zip(&bound).all(|(m, b)| m <= b), "{name} {ff:?} joint {i}: {measured:?} vs {bound:?}");
        if let Some(tube) = &derived.link_angle_rad {
            assert!(worst(&|t| t.angle_error[i].abs()) <= tube[i]);
        }
    }
    // The motor-error margins are derived; what else the basis names is the saturation proof.
    let want = if cert.saturation_proven_absent { "a priori" } else { "a posteriori (no sat.)" };
    assert_eq!(cert.basis_label(), want, "{name} {ff:?}: torque bound {:?}", cert.torque_bound_nm);
    assert!(check.hypotheses_hold, "{name} {ff:?}: {check:?}");
    assert!(check.min_envelope_margin >= -1e-9, "{name} {ff:?}: {check:?}");
    assert_eq!(check.rows_checked, 5 * (duration_s / config.sample_period_s).round() as usize);
    reverify(&system, &desired, &sampled, &initial, &cert, &options()).unwrap();
    // A stated hypothesis below its derived bound: refused (the w̄ it implies is smaller, the LMIs
    // still verify, only the fixed-point check can catch it).
    for k in 0..3 {
        let mut wrong: SdpCertificate = cert.clone();
        let h = &mut wrong.motor_error_hypotheses;
        let (stated, bound) = match k {
            0 => (&mut h.angle_rad[0], derived.angle_rad[0]),
            1 => (&mut h.velocity_rad_per_s[0], derived.velocity_rad_per_s[0]),
            _ => (&mut h.acceleration_rad_per_s2[0], derived.acceleration_rad_per_s2[0]),
        };
        *stated = 0.9 * bound;
        let e = reverify(&system, &desired, &sampled, &initial, &wrong, &options());
        assert!(matches!(e, Err(SdpError::Verification(_))), "{name} {ff:?} hypothesis {k}: {e:?}");
    }
}

#[test]
fn spong1_ff7_and_rigid_are_a_priori_on_the_sampled_quantized_delayed_f32_loop() {
    for ff in [ControllerKind::Ff7, ControllerKind::Rigid] {
        a_priori_on_the_loop_as_it_runs::<1>("spong1", ff);
    }
}

/// Saturation is proven absent exactly when the torque bound on the certified set is within the
/// drive limit: not at a limit 10 % below the bound (the basis then names it), yes at 10 % above.
#[test]
fn spong1_ff7_saturation_is_proven_absent_only_within_the_drive_limit() {
    let (plant, mut config, trajectory) = scenario::<1>("spong1", ControllerKind::Ff7);
    let sampled = certificate::testing::short_run_loop(&plant, &config, &trajectory).sampled_data().unwrap();
    let q0 = nalgebra::DVector::zeros(2);
    let certify = |config: &fw_core::Config<1>| {
        let mut system = ErrorSystem::new(&plant, config).unwrap();
        let desired = desired_along(&mut system, &trajectory, 1e-4);
        let initial = SdpInitial::zero(desired.first().map_or(q0.clone(), |d| d.angle.clone()));
        let cert = certify_a_priori(&system, &desired, &sampled, &initial, &options());
        let needs = cert.as_ref().ok().map(|c| certificate::sdp::torque_needed(&system, &desired, c));
        (cert, needs)
    };
    let (cert, needs) = certify(&config);
    let cert = cert.unwrap();
    let needs = needs.unwrap()[0];
    eprintln!("spong1 FF7: the certified set needs {needs:.4} N·m of {} N·m", config.limits.torque_limit_nm[0]);
    assert!(needs > 0.0 && cert.torque_bound_nm == vec![needs]);
    for (factor, proven) in [(0.9, false), (1.1, true)] {
        config.limits.torque_limit_nm[0] = factor * needs;
        let cert = certify(&config).0.unwrap();
        assert!((cert.torque_bound_nm[0] - needs).abs() <= 1e-9 * needs, "{:?}", cert.torque_bound_nm);
        assert_eq!(cert.saturation_proven_absent, proven, "limit {factor} × the bound");
        assert_eq!(cert.basis_reasons().contains(&certificate::sdp::BasisReason::Saturation), !proven);
    }
}
