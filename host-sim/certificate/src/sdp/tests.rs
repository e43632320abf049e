//! The `V̇` decomposition behind every LMI against a finite difference of `V` along the exact
//! motion (it builds the internal [`Problem`], [`Vertex`] and [`Decision`], so it lives here).

use super::certificate::value_working;
use super::features::{AffineDynamics, Parametrization, affine_dynamics};
use super::lmi::{Decision, Problem, Vertex};
use super::springs::{SpringSector, deflection_rad, spring_energy_sum};
use crate::coordinates::Coordinates;
use crate::error_system::{ErrorSystem, FeedforwardKind, mass_matrix};
use crate::testing::{planar2_scenario, short_run};
use crate::ticks;
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};

/// `∫₀¹ ∇r̄(θ_d + sΔθ) ds` by 8-point Gauss–Legendre (working coordinates).
fn mean_gradient(d: &AffineDynamics, qd: &[f64], dq: &[f64], m: usize) -> DMatrix<f64> {
    let nodes = [
        (0.183_434_642_495_649_8, 0.362_683_783_378_362),
        (0.525_532_409_916_329, 0.313_706_645_877_887_3),
        (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
        (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    ];
    let mut acc = DMatrix::zeros(2 * m, 2 * m);
    for (x, w) in nodes {
        for s in [0.5 * (1.0 - x), 0.5 * (1.0 + x)] {
            let a: Vec<f64> = (0..m).map(|i| qd[i] + s * dq[i]).collect();
            let phi: Vec<f64> = d.parametrization.features.iter().map(|f| f.value(&a)).collect();
            acc += d.rbar_gradient.at(&phi) * (0.5 * w);
        }
    }
    acc
}

/// planar2 with its elbow a harmonic drive whose corners (1.5, 4 N·m) its 5.9 N·m gravity load
/// crosses; `config` gets the arm's model.
fn with_elbow_harmonic_drive(mut config: fw_core::Config<2>) -> (plant::plant::Plant<2>, fw_core::Config<2>) {
    let mut arm = plant::load::load_named("planar2").unwrap();
    arm.joints[1].drive.spring = fw_core::SpringSpec::HarmonicDrive {
        k1_link_side_nm_per_rad: 10e3,
        k2_link_side_nm_per_rad: 16e3,
        k3_link_side_nm_per_rad: 20e3,
        t1_link_side_nm: 1.5,
        t2_link_side_nm: 4.0,
    };
    config.model = arm.arm_model_spec::<2>().unwrap();
    (plant::plant::Plant::<2>::new(&arm).unwrap(), config)
}

#[test]
fn dissipation_matrix_reproduces_v_dot_along_the_exact_motion() {
    // [z; w]ᵀ L [z; w] at σ = 0, λ = 0 with the actual M(θ), C(θ,θ̇), C(θ,θ̇_d), Ḡ must equal
    // dV/dt from a central difference of V along the plant's motion: this checks the derivation
    // of V̇ (Christoffel identities, C(θ,a)b = C(θ,b)a, the mean-value Ḡ) behind every LMI.
    // With a harmonic drive at the elbow too, whose corners the gravity load crosses: `V` then holds
    // the spring's energy term and `Ḡ` its mean remainder slope (springs.rs).
    for (ff, harmonic) in [FeedforwardKind::Ff7, FeedforwardKind::Ff8, FeedforwardKind::Rigid]
        .into_iter()
        .flat_map(|ff| [(ff, false), (ff, true)])
    {
        let (plant, config, trajectory) = planar2_scenario(ff);
        let (plant, config) = if harmonic { with_elbow_harmonic_drive(config) } else { (plant, config) };
        let energy_sector: Vec<SpringSector> = if harmonic && ff != FeedforwardKind::Ff8 {
            vec![SpringSector {
                joint: 1,
                range_rad: f64::INFINITY,
                desired_deflection_rad: 0.0,
                linear_stiffness_nm_per_rad: plant.model().springs()[1].stiffness_at_zero_nm_per_rad(),
                stiffness_range_nm_per_rad: (0.0, 0.0),
                curvature_bound_nm_per_rad2: 0.0,
                desired_deflection_rate_rad_per_s: 0.0,
            }]
        } else {
            vec![]
        };
        let trace = short_run(&plant, &config, &trajectory, 0.4);
        let mut system = ErrorSystem::new(&plant, &config).unwrap();
        let gear = *plant.model().gear_ratio();
        let c = Coordinates::link_side(&gear);
        let dynamics = affine_dynamics(&system, &c, &Parametrization::planar(2), 1e-9).unwrap();
        let mut rng = rand::rngs::StdRng::seed_from_u64(17);
        let n = 4;
        let decision = Decision {
            q: {
                let a = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
                &a * a.transpose() * 1e4
            },
            pi: DMatrix::from_fn(n, n, |_, _| rng.random_range(-5.0..5.0)),
            mu: 0.7,
            lambda: DVector::zeros(n),
            level: 0.0,
            multipliers: vec![],
        };
        let cert_like = |mass: &DMatrix<f64>, dq: &DVector<f64>, dqd: &DVector<f64>| {
            value_working(
                &decision.q,
                &decision.pi,
                decision.mu,
                &c.form(mass),
                &c.displacement(dq),
                &c.displacement(dqd),
            )
        };
        for row in trace.iter().step_by(577).skip(1) {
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
                cert_like(&mass_matrix(&plant, &xs[..4]), &dq, &dqd)
                    + decision.mu * spring_energy_sum(&system, &energy_sector, d.angle.as_slice(), dq.as_slice())
            };
            let h = 1e-6;
            let fd = (v_at(h) - v_at(-h)) / (2.0 * h);
            let tick = &ticks::ticks(&mut system, std::slice::from_ref(row), 1)[0];
            let q = &tick.desired.angle + &tick.angle_error;
            let to = |a: Vec<Vec<f64>>| c.form(&DMatrix::from_fn(n, n, |r, k| a[r][k]));
            let dynamics_of = plant.dynamics();
            // The spring's exact mean remainder slope over [δ_d, δ] and its energy's rate term.
            let (mut spring, mut spring_rate) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
            for sector in &energy_sector {
                let (j, law) = (sector.joint, plant.model().springs()[sector.joint]);
                let (d, dd) = (
                    deflection_rad(q.as_slice(), 2, j, gear[j]),
                    deflection_rad(tick.desired.angle.as_slice(), 2, j, gear[j]),
                );
                let slope = (law.nonlinear_remainder(d).0 - law.nonlinear_remainder(dd).0) / (d - dd);
                let rate = deflection_rad(tick.desired.velocity.as_slice(), 2, j, gear[j]);
                let form = c.form(&sector.deflection_form(2, gear[j]));
                spring += &form * slope;
                spring_rate += form * ((slope - law.nonlinear_remainder(dd).1) * rate);
            }
            let vertex = Vertex {
                mass: c.form(&tick.mass),
                coriolis_actual: to(dynamics_of.coriolis_christoffel(q.as_slice(), &x[4..])),
                coriolis_desired: to(dynamics_of.coriolis_christoffel(q.as_slice(), tick.desired.velocity.as_slice())),
                gradient: mean_gradient(
                    &dynamics,
                    &tick.desired.angle.as_slice()[..2],
                    &tick.angle_error.as_slice()[..2],
                    2,
                ) + &spring,
                spring,
                spring_rate,
                margins: Default::default(),
            };
            let weight = if ff == FeedforwardKind::Ff8 { 0.0 } else { 1.0 };
            let problem = Problem {
                n,
                p: c.form(&system.p),
                dv: c.form(&system.dv),
                gradient_weight: weight,
                vertices: vec![],
                params: vec![],
                constants: (DMatrix::zeros(n, n), DMatrix::zeros(n, n), DMatrix::zeros(n, n)),
                spring_bounds: (DMatrix::zeros(n, n), DMatrix::zeros(n, n)),
                initial_spring_energy: 0.0,
                mass_vertices: vec![],
                spring_rows: vec![],
                multipliers: 0,
                disturbance: DVector::zeros(n),
                link: DMatrix::zeros(2, 2 * n),
                region: None,
                initial: (DMatrix::zeros(n, n), DVector::zeros(n), DVector::zeros(n)),
                springs: vec![],
            };
            let l = problem.dissipation(&decision, &vertex, 0.0, 1.0);
            // w = e + C(θ,θ̇_d)Δθ̇ + s_g(r̄(θ) − r̄(θ_d)), working coordinates.
            let mut xq = q.as_slice().to_vec();
            xq.extend([0.0; 4]);
            let mut xq_d = tick.desired.angle.as_slice().to_vec();
            xq_d.extend([0.0; 4]);
            let cd = dynamics_of.coriolis_christoffel(q.as_slice(), tick.desired.velocity.as_slice());
            let cd = DMatrix::from_fn(n, n, |r, k| cd[r][k]);
            let w = &tick.perturbation + cd * &tick.velocity_error + (system.rbar(&xq) - system.rbar(&xq_d)) * weight;
            let mut zw = c.displacement(&tick.angle_error).as_slice().to_vec();
            zw.extend(c.displacement(&tick.velocity_error).iter());
            zw.extend(c.force(&w).iter());
            let zw = DVector::from_vec(zw);
            let structured = zw.dot(&(&l * &zw));
            assert!(
                (fd - structured).abs() < 1e-5 * fd.abs().max(1e-3),
                "{ff:?} (harmonic drive: {harmonic}) t = {}: finite difference {fd} vs LMI form {structured}",
                row.time_s
            );
        }
    }
}

/// `row_gains` against the closed form on a diagonal `H`, the bound attained at `z ∝ H⁻¹g`, no
/// random state of `V ≤ ℓ` beyond it, and the vertex maximum covering the interior of an affine
/// box (the convexity the per-joint bounds rest on).
#[test]
fn per_joint_gains_are_exact_tight_and_maximal_at_the_box_vertices() {
    use super::verify::row_gains;
    let h = DMatrix::from_diagonal(&DVector::from_vec(vec![4.0, 0.25, 9.0]));
    let g = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let gains = row_gains(&h, &g).unwrap();
    assert!((gains[0] - 0.25).abs() < 1e-15 && (gains[1] - 4.0).abs() < 1e-15, "{gains:?}");
    assert!(row_gains(&(-&h), &g).is_none(), "an indefinite H has no bound");

    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let random_pd = |rng: &mut rand::rngs::StdRng, n: usize, shift: f64| {
        let a = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        &a * a.transpose() + DMatrix::identity(n, n) * shift
    };
    let n = 4;
    let h = random_pd(&mut rng, n, 0.5);
    let g = DMatrix::from_fn(2, n, |r, c| if r == c { 1.0 } else { 0.0 });
    let gains = row_gains(&h, &g).unwrap();
    let level = 0.7;
    let hinv = h.clone().try_inverse().unwrap();
    for (i, gain) in gains.iter().enumerate() {
        let gi = g.row(i).transpose();
        let z = &hinv * &gi * (2.0 * level / gain).sqrt();
        assert!((0.5 * z.dot(&(&h * &z)) - level).abs() < 1e-12, "on the level set");
        assert!((gi.dot(&z) - (2.0 * level * gain).sqrt()).abs() < 1e-12, "attained");
    }
    for _ in 0..2000 {
        let z = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        let z = &z * (2.0 * level / z.dot(&(&h * &z))).sqrt();
        for (i, gain) in gains.iter().enumerate() {
            assert!(z[i].abs() <= (2.0 * level * gain).sqrt() * (1.0 + 1e-12));
        }
    }

    // H(p) = H0 + p1 A1 + p2 A2 with H ≻ 0 at the four vertices of |p| ≤ 1.
    let h0 = random_pd(&mut rng, n, 3.0);
    let sym = |rng: &mut rand::rngs::StdRng| {
        let a = DMatrix::from_fn(n, n, |_, _| rng.random_range(-0.4..0.4));
        (&a + a.transpose()) * 0.5
    };
    let (a1, a2) = (sym(&mut rng), sym(&mut rng));
    let at = |p1: f64, p2: f64| &h0 + &a1 * p1 + &a2 * p2;
    let mut vertex_max = [0.0_f64; 2];
    for (p1, p2) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
        for (m, g) in vertex_max.iter_mut().zip(row_gains(&at(p1, p2), &g).unwrap()) {
            *m = m.max(g);
        }
    }
    for _ in 0..2000 {
        let (p1, p2) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        for (m, g) in vertex_max.iter().zip(row_gains(&at(p1, p2), &g).unwrap()) {
            assert!(g <= m * (1.0 + 1e-12), "interior gain {g} above the vertex maximum {m}");
        }
    }
}

