//! Loading an arm as robotics users write it: a URDF of the links and a drives file (TOML)
//! keyed by URDF joint name.
//!
//! The URDF must describe a serial chain of revolute (or continuous) joints; fixed joints are
//! merged into their parent link (their inertia is combined, later joint origins re-expressed).
//! Errors name the file, the field and, where the parser knows it, the line.

use crate::arm::{Arm, Drive, Inertial, Joint, RotorMounting};
use fw_core::gravity::rpy_to_rotation;
use fw_core::{ConfigError, SpringSpec};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A file that could not be turned into an arm.
#[derive(Debug)]
pub struct LoadError {
    /// The offending file.
    pub file: PathBuf,
    /// What was wrong (with field and line where known).
    pub message: String,
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.message)
    }
}
impl std::error::Error for LoadError {}

fn err(file: &Path, message: impl Into<String>) -> LoadError {
    LoadError { file: file.to_path_buf(), message: message.into() }
}

/// The drives file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DrivesFile {
    /// "preceding-link" (default) or "inertial".
    #[serde(default)]
    mounting: RotorMounting,
    /// Gravity in the base frame, m/s² (default `[0, 0, -9.81]`).
    #[serde(default = "default_gravity")]
    gravity_m_per_s2: [f64; 3],
    joints: BTreeMap<String, DriveEntry>,
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct DriveEntry {
    gear_ratio: f64,
    rotor_axial_inertia_kg_m2: f64,
    #[serde(default)]
    rotor_transverse_inertia_kg_m2: f64,
    #[serde(default)]
    rotor_mass_kg: f64,
    spring: SpringSpec,
    #[serde(default)]
    link_viscous_nm_s_per_rad: f64,
    #[serde(default)]
    link_coulomb_nm: f64,
    #[serde(default)]
    motor_viscous_nm_s_per_rad: f64,
    #[serde(default)]
    motor_coulomb_nm: f64,
    torque_limit_nm: f64,
    motor_encoder_counts_per_rev: Option<u32>,
    link_encoder_counts_per_rev: Option<u32>,
}

type Mat3 = [[f64; 3]; 3];

