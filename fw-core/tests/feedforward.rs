//! FF7 and FF8 against hand-derived closed forms, and against each other.

mod common;
use common::*;
use fw_core::*;

fn at_rest<const M: usize>(
    c: &mut Controller<f64, M>,
    q_ld: [f64; M],
    v_ld: [f64; M],
    meas: Measurement<f64, M>,
) -> Output<f64, M> {
    c.step(&meas, &Reference { link_angle_rad: q_ld, link_velocity_rad_per_s: v_ld })
}

#[test]
fn ff7_single_joint_closed_form() {
    // FF7 (Example 5.6, linear spring): θ_md = N θ_ld + g/(N K_m), u_ff = g/N, and by (5.31)
    // θ̇_md = N θ̇_ld + ġ/(N K_m) with ġ = −m g l_c sin θ θ̇.
    let (n, k_link) = (80.0, 1.5e4);
    let k_m = k_link / (n * n);
    let mut c: Controller<f64, 1> = config(single_link(linear(k_link), n), FeedforwardSpec::Ff7).validate().unwrap();
    for &(q, v) in &[(0.0, 0.0), (0.7, 1.3), (-2.1, -0.4), (3.0, 2.5)] {
        let out = at_rest(&mut c, [q], [v], Measurement::default());
        let g = SINGLE_MASS_KG * G * SINGLE_COM_M * f64::cos(q);
        let g_rate = -SINGLE_MASS_KG * G * SINGLE_COM_M * f64::sin(q) * v;
        let tol = 1e-12 * (1.0 + n * q.abs());
        assert!((out.motor_angle_desired_rad[0] - (n * q + g / (n * k_m))).abs() < tol);
        assert!((out.feedforward_torque_nm[0] - g / n).abs() < 1e-13);
        assert!((out.motor_velocity_desired_rad_per_s[0] - (n * v + g_rate / (n * k_m))).abs() < 1e-10);
    }
}

#[test]
fn ff7_two_joints_with_rotor_gravity_closed_form() {
    let n = [100.0, 50.0];
    let k_link = [2.0e4, 8.0e3];
    let mut c: Controller<f64, 2> =
        config(planar2([linear(k_link[0]), linear(k_link[1])], n), FeedforwardSpec::Ff7).validate().unwrap();
    for &(q1, q2) in &[(0.0, 0.0), (0.5, -1.2), (-1.0, 2.2)] {
        let out = at_rest(&mut c, [q1, q2], [0.0; 2], Measurement::default());
        let (g1, g2) = planar2_gravity(q1, q2);
        for (i, (g, q)) in [(g1, q1), (g2, q2)].into_iter().enumerate() {
            let k_m = k_link[i] / (n[i] * n[i]);
            assert!((out.motor_angle_desired_rad[i] - (n[i] * q + g / (n[i] * k_m))).abs() < 1e-10, "joint {i}");
            assert!((out.feedforward_torque_nm[i] - g / n[i]).abs() < 1e-12, "joint {i}");
        }
    }
}

#[test]
fn ff7_nonlinear_springs_balance_gravity() {
    // r_1(θ_ld, θ_md) = g_l + N k_1(δ_d) = 0 (5.29) and u_ff = −k_1(δ_d) = g_l/N (5.34).
    for spring in [cubic(2.0e4), harmonic()] {
        let spec = planar2([spring, spring], [100.0, 80.0]);
        let model = spec.validate().unwrap();
        let mut c: Controller<f64, 2> = config(spec, FeedforwardSpec::Ff7).validate().unwrap();
        let q = [0.3, -0.9];
        let out = at_rest(&mut c, q, [0.0; 2], Measurement::default());
        assert!(!out.feedforward_inexact.any());
        let (r1, r2) = model.r(&q, &out.motor_angle_desired_rad);
        let g = model.gravity().torques(&q);
        for i in 0..2 {
            assert!(r1[i].abs() < 1e-12 * g[0].abs().max(1.0), "{spring:?} r1 = {r1:?}");
            assert!((r2[i] - out.feedforward_torque_nm[i]).abs() < 1e-12);
            assert!((out.feedforward_torque_nm[i] - g[i] / model.gear_ratio()[i]).abs() < 1e-12);
        }
    }
}

