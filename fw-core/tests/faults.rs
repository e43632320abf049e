//! Each fault class of docs/faults.md in a short deterministic test — its code, joint, safe
//! output, latch and clear — the slew limit's closed form, the validation of every new limit,
//! and the doc table itself against `FaultCode::ALL`.

mod common;
use common::*;
use fw_core::feedforward::FeedforwardOutput;
use fw_core::*;

/// `K_v` of `common::config`: the damping-only safe torque is `−0.05 θ̇_m`.
const KV: f64 = 0.05;
const N: [f64; 2] = [100.0, 80.0];

fn planar(ff: FeedforwardSpec<2>, supervision: Supervision<2>) -> Controller<f64, 2> {
    Config { supervision, ..config(planar2([linear(2.0e4), harmonic()], N), ff) }.validate().unwrap()
}

fn sup() -> Supervision<2> {
    Supervision::OFF
}

/// A consistent measurement at link angles `q` (motor at `N q`, no twist), motor speeds `w`.
fn at(q: [f64; 2], w: [f64; 2]) -> Measurement<f64, 2> {
    Measurement {
        link_angle_rad: q,
        link_velocity_rad_per_s: [w[0] / N[0], w[1] / N[1]],
        motor_angle_rad: [N[0] * q[0], N[1] * q[1]],
        motor_velocity_rad_per_s: w,
    }
}

fn still(q: [f64; 2]) -> Reference<f64, 2> {
    Reference { link_angle_rad: q, link_velocity_rad_per_s: [0.0; 2] }
}

fn damping(w: [f64; 2]) -> [f64; 2] {
    [-KV * w[0], -KV * w[1]]
}

fn fault(code: FaultCode, joint: u8) -> Option<Fault> {
    Some(Fault { code, joint })
}

#[test]
fn motor_encoder_jump_latches_with_zero_torque_on_that_joint_only() {
    let mut c = planar(FeedforwardSpec::Ff7, Supervision { max_motor_step_rad: Some([0.5, 0.5]), ..sup() });
    let r = still([0.1, 0.2]);
    let w = [4.0, -2.0];
    let mut m = at([0.1, 0.2], w);
    // The first sample has nothing to compare with; steps up to the limit pass.
    assert_eq!(c.step(&m, &r).fault, None);
    m.motor_angle_rad[1] += 0.5;
    assert_eq!(c.step(&m, &r).fault, None);
    m.motor_angle_rad[1] += 0.51;
    let out = c.step(&m, &r);
    assert_eq!(out.fault, fault(FaultCode::MotorEncoderJump, 1));
    // Joint 1's encoder (and so its velocity) is not trusted: zero torque there; damping on 0.
    assert_eq!(out.torque_nm, [damping(w)[0], 0.0]);
    assert_eq!(out.feedforward_torque_nm, [0.0; 2]);
    // Latched on the next, steady sample.
    assert_eq!(c.step(&m, &r).fault, fault(FaultCode::MotorEncoderJump, 1));
    // Clearing compares with the last tick's sample: a further jump is refused, the same
    // sample accepted (the new reading becomes the truth).
    let mut jumped = m;
    jumped.motor_angle_rad[0] -= 0.6;
    assert_eq!(
        c.clear_fault(&jumped, &r, &InputAge::FRESH),
        Err(Fault { code: FaultCode::MotorEncoderJump, joint: 0 })
    );
    assert!(c.fault().is_some());
    assert_eq!(c.clear_fault(&m, &r, &InputAge::FRESH), Ok(()));
    assert_eq!(c.fault(), None);
    assert_eq!(c.step(&m, &r).fault, None);
    // After reset there is no previous sample: any first reading is accepted.
    c.reset();
    assert_eq!(c.step(&at([0.3, -0.2], w), &r).fault, None);
}