/// The planar2 search timed inside this crate (quick to rebuild while tuning; the numbers in
/// docs/results.md come from host-sim's `sdp_timing` example, the same computation):
/// `cargo test --profile test -p certificate --lib timing -- --ignored --nocapture`.
#[test]
#[ignore = "seconds to minutes: the default search on planar2"]
fn timing_planar2_default_search() {
    use super::options::SdpOptions;
    use super::search::certify;
    for ff in [FeedforwardKind::Ff7, FeedforwardKind::Ff8, FeedforwardKind::Rigid] {
        let (plant, config, trajectory) = planar2_scenario(ff);
        let mut system = ErrorSystem::new(&plant, &config).unwrap();
        let crate::testing::SdpInputs { desired, initial, sampled, .. } =
            crate::testing::sdp_inputs(&mut system, &config, &trajectory);
        let (start, cpu0) = (std::time::Instant::now(), cpu_s());
        let c = certify(&system, &desired, &sampled, &initial, &SdpOptions::default()).unwrap();
        eprintln!(
            "{ff:?}: {} vertices, {} σ / {} SDPs, {:.2} s wall, {:.2} s CPU, profile {:?}, bound {:.4e} rad (joints {:?}), σ {:.3}, region {:.3?}",
            c.vertices,
            c.profile.candidates,
            c.sdp_solves,
            start.elapsed().as_secs_f64(),
            cpu_s() - cpu0,
            c.profile,
            c.ultimate_link_error_bound_rad,
            c.ultimate_joint_error_bound_rad,
            c.sigma_per_s,
            c.region_rad_per_s,
        );
    }
}

