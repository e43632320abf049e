//! Tests of the certificate on the shipped scenarios: constants against closed forms, the
//! corrections listed in `certificate::paper` (its `proposition.rs`), the coordinate change, the
//! error system and `V̇_2` against independent computations, and the run check.

use certificate::coordinates::Coordinates;
use certificate::error_system::{
    ErrorSystem, FeedforwardKind, christoffel_slices, desired_along, mass_derivatives, mass_matrix,
};
use certificate::paper::constants::{BoundConstants, Knowledge, TrajectoryBounds};
use certificate::paper::constants::{configuration_bounds, gain_bounds, sym_eig_range};
use certificate::paper::lyapunov::{ErrorState, InitialV, PaperLyapunov};
use certificate::paper::{self, check};
use certificate::testing::{random_vector, short_run};
use certificate::ticks;
use fw_core::Config;
use host_sim::controllers::ControllerKind;
use host_sim::scenario::{Experiment, SCENARIOS_DIR, Scenario, scenario_path};
use nalgebra::{DMatrix, DVector};
use plant::arm::{Arm, RotorMounting};
use plant::load::load_named;
use plant::plant::Plant;
use plant::testing::planar2 as planar2_fixture;
use plant::trajectory::Trajectory;
use rand::{RngExt, SeedableRng};

fn scenario<const M: usize>(name: &str, ff: ControllerKind, arm: &Arm) -> (Config<M>, Trajectory<M>) {
    let mut s = Scenario::from_file(&scenario_path(name)).unwrap();
    s.controller.kind = ff;
    let Experiment { config, trajectory, .. } = s.build::<M>(arm).unwrap();
    (config, trajectory)
}

const PI_64: f64 = std::f64::consts::PI / 64.0;

#[test]
fn spong1_constants_match_closed_forms() {
    let arm = load_named("spong1").unwrap();
    let plant = Plant::<1>::new(&arm).unwrap();
    let (config, _) = scenario::<1>("spong1", ControllerKind::Ff7, &arm);
    let system = ErrorSystem::new(&plant, &config).unwrap();
    // URDF: m = 2 kg, COM 0.3 m, I_yy = 0.02; rotor on the base: M = diag(I + m l², J).
    let (mass, com, inertia, rotor, n) = (2.0, 0.3, 0.02, 3.5e-5, 100.0);
    let link = inertia + mass * com * com;
    let motor = configuration_bounds(&system, &Coordinates::motor_side(1), 64);
    assert!((motor.inertia_min.inf() - rotor).abs() < 1e-15 && (motor.inertia_max.sup() - link).abs() < 1e-12);
    assert!(motor.mass_derivative.sup() < 1e-12 && motor.coriolis.sup() < 1e-12, "{motor:?}");
    // γ_R = sup |∂g/∂θ| = m g l_c (linear spring with the springs' R: r̄ = g).
    let mgl = mass * 9.81 * com;
    assert!((motor.gravity_gradient.max - mgl).abs() < 2e-3 * mgl, "{:?}", motor.gravity_gradient);
    // The first-order margin L̂·h/2 costs about π/64 here.
    assert!(motor.gravity_gradient.sup() >= mgl && motor.gravity_gradient.sup() < (1.0 + 1.1 * PI_64) * mgl);
    assert_eq!(motor.spring_remainder_gradient, 0.0);
    let link_side = configuration_bounds(&system, &Coordinates::link_side(&[n]), 64);
    // Link side: the rotor appears as N² J.
    assert!((link_side.inertia_min.inf() - link.min(n * n * rotor)).abs() < 1e-12);
    assert!((link_side.inertia_max.sup() - link.max(n * n * rotor)).abs() < 1e-12);
    // α_p, γ_p: eigenvalues of [[K N², −K N], [−K N, K + K_p]], K = K_l/N².
    let (k, kp) = (15000.0 / (n * n), 0.4);
    let (a, d, b) = (k * n * n, k + kp, -k * n);
    let disc = ((a - d) * (a - d) / 4.0 + b * b).sqrt();
    let g = gain_bounds(&system, &Coordinates::motor_side(1));
    assert!((g.alpha_p - ((a + d) / 2.0 - disc)).abs() < 1e-9 && (g.gamma_p - ((a + d) / 2.0 + disc)).abs() < 1e-6);
    // α_v = min(b_l, b_m + K_v).
    assert!((g.alpha_v - 0.05f64.min(1e-5 + 0.006)).abs() < 1e-15);
}

