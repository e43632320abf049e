//! Published robot descriptions load as they are (issue 15) and hostile URDFs are rejected with
//! the link/joint and line (issue 14).

use plant::arm::{Arm, Inertial};
use plant::dynamics::Dynamics;
use plant::load::{ChainOverride, LoadError, SHIPPED_ARMS_DIR, load_named, load_texts};
use std::path::Path;

fn ur5_urdf() -> String {
    std::fs::read_to_string(Path::new(SHIPPED_ARMS_DIR).join("ur5/arm.urdf")).unwrap()
}
fn ur5_drives() -> String {
    std::fs::read_to_string(Path::new(SHIPPED_ARMS_DIR).join("ur5/drives.toml")).unwrap()
}

fn load(urdf: &str, drives: &str) -> Result<Arm, LoadError> {
    load_texts(urdf, Path::new("arm.urdf"), drives, Path::new("drives.toml"), &ChainOverride::default()).map(|l| l.arm)
}

/// Remove the element `<tag name="name" …>…</tag>` (or the empty `<tag name="name"/>`).
fn remove(text: &str, tag: &str, name: &str) -> String {
    let open = format!("<{tag} name=\"{name}\"");
    let a = text.find(&open).unwrap_or_else(|| panic!("{open}"));
    let rest = &text[a..];
    let first_close = rest.find('>').unwrap();
    let end = if rest.as_bytes()[first_close - 1] == b'/' {
        first_close + 1
    } else {
        let close = format!("</{tag}>");
        rest.find(&close).unwrap() + close.len()
    };
    format!("{}{}", &text[..a], &text[a + end..])
}

/// The UR5 as a bare serial chain: no world, no frames, chain from base_link (the drives
/// file's `[chain]` removed so the defaults are used).
fn serial_ur5() -> (String, String) {
    let mut u = ur5_urdf();
    for (tag, name) in [
        ("joint", "base_joint"),
        ("link", "world"),
        ("joint", "wrist_3_link-ft_frame"),
        ("link", "ft_frame"),
        ("joint", "base_link-base_fixed_joint"),
        ("link", "base"),
        ("joint", "flange-tool0"),
        ("link", "tool0"),
        ("joint", "wrist_3-flange"),
        ("link", "flange"),
    ] {
        u = remove(&u, tag, name);
    }
    let d = ur5_drives();
    let a = d.find("[chain]").unwrap();
    let b = d.find("[joints.").unwrap();
    (u, format!("{}{}", &d[..a], &d[b..]))
}

/// Mass matrix and gravity of both arms at a few states agree to `tol` (relative).
fn same_dynamics(a: &Arm, b: &Arm, tol: f64) {
    let (da, db) = (Dynamics::new(a), Dynamics::new(b));
    assert_eq!(da.dof(), db.dof());
    for s in 0..4 {
        let q: Vec<f64> =
            (0..da.dof()).map(|i| 0.3 * (s as f64) - 0.17 * (i as f64) + 0.05 * ((i * s) as f64)).collect();
        let (ma, mb) = (da.mass_matrix(&q), db.mass_matrix(&q));
        let scale = ma.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for (ra, rb) in ma.iter().zip(&mb) {
            for (x, y) in ra.iter().zip(rb) {
                assert!((x - y).abs() <= tol * scale, "M: {x} vs {y}");
            }
        }
        let (ga, gb) = (da.gravity_rnea(&q), db.gravity_rnea(&q));
        let gs = ga.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (x, y) in ga.iter().zip(&gb) {
            assert!((x - y).abs() <= tol * gs, "g: {x} vs {y}");
        }
    }
}