/// CPU seconds of this process, all threads (Linux `/proc/self/stat`, 100 ticks/s; 0 elsewhere).
fn cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

/// Random planar2 states for the parametrization tests: link angles (half of them at
/// `θ2 = ±π/2`, where `sin θ2 = ±1`), desired velocities in the box and error velocities in the
/// region (half of them on its boundary, at box corners of `θ̇_d`), all in working coordinates.
fn random_state(
    rng: &mut rand::rngs::StdRng,
    velocity_box: &[f64],
    region: &[f64],
) -> (Vec<f64>, DVector<f64>, DVector<f64>) {
    let n = velocity_box.len();
    let edge = rng.random_bool(0.5);
    let mut q: Vec<f64> = (0..n).map(|_| rng.random_range(-3.2..3.2)).collect();
    if edge {
        q[1] = if rng.random_bool(0.5) { 1.0 } else { -1.0 } * std::f64::consts::FRAC_PI_2;
    }
    let desired = DVector::from_fn(n, |j, _| {
        let u: f64 = if edge { if rng.random_bool(0.5) { 1.0 } else { -1.0 } } else { rng.random_range(-1.0..1.0) };
        u * velocity_box[j]
    });
    // Inside Σ_j (Δθ̇_j/γ_j)² ≤ 1 over the coupled joints (the region), anything elsewhere.
    let mut u: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let coupled: Vec<usize> = (0..n).filter(|&j| region[j].is_finite()).collect();
    let norm = coupled.iter().map(|&j| u[j] * u[j]).sum::<f64>().sqrt().max(1e-300);
    let radius = if edge { 1.0 } else { rng.random_range(0.0..1.0) };
    for &j in &coupled {
        u[j] *= radius / norm;
    }
    let error = DVector::from_fn(n, |j, _| if region[j].is_finite() { u[j] * region[j] } else { u[j] * 10.0 });
    (q, desired, error)
}

