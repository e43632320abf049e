//! `host-sim dynamics`.

use crate::arm_args::ArmArgs;

#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    arm: ArmArgs,
    /// θ_l, θ_m, θ̇_l, θ̇_m (4m comma-separated numbers; default: all zero).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    state: Vec<f64>,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let arm = args.arm.load()?.1.arm;
    let state = if args.state.is_empty() { vec![0.0; 4 * arm.joint_count()] } else { args.state };
    let v = host_sim::export::dynamics_json(&arm, &state)?;
    println!("{}", serde_json::to_string_pretty(&v)?);
    Ok(())
}
