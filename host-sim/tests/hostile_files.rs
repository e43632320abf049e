//! Hostile input in the files a user writes (issue 14 item 6): one table of broken scenario,
//! URDF and drives files, each run through `host-sim run` as a user runs it. Each must exit 1
//! with an error naming the file, the field and, where the parser knows it, the line, and
//! leave no output directory. Also the findings of `fuzz/` (see docs/results.md, "Fuzzing"),
//! so CI catches them without fuzzing.

use plant::load::{ChainOverride, load_texts};
use plant::template::drives_template;
use plant::urdf::{ChainSelection, chain};
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_host-sim");
const ARMS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/arms");

/// A short spong1 scenario on the arm directory `arm` beside it (line numbers matter below).
const SCENARIO: &str = r#"arm = "arm"
duration_s = 0.1
[controller]
kind = "ff7"
sample_rate_hz = 10000
position_gain_nm_per_rad = [0.4]
velocity_feedback = [{ type = "static", gain_nm_s_per_rad = 0.006 }]
[trajectory]
type = "point-to-point"
waypoints_rad = [[0.0], [0.3]]
move_s = 0.1
"#;

/// Which file a case breaks.
#[derive(Clone, Copy, Debug)]
enum File {
    Scenario,
    Urdf,
    Drives,
}