fn matmul(a: &Mat3, b: &Mat3) -> Mat3 {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}
fn transpose(a: &Mat3) -> Mat3 {
    core::array::from_fn(|i| core::array::from_fn(|j| a[j][i]))
}
fn matvec(a: &Mat3, v: &[f64; 3]) -> [f64; 3] {
    core::array::from_fn(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

/// Inverse of [`rpy_to_rotation`] (`R = R_z(y) R_y(p) R_x(r)`).
pub fn rotation_to_rpy(r: &Mat3) -> [f64; 3] {
    let pitch = (-r[2][0]).clamp(-1.0, 1.0).asin();
    if r[2][0].abs() < 1.0 - 1e-12 {
        [r[2][1].atan2(r[2][2]), pitch, r[1][0].atan2(r[0][0])]
    } else {
        // Gimbal lock: put everything in roll.
        [(-r[1][2]).atan2(r[1][1]), pitch, 0.0]
    }
}

/// Mass properties of a URDF link in its own frame.
fn link_inertial(link: &urdf_rs::Link) -> Inertial {
    let i = &link.inertial;
    let r = rpy_to_rotation(*i.origin.rpy);
    let t = &i.inertia;
    let local = [[t.ixx, t.ixy, t.ixz], [t.ixy, t.iyy, t.iyz], [t.ixz, t.iyz, t.izz]];
    Inertial {
        mass_kg: i.mass.value,
        com_m: *i.origin.xyz,
        inertia_com_kg_m2: matmul(&matmul(&r, &local), &transpose(&r)),
    }
}

/// Combine `b` (given in a frame at `(rotation, offset)` of `a`'s frame) into `a`.
fn merge(a: &Inertial, b: &Inertial, rotation: &Mat3, offset: &[f64; 3]) -> Inertial {
    let m = a.mass_kg + b.mass_kg;
    if m <= 0.0 {
        return *a;
    }
    let b_com = {
        let c = matvec(rotation, &b.com_m);
        [c[0] + offset[0], c[1] + offset[1], c[2] + offset[2]]
    };
    let com: [f64; 3] = core::array::from_fn(|k| (a.mass_kg * a.com_m[k] + b.mass_kg * b_com[k]) / m);
    let b_rot = matmul(&matmul(rotation, &b.inertia_com_kg_m2), &transpose(rotation));
    // Parallel axis: I_about_com = I_c + m (|d|² 1 − d dᵀ).
    let shift = |mass: f64, d: [f64; 3]| -> Mat3 {
        let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        core::array::from_fn(|i| core::array::from_fn(|j| mass * (if i == j { d2 } else { 0.0 } - d[i] * d[j])))
    };
    let da: [f64; 3] = core::array::from_fn(|k| a.com_m[k] - com[k]);
    let db: [f64; 3] = core::array::from_fn(|k| b_com[k] - com[k]);
    let (sa, sb) = (shift(a.mass_kg, da), shift(b.mass_kg, db));
    Inertial {
        mass_kg: m,
        com_m: com,
        inertia_com_kg_m2: core::array::from_fn(|i| {
            core::array::from_fn(|j| a.inertia_com_kg_m2[i][j] + sa[i][j] + b_rot[i][j] + sb[i][j])
        }),
    }
}

/// A movable joint of the URDF chain: name, origin xyz, origin rpy, unit axis, child link.
type ChainJoint = (String, [f64; 3], [f64; 3], [f64; 3], Inertial);

/// Parse a URDF into the chain of revolute joints.
fn chain(robot: &urdf_rs::Robot, file: &Path) -> Result<Vec<ChainJoint>, LoadError> {
    use urdf_rs::JointType;
    let children: std::collections::HashSet<&str> = robot.joints.iter().map(|j| j.child.link.as_str()).collect();
    let roots: Vec<&urdf_rs::Link> = robot.links.iter().filter(|l| !children.contains(l.name.as_str())).collect();
    let root = match roots.as_slice() {
        [one] => one.name.clone(),
        [] => return Err(err(file, "no root link (every link is some joint's child)")),
        many => {
            return Err(err(
                file,
                format!("several root links: {:?}", many.iter().map(|l| &l.name).collect::<Vec<_>>()),
            ));
        }
    };
    let link_by_name: BTreeMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut out: Vec<ChainJoint> = Vec::new();
    let mut current = root;
    // Pose of the current URDF link's frame in the frame of the last movable joint (fixed-joint
    // merging); identity until a fixed joint is met.
    let mut pending_rot: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut pending_off = [0.0; 3];
    loop {
        let next: Vec<&urdf_rs::Joint> = robot.joints.iter().filter(|j| j.parent.link == current).collect();
        let joint = match next.as_slice() {
            [] => break,
            [one] => *one,
            many => {
                return Err(err(
                    file,
                    format!(
                        "link '{current}' has {} child joints ({:?}): only serial chains are supported",
                        many.len(),
                        many.iter().map(|j| &j.name).collect::<Vec<_>>()
                    ),
                ));
            }
        };
        let child = link_by_name.get(joint.child.link.as_str()).ok_or_else(|| {
            err(file, format!("joint '{}' names a missing child link '{}'", joint.name, joint.child.link))
        })?;
        let r_joint = rpy_to_rotation(*joint.origin.rpy);
        // Joint origin expressed in the last movable frame.
        let rot = matmul(&pending_rot, &r_joint);
        let off = {
            let o = matvec(&pending_rot, &joint.origin.xyz);
            [o[0] + pending_off[0], o[1] + pending_off[1], o[2] + pending_off[2]]
        };
        match &joint.joint_type {
            JointType::Revolute | JointType::Continuous => {
                let a = *joint.axis.xyz;
                let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                if norm < 1e-9 {
                    return Err(err(file, format!("joint '{}': axis has zero length", joint.name)));
                }
                out.push((joint.name.clone(), off, rotation_to_rpy(&rot), a.map(|v| v / norm), link_inertial(child)));
                pending_rot = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
                pending_off = [0.0; 3];
            }
            JointType::Fixed => {
                if let Some(last) = out.last_mut() {
                    last.4 = merge(&last.4, &link_inertial(child), &rot, &off);
                }
                pending_rot = rot;
                pending_off = off;
            }
            other => {
                return Err(err(
                    file,
                    format!(
                        "joint '{}' is {other:?}: only revolute, continuous and fixed joints are supported",
                        joint.name
                    ),
                ));
            }
        }
        current = joint.child.link.clone();
    }
    if out.is_empty() {
        return Err(err(file, "no revolute joints"));
    }
    Ok(out)
}

/// Load an arm from its URDF and drives file.
pub fn load_arm(urdf_path: &Path, drives_path: &Path) -> Result<Arm, LoadError> {
    let urdf_text = std::fs::read_to_string(urdf_path).map_err(|e| err(urdf_path, e.to_string()))?;
    let robot = urdf_rs::read_from_string(&urdf_text).map_err(|e| err(urdf_path, e.to_string()))?;
    let links = chain(&robot, urdf_path)?;
    let drives_text = std::fs::read_to_string(drives_path).map_err(|e| err(drives_path, e.to_string()))?;
    let drives: DrivesFile = toml::from_str(&drives_text).map_err(|e| err(drives_path, e.to_string()))?;
    for name in drives.joints.keys() {
        if !links.iter().any(|l| &l.0 == name) {
            return Err(err(
                drives_path,
                format!("[joints.{name}] names no revolute joint of {}", urdf_path.display()),
            ));
        }
    }
    let mut joints = Vec::with_capacity(links.len());
    for (name, xyz, rpy, axis, link) in links {
        let d = drives
            .joints
            .get(&name)
            .ok_or_else(|| err(drives_path, format!("no [joints.{name}] for URDF joint '{name}'")))?;
        let drive = Drive {
            gear_ratio: d.gear_ratio,
            rotor_axial_inertia_kg_m2: d.rotor_axial_inertia_kg_m2,
            rotor_transverse_inertia_kg_m2: d.rotor_transverse_inertia_kg_m2,
            rotor_mass_kg: d.rotor_mass_kg,
            spring: d.spring,
            link_viscous_nm_s_per_rad: d.link_viscous_nm_s_per_rad,
            link_coulomb_nm: d.link_coulomb_nm,
            motor_viscous_nm_s_per_rad: d.motor_viscous_nm_s_per_rad,
            motor_coulomb_nm: d.motor_coulomb_nm,
            torque_limit_nm: d.torque_limit_nm,
            motor_encoder_counts_per_rev: d.motor_encoder_counts_per_rev,
            link_encoder_counts_per_rev: d.link_encoder_counts_per_rev,
        };
        check_drive(&name, &drive, drives_path)?;
        joints.push(Joint { name, origin_xyz_m: xyz, origin_rpy_rad: rpy, axis, link, drive });
    }
    let arm =
        Arm { name: robot.name.clone(), gravity_m_per_s2: drives.gravity_m_per_s2, mounting: drives.mounting, joints };
    check_model(&arm, drives_path)?;
    Ok(arm)
}

fn check_drive(name: &str, d: &Drive, file: &Path) -> Result<(), LoadError> {
    let fields = [
        ("gear_ratio", d.gear_ratio, true),
        ("rotor_axial_inertia_kg_m2", d.rotor_axial_inertia_kg_m2, true),
        ("rotor_transverse_inertia_kg_m2", d.rotor_transverse_inertia_kg_m2, false),
        ("rotor_mass_kg", d.rotor_mass_kg, false),
        ("link_viscous_nm_s_per_rad", d.link_viscous_nm_s_per_rad, false),
        ("link_coulomb_nm", d.link_coulomb_nm, false),
        ("motor_viscous_nm_s_per_rad", d.motor_viscous_nm_s_per_rad, false),
        ("motor_coulomb_nm", d.motor_coulomb_nm, false),
        ("torque_limit_nm", d.torque_limit_nm, true),
    ];
    for (field, v, strictly) in fields {
        let bad = !v.is_finite() || v < 0.0 || (strictly && v == 0.0);
        if bad {
            let need = if strictly { "> 0" } else { ">= 0" };
            return Err(err(file, format!("joints.{name}.{field} = {v}: must be finite and {need}")));
        }
    }
    Ok(())
}

/// Run fw-core's validation of springs and gravity and name the joint on failure.
fn check_model(arm: &Arm, file: &Path) -> Result<(), LoadError> {
    fn check<const M: usize>(arm: &Arm) -> Result<(), ConfigError> {
        arm.arm_model_spec::<M>().map_or(Ok(()), |s| s.validate().map(|_| ()))
    }
    let n = arm.joint_count();
    let result =
        crate::with_joint_count!(n, return Err(err(file, format!("{n} joints: fw-core supports 1 to 7"))), check(arm));
    result.map_err(|e| {
        let joint = match e {
            ConfigError::NonFinite { joint, .. }
            | ConfigError::NotPositive { joint, .. }
            | ConfigError::Negative { joint, .. }
            | ConfigError::SpringBreakpointsNotIncreasing { joint }
            | ConfigError::ZeroAxis { joint } => arm.joints.get(joint as usize).map(|j| j.name.as_str()).unwrap_or("?"),
            _ => "?",
        };
        err(file, format!("joint '{joint}': {e}"))
    })
}

/// Directory of the arms shipped with host-sim (`host-sim/arms/<name>/arm.urdf` + `drives.toml`).
pub const SHIPPED_ARMS_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../arms");

/// Names of the shipped arms.
pub const SHIPPED_ARMS: &[&str] = &["spong1", "planar2", "rrr3", "ypr3", "puma6"];

/// Load an arm given as a shipped name or a directory holding `arm.urdf` and `drives.toml`.
pub fn load_named(name_or_dir: &str) -> Result<Arm, LoadError> {
    let dir = if SHIPPED_ARMS.contains(&name_or_dir) {
        Path::new(SHIPPED_ARMS_DIR).join(name_or_dir)
    } else {
        PathBuf::from(name_or_dir)
    };
    load_arm(&dir.join("arm.urdf"), &dir.join("drives.toml"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_arm_loads_with_its_joint_count() {
        for (name, joints) in [("spong1", 1), ("planar2", 2), ("rrr3", 3), ("ypr3", 3), ("puma6", 6)] {
            let arm = load_named(name).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(arm.joint_count(), joints, "{name}");
        }
    }

    #[test]
    fn loaded_planar2_matches_its_hand_written_description() {
        let arm = load_named("planar2").unwrap();
        assert_eq!(arm.joints[1].origin_xyz_m, [0.6, 0.0, 0.0]);
        assert_eq!(arm.joints[1].axis, [0.0, -1.0, 0.0]);
        assert_eq!(arm.joints[1].link.mass_kg, 2.0);
        assert_eq!(arm.joints[1].drive.rotor_mass_kg, 0.8);
        assert_eq!(arm.mounting, RotorMounting::PrecedingLink);
        assert!(
            matches!(arm.joints[0].drive.spring, SpringSpec::Linear { stiffness_link_side_nm_per_rad } if stiffness_link_side_nm_per_rad == 2.0e4)
        );
    }

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("host-sim-load-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_bad_drives_file_names_the_file_the_field_and_the_line() {
        let d = scratch("bad-drives");
        let urdf = Path::new(SHIPPED_ARMS_DIR).join("spong1/arm.urdf");
        let good = std::fs::read_to_string(Path::new(SHIPPED_ARMS_DIR).join("spong1/drives.toml")).unwrap();
        // A typo in a field name.
        let drives = write(&d, "typo.toml", &good.replace("torque_limit_nm", "torque_limit_n"));
        let e = load_arm(&urdf, &drives).unwrap_err();
        assert_eq!(e.file, drives);
        assert!(e.message.contains("torque_limit_n") && e.message.contains("line"), "{e}");
        // A bad value found by validation names the joint and field.
        let drives = write(&d, "neg.toml", &good.replace("gear_ratio = 100.0", "gear_ratio = -100.0"));
        let e = load_arm(&urdf, &drives).unwrap_err();
        assert!(e.message.contains("joints.joint1.gear_ratio"), "{e}");
        // fw-core's spring validation, labelled with the URDF joint name.
        let drives = write(
            &d,
            "k.toml",
            &good.replace("stiffness_link_side_nm_per_rad = 15000", "stiffness_link_side_nm_per_rad = 0"),
        );
        let e = load_arm(&urdf, &drives).unwrap_err();
        assert!(e.message.contains("joint1") && e.message.contains("spring stiffness"), "{e}");
        // A drive for a joint the URDF does not have.
        let drives = write(&d, "extra.toml", &good.replace("[joints.joint1]", "[joints.joint9]"));
        let e = load_arm(&urdf, &drives).unwrap_err();
        assert!(e.message.contains("joint9"), "{e}");
    }

    #[test]
    fn a_bad_urdf_is_reported_against_the_urdf() {
        let d = scratch("bad-urdf");
        let drives = Path::new(SHIPPED_ARMS_DIR).join("spong1/drives.toml");
        let urdf = write(
            &d,
            "broken.urdf",
            "<robot name=\"x\"><link name=\"base\"/><joint name=\"joint1\" type=\"prismatic\"><parent link=\"base\"/><child link=\"l\"/><axis xyz=\"1 0 0\"/></joint><link name=\"l\"/></robot>",
        );
        let e = load_arm(&urdf, &drives).unwrap_err();
        assert_eq!(e.file, urdf);
        assert!(e.message.contains("Prismatic"), "{e}");
        let urdf = write(&d, "garbage.urdf", "<robot name=\"x\"><link name=");
        assert_eq!(load_arm(&urdf, &drives).unwrap_err().file, urdf);
    }

    #[test]
    fn fixed_joints_are_merged_into_their_parent() {
        // A revolute joint, then a fixed flange carrying a 1 kg point mass 0.2 m out, then
        // nothing: the link's mass and centre of mass absorb it.
        let d = scratch("fixed");
        let urdf = write(
            &d,
            "arm.urdf",
            r#"<robot name="f">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="flange" type="fixed"><parent link="l1"/><child link="tool"/><origin xyz="0.3 0 0" rpy="0 0 1.0"/></joint>
</robot>"#,
        );
        let drives = Path::new(SHIPPED_ARMS_DIR).join("spong1/drives.toml");
        let arm = load_arm(&urdf, &drives).unwrap();
        let link = arm.joints[0].link;
        assert_eq!(link.mass_kg, 2.0);
        assert!((link.com_m[0] - 0.2).abs() < 1e-12);
        // Two unit point masses 0.2 m apart about their midpoint: I_yy = I_zz = 2·1·0.1² = 0.02.
        assert!((link.inertia_com_kg_m2[2][2] - 0.02).abs() < 1e-12);
        assert!(link.inertia_com_kg_m2[0][0].abs() < 1e-12);
    }

    #[test]
    fn rpy_round_trips() {
        for rpy in [[0.3, -0.4, 1.2], [-2.0, 1.0, 0.1], [0.0, 0.0, 0.0]] {
            let back = rotation_to_rpy(&rpy_to_rotation(rpy));
            for k in 0..3 {
                assert!((back[k] - rpy[k]).abs() < 1e-12);
            }
        }
    }
}
