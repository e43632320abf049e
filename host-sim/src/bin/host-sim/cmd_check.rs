//! `host-sim check`: validate an arm directory (or shipped arm) and say what the controller and
//! the certificate would need.

use crate::arm_args::ArmArgs;

#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    arm: ArmArgs,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let (source, loaded) = args.arm.load()?;
    print!("{}", host_sim::check::report(&source, &loaded));
    Ok(())
}
