//! Validation errors, step robustness (faults, saturation), and the feedback law.

mod common;
use common::*;
use fw_core::feedforward::FeedforwardOutput;
use fw_core::*;
use proptest::prelude::*;

fn planar_config(ff: FeedforwardSpec<2>) -> Config<2> {
    config(planar2([linear(2.0e4), harmonic()], [100.0, 80.0]), ff)
}

#[test]
fn validation_rejects_each_bad_config_with_the_right_error() {
    let ok = planar_config(FeedforwardSpec::Ff8 { r: None });
    assert!(ok.validate::<f32>().is_ok());
    let model = ok.model.validate().unwrap();
    let j = |joint: u8, field: Field| (joint, field);
    let cases: Vec<(Config<2>, ConfigError)> = vec![
        (
            {
                let mut c = ok;
                c.model.gear_ratio[1] = 0.0;
                c
            },
            {
                let (joint, field) = j(1, Field::GearRatio);
                ConfigError::NotPositive { field, joint }
            },
        ),
        (
            {
                let mut c = ok;
                c.model.gear_ratio[0] = f64::NAN;
                c
            },
            ConfigError::NonFinite { field: Field::GearRatio, joint: 0 },
        ),
        (
            {
                let mut c = ok;
                c.model.springs[0] = linear(-5.0);
                c
            },
            ConfigError::NotPositive { field: Field::SpringStiffness, joint: 0 },
        ),
        (
            {
                let mut c = ok;
                c.model.gravity.joints[1].link_mass_kg = -2.0;
                c
            },
            ConfigError::Negative { field: Field::LinkMass, joint: 1 },
        ),
        (
            {
                let mut c = ok;
                c.model.gravity.joints[0].axis = [0.0; 3];
                c
            },
            ConfigError::ZeroAxis { joint: 0 },
        ),
        (
            {
                let mut c = ok;
                c.position_gain_nm_per_rad[1] = -1.0;
                c
            },
            ConfigError::Negative { field: Field::PositionGain, joint: 1 },
        ),
        (
            {
                let mut c = ok;
                c.sample_period_s = 0.0;
                c
            },
            ConfigError::NotPositive { field: Field::SamplePeriod, joint: 0 },
        ),
        (
            {
                let mut c = ok;
                c.velocity_feedback[1] = VelocityFeedbackSpec::Static { gain_nm_s_per_rad: f64::INFINITY };
                c
            },
            ConfigError::NonFinite { field: Field::VelocityGain, joint: 1 },
        ),
        (
            {
                let mut c = ok;
                c.velocity_feedback[0] = VelocityFeedbackSpec::LeadLag {
                    gain_nm_s_per_rad: 0.1,
                    zero_rad_per_s: 10.0,
                    pole_rad_per_s: -3.0,
                };
                c
            },
            ConfigError::NotPositive { field: Field::FilterPole, joint: 0 },
        ),
        (
            {
                let mut c = ok;
                c.limits.torque_limit_nm[0] = 0.0;
                c
            },
            ConfigError::NotPositive { field: Field::TorqueLimit, joint: 0 },
        ),
        (
            {
                let mut c = ok;
                c.limits.link_angle_limit_rad[1] = 5000.0;
                c
            },
            ConfigError::LinkAngleLimitBeyondTrigRange { joint: 1 },
        ),
        (
            {
                let mut c = ok;
                c.plant_link_damping_nm_s_per_rad = Some([0.1, -0.1]);
                c
            },
            ConfigError::Negative { field: Field::LinkDamping, joint: 1 },
        ),
        // Assumption 6.1 with the spring R: R is only semidefinite, K_p = 0 leaves it singular.
        (
            {
                let mut c = ok;
                c.position_gain_nm_per_rad = [0.0, 2.0];
                c
            },
            ConfigError::Assumption61Violated { block: PdBlock::SchurComplement },
        ),
        // Same for FF7, whose analysis uses the same R.
        (
            {
                let mut c = planar_config(FeedforwardSpec::Ff7);
                c.position_gain_nm_per_rad = [2.0, 0.0];
                c
            },
            ConfigError::Assumption61Violated { block: PdBlock::SchurComplement },
        ),
        (
            {
                let mut r = RMatrix::spring_linear_part(&model);
                r.r22[0][0] = -1e3;
                let mut c = ok;
                c.feedforward = FeedforwardSpec::Ff8 { r: Some(r) };
                c
            },
            ConfigError::Assumption61Violated { block: PdBlock::MotorBlock },
        ),
        (
            {
                let mut r = RMatrix::spring_linear_part(&model);
                r.r12[0][1] = 1.0; // without the matching R_21 entry
                let mut c = ok;
                c.feedforward = FeedforwardSpec::Ff8 { r: Some(r) };
                c
            },
            ConfigError::RNotSymmetric { row: 0, col: 3 },
        ),
        (
            {
                let mut r = RMatrix::spring_linear_part(&model);
                r.r12 = [[1.0, 2.0], [2.0, 4.0]];
                r.r21 = [[1.0, 2.0], [2.0, 4.0]];
                let mut c = ok;
                c.feedforward = FeedforwardSpec::Ff8 { r: Some(r) };
                c
            },
            ConfigError::R12Singular { condition_estimate: f64::INFINITY },
        ),
        (
            {
                let mut r = RMatrix::spring_linear_part(&model);
                r.r11[1][1] = f64::NAN;
                let mut c = ok;
                c.feedforward = FeedforwardSpec::Ff8 { r: Some(r) };
                c
            },
            ConfigError::NonFinite { field: Field::RMatrix, joint: 0 },
        ),
    ];
    for (i, (cfg, expected)) in cases.into_iter().enumerate() {
        let got = match cfg.validate::<f32>() {
            Ok(_) => panic!("case {i} accepted, expected {expected:?}"),
            Err(e) => e,
        };
        assert_eq!(got, expected, "case {i}");
        // Every error explains itself.
        assert!(!got.to_string().is_empty());
    }
}

