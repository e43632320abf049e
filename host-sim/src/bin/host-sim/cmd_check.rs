//! `host-sim check`: validate an arm directory (or shipped arm) and say what the controller and
//! the certificate would need.

use plant::load::{ChainOverride, load_source, resolve};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Shipped arm name or directory with arm.urdf and drives.toml.
    arm: String,
    /// First link of the chain (overrides the drives file's [chain]).
    #[arg(long)]
    base: Option<String>,
    /// Last link of the chain (overrides the drives file's [chain]).
    #[arg(long)]
    tip: Option<String>,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let source = resolve(&args.arm, None);
    let loaded = load_source(&source, &ChainOverride { base: args.base, tip: args.tip })?;
    print!("{}", host_sim::check::report(&source, &loaded));
    Ok(())
}