#[test]
fn the_motor_step_monitor_ignores_link_fields_the_tick_does_not_read() {
    // FF7 and the split's drive side read no link sensors; NaN there (as DESIGN.md allows)
    // must not disarm the motor-encoder monitor.
    let s = Supervision { max_motor_step_rad: Some([0.5, 0.5]), ..sup() };
    let r = still([0.1, 0.2]);
    let mut m = at([0.1, 0.2], [0.0; 2]);
    m.link_angle_rad = [f64::NAN; 2];
    m.link_velocity_rad_per_s = [f64::NAN; 2];
    let mut c = planar(FeedforwardSpec::Ff7, s);
    assert_eq!(c.step(&m, &r).fault, None);
    m.motor_angle_rad[0] += 0.6;
    assert_eq!(c.step(&m, &r).fault, fault(FaultCode::MotorEncoderJump, 0));
    let mut d = planar(FeedforwardSpec::RigidNone, s);
    let ff = FeedforwardOutput {
        motor_angle_desired_rad: m.motor_angle_rad,
        motor_velocity_desired_rad_per_s: [0.0; 2],
        torque_nm: [0.0; 2],
        inexact_mask: 0,
    };
    assert_eq!(d.step_with_feedforward(&m, &ff).fault, None);
    m.motor_angle_rad[1] -= 0.6;
    assert_eq!(d.step_with_feedforward(&m, &ff).fault, fault(FaultCode::MotorEncoderJump, 1));
}

#[test]
fn link_encoder_jump_latches_with_damping_on_every_joint() {
    let ff8 = FeedforwardSpec::Ff8 { r: None };
    let mut c = planar(ff8, Supervision { max_link_step_rad: Some([0.01, 0.02]), ..sup() });
    let r = still([0.1, 0.2]);
    let w = [4.0, -2.0];
    let mut m = at([0.1, 0.2], w);
    assert_eq!(c.step(&m, &r).fault, None);
    m.link_angle_rad[0] += 0.0099;
    assert_eq!(c.step(&m, &r).fault, None);
    m.link_angle_rad[0] -= 0.0099 + 0.0101;
    let out = c.step(&m, &r);
    assert_eq!(out.fault, fault(FaultCode::LinkEncoderJump, 0));
    assert_eq!(out.torque_nm, damping(w));
    assert_eq!(c.step(&m, &r).fault, fault(FaultCode::LinkEncoderJump, 0));
    // The drive side of the split does not read the link sensors: no link monitors there.
    let mut d = planar(ff8, Supervision { max_link_step_rad: Some([0.01, 0.02]), ..sup() });
    let ff = FeedforwardOutput {
        motor_angle_desired_rad: m.motor_angle_rad,
        motor_velocity_desired_rad_per_s: [0.0; 2],
        torque_nm: [0.0; 2],
        inexact_mask: 0,
    };
    assert_eq!(d.step_with_feedforward(&m, &ff).fault, None);
    m.link_angle_rad[1] += 1.0;
    assert_eq!(d.step_with_feedforward(&m, &ff).fault, None);
}

#[test]
fn spring_deflection_beyond_the_rated_range_latches_with_damping() {
    // Rated link-side deflection 0.02 rad: the motor-side limit is N · 0.02 (2.0 and 1.6 rad).
    let phi = [0.02, 0.02];
    let mut c =
        planar(FeedforwardSpec::Ff8 { r: None }, Supervision { max_link_side_deflection_rad: Some(phi), ..sup() });
    let r = still([0.1, 0.2]);
    let w = [1.0, 3.0];
    let mut m = at([0.1, 0.2], w);
    m.motor_angle_rad[1] = N[1] * 0.2 - 1.599; // δ = N θ_l − θ_m = 1.599 < 1.6
    assert_eq!(c.step(&m, &r).fault, None);
    m.motor_angle_rad[1] = N[1] * 0.2 + 1.601; // δ = −1.601
    let out = c.step(&m, &r);
    assert_eq!(out.fault, fault(FaultCode::SpringDeflectionExceeded, 1));
    assert_eq!(out.torque_nm, damping(w));
    // Refused while the twist persists; accepted once it is back in range.
    assert_eq!(
        c.clear_fault(&m, &r, &InputAge::FRESH),
        Err(Fault { code: FaultCode::SpringDeflectionExceeded, joint: 1 })
    );
    assert_eq!(c.step(&m, &r).fault, fault(FaultCode::SpringDeflectionExceeded, 1));
    assert_eq!(c.clear_fault(&at([0.1, 0.2], w), &r, &InputAge::FRESH), Ok(()));
    assert_eq!(c.step(&at([0.1, 0.2], w), &r).fault, None);
}

