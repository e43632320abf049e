//! The fixed-point controller (`Q32` = `I32F32`): its arithmetic against the `fixed` crate's,
//! saturation at every boundary, panic freedom for arbitrary bit patterns, and its distance to
//! the `f32` and `f64` steps for inputs inside the documented ranges.

mod common;
use common::*;
use fixed::types::{I16F16, I32F32};
use fw_core::fixed_point::{div_q16_bits, div_q32_bits, mul_q16_bits, mul_q32_bits};
use fw_core::*;
use proptest::prelude::*;

/// Raw bits that exercise both paths of the Q32 kernels: anywhere in `i64`, small (`|x| < 2^47`,
/// the fast path), near the rails, and the rails themselves.
fn q32_bits() -> impl Strategy<Value = i64> {
    prop_oneof![
        any::<i64>(),
        -(1i64 << 47)..(1i64 << 47),
        -(1i64 << 40)..(1i64 << 40),
        -(1i64 << 33)..(1i64 << 33),
        Just(i64::MIN),
        Just(i64::MAX),
        Just(0i64),
        Just(1i64),
        Just(-1i64),
        Just(1i64 << 47),
        Just(-(1i64 << 47)),
        Just((1i64 << 47) - 1),
        Just(-(1i64 << 47) - 1),
        (i64::MAX - 1000)..=i64::MAX,
        i64::MIN..(i64::MIN + 1000),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    /// The hand-written kernels are the `fixed` crate's saturating product and quotient, bit for
    /// bit (the quotient where `checked_div` is defined; otherwise the rail of its sign).
    #[test]
    fn q32_multiply_and_divide_are_the_fixed_crates(a in q32_bits(), b in q32_bits()) {
        let (x, y) = (I32F32::from_bits(a), I32F32::from_bits(b));
        prop_assert_eq!(mul_q32_bits(a, b), x.saturating_mul(y).to_bits());
        let expected = match x.checked_div(y) {
            Some(q) => q.to_bits(),
            None if a == 0 => 0,
            None if (a < 0) != (b < 0) => i64::MIN,
            None => i64::MAX,
        };
        prop_assert_eq!(div_q32_bits(a, b), expected);
    }

    #[test]
    fn q16_multiply_and_divide_are_the_fixed_crates(a in any::<i32>(), b in any::<i32>()) {
        let (x, y) = (I16F16::from_bits(a), I16F16::from_bits(b));
        prop_assert_eq!(mul_q16_bits(a, b), x.saturating_mul(y).to_bits());
        let expected = match x.checked_div(y) {
            Some(q) => q.to_bits(),
            None if a == 0 => 0,
            None if (a < 0) != (b < 0) => i32::MIN,
            None => i32::MAX,
        };
        prop_assert_eq!(div_q16_bits(a, b), expected);
    }
}

fn q(x: f64) -> Q32 {
    Q32::from_f64(x)
}

fn feedforward<const M: usize>(k: u8) -> FeedforwardSpec<M> {
    match k {
        0 => FeedforwardSpec::RigidNone,
        1 => FeedforwardSpec::Ff7,
        _ => FeedforwardSpec::Ff8 { r: None },
    }
}

fn bits6() -> impl Strategy<Value = [i64; 6]> {
    proptest::array::uniform6(q32_bits())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    /// Any bit pattern at all — rails, values far outside the limits, anything — gives a torque
    /// within the limits and a fault exactly when an input the step reads is at a rail ("not
    /// finite") or beyond its limit. (Debug builds check every integer operation for overflow.)
    #[test]
    fn fixed_step_never_panics_and_stays_bounded_for_any_bit_pattern(
        ql in bits6(), vl in bits6(), qm in bits6(), vm in bits6(), qd in bits6(), vd in bits6(), ff in 0u8..3,
        spring in 0usize..3,
    ) {
        let mut c: Controller<Q32, 6> =
            config(puma_like(all_springs()[spring]), feedforward(ff)).validate().unwrap();
        let b = |x: [i64; 6]| x.map(Q32::from_bits);
        let m = Measurement { link_angle_rad: b(ql), link_velocity_rad_per_s: b(vl), motor_angle_rad: b(qm), motor_velocity_rad_per_s: b(vm) };
        let r = Reference { link_angle_rad: b(qd), link_velocity_rad_per_s: b(vd) };
        let lim = *c.limits();
        let bad = |x: &[i64; 6], l: &[Q32; 6]| x.iter().zip(l).any(|(v, l)| {
            let v = Q32::from_bits(*v);
            !v.is_finite() || v.abs() > *l
        });
        let must_fault = bad(&qd, &lim.link_angle_limit_rad) || bad(&vd, &lim.link_velocity_limit_rad_per_s)
            || bad(&qm, &lim.motor_angle_limit_rad) || bad(&vm, &lim.motor_velocity_limit_rad_per_s)
            || (ff == 2 && (bad(&ql, &lim.link_angle_limit_rad) || bad(&vl, &lim.link_velocity_limit_rad_per_s)));
        for _ in 0..3 {
            let out = c.step(&m, &r);
            for (u, l) in out.torque_nm.iter().zip(&lim.torque_limit_nm) {
                prop_assert!(u.abs() <= *l);
            }
            prop_assert_eq!(out.fault.is_some(), must_fault);
            prop_assert_eq!(out.feedforward_inexact, JointMask(0));
        }
    }
}

/// The documented input ranges of the agreement test (the configured limits of
/// `common::config`: |θ_l| ≤ 7 rad, |θ̇_l| ≤ 20 rad/s, |θ_m| ≤ 2000 rad, |θ̇_m| ≤ 3000 rad/s),
/// sampled where the controller is not simply saturated: motor states within a spring twist of
/// `N θ_l` (motor-side deflection ±0.3 rad, its rate ±50 rad/s), references within 0.05 rad and
/// 1 rad/s of the measured link.
#[derive(Clone, Copy, Debug)]
struct Tick<const M: usize> {
    link_angle_rad: [f64; M],
    link_velocity_rad_per_s: [f64; M],
    twist_rad: [f64; M],
    twist_rate_rad_per_s: [f64; M],
    reference_offset_rad: [f64; M],
    reference_rate_offset_rad_per_s: [f64; M],
}

fn tick<const M: usize>() -> impl Strategy<Value = Tick<M>> {
    let a = |r: f64| proptest::array::uniform::<_, M>(-r..r);
    (a(7.0), a(20.0), a(0.3), a(50.0), a(0.05), a(1.0)).prop_map(|(ql, vl, tw, twr, ro, rro)| Tick {
        link_angle_rad: ql,
        link_velocity_rad_per_s: vl,
        twist_rad: tw,
        twist_rate_rad_per_s: twr,
        reference_offset_rad: ro,
        reference_rate_offset_rad_per_s: rro,
    })
}

fn io<S: Real, const M: usize>(n: &[f64; M], t: &Tick<M>) -> (Measurement<S, M>, Reference<S, M>) {
    let ql = t.link_angle_rad;
    let vl = t.link_velocity_rad_per_s;
    let c = |v: [f64; M]| v.map(S::from_f64);
    (
        Measurement {
            link_angle_rad: c(ql),
            link_velocity_rad_per_s: c(vl),
            motor_angle_rad: c(core::array::from_fn(|i| n[i] * ql[i] + t.twist_rad[i])),
            motor_velocity_rad_per_s: c(core::array::from_fn(|i| n[i] * vl[i] + t.twist_rate_rad_per_s[i])),
        },
        Reference {
            link_angle_rad: c(core::array::from_fn(|i| (ql[i] + t.reference_offset_rad[i]).clamp(-7.0, 7.0))),
            link_velocity_rad_per_s: c(core::array::from_fn(|i| {
                (vl[i] + t.reference_rate_offset_rad_per_s[i]).clamp(-20.0, 20.0)
            })),
        },
    )
}

/// The stated bound of the fixed-point step's arithmetic error, N·m: `|u_Q32 − u_f64|` with the
/// `f64` step fed the same (Q32-representable) inputs.
const Q32_TORQUE_BOUND_NM: f64 = 1e-6;

/// The stated bound of `|u_f32 − u_f64|` for the same inputs, derived from `f32`'s unit roundoff
/// `u = 2^-24`. The motor state is rounded at `|θ_m| ≤ N θ_l,max + 0.3`, `|θ̇_m| ≤ N θ̇_l,max + 50`,
/// and the position and velocity errors are differences of such numbers: `8u (K_p |θ_m| + K_v |θ̇_m|)`.
/// FF8 also reads the deflection `δ = N θ_l − θ_m`, a difference of numbers near `N θ_l,max`,
/// so `Δδ ≤ 4u N θ_l,max`; through the spring's remainder that moves `θ_md` by
/// `N (k'max − K) Δδ / (K N)` and `θ̇_md` by `N k''max |δ̇|max Δδ / (K N)` — the second term
/// dominates at a harmonic-drive corner (`k''` ≈ 200 N·m/rad² there).
fn f32_torque_bound_nm<const M: usize>(cfg: &Config<M>) -> f64 {
    let (kp, kv) = (2.0, 0.05); // common::config
    let u = f64::from(f32::EPSILON) / 2.0;
    let model = cfg.model.validate().unwrap();
    let mut bound = 0.0f64;
    for i in 0..M {
        let n = cfg.model.gear_ratio[i];
        let motor = 8.0 * u * (kp * (n * 7.0 + 0.3) + kv * (n * 20.0 + 50.0));
        let law = &model.springs()[i];
        let k0 = law.stiffness_at_zero_nm_per_rad();
        let (mut slope_excess, mut curvature) = (0.0f64, 0.0f64);
        for j in -5000..=5000 {
            let d = j as f64 * 1e-4; // |δ| ≤ 0.5 rad covers the ±0.3 rad twist plus gravity
            let h = 1e-7;
            slope_excess = slope_excess.max((law.stiffness_nm_per_rad(d) - k0).abs());
            curvature =
                curvature.max(((law.stiffness_nm_per_rad(d + h) - law.stiffness_nm_per_rad(d - h)) / (2.0 * h)).abs());
        }
        let dd = 4.0 * u * n * 7.0;
        let ff8 = if matches!(cfg.feedforward, FeedforwardSpec::Ff8 { .. }) {
            (kp * slope_excess + kv * curvature * 50.0) * dd / k0
        } else {
            0.0
        };
        bound = bound.max(motor + ff8);
    }
    bound
}

/// Worst differences over three steps from one tick, on fresh controllers of each scalar (the
/// filter state and FF7's warm start evolve alike).
#[derive(Clone, Copy, Debug, Default)]
struct Distances {
    /// `|u_Q32 − u_f64|`, the `f64` step fed the Q32-rounded inputs: arithmetic only.
    q32_f64: f64,
    /// `|u_f32 − u_f64|` on the same inputs.
    f32_f64: f64,
    /// `|u_Q32 − u_f32|`: what the issue asks to bound.
    q32_f32: f64,
}

fn distances<const M: usize>(cfg: &Config<M>, t: &Tick<M>) -> Distances {
    let n = cfg.model.gear_ratio;
    let mut cq: Controller<Q32, M> = cfg.validate().unwrap();
    let mut c32: Controller<f32, M> = cfg.validate().unwrap();
    let mut c64: Controller<f64, M> = cfg.validate().unwrap();
    let mut c64q: Controller<f64, M> = cfg.validate().unwrap();
    let (mq, rq) = io::<Q32, M>(&n, t);
    let (m32, r32) = io::<f32, M>(&n, t);
    let (m64, r64) = io::<f64, M>(&n, t);
    let back = |v: [Q32; M]| v.map(Q32::to_f64);
    let m64q = Measurement {
        link_angle_rad: back(mq.link_angle_rad),
        link_velocity_rad_per_s: back(mq.link_velocity_rad_per_s),
        motor_angle_rad: back(mq.motor_angle_rad),
        motor_velocity_rad_per_s: back(mq.motor_velocity_rad_per_s),
    };
    let r64q = Reference {
        link_angle_rad: back(rq.link_angle_rad),
        link_velocity_rad_per_s: back(rq.link_velocity_rad_per_s),
    };
    let mut d = Distances::default();
    for _ in 0..3 {
        let (oq, o32, o64, o64q) =
            (cq.step(&mq, &rq), c32.step(&m32, &r32), c64.step(&m64, &r64), c64q.step(&m64q, &r64q));
        assert!(oq.fault.is_none() && o32.fault.is_none() && o64.fault.is_none());
        assert_eq!(oq.feedforward_inexact, JointMask(0));
        for i in 0..M {
            let (uq, u32_) = (oq.torque_nm[i].to_f64(), f64::from(o32.torque_nm[i]));
            d.q32_f64 = d.q32_f64.max((uq - o64q.torque_nm[i]).abs());
            d.f32_f64 = d.f32_f64.max((u32_ - o64.torque_nm[i]).abs());
            d.q32_f32 = d.q32_f32.max((uq - u32_).abs());
        }
    }
    d
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Inside the documented ranges the fixed-point step's arithmetic is within 1e-6 N·m of
    /// `f64`, and the fixed-point step is within that plus the `f32` step's own rounding of the
    /// `f32` step — for every spring law and feedforward, on one, two and six joints.
    #[test]
    fn inside_the_documented_ranges_q32_is_within_the_stated_bound_of_f32_and_f64(
        t1 in tick::<1>(), t2 in tick::<2>(), t6 in tick::<6>(), ff in 0u8..3, spring in 0usize..3,
    ) {
        let s = all_springs()[spring];
        let single = config(single_link(s, 100.0), feedforward(ff));
        let planar = config(planar2([linear(2.0e4), s], [100.0, 80.0]), feedforward(ff));
        let puma = config(puma_like(s), feedforward(ff));
        for (d, bound) in [
            (distances(&single, &t1), f32_torque_bound_nm(&single)),
            (distances(&planar, &t2), f32_torque_bound_nm(&planar)),
            (distances(&puma, &t6), f32_torque_bound_nm(&puma)),
        ] {
            prop_assert!(d.q32_f64 <= Q32_TORQUE_BOUND_NM, "{d:?}");
            prop_assert!(d.f32_f64 <= bound, "{d:?} vs {bound:e}");
            // The fixed-point step differs from the f32 step by the f32 step's own error, plus
            // the fixed-point error and the effect of the inputs' Q32 rounding (≤ 2^-33 rad,
            // amplified at a harmonic-drive corner to ~2e-6 N·m): at most 4e-6 N·m more.
            prop_assert!(d.q32_f32 <= d.f32_f64 + 4.0 * Q32_TORQUE_BOUND_NM, "{d:?}");
        }
    }
}

fn single_config() -> Config<1> {
    config(single_link(linear(1.5e4), 100.0), FeedforwardSpec::Ff8 { r: None })
}

#[test]
fn every_input_limit_is_inclusive_and_one_lsb_beyond_faults() {
    let cfg = single_config();
    let lsb = Q32::from_bits(1);
    // Measurement/reference fields in step order, with their limits and fault codes.
    type Set = fn(&mut Measurement<Q32, 1>, &mut Reference<Q32, 1>, Q32);
    let cases: [(Set, f64, FaultCode); 6] = [
        (|_, r, v| r.link_angle_rad[0] = v, 7.0, FaultCode::ReferenceOutOfRange),
        (|_, r, v| r.link_velocity_rad_per_s[0] = v, 20.0, FaultCode::ReferenceOutOfRange),
        (|m, _, v| m.motor_angle_rad[0] = v, 2000.0, FaultCode::MeasurementOutOfRange),
        (|m, _, v| m.motor_velocity_rad_per_s[0] = v, 3000.0, FaultCode::MeasurementOutOfRange),
        (|m, _, v| m.link_angle_rad[0] = v, 7.0, FaultCode::MeasurementOutOfRange),
        (|m, _, v| m.link_velocity_rad_per_s[0] = v, 20.0, FaultCode::MeasurementOutOfRange),
    ];
    for (k, (set, limit, code)) in cases.into_iter().enumerate() {
        for sign in [1.0, -1.0] {
            let at = q(sign * limit);
            let beyond = if sign > 0.0 { at + lsb } else { at - lsb };
            let mut c: Controller<Q32, 1> = cfg.validate().unwrap();
            let (mut m, mut r) = (Measurement::default(), Reference::default());
            set(&mut m, &mut r, at);
            // θ_m at the limit with θ_l = 0 saturates the torque but is a valid input.
            assert_eq!(c.step(&m, &r).fault, None, "case {k}, {sign}: at the limit");
            set(&mut m, &mut r, beyond);
            assert_eq!(c.step(&m, &r).fault, Some(Fault { code, joint: 0 }), "case {k}, {sign}: one LSB beyond");
            // The rails are fixed point's NaN/∞: the non-finite codes.
            let non_finite = match code {
                FaultCode::ReferenceOutOfRange => FaultCode::ReferenceNonFinite,
                _ => FaultCode::MeasurementNonFinite,
            };
            for rail in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut c: Controller<Q32, 1> = cfg.validate().unwrap();
                let (mut m, mut r) = (Measurement::default(), Reference::default());
                set(&mut m, &mut r, q(rail));
                assert_eq!(c.step(&m, &r).fault, Some(Fault { code: non_finite, joint: 0 }), "case {k}: {rail}");
            }
        }
    }
}