#[test]
fn ill_conditioned_r12_is_rejected_with_its_condition_number() {
    let ok = planar_config(FeedforwardSpec::Ff8 { r: None });
    let model = ok.model.validate().unwrap();
    let mut r = RMatrix::spring_linear_part(&model);
    r.r12 = [[1.0, 1.0], [1.0, 1.0 + 1e-13]];
    r.r21 = r.r12;
    let mut c = ok;
    c.feedforward = FeedforwardSpec::Ff8 { r: Some(r) };
    match c.validate::<f64>().unwrap_err() {
        ConfigError::R12Singular { condition_estimate } => assert!(condition_estimate > 1e12),
        e => panic!("{e}"),
    }
}

#[test]
fn assumption_8_1_is_reported_not_enforced() {
    let mut c = planar_config(FeedforwardSpec::Ff7);
    assert_eq!(c.validate::<f32>().unwrap().report().assumption_8_1, Assumption81::Unknown);
    c.plant_link_damping_nm_s_per_rad = Some([0.5, 0.0]);
    assert_eq!(c.validate::<f32>().unwrap().report().assumption_8_1, Assumption81::FailsNoLinkDamping { joint: 1 });
    c.plant_link_damping_nm_s_per_rad = Some([0.5, 0.2]);
    assert_eq!(c.validate::<f32>().unwrap().report().assumption_8_1, Assumption81::Holds);
}

#[test]
fn feedback_law_is_pd_on_the_motor_state_error() {
    // u = u_ff − K_p (θ_m − θ_md) − K_v (θ̇_m − θ̇_md), with K_p = 2, K_v = 0.05.
    let mut c: Controller<f64, 2> = planar_config(FeedforwardSpec::Ff7).validate().unwrap();
    let r = Reference { link_angle_rad: [0.1, 0.2], link_velocity_rad_per_s: [0.0; 2] };
    let base = c.step(&Measurement::default(), &r);
    let mut m = Measurement { motor_angle_rad: base.motor_angle_desired_rad, ..Measurement::default() };
    m.motor_angle_rad[0] += 0.01;
    m.motor_velocity_rad_per_s[1] = -3.0;
    let out = c.step(&m, &r);
    assert!((out.torque_nm[0] - (out.feedforward_torque_nm[0] - 2.0 * 0.01)).abs() < 1e-12);
    assert!((out.torque_nm[1] - (out.feedforward_torque_nm[1] + 0.05 * 3.0)).abs() < 1e-12);
}

