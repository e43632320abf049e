//! `host-sim`: closed-loop runs of fw-core on simulated elastic-joint arms.

use clap::{Parser, Subcommand};
use host_sim::demo::{self, DemoRow};
use host_sim::scenario::{FeedforwardName, Scenario};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(version, about = "Closed-loop runs of fw-core's controller on simulated elastic-joint arms")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the shipped demo scenarios with the rigid baseline, FF7 and FF8 and print the table.
    Demo {
        /// Trajectory speed scale (2 = twice as fast).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Also write every run's outputs under this directory.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only these scenarios (default: spong1, planar2, puma6).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
    },
    /// Print M(q), C(q, q̇), C q̇, g, k and D at a state as JSON, for checking a model.
    Dynamics {
        /// Shipped arm name or directory with arm.urdf and drives.toml.
        arm: String,
        /// θ_l, θ_m, θ̇_l, θ̇_m (4m comma-separated numbers; default: all zero).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        state: Vec<f64>,
    },
    /// Write the arm's fw-core model (gear ratios, springs, gravity table) for the firmware.
    Export {
        /// Shipped arm name or directory with arm.urdf and drives.toml.
        arm: String,
        /// rust (source defining ARM_MODEL) or blob (versioned binary, see fw_core::blob).
        #[arg(long, default_value = "rust")]
        format: String,
        /// Output file (default: standard output for rust; required for blob).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Measure the fixed-point controller against the f32 one (same streams, closed loop) and
    /// print the Markdown table.
    FixedPoint {
        /// Scenarios (default: spong1, planar2, puma6).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Fixed-point scalars (default: i32f32, i16f16).
        #[arg(long, value_delimiter = ',')]
        scalar: Vec<String>,
        /// Simulated time per closed loop, s (default: each scenario's full trajectory).
        #[arg(long)]
        duration: Option<f64>,
        /// Random ticks per case.
        #[arg(long, default_value_t = 20_000)]
        random_ticks: usize,
    },
    /// Write processor-in-the-loop streams (inputs and expected f32 outputs) for the firmware.
    PilStreams {
        /// Output directory (one subdirectory per case).
        #[arg(long)]
        out: PathBuf,
        /// Simulated time per case, s.
        #[arg(long, default_value_t = 0.5)]
        duration: f64,
    },
    /// Run a scenario file and write trace.csv, summary.json and SVG plots.
    Run {
        /// Scenario TOML file.
        scenario: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
}

fn bar(len: u64, label: String) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{msg:<24} [{bar:40}] {percent:>3}% {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_message(label);
    pb
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), Box<dyn std::error::Error>> = match cli.command {
        Command::Demo { speed, out, only } => (|| {
            let names: Vec<String> =
                if only.is_empty() { demo::DEMO_SCENARIOS.iter().map(|s| s.to_string()).collect() } else { only };
            let mut rows = Vec::new();
            for name in &names {
                for ff in [FeedforwardName::Rigid, FeedforwardName::Ff7, FeedforwardName::Ff8] {
                    let pb = bar(1000, format!("{name} {ff:?}"));
                    let run = demo::run_variant(name, ff, speed, |f| pb.set_position((f * 1000.0) as u64))?;
                    pb.finish_and_clear();
                    if let Some(dir) = &out {
                        host_sim::output::write_run(&run, &dir.join(format!("{name}-{ff:?}").to_lowercase()))?;
                    }
                    rows.push(DemoRow { scenario: name.clone(), feedforward: ff, run });
                }
            }
            println!("fw-core f32 controller on the full elastic-joint plant, speed x{speed}");
            print!("{}", demo::table(&rows));
            Ok(())
        })(),
        Command::Dynamics { arm, state } => (|| {
            let arm = host_sim::load::load_named(&arm)?;
            let state = if state.is_empty() { vec![0.0; 4 * arm.joint_count()] } else { state };
            let v = host_sim::export::dynamics_json(&arm, &state)?;
            println!("{}", serde_json::to_string_pretty(&v)?);
            Ok(())
        })(),
        Command::Export { arm, format, out } => (|| {
            let arm = host_sim::load::load_named(&arm)?;
            let bytes = match format.as_str() {
                "rust" => host_sim::export::rust_source(&arm)?.into_bytes(),
                "blob" => host_sim::export::blob(&arm)?,
                other => return Err(format!("--format {other}: expected rust or blob").into()),
            };
            match out {
                Some(path) => host_sim::output::write_atomic(&path, &bytes)?,
                None if format == "rust" => print!("{}", String::from_utf8_lossy(&bytes)),
                None => return Err("--format blob needs --out FILE".into()),
            }
            Ok(())
        })(),
        Command::FixedPoint { only, scalar, duration, random_ticks } => (|| {
            let scenarios: Vec<String> =
                if only.is_empty() { demo::DEMO_SCENARIOS.iter().map(|s| s.to_string()).collect() } else { only };
            let scalars = if scalar.is_empty() { vec!["i32f32".to_string(), "i16f16".to_string()] } else { scalar };
            let mut cases = Vec::new();
            for name in &scenarios {
                for ff in [FeedforwardName::Ff7, FeedforwardName::Ff8] {
                    for sc in &scalars {
                        eprintln!("fixed-point: {name} {ff:?} {sc}");
                        cases.push(host_sim::fixed_point::case(name, ff, sc, duration, random_ticks)?);
                    }
                }
            }
            print!("{}", host_sim::fixed_point::table(&cases));
            Ok(())
        })(),
        Command::PilStreams { out, duration } => (|| {
            for (case, ticks) in host_sim::pil::write_streams(&out, duration)? {
                println!("{case} {ticks}");
            }
            Ok(())
        })(),
        Command::Run { scenario, out } => (|| {
            let s = Scenario::from_file(&scenario)?;
            let arm = s.load_arm(scenario.parent().unwrap_or(Path::new(".")))?;
            let pb = bar(1000, scenario.display().to_string());
            let run = s.run(&arm, &scenario, |f| pb.set_position((f * 1000.0) as u64))?;
            pb.finish_and_clear();
            host_sim::output::write_run(&run, &out)?;
            println!("{}", serde_json::to_string_pretty(&host_sim::output::summary_json(&run))?);
            Ok(())
        })(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("host-sim: {e}");
            ExitCode::FAILURE
        }
    }
}
