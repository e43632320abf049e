//! `host-sim demo`.

use crate::progress::bar;
use host_sim::studies::demo::{self, DemoOptions};
use host_sim::studies::sweep::{self, DEFAULT_CONTROLLERS, DEFAULT_SCENARIOS, DEFAULT_SPEEDS, Shard};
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
    let points = if args.no_sweep {
        Vec::new()
    } else {
        sweep::points(&DEFAULT_SCENARIOS.map(String::from), &DEFAULT_CONTROLLERS, &DEFAULT_SPEEDS, &[1.0])
    };
    // The demo's runs and the sweep's points in one parallel batch, a run they share done once.
    let pb = bar(0, "demo runs".to_string());
    let runs = demo::run_with_sweep(&options, &points, |total| {
        pb.set_length(total as u64);
        pb.inc(1)
    })?;
    pb.finish_and_clear();
    for (scenario, reason) in &runs.skipped {
        eprintln!("{scenario}: no FF1 row: {reason}");
    }
    let sweep = if args.no_sweep {
        None
    } else {
        let dir = args.out.unwrap_or_else(|| PathBuf::from("host-sim-demo")).join("sweep");
        println!("\nSpeed sweep ({} points; plots, CSV and summary.md in {})", points.len(), dir.display());
        for s in &runs.sweep.skipped {
            eprintln!("skipped {s}");
        }
        let file = sweep::write_shard(&runs.sweep.rows, Shard::ALL, &dir)?;
        println!("{} points -> {}", runs.sweep.rows.len(), file.display());
        crate::cmd_sweep_merge::merge(&dir, &[file])?;
        Some(runs.sweep.rows)
    };
    println!("\nfw-core f32 controller on the full elastic-joint plant, speed x{}", args.speed);
    print!("{}", demo::table(&runs.rows));
    println!("\nSection 8 certificate per run (speed limit: the largest swept speed scale certified by that method)");
    print!("{}", demo::certificate_table(&runs.rows, sweep.as_deref()));
    Ok(())
}