#[test]
fn lead_lag_feedback_runs_the_validated_filter() {
    let mut cfg = planar_config(FeedforwardSpec::RigidNone);
    let spec = VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: 0.05, zero_rad_per_s: 30.0, pole_rad_per_s: 600.0 };
    cfg.velocity_feedback = [spec; 2];
    let mut c: Controller<f64, 2> = cfg.validate().unwrap();
    // A constant velocity error converges to the DC gain K z/p times the error.
    let m = Measurement { motor_velocity_rad_per_s: [1.0, 0.0], ..Measurement::default() };
    let mut u = 0.0;
    for _ in 0..20_000 {
        u = c.step(&m, &Reference::default()).torque_nm[0];
    }
    assert!((u + 0.05 * 30.0 / 600.0).abs() < 1e-9, "{u}");
    assert!((c.report().velocity_passivity_margin_nm_s_per_rad[0] - 0.05 * 30.0 / 600.0).abs() < 1e-12);
}

#[test]
fn saturation_is_applied_and_reported_per_joint() {
    let mut c: Controller<f32, 2> = planar_config(FeedforwardSpec::Ff7).validate().unwrap();
    let m = Measurement { motor_angle_rad: [100.0, 0.0], ..Measurement::default() };
    let out = c.step(&m, &Reference::default());
    assert_eq!(out.torque_nm[0], -5.0);
    assert!(out.saturated.contains(0) && !out.saturated.contains(1));
    assert_eq!(out.fault, None);
}

/// Found by the `config_blob` fuzz target: a torque limit that the scalar rounds up (an `f32`
/// `0.1` is `0.10000000149`; a subnormal `6.1647e-44` rounds up by 1.6e-4) let the saturated
/// torque exceed the configured limit. The limit is now rounded down at validation.
#[test]
fn a_saturated_torque_never_exceeds_the_configured_limit_in_any_scalar() {
    fn saturate<S: Real>(limit: f64) -> f64 {
        let mut config = planar_config(FeedforwardSpec::Ff7);
        config.limits.torque_limit_nm = [limit, limit];
        let mut c: Controller<S, 2> = config.validate().unwrap_or_else(|e| panic!("{limit}: {e}"));
        let m = Measurement { motor_angle_rad: [100.0, -100.0].map(S::from_f64), ..Measurement::default() };
        let out = c.step(&m, &Reference::default());
        assert!(out.saturated.contains(0) && out.saturated.contains(1), "{limit}");
        out.torque_nm.iter().map(|u| u.to_f64().abs()).fold(0.0, f64::max)
    }
    for limit in [0.1, 0.3, 5.0 / 3.0, 7.1] {
        for (name, u) in
            [("f32", saturate::<f32>(limit)), ("f64", saturate::<f64>(limit)), ("Q32", saturate::<Q32>(limit))]
        {
            assert!(u <= limit, "{name}: |u| = {u:e} above the limit {limit:e}");
            assert!(u >= limit * (1.0 - 1e-6), "{name}: |u| = {u:e} far below the limit {limit:e}");
        }
    }
    let subnormal = 6.164734276070412e-44;
    assert!(f64::from(subnormal as f32) > subnormal, "the case rounds up in f32");
    // The largest f32 not above it: one subnormal step (1.4e-45) below the nearest.
    assert_eq!(saturate::<f32>(subnormal), f64::from((subnormal as f32).next_down()));
}

