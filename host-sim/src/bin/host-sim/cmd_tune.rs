//! `host-sim tune`.

use host_sim::scenario::Scenario;
use host_sim::studies::tune::{TuneOptions, tune};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenario TOML file (FF7 or rigid, static K_v): its gains are the hand-set ones.
    scenario: PathBuf,
    /// Trajectory speed scale to tune at.
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// Common factors on the hand-set K_p and K_v, comma separated (must contain 1).
    #[arg(long, value_delimiter = ',', default_values_t = vec![0.25, 0.5, 1.0, 2.0, 4.0])]
    factors: Vec<f64>,
    /// Skip the refinement round around the best grid point.
    #[arg(long)]
    no_refine: bool,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let file = &args.scenario;
    let s = Scenario::from_file(file)?;
    let base_dir = file.parent().unwrap_or(Path::new("."));
    let arm = s.load_arm(base_dir)?;
    s.validate(&arm).map_err(|e| e.in_file(file))?;
    if !(args.speed.is_finite() && args.speed > 0.0) {
        return Err(format!("--speed must be finite and > 0, got {}", args.speed).into());
    }
    let options = TuneOptions { factors: args.factors, refine: !args.no_refine, ..TuneOptions::default() };
    let started = std::time::Instant::now();
    let report = tune(&s, &arm, args.speed, &options)?;
    print!("{}", report.render());
    eprintln!("{} certificates in {:.1} s", report.candidates.len(), started.elapsed().as_secs_f64());
    if report.chosen().is_none() {
        return Err("no candidate gains were certified".into());
    }
    Ok(())
}
