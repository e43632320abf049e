//! The `V̇` decomposition behind every LMI against a finite difference of `V` along the exact
//! motion (it builds the internal [`Problem`], [`Vertex`] and [`Decision`], so it lives here).

use super::certificate::value_working;
use super::features::{AffineDynamics, Parametrization, affine_dynamics};
use super::lmi::{Decision, Problem, Vertex};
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

#[test]
fn dissipation_matrix_reproduces_v_dot_along_the_exact_motion() {
    // [z; w]ᵀ L [z; w] at σ = 0, λ = 0 with the actual M(θ), C(θ,θ̇), C(θ,θ̇_d), Ḡ must equal
    // dV/dt from a central difference of V along the plant's motion: this checks the derivation
    // of V̇ (Christoffel identities, C(θ,a)b = C(θ,b)a, the mean-value Ḡ) behind every LMI.
    for ff in [FeedforwardKind::Ff7, FeedforwardKind::Ff8, FeedforwardKind::Rigid] {
        let (plant, config, trajectory) = planar2_scenario(ff);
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
            };
            let h = 1e-6;
            let fd = (v_at(h) - v_at(-h)) / (2.0 * h);
            let tick = &ticks::ticks(&mut system, std::slice::from_ref(row), 1)[0];
            let q = &tick.desired.angle + &tick.angle_error;
            let to = |a: Vec<Vec<f64>>| c.form(&DMatrix::from_fn(n, n, |r, k| a[r][k]));
            let dynamics_of = plant.dynamics();
            let vertex = Vertex {
                mass: c.form(&tick.mass),
                coriolis_actual: to(dynamics_of.coriolis_christoffel(q.as_slice(), &x[4..])),
                coriolis_desired: to(dynamics_of.coriolis_christoffel(q.as_slice(), tick.desired.velocity.as_slice())),
                gradient: mean_gradient(
                    &dynamics,
                    &tick.desired.angle.as_slice()[..2],
                    &tick.angle_error.as_slice()[..2],
                    2,
                ),
            };
            let weight = if ff == FeedforwardKind::Ff8 { 0.0 } else { 1.0 };
            let problem = Problem {
                n,
                p: c.form(&system.p),
                dv: c.form(&system.dv),
                gradient_weight: weight,
                vertices: vec![],
                mass_vertices: vec![],
                disturbance: DVector::zeros(n),
                link: DMatrix::zeros(2, 2 * n),
                region: None,
                initial: (DMatrix::zeros(n, n), DVector::zeros(n), DVector::zeros(n)),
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
                "{ff:?} t = {}: finite difference {fd} vs LMI form {structured}",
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
