//! `cargo xtask <command>`: the workspace's automation.
//!
//! - `test`: everything CI runs, on a fresh clone — installs the cross targets, then format and
//!   lint checks, host tests (unit, integration, doc, benchmarks in test mode), release cross
//!   builds of the firmware-side crates for Cortex-M4F and Cortex-M0+, and the link-time check
//!   that `validate` and `step` keep no panic path (`boards/no-panic-check`).
//! - `bench`: the criterion benchmarks of `fw-core`'s step.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Cross targets every firmware-side crate must build for.
const TARGETS: &[&str] = &["thumbv7em-none-eabihf", "thumbv6m-none-eabi"];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."))
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    c
}

fn run(what: &str, mut cmd: Command) -> Result<(), String> {
    eprintln!("\n==> {what}");
    let status = cmd.status().map_err(|e| format!("{what}: cannot start: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("{what}: failed ({status})")) }
}

fn ensure_targets() -> Result<(), String> {
    let out = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .map_err(|e| format!("rustup is needed to install the cross targets {TARGETS:?}: {e}"))?;
    let installed = String::from_utf8_lossy(&out.stdout);
    let missing: Vec<&str> = TARGETS.iter().copied().filter(|t| !installed.lines().any(|l| l.trim() == *t)).collect();
    if missing.is_empty() {
        return Ok(());
    }
    let mut cmd = Command::new("rustup");
    cmd.args(["target", "add"]).args(&missing);
    run(&format!("rustup target add {}", missing.join(" ")), cmd)
}

fn test() -> Result<(), String> {
    ensure_targets()?;
    let mut c = cargo();
    c.args(["fmt", "--all", "--", "--check"]);
    run("format check", c)?;
    let mut c = cargo();
    c.args(["clippy", "--workspace", "--all-targets", "--", "-D", "warnings"]);
    run("clippy", c)?;
    let mut c = cargo();
    c.args(["test", "--workspace"]);
    run("host tests", c)?;
    let mut c = cargo();
    c.args(["test", "-p", "fw-core", "--benches"]);
    run("benchmarks in test mode", c)?;
    for target in TARGETS {
        let mut c = cargo();
        c.args(["build", "--release", "-p", "board-common", "--target", target]);
        run(&format!("fw-core step, release, {target}"), c)?;
    }
    for target in TARGETS {
        let mut c = cargo();
        c.args(["build", "--release", "--manifest-path", "boards/no-panic-check/Cargo.toml", "--target-dir", "target"]);
        c.args(["--target", target]);
        run(&format!("no panic path in validate/step (link check), {target}"), c)?;
    }
    let mut c = cargo();
    c.args(["build", "--release", "-p", "fw-core", "--features", "defmt", "--target", "thumbv7em-none-eabihf"]);
    run("fw-core with defmt, thumbv7em-none-eabihf", c)?;
    eprintln!("\nall checks passed");
    Ok(())
}

fn bench(extra: &[String]) -> Result<(), String> {
    let mut c = cargo();
    c.args(["bench", "-p", "fw-core", "--bench", "step", "--"]).args(extra);
    run("criterion: fw-core step", c)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("test") => test(),
        Some("bench") => bench(&args[1..]),
        _ => Err("usage: cargo xtask <test|bench [criterion args]>".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}