#[test]
fn torque_saturates_exactly_at_the_limit_in_both_directions() {
    let cfg = single_config();
    for (motor_angle, expected) in [(1500.0, -5.0), (-1500.0, 5.0), (2000.0, -5.0), (-2000.0, 5.0)] {
        let mut c: Controller<Q32, 1> = cfg.validate().unwrap();
        let m = Measurement { motor_angle_rad: [q(motor_angle)], ..Measurement::default() };
        let out = c.step(&m, &Reference::default());
        assert_eq!(out.torque_nm, [q(expected)]);
        assert!(out.saturated.contains(0) && out.fault.is_none());
    }
    // The velocity feedback alone, at full motor speed.
    let mut c: Controller<Q32, 1> = cfg.validate().unwrap();
    let m = Measurement { motor_velocity_rad_per_s: [q(3000.0)], ..Measurement::default() };
    assert_eq!(c.step(&m, &Reference::default()).torque_nm, [q(-5.0)]);
    // Just inside: 2 N·m/rad × 2.4 rad below the limit, not saturated.
    let mut c: Controller<Q32, 1> = cfg.validate().unwrap();
    let out = c.step(&Measurement { motor_angle_rad: [q(-1.0)], ..Measurement::default() }, &Reference::default());
    assert!(
        !out.saturated.contains(0)
            && (out.torque_nm[0].to_f64()
                - (2.0 + out.feedforward_torque_nm[0].to_f64() + 2.0 * out.motor_angle_desired_rad[0].to_f64()))
            .abs()
                < 1e-6
    );
}

