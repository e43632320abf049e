//! Run outputs: trace CSV, summary JSON and SVG plots, each written to a temporary name and
//! renamed into place, so an interrupted run never leaves a half-written file that looks complete.

use crate::scenario::RunOutput;
use plotters::prelude::*;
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

/// The summary as JSON.
pub fn summary_json(run: &RunOutput) -> serde_json::Value {
    let s = &run.summary;
    let per_joint: Vec<serde_json::Value> = run
        .joint_names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            serde_json::json!({
                "joint": name,
                "max_link_error_rad": s.max_link_error_rad[i],
                "rms_link_error_rad": s.rms_link_error_rad[i],
                "final_link_error_rad": s.final_link_error_rad[i],
                "max_torque_nm": s.max_torque_nm[i],
                "saturation_time_s": s.saturation_time_s[i],
            })
        })
        .collect();
    let certificate = run.certificate.as_ref().map(|c| {
        let variants: Vec<serde_json::Value> = c
            .variants
            .iter()
            .map(|v| {
                let cert = &v.variant.certificate;
                serde_json::json!({
                    "coordinates": cert.coordinates,
                    "certified": cert.certified,
                    "worst_condition": cert.worst_condition().map(|w| serde_json::json!({
                        "name": w.name, "lhs": w.lhs, "rhs": w.rhs,
                    })),
                    "sigma_2_per_s": cert.sigma_2,
                    "rho_2": cert.rho_2,
                    "ultimate_link_error_bound_rad": cert.ultimate_link_error_bound_rad,
                    "measured_ultimate_link_error_rad": v.check.measured_ultimate_link_error_rad,
                    "conservatism_ratio": v.check.conservatism_ratio,
                    "hypotheses_hold": v.check.hypotheses_hold,
                    "min_envelope_margin": v.check.min_envelope_margin,
                    "a_posteriori_link_error_bound_rad": v.check.a_posteriori_link_error_bound_rad,
                })
            })
            .collect();
        serde_json::json!({
            "feedforward": c.feedforward.label(),
            "trajectory_bounds": c.knowledge,
            "variants": variants,
        })
    });
    serde_json::json!({
        "arm": run.arm,
        "joints": per_joint,
        "certificate": certificate,
        "certificate_note": run.certificate_note,
        "first_fault": s.first_fault.map(|(t, code, joint)| serde_json::json!({"time_s": t, "code": code, "joint": joint})),
    })
}

fn io(e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

/// Write `trace.csv`, `summary.json`, `link_angles.svg`, `link_errors.svg`, `torques.svg` to `dir`.
pub fn write_run(run: &RunOutput, dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&run.columns).map_err(io)?;
    for row in &run.trace {
        w.write_record(row.iter().map(|v| format!("{v:.9e}"))).map_err(io)?;
    }
    let bytes = w.into_inner().map_err(io)?;
    write_atomic(&dir.join("trace.csv"), &bytes)?;
    let m = run.joint_names.len();
    let t: Vec<f64> = run.trace.iter().map(|r| r[0]).collect();
    let col = |group: usize, j: usize| -> Vec<f64> { run.trace.iter().map(|r| r[1 + group * m + j]).collect() };
    let mut angles = Vec::new();
    let mut errors = Vec::new();
    let mut torques = Vec::new();
    for (j, name) in run.joint_names.iter().enumerate() {
        let (desired, actual) = (col(0, j), col(1, j));
        angles.push((format!("{name} reference"), desired.clone()));
        angles.push((name.clone(), actual.clone()));
        errors.push((name.clone(), actual.iter().zip(&desired).map(|(a, d)| 1e3 * (a - d)).collect()));
        torques.push((name.clone(), col(4, j)));
    }
    plot(&dir.join("link_angles.svg"), "link angle vs reference", "rad", &t, &angles)?;
    plot(&dir.join("link_errors.svg"), "link tracking error", "mrad", &t, &errors)?;
    plot(&dir.join("torques.svg"), "motor torque command", "N·m", &t, &torques)?;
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
            plot(&dir.join("certificate.svg"), &title, "log10 V", &t, &series)?;
        }
    }
    // The summary last: its presence says the run's outputs are complete.
    let json = serde_json::to_vec_pretty(&summary_json(run)).map_err(io)?;
    write_atomic(&dir.join("summary.json"), &json)
}

fn plot(path: &Path, title: &str, unit: &str, t: &[f64], series: &[(String, Vec<f64>)]) -> std::io::Result<()> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(io)?;
        let t_end = t.last().copied().unwrap_or(1.0).max(1e-9);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, s) in series {
            for &v in s {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        if !(lo.is_finite() && hi.is_finite()) || hi - lo < 1e-12 {
            lo -= 1.0;
            hi += 1.0;
        }
        let pad = 0.05 * (hi - lo);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
            .map_err(io)?;
        chart.configure_mesh().x_desc("t [s]").y_desc(unit).draw().map_err(io)?;
        for (k, (name, s)) in series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            // Decimate to at most ~4000 points per series: plenty for a 960 px plot.
            let stride = (s.len() / 4000).max(1);
            chart
                .draw_series(LineSeries::new(t.iter().zip(s).step_by(stride).map(|(a, b)| (*a, *b)), color))
                .map_err(io)?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
        }
        chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.8)).draw().map_err(io)?;
        root.present().map_err(io)?;
    }
    write_atomic(path, svg.as_bytes())
}