/// `M(θ)`, `C(θ, θ̇)`, `C(θ, θ̇_d)` and `∇r̄(ξ)` of planar2 in working coordinates, from the plant.
fn exact_matrices(
    system: &ErrorSystem<'_, 2>,
    c: &Coordinates,
    q: &[f64],
    desired: &DVector<f64>,
    error: &DVector<f64>,
    xi: &[f64],
) -> Vertex {
    let plant = system.plant();
    let n = 4;
    let plant_velocity = |v: &DVector<f64>| -> Vec<f64> { (0..n).map(|j| v[j] / c.scale[j]).collect() };
    let to = |a: Vec<Vec<f64>>| c.form(&DMatrix::from_fn(n, n, |r, k| a[r][k]));
    let dynamics = plant.dynamics();
    let gravity = plant.model().gravity();
    let ql: [f64; 2] = [xi[0], xi[1]];
    Vertex {
        mass: c.form(&mass_matrix(plant, q)),
        coriolis_actual: to(dynamics.coriolis_christoffel(q, &plant_velocity(&(desired + error)))),
        coriolis_desired: to(dynamics.coriolis_christoffel(q, &plant_velocity(desired))),
        gradient: DMatrix::from_fn(n, n, |r, k| {
            if r < 2 && k < 2 {
                let e: [f64; 2] = core::array::from_fn(|i| if i == k { 1.0 } else { 0.0 });
                gravity.torques_and_rate(&ql, &e).1[r] / (c.scale[r] * c.scale[k])
            } else {
                0.0
            }
        }),
        spring: DMatrix::zeros(n, n),
        spring_rate: DMatrix::zeros(n, n),
        margins: Default::default(),
    }
}

/// The setup of planar2 FF7 and its problem at region factor 4.
fn planar2_problem(
    system: &mut ErrorSystem<'_, 2>,
    trajectory: &plant::trajectory::Trajectory<2>,
    sampled: &crate::sampled::SampledData,
    options: &super::options::SdpOptions,
) -> (super::setup::Setup, Vec<f64>, Problem, Vec<String>) {
    use super::certificate::SdpInitial;
    let desired = crate::error_system::desired_along(system, trajectory, 1e-3);
    let q0 = desired.first().unwrap().angle.clone();
    let setup = super::setup::Setup::new(system, &desired, sampled, &SdpInitial::zero(q0), options).unwrap();
    let region = setup.region(4.0, options);
    let (problem, labels) = Problem::new(&setup, &region, options).unwrap();
    (setup, region, problem, labels)
}

/// One parameter set for `C(θ, θ̇_d)` (in `e` and in the cubic term, with `C(θ, Δθ̇)` the rest):
/// at every sampled state the parameters lie in the box and the box's affine matrices are the
/// plant's `M`, `C(θ, θ̇)`, `C(θ, θ̇_d)` and `∇r̄`; and the fitted `C` is planar2's closed form
/// `C(θ, a) = ½(a_2 D + (Da)e_2ᵀ − e_2(Da)ᵀ)` with `D = ∂M/∂θ_2 = −sin θ_2 A` from `M`'s `cos θ_2`
/// term `A = [[2b, b], [b, 0]]` (links).
#[test]
fn one_coriolis_group_reproduces_m_and_c_exactly_and_is_planar2s_closed_form() {
    let options = super::options::SdpOptions::default();
    let (plant, config, trajectory) = planar2_scenario(FeedforwardKind::Ff7);
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let sampled = crate::testing::short_run_loop(&plant, &config, &trajectory).sampled_data().unwrap();
    let (setup, region, problem, labels) = planar2_problem(&mut system, &trajectory, &sampled, &options);
    let c = setup.coordinates.clone();
    // M: cos θ2; θ̇_d1, θ̇_d2, Δθ̇1, Δθ̇2 times sin θ2 (one group each); ∇r̄: sin θ1, sin(θ1+θ2).
    assert_eq!(labels.len(), 7, "{labels:?}");
    assert_eq!(labels.iter().filter(|l| l.contains("θ̇_d")).count(), 2, "{labels:?}");
    assert_eq!(labels.iter().filter(|l| l.contains("Δθ̇")).count(), 2, "{labels:?}");
    assert_eq!(problem.vertices.len(), 128);
    let features = &setup.dynamics.parametrization.features;
    let (cos2, a) = setup.dynamics.mass.terms.first().map(|(k, a)| (*k, a.clone())).unwrap();
    assert_eq!(features[cos2].label(), "cos(θ2)");
    let b = a[(0, 1)];
    assert!(b > 0.0);
    let mut pattern = DMatrix::zeros(4, 4);
    pattern[(0, 0)] = 2.0 * b;
    pattern[(0, 1)] = b;
    pattern[(1, 0)] = b;
    assert!((&a - &pattern).amax() < 1e-12 * b, "{a}");
    let mut rng = rand::rngs::StdRng::seed_from_u64(23);
    let rel = |x: &DMatrix<f64>, y: &DMatrix<f64>| (x - y).amax() / y.amax().max(1e-300);
    for _ in 0..2000 {
        let (q, desired, error) = random_state(&mut rng, &setup.velocity_box, &region);
        let xi: Vec<f64> = (0..2).map(|_| rng.random_range(-3.2..3.2)).collect();
        let phi: Vec<f64> = features.iter().map(|f| f.value(&q[..2])).collect();
        let phi_g: Vec<f64> = features.iter().map(|f| f.value(&xi)).collect();
        let s = problem.parameters_of(&phi, &phi_g, desired.as_slice(), error.as_slice());
        assert!(s.iter().all(|v| v.abs() <= 1.0 + 1e-12), "outside the box: {s:?}");
        let at = problem.at(&s);
        let exact = exact_matrices(&system, &c, &q, &desired, &error, &xi);
        assert!(rel(&at.mass, &exact.mass) < 1e-9, "M");
        assert!(rel(&at.coriolis_desired, &exact.coriolis_desired) < 1e-9, "C(θ, θ̇_d)");
        assert!(rel(&at.coriolis_actual, &exact.coriolis_actual) < 1e-9, "C(θ, θ̇)");
        assert!(rel(&at.gradient, &exact.gradient) < 1e-9, "∇r̄");
        // The closed form from M alone.
        let d = &a * -q[1].sin();
        let v = &desired + &error;
        let dv = &d * &v;
        let mut e2 = DVector::zeros(4);
        e2[1] = 1.0;
        let closed = (&d * v[1] + &dv * e2.transpose() - &e2 * dv.transpose()) * 0.5;
        assert!(rel(&closed, &exact.coriolis_actual) < 1e-9, "closed form {closed} vs {}", exact.coriolis_actual);
    }
}

