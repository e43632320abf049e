//! `host-sim`: closed-loop runs of fw-core on simulated elastic-joint arms. This file parses the
//! command line and dispatches; each subcommand is a `cmd_<name>.rs` beside it. Errors become
//! text here, at the edge, and nowhere in the library.

mod arm_args;
mod cmd_check;
mod cmd_demo;
mod cmd_drives_template;
mod cmd_dynamics;
mod cmd_export;
mod cmd_fixed_point;
mod cmd_montecarlo;
mod cmd_pil_streams;
mod cmd_run;
mod cmd_sweep;
mod cmd_sweep_merge;
mod cmd_tune;
mod progress;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(version, about = "Closed-loop runs of fw-core's controller on simulated elastic-joint arms")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Sweep trajectory speed over scenarios and controllers, each run with its certificate
    /// (parallel; `--shard K/N` runs every N-th point for a batch job array, merge with
    /// `sweep-merge`).
    Sweep(cmd_sweep::Args),
    /// Merge sweep shards into sweep.csv, plots and summary.md.
    SweepMerge(cmd_sweep_merge::Args),
    /// Monte Carlo: seeded random cases over the shipped arms (gains, trajectories, sensors,
    /// faults), each under catch_unwind, in parallel (`--shard K/N` like the sweep, merge with
    /// `montecarlo-merge`); CSV, summary table, detection-latency histogram.
    Montecarlo(cmd_montecarlo::Args),
    /// Merge Monte Carlo shards into montecarlo.csv, summary.md/.txt and the histogram.
    MontecarloMerge(cmd_montecarlo::MergeArgs),
    /// Run the shipped demo scenarios with the rigid baseline, FF7 and FF8 and print the table.
    Demo(cmd_demo::Args),
    /// Validate an arm (directory or shipped name) and print what the controller and the
    /// certificate need: chain, locked joints, limits, encoders, torque limits.
    Check(cmd_check::Args),
    /// Write a drives.toml template for a URDF's chain (every joint and field, with comments).
    DrivesTemplate(cmd_drives_template::Args),
    /// Print M(q), C(q, q̇), C q̇, g, k and D at a state as JSON, for checking a model.
    Dynamics(cmd_dynamics::Args),
    /// Write the arm's fw-core model (gear ratios, springs, gravity table) for the firmware.
    Export(cmd_export::Args),
    /// Measure the fixed-point controller against the f32 one (same streams, closed loop) and
    /// print the Markdown table.
    FixedPoint(cmd_fixed_point::Args),
    /// Write processor-in-the-loop streams (inputs and expected f32 outputs) for the firmware.
    PilStreams(cmd_pil_streams::Args),
    /// Run a scenario file and write trace.csv, summary.json and SVG plots, then complete.json
    /// (exit status 2 if the controller latched a fault, 1 on an error).
    Run(cmd_run::Args),
    /// Choose K_p, K_v by the SDP certificate: the hand-set gains × common factors, each
    /// certified a priori on the sampled loop; prints the table and the chosen gains as a
    /// scenario fragment.
    Tune(cmd_tune::Args),
}

/// A run that finished, outputs written, but whose controller latched a fault: exit status 2.
#[derive(Debug)]
pub(crate) struct Faulted(pub(crate) String);

impl std::fmt::Display for Faulted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Faulted {}

/// Exit status: 0 success, 1 error (nothing or only partial output, no completion marker),
/// 2 the run finished and wrote its outputs but the controller faulted.
fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Sweep(args) => cmd_sweep::run(args),
        Command::Tune(args) => cmd_tune::run(args),
        Command::SweepMerge(args) => cmd_sweep_merge::run(args),
        Command::Montecarlo(args) => cmd_montecarlo::run(args),
        Command::MontecarloMerge(args) => cmd_montecarlo::merge(args),
        Command::Demo(args) => cmd_demo::run(args),
        Command::Check(args) => cmd_check::run(args),
        Command::DrivesTemplate(args) => cmd_drives_template::run(args),
        Command::Dynamics(args) => cmd_dynamics::run(args),
        Command::Export(args) => cmd_export::run(args),
        Command::FixedPoint(args) => cmd_fixed_point::run(args),
        Command::PilStreams(args) => cmd_pil_streams::run(args),
        Command::Run(args) => cmd_run::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<Faulted>() => {
            eprintln!("host-sim: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("host-sim: {e}");
            ExitCode::FAILURE
        }
    }
}
