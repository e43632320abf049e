//! A URDF as robotics users publish it, reduced to the serial chain the controller drives.
//!
//! Like KDL's `Tree::getChain` and Pinocchio's `buildReducedModel`:
//! - the chain runs from a `base` link (default: the URDF's root) to a `tip` link (default: the
//!   end of the one branch that holds revolute or continuous joints); its joints must be
//!   revolute, continuous or fixed;
//! - every link rigidly attached to a chain body (by fixed joints, or by joints off the chain,
//!   which are *locked* at a configured position, default 0) is merged into that body: masses
//!   add, the centre of mass moves, inertias are rotated and shifted (parallel axis);
//! - links without `<inertial>` off the chain (frames such as `base`, `flange`, `tool0`,
//!   `ft_frame`) are ignored; links fixed to the base carry no moving mass.
//!
//! The URDF is checked first, with line numbers: well-formed XML, unique link and joint names,
//! every joint's parent and child exist, a tree (no link is the child of two joints; every link
//! is reached from the root, so a loop of joints is found in one pass, with no recursion),
//! masses finite and ≥ 0, inertia tensors physically possible (principal moments ≥ 0 and
//! satisfying the triangle inequalities), and every moving body has mass properties.

use crate::arm::{Inertial, JointLimits};
use crate::load_error::{LoadError, err};
use fw_core::gravity::rpy_to_rotation;
use std::collections::BTreeMap;
use std::path::Path;

type Mat3 = [[f64; 3]; 3];
const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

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

/// Rotation by `angle` about the unit `axis` (Rodrigues).
fn axis_angle(axis: &[f64; 3], angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = *axis;
    let t = 1.0 - c;
    [
        [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
        [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
        [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
    ]
}

/// Combine `b` (given in a frame at `(rotation, offset)` of `a`'s frame) into `a`.
pub(crate) fn merge(a: &Inertial, b: &Inertial, rotation: &Mat3, offset: &[f64; 3]) -> Inertial {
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

/// Which chain of the URDF to drive, and where the joints off it are locked.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChainSelection {
    /// First link of the chain (fixed to the world); default: the URDF's root link.
    pub base: Option<String>,
    /// Last link of the chain; default: the end of the one branch holding revolute joints.
    pub tip: Option<String>,
    /// Positions of joints off the chain (rad, or m for prismatic); unlisted ones: 0.
    pub locked: BTreeMap<String, f64>,
    /// Links whose inertia tensor may violate the triangle inequalities (an explicit waiver for
    /// hand-made models; negative principal moments are never accepted).
    pub accept_impossible_inertia: Vec<String>,
}

/// One revolute joint of the chain with the body it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainJoint {
    /// URDF joint name.
    pub name: String,
    /// Origin in the previous chain body's frame, m.
    pub xyz: [f64; 3],
    /// Origin roll/pitch/yaw, rad.
    pub rpy: [f64; 3],
    /// Unit axis.
    pub axis: [f64; 3],
    /// The moving body (child link plus everything merged into it), in the joint frame.
    pub body: Inertial,
    /// URDF limits.
    pub limits: JointLimits,
}

/// The chain of a URDF and what was done to the rest of it.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    /// `<robot name>`.
    pub robot: String,
    /// Base link.
    pub base: String,
    /// Tip link.
    pub tip: String,
    /// The revolute joints, base outwards.
    pub joints: Vec<ChainJoint>,
    /// Joints off the chain with the position each is locked at.
    pub locked: Vec<(String, f64)>,
    /// Links with mass merged into a chain body, with that body's joint (`None`: the base).
    pub merged: Vec<(String, Option<String>)>,
    /// Links without `<inertial>` that were ignored (frames).
    pub frames: Vec<String>,
    /// Waivers used (links whose inertia violates the triangle inequalities).
    pub notes: Vec<String>,
}

/// What the pre-scan of the XML found about one `<link>` or `<joint>`.
#[derive(Clone, Copy, Debug, Default)]
struct Seen {
    line: usize,
    has_inertial: bool,
}

/// Line (1-based) of byte `pos` in `text`.
fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())].iter().filter(|&&b| b == b'\n').count() + 1
}

