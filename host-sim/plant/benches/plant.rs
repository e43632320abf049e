//! The plant's cost: the right-hand side `ẋ = f(x, u)` and one classical RK4 step (25 µs) for
//! every shipped arm (default solver), the same for each `Solver` on the arm MuJoCo runs, and
//! the closed loop at 10 kHz with fw-core's `f32` controller (puma6,
//! 0.1 s, 4 RK4 substeps per tick, gains and trajectory from `host-sim/scenarios/puma6.toml`):
//! criterion's throughput there is control ticks per second, its real-time factor
//! `ticks/s / 10 000`. `benches/mujoco/compare.sh` runs the puma6 rows beside MuJoCo.
//!
//! `cargo bench -p plant --bench plant [-- <filter>]`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use plant::arm::Arm;
use plant::closed_loop::{self, Sensors};
use plant::integrate::rk4_step;
use plant::load::{SHIPPED_ARMS, load_named};
use plant::mjcf;
use plant::plant::{Held, Plant, PlantState, Solver};
use std::hint::black_box;

mod common;
use common::puma6_loop;

/// RK4 step of the comparison (10 kHz control, 4 substeps).
const STEP_S: f64 = 25e-6;

/// A moving state: links off their rest pose, springs deflected, every joint turning.
fn moving_state<const M: usize>(plant: &Plant<M>) -> PlantState {
    let mut x = plant.equilibrium(&core::array::from_fn(|i| 0.3 * (i as f64 + 1.0).sin()));
    for i in 0..M {
        x[M + i] += 0.002 * (i as f64 + 1.0);
        x[2 * M + i] = 0.5 - 0.15 * i as f64;
        x[3 * M + i] = 20.0 - 7.0 * i as f64;
    }
    x
}

/// Rows of `arm` with `solver` (`None`: the default, unsuffixed).
fn plant_rows<const M: usize>(c: &mut Criterion, name: &str, arm: &Arm, solver: Option<Solver>) {
    let plant = Plant::<M>::new(arm).unwrap();
    let (plant, name) = match solver {
        None => (plant, name.to_string()),
        Some(s) => (plant.with_solver(s), format!("{name}+{}", suffix(s))),
    };
    let name = &name;
    let x0 = moving_state(&plant);
    let torque: [f64; M] = core::array::from_fn(|i| 0.05 * (1.0 - 0.3 * i as f64));
    let mut dx = vec![0.0; 4 * M];
    c.bench_with_input(BenchmarkId::new("rhs", name), &x0, |b, x| {
        b.iter(|| plant.derivative(black_box(x), black_box(&torque), &mut dx))
    });
    let held = Held { plant: &plant, torque_nm: torque };
    c.bench_with_input(BenchmarkId::new("rk4_step", name), &x0, |b, x0| {
        let mut x = x0.clone();
        b.iter(|| {
            x.copy_from_slice(x0);
            rk4_step(&held, 0.0, black_box(&mut x), STEP_S);
        })
    });
}

fn shipped(c: &mut Criterion) {
    for &name in SHIPPED_ARMS {
        let arm = load_named(name).unwrap();
        match arm.joint_count() {
            1 => plant_rows::<1>(c, name, &arm, None),
            2 => plant_rows::<2>(c, name, &arm, None),
            3 => plant_rows::<3>(c, name, &arm, None),
            6 => plant_rows::<6>(c, name, &arm, None),
            n => panic!("{name}: {n} joints"),
        }
    }
    // The arm MuJoCo runs (springs linearized, inertias MuJoCo accepts: `plant::mjcf::comparable`).
    // The arm MuJoCo runs (springs linearized, inertias MuJoCo accepts: `plant::mjcf::comparable`),
    // with every solver; `reference` is the implementation before the allocation-free path, for
    // a before/after in the same run.
    let mujoco_arm = mjcf::comparable(&load_named("puma6").unwrap()).0;
    for solver in SOLVERS {
        plant_rows::<6>(c, "puma6-mujoco", &mujoco_arm, Some(solver));
    }
}

const SOLVERS: [Solver; 3] = [Solver::Full, Solver::LinkSchur, Solver::Reference];

fn suffix(solver: Solver) -> &'static str {
    match solver {
        Solver::Full => "full",
        Solver::LinkSchur => "link-schur",
        Solver::Reference => "reference",
    }
}

fn closed_loop_puma6(c: &mut Criterion) {
    let arm = load_named("puma6").unwrap();
    let (config, trajectory, timing) = puma6_loop(0.1);
    let ticks = (timing.duration_s / timing.sample_period_s).round() as u64;
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(10).throughput(Throughput::Elements(ticks));
    for solver in SOLVERS {
        let plant = Plant::<6>::new(&arm).unwrap().with_solver(solver);
        g.bench_function(format!("puma6_f32_10kHz_rk4x4_0.1s+{}", suffix(solver)), |b| {
            b.iter(|| {
                let mut controller: fw_core::Controller<f32, 6> = config.validate().unwrap();
                closed_loop::run(&plant, &mut controller, &trajectory, &timing, &Sensors::default(), |_| {}).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, shipped, closed_loop_puma6);
criterion_main!(benches);
