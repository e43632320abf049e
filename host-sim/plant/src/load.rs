//! Loading an arm as robotics users write it: a URDF of the links and a drives file (TOML)
//! keyed by URDF joint name.
//!
//! The URDF may be a published robot description (frames, meshes, a gripper): [`crate::urdf`]
//! reduces it to the serial chain picked by `[chain]` in the drives file (or `--base`/`--tip`),
//! locking the joints off it. URDF joint limits become the arm's link-angle limits (the drives
//! file may tighten them). Errors name the file, the field and, where known, the line.
//!
//! The shipped arms are embedded in the library (`include_str!`), so a binary finds them
//! wherever it runs; a directory of the same name is preferred where a caller says where to
//! look first ([`resolve`]).

use crate::arm::{Arm, Drive, Joint, JointLimits, RotorMounting};
use crate::urdf::{Chain, ChainSelection};
use fw_core::{ConfigError, SpringSpec};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use crate::load_error::LoadError;
use crate::load_error::{err, field_line};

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
    /// Which chain of the URDF the drives move (default: the root to the end of the one branch
    /// with revolute joints) and where joints off it are locked.
    #[serde(default)]
    chain: ChainSection,
    joints: BTreeMap<String, DriveEntry>,
}

/// `[chain]` of the drives file.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ChainSection {
    base: Option<String>,
    tip: Option<String>,
    /// Positions of joints off the chain, rad (m for prismatic); unlisted: 0.
    #[serde(default)]
    locked: BTreeMap<String, f64>,
    /// Links whose inertia may violate the triangle inequalities (hand-made models only).
    #[serde(default)]
    accept_impossible_inertia: Vec<String>,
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
    /// `[lower, upper]` link angle, rad: tightens the URDF's limits.
    link_angle_limits_rad: Option<[f64; 2]>,
}

pub use crate::urdf::rotation_to_rpy;

/// `--base`/`--tip` given by a caller; they win over the drives file's `[chain]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChainOverride {
    /// Base link.
    pub base: Option<String>,
    /// Tip link.
    pub tip: Option<String>,
}

/// What loading did besides building the arm: the chain picked, the joints locked, the links
/// merged or ignored, and findings that are not errors.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadReport {
    /// The URDF's chain reduction.
    pub chain: Chain,
    /// Findings worth a look (e.g. a drive able to exceed the URDF's effort limit).
    pub notes: Vec<String>,
}

/// An arm and its [`LoadReport`].
#[derive(Clone, Debug, PartialEq)]
pub struct Loaded {
    /// The arm.
    pub arm: Arm,
    /// How it was reduced from the URDF.
    pub report: LoadReport,
}

/// Load an arm from its URDF and drives file.
pub fn load_arm(urdf_path: &Path, drives_path: &Path) -> Result<Arm, LoadError> {
    load_arm_with(urdf_path, drives_path, &ChainOverride::default()).map(|l| l.arm)
}

/// Load an arm from its URDF and drives file, the chain as `over` says where it says.
pub fn load_arm_with(urdf_path: &Path, drives_path: &Path, over: &ChainOverride) -> Result<Loaded, LoadError> {
    let urdf_text = std::fs::read_to_string(urdf_path).map_err(|e| err(urdf_path, e.to_string()))?;
    let drives_text = std::fs::read_to_string(drives_path).map_err(|e| err(drives_path, e.to_string()))?;
    load_texts(&urdf_text, urdf_path, &drives_text, drives_path, over)
}