#[test]
fn the_published_ur5_with_its_frames_loads_as_the_serial_ur5() {
    let published = load_named("ur5").unwrap();
    let names: Vec<&str> = published.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    );
    let (u, d) = serial_ur5();
    let serial = load(&u, &d).unwrap();
    // Massless frames are ignored exactly: same joints, bit for bit, and so the same dynamics.
    assert_eq!(published.joints, serial.joints);
    same_dynamics(&published, &serial, 0.0);
    // The URDF's limits: elbow ±π, others ±2π, effort 150/28 N·m.
    let pi = std::f64::consts::PI;
    assert_eq!(published.joints[2].limits.position_rad, Some([-pi, pi]));
    assert_eq!(published.joints[0].limits.position_rad, Some([-2.0 * pi, 2.0 * pi]));
    assert_eq!(published.joints[5].limits.effort_nm, Some(28.0));
    // The shoulder pan joint sits 0.089159 m up, rotated by π about z through base_link_inertia.
    let o = published.joints[0].origin_xyz_m;
    assert!(o[0].abs() < 1e-15 && o[1].abs() < 1e-15 && o[2] == 0.089159, "{o:?}");
    assert!((published.joints[0].origin_rpy_rad[2].abs() - pi).abs() < 1e-12);
}

/// Mass properties of bodies `(mass, com, inertia about com)` all given in one frame, combined
/// in one sum (independent of the loader's pairwise merging).
type Body = (f64, [f64; 3], [[f64; 3]; 3]);

fn combine(bodies: &[Body]) -> Inertial {
    let m: f64 = bodies.iter().map(|b| b.0).sum();
    let c: [f64; 3] = core::array::from_fn(|k| bodies.iter().map(|b| b.0 * b.1[k]).sum::<f64>() / m);
    let mut i = [[0.0; 3]; 3];
    for (mb, cb, ib) in bodies {
        let d: [f64; 3] = core::array::from_fn(|k| cb[k] - c[k]);
        let d2 = d.iter().map(|v| v * v).sum::<f64>();
        for r in 0..3 {
            for s in 0..3 {
                i[r][s] += ib[r][s] + mb * (if r == s { d2 } else { 0.0 } - d[r] * d[s]);
            }
        }
    }
    Inertial { mass_kg: m, com_m: c, inertia_com_kg_m2: i }
}

const GRIPPER: &str = r#"
  <link name="gripper_body">
    <inertial><origin xyz="0.01 0 0.03" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0003"/></inertial>
  </link>
  <link name="finger_left"><inertial><mass value="0.05"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="finger_right"><inertial><mass value="0.05"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="gripper_tcp"/>
  <joint name="tool0-gripper" type="fixed">
    <parent link="tool0"/><child link="gripper_body"/><origin xyz="0 0 0.05" rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="gripper_body"/><child link="finger_left"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.1"/>
  </joint>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="gripper_body"/><child link="finger_right"/><origin xyz="0 0 0.1"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.1"/>
  </joint>
  <joint name="gripper_tcp_joint" type="fixed">
    <parent link="gripper_body"/><child link="gripper_tcp"/><origin xyz="0 0 0.15"/>
  </joint>
</robot>"#;

