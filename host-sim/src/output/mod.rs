//! Run outputs: trace CSV ([`csv`]), summary JSON ([`json`]) and figures ([`plot`], the one
//! plot helper, also drawing the sweep's plots; each figure an SVG and a PNG, text in the
//! bundled [`font`]), each written to a temporary name and renamed into place, so an
//! interrupted run never leaves a half-written file that looks complete.
//!
//! An output directory is checked before the run ([`prepare_dir`]: created, probe-written, and
//! the files the command owns removed, its completion marker first), so a bad `--out` fails
//! in a second with its path, and a reused directory never mixes two runs: the
//! [`COMPLETE_MARKER`] is written last, and only a directory holding it is a finished run.

pub mod csv;
pub mod font;
pub mod json;
pub mod plot;

use crate::scenario::RunOutput;
use crate::trace::{Column, Group};
use std::io::Write;
use std::path::Path;

/// The marker a finished command writes last into its output directory.
pub const COMPLETE_MARKER: &str = "complete.json";

/// The files `host-sim run` writes ([`write_run`]), besides the marker.
pub const RUN_FILES: [&str; 13] = [
    "trace.csv",
    "summary.json",
    "link_angles.svg",
    "link_angles.png",
    "link_errors.svg",
    "link_errors.png",
    "torques.svg",
    "torques.png",
    "certificate.json",
    "certificate.svg",
    "certificate.png",
    "certificate_sdp.svg",
    "certificate_sdp.png",
];

/// `e` with `path` and what was being done in its message (the kind kept).
pub fn at_path(path: &Path, what: &str, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("{}: cannot {what}: {e}", path.display()))
}

/// Make `dir` ready for a command's outputs, before the command does any work: create it,
/// prove it writable (a probe file, created and removed), and remove the completion marker and
/// then the `owned` files a previous run of the command left (other files are kept). Every
/// error names the path.
pub fn prepare_dir(dir: &Path, owned: &[&str]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| at_path(dir, "create the output directory", e))?;
    if !dir.is_dir() {
        let e = std::io::Error::new(std::io::ErrorKind::NotADirectory, "not a directory");
        return Err(at_path(dir, "use it as the output directory", e));
    }
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    let probe = dir.join(format!(".host-sim-probe-{}-{nanos}", std::process::id()));
    std::fs::write(&probe, b"probe").map_err(|e| at_path(dir, "write in the output directory", e))?;
    std::fs::remove_file(&probe).map_err(|e| at_path(&probe, "remove", e))?;
    for name in std::iter::once(&COMPLETE_MARKER).chain(owned) {
        let path = dir.join(name);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(at_path(&path, "remove the old file", e)),
            _ => {}
        }
    }
    Ok(())
}

/// Write `dir`'s completion marker (last): `command`, and the files it wrote.
pub fn write_complete_marker(dir: &Path, command: &str, files: &[String]) -> std::io::Result<()> {
    let json = serde_json::json!({ "complete": true, "command": command, "files": files });
    let bytes = serde_json::to_vec_pretty(&json).map_err(io)?;
    write_atomic(&dir.join(COMPLETE_MARKER), &bytes)
}

/// Write `bytes` to `path` atomically (temporary file in the same directory, then rename).
/// Errors name the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!("{}.partial", path.extension().and_then(|e| e.to_str()).unwrap_or("out")));
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    };
    write().map_err(|e| at_path(&tmp, "write", e))?;
    std::fs::rename(&tmp, path).map_err(|e| at_path(path, "rename the finished file into place", e))
}

