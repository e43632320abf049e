//! `host-sim export`.

use crate::arm_args::ArmArgs;
use host_sim::export;
use std::path::PathBuf;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Format {
    /// Rust source defining `JOINTS` and `ARM_MODEL`.
    Rust,
    /// The versioned binary blob (`fw_core::wire::blob`).
    Blob,
}

#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    arm: ArmArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Rust)]
    format: Format,
    /// Output file (default: standard output for rust; required for blob).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let arm = args.arm.load()?.1.arm;
    let bytes = match args.format {
        Format::Rust => export::rust_source(&arm)?.into_bytes(),
        Format::Blob => export::blob(&arm)?,
    };
    match args.out {
        Some(path) => host_sim::output::write_atomic(&path, &bytes)?,
        None if args.format == Format::Rust => print!("{}", String::from_utf8_lossy(&bytes)),
        None => return Err("--format blob needs --out FILE".into()),
    }
    Ok(())
}
