//! `host-sim sweep`.

use crate::progress::bar;
use host_sim::controllers::ControllerKind;
use host_sim::studies::sweep::{
    self, DEFAULT_CONTROLLERS, DEFAULT_SCENARIOS, DEFAULT_SPEEDS, Shard, SweepPoint, SweepRow,
};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenario (shipped name or file); repeat for several.
    #[arg(long = "scenario", default_values_t = DEFAULT_SCENARIOS.map(String::from))]
    scenarios: Vec<String>,
    /// Speed scales, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_SPEEDS)]
    speeds: Vec<f64>,
    /// Gravity scales, comma-separated (plant and model; `γ_R` of FF7 scales with it).
    #[arg(long, value_delimiter = ',', default_values_t = [1.0])]
    gravity: Vec<f64>,
    /// Controllers, comma-separated: rigid, cascaded, ff1, ff7, ff8 (ff1 is skipped, with the
    /// reason, on arms with gyroscopic coupling).
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = DEFAULT_CONTROLLERS)]
    controllers: Vec<ControllerKind>,
    /// Also search the SDP certificate at every point (planar arms; minutes per planar2 point).
    #[arg(long)]
    sdp: bool,
    /// This job's shard, K/N.
    #[arg(long, default_value = "1/1")]
    shard: Shard,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let points = sweep::points(&args.scenarios, &args.controllers, &args.speeds, &args.gravity);
    run_points(points, args.shard, args.sdp, &args.out)?;
    Ok(())
}

/// Run a sweep's points with a progress bar, write this shard's CSV, and for the whole sweep
/// also merge it (plots, summary). Returns the rows.
pub(crate) fn run_points(
    points: Vec<SweepPoint>,
    shard: Shard,
    sdp: bool,
    out: &Path,
) -> Result<Vec<SweepRow>, Box<dyn std::error::Error>> {
    // Before any work: a bad --out fails now, with its path, and this shard's old files go.
    sweep::prepare_shard(shard, out)?;
    let points = shard.select(points);
    let pb = bar(points.len() as u64, format!("sweep {}/{}", shard.index, shard.count));
    let result = sweep::run(&points, sdp, || pb.inc(1))?;
    pb.finish_and_clear();
    for s in &result.skipped {
        eprintln!("skipped {s}");
    }
    for r in result.rows.iter().filter_map(|r| r.error.as_deref()) {
        eprintln!("failed {r}");
    }
    let file = sweep::write_shard(&result.rows, shard, out)?;
    println!("{} points -> {}", result.rows.len(), file.display());
    if shard == Shard::ALL {
        crate::cmd_sweep_merge::merge(out, &[file])?;
    }
    Ok(result.rows)
}