fn io(e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

/// Write `figure` as `dir/<stem>.svg` and `dir/<stem>.png` ([`write_atomic`] each).
pub fn write_figure(dir: &Path, stem: &str, figure: &plot::Figure) -> std::io::Result<()> {
    write_atomic(&dir.join(format!("{stem}.svg")), figure.svg.as_bytes())?;
    write_atomic(&dir.join(format!("{stem}.png")), &figure.png)
}

/// Write `trace.csv`, `summary.json`, the figures `link_angles`, `link_errors`, `torques` (and
/// with a certificate `certificate.json`, the paper certificate's `V_2(t)` figure `certificate`
/// and, when the SDP certified the run, its `V(t)` figure `certificate_sdp`; each figure an SVG
/// and a PNG) to `dir`, then the [`COMPLETE_MARKER`]. The marker and the [`RUN_FILES`] of an
/// earlier run are removed first ([`prepare_dir`]; a command calls it before running too).
pub fn write_run(run: &RunOutput, dir: &Path) -> std::io::Result<()> {
    prepare_dir(dir, &RUN_FILES)?;
    write_atomic(&dir.join("trace.csv"), &csv::trace_csv(&run.trace).map_err(io)?)?;
    let trace = &run.trace;
    let t: Vec<f64> = trace.column(Column::Time).collect();
    let col = |group: Group, j: usize| -> Vec<f64> { trace.column(Column::Joint(group, j)).collect() };
    let mut angles = Vec::new();
    let mut errors = Vec::new();
    let mut torques = Vec::new();
    for (j, name) in trace.joint_names().iter().enumerate() {
        let (desired, actual) = (col(Group::LinkAngleDesired, j), col(Group::LinkAngle, j));
        angles.push((format!("{name} reference"), desired.clone()));
        angles.push((name.clone(), actual.clone()));
        errors.push((name.clone(), actual.iter().zip(&desired).map(|(a, d)| 1e3 * (a - d)).collect()));
        torques.push((name.clone(), col(Group::Torque, j)));
    }
    let angle_unit = Group::LinkAngle.unit();
    let figures = [
        ("link_angles", "link angle vs reference", format!("link angle θ_l [{angle_unit}]"), angles),
        ("link_errors", "link tracking error", format!("link error θ_l − θ_ld [m{angle_unit}]"), errors),
        ("torques", "motor torque command", format!("motor torque u [{}]", Group::Torque.unit()), torques),
    ];
    for (stem, title, axis, series) in &figures {
        write_figure(dir, stem, &plot::time_series(title, axis, &t, series)?)?;
    }
    if let Some(c) = &run.certificate {
        // Every constant, every condition, every variant (without the per-tick rows).
        let json = serde_json::to_vec_pretty(c).map_err(io)?;
        write_atomic(&dir.join("certificate.json"), &json)?;
        if let Some(best) = c.best() {
            let rows = &best.check.rows;
            let t: Vec<f64> = rows.iter().map(|r| r.time_s).collect();
            let cert = &best.variant.certificate;
            let mut series = vec![("V_2(t)".to_string(), rows.iter().map(|r| r.v).collect())];
            if cert.certified {
                let t0 = t.first().copied().unwrap_or(0.0);
                series.push((
                    "envelope e^(−σ_2 t)(V_2(0) − ρ_2/σ_2) + ρ_2/σ_2".to_string(),
                    t.iter().map(|&s| cert.envelope(s - t0)).collect(),
                ));
            }
            let title = format!(
                "V_2 along the run ({}, {})",
                cert.coordinates,
                if cert.certified { "certified" } else { "not certified" }
            );
            write_figure(dir, "certificate", &plot::log_time_series(&title, "V_2 (8.19) [J]", &t, &series)?)?;
        }
        if let Some(sdp) = c.sdp.as_ref().and_then(|s| s.certificate.as_ref())
            && !run.sdp_lyapunov.is_empty()
        {
            let t: Vec<f64> = run.sdp_lyapunov.iter().map(|p| p.0).collect();
            let t0 = t[0];
            let series = [
                ("V(t)".to_string(), run.sdp_lyapunov.iter().map(|p| p.1).collect()),
                ("bound e^(−σt)(V(0) − V_∞) + V_∞".to_string(), t.iter().map(|&s| sdp.envelope(s - t0)).collect()),
            ];
            let title = format!(
                "SDP certificate: V along the run vs its bound (σ = {:.3} 1/s, V_∞ = {:.3e} J)",
                sdp.sigma_per_s, sdp.ultimate_v
            );
            write_figure(
                dir,
                "certificate_sdp",
                &plot::log_time_series(&title, "V (matrix-weighted 8.19) [J]", &t, &series)?,
            )?;
        }
    }
    let json = serde_json::to_vec_pretty(&json::summary_json(run)).map_err(io)?;
    write_atomic(&dir.join("summary.json"), &json)?;
    // The marker last: its presence says the run's outputs are complete.
    let written: Vec<String> = RUN_FILES.iter().filter(|f| dir.join(f).exists()).map(|f| f.to_string()).collect();
    write_complete_marker(dir, "run", &written)
}
