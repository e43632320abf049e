//! `host-sim`: closed-loop runs of fw-core on simulated elastic-joint arms.

use clap::{Parser, Subcommand};
use fw_core::{FeedforwardSpec, SpringSpec};
use host_sim::demo;

#[derive(Parser)]
#[command(version, about = "Closed-loop runs of fw-core's controller on simulated elastic-joint arms")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Track a trajectory with one elastic joint: rigid baseline vs FF7 vs FF8, f32 controller.
    Demo {
        /// Trajectory speed scale (2 = twice as fast).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
    },
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Demo { speed } => {
            let springs = [
                ("linear", SpringSpec::Linear { stiffness_link_side_nm_per_rad: demo::STIFFNESS_LINK_SIDE_NM_PER_RAD }),
                (
                    "harmonic-drive",
                    SpringSpec::HarmonicDrive {
                        k1_link_side_nm_per_rad: 1.0e4,
                        k2_link_side_nm_per_rad: 1.5e4,
                        k3_link_side_nm_per_rad: 1.8e4,
                        t1_link_side_nm: 2.0,
                        t2_link_side_nm: 6.0,
                    },
                ),
            ];
            println!(
                "single elastic joint, N = {}, {} Hz f32 controller, speed x{speed}",
                demo::GEAR_RATIO,
                demo::CONTROL_RATE_HZ
            );
            println!(
                "{:<15} {:<10} {:>14} {:>14} {:>14} {:>12} {:>6}",
                "spring", "ff", "max |e| mrad", "rms e mrad", "final e mrad", "max |u| N·m", "sat %"
            );
            for (spring_name, spring) in springs {
                for (name, ff) in [
                    ("rigid", FeedforwardSpec::RigidNone),
                    ("FF7", FeedforwardSpec::Ff7),
                    ("FF8", FeedforwardSpec::Ff8 { r: None }),
                ] {
                    match demo::run(spring, ff, speed) {
                        Ok(s) => println!(
                            "{:<15} {:<10} {:>14.3} {:>14.3} {:>14.4} {:>12.4} {:>6.2}{}",
                            spring_name,
                            name,
                            1e3 * s.max_link_error_rad,
                            1e3 * s.rms_link_error_rad,
                            1e3 * s.final_link_error_rad,
                            s.max_torque_nm,
                            100.0 * s.saturated_fraction,
                            if s.faulted { "  FAULT" } else { "" }
                        ),
                        Err(e) => {
                            eprintln!("{spring_name} {name}: invalid configuration: {e}");
                            return std::process::ExitCode::FAILURE;
                        }
                    }
                }
            }
            std::process::ExitCode::SUCCESS
        }
    }
}
