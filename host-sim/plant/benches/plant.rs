//! The plant's cost: the right-hand side `ẋ = f(x, u)` and one classical RK4 step (25 µs) for
//! every shipped arm, and the closed loop at 10 kHz with fw-core's `f32` controller (puma6,
//! 0.1 s, 4 RK4 substeps per tick, gains and trajectory from `host-sim/scenarios/puma6.toml`):
//! criterion's throughput there is control ticks per second, its real-time factor
//! `ticks/s / 10 000`. `benches/mujoco/compare.sh` runs the puma6 rows beside MuJoCo.
//!
//! `cargo bench -p plant --bench plant [-- <filter>]`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use fw_core::{Config, FeedforwardSpec, Limits, VelocityFeedbackSpec};
use plant::arm::Arm;
use plant::closed_loop::{self, Integrator, Sensors, Timing};
use plant::integrate::rk4_step;
use plant::load::{SHIPPED_ARMS, load_named};
use plant::mjcf;
use plant::plant::{Held, Plant, PlantState, Solver};
use plant::trajectory::{PointToPoint, Trajectory};
use std::hint::black_box;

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

fn plant_rows<const M: usize>(c: &mut Criterion, name: &str, arm: &Arm, solver: Solver) {
    let plant = Plant::<M>::new(arm).unwrap().with_solver(solver);
    let name = &match solver {
        Solver::Full => name.to_string(),
        Solver::LinkSchur => format!("{name}+link-schur"),
    };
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
            1 => plant_rows::<1>(c, name, &arm, Solver::Full),
            2 => plant_rows::<2>(c, name, &arm, Solver::Full),
            3 => plant_rows::<3>(c, name, &arm, Solver::Full),
            6 => plant_rows::<6>(c, name, &arm, Solver::Full),
            n => panic!("{name}: {n} joints"),
        }
    }
    // The arm MuJoCo runs (springs linearized, inertias MuJoCo accepts: `plant::mjcf::comparable`).
    // The opt-in solver on puma6 (equal to round-off, not bit for bit).
    let mujoco_arm = mjcf::comparable(&load_named("puma6").unwrap()).0;
    plant_rows::<6>(c, "puma6-mujoco", &mujoco_arm, Solver::Full);
    plant_rows::<6>(c, "puma6-mujoco", &mujoco_arm, Solver::LinkSchur);
}

/// puma6's controller, trajectory and integrator, read from its shipped scenario.
fn puma6_loop() -> (Config<6>, Trajectory<6>, Timing) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/puma6.toml");
    let s: toml::Table = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let arm = load_named(s["arm"].as_str().unwrap()).unwrap();
    let c = s["controller"].as_table().unwrap();
    let floats = |v: &toml::Value| -> Vec<f64> {
        v.as_array().unwrap().iter().map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap()).collect()
    };
    let kp = floats(&c["position_gain_nm_per_rad"]);
    let kv: Vec<VelocityFeedbackSpec> = c["velocity_feedback"].clone().try_into().unwrap();
    let rate = c["sample_rate_hz"].as_integer().map(|i| i as f64).or(c["sample_rate_hz"].as_float()).unwrap();
    let t = s["trajectory"].as_table().unwrap();
    let waypoints: Vec<[f64; 6]> =
        t["waypoints_rad"].as_array().unwrap().iter().map(|w| floats(w).try_into().unwrap()).collect();
    let trajectory = Trajectory::PointToPoint(PointToPoint {
        waypoints_rad: waypoints,
        move_s: t["move_s"].as_float().unwrap(),
        hold_s: t["hold_s"].as_float().unwrap(),
        speed_scale: 1.0,
    });
    let substeps = s["integrator"]["substeps"].as_integer().unwrap() as usize;
    let model = arm.arm_model_spec::<6>().unwrap();
    let n = model.gear_ratio;
    let (angle, velocity) = (std::f64::consts::TAU, 20.0);
    let config = Config {
        model,
        feedforward: FeedforwardSpec::Ff7,
        position_gain_nm_per_rad: core::array::from_fn(|i| kp[i]),
        velocity_feedback: core::array::from_fn(|i| kv[i]),
        sample_period_s: 1.0 / rate,
        limits: Limits {
            torque_limit_nm: core::array::from_fn(|i| arm.joints[i].drive.torque_limit_nm),
            link_angle_limit_rad: [angle; 6],
            link_velocity_limit_rad_per_s: [velocity; 6],
            motor_angle_limit_rad: core::array::from_fn(|i| n[i] * (angle + 1.0)),
            motor_velocity_limit_rad_per_s: core::array::from_fn(|i| 2.0 * n[i] * velocity),
        },
        plant_link_damping_nm_s_per_rad: Some(core::array::from_fn(|i| arm.joints[i].drive.link_viscous_nm_s_per_rad)),
    };
    let timing = Timing { duration_s: 0.1, sample_period_s: 1.0 / rate, integrator: Integrator::Rk4 { substeps } };
    (config, trajectory, timing)
}

fn closed_loop_puma6(c: &mut Criterion) {
    let arm = load_named("puma6").unwrap();
    let (config, trajectory, timing) = puma6_loop();
    let ticks = (timing.duration_s / timing.sample_period_s).round() as u64;
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(10).throughput(Throughput::Elements(ticks));
    for (suffix, solver) in [("", Solver::Full), ("+link-schur", Solver::LinkSchur)] {
        let plant = Plant::<6>::new(&arm).unwrap().with_solver(solver);
        g.bench_function(format!("puma6_f32_10kHz_rk4x4_0.1s{suffix}"), |b| {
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