#[test]
fn a_ur5_with_a_two_finger_gripper_loads_with_the_gripper_locked_and_merged() {
    let urdf = ur5_urdf().replace("</robot>", GRIPPER);
    let drives = ur5_drives().replace(
        "tip = \"wrist_3_link\"\n",
        "tip = \"wrist_3_link\"\n[chain.locked]\nfinger_left_joint = 0.02\nfinger_right_joint = 0.02\n",
    );
    let loaded =
        load_texts(&urdf, Path::new("g.urdf"), &drives, Path::new("d.toml"), &ChainOverride::default()).unwrap();
    assert_eq!(
        loaded.report.chain.locked,
        vec![("finger_left_joint".into(), 0.02), ("finger_right_joint".into(), 0.02)]
    );
    let gripper = loaded.arm;
    // By hand, in wrist_3_link's frame: tool0 = wrist_3 · Ry(−π/2)Rz(−π/2) · Rx(π/2)Rz(π/2),
    // which is the identity; the gripper body is turned by π/2 about z and 0.05 m out on z,
    // so its tensor diag(4, 2, 3)e-4 becomes diag(2, 4, 3)e-4 and its com (0.01, 0, 0.03)
    // lands at (0, 0.01, 0.08); the fingers, 0.02 m out along ±y of the gripper frame at
    // z = 0.1, land at (∓0.02, 0, 0.15).
    let wrist3 = (
        0.1879,
        [0.0, 0.0, -0.001159],
        [[8.062475833333332e-05, 0.0, 0.0], [0.0, 8.062475833333332e-05, 0.0], [0.0, 0.0, 0.0001321171875]],
    );
    let body = (0.5, [0.0, 0.01, 0.08], [[0.0002, 0.0, 0.0], [0.0, 0.0004, 0.0], [0.0, 0.0, 0.0003]]);
    let zero = [[0.0; 3]; 3];
    let want = combine(&[wrist3, body, (0.05, [-0.02, 0.0, 0.15], zero), (0.05, [0.02, 0.0, 0.15], zero)]);
    let got = gripper.joints[5].link;
    assert!((got.mass_kg - want.mass_kg).abs() < 1e-15);
    for k in 0..3 {
        assert!((got.com_m[k] - want.com_m[k]).abs() < 1e-12, "com {:?} vs {:?}", got.com_m, want.com_m);
        for l in 0..3 {
            let (g, w) = (got.inertia_com_kg_m2[k][l], want.inertia_com_kg_m2[k][l]);
            assert!((g - w).abs() < 1e-12, "I[{k}][{l}] {g} vs {w}");
        }
    }
    // The serial UR5 whose last link carries the hand-combined mass properties has the same
    // dynamics (same chain, same inertias).
    let (u, d) = serial_ur5();
    let t = want.inertia_com_kg_m2;
    let c = want.com_m;
    let inertial = format!(
        "<inertial>\n      <mass value=\"{:?}\"/>\n      <origin rpy=\"0 0 0\" xyz=\"{:?} {:?} {:?}\"/>\n      <inertia ixx=\"{:?}\" ixy=\"{:?}\" ixz=\"{:?}\" iyy=\"{:?}\" iyz=\"{:?}\" izz=\"{:?}\"/>\n    </inertial>",
        want.mass_kg, c[0], c[1], c[2], t[0][0], t[0][1], t[0][2], t[1][1], t[1][2], t[2][2]
    );
    let a = u.find("<link name=\"wrist_3_link\">").unwrap();
    let i0 = a + u[a..].find("<inertial>").unwrap();
    let i1 = i0 + u[i0..].find("</inertial>").unwrap() + "</inertial>".len();
    let u = format!("{}{}{}", &u[..i0], inertial, &u[i1..]);
    let serial = load(&u, &d).unwrap();
    assert_eq!(gripper.joints[..5], serial.joints[..5]);
    same_dynamics(&gripper, &serial, 1e-12);
    // Without locking, the fingers default to 0, which moves the centre of mass.
    let at_zero = load(&ur5_urdf().replace("</robot>", GRIPPER), &ur5_drives()).unwrap();
    assert!((at_zero.joints[5].link.com_m[0] - got.com_m[0]).abs() < 1e-15);
    assert!(at_zero.joints[5].link.inertia_com_kg_m2 != got.inertia_com_kg_m2);
}

fn bad(urdf: &str) -> String {
    let drives = std::fs::read_to_string(Path::new(SHIPPED_ARMS_DIR).join("spong1/drives.toml")).unwrap();
    match load(urdf, &drives) {
        Ok(_) => panic!("accepted:\n{urdf}"),
        Err(e) => e.message,
    }
}

const LINK1: &str = r#"<link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#;
const JOINT1: &str = r#"<joint name="joint1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="100" velocity="1"/></joint>"#;

fn robot(body: &str) -> String {
    format!("<robot name=\"r\">\n<link name=\"base\"/>\n{body}\n</robot>")
}

#[test]
fn the_one_joint_reference_loads() {
    let drives = std::fs::read_to_string(Path::new(SHIPPED_ARMS_DIR).join("spong1/drives.toml")).unwrap();
    load(&robot(&format!("{LINK1}\n{JOINT1}")), &drives).unwrap();
}