#[test]
fn motor_overspeed_latches_with_saturated_damping() {
    let mut c = planar(FeedforwardSpec::Ff7, Supervision { max_motor_speed_rad_per_s: Some([150.0, 150.0]), ..sup() });
    let r = still([0.0; 2]);
    assert_eq!(c.step(&at([0.0; 2], [150.0, -150.0]), &r).fault, None);
    let w = [20.0, -150.5];
    let out = c.step(&at([0.0; 2], w), &r);
    assert_eq!(out.fault, fault(FaultCode::MotorOverspeed, 1));
    // Damping opposes the motion, saturated at the 5 N·m limit on the fast joint.
    assert_eq!(out.torque_nm, [-KV * 20.0, 5.0]);
    assert!(out.saturated.contains(1) && !out.saturated.contains(0));
    assert_eq!(
        c.clear_fault(&at([0.0; 2], w), &r, &InputAge::FRESH).map_err(|f| f.code),
        Err(FaultCode::MotorOverspeed)
    );
    assert_eq!(c.clear_fault(&at([0.0; 2], [20.0, -100.0]), &r, &InputAge::FRESH), Ok(()));
}

#[test]
fn stale_measurement_is_an_arm_wide_fault_with_zero_torque() {
    let mut c = planar(FeedforwardSpec::Ff7, Supervision { max_measurement_age_ticks: Some(3), ..sup() });
    let r = still([0.1, 0.2]);
    let m = at([0.1, 0.2], [4.0, -2.0]);
    let age = |k| InputAge { measurement_ticks: k, reference_ticks: 0 };
    assert_eq!(c.step_with_age(&m, &r, &age(3)).fault, None);
    let out = c.step_with_age(&m, &r, &age(4));
    assert_eq!(out.fault, fault(FaultCode::MeasurementStale, 0));
    assert!(FaultCode::MeasurementStale.is_arm_wide());
    assert_eq!(out.fault.unwrap().to_string(), "fault 41 (measurement stale) on all joints");
    // The velocity is as old as the angle: no damping from it, zero torque everywhere.
    assert_eq!(out.torque_nm, [0.0; 2]);
    // A stale measurement hides its values: checked before them (a NaN in it is not blamed).
    let mut d = planar(FeedforwardSpec::Ff7, Supervision { max_measurement_age_ticks: Some(3), ..sup() });
    let mut nan = m;
    nan.motor_angle_rad[0] = f64::NAN;
    assert_eq!(d.step_with_age(&nan, &r, &age(9)).fault, fault(FaultCode::MeasurementStale, 0));
    // Refused while stale, cleared once fresh.
    assert_eq!(c.clear_fault(&m, &r, &age(4)), Err(Fault { code: FaultCode::MeasurementStale, joint: 0 }));
    assert_eq!(c.clear_fault(&m, &r, &age(0)), Ok(()));
    assert_eq!(c.step_with_age(&m, &r, &age(1)).fault, None);
}

#[test]
fn stale_reference_or_feedforward_frame_is_a_watchdog_fault_with_damping() {
    let s = Supervision { max_reference_age_ticks: Some(10), ..sup() };
    let mut c = planar(FeedforwardSpec::Ff7, s);
    let r = still([0.1, 0.2]);
    let w = [4.0, -2.0];
    let m = at([0.1, 0.2], w);
    let age = |k| InputAge { measurement_ticks: 0, reference_ticks: k };
    for k in 0..=10 {
        assert_eq!(c.step_with_age(&m, &r, &age(k)).fault, None, "age {k}");
    }
    let out = c.step_with_age(&m, &r, &age(11));
    assert_eq!(out.fault, fault(FaultCode::ReferenceStale, 0));
    // The measurement is fresh: damping from it.
    assert_eq!(out.torque_nm, damping(w));
    // Latched even when frames come back, until cleared; `step` (fresh inputs) stays latched.
    assert_eq!(c.step(&m, &r).fault, fault(FaultCode::ReferenceStale, 0));
    assert_eq!(c.clear_fault(&m, &r, &age(12)).map_err(|f| f.code), Err(FaultCode::ReferenceStale));
    assert_eq!(c.clear_fault(&m, &r, &age(0)), Ok(()));
    // The split's drive side: the feedforward frame's age is the reference age.
    let mut d = planar(FeedforwardSpec::RigidNone, s);
    let ff = FeedforwardOutput {
        motor_angle_desired_rad: m.motor_angle_rad,
        motor_velocity_desired_rad_per_s: w,
        torque_nm: [0.1, 0.2],
        inexact_mask: 0,
    };
    assert_eq!(d.step_with_feedforward_and_age(&m, &ff, &age(10)).fault, None);
    let out = d.step_with_feedforward_and_age(&m, &ff, &age(11));
    assert_eq!(out.fault, fault(FaultCode::ReferenceStale, 0));
    assert_eq!(out.torque_nm, damping(w));
    assert_eq!(d.clear_fault_with_feedforward(&m, &ff, &age(11)).map_err(|f| f.code), Err(FaultCode::ReferenceStale));
    assert_eq!(d.clear_fault_with_feedforward(&m, &ff, &age(1)), Ok(()));
    assert_eq!(d.step_with_feedforward_and_age(&m, &ff, &age(2)).fault, None);
}

