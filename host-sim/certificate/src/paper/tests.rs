//! Tests of the paper certificate's logic on synthetic constants (the tests on the shipped
//! scenarios are in host-sim's `tests/certificate_runs`: they build their configurations with
//! host-sim's scenarios).

use super::constants::norm2;
use super::constants::{BoundConstants, ConfigurationBounds, Extremes, GainBounds, Grid, Knowledge, TrajectoryBounds};
use super::lyapunov::InitialV;
use super::proposition::optimize;
use crate::error_system::FeedforwardKind;
use crate::testing::random_vector;
use nalgebra::DMatrix;
use rand::SeedableRng;

/// Synthetic constants for testing the certificate's logic on its own.
fn synthetic(gamma_c: f64) -> (BoundConstants, TrajectoryBounds) {
    let fixed = |v: f64| Extremes { max: v, min: v, margin: 0.0 };
    let grid = Grid { dims: 0, points_per_joint: 1 };
    let configuration = ConfigurationBounds {
        inertia_min: fixed(0.3),
        inertia_max: fixed(1.0),
        mass_derivative: fixed(0.2),
        coriolis: fixed(gamma_c),
        gravity_gradient: fixed(0.5),
        gravity: fixed(3.0),
        spring_remainder_gradient: 0.0,
        spring_remainder: 0.0,
        deflection_range_rad: vec![1.0],
        inertia_grid: grid,
        gravity_grid: grid,
    };
    let gains = GainBounds { alpha_p: 50.0, gamma_p: 400.0, alpha_v: 2.0, gamma_v: 5.0, gamma_d0: 2.0, coulomb: 0.0 };
    let t = TrajectoryBounds { velocity: 0.2, acceleration: 0.5, r_theta_d: 0.0, knowledge: Knowledge::APriori };
    (BoundConstants { coordinates: "synthetic".into(), configuration, gains }, t)
}

#[test]
fn zeta_is_one_plus_c_and_bounds_the_cross_term() {
    let (k, t) = synthetic(0.4);
    let cert = optimize(&k, &t, FeedforwardKind::Ff8, &InitialV::ZERO, 1.0);
    assert!(cert.certified, "{:?}", cert.worst_condition());
    // Not β/α_M = γ_M (1 + c)/α_M, which the M⁻¹ of (8.7) would give.
    assert_eq!(cert.zeta, 1.0 + cert.c);
    let beta_over_alpha = (1.0 + cert.c) * 1.0 / 0.3;
    assert!(cert.zeta < beta_over_alpha);
    // (cΔθ + Δθ̇)ᵀ e ≤ ζ ‖x‖ ‖e‖ on random vectors.
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    for _ in 0..1000 {
        let (dq, dqd, e) =
            (random_vector(&mut rng, 4, 1.0), random_vector(&mut rng, 4, 1.0), random_vector(&mut rng, 4, 1.0));
        let lhs = (&dq * cert.c + &dqd).dot(&e);
        let x = dq.norm().hypot(dqd.norm());
        assert!(lhs <= cert.zeta * x * e.norm());
    }
}

#[test]
fn region_assumption_is_established_by_sublevel_set_invariance() {
    // With γ_C > 0 the bound of V̇_1 needs ‖Δθ‖ ≤ γ_e: a large initial error must break the
    // certificate through exactly that condition.
    let (k, t) = synthetic(0.4);
    let small = optimize(&k, &t, FeedforwardKind::Ff8, &InitialV::ZERO, 1.0);
    assert!(small.certified && small.gamma_e.is_finite());
    let v_bar = small.initial_v.max(small.ultimate_v);
    assert!(v_bar <= small.alpha[0] * small.gamma_e * small.gamma_e);
    let large = optimize(&k, &t, FeedforwardKind::Ff8, &InitialV { base: 1e9, per_c: 0.0 }, 1.0);
    assert!(!large.certified);
    assert_eq!(large.worst_condition().unwrap().name, "region: max(V_2(0), ρ_2/σ_2) ≤ α_1 γ_e²");
    // The closed-form choice of ε: ρ_2/σ_2 = κ (ζρ/(γ − ζχ))².
    let s = &small;
    let expected = s.kappa[2] * (s.zeta * s.perturbation.rho / (s.gamma[2] - s.zeta * s.perturbation.chi)).powi(2);
    assert!((s.ultimate_v - expected).abs() < 1e-9 * expected);
    assert!((s.sigma_2 - (s.gamma[2] - s.zeta * s.perturbation.chi) / (2.0 * s.kappa[2])).abs() < 1e-12);
}

#[test]
fn grid_lipschitz_margin_covers_the_true_extremes() {
    let grid = Grid { dims: 2, points_per_joint: 12 };
    let f = |a: &[f64]| vec![(a[0] + 0.3).sin() * (2.0 * a[1]).cos()];
    let e = grid.evaluate(1, f)[0];
    // True sup is 1 (attained off-grid); the sampled max misses it, the margin covers it.
    assert!(e.max < 1.0 && e.sup() >= 1.0, "{e:?}");
    assert!(e.inf() <= -1.0);
    let _ = norm2(&DMatrix::<f64>::identity(2, 2));
}
