//! `host-sim check`: what loading an arm did and what the controller and the certificate need
//! of it, as text.

use plant::arm::Arm;
use plant::load::{ArmSource, Loaded};
use std::fmt::Write as _;

/// Spring stiffness at zero deflection and its lower bound per joint, N·m/rad (`None` if the
/// model does not validate, which loading has already excluded).
fn springs(arm: &Arm) -> Option<Vec<(f64, f64)>> {
    fn of<const M: usize>(arm: &Arm) -> Option<Vec<(f64, f64)>> {
        let model = arm.arm_model_spec::<M>()?.validate().ok()?;
        Some(model.springs().iter().map(|s| (s.stiffness_at_zero_nm_per_rad(), s.min_stiffness_nm_per_rad())).collect())
    }
    plant::with_joint_count!(arm.joint_count(), None, of(arm))
}

/// The `check` report of `loaded`, read from `source`.
pub fn report(source: &ArmSource, loaded: &Loaded) -> String {
    let (arm, c) = (&loaded.arm, &loaded.report.chain);
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(w, "arm '{}' from {source}: valid", arm.name);
    let _ = writeln!(w, "chain: '{}' → '{}', {} revolute joints", c.base, c.tip, arm.joint_count());
    if !c.frames.is_empty() {
        let _ = writeln!(w, "frames without mass, ignored: {}", c.frames.join(", "));
    }
    for (link, joint) in &c.merged {
        match joint {
            Some(j) => {
                let _ = writeln!(w, "merged: link '{link}' into the body moved by '{j}'");
            }
            None => {
                let _ = writeln!(w, "fixed to the base: link '{link}'");
            }
        }
    }
    if c.locked.is_empty() {
        let _ = writeln!(w, "locked joints: none");
    }
    for (j, q) in &c.locked {
        let _ = writeln!(w, "locked: joint '{j}' at {q} (off the chain; its links merged)");
    }
    let _ = writeln!(w);
    let _ = writeln!(
        w,
        "| joint | gear | torque limit, N·m | × gear, N·m | URDF effort, N·m | link angle, rad | motor enc | link enc | k(0), N·m/rad | k_min, N·m/rad |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|---|---|");
    let k = springs(arm).unwrap_or_default();
    let enc = |e: Option<u32>| e.map_or("ideal".to_string(), |n| n.to_string());
    for (i, j) in arm.joints.iter().enumerate() {
        let d = &j.drive;
        let (k0, kmin) = k.get(i).copied().unwrap_or((f64::NAN, f64::NAN));
        let _ = writeln!(
            w,
            "| {} | {} | {} | {:.4} | {} | {} | {} | {} | {k0:.4e} | {kmin:.4e} |",
            j.name,
            d.gear_ratio,
            d.torque_limit_nm,
            d.torque_limit_nm * d.gear_ratio,
            j.limits.effort_nm.map_or("-".to_string(), |e| e.to_string()),
            j.limits.position_rad.map_or("unlimited".to_string(), |[lo, hi]| format!("[{lo:.4}, {hi:.4}]")),
            enc(d.motor_encoder_counts_per_rev),
            enc(d.link_encoder_counts_per_rev),
        );
    }
    let _ = writeln!(w);
    let _ = writeln!(w, "controller (fw-core):");
    let _ = writeln!(w, "- torque limits: torque_limit_nm of every joint (saturation, per joint)");
    let _ = writeln!(
        w,
        "- link-angle limits: the URDF's (or the drives file's tighter) range, as fw-core's symmetric limit max(|lower|, |upper|); \
         a scenario trajectory leaving the range is rejected before the run"
    );
    let no_link: Vec<&str> =
        arm.joints.iter().filter(|j| j.drive.link_encoder_counts_per_rev.is_none()).map(|j| j.name.as_str()).collect();
    if no_link.is_empty() {
        let _ = writeln!(w, "- FF8 (reads link-side sensors): link encoders given on every joint");
    } else {
        let _ = writeln!(
            w,
            "- FF8 (reads link-side sensors): no link_encoder_counts_per_rev for {} (simulated as ideal; the real drive needs one)",
            no_link.join(", ")
        );
    }
    let no_motor: Vec<&str> =
        arm.joints.iter().filter(|j| j.drive.motor_encoder_counts_per_rev.is_none()).map(|j| j.name.as_str()).collect();
    if !no_motor.is_empty() {
        let _ = writeln!(
            w,
            "- rigid/FF7/FF8: no motor_encoder_counts_per_rev for {} (simulated as ideal)",
            no_motor.join(", ")
        );
    }
    let _ = writeln!(w, "certificate (Section 8):");
    let _ = writeln!(w, "- spring: the stiffness bounds above (k_min > 0 on every joint)");
    let undamped: Vec<&str> =
        arm.joints.iter().filter(|j| j.drive.link_viscous_nm_s_per_rad == 0.0).map(|j| j.name.as_str()).collect();
    if !undamped.is_empty() {
        let _ = writeln!(
            w,
            "- link-side damping is 0 on {}: the certificate cannot use link damping there",
            undamped.join(", ")
        );
    }
    let _ = writeln!(w, "- gains, rate and trajectory come from the scenario: `host-sim run SCENARIO` computes it");
    for n in &loaded.report.notes {
        let _ = writeln!(w, "note: {n}");
    }
    s
}