#[test]
fn gain_products_beyond_the_range_are_rejected_and_the_largest_accepted_ones_saturate_cleanly() {
    // K_p (θ_m,max + θ_md,max) must fit 2^31: θ_m,max = 2000, θ_md,max ≈ 100 · 7 + deflection.
    let mut cfg = single_config();
    cfg.position_gain_nm_per_rad = [1.0e6];
    assert_eq!(
        cfg.validate::<Q32>().unwrap_err(),
        ConfigError::OutOfScalarRange { field: Field::PositionGain, joint: 0 }
    );
    // f32 holds the same product easily.
    assert!(cfg.validate::<f32>().is_ok());
    cfg.position_gain_nm_per_rad = [7.0e5];
    let mut c: Controller<Q32, 1> = cfg.validate().unwrap();
    for (qm, qd, u) in [(2000.0, -7.0, -5.0), (-2000.0, 7.0, 5.0)] {
        let m = Measurement {
            link_angle_rad: [q(-qd)],
            motor_angle_rad: [q(qm)],
            motor_velocity_rad_per_s: [q(qm * 1.5)],
            ..Measurement::default()
        };
        let r = Reference { link_angle_rad: [q(qd)], link_velocity_rad_per_s: [q(-qd)] };
        let out = c.step(&m, &r);
        // The largest products: saturated with the right sign, no wrap-around, no fault.
        assert_eq!((out.torque_nm[0], out.fault), (q(u), None));
    }
    // The velocity feedback's worst output ‖h‖₁ (θ̇_m,max + θ̇_md,max) likewise.
    let mut cfg = single_config();
    cfg.velocity_feedback = [VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 5.0e5 }];
    assert_eq!(
        cfg.validate::<Q32>().unwrap_err(),
        ConfigError::OutOfScalarRange { field: Field::VelocityGain, joint: 0 }
    );
}

