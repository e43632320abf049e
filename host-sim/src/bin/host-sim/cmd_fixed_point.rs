//! `host-sim fixed-point`.

use host_sim::controllers::ControllerKind;
use host_sim::scenario::ScalarName;
use host_sim::studies::demo::DEMO_SCENARIOS;
use host_sim::studies::fixed_point;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenarios (default: spong1, planar2, puma6).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Fixed-point scalars (default: i32f32, i16f16).
    #[arg(long, value_enum, value_delimiter = ',')]
    scalar: Vec<ScalarName>,
    /// Simulated time per closed loop, s (default: each scenario's full trajectory).
    #[arg(long)]
    duration: Option<f64>,
    /// Random ticks per case.
    #[arg(long, default_value_t = 20_000)]
    random_ticks: usize,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let scenarios: Vec<String> =
        if args.only.is_empty() { DEMO_SCENARIOS.iter().map(|s| s.to_string()).collect() } else { args.only };
    let scalars = if args.scalar.is_empty() { vec![ScalarName::I32F32, ScalarName::I16F16] } else { args.scalar };
    let mut cases = Vec::new();
    for name in &scenarios {
        for controller in [ControllerKind::Ff7, ControllerKind::Ff8] {
            for &scalar in &scalars {
                eprintln!("fixed-point: {name} {controller:?} {scalar}");
                cases.push(fixed_point::case(name, controller, scalar, args.duration, args.random_ticks)?);
            }
        }
    }
    print!("{}", fixed_point::table(&cases));
    Ok(())
}
