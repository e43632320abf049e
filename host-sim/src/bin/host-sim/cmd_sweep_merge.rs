//! `host-sim sweep-merge`.

use host_sim::studies::sweep;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Shard CSV files.
    files: Vec<PathBuf>,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    merge(&args.out, &args.files)
}

/// Merge shard `files` into `out` and print the summary.
pub(crate) fn merge(out: &Path, files: &[PathBuf]) -> Result<(), Box<dyn std::error::Error>> {
    print!("{}", sweep::write_merged(files, out)?);
    Ok(())
}