#[test]
fn faults_latch_until_reset_and_the_safe_torque_is_damping_only() {
    let mut c: Controller<f32, 2> = planar_config(FeedforwardSpec::Ff8 { r: None }).validate().unwrap();
    let good = Measurement { motor_velocity_rad_per_s: [10.0, -4.0], ..Measurement::default() };
    let mut bad = good;
    bad.link_angle_rad[1] = f32::NAN;
    let out = c.step(&bad, &Reference::default());
    assert_eq!(out.fault, Some(Fault { code: FaultCode::MeasurementNonFinite, joint: 1 }));
    // Damping only: −K_v θ̇_m on each joint, no feedforward.
    assert_eq!(out.torque_nm, [-0.5, 0.2]);
    assert_eq!(out.feedforward_torque_nm, [0.0; 2]);
    // Still latched on a good sample.
    let out = c.step(&good, &Reference::default());
    assert_eq!(out.fault.map(|f| f.code), Some(FaultCode::MeasurementNonFinite));
    // A bad motor velocity gives zero torque on that joint.
    let mut v_bad = good;
    v_bad.motor_velocity_rad_per_s[0] = f32::INFINITY;
    assert_eq!(c.step(&v_bad, &Reference::default()).torque_nm[0], 0.0);
    c.reset();
    assert_eq!(c.step(&good, &Reference::default()).fault, None);
    // Reference faults and range faults.
    let r = Reference { link_angle_rad: [0.0, 8.0], link_velocity_rad_per_s: [0.0; 2] };
    assert_eq!(c.step(&good, &r).fault, Some(Fault { code: FaultCode::ReferenceOutOfRange, joint: 1 }));
    c.reset();
    let fast = Measurement { motor_velocity_rad_per_s: [5000.0, 0.0], ..good };
    let out = c.step(&fast, &Reference::default());
    assert_eq!(out.fault, Some(Fault { code: FaultCode::MeasurementOutOfRange, joint: 0 }));
    assert_eq!(out.torque_nm[0], 0.0);
}

#[test]
fn the_drive_side_of_the_split_reproduces_the_combined_step() {
    // An FF8 controller, and a rigid-configured one fed FF8's (θ_md, θ̇_md, u_ff) from outside:
    // with a lead/lag C_v (filter state carried across ticks) both must command the same torque.
    let lead_lag =
        VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: 0.05, zero_rad_per_s: 30.0, pole_rad_per_s: 600.0 };
    let mut combined_config = planar_config(FeedforwardSpec::Ff8 { r: None });
    combined_config.velocity_feedback = [lead_lag; 2];
    let drive_config = Config { feedforward: FeedforwardSpec::RigidNone, ..combined_config };
    let mut combined: Controller<f64, 2> = combined_config.validate().unwrap();
    let mut drive: Controller<f64, 2> = drive_config.validate().unwrap();
    for k in 0..200 {
        let t = k as f64 * 1e-3;
        let r = Reference { link_angle_rad: [0.4 * t, -0.2 * t], link_velocity_rad_per_s: [0.4, -0.2] };
        let m = Measurement {
            link_angle_rad: [0.4 * t + 1e-3 * (7.0 * t).sin(), -0.2 * t],
            link_velocity_rad_per_s: [0.41, -0.19],
            motor_angle_rad: [40.0 * t + 0.02 * (5.0 * t).cos(), -16.0 * t + 0.01],
            motor_velocity_rad_per_s: [40.0 + (3.0 * t).sin(), -16.2],
        };
        let want = combined.step(&m, &r);
        let ff = FeedforwardOutput {
            motor_angle_desired_rad: want.motor_angle_desired_rad,
            motor_velocity_desired_rad_per_s: want.motor_velocity_desired_rad_per_s,
            torque_nm: want.feedforward_torque_nm,
            inexact_mask: 0,
        };
        let got = drive.step_with_feedforward(&m, &ff);
        assert_eq!(got.torque_nm, want.torque_nm, "tick {k}");
        assert_eq!(got.fault, None);
    }
}