/// The reduced vertex set is sound: a planar2 FF7 candidate verified at its 128 vertices keeps
/// the dissipation LMI negative definite at 10,000 random states meeting the hypotheses, with
/// the plant's exact `M(θ)`, `C(θ, θ̇)`, `C(θ, θ̇_d)` and `∇r̄(ξ)` (any `ξ`: the LMI is affine in
/// `Ḡ`, a mean of such values).
#[test]
fn the_reduced_vertex_lmis_hold_at_random_states_in_the_box() {
    use super::search::certify;
    use super::verify::scaled_max_eigenvalue;
    let options = super::options::SdpOptions {
        sigma_grid_per_s: vec![3.0, 10.0, 30.0],
        golden_iterations: 0,
        region_factors: vec![4.0],
        ..super::options::SdpOptions::default()
    };
    let (plant, config, trajectory) = planar2_scenario(FeedforwardKind::Ff7);
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let sampled = crate::testing::short_run_loop(&plant, &config, &trajectory).sampled_data().unwrap();
    let (setup, region, problem, _) = planar2_problem(&mut system, &trajectory, &sampled, &options);
    let desired = crate::error_system::desired_along(&mut system, &trajectory, 1e-3);
    let q0 = desired.first().unwrap().angle.clone();
    let cert = certify(&system, &desired, &sampled, &super::certificate::SdpInitial::zero(q0), &options).unwrap();
    assert_eq!(cert.region_rad_per_s, region);
    let d = Decision::of(&cert);
    let c = setup.coordinates.clone();
    let mut rng = rand::rngs::StdRng::seed_from_u64(29);
    let mut worst = f64::NEG_INFINITY;
    for _ in 0..10_000 {
        let (q, desired, error) = random_state(&mut rng, &setup.velocity_box, &region);
        let xi: Vec<f64> = (0..2).map(|_| rng.random_range(-3.2..3.2)).collect();
        let exact = exact_matrices(&system, &c, &q, &desired, &error, &xi);
        let (top, _) = scaled_max_eigenvalue(&problem.dissipation(&d, &exact, cert.sigma_per_s, 1.0));
        worst = worst.max(top);
    }
    eprintln!(
        "worst scaled eigenvalue over 10,000 states: {worst:.3e} (vertices: {:.3e})",
        cert.worst_vertex_eigenvalue
    );
    assert!(worst < 0.0, "the dissipation inequality fails at a state in the box: {worst}");
}