#[test]
fn planar2_mass_derivative_and_coriolis_bounds_match_closed_forms() {
    // Fixture: m2 = 2, l1 = 0.6, lc2 = 0.3; h = m2 l1 lc2. Only ∂M/∂θ_2 ≠ 0:
    // −h sin θ_2 [[2, 1], [1, 0]] in the link block, so γ_D = h (1 + √2).
    // C_C(θ, w) = −h sin θ_2 [[w_2, w_1 + w_2], [−w_1, 0]]: ‖C^(1)‖ = h|s|, ‖C^(2)‖ = √2 h|s|,
    // so the Cauchy–Schwarz bound is √3 h.
    let arm = planar2_fixture(RotorMounting::PrecedingLink);
    let plant = Plant::<2>::new(&arm).unwrap();
    let h = 2.0 * 0.6 * 0.3;
    let config = planar2_config(&plant);
    let system = ErrorSystem::new(&plant, &config).unwrap();
    let b = configuration_bounds(&system, &Coordinates::motor_side(2), 64);
    let gd = h * (1.0 + 2f64.sqrt());
    assert!(b.mass_derivative.max <= gd && b.mass_derivative.max > 0.998 * gd, "{:?}", b.mass_derivative);
    assert!(b.mass_derivative.sup() >= gd && b.mass_derivative.sup() < (1.0 + 1.1 * PI_64) * gd);
    let gc = h * 3f64.sqrt();
    assert!(b.coriolis.max <= gc * (1.0 + 1e-12) && b.coriolis.max > 0.998 * gc, "{:?}", b.coriolis);
    // The slices reproduce the closed-form C at a configuration.
    let q = [0.3, 0.8, 30.0, 64.0];
    let slices = christoffel_slices(&mass_derivatives(&plant, &q));
    let w = [0.7, -1.3, 20.0, 5.0];
    let c = slices.iter().zip(w).fold(DMatrix::zeros(4, 4), |acc, (s, wi)| acc + s * wi);
    let s2 = 0.8f64.sin();
    let expected = [[-h * s2 * w[1], -h * s2 * (w[0] + w[1])], [h * s2 * w[0], 0.0]];
    for r in 0..2 {
        for col in 0..2 {
            assert!((c[(r, col)] - expected[r][col]).abs() < 1e-12, "C[{r}][{col}]");
        }
    }
}

fn planar2_config(plant: &Plant<2>) -> Config<2> {
    let arm = load_named("planar2").unwrap();
    let (mut config, _) = scenario::<2>("planar2", ControllerKind::Ff7, &arm);
    config.model = plant_spec(plant, &planar2_fixture(RotorMounting::PrecedingLink));
    // The controller's stated link damping is the fixture's too (the certificate refuses a
    // configuration whose model differs from the plant's).
    config.plant_link_damping_nm_s_per_rad = Some(plant.drives().map(|d| d.link_viscous_nm_s_per_rad));
    config
}

fn plant_spec<const M: usize>(_plant: &Plant<M>, arm: &Arm) -> fw_core::ArmModelSpec<M> {
    arm.arm_model_spec::<M>().unwrap()
}