#[test]
fn values_the_format_cannot_hold_or_resolve_are_typed_errors() {
    let mut cfg = single_config();
    cfg.limits.motor_angle_limit_rad = [3.0e9];
    assert_eq!(
        cfg.validate::<Q32>().unwrap_err(),
        ConfigError::OutOfScalarRange { field: Field::MotorAngleLimit, joint: 0 }
    );
    // I16F16 tops out at 32768: a 40,000 rad/s motor-speed limit does not fit it.
    let mut cfg = single_config();
    cfg.limits.motor_velocity_limit_rad_per_s = [40_000.0];
    assert!(cfg.validate::<Q32>().is_ok());
    assert_eq!(
        cfg.validate::<Q16>().unwrap_err(),
        ConfigError::OutOfScalarRange { field: Field::MotorVelocityLimit, joint: 0 }
    );
    // A velocity gain of 1e-9 rounds to nothing in Q32 (LSB 2.3e-10), 1e-4 in Q16 (LSB 1.5e-5).
    let mut cfg = single_config();
    cfg.velocity_feedback = [VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 1e-9 }];
    assert!(cfg.validate::<f32>().is_ok());
    assert_eq!(
        cfg.validate::<Q32>().unwrap_err(),
        ConfigError::BelowScalarResolution { field: Field::VelocityGain, joint: 0 }
    );
    cfg.velocity_feedback = [VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 1e-4 }];
    assert!(cfg.validate::<Q32>().is_ok());
    assert_eq!(
        cfg.validate::<Q16>().unwrap_err(),
        ConfigError::BelowScalarResolution { field: Field::VelocityGain, joint: 0 }
    );
    // A gear ratio of 1e4 puts 1/N (1e-4) below Q16's resolution.
    let mut cfg = single_config();
    cfg.model.gear_ratio = [1.0e4];
    cfg.limits.motor_angle_limit_rad = [30_000.0];
    cfg.limits.link_angle_limit_rad = [2.0];
    cfg.limits.link_velocity_limit_rad_per_s = [1.0];
    cfg.limits.motor_velocity_limit_rad_per_s = [10_000.0];
    assert!(cfg.validate::<Q32>().is_ok());
    assert_eq!(
        cfg.validate::<Q16>().unwrap_err(),
        ConfigError::BelowScalarResolution { field: Field::GearRatio, joint: 0 }
    );
    // Every message names the problem.
    for e in [
        ConfigError::OutOfScalarRange { field: Field::TorqueLimit, joint: 2 },
        ConfigError::BelowScalarResolution { field: Field::PositionGain, joint: 1 },
    ] {
        assert!(e.to_string().contains("joint"));
    }
}

