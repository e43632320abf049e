//! The fixed point of `certificate::sdp::certify_a_priori` per arm × controller × speed: whether
//! the motor-error hypotheses close (a priori), the re-solves, the fraction-rule hypotheses the
//! first search took against the derived bounds, the bound, the measured error and the torque
//! the certified set can need against the drive's limit; per joint, the ultimate bound against the
//! measured ultimate error (the last half of the run), and the link tube `w̄` was taken over.
//! `cargo run --profile test -p host-sim --example sdp_apriori [spong1|planar2 ...] [-- speeds]`;
//! `FP_ITERS=k` caps the fixed point's re-solves (`0`: the first search alone).
use certificate::error_system::ErrorSystem;
use certificate::sdp::{MotorErrorBasis, MotorErrorBounds, SdpOptions, certify_a_priori, check_sdp_run};
use certificate::testing::{SdpInputs, sdp_inputs};
use host_sim::controllers::ControllerKind;
use host_sim::scenario::{Experiment, Scenario, scenario_path};
use plant::load::load_named;

/// Largest value of each bound over joints: `E`, `Γ`, `A`.
fn worst(b: &MotorErrorBounds) -> String {
    let m = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    format!("{:.2e} / {:.2e} / {:.2e}", m(&b.angle_rad), m(&b.velocity_rad_per_s), m(&b.acceleration_rad_per_s2))
}

fn row<const M: usize>(name: &str, ff: ControllerKind, speed: f64) {
    let arm = load_named(name).expect("arm");
    let mut s = Scenario::from_file(&scenario_path(name)).expect("scenario");
    s.controller.kind = ff;
    s.trajectory.scale_speed(speed);
    let Experiment { plant, config, trajectory, .. } = s.build::<M>(&arm).expect("build");
    let mut system = ErrorSystem::new(&plant, &config).expect("system");
    let SdpInputs { ticks, desired, initial, sampled } = sdp_inputs(&mut system, &config, &trajectory);
    let label = system.kind.label();
    let iters: usize = std::env::var("FP_ITERS").ok().and_then(|s| s.parse().ok()).unwrap_or(4);
    match certify_a_priori(
        &system,
        &desired,
        &sampled,
        &initial,
        &SdpOptions { fixed_point_iterations: iters, ..SdpOptions::default() },
    ) {
        Ok(c) => {
            let check = check_sdp_run(&system, &c, &ticks).expect("envelope");
            let (closed, iterations, from, derived) = match &c.motor_error_basis {
                MotorErrorBasis::Derived { derived, iterations, started_from } => {
                    ("yes", iterations.to_string(), worst(started_from), worst(derived))
                }
                MotorErrorBasis::Checked { reason } => {
                    let derived = certificate::sdp::derived_bounds(
                        &system,
                        &desired,
                        &sampled,
                        &initial,
                        &c,
                        &SdpOptions::default(),
                    )
                    .map_or_else(|e| e.to_string(), |d| worst(&d));
                    ("no", "-".into(), "-".into(), format!("{derived}: {reason}"))
                }
            };
            let needs = certificate::sdp::torque_needed(&system, &desired, &c);
            let torque: Vec<String> =
                needs.iter().zip(&system.torque_limit_nm).map(|(n, l)| format!("{n:.3}/{l:.2}")).collect();
            let joints: Vec<String> = c
                .ultimate_joint_error_bound_rad
                .iter()
                .zip(&check.measured_ultimate_joint_error_rad)
                .map(|(b, m)| format!("{:.2}/{:.2} ({:.1}×)", 1e3 * b, 1e3 * m, b / m))
                .collect();
            let tube = c
                .motor_error_hypotheses
                .link_angle_rad
                .as_ref()
                .map_or("-".into(), |t| t.iter().map(|x| format!("{:.2}", 1e3 * x)).collect::<Vec<_>>().join(", "));
            println!(
                "| {name} | {label} | {speed} | {} | {closed} | {iterations} | {from} | {} | {derived} | {tube} | {:.2} | {:.2} | {:.2} | {} | {} | {} | {:.1} |",
                c.basis_label(),
                worst(&c.motor_error_hypotheses.bounds()),
                1e3 * c.ultimate_link_error_bound_rad,
                1e3 * check.measured_ultimate_link_error_rad,
                check.conservatism_ratio,
                joints.join(", "),
                if check.hypotheses_hold { "yes" } else { "no" },
                torque.join(", "),
                c.solve_time_s,
            );
        }
        Err(e) => println!("| {name} | {label} | {speed} | not certified: {e} |"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let speeds: Vec<f64> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let speeds = if speeds.is_empty() { vec![1.0] } else { speeds };
    let names: Vec<&str> = args.iter().filter(|a| a.parse::<f64>().is_err()).map(String::as_str).collect();
    let names = if names.is_empty() { vec!["spong1", "planar2"] } else { names };
    println!(
        "| arm | FF | speed | basis | closed | re-solves | fraction E / Γ / A (start) | stated E / Γ / A | derived E' / Γ' / A' \
         | link tube mrad | bound mrad | measured mrad | ratio | per joint bound/measured mrad | run check holds \
         | torque need/limit N·m | solve s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for name in names {
        for &speed in &speeds {
            for ff in [ControllerKind::Rigid, ControllerKind::Ff7, ControllerKind::Ff8] {
                match name {
                    "spong1" => row::<1>(name, ff, speed),
                    _ => row::<2>(name, ff, speed),
                }
            }
        }
    }
}
