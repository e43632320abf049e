//! `summary.json`: per-joint figures, the certificate's headline numbers and the first fault;
//! for a run with `[faults]`, what was injected and when the controller flagged it.

use crate::scenario::RunOutput;
use plant::faults::{InjectedKind, InjectionSummary};

/// The `faults` object: the seed, every injected event, the actuator's clamped ticks, the
/// controller's first fault (code, name, joint name, tick) and the ticks until it was flagged.
fn faults_json(injected: &InjectionSummary, run: &RunOutput) -> serde_json::Value {
    let names = run.trace.joint_names();
    let name = |j: usize| names.get(j).cloned();
    let period = injected.sample_period_s;
    let events: Vec<serde_json::Value> = injected
        .events
        .iter()
        .map(|e| {
            let signal = match e.kind {
                InjectedKind::Sensor { signal, .. } => signal.map_or("all", |s| s.name()),
                InjectedKind::Plant(_) => "plant",
            };
            serde_json::json!({
                "tick": e.tick,
                "time_s": e.tick as f64 * period,
                "joint": name(e.joint),
                "joint_index": e.joint,
                "kind": e.kind.name(),
                "signal": signal,
                "end_tick": e.end_tick,
                "size": e.size,
            })
        })
        .collect();
    let controller_fault = run.summary.first_fault.zip(injected.first_fault_tick).map(|((t, code, joint), tick)| {
        let fault = fw_core::FaultCode::from_code(code);
        serde_json::json!({
            "code": code,
            "name": fault.map(|f| format!("{f:?}")),
            "description": fault.map(|f| f.describe()),
            "joint": fault.filter(|f| !f.is_arm_wide()).and_then(|_| name(usize::from(joint))),
            "joint_index": joint,
            "tick": tick,
            "time_s": t,
        })
    });
    let clamped: serde_json::Map<String, serde_json::Value> =
        names.iter().zip(&injected.clamped_ticks).map(|(n, c)| (n.clone(), serde_json::json!(c))).collect();
    serde_json::json!({
        "seed": injected.seed,
        "events": events,
        "actuator_clamped_ticks": clamped,
        "controller_fault": controller_fault,
        "ticks_until_flagged": injected.ticks_until_flagged(),
    })
}

/// The summary as JSON.
pub fn summary_json(run: &RunOutput) -> serde_json::Value {
    let s = &run.summary;
    let per_joint: Vec<serde_json::Value> = run
        .trace
        .joint_names()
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
                    // Sampled configuration suprema: an estimate, not a proof.
                    "verdict": if cert.certified { certificate::report::PAPER_CERTIFIED } else { "no" },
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
        let names = run.trace.joint_names();
        let sdp = c.sdp.as_ref().map(|outcome| match (&outcome.certificate, &outcome.check) {
            (Some(cert), Some(check)) => serde_json::json!({
                "certified": true,
                "sigma_per_s": cert.sigma_per_s,
                "ultimate_link_error_bound_rad": cert.ultimate_link_error_bound_rad,
                "link_error_bound_rad": cert.link_error_bound_rad,
                "measured_ultimate_link_error_rad": check.measured_ultimate_link_error_rad,
                "conservatism_ratio": check.conservatism_ratio,
                "hypotheses_hold": check.hypotheses_hold,
                "joints": names.iter().enumerate().map(|(i, name)| serde_json::json!({
                    "joint": name,
                    "ultimate_error_bound_rad": cert.ultimate_joint_error_bound_rad[i],
                    "error_bound_rad": cert.joint_error_bound_rad[i],
                    "measured_ultimate_error_rad": check.measured_ultimate_joint_error_rad[i],
                    "conservatism_ratio": check.joint_conservatism_ratio[i],
                })).collect::<Vec<_>>(),
            }),
            _ => serde_json::json!({ "certified": false, "note": outcome.note }),
        });
        serde_json::json!({
            "feedforward": c.feedforward.label(),
            "sdp": sdp,
            "trajectory_bounds": c.knowledge,
            "basis": c.knowledge.label(),
            "sample_period_s": c.sample_period_s,
            "variants": variants,
        })
    });
    let mut out = serde_json::json!({
        "arm": run.arm,
        "joints": per_joint,
        "certificate": certificate,
        "certificate_note": run.certificate_note,
        "first_fault": s.first_fault.map(|(t, code, joint)| serde_json::json!({
            "time_s": t,
            "code": code,
            "joint": joint,
            "joint_name": run.trace.joint_names().get(usize::from(joint)),
            "description": run.fault_text(),
        })),
    });
    // Only a run with `[faults]` has the key: other summaries are what they were.
    if let (Some(injected), Some(map)) = (&s.injected_faults, out.as_object_mut()) {
        map.insert("faults".into(), faults_json(injected, run));
    }
    out
}