#[test]
fn ff7_velocity_is_the_time_derivative_of_the_motor_reference() {
    // Differentiate θ_md(t) along a trajectory numerically and compare with (5.31).
    for spring in all_springs() {
        let spec = planar2([spring, spring], [100.0, 80.0]);
        let mut c: Controller<f64, 2> = config(spec, FeedforwardSpec::Ff7).validate().unwrap();
        let traj = |t: f64| {
            ([0.8 * f64::sin(t), -0.5 + 0.6 * f64::cos(1.7 * t)], [0.8 * f64::cos(t), -1.02 * f64::sin(1.7 * t)])
        };
        let h = 1e-6;
        for &t in &[0.1, 0.9, 2.3] {
            let (q, v) = traj(t);
            let out = at_rest(&mut c, q, v, Measurement::default());
            let (qp, vp) = traj(t + h);
            let plus = at_rest(&mut c, qp, vp, Measurement::default()).motor_angle_desired_rad;
            let (qm, vm) = traj(t - h);
            let minus = at_rest(&mut c, qm, vm, Measurement::default()).motor_angle_desired_rad;
            for i in 0..2 {
                let fd = (plus[i] - minus[i]) / (2.0 * h);
                assert!(
                    (out.motor_velocity_desired_rad_per_s[i] - fd).abs() < 1e-4 * (1.0 + fd.abs()),
                    "{spring:?} {i}"
                );
            }
        }
    }
}

/// A symmetric user `R` with dense, invertible `R_12`, close to the springs' linear part.
fn user_r(model: &ArmModel<f64, 2>) -> RMatrix<2> {
    let mut r = RMatrix::spring_linear_part(model);
    r.r11[0][1] = 3.0;
    r.r11[1][0] = 3.0;
    r.r12[0][1] = -0.4;
    r.r21[1][0] = -0.4;
    r.r22[0][0] *= 1.3;
    r
}