#[test]
fn clear_fault_refuses_the_old_range_faults_while_they_persist() {
    let mut c = planar(FeedforwardSpec::Ff7, sup());
    let r = still([0.1, 0.2]);
    let mut m = at([0.1, 0.2], [4.0, -2.0]);
    m.motor_angle_rad[0] = f64::NAN;
    assert_eq!(c.step(&m, &r).fault, fault(FaultCode::MeasurementNonFinite, 0));
    assert_eq!(c.clear_fault(&m, &r, &InputAge::FRESH), Err(Fault { code: FaultCode::MeasurementNonFinite, joint: 0 }));
    let good = at([0.1, 0.2], [4.0, -2.0]);
    assert_eq!(c.clear_fault(&good, &r, &InputAge::FRESH), Ok(()));
    assert_eq!(c.step(&good, &r).fault, None);
    // Clearing when nothing is latched is a no-op.
    assert_eq!(c.clear_fault(&m, &r, &InputAge::FRESH), Ok(()));
}

#[test]
fn the_slew_limit_ramps_a_torque_step_at_exactly_rate_times_period() {
    // The drive side with θ_m = θ_md and zero velocities: the demand is exactly u_ff.
    let rate = 2_000.0; // N·m/s; period 1e-4 s: 0.2 N·m per tick.
    let s = Supervision { torque_rate_limit_nm_per_s: Some([rate, rate]), ..sup() };
    let mut c = planar(FeedforwardSpec::RigidNone, s);
    let per_tick = rate * 1e-4;
    let m = at([0.0; 2], [0.0; 2]);
    let ff = |u: [f64; 2]| FeedforwardOutput {
        motor_angle_desired_rad: [0.0; 2],
        motor_velocity_desired_rad_per_s: [0.0; 2],
        torque_nm: u,
        inexact_mask: 0,
    };
    // From rest (the slew limit starts at zero torque) to 1.5 N·m on joint 0, −0.3 on joint 1.
    let mut expected = [0.0_f64; 2];
    for k in 1..=10 {
        let out = c.step_with_feedforward(&m, &ff([1.5, -0.3]));
        // The closed form: u_k = min(k · rate · T, U), computed the way the step adds it.
        expected[0] = (expected[0] + per_tick).min(1.5);
        expected[1] = (expected[1] - per_tick).max(-0.3);
        assert_eq!(out.torque_nm, expected, "tick {k}");
        assert!((out.torque_nm[0] - (k as f64 * per_tick).min(1.5)).abs() < 1e-12);
        assert_eq!(out.rate_limited.contains(0), k < 8, "tick {k}");
        assert_eq!(out.rate_limited.contains(1), k < 2, "tick {k}");
        assert!(!out.saturated.any());
    }
    assert_eq!(c.step_with_feedforward(&m, &ff([1.5, -0.3])).torque_nm, [1.5, -0.3]);
    // A step down ramps down the same way; a demand beyond saturation is saturated first.
    let out = c.step_with_feedforward(&m, &ff([-9.0, -0.3]));
    assert_eq!(out.torque_nm[0], 1.5 - per_tick);
    assert!(out.saturated.contains(0) && out.rate_limited.contains(0));
    // Without the limit the same step is immediate.
    let mut free = planar(FeedforwardSpec::RigidNone, sup());
    let out = free.step_with_feedforward(&m, &ff([1.5, -0.3]));
    assert_eq!(out.torque_nm, [1.5, -0.3]);
    assert!(!out.rate_limited.any());
}

