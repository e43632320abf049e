//! `host-sim`: closed-loop runs of fw-core on simulated elastic-joint arms.

use clap::{Parser, Subcommand, ValueEnum};
use host_sim::studies::demo::{self, DemoRow};
use host_sim::controllers::qemu::{Link, QemuOptions};
use host_sim::scenario::{ControllerSite, FeedforwardName, Scenario};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(version, about = "Closed-loop runs of fw-core's controller on simulated elastic-joint arms")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Sweep trajectory speed over scenarios and controllers, each run with its certificate
    /// (parallel; `--shard K/N` runs every N-th point for a batch job array, merge with
    /// `sweep-merge`).
    Sweep {
        /// Scenario (shipped name or file); repeat for several.
        #[arg(long = "scenario", default_values_t = DEFAULT_SWEEP_SCENARIOS.map(String::from))]
        scenarios: Vec<String>,
        /// Speed scales, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_SWEEP_SPEEDS)]
        speeds: Vec<f64>,
        /// Gravity scales, comma-separated (plant and model; `γ_R` of FF7 scales with it).
        #[arg(long, value_delimiter = ',', default_values_t = [1.0])]
        gravity: Vec<f64>,
        /// Controllers, comma-separated: rigid, cascaded, ff1, ff7, ff8 (ff1 is skipped, with the
        /// reason, on arms with gyroscopic coupling).
        #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_SWEEP_CONTROLLERS.map(String::from))]
        controllers: Vec<String>,
        /// Also search the SDP certificate at every point (planar arms; minutes per planar2 point).
        #[arg(long)]
        sdp: bool,
        /// This job's shard, K/N.
        #[arg(long, default_value = "1/1")]
        shard: host_sim::studies::sweep::Shard,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Merge sweep shards into sweep.csv, plots and summary.md.
    SweepMerge {
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Shard CSV files.
        files: Vec<PathBuf>,
    },
    /// Run the shipped demo scenarios with the rigid baseline, FF7 and FF8 and print the table.
    Demo {
        /// Trajectory speed scale (2 = twice as fast).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Also write every run's outputs under this directory.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only these scenarios (default: spong1, planar2, puma6).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Also search the matrix-weighted SDP certificate (planar arms; adds up to minutes, and
        /// to the sweep, minutes per planar2 point).
        #[arg(long)]
        sdp: bool,
        /// Skip the speed sweep (certified speed limits, sweep plots).
        #[arg(long)]
        no_sweep: bool,
    },
    /// Print M(q), C(q, q̇), C q̇, g, k and D at a state as JSON, for checking a model.
    Dynamics {
        /// Shipped arm name or directory with arm.urdf and drives.toml.
        arm: String,
        /// θ_l, θ_m, θ̇_l, θ̇_m (4m comma-separated numbers; default: all zero).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        state: Vec<f64>,
    },
    /// Write the arm's fw-core model (gear ratios, springs, gravity table) for the firmware.
    Export {
        /// Shipped arm name or directory with arm.urdf and drives.toml.
        arm: String,
        /// rust (source defining ARM_MODEL) or blob (versioned binary, see fw_core::blob).
        #[arg(long, default_value = "rust")]
        format: String,
        /// Output file (default: standard output for rust; required for blob).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Measure the fixed-point controller against the f32 one (same streams, closed loop) and
    /// print the Markdown table.
    FixedPoint {
        /// Scenarios (default: spong1, planar2, puma6).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Fixed-point scalars (default: i32f32, i16f16).
        #[arg(long, value_delimiter = ',')]
        scalar: Vec<String>,
        /// Simulated time per closed loop, s (default: each scenario's full trajectory).
        #[arg(long)]
        duration: Option<f64>,
        /// Random ticks per case.
        #[arg(long, default_value_t = 20_000)]
        random_ticks: usize,
    },
    /// Write processor-in-the-loop streams (inputs and expected f32 outputs) for the firmware.
    PilStreams {
        /// Output directory (one subdirectory per case).
        #[arg(long)]
        out: PathBuf,
        /// Simulated time per case, s.
        #[arg(long, default_value_t = 0.5)]
        duration: f64,
    },
    /// Run a scenario file and write trace.csv, summary.json and SVG plots.
    Run {
        /// Scenario TOML file.
        scenario: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Where the controller runs: in this process, or the Cortex-M4F firmware in QEMU, stepped
        /// in lock-step with the plant (f32; 1, 2 or 6 joints).
        #[arg(long, value_enum, default_value_t = Site::InProcess)]
        controller: Site,
        /// With `--controller qemu`: the firmware ELF (default: the workspace's
        /// target/thumbv7em-none-eabihf/release/closed_loop).
        #[arg(long)]
        firmware: Option<PathBuf>,
        /// With `--controller qemu`: named pipes (semihosting) or the board's UART0.
        #[arg(long, value_enum, default_value_t = LinkArg::Pipe)]
        link: LinkArg,
        /// With `--controller qemu`: also run the controller in process and fail unless the two
        /// traces are bit-identical.
        #[arg(long)]
        compare: bool,
        /// Simulated time, s (default: the scenario's).
        #[arg(long)]
        duration: Option<f64>,
    },
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Site {
    InProcess,
    Qemu,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum LinkArg {
    Pipe,
    Uart,
}

fn bar(len: u64, label: String) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{msg:<24} [{bar:40}] {percent:>3}% {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_message(label);
    pb
}

const DEFAULT_SWEEP_SCENARIOS: [&str; 3] = ["spong1", "planar2", "planar2-spong"];
const DEFAULT_SWEEP_SPEEDS: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];
const DEFAULT_SWEEP_CONTROLLERS: [&str; 5] = ["rigid", "cascaded", "ff1", "ff7", "ff8"];

fn parse_controller(name: &str) -> Result<FeedforwardName, String> {
    match name {
        "rigid" => Ok(FeedforwardName::Rigid),
        "cascaded" => Ok(FeedforwardName::Cascaded),
        "ff1" => Ok(FeedforwardName::Ff1),
        "ff7" => Ok(FeedforwardName::Ff7),
        "ff8" => Ok(FeedforwardName::Ff8),
        other => Err(format!("unknown controller '{other}' (rigid, cascaded, ff1, ff7, ff8)")),
    }
}

/// Run a sweep's points with a progress bar, write this shard's CSV, and for the whole sweep
/// also merge it (plots, summary). Returns the rows.
fn run_sweep(
    points: Vec<host_sim::studies::sweep::SweepPoint>,
    shard: host_sim::studies::sweep::Shard,
    sdp: bool,
    out: &Path,
) -> Result<Vec<host_sim::studies::sweep::SweepRow>, Box<dyn std::error::Error>> {
    let points = shard.select(points);
    let pb = bar(points.len() as u64, format!("sweep {}/{}", shard.index, shard.count));
    let result = host_sim::studies::sweep::run(&points, sdp, || pb.inc(1))?;
    pb.finish_and_clear();
    for s in &result.skipped {
        eprintln!("skipped {s}");
    }
    std::fs::create_dir_all(out)?;
    let file = out.join(format!("sweep-{}-of-{}.csv", shard.index, shard.count));
    host_sim::studies::sweep::write_csv(&result.rows, &file)?;
    println!("{} points -> {}", result.rows.len(), file.display());
    if shard == host_sim::studies::sweep::Shard::ALL {
        merge_sweep(out, &[file])?;
    }
    Ok(result.rows)
}

fn merge_sweep(out: &Path, files: &[PathBuf]) -> Result<(), Box<dyn std::error::Error>> {
    let rows = host_sim::studies::sweep::merge(files)?;
    std::fs::create_dir_all(out)?;
    host_sim::studies::sweep::write_csv(&rows, &out.join("sweep.csv"))?;
    host_sim::studies::sweep::write_plots(&rows, out)?;
    let md = host_sim::studies::sweep::summary_markdown(&rows)
        + "\n## Tables 1–2, measured\n"
        + &host_sim::studies::sweep::tables_markdown(&rows);
    host_sim::output::write_atomic(&out.join("summary.md"), md.as_bytes())?;
    print!("{md}");
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), Box<dyn std::error::Error>> = match cli.command {
        Command::Sweep { scenarios, speeds, gravity, controllers, sdp, shard, out } => (|| {
            let controllers = controllers
                .iter()
                .map(|c| parse_controller(c).map_err(|e| format!("--controllers: {e}")))
                .collect::<Result<Vec<_>, _>>()?;
            run_sweep(host_sim::studies::sweep::points(&scenarios, &controllers, &speeds, &gravity), shard, sdp, &out)?;
            Ok(())
        })(),
        Command::SweepMerge { out, files } => merge_sweep(&out, &files),
        Command::Demo { speed, out, only, sdp, no_sweep } => (|| {
            let names: Vec<String> =
                if only.is_empty() { demo::DEMO_SCENARIOS.iter().map(|s| s.to_string()).collect() } else { only };
            let mut rows = Vec::new();
            for name in &names {
                for ff in [
                    FeedforwardName::Rigid,
                    FeedforwardName::Cascaded,
                    FeedforwardName::Ff1,
                    FeedforwardName::Ff7,
                    FeedforwardName::Ff8,
                ] {
                    let pb = bar(1000, format!("{name} {ff:?}"));
                    let run = demo::run_variant_with(
                        name,
                        ff,
                        &demo::Variant { speed_scale: speed, sdp, ..Default::default() },
                        |f| pb.set_position((f * 1000.0) as u64),
                    );
                    pb.finish_and_clear();
                    // FF1 is built before the first tick: where it does not apply, say so and go on.
                    let run = match run {
                        Err(host_sim::scenario::ScenarioError::ExactInverse(e)) => {
                            eprintln!("{name}: no FF1 row: {e}");
                            continue;
                        }
                        other => other?,
                    };
                    if let Some(dir) = &out {
                        host_sim::output::write_run(&run, &dir.join(format!("{name}-{ff:?}").to_lowercase()))?;
                    }
                    rows.push(DemoRow { scenario: name.clone(), feedforward: ff, run });
                }
            }
            let sweep = if no_sweep {
                None
            } else {
                let dir = out.clone().unwrap_or_else(|| PathBuf::from("host-sim-demo")).join("sweep");
                let scenarios = DEFAULT_SWEEP_SCENARIOS.map(String::from);
                let controllers =
                    DEFAULT_SWEEP_CONTROLLERS.map(parse_controller).into_iter().collect::<Result<Vec<_>, _>>()?;
                let points = host_sim::studies::sweep::points(&scenarios, &controllers, &DEFAULT_SWEEP_SPEEDS, &[1.0]);
                println!("\nSpeed sweep ({} points; plots, CSV and summary.md in {})", points.len(), dir.display());
                Some(run_sweep(points, host_sim::studies::sweep::Shard::ALL, sdp, &dir)?)
            };
            println!("\nfw-core f32 controller on the full elastic-joint plant, speed x{speed}");
            print!("{}", demo::table(&rows));
            println!(
                "\nSection 8 certificate per run (speed limit: the largest swept speed scale certified by that method)"
            );
            print!("{}", demo::certificate_table(&rows, sweep.as_deref()));
            Ok(())
        })(),
        Command::Dynamics { arm, state } => (|| {
            let arm = plant::load::load_named(&arm)?;
            let state = if state.is_empty() { vec![0.0; 4 * arm.joint_count()] } else { state };
            let v = host_sim::export::dynamics_json(&arm, &state)?;
            println!("{}", serde_json::to_string_pretty(&v)?);
            Ok(())
        })(),
        Command::Export { arm, format, out } => (|| {
            let arm = plant::load::load_named(&arm)?;
            let bytes = match format.as_str() {
                "rust" => host_sim::export::rust_source(&arm)?.into_bytes(),
                "blob" => host_sim::export::blob(&arm)?,
                other => return Err(format!("--format {other}: expected rust or blob").into()),
            };
            match out {
                Some(path) => host_sim::output::write_atomic(&path, &bytes)?,
                None if format == "rust" => print!("{}", String::from_utf8_lossy(&bytes)),
                None => return Err("--format blob needs --out FILE".into()),
            }
            Ok(())
        })(),
        Command::FixedPoint { only, scalar, duration, random_ticks } => (|| {
            let scenarios: Vec<String> =
                if only.is_empty() { demo::DEMO_SCENARIOS.iter().map(|s| s.to_string()).collect() } else { only };
            let scalars = if scalar.is_empty() { vec!["i32f32".to_string(), "i16f16".to_string()] } else { scalar };
            let mut cases = Vec::new();
            for name in &scenarios {
                for ff in [FeedforwardName::Ff7, FeedforwardName::Ff8] {
                    for sc in &scalars {
                        eprintln!("fixed-point: {name} {ff:?} {sc}");
                        cases.push(host_sim::studies::fixed_point::case(name, ff, sc, duration, random_ticks)?);
                    }
                }
            }
            print!("{}", host_sim::studies::fixed_point::table(&cases));
            Ok(())
        })(),
        Command::PilStreams { out, duration } => (|| {
            for (case, ticks) in host_sim::studies::pil_streams::write_streams(&out, duration)? {
                println!("{case} {ticks}");
            }
            Ok(())
        })(),
        Command::Run { scenario, out, controller, firmware, link, compare, duration } => (|| {
            let mut s = Scenario::from_file(&scenario)?;
            if duration.is_some() {
                s.duration_s = duration;
            }
            let arm = s.load_arm(scenario.parent().unwrap_or(Path::new(".")))?;
            let site = match controller {
                Site::InProcess => ControllerSite::InProcess,
                Site::Qemu => ControllerSite::Qemu {
                    firmware: firmware.unwrap_or_else(QemuOptions::default_firmware),
                    link: match link {
                        LinkArg::Pipe => Link::Pipe,
                        LinkArg::Uart => Link::Uart,
                    },
                },
            };
            let pb = bar(1000, scenario.display().to_string());
            let started = std::time::Instant::now();
            // The first progress report comes after the first tick, i.e. after QEMU start-up.
            let mut first_tick = None;
            let run = s.run_on(&arm, &scenario, &site, |f| {
                first_tick.get_or_insert_with(std::time::Instant::now);
                pb.set_position((f * 1000.0) as u64)
            })?;
            let wall_s = started.elapsed().as_secs_f64();
            let loop_s = first_tick.map_or(wall_s, |t| t.elapsed().as_secs_f64());
            pb.finish_and_clear();
            host_sim::output::write_run(&run, &out)?;
            println!("{}", serde_json::to_string_pretty(&host_sim::output::summary_json(&run))?);
            let ticks = run.trace.len();
            let what = match &site {
                ControllerSite::InProcess => "in-process controller".to_string(),
                ControllerSite::Qemu { link, .. } => {
                    format!("firmware on QEMU mps2-an386 (Cortex-M4F), {link:?} link, lock-step")
                }
            };
            eprintln!(
                "{what}: {ticks} ticks in {wall_s:.2} s; loop {:.0} ticks/s (start-up {:.2} s)",
                ticks.saturating_sub(1) as f64 / loop_s,
                wall_s - loop_s
            );
            if compare && site != ControllerSite::InProcess {
                let reference = s.run(&arm, &scenario, |_| {})?;
                let c = run.compare(&reference);
                eprintln!(
                    "against the in-process run: {} rows, max |u difference| = {:e} N·m, max |link angle difference| = {:e} rad",
                    c.rows, c.max_torque_difference_nm, c.max_link_angle_difference_rad
                );
                if !c.identical() {
                    return Err(format!(
                        "traces differ (same length: {}, first differing row: {:?})",
                        c.same_length, c.first_difference_row
                    )
                    .into());
                }
                eprintln!("traces bit-identical");
            }
            Ok(())
        })(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("host-sim: {e}");
            ExitCode::FAILURE
        }
    }
}