#[test]
fn coordinate_change_keeps_every_structural_property() {
    let arm = load_named("planar2").unwrap();
    let plant = Plant::<2>::new(&arm).unwrap();
    let (config, _) = scenario::<2>("planar2", ControllerKind::Ff7, &arm);
    let system = ErrorSystem::new(&plant, &config).unwrap();
    let gear = *plant.model().gear_ratio();
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    for coordinates in [Coordinates::link_side(&gear), Coordinates::scaled("s", &gear, &[1.0, 0.3], &[2.0, 0.05])] {
        for _ in 0..20 {
            let q: Vec<f64> = (0..4).map(|_| rng.random_range(-3.0..3.0)).collect();
            let qd = random_vector(&mut rng, 4, 5.0);
            let mass = mass_matrix(&plant, &q);
            let dm = mass_derivatives(&plant, &q);
            // M' = T⁻¹ M T⁻¹ symmetric positive definite.
            let m2 = coordinates.form(&mass);
            assert!((&m2 - m2.transpose()).amax() < 1e-15 && sym_eig_range(&m2).0 > 0.0);
            // ∂M'/∂q'_i, and the Christoffel form of M' equals T⁻¹ C T⁻¹ (evaluated at w' = T w).
            let dm2: Vec<DMatrix<f64>> =
                dm.iter().enumerate().map(|(i, d)| coordinates.form_derivative(i, d)).collect();
            let c = christoffel_slices(&dm).iter().zip(qd.iter()).fold(DMatrix::zeros(4, 4), |a, (s, w)| a + s * *w);
            let qd2 = coordinates.displacement(&qd);
            let c2 = christoffel_slices(&dm2).iter().zip(qd2.iter()).fold(DMatrix::zeros(4, 4), |a, (s, w)| a + s * *w);
            let scale = c.amax().max(1e-12);
            assert!((&c2 - coordinates.form(&c)).amax() < 1e-12 * scale.max(1.0) * 1e3);
            // Ṁ' − 2C' skew-symmetric.
            let mdot2 = dm2.iter().zip(qd2.iter()).fold(DMatrix::zeros(4, 4), |a, (d, w)| a + d * *w);
            let skew = &mdot2 - &c2 * 2.0;
            assert!((&skew + skew.transpose()).amax() < 1e-9 * mdot2.amax().max(1.0));
            // R' + B' K_p B'ᵀ = T⁻¹ P T⁻¹ > 0, D_v' ≥ 0, and B' K_p B'ᵀ built from B' = T⁻¹B.
            assert!(sym_eig_range(&coordinates.form(&system.p)).0 > 0.0);
            assert!(sym_eig_range(&coordinates.form(&system.dv)).0 > 0.0);
            let b2 = coordinates.input_matrix(&system.b);
            let kp = DMatrix::from_diagonal(&DVector::from_column_slice(&system.kp));
            let bkb = &b2 * kp * b2.transpose();
            assert!((coordinates.form(&(&system.p - &system.r)) - bkb).amax() < 1e-9);
            // V_1 is the same function in both coordinates.
            let dq = random_vector(&mut rng, 4, 0.01);
            let dqd = random_vector(&mut rng, 4, 0.5);
            let l = PaperLyapunov { c: 0.07 };
            let v = l.value(&system.p, &system.dv, &ErrorState { mass: &mass, angle_error: &dq, velocity_error: &dqd });
            let (dq2, dqd2) = (coordinates.displacement(&dq), coordinates.displacement(&dqd));
            let v2 = l.value(
                &coordinates.form(&system.p),
                &coordinates.form(&system.dv),
                &ErrorState { mass: &m2, angle_error: &dq2, velocity_error: &dqd2 },
            );
            assert!((v - v2).abs() < 1e-12 * v.abs().max(1.0), "{v} vs {v2}");
        }
    }
}