/// Load an arm from the texts of its URDF and drives file (`*_path` name them in errors).
pub fn load_texts(
    urdf_text: &str,
    urdf_path: &Path,
    drives_text: &str,
    drives_path: &Path,
    over: &ChainOverride,
) -> Result<Loaded, LoadError> {
    let drives: DrivesFile = toml::from_str(drives_text).map_err(|e| err(drives_path, e.to_string()))?;
    let sel = ChainSelection {
        base: over.base.clone().or(drives.chain.base.clone()),
        tip: over.tip.clone().or(drives.chain.tip.clone()),
        locked: drives.chain.locked.clone(),
        accept_impossible_inertia: drives.chain.accept_impossible_inertia.clone(),
    };
    let chain = crate::urdf::chain(urdf_text, urdf_path, &sel)?;
    for name in drives.joints.keys() {
        if !chain.joints.iter().any(|l| &l.name == name) {
            return Err(err(
                drives_path,
                format!(
                    "[joints.{name}] names no revolute joint of the chain '{}' → '{}' of {}",
                    chain.base,
                    chain.tip,
                    urdf_path.display()
                ),
            ));
        }
    }
    let mut joints = Vec::with_capacity(chain.joints.len());
    let mut notes = chain.notes.clone();
    for c in &chain.joints {
        let name = &c.name;
        let d = drives.joints.get(name).ok_or_else(|| {
            err(
                drives_path,
                format!("no [joints.{name}] for URDF joint '{name}' (`host-sim drives-template` writes one)"),
            )
        })?;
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
        check_drive(name, &drive, drives_text, drives_path)?;
        let limits = tightened(name, c.limits, d.link_angle_limits_rad, drives_text, drives_path)?;
        if let Some(effort) = limits.effort_nm {
            let peak = drive.torque_limit_nm * drive.gear_ratio;
            if peak > effort {
                notes.push(format!(
                    "joint '{name}': torque_limit_nm × gear_ratio = {peak:.4} N·m exceeds the URDF effort limit \
                     {effort} N·m: the drive can load the joint past its rating"
                ));
            }
        }
        joints.push(Joint {
            name: name.clone(),
            origin_xyz_m: c.xyz,
            origin_rpy_rad: c.rpy,
            axis: c.axis,
            link: c.body,
            drive,
            limits,
        });
    }
    let arm =
        Arm { name: chain.robot.clone(), gravity_m_per_s2: drives.gravity_m_per_s2, mounting: drives.mounting, joints };
    check_model(&arm, drives_text, drives_path)?;
    Ok(Loaded { arm, report: LoadReport { chain, notes } })
}

/// The URDF's limits, tightened by the drive's `link_angle_limits_rad` (which must lie inside).
fn tightened(
    name: &str,
    urdf: JointLimits,
    drive: Option<[f64; 2]>,
    text: &str,
    file: &Path,
) -> Result<JointLimits, LoadError> {
    let Some([lo, hi]) = drive else { return Ok(urdf) };
    let field =
        format!("{}joints.{name}.link_angle_limits_rad = [{lo}, {hi}]", at_line(text, name, "link_angle_limits_rad"));
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(err(file, format!("{field}: need finite lower < upper")));
    }
    if let Some([ulo, uhi]) = urdf.position_rad
        && (lo < ulo || hi > uhi)
    {
        return Err(err(file, format!("{field}: must lie inside the URDF's limits [{ulo}, {uhi}]")));
    }
    Ok(JointLimits { position_rad: Some([lo, hi]), ..urdf })
}

/// `"line N: "` of `[joints.NAME] field` in the drives `text`, or `""` where it is not found.
fn at_line(text: &str, name: &str, field: &str) -> String {
    field_line(text, &format!("joints.{name}.{field}")).map_or(String::new(), |n| format!("line {n}: "))
}

fn check_drive(name: &str, d: &Drive, text: &str, file: &Path) -> Result<(), LoadError> {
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
            let line = at_line(text, name, field);
            return Err(err(file, format!("{line}joints.{name}.{field} = {v}: must be finite and {need}")));
        }
    }
    for (field, counts) in [
        ("motor_encoder_counts_per_rev", d.motor_encoder_counts_per_rev),
        ("link_encoder_counts_per_rev", d.link_encoder_counts_per_rev),
    ] {
        if counts == Some(0) {
            let line = at_line(text, name, field);
            let why = "need >= 1 (delete the line for an ideal sensor)";
            return Err(err(file, format!("{line}joints.{name}.{field} = 0: {why}")));
        }
    }
    Ok(())
}