#[test]
fn loops_are_rejected_in_one_bounded_pass() {
    // A loop of fixed joints hanging off nothing: no link reached from the root.
    let e = bad(&robot(&format!(
        "{LINK1}\n{JOINT1}\n<link name=\"a\"/><link name=\"b\"/>\n<joint name=\"ab\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>\n<joint name=\"ba\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint>"
    )));
    assert!(e.contains("closed loop") && e.contains("\"a\"") && e.contains("\"b\""), "{e}");
    // A loop back to the chain: l1 becomes the child of two joints.
    let e = bad(&robot(&format!(
        "{LINK1}\n{JOINT1}\n<link name=\"c\"/>\n<joint name=\"l1c\" type=\"fixed\"><parent link=\"l1\"/><child link=\"c\"/></joint>\n<joint name=\"cl1\" type=\"revolute\"><parent link=\"c\"/><child link=\"l1\"/><axis xyz=\"0 0 1\"/></joint>"
    )));
    assert!(
        e.contains("link 'l1' is the child of joints 'joint1'") && e.contains("'cl1'") && e.contains("line 7"),
        "{e}"
    );
    // Every link some joint's child.
    let e = bad(
        "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><joint name=\"ab\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint><joint name=\"ba\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint></robot>",
    );
    assert!(e.contains("no root link"), "{e}");
}

#[test]
fn a_moving_link_without_inertial_is_named_but_massless_frames_are_fine() {
    let e = bad(&robot(&format!("<link name=\"l1\"/>\n{JOINT1}")));
    assert!(
        e.contains("line 3") && e.contains("link 'l1'") && e.contains("joint 'joint1'") && e.contains("<inertial>"),
        "{e}"
    );
    // The same link without <inertial> but with a body fixed to it: the body moves, fine.
    let drives = std::fs::read_to_string(Path::new(SHIPPED_ARMS_DIR).join("spong1/drives.toml")).unwrap();
    let ok = robot(&format!(
        "<link name=\"l1\"/>\n{JOINT1}\n{}\n<joint name=\"f\" type=\"fixed\"><parent link=\"l1\"/><child link=\"body\"/></joint>\n<link name=\"tool0\"/><joint name=\"t\" type=\"fixed\"><parent link=\"l1\"/><child link=\"tool0\"/></joint>",
        LINK1.replace("\"l1\"", "\"body\"")
    ));
    let arm = load(&ok, &drives).unwrap();
    assert_eq!(arm.joints[0].link.mass_kg, 1.0);
}

#[test]
fn impossible_inertia_and_negative_mass_are_blamed_on_the_urdf_link() {
    // Negative principal moment.
    let e = bad(&robot(&format!("{}\n{JOINT1}", LINK1.replace("ixx=\"0.01\"", "ixx=\"-0.01\""))));
    assert!(e.contains("line 3") && e.contains("link 'l1'") && e.contains("not physically possible"), "{e}");
    // Positive definite, but 0.01 + 0.01 < 0.05: violates the triangle inequality.
    let e = bad(&robot(&format!("{}\n{JOINT1}", LINK1.replace("izz=\"0.01\"", "izz=\"0.05\""))));
    assert!(e.contains("link 'l1'") && e.contains("not physically possible"), "{e}");
    // Off-diagonal terms making it indefinite.
    let e = bad(&robot(&format!("{}\n{JOINT1}", LINK1.replace("ixy=\"0\"", "ixy=\"0.02\""))));
    assert!(e.contains("link 'l1'"), "{e}");
    // Negative mass: the URDF and its link, not drives.toml.
    let e = bad(&robot(&format!("{}\n{JOINT1}", LINK1.replace("value=\"1\"", "value=\"-1\""))));
    assert!(e.contains("link 'l1'") && e.contains("mass = -1"), "{e}");
    let drives = std::fs::read_to_string(Path::new(SHIPPED_ARMS_DIR).join("spong1/drives.toml")).unwrap();
    let e = load(&robot(&format!("{}\n{JOINT1}", LINK1.replace("value=\"1\"", "value=\"-1\""))), &drives).unwrap_err();
    assert_eq!(e.file, Path::new("arm.urdf"));
    // The explicit waiver accepts a triangle violation, never a negative moment.
    let waive = drives.replace("[joints.joint1]", "[chain]\naccept_impossible_inertia = [\"l1\"]\n\n[joints.joint1]");
    load(&robot(&format!("{}\n{JOINT1}", LINK1.replace("izz=\"0.01\"", "izz=\"0.05\""))), &waive).unwrap();
    assert!(load(&robot(&format!("{}\n{JOINT1}", LINK1.replace("ixx=\"0.01\"", "ixx=\"-0.01\""))), &waive).is_err());
}

