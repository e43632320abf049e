//! `host-sim run`.

use crate::progress::bar;
use host_sim::controllers::qemu::{Link, QemuOptions};
use host_sim::output::{RUN_FILES, json::summary_json, prepare_dir, write_run};
use host_sim::scenario::{ControllerSite, Scenario};
use std::path::{Path, PathBuf};

/// Where the controller runs.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Site {
    InProcess,
    Qemu,
}

#[derive(clap::Args)]
pub(crate) struct Args {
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
    #[arg(long, value_enum, default_value_t = Link::Pipe)]
    link: Link,
    /// With `--controller qemu`: also run the controller in process and fail unless the two
    /// traces are bit-identical.
    #[arg(long)]
    compare: bool,
    /// Simulated time, s (default: the scenario's).
    #[arg(long)]
    duration: Option<f64>,
}

pub(crate) fn run(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let file = &args.scenario;
    let mut s = Scenario::from_file(file)?;
    if args.duration.is_some() {
        s.duration_s = args.duration;
    }
    let base_dir = file.parent().unwrap_or(Path::new("."));
    eprintln!("arm: {}", s.arm_source(base_dir));
    let arm = s.load_arm(base_dir)?;
    // Before any work: a bad scenario or a bad --out fails now, with its path; then the old
    // run's files go.
    s.validate(&arm).map_err(|e| e.in_file(file))?;
    prepare_dir(&args.out, &RUN_FILES)?;
    let site = match args.controller {
        Site::InProcess => ControllerSite::InProcess,
        Site::Qemu => ControllerSite::Qemu {
            firmware: args.firmware.unwrap_or_else(QemuOptions::default_firmware),
            link: args.link,
        },
    };
    let pb = bar(1000, file.display().to_string());
    let started = std::time::Instant::now();
    // The first progress report comes after the first tick, i.e. after QEMU start-up.
    let mut first_tick = None;
    let run = s
        .run_on(&arm, &site, |f| {
            first_tick.get_or_insert_with(std::time::Instant::now);
            pb.set_position((f * 1000.0) as u64)
        })
        .map_err(|e| e.in_file(file))?;
    let wall_s = started.elapsed().as_secs_f64();
    let loop_s = first_tick.map_or(wall_s, |t| t.elapsed().as_secs_f64());
    pb.finish_and_clear();
    write_run(&run, &args.out)?;
    println!("{}", serde_json::to_string_pretty(&summary_json(&run))?);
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
    if args.compare && site != ControllerSite::InProcess {
        let reference = s.run(&arm, |_| {}).map_err(|e| e.in_file(file))?;
        let c = run.trace.compare(&reference.trace);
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
    match run.fault_text() {
        Some(fault) => Err(Box::new(crate::Faulted(fault))),
        None => Ok(()),
    }
}