/// `(what, file, from, to, what the error must contain, the file it must name)`: the case
/// replaces `from` by `to` in `file` (spong1's arm.urdf and drives.toml, the scenario above).
type Case = (&'static str, File, &'static str, &'static str, &'static [&'static str], File);

const CASES: &[Case] = &[
    // drives.toml
    ("malformed TOML", File::Drives, "gear_ratio = 100.0", "gear_ratio = = 100.0", &["line 6"], File::Drives),
    (
        "unknown key",
        File::Drives,
        "gear_ratio = 100.0",
        "gear_ratio = 100.0\ngear_ration = 3.0",
        &["gear_ration", "line 7"],
        File::Drives,
    ),
    (
        "duplicate joint",
        File::Drives,
        "[joints.joint1]",
        "[joints.joint1]\n[joints.joint1]",
        &["joint1", "line 6"],
        File::Drives,
    ),
    (
        "a joint the URDF lacks",
        File::Drives,
        "[joints.joint1]",
        "[joints.joint2]",
        &["[joints.joint2]", "names no revolute joint"],
        File::Drives,
    ),
    (
        "no drive for a URDF joint",
        File::Urdf,
        "</robot>",
        "<link name=\"l2\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" \
         iyz=\"0\"/></inertial></link>\n<joint name=\"joint2\" type=\"continuous\"><parent link=\"joint1_link\"/>\
         <child link=\"l2\"/></joint>\n</robot>",
        &["no [joints.joint2] for URDF joint 'joint2'"],
        File::Drives,
    ),
    (
        "negative stiffness",
        File::Drives,
        "stiffness_link_side_nm_per_rad = 15000",
        "stiffness_link_side_nm_per_rad = -15000",
        &["joint 'joint1'", "line 17", "stiffness"],
        File::Drives,
    ),
    (
        "negative rotor inertia",
        File::Drives,
        "rotor_axial_inertia_kg_m2 = 3.5e-05",
        "rotor_axial_inertia_kg_m2 = -3.5e-05",
        &["joints.joint1.rotor_axial_inertia_kg_m2", "line 7"],
        File::Drives,
    ),
    (
        "infinite torque limit",
        File::Drives,
        "torque_limit_nm = 0.5",
        "torque_limit_nm = inf",
        &["torque_limit_nm", "line 14"],
        File::Drives,
    ),
    (
        "link range beyond the URDF's",
        File::Drives,
        "torque_limit_nm = 0.5",
        "torque_limit_nm = 0.5\nlink_angle_limits_rad = [-4.0, 4.0]",
        &["link_angle_limits_rad", "line 15", "inside the URDF's limits"],
        File::Drives,
    ),
    // arm.urdf
    ("malformed XML", File::Urdf, "  </joint>\n", "", &["line", "XML"], File::Urdf),
    (
        "negative inertia",
        File::Urdf,
        "ixx=\"0.002\"",
        "ixx=\"-0.002\"",
        &["line 5", "joint1_link", "inertia"],
        File::Urdf,
    ),
    (
        "NaN joint limit",
        File::Urdf,
        "lower=\"-3.14\"",
        "lower=\"NaN\"",
        &["line 12", "joint1", "limit lower"],
        File::Urdf,
    ),
    (
        "infinite joint limit",
        File::Urdf,
        "upper=\"3.14\"",
        "upper=\"inf\"",
        &["line 12", "joint1", "limit upper"],
        File::Urdf,
    ),
    (
        "NaN joint origin",
        File::Urdf,
        "xyz=\"0 0 0.3\"",
        "xyz=\"0 NaN 0.3\"",
        &["line 12", "joint1", "origin xyz"],
        File::Urdf,
    ),
    (
        "NaN inertial rotation",
        File::Urdf,
        "rpy=\"0 0 0\"/>\n      <mass",
        "rpy=\"0 nan 0\"/>\n      <mass",
        &["line 5", "finite"],
        File::Urdf,
    ),
    (
        "non-serial (two revolute branches)",
        File::Urdf,
        "</robot>",
        "<link name=\"l2\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" \
         iyz=\"0\"/></inertial></link>\n<joint name=\"joint2\" type=\"continuous\"><parent link=\"base\"/>\
         <child link=\"l2\"/></joint>\n</robot>",
        &["branches into 2 chains", "joint1", "joint2", "tip"],
        File::Urdf,
    ),
    // the scenario
    ("malformed scenario TOML", File::Scenario, "kind = \"ff7\"", "kind = ff7", &["line 4"], File::Scenario),
    ("unknown scenario key", File::Scenario, "[0.4]", "[0.4]\ngains = 1.0", &["gains", "line 7"], File::Scenario),
    (
        "gains for a joint the arm lacks",
        File::Scenario,
        "[0.4]",
        "[0.4, 0.4]",
        &["controller.position_gain_nm_per_rad", "2 entries", "s.toml:6:"],
        File::Scenario,
    ),
];

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("host-sim-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("arm")).unwrap();
    dir
}

#[test]
fn every_broken_file_is_named_with_field_and_line_and_leaves_no_output() {
    let urdf = std::fs::read_to_string(Path::new(ARMS).join("spong1/arm.urdf")).unwrap();
    let drives = std::fs::read_to_string(Path::new(ARMS).join("spong1/drives.toml")).unwrap();
    let mut failures = Vec::new();
    for (k, &(what, file, from, to, expect, blamed)) in CASES.iter().enumerate() {
        let dir = scratch(&format!("case{k}"));
        let texts = [(File::Scenario, SCENARIO), (File::Urdf, urdf.as_str()), (File::Drives, drives.as_str())];
        let paths = [dir.join("s.toml"), dir.join("arm/arm.urdf"), dir.join("arm/drives.toml")];
        for ((f, text), path) in texts.iter().zip(&paths) {
            let text = if std::mem::discriminant(f) == std::mem::discriminant(&file) {
                assert!(text.contains(from), "{what}: '{from}' not in {f:?}");
                text.replacen(from, to, 1)
            } else {
                text.to_string()
            };
            std::fs::write(path, text).unwrap();
        }
        let broken = &paths[blamed as usize];
        let out = dir.join("out");
        let o = Command::new(BIN).args(["run", paths[0].to_str().unwrap(), "--out", out.to_str().unwrap()]).output();
        let o = o.unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let mut missing: Vec<&str> = expect.iter().copied().filter(|e| !err.contains(e)).collect();
        if !err.contains(broken.to_str().unwrap()) {
            missing.push("the file's path");
        }
        if o.status.code() != Some(1) || !missing.is_empty() || out.exists() {
            failures.push(format!(
                "{what}: exit {:?}, missing {missing:?}, output dir left: {}\n{err}",
                o.status.code(),
                out.exists()
            ));
        }
        std::fs::remove_dir_all(&dir).ok();
    }
    assert!(failures.is_empty(), "{} of {} cases:\n{}", failures.len(), CASES.len(), failures.join("\n"));
}

/// fuzz/urdf found it: joint and link names are XML attributes and may hold quotes, dots,
/// brackets or newlines; `drives-template` wrote them unquoted into TOML keys, strings and
/// comments, so its output did not parse.
#[test]
fn drives_template_quotes_names_that_are_not_bare_toml_keys() {
    let names = ["j\"1", "a.b", "x]y\n# z", "ü ber", "back\\slash"];
    let mut urdf = String::from("<robot name=\"r&#10;[bad]\">\n<link name=\"base&quot;\"/>\n");
    let mut parent = "base&quot;".to_string();
    for (k, n) in names.iter().enumerate() {
        let n = n.replace('"', "&quot;").replace('\n', "&#10;");
        urdf.push_str(&format!(
            "<link name=\"l{k}\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" \
             ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n<joint name=\"{n}\" type=\"revolute\"><parent \
             link=\"{parent}\"/><child link=\"l{k}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 1 0\"/><limit \
             lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/></joint>\n"
        ));
        parent = format!("l{k}");
    }
    urdf.push_str("<link name=\"tool&#10;0\"/><joint name=\"f\" type=\"fixed\"><parent link=\"l4\"/><child link=\"tool&#10;0\"/></joint>\n</robot>\n");
    let file = Path::new("arm.urdf");
    let sel = ChainSelection::default();
    let c = chain(&urdf, file, &sel).unwrap();
    assert_eq!(c.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), names);
    let t = drives_template(&urdf, file, &sel).unwrap();
    let table: toml::Table = toml::from_str(&t).unwrap_or_else(|e| panic!("{e}\n{t}"));
    let joints = table["joints"].as_table().unwrap();
    assert_eq!(joints.len(), names.len(), "{t}");
    assert!(names.iter().all(|n| joints.contains_key(*n)), "{t}");
    assert_eq!(table["chain"]["base"].as_str(), Some("base\""));
    let filled =
        t.replace("gear_ratio = 0.0", "gear_ratio = 50.0").replace("torque_limit_nm = 0.0", "torque_limit_nm = 1.0");
    let arm = load_texts(&urdf, file, &filled, Path::new("drives.toml"), &ChainOverride::default()).unwrap().arm;
    assert_eq!(arm.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), names);
}
