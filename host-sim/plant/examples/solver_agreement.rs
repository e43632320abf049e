//! The closed loop with each `plant::plant::Solver` against the reference implementation (the
//! plant before the allocation-free path): puma6's shipped scenario (FF7, `f32` controller,
//! 10 kHz, 4 RK4 substeps, ideal sensors), the largest link- and motor-angle differences over the
//! trace, and the wall time of each run.
//!
//! `cargo run --profile bench -p plant --example solver_agreement -- [duration_s]`

#[path = "../benches/common/mod.rs"]
mod common;

use plant::closed_loop::{self, Sensors, TraceRow};
use plant::load::load_named;
use plant::plant::{Plant, Solver};

fn main() {
    let duration_s: f64 = std::env::args().nth(1).map_or(0.5, |s| s.parse().expect("duration_s"));
    let arm = load_named("puma6").unwrap();
    let (config, trajectory, timing) = common::puma6_loop(duration_s);
    let run = |solver: Solver| -> (Vec<TraceRow<6>>, f64) {
        let plant = Plant::<6>::new(&arm).unwrap().with_solver(solver);
        let mut controller: fw_core::Controller<f32, 6> = config.validate().unwrap();
        let start = std::time::Instant::now();
        let (trace, _) =
            closed_loop::run(&plant, &mut controller, &trajectory, &timing, &Sensors::default(), |_| {}).unwrap();
        (trace, start.elapsed().as_secs_f64())
    };
    let (reference, t_ref) = run(Solver::Reference);
    println!("puma6, {duration_s} s closed loop ({} ticks); Reference: {t_ref:.2} s", reference.len());
    for solver in [Solver::Full, Solver::LinkSchur] {
        let (trace, t) = run(solver);
        let worst = |f: fn(&TraceRow<6>) -> [f64; 6]| {
            trace
                .iter()
                .zip(&reference)
                .flat_map(|(a, b)| (0..6).map(move |j| (f(a)[j] - f(b)[j]).abs()))
                .fold(0.0, f64::max)
        };
        let (link, motor) = (worst(|r| r.link_angle_rad), worst(|r| r.motor_angle_rad));
        let identical = trace.iter().zip(&reference).all(|(a, b)| {
            (0..6).all(|j| {
                a.link_angle_rad[j].to_bits() == b.link_angle_rad[j].to_bits()
                    && a.torque_nm[j].to_bits() == b.torque_nm[j].to_bits()
            })
        });
        println!(
            "{solver:?}: max |Δθ_l| = {link:.1e} rad, max |Δθ_m| = {motor:.1e} rad, bit-identical trace: {identical}; {t:.2} s"
        );
    }
}
