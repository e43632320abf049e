//! What integration step each shipped arm needs: the closed loop (FF7, f64 controller, the
//! scenario's rate, quantized and noisy sensors so that the spring modes are excited as on a real
//! drive) integrated with RK4 at several substep counts, against adaptive Dormand–Prince at
//! rtol 1e-10, over the first 0.5 s. Prints the largest link- and motor-angle differences.
//! `cargo run --release -p host-sim --example step_study`

use host_sim::controllers::ControllerKind;
use host_sim::scenario::{Experiment, Scenario, scenario_path};
use plant::closed_loop::{self, Integrator, Timing};
use plant::load::load_named;

fn study<const M: usize>(name: &str) {
    let mut s = Scenario::from_file(&scenario_path(name)).unwrap();
    s.controller.kind = ControllerKind::Ff7;
    let arm = load_named(&s.arm).unwrap();
    let Experiment { plant, config, trajectory, timing, mut sensors, .. } = s.build::<M>(&arm).unwrap();
    sensors.quantize = true;
    sensors.angle_noise_rad = 1e-5;
    sensors.velocity_noise_rad_per_s = 0.05;
    sensors.delay_samples = 0;
    let run = |integrator| {
        let mut c: fw_core::Controller<f64, M> = config.validate().unwrap();
        let t = Timing { duration_s: 0.5, integrator, ..timing };
        let start = std::time::Instant::now();
        let (trace, _) = closed_loop::run(&plant, &mut c, &trajectory, &t, &sensors, |_| {}).unwrap();
        (trace, start.elapsed().as_secs_f64())
    };
    let (reference, t_ref) = run(Integrator::Dopri54 { rtol: 1e-10, atol: 1e-12 });
    print!("{name:<8} {:>6.0} Hz  dopri {t_ref:>6.2} s |", 1.0 / timing.sample_period_s);
    for substeps in [1, 2, 4, 10, 20] {
        let (trace, secs) = run(Integrator::Rk4 { substeps });
        let worst = trace
            .iter()
            .zip(&reference)
            .flat_map(|(a, b)| (0..M).map(move |j| (a.link_angle_rad[j] - b.link_angle_rad[j]).abs()))
            .fold(0.0, f64::max);
        let worst_motor = trace
            .iter()
            .zip(&reference)
            .flat_map(|(a, b)| (0..M).map(move |j| (a.motor_angle_rad[j] - b.motor_angle_rad[j]).abs()))
            .fold(0.0, f64::max);
        print!("  {substeps:>2}: {worst:>7.1e}/{worst_motor:>7.1e} rad {secs:>4.1} s");
    }
    println!();
}

fn main() {
    println!("RK4 substeps per control period: max |θ_l − θ_l,ref| / max |θ_m − θ_m,ref| over 0.5 s, and wall time");
    study::<1>("spong1");
    study::<2>("planar2");
    study::<3>("rrr3");
    study::<3>("ypr3");
    study::<6>("puma6");
}