/// The link tube's `w̄` (`setup.rs`) covers `|w_i|` at random times and configurations within the
/// tube of the desired one, with the plant's exact `M(θ)` and `C(θ, θ̇_d)` (not the fit), for FF7
/// and the rigid baseline; it is below the every-configuration `w̄` on the link rows; and without
/// its spread term (a tube of zero width stated for a wider one) some state exceeds it.
#[test]
fn the_link_tube_disturbance_bound_covers_the_exact_w_within_the_tube() {
    use super::sampled_terms::MotorErrorBounds;
    use super::setup::Setup;
    let tube = [0.02, 0.03];
    for kind in [FeedforwardKind::Ff7, FeedforwardKind::Rigid] {
        let (plant, config, trajectory) = planar2_scenario(kind);
        let mut system = ErrorSystem::new(&plant, &config).unwrap();
        let sampled = crate::sampled::SampledData::continuous(2);
        let desired = crate::error_system::desired_along(&mut system, &trajectory, 1e-2);
        // Fine samples: the times between the 10 ms samples, and the mutation's own samples (so
        // the time margin does not hide the missing spread term).
        let fine = crate::error_system::desired_along(&mut system, &trajectory, 1e-4);
        let initial = super::certificate::SdpInitial::zero(desired[0].angle.clone());
        let with = |samples: &crate::error_system::DesiredSamples, t: Option<[f64; 2]>| {
            let hypotheses = MotorErrorBounds {
                angle_rad: vec![0.01; 2],
                velocity_rad_per_s: vec![0.05; 2],
                acceleration_rad_per_s2: vec![0.5; 2],
                link_angle_rad: t.map(|t| t.to_vec()),
                deflection_rad: None,
            };
            let options = super::options::SdpOptions {
                disturbance_margin: 0.0,
                motor_error_hypotheses: Some(hypotheses),
                ..super::options::SdpOptions::default()
            };
            Setup::new(&system, samples, &sampled, &initial, &options).unwrap()
        };
        let (global, local) = (with(&desired, None), with(&desired, Some(tube)));
        // The mutation: a zero-width tube stated for states in the wider one.
        let zero = with(&fine, Some([0.0; 2]));
        let c = local.coordinates.clone();
        eprintln!(
            "{kind:?}: w̄ every configuration {:?}, in the tube {:?}",
            global.w_bar.as_slice(),
            local.w_bar.as_slice()
        );
        assert!((0..4).all(|i| local.w_bar[i] <= global.w_bar[i]));
        assert!(local.w_bar[1] < 0.9 * global.w_bar[1], "the tube gains nothing on link 2");
        let coulomb = c.force(&system.coulomb_nm);
        let mut rng = rand::rngs::StdRng::seed_from_u64(41);
        let (mut worst, mut beyond_zero) = (0.0_f64, 0usize);
        for _ in 0..20_000 {
            let d = &fine[rng.random_range(0..fine.len())];
            let mut q = d.angle.clone();
            for (i, t) in tube.iter().enumerate() {
                q[i] += if rng.random_bool(0.3) {
                    t * if rng.random_bool(0.5) { 1.0 } else { -1.0 }
                } else {
                    rng.random_range(-t..*t)
                };
            }
            let v = d.velocity.as_slice();
            let cd = plant.dynamics().coriolis_christoffel(q.as_slice(), v);
            let cd = DMatrix::from_fn(4, 4, |r, k| cd[r][k]);
            let mut w =
                -(mass_matrix(&plant, q.as_slice()) * &d.acceleration) - cd * &d.velocity - &system.d0 * &d.velocity;
            if kind == FeedforwardKind::Rigid {
                let mut x = d.angle.as_slice().to_vec();
                x.extend(std::iter::repeat_n(0.0, 4));
                w -= system.rbar(&x) + &system.r * &d.angle;
            }
            let w = c.force(&w);
            for i in 0..4 {
                let room = local.w_bar[i] - coulomb[i];
                worst = worst.max(w[i].abs() / room.max(f64::MIN_POSITIVE));
                beyond_zero += usize::from(w[i].abs() > zero.w_bar[i] - coulomb[i]);
            }
        }
        eprintln!("{kind:?}: worst |w|/w̄ in the tube {worst:.4}, {beyond_zero} states beyond the zero-width bound");
        assert!(worst <= 1.0, "{kind:?}: |w| exceeds the tube's w̄ (ratio {worst})");
        assert!(beyond_zero > 0, "{kind:?}: the spread term is never needed: the test cannot fail");
    }
}

/// The fixed point's comparisons with a tube: a stated tube must be undercut by a derived one, and
/// an unstated tube asks nothing.
#[test]
fn hypotheses_compare_with_and_without_a_tube() {
    use super::sampled_terms::MotorErrorBounds;
    let b = |e: f64, tube: Option<f64>| MotorErrorBounds {
        angle_rad: vec![e, 1.0],
        velocity_rad_per_s: vec![1.0, 1.0],
        acceleration_rad_per_s2: vec![1.0, 1.0],
        link_angle_rad: tube.map(|t| vec![t, 0.5]),
        deflection_rad: None,
    };
    let stated = b(2.0, Some(2.0));
    assert!(!b(1.0, Some(1.0)).strictly_below(&stated), "1.0 is not below the stated 1.0 of the other rows");
    let mut derived = b(1.5, Some(1.0));
    derived.velocity_rad_per_s = vec![0.5, 0.5];
    derived.acceleration_rad_per_s2 = vec![0.5, 0.5];
    derived.angle_rad = vec![1.5, 0.5];
    derived.link_angle_rad = Some(vec![1.0, 0.25]);
    assert!(derived.strictly_below(&stated));
    // A tube above its hypothesis, or none derived against a stated one, does not close.
    derived.link_angle_rad = Some(vec![2.5, 0.25]);
    assert!(!derived.strictly_below(&stated));
    derived.link_angle_rad = None;
    assert!(!derived.strictly_below(&stated));
    // No tube stated: the derived one is not compared.
    let untubed = b(2.0, None);
    derived.link_angle_rad = Some(vec![9.0, 9.0]);
    assert!(derived.strictly_below(&untubed));
    assert_eq!(stated.scaled(2.0).link_angle_rad, Some(vec![4.0, 1.0]));
}

