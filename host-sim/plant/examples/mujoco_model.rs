//! The MuJoCo comparison's model and reference data, from the arm files (no copied constants):
//! prints JSON with the MJCF of the arm (`plant::mjcf::comparable`: linear springs, inertias MuJoCo accepts), the plant's
//! joint order, a state, `M(q)` there, and the plant's free response from that state under
//! constant motor torques (RK4 at the same step), for `benches/mujoco/mujoco_bench.py`.
//!
//! `cargo run -p plant --example mujoco_model -- [arm] [step_s] [steps] > model.json`

use plant::integrate::rk4_step;
use plant::load::load_named;
use plant::mjcf;
use plant::plant::{Held, Plant};

fn export<const M: usize>(arm: &plant::arm::Arm, step_s: f64, steps: usize) -> serde_json::Value {
    let (arm, adjustments) = mjcf::comparable(arm);
    let plant = Plant::<M>::new(&arm).unwrap();
    // A moving state: the links off the zero pose, springs deflected, every joint turning.
    let mut x = plant.equilibrium(&core::array::from_fn(|i| 0.3 * (i as f64 + 1.0).sin()));
    for i in 0..M {
        x[M + i] += 0.002 * (i as f64 + 1.0);
        x[2 * M + i] = 0.5 - 0.15 * i as f64;
        x[3 * M + i] = 20.0 - 7.0 * i as f64;
    }
    let torque: [f64; M] = core::array::from_fn(|i| 0.05 * (1.0 - 0.3 * i as f64));
    let q0 = x[..2 * M].to_vec();
    let mass = plant.dynamics().mass_matrix(&q0);
    let x0 = x.clone();
    let held = Held { plant: &plant, torque_nm: torque };
    let mut samples = vec![serde_json::json!({ "step": 0, "x": x.clone() })];
    let every = (steps / 10).max(1);
    for k in 0..steps {
        rk4_step(&held, k as f64 * step_s, &mut x, step_s);
        if (k + 1) % every == 0 || k + 1 == steps {
            samples.push(serde_json::json!({ "step": k + 1, "x": x.clone() }));
        }
    }
    serde_json::json!({
        "arm": arm.name,
        "adjustments": adjustments,
        "step_s": step_s,
        "joint_names": mjcf::joint_names(&arm),
        "mjcf": mjcf::to_mjcf(&arm, step_s).unwrap(),
        "state": x0,
        "torque_nm": torque.to_vec(),
        "mass_matrix": mass,
        "free_response": samples,
    })
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("puma6", String::as_str);
    let step_s: f64 = args.get(1).map_or(25e-6, |s| s.parse().expect("step_s"));
    let steps: usize = args.get(2).map_or(2000, |s| s.parse().expect("steps"));
    let arm = load_named(name).unwrap_or_else(|e| panic!("{e}"));
    let n = arm.joint_count();
    let json = plant::with_joint_count!(n, panic!("{n} joints"), export(&arm, step_s, steps));
    println!("{}", serde_json::to_string_pretty(&json).unwrap());
}
