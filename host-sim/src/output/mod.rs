//! Run outputs: trace CSV ([`csv`]), summary JSON ([`json`]) and SVG plots ([`plot`], the one
//! plot helper, also drawing the sweep's plots), each written to a temporary name and renamed
//! into place, so an interrupted run never leaves a half-written file that looks complete.

pub mod csv;
pub mod json;
pub mod plot;

use crate::scenario::RunOutput;
use crate::trace::{Column, Group};
use std::io::Write;
use std::path::Path;

/// Write `bytes` to `path` atomically (temporary file in the same directory, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!("{}.partial", path.extension().and_then(|e| e.to_str()).unwrap_or("out")));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

fn io(e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

/// Write `trace.csv`, `summary.json`, `link_angles.svg`, `link_errors.svg`, `torques.svg` (and
/// with a certificate `certificate.json`, `certificate.svg`) to `dir`.
pub fn write_run(run: &RunOutput, dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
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
    let svg = |title: &str, unit: &str, series: &[(String, Vec<f64>)]| plot::time_series_svg(title, unit, &t, series);
    let angle_unit = Group::LinkAngle.unit();
    write_atomic(&dir.join("link_angles.svg"), svg("link angle vs reference", angle_unit, &angles)?.as_bytes())?;
    write_atomic(
        &dir.join("link_errors.svg"),
        svg("link tracking error", &format!("m{angle_unit}"), &errors)?.as_bytes(),
    )?;
    write_atomic(&dir.join("torques.svg"), svg("motor torque command", Group::Torque.unit(), &torques)?.as_bytes())?;
    if let Some(c) = &run.certificate {
        // Every constant, every condition, every variant (without the per-tick rows).
        let json = serde_json::to_vec_pretty(c).map_err(io)?;
        write_atomic(&dir.join("certificate.json"), &json)?;
        if let Some(best) = c.best() {
            let rows = &best.check.rows;
            let t: Vec<f64> = rows.iter().map(|r| r.time_s).collect();
            let cert = &best.variant.certificate;
            let mut series = vec![("log10 V_2(t)".to_string(), rows.iter().map(|r| r.v.max(1e-300).log10()).collect())];
            if cert.certified {
                let t0 = t.first().copied().unwrap_or(0.0);
                series.push((
                    "log10 envelope".to_string(),
                    t.iter().map(|&s| cert.envelope(s - t0).max(1e-300).log10()).collect(),
                ));
            }
            let title = format!(
                "V_2 along the run ({}, {})",
                cert.coordinates,
                if cert.certified { "certified" } else { "not certified" }
            );
            write_atomic(
                &dir.join("certificate.svg"),
                plot::time_series_svg(&title, "log10 V", &t, &series)?.as_bytes(),
            )?;
        }
    }
    // The summary last: its presence says the run's outputs are complete.
    let json = serde_json::to_vec_pretty(&json::summary_json(run)).map_err(io)?;
    write_atomic(&dir.join("summary.json"), &json)
}