#[test]
fn deflection_ranges_compare_and_a_linear_spring_states_none() {
    use super::sampled_terms::MotorErrorBounds;
    let b = |range: Option<Vec<f64>>| MotorErrorBounds {
        angle_rad: vec![1.0, 1.0],
        velocity_rad_per_s: vec![1.0, 1.0],
        acceleration_rad_per_s2: vec![1.0, 1.0],
        link_angle_rad: None,
        deflection_rad: range,
    };
    let shrink = |r: Option<Vec<f64>>| MotorErrorBounds {
        angle_rad: vec![0.5, 0.5],
        velocity_rad_per_s: vec![0.5, 0.5],
        acceleration_rad_per_s2: vec![0.5, 0.5],
        ..b(r)
    };
    let stated = b(Some(vec![f64::INFINITY, 0.02]));
    // Joint 1's spring is linear (∞ on both sides): only joint 2's range must be proven.
    assert!(shrink(Some(vec![f64::INFINITY, 0.019])).strictly_below(&stated));
    assert!(!shrink(Some(vec![f64::INFINITY, 0.02])).strictly_below(&stated));
    assert!(!shrink(Some(vec![0.5, 0.019])).strictly_below(&b(Some(vec![0.4, 0.02]))));
    // A stated range must be derived; none stated needs none.
    assert!(!shrink(None).strictly_below(&stated));
    assert!(shrink(Some(vec![f64::INFINITY, 9.0])).strictly_below(&b(None)));
    assert_eq!(stated.scaled(2.0).deflection_rad, Some(vec![f64::INFINITY, 0.04]));
    assert!(b(Some(vec![1.0])).validate(2).is_err());
    assert!(b(Some(vec![1.0, 0.0])).validate(2).is_err());
    assert!(b(Some(vec![f64::INFINITY, 1.0])).validate(2).is_ok());
}

/// The cover's problem (`cover.rs`) of planar2 FF7 (the cover applies to any serial chain).
fn planar2_cover() -> (super::setup::Setup, Problem, Plant2) {
    let (plant, config, trajectory) = planar2_scenario(FeedforwardKind::Ff7);
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let sampled = crate::testing::short_run_loop(&plant, &config, &trajectory).sampled_data().unwrap();
    let options = super::options::SdpOptions { configuration_cover: true, ..Default::default() };
    let (setup, _, problem, _) = planar2_problem(&mut system, &trajectory, &sampled, &options);
    drop(system);
    (setup, problem, plant)
}

type Plant2 = plant::plant::Plant<2>;

/// Each remainder of a cover box enters `zᵀLz` exactly as `Problem::uncertainties` states
/// (`lmi.rs`, `Margins`): the dissipation matrix re-assembled with the perturbed matrix, minus the
/// unperturbed one, against `(Az)ᵀE(Bz)`, for random decisions, remainders `E` and states `z`; and
/// `H`'s remainder as `Problem::hessian_uncertainty` states.
#[test]
fn cover_remainders_enter_the_lmis_as_stated() {
    use super::lmi::{Margins, tau};
    let (_, problem, _) = planar2_cover();
    let (n, m) = (problem.n, problem.n / 2);
    assert!(problem.multipliers > tau::HESSIAN, "a cover problem has multipliers");
    let mut rng = rand::rngs::StdRng::seed_from_u64(0xc0);
    let mut random = |r: usize, c: usize| DMatrix::from_fn(r, c, |_, _| rng.random_range(-1.0..1.0));
    let sigma = 7.0;
    let base = problem.vertices[problem.vertices.len() / 2].clone();
    let plain = |v: &Vertex, d: &Decision| {
        let mut v = v.clone();
        v.margins = Margins::default();
        problem.dissipation(d, &v, sigma, 1.0).view((0, 0), (2 * n, 2 * n)).clone_owned()
    };
    for trial in 0..20 {
        let q = random(n, n);
        let d = Decision {
            q: &q * q.transpose(),
            pi: random(n, n) * 3.0,
            mu: 0.7,
            lambda: DVector::from_element(n, 1.0),
            level: 0.0,
            multipliers: vec![1.0; problem.multipliers],
        };
        let e = random(m, m);
        let e_sym = (&e + e.transpose()) * 0.5;
        let embed = |e: &DMatrix<f64>| {
            let mut out = DMatrix::zeros(n, n);
            out.view_mut((0, 0), (m, m)).copy_from(e);
            out
        };
        let z = DVector::from_fn(2 * n, |i, _| (i as f64 * 0.37 + trial as f64).sin());
        let quad = |l: &DMatrix<f64>| (z.transpose() * l * &z)[0];
        let mut unit = base.clone();
        unit.margins = Margins { mass: 1.0, desired_coriolis: 1.0, error_coriolis: 1.0, gradient: 1.0, spring: 0.0 };
        let terms = problem.uncertainties(&d, &unit, sigma);
        let term = |t: usize| {
            let (a, b, _, _) = terms.iter().find(|x| x.3 == t).unwrap();
            (a * &z, b * &z)
        };
        let before = quad(&plain(&base, &d));
        let check = |what: &str, perturbed: Vertex, want: f64| {
            let got = quad(&plain(&perturbed, &d)) - before;
            assert!((got - want).abs() <= 1e-9 * (1.0 + want.abs()), "{what}: {got} vs {want}");
        };
        // M: (Az)ᵀE(Bz), E symmetric.
        let (a, b) = term(tau::MASS);
        let mut v = base.clone();
        v.mass += embed(&e_sym);
        check("M", v, (a.transpose() * &e_sym * &b)[0]);
        // C(θ, Δθ̇) alone: (Az)ᵀEᵀ(Bz) with the CORIOLIS term.
        let (a, b) = term(tau::CORIOLIS);
        let mut v = base.clone();
        v.coriolis_actual += embed(&e);
        check("C_e", v, (a.transpose() * e.transpose() * &b)[0]);
        // C(θ, θ̇_d) in both places: the CORIOLIS term plus −(Az)ᵀE(Bz) of DESIRED_CORIOLIS.
        let (a2, b2) = term(tau::DESIRED_CORIOLIS);
        let mut v = base.clone();
        v.coriolis_actual += embed(&e);
        v.coriolis_desired += embed(&e);
        check("C_d", v, (a.transpose() * e.transpose() * &b)[0] - (a2.transpose() * &e * &b2)[0]);
        // Ḡ: −(Az)ᵀE(Bz).
        let (a, b) = term(tau::GRADIENT);
        let mut v = base.clone();
        v.gradient += embed(&e);
        check("Ḡ", v, -(a.transpose() * &e * &b)[0]);
        // H: (Az)ᵀE(Bz), E symmetric.
        let (a, b) = problem.hessian_uncertainty(&d);
        let h = |mass: &DMatrix<f64>| quad(&problem.lower_hessian_at_centre(&d, mass));
        let got = h(&(&base.mass + embed(&e_sym))) - h(&base.mass);
        let want = ((&a * &z).transpose() * &e_sym * (&b * &z))[0];
        assert!((got - want).abs() <= 1e-9 * (1.0 + want.abs()), "H: {got} vs {want}");
    }
}

