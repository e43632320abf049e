//! The configuration suprema from an arm's cached grid samples
//! (`certificate::paper::constants::GridSamples`) against the same suprema evaluated in place,
//! the dynamics called at every grid point for every coordinate system (how they were computed
//! before the cache): bit for bit; and the cache shares samples between equal arms only.

use certificate::coordinates::Coordinates;
use certificate::error_system::{ErrorSystem, christoffel_slices, mass_derivatives, mass_matrix};
use certificate::paper::constants::{
    ConfigurationBounds, Extremes, Grid, GridSamples, configuration_bounds, norm2, sym_eig_range,
};
use fw_core::Config;
use host_sim::controllers::ControllerKind;
use host_sim::scenario::{Experiment, Scenario, scenario_path};
use nalgebra::{DMatrix, DVector};
use plant::arm::Arm;
use plant::load::load_named;
use plant::plant::Plant;
use std::sync::Arc;

fn config_of<const M: usize>(name: &str, arm: &Arm) -> Config<M> {
    let mut s = Scenario::from_file(&scenario_path(name)).unwrap();
    s.controller.kind = ControllerKind::Ff7;
    let Experiment { config, .. } = s.build::<M>(arm).unwrap();
    config
}

/// `α_M, γ_M, γ_D, γ_C, sup ‖∇g‖, sup ‖g‖` evaluated in place.
fn in_place<const M: usize>(system: &ErrorSystem<'_, M>, c: &Coordinates, points_per_joint: usize) -> [Extremes; 6] {
    let plant = system.plant();
    let n = *plant.model().gear_ratio();
    let inertia = Grid { dims: M - 1, points_per_joint }.evaluate(4, |tail| {
        let mut q = vec![0.0; 2 * M];
        for (i, a) in tail.iter().enumerate() {
            q[i + 1] = *a;
        }
        for i in 0..M {
            q[M + i] = n[i] * q[i];
        }
        let (lo, hi) = sym_eig_range(&c.form(&mass_matrix(plant, &q)));
        let dm: Vec<DMatrix<f64>> =
            mass_derivatives(plant, &q).iter().enumerate().map(|(i, d)| c.form_derivative(i, d)).collect();
        let sum_dm: f64 = dm.iter().map(norm2).sum();
        let cc = christoffel_slices(&dm).iter().map(|s| norm2(s).powi(2)).sum::<f64>().sqrt();
        vec![lo, hi, sum_dm, cc]
    });
    let g = plant.model().gravity();
    let gravity = Grid { dims: M, points_per_joint }.evaluate(2, |angles| {
        let ql: [f64; M] = core::array::from_fn(|i| angles[i]);
        let grad = DMatrix::from_fn(M, M, |r, k| {
            let e: [f64; M] = core::array::from_fn(|j| if j == k { 1.0 } else { 0.0 });
            g.torques_and_rate(&ql, &e).1[r] / (c.scale[r] * c.scale[k])
        });
        let t = g.torques(&ql);
        vec![norm2(&grad), DVector::from_fn(M, |r, _| t[r] / c.scale[r]).norm()]
    });
    [inertia[0], inertia[1], inertia[2], inertia[3], gravity[0], gravity[1]]
}

fn cached(b: &ConfigurationBounds) -> [Extremes; 6] {
    [b.inertia_min, b.inertia_max, b.mass_derivative, b.coriolis, b.gravity_gradient, b.gravity]
}

fn coordinate_systems(gear: &[f64; 2]) -> Vec<Coordinates> {
    vec![
        Coordinates::motor_side(2),
        Coordinates::link_side(gear),
        Coordinates::scaled("scaled", gear, &[1.0, 0.3], &[10.0, 1e-2]),
    ]
}

#[test]
fn suprema_from_grid_samples_equal_the_in_place_evaluation_bit_for_bit() {
    let arm = load_named("planar2").unwrap();
    let plant = Plant::<2>::new(&arm).unwrap();
    let config = config_of::<2>("planar2", &arm);
    let system = ErrorSystem::new(&plant, &config).unwrap();
    let gear = *plant.model().gear_ratio();
    for points in [5, 16] {
        for c in coordinate_systems(&gear) {
            let want = in_place(&system, &c, points);
            assert_eq!(cached(&configuration_bounds(&system, &c, points)), want, "{} on {points}", c.name);
            // Bit for bit, not merely equal (no −0.0 for 0.0, no NaN).
            let got = cached(&configuration_bounds(&system, &c, points));
            for (a, b) in got.iter().zip(&want) {
                assert_eq!([a.max, a.min, a.margin].map(f64::to_bits), [b.max, b.min, b.margin].map(f64::to_bits));
            }
        }
    }
}

#[test]
fn grid_samples_are_shared_by_equal_arms_only() {
    let arm = load_named("planar2").unwrap();
    let (a, b) = (Plant::<2>::new(&arm).unwrap(), Plant::<2>::new(&arm).unwrap());
    let config = config_of::<2>("planar2", &arm);
    let (sa, sb) = (ErrorSystem::new(&a, &config).unwrap(), ErrorSystem::new(&b, &config).unwrap());
    // Two plants built from the same arm: one evaluation of the dynamics.
    assert!(Arc::ptr_eq(&GridSamples::of(&sa, 7), &GridSamples::of(&sb, 7)));
    // Another grid, or the arm under another gravity: other samples, and their own suprema.
    assert!(!Arc::ptr_eq(&GridSamples::of(&sa, 7), &GridSamples::of(&sa, 9)));
    let mut heavy = arm.clone();
    heavy.gravity_m_per_s2 = heavy.gravity_m_per_s2.map(|g| 2.0 * g);
    let h = Plant::<2>::new(&heavy).unwrap();
    let heavy_config = config_of::<2>("planar2", &heavy);
    let sh = ErrorSystem::new(&h, &heavy_config).unwrap();
    assert!(!Arc::ptr_eq(&GridSamples::of(&sa, 7), &GridSamples::of(&sh, 7)));
    let c = Coordinates::motor_side(2);
    let (light_g, heavy_g) = (configuration_bounds(&sa, &c, 7).gravity, configuration_bounds(&sh, &c, 7).gravity);
    assert_eq!(heavy_g, in_place(&sh, &c, 7)[5]);
    assert!((heavy_g.max - 2.0 * light_g.max).abs() < 1e-9 * light_g.max, "{heavy_g:?} vs {light_g:?}");
}