#[test]
fn ff8_equals_ff7_when_the_state_is_on_the_desired_trajectory() {
    // FF8: B u_ff = r̄(θ) + R θ_d, which at θ = θ_d is r(θ_d) = FF7, for every R and spring.
    for spring in all_springs() {
        let spec = planar2([spring, spring], [100.0, 80.0]);
        let model = spec.validate().unwrap();
        for r in [None, Some(user_r(&model))] {
            let mut ff7: Controller<f64, 2> = config(spec, FeedforwardSpec::Ff7).validate().unwrap();
            let mut ff8: Controller<f64, 2> = config(spec, FeedforwardSpec::Ff8 { r }).validate().unwrap();
            let q = [0.4, -1.1];
            let v = [0.9, -0.3];
            let a = at_rest(&mut ff7, q, v, Measurement::default());
            let on_trajectory = Measurement {
                link_angle_rad: q,
                link_velocity_rad_per_s: v,
                motor_angle_rad: a.motor_angle_desired_rad,
                motor_velocity_rad_per_s: a.motor_velocity_desired_rad_per_s,
            };
            let b = at_rest(&mut ff8, q, v, on_trajectory);
            for i in 0..2 {
                let s = 1.0 + a.motor_angle_desired_rad[i].abs();
                assert!(
                    (a.motor_angle_desired_rad[i] - b.motor_angle_desired_rad[i]).abs() < 1e-11 * s,
                    "{spring:?} {r:?}"
                );
                assert!((a.feedforward_torque_nm[i] - b.feedforward_torque_nm[i]).abs() < 1e-9, "{spring:?} {r:?}");
                assert!(
                    (a.motor_velocity_desired_rad_per_s[i] - b.motor_velocity_desired_rad_per_s[i]).abs()
                        < 1e-8 * (1.0 + s),
                    "{spring:?} {r:?}"
                );
                // And the feedback is then zero: u = u_ff.
                assert!((b.torque_nm[i] - b.feedforward_torque_nm[i]).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn ff8_matches_its_definition_off_the_trajectory() {
    // Evaluate (5.38)–(5.39) directly from r̄ = r − Rθ with dense R (independent of the
    // controller's structured evaluation).
    let spec = planar2([cubic(2.0e4), harmonic()], [100.0, 80.0]);
    let model = spec.validate().unwrap();
    let r = user_r(&model);
    let mut c: Controller<f64, 2> = config(spec, FeedforwardSpec::Ff8 { r: Some(r) }).validate().unwrap();
    let (ql, qm, qld) = ([0.3, -0.8], [31.0, -63.5], [0.35, -0.7]);
    let m = Measurement {
        link_angle_rad: ql,
        link_velocity_rad_per_s: [0.0; 2],
        motor_angle_rad: qm,
        motor_velocity_rad_per_s: [0.0; 2],
    };
    let out = at_rest(&mut c, qld, [0.0; 2], m);
    let (r1, r2) = model.r(&ql, &qm);
    let mv = |a: &[[f64; 2]; 2], x: &[f64; 2]| [a[0][0] * x[0] + a[0][1] * x[1], a[1][0] * x[0] + a[1][1] * x[1]];
    let (a, b, cc, d) = (mv(&r.r11, &ql), mv(&r.r12, &qm), mv(&r.r21, &ql), mv(&r.r22, &qm));
    let rbar1 = [r1[0] - a[0] - b[0], r1[1] - a[1] - b[1]];
    let rbar2 = [r2[0] - cc[0] - d[0], r2[1] - cc[1] - d[1]];
    // θ_md solves R_12 θ_md = −(r̄_1 + R_11 θ_ld) (5.36).
    let t = mv(&r.r12, &out.motor_angle_desired_rad);
    let rhs = mv(&r.r11, &qld);
    for i in 0..2 {
        assert!((t[i] + rbar1[i] + rhs[i]).abs() < 1e-9, "(5.36) residual");
    }
    // u_ff = r̄_2 + R_21 θ_ld + R_22 θ_md (5.37).
    let (p, q) = (mv(&r.r21, &qld), mv(&r.r22, &out.motor_angle_desired_rad));
    for i in 0..2 {
        assert!((out.feedforward_torque_nm[i] - (rbar2[i] + p[i] + q[i])).abs() < 1e-9, "(5.37)");
    }
}

#[test]
fn ff8_velocity_is_the_time_derivative_of_the_motor_reference() {
    // Along a joint-space path with consistent velocities, d/dt θ_md(θ(t), θ_ld(t)) = θ̇_md.
    let spec = planar2([cubic(2.0e4), harmonic()], [100.0, 80.0]);
    let model = spec.validate().unwrap();
    let mut c: Controller<f64, 2> = config(spec, FeedforwardSpec::Ff8 { r: Some(user_r(&model)) }).validate().unwrap();
    let path = |t: f64| {
        let m = Measurement {
            link_angle_rad: [0.5 * f64::sin(t), 0.3 * f64::cos(t)],
            link_velocity_rad_per_s: [0.5 * f64::cos(t), -0.3 * f64::sin(t)],
            motor_angle_rad: [50.0 * f64::sin(t) + 0.2 * t * t, 24.0 * f64::cos(t)],
            motor_velocity_rad_per_s: [50.0 * f64::cos(t) + 0.4 * t, -24.0 * f64::sin(t)],
        };
        (m, [0.4 * t, -0.2 * t * t], [0.4, -0.4 * t])
    };
    let h = 1e-6;
    for &t in &[0.3, 1.1] {
        let (m, q, v) = path(t);
        let out = at_rest(&mut c, q, v, m);
        let (mp, qp, vp) = path(t + h);
        let (mm, qm, vm) = path(t - h);
        let plus = at_rest(&mut c, qp, vp, mp).motor_angle_desired_rad;
        let minus = at_rest(&mut c, qm, vm, mm).motor_angle_desired_rad;
        for i in 0..2 {
            let fd = (plus[i] - minus[i]) / (2.0 * h);
            assert!(
                (out.motor_velocity_desired_rad_per_s[i] - fd).abs() < 1e-4 * (1.0 + fd.abs()),
                "{i}: {} vs {fd}",
                out.motor_velocity_desired_rad_per_s[i]
            );
        }
    }
}

#[test]
fn rigid_baseline_is_the_gear_scaled_reference() {
    let mut c: Controller<f64, 2> =
        config(planar2([linear(1e4), linear(1e4)], [100.0, 50.0]), FeedforwardSpec::RigidNone).validate().unwrap();
    let out = at_rest(&mut c, [0.2, -0.4], [1.0, 2.0], Measurement::default());
    assert_eq!(out.motor_angle_desired_rad, [20.0, -20.0]);
    assert_eq!(out.motor_velocity_desired_rad_per_s, [100.0, 100.0]);
    assert_eq!(out.feedforward_torque_nm, [0.0, 0.0]);
}

#[test]
fn f32_controller_tracks_the_f64_controller() {
    // Same six-joint FF7 and FF8 configuration, random in-range inputs: the f32 torque stays
    // within a fraction of full scale of the f64 torque. FF8 reads δ = Nθ_l − θ_m from motor
    // angles of ~200 rad, whose f32 spacing (1.5e-5 rad) enters k_1'(δ) in the harmonic drive's
    // rounded corners and is multiplied by δ̇ ~ 100 rad/s in θ̇_md: hence its looser bound.
    let spec = puma_like(harmonic());
    for (ff, tolerance) in [(FeedforwardSpec::Ff7, 1e-4), (FeedforwardSpec::Ff8 { r: None }, 2e-3)] {
        let cfg = config(spec, ff);
        let mut c64: Controller<f64, 6> = cfg.validate().unwrap();
        let mut c32: Controller<f32, 6> = cfg.validate().unwrap();
        let n = spec.gear_ratio;
        let mut rng = Rng(42);
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            let ql: [f64; 6] = core::array::from_fn(|_| 2.0 * rng.next());
            let m = Measurement {
                link_angle_rad: ql,
                link_velocity_rad_per_s: core::array::from_fn(|_| rng.next()),
                motor_angle_rad: core::array::from_fn(|i| n[i] * ql[i] + 0.05 * rng.next()),
                motor_velocity_rad_per_s: core::array::from_fn(|_| 20.0 * rng.next()),
            };
            let r = Reference {
                link_angle_rad: core::array::from_fn(|i| ql[i] + 0.01 * rng.next()),
                link_velocity_rad_per_s: core::array::from_fn(|_| rng.next()),
            };
            let a = c64.step(&m, &r);
            let cast = |x: [f64; 6]| x.map(|v| v as f32);
            let m32 = Measurement {
                link_angle_rad: cast(m.link_angle_rad),
                link_velocity_rad_per_s: cast(m.link_velocity_rad_per_s),
                motor_angle_rad: cast(m.motor_angle_rad),
                motor_velocity_rad_per_s: cast(m.motor_velocity_rad_per_s),
            };
            let r32 = Reference {
                link_angle_rad: cast(r.link_angle_rad),
                link_velocity_rad_per_s: cast(r.link_velocity_rad_per_s),
            };
            let b = c32.step(&m32, &r32);
            assert_eq!(a.fault, None);
            assert_eq!(b.fault, None);
            for i in 0..6 {
                worst = worst.max((a.torque_nm[i] - f64::from(b.torque_nm[i])).abs() / 5.0);
            }
        }
        assert!(worst < tolerance, "{ff:?}: worst relative torque difference {worst:e}");
    }
}