#[test]
fn a_fault_is_not_slew_limited_and_the_ramp_resumes_from_the_safe_torque() {
    let s = Supervision { torque_rate_limit_nm_per_s: Some([2_000.0; 2]), ..sup() };
    let mut c = planar(FeedforwardSpec::RigidNone, s);
    let ff = FeedforwardOutput {
        motor_angle_desired_rad: [0.0; 2],
        motor_velocity_desired_rad_per_s: [0.0; 2],
        torque_nm: [1.5, 0.0],
        inexact_mask: 0,
    };
    let m = at([0.0; 2], [0.0; 2]);
    for _ in 0..10 {
        c.step_with_feedforward(&m, &ff);
    }
    let w = [-2.0, 0.0];
    let mut bad = at([0.0; 2], w);
    bad.motor_angle_rad[1] = f64::NAN;
    // Straight to the damping torque (0.1 N·m), not 0.2 N·m per tick down from 1.5.
    assert_eq!(c.step_with_feedforward(&bad, &ff).torque_nm, damping(w));
    c.clear_fault_with_feedforward(&at([0.0; 2], w), &ff, &InputAge::FRESH).unwrap();
    let out = c.step_with_feedforward(&at([0.0; 2], [0.0; 2]), &ff);
    assert_eq!(out.torque_nm[0], damping(w)[0] + 0.2);
}

#[test]
fn monitors_that_never_fire_change_no_output_bit() {
    // Every monitor on, with limits the sequence never reaches, against supervision off: the
    // same outputs to the bit, for FF7 and FF8 in f32 and Q32.
    let slack = Supervision {
        max_motor_step_rad: Some([1e3; 6]),
        max_link_step_rad: Some([1e2; 6]),
        max_link_side_deflection_rad: Some([1.0; 6]),
        max_motor_speed_rad_per_s: Some([2999.0; 6]),
        max_measurement_age_ticks: Some(5),
        max_reference_age_ticks: Some(5),
        torque_rate_limit_nm_per_s: None,
    };
    for ff in [FeedforwardSpec::Ff7, FeedforwardSpec::Ff8 { r: None }] {
        let base = config(puma_like(harmonic()), ff);
        let slack = match ff {
            // FF7 reads no link sensors: no link-side monitors.
            FeedforwardSpec::Ff7 => {
                Supervision { max_link_step_rad: None, max_link_side_deflection_rad: None, ..slack }
            }
            _ => slack,
        };
        compare::<f32>(&base, slack);
        compare::<Q32>(&base, slack);
    }
}

fn compare<S: Real>(base: &Config<6>, slack: Supervision<6>) {
    let mut off: Controller<S, 6> = base.validate().unwrap();
    let mut on: Controller<S, 6> = Config { supervision: slack, ..*base }.validate().unwrap();
    let mut rng = Rng(7);
    let n = base.model.gear_ratio;
    for k in 0..300 {
        let mut m = Measurement::<S, 6>::default();
        let mut r = Reference::<S, 6>::default();
        for i in 0..6 {
            let q = 1.5 * rng.next();
            r.link_angle_rad[i] = S::from_f64(q);
            r.link_velocity_rad_per_s[i] = S::from_f64(2.0 * rng.next());
            m.link_angle_rad[i] = S::from_f64(q + 0.01 * rng.next());
            m.link_velocity_rad_per_s[i] = S::from_f64(2.0 * rng.next());
            m.motor_angle_rad[i] = S::from_f64(n[i] * q + 0.05 * rng.next());
            m.motor_velocity_rad_per_s[i] = S::from_f64(100.0 * rng.next());
        }
        let a = off.step(&m, &r);
        let b = on.step_with_age(&m, &r, &InputAge { measurement_ticks: 5, reference_ticks: k % 6 });
        assert_eq!(a, b, "tick {k}");
    }
}