#[test]
fn missing_links_and_duplicate_names_are_errors_with_lines() {
    let e = bad(&robot(&format!(
        "{LINK1}\n{JOINT1}\n<link name=\"x\"/>\n<joint name=\"j2\" type=\"fixed\"><parent link=\"nowhere\"/><child link=\"x\"/></joint>"
    )));
    assert!(e.contains("line 6") && e.contains("joint 'j2'") && e.contains("parent link 'nowhere'"), "{e}");
    let e = bad(&robot(&format!(
        "{LINK1}\n{JOINT1}\n<joint name=\"j2\" type=\"fixed\"><parent link=\"l1\"/><child link=\"ghost\"/></joint>"
    )));
    assert!(e.contains("child link 'ghost'"), "{e}");
    let e = bad(&robot(&format!(
        "{LINK1}\n{JOINT1}\n<link name=\"x\"/>\n{}",
        JOINT1.replace("\"l1\"", "\"x\"").replace("\"base\"", "\"l1\"")
    )));
    assert!(e.contains("line 6") && e.contains("duplicate joint name 'joint1'") && e.contains("line 4"), "{e}");
    let e = bad(&robot(&format!("{LINK1}\n{LINK1}\n{JOINT1}")));
    assert!(e.contains("line 4") && e.contains("duplicate link name 'l1'") && e.contains("line 3"), "{e}");
}

#[test]
fn xml_errors_carry_the_line() {
    let e = bad("<robot name=\"r\">\n<link name=\"base\"/>\n<link name=\"l1\">\n</joint>\n</robot>");
    assert!(e.contains("line 4"), "{e}");
}

#[test]
fn chain_selection_picks_a_sub_chain_and_rejects_what_is_not_below_the_base() {
    let over = |base: Option<&str>, tip: Option<&str>| ChainOverride {
        base: base.map(String::from),
        tip: tip.map(String::from),
    };
    let urdf = ur5_urdf();
    let d = ur5_drives();
    let d_chain = {
        let a = d.find("[chain]").unwrap();
        let b = d.find("[joints.").unwrap();
        format!("{}{}", &d[..a], &d[b..])
    };
    // Tip at the forearm: three joints, the drives for the others are then extra.
    let e = load_texts(&urdf, Path::new("u"), &d_chain, Path::new("d"), &over(None, Some("forearm_link"))).unwrap_err();
    assert!(e.message.contains("wrist_1_joint") && e.message.contains("names no revolute joint"), "{e}");
    let e =
        load_texts(&urdf, Path::new("u"), &d_chain, Path::new("d"), &over(Some("forearm_link"), Some("shoulder_link")))
            .unwrap_err();
    assert!(e.message.contains("does not hang below"), "{e}");
    let e = load_texts(&urdf, Path::new("u"), &d_chain, Path::new("d"), &over(Some("nope"), None)).unwrap_err();
    assert!(e.message.contains("base = 'nope'"), "{e}");
    // A prismatic joint on the chain is named.
    let u = urdf
        .replace("<joint name=\"elbow_joint\" type=\"revolute\">", "<joint name=\"elbow_joint\" type=\"prismatic\">");
    let e = load_texts(&u, Path::new("u"), &d_chain, Path::new("d"), &over(None, Some("wrist_3_link"))).unwrap_err();
    assert!(e.message.contains("joint 'elbow_joint' is Prismatic"), "{e}");
}
