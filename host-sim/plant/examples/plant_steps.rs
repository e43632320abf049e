//! A fixed amount of plant work, for instruction counts (`valgrind --tool=callgrind`), which do
//! not depend on the machine's load the way wall time does: `steps` RK4 steps of 25 µs of a
//! shipped arm from a moving state with the `full` (default), `link-schur` or `reference` solver, printing a
//! checksum of the final state.
//!
//! `cargo build --profile bench -p plant --example plant_steps &&
//!  valgrind --tool=callgrind target/release/examples/plant_steps puma6 1000 [full|link-schur|reference]`

use plant::integrate::rk4_step;
use plant::load::load_named;
use plant::plant::{Held, Plant, Solver};

fn run<const M: usize>(arm: &plant::arm::Arm, steps: usize, solver: Solver) -> f64 {
    let plant = Plant::<M>::new(arm).unwrap().with_solver(solver);
    let mut x = plant.equilibrium(&core::array::from_fn(|i| 0.3 * (i as f64 + 1.0).sin()));
    for i in 0..M {
        x[M + i] += 0.002 * (i as f64 + 1.0);
        x[2 * M + i] = 0.5 - 0.15 * i as f64;
        x[3 * M + i] = 20.0 - 7.0 * i as f64;
    }
    let held = Held { plant: &plant, torque_nm: core::array::from_fn(|i| 0.05 * (1.0 - 0.3 * i as f64)) };
    for k in 0..steps {
        rk4_step(&held, k as f64 * 25e-6, &mut x, 25e-6);
    }
    x.iter().sum()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("puma6", String::as_str);
    let steps: usize = args.get(1).map_or(1000, |s| s.parse().expect("steps"));
    let solver = match args.get(2).map(String::as_str) {
        None | Some("full") => Solver::Full,
        Some("link-schur") => Solver::LinkSchur,
        Some("reference") => Solver::Reference,
        Some(other) => panic!("solver {other}: full, link-schur or reference"),
    };
    let arm = load_named(name).unwrap_or_else(|e| panic!("{e}"));
    let n = arm.joint_count();
    let sum = plant::with_joint_count!(n, panic!("{n} joints"), run(&arm, steps, solver));
    println!("{name}: {steps} RK4 steps ({solver:?}), sum of the final state {sum:.17e}");
}