#[test]
fn error_equation_holds_exactly_along_a_run() {
    // M Δθ̈ + C_C Δθ̇ + D_v Δθ̇ + P Δθ = e, with θ̈ from the plant's own forward dynamics and θ̈_d
    // from the dual-number controller: two independent computations of the same identity.
    for ff in [ControllerKind::Rigid, ControllerKind::Ff7, ControllerKind::Ff8] {
        let arm = load_named("planar2").unwrap();
        let plant = Plant::<2>::new(&arm).unwrap();
        let (config, trajectory) = scenario::<2>("planar2", ff, &arm);
        let trace = short_run(&plant, &config, &trajectory, 0.6);
        let mut system = ErrorSystem::new(&plant, &config).unwrap();
        for row in trace.iter().step_by(211) {
            let x = ticks::state_of(row);
            let mut xd = vec![0.0; 8];
            plant.derivative(&x, &row.torque_nm, &mut xd);
            let desired = system.desired(&ticks::reference_of(row), &x, &xd);
            let dq = DVector::from_column_slice(&x[..4]) - &desired.angle;
            let dqd = DVector::from_column_slice(&x[4..]) - &desired.velocity;
            let dqdd = DVector::from_column_slice(&xd[4..]) - &desired.acceleration;
            let mass = mass_matrix(&plant, &x[..4]);
            let c = plant.dynamics().coriolis_christoffel(&x[..4], &x[4..]);
            let c = DMatrix::from_fn(4, 4, |r, k| c[r][k]);
            let lhs = &mass * dqdd + c * &dqd + &system.dv * &dqd + &system.p * &dq;
            let e = system.perturbation(&x, &row.torque_nm, &desired);
            let scale = (&system.p * &dq).amax().max(e.amax()).max(1e-6);
            assert!((&lhs - &e).amax() < 1e-8 * scale, "{ff:?} t = {}: {lhs} vs {e}", row.time_s);
        }
    }
}

