//! A `drives.toml` template for a URDF's chain: every joint, every field, units in the names,
//! catalogue-like defaults and a comment saying what to measure. Two numbers per joint are left
//! at 0 for the user (the gear ratio and the motor torque limit, both on a datasheet); the
//! template does not load until they are filled, and loads once they are.

use crate::load_error::LoadError;
use crate::urdf::{ChainSelection, chain};
use std::fmt::Write as _;
use std::path::Path;

/// The template for the chain `sel` picks in the URDF `text` (from `file`).
pub fn drives_template(text: &str, file: &Path, sel: &ChainSelection) -> Result<String, LoadError> {
    let c = chain(text, file, sel)?;
    let mut s = String::new();
    let w = &mut s;
    let (robot, path) = (comment(&c.robot), comment(&file.display().to_string()));
    let _ = writeln!(w, "# drives.toml for '{robot}' ({path}), written by `host-sim drives-template`.");
    let _ = writeln!(w, "# Units are in the field names. FILL IN the two fields per joint marked so (0 until then:");
    let _ = writeln!(w, "# the file does not load). The other numbers are catalogue-like guesses: replace them with");
    let _ = writeln!(w, "# measured or datasheet values as each comment says.");
    let _ = writeln!(w, "# \"preceding-link\": each motor's stator is fixed to the link before its joint (the usual");
    let _ = writeln!(w, "# arm); \"inertial\": the rotor's spin is referred to the world (Spong's simplification).");
    let _ = writeln!(w, "mounting = \"preceding-link\"");
    let _ = writeln!(w, "# Gravity in the base link's frame, m/s².");
    let _ = writeln!(w, "gravity_m_per_s2 = [0.0, 0.0, -9.81]");
    let _ = writeln!(w);
    let _ = writeln!(w, "[chain]");
    let _ = writeln!(w, "base = {}", string(&c.base));
    let _ = writeln!(w, "tip = {}", string(&c.tip));
    if !c.frames.is_empty() {
        let _ = writeln!(w, "# Frames without mass, ignored: {}.", comment(&c.frames.join(", ")));
    }
    if !c.locked.is_empty() {
        let _ = writeln!(w, "# Joints off the chain, locked (rad, or m for prismatic joints); their links are merged");
        let _ = writeln!(w, "# into the chain body they hang from.");
        let _ = writeln!(w, "[chain.locked]");
        for (name, q) in &c.locked {
            let _ = writeln!(w, "{} = {q:?}", key(name));
        }
    }
    for j in &c.joints {
        let effort = j.limits.effort_nm;
        // A strain-wave gear whose rated torque is the URDF effort has a stiffness of the order
        // of 400 N·m/rad per N·m of rating (CSF-17 … CSF-32 catalogue K3).
        let k = effort.map_or(10_000.0, |e| (400.0 * e).max(1_000.0));
        let _ = writeln!(w);
        let _ = writeln!(w, "[joints.{}]", key(&j.name));
        let _ = writeln!(w, "# FILL IN: motor revolutions per link revolution (gearbox datasheet).");
        let _ = writeln!(w, "gear_ratio = 0.0");
        let _ = writeln!(w, "# FILL IN: the motor torque the drive may command, N·m (motor/drive datasheet).");
        match effort {
            Some(e) => {
                let _ =
                    writeln!(w, "# The URDF rates this joint for {e} N·m: keep torque_limit_nm × gear_ratio <= {e}.");
            }
            None => {
                let _ = writeln!(w, "# The URDF gives no effort limit for this joint.");
            }
        }
        let _ = writeln!(w, "torque_limit_nm = 0.0");
        let _ =
            writeln!(w, "# Rotor inertia about its spin axis, kg·m² (motor datasheet; include the gear's input side).");
        let _ = writeln!(w, "rotor_axial_inertia_kg_m2 = 5e-05");
        let _ =
            writeln!(w, "# Rotor inertia across its spin axis, kg·m² (CAD; about half the axial value for a disc).");
        let _ = writeln!(w, "rotor_transverse_inertia_kg_m2 = 2.5e-05");
        let _ = writeln!(w, "# Rotor mass, kg (it rides on the link before the joint).");
        let _ = writeln!(w, "rotor_mass_kg = 0.5");
        let _ = writeln!(w, "# Link-side viscous friction, N·m·s/rad (measure: torque vs speed at constant speeds).");
        let _ = writeln!(w, "link_viscous_nm_s_per_rad = 0.5");
        let _ = writeln!(w, "# Link-side Coulomb friction, N·m (measure: torque to start moving, both directions).");
        let _ = writeln!(w, "link_coulomb_nm = 0.0");
        let _ = writeln!(w, "# Motor-side viscous friction, N·m·s/rad (measure with the gear output free).");
        let _ = writeln!(w, "motor_viscous_nm_s_per_rad = 1e-05");
        let _ = writeln!(w, "# Motor-side Coulomb friction, N·m.");
        let _ = writeln!(w, "motor_coulomb_nm = 0.0");
        let _ =
            writeln!(w, "# Encoder counts per revolution (motor side, link side); delete a line for an ideal sensor.");
        let _ = writeln!(w, "# FF8 reads the link-side encoder of every joint.");
        let _ = writeln!(w, "motor_encoder_counts_per_rev = 16384");
        let _ = writeln!(w, "link_encoder_counts_per_rev = 524288");
        match j.limits.position_rad {
            Some([lo, hi]) => {
                let _ = writeln!(w, "# Link angle range, rad: the URDF's [{lo}, {hi}]; may only be tightened.");
                let _ = writeln!(w, "link_angle_limits_rad = [{lo:?}, {hi:?}]");
            }
            None => {
                let _ = writeln!(w, "# Link angle range, rad: the URDF gives none (continuous joint).");
                let _ = writeln!(w, "# link_angle_limits_rad = [-3.14, 3.14]");
            }
        }
        let _ = writeln!(w, "# Link-side spring, N·m/rad (measure: locked output, torque vs deflection; or the gear's");
        let _ = writeln!(w, "# catalogue K1/K2/K3 with type = \"harmonic-drive\" and its T1/T2 breakpoints).");
        let _ = writeln!(w, "spring = {{ type = \"linear\", stiffness_link_side_nm_per_rad = {k:?} }}");
    }
    Ok(s)
}

