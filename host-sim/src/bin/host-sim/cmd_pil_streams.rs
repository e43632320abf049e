//! `host-sim pil-streams` (called by `cargo xtask test` as `pil-streams --out DIR`).

use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Output directory (one subdirectory per case).
    #[arg(long)]
    out: PathBuf,
    /// Simulated time per case, s.
    #[arg(long, default_value_t = 0.5)]
    duration: f64,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    for (case, ticks) in host_sim::studies::pil_streams::write_streams(&args.out, args.duration)? {
        println!("{case} {ticks}");
    }
    Ok(())
}