/// The cover's remainder bounds hold for the plant itself: at random configurations in each box,
/// `‖M(θ) − M(c_k)‖ ≤ ε_M`, `‖C^(j)(θ) − C^(j)(c_k)‖ ≤ ε_j`, `‖∇g(θ) − ∇g(c_k)‖ ≤ ε_G` (spectral
/// norms, working coordinates), and the box's matrices are the plant's at its centre.
#[test]
fn cover_remainder_bounds_hold_at_random_configurations_in_each_box() {
    use crate::error_system::{christoffel_slices, mass_derivatives};
    let (setup, _, plant) = planar2_cover();
    let cover = setup.cover.as_ref().expect("a cover");
    let c = &setup.coordinates;
    let norm = |a: &DMatrix<f64>| a.clone().singular_values().max();
    let gravity = plant.model().gravity();
    let at = |theta: &[f64]| {
        let q = [theta[0], theta[1], 0.3, -1.1];
        let mass = c.form(&mass_matrix(&plant, &q));
        let dm: Vec<DMatrix<f64>> =
            mass_derivatives(&plant, &q).iter().enumerate().map(|(i, d)| c.form_derivative(i, d)).collect();
        let ql = [theta[0], theta[1]];
        let g = DMatrix::from_fn(4, 4, |r, k| {
            if r < 2 && k < 2 {
                let e: [f64; 2] = core::array::from_fn(|i| if i == k { 1.0 } else { 0.0 });
                gravity.torques_and_rate(&ql, &e).1[r] / (c.scale[r] * c.scale[k])
            } else {
                0.0
            }
        });
        (mass, christoffel_slices(&dm), g)
    };
    let mut rng = rand::rngs::StdRng::seed_from_u64(0xb0);
    let mut worst = 0.0f64;
    assert!(cover.boxes.len() > 10, "{} boxes", cover.boxes.len());
    for b in &cover.boxes {
        let (m0, c0, g0) = at(&b.centre_rad);
        let scale = norm(&m0);
        assert!(norm(&(&m0 - &b.mass)) <= 1e-9 * scale, "M at the centre");
        assert!(norm(&(&g0 - &b.gradient)) <= 1e-9 * (1.0 + norm(&g0)), "∇g at the centre");
        for _ in 0..20 {
            let theta: Vec<f64> =
                b.centre_rad.iter().zip(&b.half_width_rad).map(|(x, r)| x + r * rng.random_range(-1.0..1.0)).collect();
            let (m1, c1, g1) = at(&theta);
            let dm = norm(&(&m1 - &m0));
            assert!(dm <= b.mass_margin + 1e-12 * scale, "ε_M {} < {dm}", b.mass_margin);
            worst = worst.max(dm / b.mass_margin);
            for j in 0..4 {
                let dc = norm(&(&c1[j] - &c0[j]));
                assert!(dc <= b.slice_margin[j] + 1e-12 * scale, "ε_{j} {} < {dc}", b.slice_margin[j]);
            }
            let dg = norm(&(&g1 - &g0));
            assert!(dg <= b.gradient_margin + 1e-12 * (1.0 + norm(&g0)), "ε_G {} < {dg}", b.gradient_margin);
        }
    }
    // The bound is a worst case over the box, yet the samples reach a fair part of it.
    assert!(worst > 0.1, "sampled remainders reach only {worst:.3} of ε_M");
}