#[test]
fn a_fault_latches_the_damping_only_safe_torque_in_fixed_point_too() {
    let cfg = single_config();
    let mut c: Controller<Q32, 1> = cfg.validate().unwrap();
    let m = Measurement { motor_velocity_rad_per_s: [q(40.0)], ..Measurement::default() };
    let bad = Reference { link_angle_rad: [q(9.0)], ..Reference::default() };
    let out = c.step(&m, &bad);
    assert_eq!(out.fault, Some(Fault { code: FaultCode::ReferenceOutOfRange, joint: 0 }));
    // −K_v θ̇_m = −0.05 · 40, exact in Q32 up to the rounding of K_v.
    assert!((out.torque_nm[0].to_f64() + 2.0).abs() < 1e-8);
    // Latched until reset, even for good inputs; a motor speed at a rail gives zero torque.
    let out = c.step(&Measurement { motor_velocity_rad_per_s: [q(f64::NAN)], ..m }, &Reference::default());
    assert_eq!((out.torque_nm, out.fault.map(|f| f.code)), ([Q32::ZERO], Some(FaultCode::ReferenceOutOfRange)));
    c.reset();
    assert_eq!(c.step(&m, &Reference::default()).fault, None);
}

#[test]
fn the_lead_lag_filter_runs_in_fixed_point_with_its_dc_gain() {
    // Lag filter K_v (s + z)/(s + p): at steady state its output is H(1) w = K_v z/p w.
    let mut cfg = single_config();
    cfg.velocity_feedback =
        [VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: 0.05, zero_rad_per_s: 30.0, pole_rad_per_s: 600.0 }];
    let mut cq: Controller<Q32, 1> = cfg.validate().unwrap();
    let mut c64: Controller<f64, 1> = cfg.validate().unwrap();
    let (mut worst, mut last) = (0.0f64, 0.0);
    for k in 0..20_000 {
        let w = if k < 10_000 { 30.0 } else { -12.0 };
        let out =
            cq.step(&Measurement { motor_velocity_rad_per_s: [q(w)], ..Measurement::default() }, &Reference::default());
        let o64 =
            c64.step(&Measurement { motor_velocity_rad_per_s: [w], ..Measurement::default() }, &Reference::default());
        worst = worst.max((out.torque_nm[0].to_f64() - o64.torque_nm[0]).abs());
        // u = u_ff − K_p (0 − θ_md) − y, K_p = 2: the filter output y.
        last = out.feedforward_torque_nm[0].to_f64() + 2.0 * out.motor_angle_desired_rad[0].to_f64()
            - out.torque_nm[0].to_f64();
    }
    assert!(worst < 1e-7, "{worst:e}");
    assert!((last + 12.0 * 0.05 * 30.0 / 600.0).abs() < 1e-6, "{last}");
}