/// Scan the XML once: well-formedness (with the line of the error), the top-level `<link>` and
/// `<joint>` elements with their lines, duplicate names, and which links have `<inertial>`.
#[allow(clippy::type_complexity)]
fn prescan(text: &str, file: &Path) -> Result<(BTreeMap<String, Seen>, BTreeMap<String, Seen>), LoadError> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let (mut links, mut joints) = (BTreeMap::<String, Seen>::new(), BTreeMap::<String, Seen>::new());
    let mut depth = 0usize;
    let mut open_link: Option<String> = None;
    loop {
        let at = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| {
            let line = line_of(text, reader.error_position() as usize);
            err(file, format!("line {line}: XML: {e}"))
        })?;
        let (start, empty) = match &event {
            Event::Start(s) => (Some(s), false),
            Event::Empty(s) => (Some(s), true),
            Event::End(_) => {
                depth = depth.saturating_sub(1);
                if depth == 1 {
                    open_link = None;
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let Some(s) = start else { continue };
        let line = line_of(text, at);
        let tag = s.local_name();
        let tag = tag.as_ref();
        if depth == 1 && (tag == b"link" || tag == b"joint") {
            let kind = if tag == b"link" { "link" } else { "joint" };
            let name = s
                .try_get_attribute("name")
                .ok()
                .flatten()
                .and_then(|a| a.unescape_value().ok().map(|v| v.into_owned()))
                .ok_or_else(|| err(file, format!("line {line}: <{kind}> without a name")))?;
            let map = if kind == "link" { &mut links } else { &mut joints };
            if let Some(first) = map.get(&name) {
                return Err(err(
                    file,
                    format!("line {line}: duplicate {kind} name '{name}' (first defined on line {})", first.line),
                ));
            }
            map.insert(name.clone(), Seen { line, has_inertial: false });
            if kind == "link" && !empty {
                open_link = Some(name);
            }
        } else if depth == 2
            && tag == b"inertial"
            && let Some(l) = open_link.as_ref().and_then(|n| links.get_mut(n))
        {
            l.has_inertial = true;
        }
        if !empty {
            depth += 1;
        }
    }
    Ok((links, joints))
}

/// Mass properties of a URDF link in its own frame, checked: mass finite and ≥ 0, the inertia
/// tensor finite with principal moments ≥ 0 that satisfy the triangle inequalities.
fn link_inertial(
    link: &urdf_rs::Link,
    line: usize,
    file: &Path,
    waived: bool,
    notes: &mut Vec<String>,
) -> Result<Inertial, LoadError> {
    let i = &link.inertial;
    let here = |what: String| err(file, format!("line {line}: link '{}': {what}", link.name));
    let m = i.mass.value;
    if !(m.is_finite() && m >= 0.0) {
        return Err(here(format!("mass = {m} kg: must be finite and >= 0")));
    }
    let t = &i.inertia;
    let local = [[t.ixx, t.ixy, t.ixz], [t.ixy, t.iyy, t.iyz], [t.ixz, t.iyz, t.izz]];
    if local.iter().flatten().chain(i.origin.xyz.iter()).chain(i.origin.rpy.iter()).any(|v| !v.is_finite()) {
        return Err(here("inertial values must be finite".into()));
    }
    let eig = nalgebra::Matrix3::from_fn(|r, c| local[r][c]).symmetric_eigenvalues();
    let tol = 1e-9 * eig.iter().map(|v| v.abs()).sum::<f64>().max(f64::MIN_POSITIVE);
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    let negative = a < -tol || b < -tol || c < -tol;
    let triangle = a + b < c - tol || a + c < b - tol || b + c < a - tol;
    if triangle && !negative && waived {
        notes.push(format!(
            "link '{}': inertia violates the triangle inequalities (principal moments {a:.6e}, {b:.6e}, {c:.6e} \
             kg·m²), accepted by accept_impossible_inertia",
            link.name
        ));
    } else if negative || triangle {
        return Err(here(format!(
            "inertia tensor (ixx={} iyy={} izz={} ixy={} ixz={} iyz={}) is not physically possible: principal \
             moments {a:.6e}, {b:.6e}, {c:.6e} kg·m² must be >= 0 and each <= the sum of the other two",
            t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz
        )));
    }
    let r = rpy_to_rotation(*i.origin.rpy);
    Ok(Inertial { mass_kg: m, com_m: *i.origin.xyz, inertia_com_kg_m2: matmul(&matmul(&r, &local), &transpose(&r)) })
}

/// A joint's origin and `<limit>` numbers are finite (`inf` or `NaN` limits would silently
/// become "no limit", or an infinite one, downstream).
fn finite_joint_numbers(j: &urdf_rs::Joint, file: &Path, line: usize) -> Result<(), LoadError> {
    let (o, l) = (&j.origin, &j.limit);
    let fields = [
        ("origin xyz", o.xyz.iter().all(|v| v.is_finite())),
        ("origin rpy", o.rpy.iter().all(|v| v.is_finite())),
        ("limit lower", l.lower.is_finite()),
        ("limit upper", l.upper.is_finite()),
        ("limit effort", l.effort.is_finite()),
        ("limit velocity", l.velocity.is_finite()),
    ];
    match fields.iter().find(|(_, ok)| !ok) {
        Some((what, _)) => Err(err(
            file,
            format!(
                "line {line}: joint '{}': {what} must be finite (origin xyz {:?} rpy {:?}, limit lower {} upper {} \
                 effort {} velocity {})",
                j.name, *o.xyz, *o.rpy, l.lower, l.upper, l.effort, l.velocity
            ),
        )),
        None => Ok(()),
    }
}

fn unit_axis(joint: &urdf_rs::Joint, file: &Path, line: usize) -> Result<[f64; 3], LoadError> {
    let a = *joint.axis.xyz;
    let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    if !(norm.is_finite() && norm >= 1e-9) {
        return Err(err(file, format!("line {line}: joint '{}': axis has zero length", joint.name)));
    }
    Ok(a.map(|v| v / norm))
}

fn is_revolute(j: &urdf_rs::Joint) -> bool {
    matches!(j.joint_type, urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous)
}

/// The pose `(R, p)` of `joint`'s child frame in its parent's frame, with the joint at `q`.
fn joint_pose(joint: &urdf_rs::Joint, q: f64, axis: &[f64; 3]) -> (Mat3, [f64; 3]) {
    use urdf_rs::JointType;
    let r = rpy_to_rotation(*joint.origin.rpy);
    let p = *joint.origin.xyz;
    match joint.joint_type {
        JointType::Revolute | JointType::Continuous if q != 0.0 => (matmul(&r, &axis_angle(axis, q)), p),
        JointType::Prismatic if q != 0.0 => {
            let d = matvec(&r, &axis.map(|v| v * q));
            (r, [p[0] + d[0], p[1] + d[1], p[2] + d[2]])
        }
        _ => (r, p),
    }
}

/// `(rot, off)` ∘ `(r, p)`: the same arithmetic as the chain walk, so a serial URDF loads bit
/// for bit as before chain selection existed.
fn compose(rot: &Mat3, off: &[f64; 3], r: &Mat3, p: &[f64; 3]) -> (Mat3, [f64; 3]) {
    let o = matvec(rot, p);
    (matmul(rot, r), [o[0] + off[0], o[1] + off[1], o[2] + off[2]])
}

/// Parse `text` (the URDF in `file`) and reduce it to the chain `sel` picks.
pub fn chain(text: &str, file: &Path, sel: &ChainSelection) -> Result<Chain, LoadError> {
    let (seen_links, seen_joints) = prescan(text, file)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| err(file, format!("URDF: {e}")))?;
    let joint_line = |n: &str| seen_joints.get(n).map_or(0, |s| s.line);
    let link_index: BTreeMap<&str, usize> = robot.links.iter().enumerate().map(|(k, l)| (l.name.as_str(), k)).collect();
    // Tree structure: parent joint of every link, child joints of every link.
    let mut parent_of: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children_of: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (k, j) in robot.joints.iter().enumerate() {
        let line = joint_line(&j.name);
        finite_joint_numbers(j, file, line)?;
        let p = *link_index.get(j.parent.link.as_str()).ok_or_else(|| {
            err(
                file,
                format!("line {line}: joint '{}' names parent link '{}', which does not exist", j.name, j.parent.link),
            )
        })?;
        let c = *link_index.get(j.child.link.as_str()).ok_or_else(|| {
            err(
                file,
                format!("line {line}: joint '{}' names child link '{}', which does not exist", j.name, j.child.link),
            )
        })?;
        if let Some(other) = parent_of[c] {
            let o = &robot.joints[other].name;
            return Err(err(
                file,
                format!(
                    "line {line}: link '{}' is the child of joints '{o}' (line {}) and '{}': a URDF must be a tree \
                     (closed loops are not supported)",
                    j.child.link,
                    joint_line(o),
                    j.name
                ),
            ));
        }
        parent_of[c] = Some(k);
        children_of[p].push(k);
    }
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&l| parent_of[l].is_none()).collect();
    let root = match roots.as_slice() {
        [one] => *one,
        [] => return Err(err(file, "no root link: every link is some joint's child (a loop of joints)")),
        many => {
            return Err(err(
                file,
                format!("several root links: {:?}", many.iter().map(|&l| &robot.links[l].name).collect::<Vec<_>>()),
            ));
        }
    };
    // Every link reached from the root, each once (bounded: at most one parent per link).
    let mut order = vec![root];
    let mut k = 0;
    while k < order.len() {
        let l = order[k];
        order.extend(children_of[l].iter().map(|&j| link_index[robot.joints[j].child.link.as_str()]));
        k += 1;
    }
    if order.len() != robot.links.len() {
        let mut reached = vec![false; robot.links.len()];
        order.iter().for_each(|&l| reached[l] = true);
        let lost: Vec<&str> =
            (0..robot.links.len()).filter(|&l| !reached[l]).map(|l| robot.links[l].name.as_str()).collect();
        return Err(err(
            file,
            format!(
                "links {lost:?} are not connected to the root link '{}': their joints form a closed loop",
                robot.links[root].name
            ),
        ));
    }
    // Validated mass properties (None: no <inertial>).
    let mut inertial: Vec<Option<Inertial>> = Vec::with_capacity(robot.links.len());
    let mut notes = Vec::new();
    for name in &sel.accept_impossible_inertia {
        if !link_index.contains_key(name.as_str()) {
            return Err(err(file, format!("accept_impossible_inertia names '{name}', which is not a link")));
        }
    }
    for l in &robot.links {
        let s = seen_links.get(&l.name).copied().unwrap_or_default();
        let waived = sel.accept_impossible_inertia.contains(&l.name);
        inertial.push(if s.has_inertial { Some(link_inertial(l, s.line, file, waived, &mut notes)?) } else { None });
    }
    // Does the subtree under each link hold a revolute joint? (reverse BFS order: children first)
    let mut holds_revolute = vec![false; robot.links.len()];
    for &l in order.iter().rev() {
        holds_revolute[l] = children_of[l].iter().any(|&j| {
            let jt = &robot.joints[j];
            is_revolute(jt) || holds_revolute[link_index[jt.child.link.as_str()]]
        });
    }
    let find = |name: &str, key: &str| {
        link_index.get(name).copied().ok_or_else(|| err(file, format!("{key} = '{name}' is not a link of the URDF")))
    };
    let base = match &sel.base {
        Some(b) => find(b, "base")?,
        None => root,
    };
    let tip = match &sel.tip {
        Some(t) => find(t, "tip")?,
        None => {
            let mut at = base;
            loop {
                let branches: Vec<usize> = children_of[at]
                    .iter()
                    .copied()
                    .filter(|&j| {
                        let jt = &robot.joints[j];
                        is_revolute(jt) || holds_revolute[link_index[jt.child.link.as_str()]]
                    })
                    .collect();
                match branches.as_slice() {
                    [] => break at,
                    [one] => at = link_index[robot.joints[*one].child.link.as_str()],
                    many => {
                        return Err(err(
                            file,
                            format!(
                                "link '{}' branches into {} chains with revolute joints (through joints {:?}): choose \
                                 one with tip = \"LINK\" (--tip LINK)",
                                robot.links[at].name,
                                many.len(),
                                many.iter().map(|&j| &robot.joints[j].name).collect::<Vec<_>>()
                            ),
                        ));
                    }
                }
            }
        }
    };
    // The path base → tip (joint indices), by parent pointers from the tip.
    let mut path = Vec::new();
    let mut at = tip;
    while at != base {
        let Some(j) = parent_of[at] else {
            return Err(err(
                file,
                format!(
                    "tip link '{}' does not hang below base link '{}'",
                    robot.links[tip].name, robot.links[base].name
                ),
            ));
        };
        path.push(j);
        at = link_index[robot.joints[j].parent.link.as_str()];
    }
    path.reverse();
    let on_path: std::collections::BTreeSet<usize> = path.iter().copied().collect();
    for name in sel.locked.keys() {
        let ok = robot.joints.iter().enumerate().any(|(k, j)| &j.name == name && !on_path.contains(&k));
        if !ok {
            return Err(err(file, format!("locked joint '{name}' is not a joint off the chain")));
        }
    }

    let mut out = Chain {
        robot: robot.name.clone(),
        base: robot.links[base].name.clone(),
        tip: robot.links[tip].name.clone(),
        joints: Vec::new(),
        locked: Vec::new(),
        merged: Vec::new(),
        frames: Vec::new(),
        notes,
    };
    // Whether the current chain body has any link with <inertial>.
    let mut body_has_inertial = true;
    let mut body_link = base;
    // Pose of the current URDF link's frame in the frame of the last revolute joint.
    let (mut rot, mut off) = (IDENTITY, [0.0; 3]);
    let mut link = base;
    let mut next_on_path = path.iter().copied().peekable();
    loop {
        // Everything hanging off this path link (not the next path joint) joins the body.
        let next = next_on_path.peek().copied();
        let mut stack: Vec<(usize, Mat3, [f64; 3])> =
            children_of[link].iter().rev().filter(|&&j| Some(j) != next).map(|&j| (j, rot, off)).collect();
        while let Some((j, r0, p0)) = stack.pop() {
            let jt = &robot.joints[j];
            let line = joint_line(&jt.name);
            let q = match jt.joint_type {
                urdf_rs::JointType::Fixed => 0.0,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous | urdf_rs::JointType::Prismatic => {
                    let q = sel.locked.get(&jt.name).copied().unwrap_or(0.0);
                    let (lo, hi) = (jt.limit.lower, jt.limit.upper);
                    let limited = !matches!(jt.joint_type, urdf_rs::JointType::Continuous) && lo < hi;
                    if !q.is_finite() || (limited && !(lo..=hi).contains(&q)) {
                        return Err(err(
                            file,
                            format!("line {line}: joint '{}' locked at {q}, outside its limits [{lo}, {hi}]", jt.name),
                        ));
                    }
                    out.locked.push((jt.name.clone(), q));
                    q
                }
                ref other => {
                    return Err(err(
                        file,
                        format!("line {line}: joint '{}' is {other:?} and off the chain: it cannot be locked", jt.name),
                    ));
                }
            };
            let axis = if q != 0.0 { unit_axis(jt, file, line)? } else { [0.0, 0.0, 1.0] };
            let (r, p) = joint_pose(jt, q, &axis);
            let (r1, p1) = compose(&r0, &p0, &r, &p);
            let c = link_index[jt.child.link.as_str()];
            attach(&mut out, &mut body_has_inertial, &inertial, &robot, c, &r1, &p1);
            stack.extend(children_of[c].iter().rev().map(|&j| (j, r1, p1)));
        }
        let Some(j) = next_on_path.next() else { break };
        let jt = &robot.joints[j];
        let line = joint_line(&jt.name);
        let (r_joint, p_joint) = (rpy_to_rotation(*jt.origin.rpy), *jt.origin.xyz);
        let (r1, p1) = compose(&rot, &off, &r_joint, &p_joint);
        let child = link_index[jt.child.link.as_str()];
        match jt.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                moving_body_check(&out, body_has_inertial, body_link, &robot, &seen_links, file)?;
                let axis = unit_axis(jt, file, line)?;
                let continuous = matches!(jt.joint_type, urdf_rs::JointType::Continuous);
                let (lo, hi) = (jt.limit.lower, jt.limit.upper);
                if !continuous && lo > hi {
                    return Err(err(file, format!("line {line}: joint '{}': limit lower {lo} > upper {hi}", jt.name)));
                }
                let limits = JointLimits {
                    position_rad: (!continuous && lo < hi).then_some([lo, hi]),
                    effort_nm: (jt.limit.effort.is_finite() && jt.limit.effort > 0.0).then_some(jt.limit.effort),
                    velocity_rad_per_s: (jt.limit.velocity.is_finite() && jt.limit.velocity > 0.0)
                        .then_some(jt.limit.velocity),
                };
                body_has_inertial = inertial[child].is_some();
                out.joints.push(ChainJoint {
                    name: jt.name.clone(),
                    xyz: p1,
                    rpy: rotation_to_rpy(&r1),
                    axis,
                    body: inertial[child].unwrap_or(Inertial {
                        mass_kg: 0.0,
                        com_m: [0.0; 3],
                        inertia_com_kg_m2: [[0.0; 3]; 3],
                    }),
                    limits,
                });
                body_link = child;
                (rot, off) = (IDENTITY, [0.0; 3]);
            }
            urdf_rs::JointType::Fixed => {
                attach(&mut out, &mut body_has_inertial, &inertial, &robot, child, &r1, &p1);
                (rot, off) = (r1, p1);
            }
            ref other => {
                return Err(err(
                    file,
                    format!(
                        "line {line}: joint '{}' is {other:?}: only revolute, continuous and fixed joints can be on \
                         the chain '{}' → '{}'",
                        jt.name, out.base, out.tip
                    ),
                ));
            }
        }
        link = child;
    }
    moving_body_check(&out, body_has_inertial, body_link, &robot, &seen_links, file)?;
    if out.joints.is_empty() {
        let others: Vec<String> = robot.joints.iter().map(|j| format!("'{}' ({:?})", j.name, j.joint_type)).collect();
        return Err(err(
            file,
            format!(
                "no revolute joints on the chain '{}' → '{}' (joints of the URDF: {})",
                out.base,
                out.tip,
                others.join(", ")
            ),
        ));
    }
    Ok(out)
}