#[test]
fn an_external_feedforward_out_of_range_is_a_reference_fault() {
    let mut c: Controller<f32, 2> = planar_config(FeedforwardSpec::RigidNone).validate().unwrap();
    let m = Measurement { motor_velocity_rad_per_s: [10.0, -4.0], ..Measurement::default() };
    let ok = FeedforwardOutput {
        motor_angle_desired_rad: [1.0, 2.0],
        motor_velocity_desired_rad_per_s: [0.0; 2],
        torque_nm: [0.1, 0.2],
        inexact_mask: 0,
    };
    assert_eq!(c.step_with_feedforward(&m, &ok).fault, None);
    let far = FeedforwardOutput { motor_angle_desired_rad: [1.0, 2500.0], ..ok };
    let out = c.step_with_feedforward(&m, &far);
    assert_eq!(out.fault, Some(Fault { code: FaultCode::ReferenceOutOfRange, joint: 1 }));
    assert_eq!(out.torque_nm, [-0.5, 0.2]);
    // Latched, as for step.
    assert!(c.step_with_feedforward(&m, &ok).fault.is_some());
    c.reset();
    let nan_torque = FeedforwardOutput { torque_nm: [f32::NAN, 0.0], ..ok };
    assert_eq!(
        c.step_with_feedforward(&m, &nan_torque).fault,
        Some(Fault { code: FaultCode::ReferenceNonFinite, joint: 0 })
    );
}

#[test]
fn ff7_ignores_link_sensors() {
    let mut c: Controller<f32, 2> = planar_config(FeedforwardSpec::Ff7).validate().unwrap();
    let m = Measurement {
        link_angle_rad: [f32::NAN; 2],
        link_velocity_rad_per_s: [f32::INFINITY; 2],
        ..Measurement::default()
    };
    assert!(!c.needs_link_sensors());
    assert_eq!(c.step(&m, &Reference::default()).fault, None);
}

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -10.0f32..10.0,
        2 => -3000.0f32..3000.0,
        1 => proptest::num::f32::ANY,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(f32::MAX),
    ]
}

fn arr6() -> impl Strategy<Value = [f32; 6]> {
    proptest::array::uniform6(any_f32())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// For arbitrary inputs `step` returns a finite torque within the limits, and a fault flag
    /// whenever an input it reads is non-finite or out of range.
    #[test]
    fn step_output_is_finite_and_bounded_or_faulted(
        ql in arr6(), vl in arr6(), qm in arr6(), vm in arr6(), qd in arr6(), vd in arr6(), ff in 0u8..3,
    ) {
        let feedforward = match ff { 0 => FeedforwardSpec::RigidNone, 1 => FeedforwardSpec::Ff7, _ => FeedforwardSpec::Ff8 { r: None } };
        let mut c: Controller<f32, 6> = config(puma_like(harmonic()), feedforward).validate().unwrap();
        let m = Measurement { link_angle_rad: ql, link_velocity_rad_per_s: vl, motor_angle_rad: qm, motor_velocity_rad_per_s: vm };
        let r = Reference { link_angle_rad: qd, link_velocity_rad_per_s: vd };
        for _ in 0..3 {
            let out = c.step(&m, &r);
            for u in out.torque_nm {
                prop_assert!(u.is_finite() && u.abs() <= 5.0);
            }
            let lim = c.limits();
            let bad = |x: &[f32; 6], l: &[f32; 6]| x.iter().zip(l).any(|(v, l)| !v.is_finite() || v.abs() > *l);
            let reads_link = ff == 2;
            let must_fault = bad(&qd, &lim.link_angle_limit_rad) || bad(&vd, &lim.link_velocity_limit_rad_per_s)
                || bad(&qm, &lim.motor_angle_limit_rad) || bad(&vm, &lim.motor_velocity_limit_rad_per_s)
                || (reads_link && (bad(&ql, &lim.link_angle_limit_rad) || bad(&vl, &lim.link_velocity_limit_rad_per_s)));
            prop_assert_eq!(out.fault.is_some(), must_fault);
            if out.fault.is_none() {
                for x in out.feedforward_torque_nm.iter().chain(&out.motor_angle_desired_rad).chain(&out.motor_velocity_desired_rad_per_s) {
                    prop_assert!(x.is_finite());
                }
            }
        }
    }
}
