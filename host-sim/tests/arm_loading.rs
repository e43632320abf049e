//! A scenario's arm as a user brings it: resolved beside the scenario first, its chain picked by
//! `base`/`tip`, its URDF limits enforced on the trajectory before the run; and the `check` and
//! `drives-template` subcommands.

use host_sim::scenario::{FieldError, Scenario, ScenarioError};
use plant::load::{ArmSource, SHIPPED_ARMS_DIR};
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("host-sim-arm-loading-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const SPONG1: &str = r#"
arm = "spong1"
[controller]
kind = "ff7"
sample_rate_hz = 10000
position_gain_nm_per_rad = [1.0]
velocity_feedback = [{ type = "static", gain_nm_s_per_rad = 0.01 }]
[trajectory]
type = "point-to-point"
waypoints_rad = [[0.0], [0.5]]
move_s = 1.0
"#;

#[test]
fn an_arm_directory_beside_the_scenario_wins_over_the_shipped_arm() {
    let d = scratch("beside");
    let s: Scenario = toml::from_str(SPONG1).unwrap();
    assert_eq!(s.arm_source(&d), ArmSource::Shipped("spong1"));
    let shipped = s.load_arm(&d).unwrap();
    // A local copy with a heavier link.
    let local = d.join("spong1");
    std::fs::create_dir_all(&local).unwrap();
    let urdf = std::fs::read_to_string(Path::new(SHIPPED_ARMS_DIR).join("spong1/arm.urdf")).unwrap();
    std::fs::write(local.join("arm.urdf"), urdf.replace("<mass value=\"2.0\"/>", "<mass value=\"3.0\"/>")).unwrap();
    std::fs::copy(Path::new(SHIPPED_ARMS_DIR).join("spong1/drives.toml"), local.join("drives.toml")).unwrap();
    assert_eq!(s.arm_source(&d), ArmSource::Dir(local.clone()));
    assert!(s.arm_source(&d).to_string().contains("shadows the shipped arm"), "{}", s.arm_source(&d));
    let arm = s.load_arm(&d).unwrap();
    assert_eq!((shipped.joints[0].link.mass_kg, arm.joints[0].link.mass_kg), (2.0, 3.0));
    // Neither beside the scenario nor shipped: the error names the path beside the scenario.
    let missing: Scenario = toml::from_str(&SPONG1.replace("arm = \"spong1\"", "arm = \"my_arm\"")).unwrap();
    assert_eq!(missing.arm_source(&d), ArmSource::Dir(d.join("my_arm")));
    let e = missing.load_arm(&d).unwrap_err().to_string();
    assert!(e.contains(&d.join("my_arm").join("arm.urdf").display().to_string()), "{e}");
}

#[test]
fn a_waypoint_beyond_a_urdf_limit_is_rejected_with_the_joint_name() {
    let text = std::fs::read_to_string(host_sim::scenario::scenario_path("ur5")).unwrap();
    let s: Scenario = toml::from_str(&text).unwrap();
    let arm = s.load_arm(Path::new(host_sim::scenario::SCENARIOS_DIR)).unwrap();
    // The shipped scenario builds, with fw-core's link-angle limits from the URDF (elbow ±π).
    let e = s.build::<6>(&arm).unwrap();
    let pi = std::f64::consts::PI;
    assert_eq!(e.config.limits.link_angle_limit_rad, [2.0 * pi, 2.0 * pi, pi, 2.0 * pi, 2.0 * pi, 2.0 * pi]);
    // An elbow waypoint at 3.5 rad, beyond its ±π.
    let bad: Scenario = toml::from_str(&text.replace("[0.6, -1.2, 1.0,", "[0.6, -1.2, 3.5,")).unwrap();
    match bad.build::<6>(&arm) {
        Err(ScenarioError::Field(FieldError::BeyondJointLimit { joint, field, value, .. })) => {
            assert_eq!((joint.as_str(), field.as_str(), value), ("elbow_joint", "trajectory.waypoints_rad[1][2]", 3.5));
        }
        other => panic!("{other:?}"),
    }
    let msg = bad.build::<6>(&arm).unwrap_err().to_string();
    assert!(msg.contains("elbow_joint") && msg.contains("3.5"), "{msg}");
    // A scenario's own limit tightens, never loosens.
    let tight: Scenario =
        toml::from_str(&text.replace("sample_rate_hz = 10000", "sample_rate_hz = 10000\nlink_angle_limit_rad = 4.0"))
            .unwrap();
    assert_eq!(tight.build::<6>(&arm).unwrap().config.limits.link_angle_limit_rad, [4.0, 4.0, pi, 4.0, 4.0, 4.0]);
}

/// The published UR5 with drives for its first three joints only and no `[chain]`: only the
/// chain `--tip forearm_link` picks loads.
fn ur5_first_three_joints(arm_dir: &Path) {
    std::fs::create_dir_all(arm_dir).unwrap();
    std::fs::copy(Path::new(SHIPPED_ARMS_DIR).join("ur5/arm.urdf"), arm_dir.join("arm.urdf")).unwrap();
    let drives = std::fs::read_to_string(Path::new(SHIPPED_ARMS_DIR).join("ur5/drives.toml")).unwrap();
    let (a, b) = (drives.find("[chain]").unwrap(), drives.find("[joints.").unwrap());
    let w1 = drives.find("[joints.wrist_1_joint]").unwrap();
    std::fs::write(arm_dir.join("drives.toml"), format!("{}{}", &drives[..a], &drives[b..w1])).unwrap();
}

#[test]
fn dynamics_and_export_take_base_and_tip() {
    let d = scratch("cli-tip");
    let arm_dir = d.join("ur5x");
    ur5_first_three_joints(&arm_dir);
    let bin = env!("CARGO_BIN_EXE_host-sim");
    let arm = arm_dir.to_str().unwrap();
    let out = Command::new(bin).args(["dynamics", arm, "--tip", "forearm_link"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let joints: Vec<&str> = v["joints"].as_array().unwrap().iter().map(|j| j.as_str().unwrap()).collect();
    assert_eq!(joints, ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"]);
    assert_eq!(v["mass_matrix"].as_array().map(Vec::len), Some(6), "[θ_l; θ_m] of 3 joints");
    let out = Command::new(bin).args(["dynamics", arm]).output().unwrap();
    assert!(!out.status.success(), "the whole chain needs drives for the wrists");
    assert!(String::from_utf8_lossy(&out.stderr).contains("wrist_1_joint"), "{}", String::from_utf8_lossy(&out.stderr));
    let out = Command::new(bin).args(["export", arm, "--base", "world", "--tip", "forearm_link"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("elbow_joint"), "{}", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn scenario_base_and_tip_pick_the_chain() {
    let d = scratch("tip");
    ur5_first_three_joints(&d.join("ur5x"));
    let text = format!("arm = \"ur5x\"\ntip = \"forearm_link\"\n{}", &SPONG1[SPONG1.find("[controller]").unwrap()..]);
    let s: Scenario = toml::from_str(&text).unwrap();
    let loaded = s.load_arm_reported(&d).unwrap();
    assert_eq!(loaded.arm.joint_count(), 3);
    assert_eq!(loaded.report.chain.tip, "forearm_link");
    let no_tip: Scenario = toml::from_str(&text.replace("tip = \"forearm_link\"\n", "")).unwrap();
    let e = no_tip.load_arm(&d).unwrap_err().to_string();
    assert!(e.contains("no [joints.wrist_1_joint]"), "{e}");
}

#[test]
fn drives_template_then_check_from_a_published_urdf() {
    let d = scratch("template");
    let urdf = Path::new(SHIPPED_ARMS_DIR).join("ur5/arm.urdf");
    std::fs::copy(&urdf, d.join("arm.urdf")).unwrap();
    let bin = env!("CARGO_BIN_EXE_host-sim");
    let out = Command::new(bin)
        .args([
            "drives-template",
            d.join("arm.urdf").to_str().unwrap(),
            "--out",
            d.join("drives.toml").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Not overwritten a second time.
    let again = Command::new(bin)
        .args([
            "drives-template",
            d.join("arm.urdf").to_str().unwrap(),
            "--out",
            d.join("drives.toml").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!again.status.success());
    // Unfilled: check fails naming the field to fill.
    let out = Command::new(bin).args(["check", d.to_str().unwrap()]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("gear_ratio"), "{}", String::from_utf8_lossy(&out.stderr));
    let t = std::fs::read_to_string(d.join("drives.toml")).unwrap();
    let filled =
        t.replace("gear_ratio = 0.0", "gear_ratio = 101.0").replace("torque_limit_nm = 0.0", "torque_limit_nm = 1.0");
    std::fs::write(d.join("drives.toml"), filled).unwrap();
    let out = Command::new(bin).args(["check", d.to_str().unwrap()]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("'world' → 'wrist_3_link', 6 revolute joints"), "{text}");
    assert!(text.contains("frames without mass, ignored:") && text.contains("ft_frame"), "{text}");
    // 1.0 N·m × 101 exceeds the wrists' 28 N·m rating.
    assert!(text.contains("note: joint 'wrist_1_joint': torque_limit_nm × gear_ratio = 101.0000"), "{text}");
    assert!(!text.contains("note: joint 'elbow_joint'"), "{text}");
}
