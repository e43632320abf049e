//! `host-sim demo`.

use crate::progress::bar;
use host_sim::studies::demo::{self, DemoEvent, DemoOptions};
use host_sim::studies::sweep::{self, DEFAULT_CONTROLLERS, DEFAULT_SCENARIOS, DEFAULT_SPEEDS, Shard};
use indicatif::ProgressBar;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Trajectory speed scale (2 = twice as fast).
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// Also write every run's outputs under this directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Only these scenarios (default: spong1, planar2, puma6).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Also search the matrix-weighted SDP certificate (planar arms; adds up to minutes, and
    /// to the sweep, minutes per planar2 point).
    #[arg(long)]
    sdp: bool,
    /// Skip the speed sweep (certified speed limits, sweep plots).
    #[arg(long)]
    no_sweep: bool,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let mut options =
        DemoOptions { speed_scale: args.speed, sdp: args.sdp, out: args.out.clone(), ..DemoOptions::default() };
    if !args.only.is_empty() {
        options.scenarios = args.only;
    }
    let mut pb: Option<ProgressBar> = None;
    let rows = demo::run(&options, |event| match event {
        DemoEvent::Started { scenario, controller } => pb = Some(bar(1000, format!("{scenario} {controller:?}"))),
        DemoEvent::Progress(f) => {
            if let Some(pb) = &pb {
                pb.set_position((f * 1000.0) as u64)
            }
        }
        DemoEvent::Finished => {
            if let Some(pb) = pb.take() {
                pb.finish_and_clear()
            }
        }
        DemoEvent::Skipped { scenario, reason } => eprintln!("{scenario}: no FF1 row: {reason}"),
    })?;
    let sweep = if args.no_sweep {
        None
    } else {
        let dir = args.out.unwrap_or_else(|| PathBuf::from("host-sim-demo")).join("sweep");
        let points = sweep::points(&DEFAULT_SCENARIOS.map(String::from), &DEFAULT_CONTROLLERS, &DEFAULT_SPEEDS, &[1.0]);
        println!("\nSpeed sweep ({} points; plots, CSV and summary.md in {})", points.len(), dir.display());
        Some(crate::cmd_sweep::run_points(points, Shard::ALL, args.sdp, &dir)?)
    };
    println!("\nfw-core f32 controller on the full elastic-joint plant, speed x{}", args.speed);
    print!("{}", demo::table(&rows));
    println!("\nSection 8 certificate per run (speed limit: the largest swept speed scale certified by that method)");
    print!("{}", demo::certificate_table(&rows, sweep.as_deref()));
    Ok(())
}