#[test]
fn motor_angle_desired_rate_is_the_controllers_velocity() {
    // The dual part of θ_md is d/dt θ_md; the controller computes θ̇_md by (5.31) (FF7) or the
    // derivative of (5.38) (FF8): they must agree.
    for ff in [ControllerKind::Ff7, ControllerKind::Ff8] {
        let arm = load_named("planar2").unwrap();
        let plant = Plant::<2>::new(&arm).unwrap();
        let (config, trajectory) = scenario::<2>("planar2", ff, &arm);
        let trace = short_run(&plant, &config, &trajectory, 0.5);
        let mut system = ErrorSystem::new(&plant, &config).unwrap();
        for row in trace.iter().step_by(333) {
            let x = ticks::state_of(row);
            let mut xd = vec![0.0; 8];
            plant.derivative(&x, &row.torque_nm, &mut xd);
            let out = system.dual_output(&ticks::reference_of(row), &x, &xd);
            for i in 0..2 {
                let (a, b) = (out.motor_angle_desired_rad[i].du, out.motor_velocity_desired_rad_per_s[i].re);
                assert!((a - b).abs() < 1e-9 * b.abs().max(1.0), "{ff:?} joint {i}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn lyapunov_derivative_matches_finite_differences() {
    // (8.20) + (8.6) against a central difference of V_1 along the exact motion.
    let arm = load_named("planar2").unwrap();
    let plant = Plant::<2>::new(&arm).unwrap();
    for ff in [ControllerKind::Ff7, ControllerKind::Ff8] {
        let (config, trajectory) = scenario::<2>("planar2", ff, &arm);
        let trace = short_run(&plant, &config, &trajectory, 0.4);
        let mut system = ErrorSystem::new(&plant, &config).unwrap();
        let l = PaperLyapunov { c: 0.3 };
        for row in trace.iter().step_by(617).skip(1) {
            let x = ticks::state_of(row);
            let mut xd = vec![0.0; 8];
            plant.derivative(&x, &row.torque_nm, &mut xd);
            let mut v_at = |s: f64| {
                let xs: Vec<f64> = x.iter().zip(&xd).map(|(a, b)| a + s * b).collect();
                let mut xds = vec![0.0; 8];
                plant.derivative(&xs, &row.torque_nm, &mut xds);
                let d = system.desired(&trajectory.sample(row.time_s + s), &xs, &xds);
                let dq = DVector::from_column_slice(&xs[..4]) - &d.angle;
                let dqd = DVector::from_column_slice(&xs[4..]) - &d.velocity;
                let mass = mass_matrix(&plant, &xs[..4]);
                l.value(&system.p, &system.dv, &ErrorState { mass: &mass, angle_error: &dq, velocity_error: &dqd })
            };
            let h = 1e-6;
            let fd = (v_at(h) - v_at(-h)) / (2.0 * h);
            let tick = &ticks::ticks(&mut system, std::slice::from_ref(row), 1)[0];
            let state =
                ErrorState { mass: &tick.mass, angle_error: &tick.angle_error, velocity_error: &tick.velocity_error };
            let exact =
                l.derivative(&system.p, &system.dv, &state, &tick.mass_rate, &tick.coriolis, &tick.perturbation);
            assert!((fd - exact).abs() < 1e-5 * exact.abs().max(1e-3), "{ff:?} t = {}: {fd} vs {exact}", row.time_s);
        }
    }
}

#[test]
fn christoffel_gives_gamma_c2_equal_gamma_c() {
    // Ṁ − C_C = C_Cᵀ, so ‖(Ṁ − C_C)v‖ ≤ γ_C ‖θ̇‖ ‖v‖ (3.33 with γ_C2 = γ_C, not γ_C + γ_D).
    let arm = load_named("ypr3").unwrap();
    let plant = Plant::<3>::new(&arm).unwrap();
    let gear = *plant.model().gear_ratio();
    let (config, _) = scenario_for_ypr3(&arm);
    let system = ErrorSystem::new(&plant, &config).unwrap();
    let coordinates = Coordinates::link_side(&gear);
    let bounds = configuration_bounds(&system, &coordinates, 16);
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let mut tightest = 0.0f64;
    for _ in 0..200 {
        let q: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
        let qd = random_vector(&mut rng, 6, 3.0);
        let v = random_vector(&mut rng, 6, 1.0);
        let c = plant.dynamics().coriolis_christoffel(&q, qd.as_slice());
        let c = DMatrix::from_fn(6, 6, |r, k| c[r][k]);
        let mdot = plant.dynamics().mass_matrix_rate(&q, qd.as_slice());
        let mdot = DMatrix::from_fn(6, 6, |r, k| mdot[r][k]);
        assert!((&mdot - &c - c.transpose()).amax() < 1e-12 * mdot.amax().max(1.0));
        // In link-side coordinates: ‖T⁻¹(Ṁ − C)T⁻¹ v'‖ ≤ γ_C ‖q̇'‖ ‖v'‖.
        let lhs = (coordinates.form(&(&mdot - &c)) * &v).norm();
        let rhs = bounds.coriolis.sup() * coordinates.displacement(&qd).norm() * v.norm();
        assert!(lhs <= rhs, "{lhs} > {rhs}");
        tightest = tightest.max(lhs / rhs);
    }
    assert!(tightest > 1e-3, "bound never approached: {tightest}");
    // The loose γ_C + γ_D of the paper's proof is strictly larger.
    assert!(bounds.coriolis.sup() < bounds.coriolis.sup() + bounds.mass_derivative.sup());
}

fn scenario_for_ypr3(arm: &Arm) -> (Config<3>, Trajectory<3>) {
    let path = std::path::Path::new(SCENARIOS_DIR).join("ypr3.toml");
    let s = Scenario::from_file(&path).unwrap();
    let Experiment { config, trajectory, .. } = s.build::<3>(arm).unwrap();
    (config, trajectory)
}

#[test]
fn rbar_is_gravity_for_linear_springs_so_ff7_pays_gamma_r_and_ff8_does_not() {
    let arm = load_named("spong1").unwrap();
    let plant = Plant::<1>::new(&arm).unwrap();
    let (config, trajectory) = scenario::<1>("spong1", ControllerKind::Ff7, &arm);
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    for (ql, qm) in [(0.3, 20.0), (-1.2, -130.0), (2.0, 200.5)] {
        let x = [ql, qm, 0.0, 0.0];
        let rbar = system.rbar(&x);
        let g = plant.model().gravity().torques(&[ql])[0];
        assert!((rbar[0] - g).abs() < 1e-9 && rbar[1].abs() < 1e-12, "{rbar}");
    }
    let coordinates = Coordinates::motor_side(1);
    let constants = BoundConstants {
        coordinates: coordinates.name.clone(),
        configuration: configuration_bounds(&system, &coordinates, 64),
        gains: gain_bounds(&system, &coordinates),
    };
    let desired = desired_along(&mut system, &trajectory, 1e-3);
    let t = TrajectoryBounds::from_samples(
        desired.iter().map(|d| (&d.angle, &d.velocity, &d.acceleration)),
        &system.r,
        &coordinates,
        Knowledge::APriori,
    );
    let ff7 = paper::perturbation_bound(FeedforwardKind::Ff7, &constants, &t);
    let ff8 = paper::perturbation_bound(FeedforwardKind::Ff8, &constants, &t);
    let gamma_r = constants.configuration.rbar_gradient();
    assert!(gamma_r > 5.0, "γ_R = {gamma_r}");
    assert_eq!(ff7.angle_coefficient, gamma_r);
    assert_eq!(ff8.angle_coefficient, 0.0);
    assert_eq!(ff7.rho, ff8.rho);
}

#[test]
fn v1_lower_bound_is_alpha_times_norm_squared_not_norm_squared() {
    // On planar2 in link-side coordinates: V_1 ≥ α ‖x‖² with α = min(α_1, α_2) at every sample,
    // while the printed "V_1 ≥ ‖x‖²" fails.
    let arm = load_named("planar2").unwrap();
    let plant = Plant::<2>::new(&arm).unwrap();
    let (config, trajectory) = scenario::<2>("planar2", ControllerKind::Ff8, &arm);
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let gear = *plant.model().gear_ratio();
    let coordinates = Coordinates::link_side(&gear);
    let desired = desired_along(&mut system, &trajectory, 1e-3);
    let v = paper::paper_variant(&system, coordinates.clone(), &desired, Knowledge::APriori, &InitialV::ZERO, 32);
    let cert = &v.certificate;
    let alpha = cert.alpha[2];
    assert!(alpha > 0.0 && alpha == cert.alpha[0].min(cert.alpha[1]));
    let l = PaperLyapunov { c: cert.c };
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let mut typo_fails = false;
    for _ in 0..500 {
        let q: Vec<f64> = (0..4).map(|_| rng.random_range(-3.0..3.0)).collect();
        let mass = mass_matrix(&plant, &q);
        // Position errors weigh ~10⁴ in V_1; mostly-velocity errors probe the α_2 side.
        let position_scale = if rng.random_range(0.0..1.0) < 0.5 { 1.0 } else { 1e-4 };
        let (dq2, dqd2) = (random_vector(&mut rng, 4, position_scale), random_vector(&mut rng, 4, 1.0));
        // Back to motor side for evaluation: Δθ = T⁻¹ Δθ'.
        let inv = |v: &DVector<f64>| DVector::from_fn(4, |i, _| v[i] / coordinates.scale[i]);
        let (dq, dqd) = (inv(&dq2), inv(&dqd2));
        let value = l.value(&system.p, &system.dv, &ErrorState { mass: &mass, angle_error: &dq, velocity_error: &dqd });
        let x2 = dq2.norm_squared() + dqd2.norm_squared();
        assert!(value >= alpha * x2 * (1.0 - 1e-12), "{value} < {}", alpha * x2);
        typo_fails |= value < x2;
    }
    assert!(typo_fails, "V_1 ≥ ‖x‖² never failed: the test would not catch the typo");
}

#[test]
fn ff8_trajectory_bounds_are_a_posteriori_and_certified_runs_stay_under_their_envelope() {
    let arm = load_named("spong1").unwrap();
    let plant = Plant::<1>::new(&arm).unwrap();
    let (config, trajectory) = scenario::<1>("spong1", ControllerKind::Ff8, &arm);
    let trace = short_run(&plant, &config, &trajectory, 1.5);
    let options =
        certificate::Options { points_per_joint: 16, search_points_per_joint: 8, scaling_search_rounds: 1, sdp: true };
    let loop_model = certificate::testing::short_run_loop(&plant, &config, &trajectory);
    let run = certificate::certify_run(&plant, &config, &trace, &loop_model, &options).unwrap();
    assert_eq!(run.knowledge, Knowledge::APosteriori);
    let certified: Vec<_> = run.variants.iter().filter(|v| v.variant.certificate.certified).collect();
    assert!(!certified.is_empty(), "spong1 FF8 (χ = 0) must be certified");
    for v in &certified {
        assert!(v.check.hypotheses_hold, "{:?}", v.check);
        assert!(v.check.min_envelope_margin >= 0.0);
        // The bound holds for the measured error, conservatively.
        assert!(v.check.measured_ultimate_link_error_rad <= v.check.certified_ultimate_link_error_rad);
        assert!(v.check.a_posteriori_link_error_bound_rad >= v.check.measured_ultimate_link_error_rad);
    }
    // The SDP certificate rides along: found, verified, and holding along the same run, tighter
    // than every paper variant.
    let sdp = run.sdp.as_ref().expect("requested");
    let (c, k) = (sdp.certificate.as_ref().expect("spong1 FF8 is SDP-certified"), sdp.check.as_ref().unwrap());
    assert!(k.hypotheses_hold && k.min_envelope_margin > -1e-9, "{k:?}");
    assert!(c.ultimate_link_error_bound_rad >= k.measured_ultimate_link_error_rad);
    for v in &certified {
        assert!(c.ultimate_link_error_bound_rad < v.variant.certificate.ultimate_link_error_bound_rad);
    }
}

#[test]
fn a_deliberately_wrong_certificate_is_caught() {
    let arm = load_named("spong1").unwrap();
    let plant = Plant::<1>::new(&arm).unwrap();
    let (config, trajectory) = scenario::<1>("spong1", ControllerKind::Ff8, &arm);
    let trace = short_run(&plant, &config, &trajectory, 1.0);
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let ticks = ticks::ticks(&mut system, &trace, 1);
    let desired: Vec<_> = ticks.iter().map(|t| t.desired.clone()).collect();
    let initial = ticks[0].initial_v(&system.p, &system.dv);
    let gear = *plant.model().gear_ratio();
    let v =
        paper::paper_variant(&system, Coordinates::link_side(&gear), &desired, Knowledge::APosteriori, &initial, 16);
    let range = v.constants.configuration.deflection_range_rad.clone();
    let good = check::check_run(&system.p, &system.dv, &v.certificate, &v.coordinates, &range, &ticks).unwrap();
    assert!(good.hypotheses_hold && v.certificate.certified);
    // The paper's bounds are ~10⁵ times conservative here, so doubling σ_2 goes unnoticed;
    // shrinking the ultimate set to the measured error's scale does not.
    let mut wrong = v.certificate.clone();
    wrong.sigma_2 *= 2.0;
    assert!(check::check_run(&system.p, &system.dv, &wrong, &v.coordinates, &range, &ticks).is_ok());
    wrong.ultimate_v *= 1e-12;
    wrong.rho_2 *= 1e-12;
    let err = check::check_run(&system.p, &system.dv, &wrong, &v.coordinates, &range, &ticks).unwrap_err();
    assert!(err.v > err.envelope);
}

#[test]
fn lead_lag_feedback_is_outside_proposition_8_1() {
    let arm = load_named("spong1").unwrap();
    let plant = Plant::<1>::new(&arm).unwrap();
    let (mut config, _) = scenario::<1>("spong1", ControllerKind::Ff7, &arm);
    config.velocity_feedback[0] = fw_core::VelocityFeedbackSpec::LeadLag {
        gain_nm_s_per_rad: 0.006,
        zero_rad_per_s: 50.0,
        pole_rad_per_s: 500.0,
    };
    let e = ErrorSystem::new(&plant, &config).unwrap_err();
    assert!(e.to_string().contains("static K_v"), "{e}");
}

#[test]
fn printed_rows_say_a_priori_for_ff7_and_a_posteriori_for_ff8_and_certified_paper_rows_say_estimate() {
    let arm = load_named("spong1").unwrap();
    let plant = Plant::<1>::new(&arm).unwrap();
    let options =
        certificate::Options { points_per_joint: 16, search_points_per_joint: 8, scaling_search_rounds: 1, sdp: false };
    for (ff, basis, other) in
        [(ControllerKind::Ff7, "a priori", "a posteriori"), (ControllerKind::Ff8, "a posteriori", "a priori")]
    {
        let (config, trajectory) = scenario::<1>("spong1", ff, &arm);
        let trace = short_run(&plant, &config, &trajectory, 0.5);
        let run = certificate::certify_run(
            &plant,
            &config,
            &trace,
            &certificate::testing::short_run_loop(&plant, &config, &trajectory),
            &options,
        )
        .unwrap();
        let lines = certificate::report::lines("spong1", &run);
        assert_eq!(lines.lines().count(), run.variants.len());
        for line in lines.lines() {
            assert!(line.contains(&format!(" {basis} ")) && !line.contains(other), "{ff:?}: {line}");
            // The paper certificate's suprema are sampled: never a bare "yes".
            assert!(!line.ends_with("  yes"), "{line}");
        }
        let certified = run.variants.iter().filter(|v| v.variant.certificate.certified).count();
        assert_eq!(lines.matches(certificate::report::PAPER_CERTIFIED).count(), certified, "{lines}");
        if ff == ControllerKind::Ff8 {
            assert!(certified > 0, "spong1 FF8 is paper-certified: {lines}");
        }
        // The JSON carries the same label.
        let json = serde_json::to_value(&run).unwrap();
        assert_eq!(json["knowledge"], if ff == ControllerKind::Ff8 { "a-posteriori" } else { "a-priori" });
    }
}

#[test]
fn a_plant_heavier_than_the_controllers_model_is_refused_and_the_exact_one_is_certified() {
    let arm = load_named("spong1").unwrap();
    let (config, trajectory) = scenario::<1>("spong1", ControllerKind::Ff8, &arm);
    let options =
        certificate::Options { points_per_joint: 16, search_points_per_joint: 8, scaling_search_rounds: 1, sdp: false };
    let exact = Plant::<1>::new(&arm).unwrap();
    let run = certificate::certify_run(
        &exact,
        &config,
        &short_run(&exact, &config, &trajectory, 0.5),
        &certificate::testing::short_run_loop(&exact, &config, &trajectory),
        &options,
    );
    assert!(run.unwrap().variants.iter().any(|v| v.variant.certificate.certified));
    let mut heavy_arm = arm.clone();
    heavy_arm.joints[0].link.mass_kg *= 1.1;
    let heavy = Plant::<1>::new(&heavy_arm).unwrap();
    let trace = short_run(&heavy, &config, &trajectory, 0.5);
    let err = certificate::certify_run(
        &heavy,
        &config,
        &trace,
        &certificate::testing::short_run_loop(&heavy, &config, &trajectory),
        &options,
    )
    .unwrap_err();
    assert_eq!(
        err,
        certificate::CertifyError::NotApplicable(certificate::error_system::NotApplicable::ModelMismatch {
            field: "link_mass_kg",
            joint: Some(0)
        })
    );
    assert!(err.to_string().contains("link_mass_kg of joint 0"), "{err}");
}
