//! Times the SDP certificate (default search) on whole scenario runs: solves, seconds by phase,
//! verified bound. `cargo run --release -p host-sim --example sdp_timing [spong1|planar2 ...]`.
//! Timings are printed, never asserted; on a loaded machine the CPU seconds (all threads) are the
//! comparable number, the wall-clock seconds depend on what else runs.
use certificate::error_system::ErrorSystem;
use certificate::sdp::{SdpOptions, certify};
use certificate::testing::{SdpInputs, sdp_inputs};
use host_sim::controllers::ControllerKind;
use host_sim::scenario::{Experiment, Scenario, scenario_path};
use plant::load::load_named;

fn row<const M: usize>(name: &str, ff: ControllerKind, speed: f64) {
    let arm = load_named(name).expect("arm");
    let mut s = Scenario::from_file(&scenario_path(name)).expect("scenario");
    s.controller.kind = ff;
    s.trajectory.scale_speed(speed);
    let Experiment { plant, config, trajectory, .. } = s.build::<M>(&arm).expect("build");
    let mut system = ErrorSystem::new(&plant, &config).expect("system");
    let SdpInputs { desired, initial, sampled, .. } = sdp_inputs(&mut system, &config, &trajectory);
    let (start, cpu0) = (std::time::Instant::now(), cpu_s());
    match certify(&system, &desired, &sampled, &initial, &SdpOptions::default()) {
        Ok(c) => {
            let p = c.profile;
            println!(
                "| {name} | {} | {speed} | {} | {} / {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.4e} | {:.3} |",
                system.kind.label(),
                c.vertices,
                c.profile.candidates,
                c.sdp_solves,
                start.elapsed().as_secs_f64(),
                cpu_s() - cpu0,
                p.setup_s,
                p.assembly_s,
                p.clarabel_s,
                p.verify_s,
                c.ultimate_link_error_bound_rad,
                c.sigma_per_s,
            );
        }
        Err(e) => println!("| {name} | {} | {speed} | not certified: {e} |", system.kind.label()),
    }
}

/// CPU seconds of this process, all threads (Linux `/proc/self/stat`, 100 ticks/s); 0 elsewhere.
fn cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names: Vec<&str> =
        if args.is_empty() { vec!["spong1", "planar2"] } else { args.iter().map(String::as_str).collect() };
    println!(
        "| arm | FF | speed | vertices | σ tried / SDPs | wall s | CPU s | setup s | assembly s | Clarabel s | verify s | bound rad | σ 1/s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for name in names {
        for ff in [ControllerKind::Rigid, ControllerKind::Ff7, ControllerKind::Ff8] {
            match name {
                "spong1" => row::<1>(name, ff, 1.0),
                _ => row::<2>(name, ff, 1.0),
            }
        }
    }
}