#[test]
fn every_new_limit_is_validated_with_its_field() {
    let base = config(planar2([linear(2.0e4), harmonic()], N), FeedforwardSpec::Ff8 { r: None });
    let with = |s: Supervision<2>| Config { supervision: s, ..base }.validate::<f32>().err();
    type Setter = fn(&mut Supervision<2>, [f64; 2]);
    let cases: [(Field, Setter); 5] = [
        (Field::MaxMotorStep, |s, v| s.max_motor_step_rad = Some(v)),
        (Field::MaxLinkStep, |s, v| s.max_link_step_rad = Some(v)),
        (Field::MaxLinkSideDeflection, |s, v| s.max_link_side_deflection_rad = Some(v)),
        (Field::MaxMotorSpeed, |s, v| s.max_motor_speed_rad_per_s = Some(v)),
        (Field::TorqueRateLimit, |s, v| s.torque_rate_limit_nm_per_s = Some(v)),
    ];
    for (field, set) in cases {
        let mut s = sup();
        set(&mut s, [1.0, 1.0]);
        assert_eq!(with(s), None, "{field}");
        set(&mut s, [1.0, f64::NAN]);
        assert_eq!(with(s), Some(ConfigError::NonFinite { field, joint: 1 }));
        set(&mut s, [0.0, 1.0]);
        assert_eq!(with(s), Some(ConfigError::NotPositive { field, joint: 0 }));
        set(&mut s, [1.0, 1e-60]);
        assert_eq!(with(s), Some(ConfigError::BelowScalarResolution { field, joint: 1 }));
    }
    // The slew rate is checked as its per-tick step: 1e-5 N·m/s resolves in Q32 (2^-32), its
    // step 1e-9 N·m per tick (4.3 LSB) does not (7 % rounding).
    let slow = Supervision { torque_rate_limit_nm_per_s: Some([1.0, 1e-5]), ..sup() };
    let e = Config { supervision: slow, ..base }.validate::<Q32>().err();
    assert_eq!(e, Some(ConfigError::BelowScalarResolution { field: Field::TorqueRateLimit, joint: 1 }));
    assert!((fw_core::Q32::from_f64(1e-5).to_f64() - 1e-5).abs() < 1e-4 * 1e-5);
    // Link-side monitors need a controller that reads the link sensors.
    for ff in [FeedforwardSpec::RigidNone, FeedforwardSpec::Ff7] {
        let c = Config { feedforward: ff, ..base };
        let link_step = Supervision { max_link_step_rad: Some([0.1; 2]), ..sup() };
        let deflection = Supervision { max_link_side_deflection_rad: Some([0.1; 2]), ..sup() };
        let e = Config { supervision: link_step, ..c }.validate::<f32>().err();
        assert_eq!(e, Some(ConfigError::LinkSensorsNotRead { field: Field::MaxLinkStep }));
        let e = Config { supervision: deflection, ..c }.validate::<f32>().err();
        assert_eq!(e, Some(ConfigError::LinkSensorsNotRead { field: Field::MaxLinkSideDeflection }));
    }
    // Ages are plain tick counts: any value is valid.
    let ages = Supervision { max_measurement_age_ticks: Some(0), max_reference_age_ticks: Some(u32::MAX), ..sup() };
    assert_eq!(with(ages), None);
}

#[test]
fn the_config_blob_refuses_a_supervised_config_instead_of_dropping_it() {
    let base = config(planar2([linear(2.0e4), harmonic()], N), FeedforwardSpec::Ff7);
    let mut buf = [0u8; 4096];
    let len = base.to_blob(&mut buf).unwrap();
    assert_eq!(Config::<2>::from_blob(&buf[..len]).unwrap().supervision, Supervision::OFF);
    let supervised = Config { supervision: Supervision { max_reference_age_ticks: Some(3), ..sup() }, ..base };
    assert_eq!(supervised.to_blob(&mut buf), Err(BlobError::SupervisionNotEncodable));
}

/// The rows of docs/faults.md's fault table: `(code, name)`.
fn doc_table() -> Vec<(u8, String)> {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/faults.md")).unwrap();
    let start = doc.find("<!-- fault-table -->").expect("docs/faults.md marks its fault table");
    doc[start..]
        .lines()
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let code = cells.get(1)?.parse().ok()?;
            Some((code, cells.get(2)?.trim_matches('`').to_string()))
        })
        .collect()
}

#[test]
fn the_fault_table_in_the_docs_is_fault_code_all() {
    let doc = doc_table();
    let code: Vec<(u8, String)> = FaultCode::ALL.iter().map(|c| (c.code(), format!("{c:?}"))).collect();
    assert_eq!(doc, code, "docs/faults.md's table must list FaultCode::ALL, in order, with its names and codes");
}