/// Merge link `c` (at `(r, p)` in the current body's frame) into the current chain body, or
/// note it as a frame.
fn attach(
    out: &mut Chain,
    body_has_inertial: &mut bool,
    inertial: &[Option<Inertial>],
    robot: &urdf_rs::Robot,
    c: usize,
    r: &Mat3,
    p: &[f64; 3],
) {
    let name = robot.links[c].name.clone();
    let Some(b) = inertial[c] else {
        out.frames.push(name);
        return;
    };
    let massless = b.mass_kg == 0.0 && b.inertia_com_kg_m2.iter().flatten().all(|&v| v == 0.0);
    match out.joints.last_mut() {
        Some(last) => {
            *body_has_inertial = true;
            if !massless {
                last.body = merge(&last.body, &b, r, p);
            }
            out.merged.push((name, Some(last.name.clone())));
        }
        None => out.merged.push((name, None)),
    }
}

/// A moving body without any `<inertial>` is an error naming its link.
fn moving_body_check(
    out: &Chain,
    has_inertial: bool,
    link: usize,
    robot: &urdf_rs::Robot,
    seen: &BTreeMap<String, Seen>,
    file: &Path,
) -> Result<(), LoadError> {
    match out.joints.last() {
        Some(j) if !has_inertial => {
            let name = &robot.links[link].name;
            let line = seen.get(name).map_or(0, |s| s.line);
            Err(err(
                file,
                format!(
                    "line {line}: link '{name}' is moved by joint '{}' but has no <inertial>, nor does any link fixed \
                     to it: give its mass, centre of mass and inertia",
                    j.name
                ),
            ))
        }
        _ => Ok(()),
    }
}