/// Run fw-core's validation of springs and gravity and name the joint on failure.
fn check_model(arm: &Arm, text: &str, file: &Path) -> Result<(), LoadError> {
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
        // The drives file's fields (the gravity fields, axis and link masses, are the URDF's).
        use fw_core::Field as F;
        let field = match (e, e.parts().field) {
            (_, Some(F::GearRatio)) => Some("gear_ratio"),
            (ConfigError::SpringBreakpointsNotIncreasing { .. }, _)
            | (_, Some(F::SpringStiffness | F::SpringCubicCoefficient | F::SpringTorqueBreakpoint)) => Some("spring"),
            (_, Some(F::RotorMass)) => Some("rotor_mass_kg"),
            _ => None,
        };
        let line = field.map_or(String::new(), |f| at_line(text, joint, f));
        err(file, format!("{line}joint '{joint}': {e}"))
    })
}

/// Directory of the arms shipped with host-sim in the source tree (for tests and tools that
/// edit them; loading uses the embedded copies, [`shipped`]).
pub const SHIPPED_ARMS_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../arms");

/// The shipped arms are named once, here: the list and the embedded texts come from it.
macro_rules! embedded {
    ($($name:literal),*) => {
        /// Names of the shipped arms.
        pub const SHIPPED_ARMS: &[&str] = &[$($name),*];

        /// The embedded `(arm.urdf, drives.toml)` texts of a shipped arm.
        pub fn shipped(name: &str) -> Option<(&'static str, &'static str)> {
            match name {
                $($name => Some((
                    include_str!(concat!("../../arms/", $name, "/arm.urdf")),
                    include_str!(concat!("../../arms/", $name, "/drives.toml")),
                )),)*
                _ => None,
            }
        }
    };
}
embedded!("spong1", "planar2", "rrr3", "ypr3", "puma6", "ur5");

/// Where an arm's files come from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ArmSource {
    /// A directory holding `arm.urdf` and `drives.toml`.
    Dir(PathBuf),
    /// A shipped arm (embedded).
    Shipped(&'static str),
}

impl std::fmt::Display for ArmSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ArmSource::Dir(d) if SHIPPED_ARMS.iter().any(|n| d.file_name().is_some_and(|f| f == *n)) => {
                write!(f, "{} (a directory; it shadows the shipped arm of that name)", d.display())
            }
            ArmSource::Dir(d) => write!(f, "{}", d.display()),
            ArmSource::Shipped(n) => write!(f, "shipped arm '{n}'"),
        }
    }
}

/// Resolve an arm given by name or directory: a directory `first_in/spec` holding `arm.urdf`
/// wins (a scenario's own arms beside it), then a shipped arm of that name, then `spec` as a
/// directory (relative to `first_in` where given).
pub fn resolve(spec: &str, first_in: Option<&Path>) -> ArmSource {
    if let Some(dir) = first_in.map(|d| d.join(spec))
        && dir.join("arm.urdf").is_file()
    {
        return ArmSource::Dir(dir);
    }
    match SHIPPED_ARMS.iter().find(|n| **n == spec) {
        Some(n) => ArmSource::Shipped(n),
        None => ArmSource::Dir(first_in.map_or_else(|| PathBuf::from(spec), |d| d.join(spec))),
    }
}

/// Load an arm from where `source` says.
pub fn load_source(source: &ArmSource, over: &ChainOverride) -> Result<Loaded, LoadError> {
    match source {
        ArmSource::Dir(dir) => load_arm_with(&dir.join("arm.urdf"), &dir.join("drives.toml"), over),
        ArmSource::Shipped(name) => {
            let (urdf, drives) = shipped(name).expect("a shipped name");
            let label = |f: &str| PathBuf::from(format!("<shipped arm {name}>/{f}"));
            load_texts(urdf, &label("arm.urdf"), drives, &label("drives.toml"), over)
        }
    }
}

/// Load an arm given as a shipped name or a directory holding `arm.urdf` and `drives.toml`.
pub fn load_named(name_or_dir: &str) -> Result<Arm, LoadError> {
    load_source(&resolve(name_or_dir, None), &ChainOverride::default()).map(|l| l.arm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use fw_core::gravity::rpy_to_rotation;

    #[test]
    fn every_shipped_arm_loads_with_its_joint_count() {
        for (name, joints) in [("spong1", 1), ("planar2", 2), ("rrr3", 3), ("ypr3", 3), ("puma6", 6), ("ur5", 6)] {
            let arm = load_named(name).unwrap_or_else(|e| panic!("{e}"));
            eprintln!("{name} ok");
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