/// `s` as a TOML basic string: quotes, backslashes and control characters escaped (URDF names
/// are XML attributes and may hold any of them).
fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// `s` as a TOML key: bare where TOML allows it (`A-Za-z0-9_-`), else quoted.
fn key(s: &str) -> String {
    let bare = !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare { s.to_string() } else { string(s) }
}

/// `s` for a `#` comment: control characters (a newline would end the comment) escaped.
fn comment(s: &str) -> String {
    s.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::load::{ChainOverride, SHIPPED_ARMS_DIR, load_texts};

    #[test]
    fn the_template_loads_once_the_two_marked_numbers_per_joint_are_filled() {
        let file = Path::new(SHIPPED_ARMS_DIR).join("ur5/arm.urdf");
        let text = std::fs::read_to_string(&file).unwrap();
        let sel = ChainSelection { tip: Some("wrist_3_link".into()), ..Default::default() };
        let t = drives_template(&text, &file, &sel).unwrap();
        let drives = Path::new("drives.toml");
        // As written it does not load, and the error says which field to fill.
        let e = load_texts(&text, &file, &t, drives, &ChainOverride::default()).unwrap_err();
        assert!(e.message.contains("joints.shoulder_pan_joint.gear_ratio"), "{e}");
        for name in [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
        ] {
            assert!(t.contains(&format!("[joints.{name}]")), "{name}");
        }
        assert_eq!(t.matches("FILL IN:").count(), 2 * 6);
        let filled = t
            .replace("gear_ratio = 0.0", "gear_ratio = 101.0")
            .replace("torque_limit_nm = 0.0", "torque_limit_nm = 0.25");
        let loaded = load_texts(&text, &file, &filled, drives, &ChainOverride::default()).unwrap();
        assert_eq!(loaded.arm.joint_count(), 6);
        assert_eq!(loaded.arm.joints[2].limits.position_rad, Some([-std::f64::consts::PI, std::f64::consts::PI]));
        // Its links are the shipped ur5's, which loads from the same URDF.
        let shipped = crate::load::load_named("ur5").unwrap();
        for (a, b) in loaded.arm.joints.iter().zip(&shipped.joints) {
            assert_eq!(
                (a.origin_xyz_m, a.origin_rpy_rad, a.axis, a.link),
                (b.origin_xyz_m, b.origin_rpy_rad, b.axis, b.link)
            );
        }
    }
}
