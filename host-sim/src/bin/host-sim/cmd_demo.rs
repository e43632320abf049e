//! `host-sim demo`: the answer first (one table), the details to the output directory.

use crate::progress::bar;
use host_sim::output::prepare_dir;
use host_sim::studies::answer::{answer_rows, answer_table};
use host_sim::studies::demo::{self, DemoOptions};
use host_sim::studies::demo_report::{REPORT_FILES, tables_text, write_report};
use host_sim::studies::sweep::{self, DEFAULT_CONTROLLERS, DEFAULT_SCENARIOS, DEFAULT_SPEEDS, Shard};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Trajectory speed scale (2 = twice as fast).
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// Output directory: report.md, tables.txt, the sweep, every run's outputs.
    #[arg(long, default_value = "demo-out")]
    out: PathBuf,
    /// Only these scenarios (default: spong1, planar2, puma6).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Skip the SDP certificate (searched by default wherever it applies: planar chains).
    #[arg(long)]
    no_sdp: bool,
    /// Search the SDP at every sweep point of every planar arm (default: single-joint arms
    /// only, which are cheap; planar2 adds about a minute of CPU per point).
    #[arg(long)]
    sweep_sdp: bool,
    /// Also print the detail tables (they are always in OUT/tables.txt).
    #[arg(long)]
    verbose: bool,
    /// Skip the speed sweep (certified speed limits, sweep plots).
    #[arg(long)]
    no_sweep: bool,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let out = args.out.clone();
    prepare_dir(&out, &REPORT_FILES)?;
    let mut options = DemoOptions {
        speed_scale: args.speed,
        sdp: !args.no_sdp,
        sweep_sdp: args.sweep_sdp,
        out: Some(out.clone()),
        ..DemoOptions::default()
    };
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
        let dir = out.join("sweep");
        for s in &runs.sweep.skipped {
            eprintln!("skipped {s}");
        }
        let file = sweep::write_shard(&runs.sweep.rows, Shard::ALL, &dir)?;
        sweep::write_merged(&[file], &dir)?;
        Some(runs.sweep.rows.as_slice())
    };
    let answer = answer_rows(&runs.rows, sweep);
    println!(
        "fw-core f32 controller on the full elastic-joint plant, speed x{}: link error and certified bound",
        args.speed
    );
    print!("{}", answer_table(&answer));
    write_report(&out, &answer, &runs, sweep, args.speed)?;
    let d = out.display();
    println!("\nDetails (Tables 1–2, per-run certificates, sweep, plots): {d}/report.md, {d}/tables.txt");
    if args.verbose {
        println!();
        print!("{}", tables_text(&runs, sweep, args.speed));
    }
    Ok(())
}
