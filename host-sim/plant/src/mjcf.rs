//! The plant as a MuJoCo model (MJCF), for comparing against MuJoCo on the same numbers
//! (`host-sim/plant/benches/mujoco/`). Nothing here depends on MuJoCo.
//!
//! The equivalence: every body of [`crate::dynamics::Dynamics`]' tree becomes an MJCF body with
//! one hinge — link `i` and rotor `i` are both children of link `i−1` (the world for `i = 1`),
//! at joint `i`'s origin, turning about joint `i`'s axis, exactly as
//! [`RotorMounting::PrecedingLink`] places them. The spring of joint `i` is a fixed tendon
//! `L = θ_l,i − θ_m,i / N_i` with stiffness `K_l` (link side) and rest length 0: its potential
//! `½ K_l L² = ½ K_l (δ / N)²` with `δ = N θ_l − θ_m` is the plant's, so it pushes the link with
//! `−K_l δ / N = −N k_1` and the rotor with `K_l δ / N² = k_1`. Viscous friction is the hinges'
//! `damping`; the motor torques are `motor` actuators on the rotor hinges. MuJoCo's springs are
//! linear: [`linearized`] replaces each spring by its stiffness at zero deflection, and the
//! comparison is made on that arm on both sides.
//!
//! MuJoCo's compiler rejects inertias that no mass distribution has (principal moments violating
//! `A + B ≥ C`); the plant's CRBA does not care. [`comparable`] makes an arm MuJoCo accepts, and
//! both sides then run that arm: springs linearized at zero deflection; a body turning about a
//! fixed axis `a` (a child of the world) only ever shows its inertia about `a`, so an unphysical
//! inertia there (puma6's link 1: `I_zz` alone, no mass) is completed exactly by adding
//! `λ (1 − a aᵀ)` (`aᵀ I a` unchanged, smallest such `λ`) and, for a positive mass, 1 g on the
//! axis; any other unphysical inertia (puma6's link 3, whose
//! published moments have `I_xx + I_yy < I_zz`) gets its smallest principal moment raised to the
//! bound, a change of the model that is reported. Compute cost is the same on either side.

use crate::arm::{Arm, RotorMounting};
use fw_core::SpringSpec;
use fw_core::gravity::rpy_to_rotation;
use std::fmt::Write;

/// The arm with every spring replaced by a linear one of its stiffness at zero deflection.
pub fn linearized(arm: &Arm) -> Arm {
    let mut out = arm.clone();
    for j in &mut out.joints {
        let k = match j.drive.spring {
            SpringSpec::Linear { stiffness_link_side_nm_per_rad } => stiffness_link_side_nm_per_rad,
            SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad, .. } => stiffness_link_side_nm_per_rad,
            SpringSpec::HarmonicDrive { k1_link_side_nm_per_rad, .. } => k1_link_side_nm_per_rad,
        };
        j.drive.spring = SpringSpec::Linear { stiffness_link_side_nm_per_rad: k };
    }
    out
}

/// The arm both sides of the MuJoCo comparison run (see the module doc), and what was changed.
pub fn comparable(arm: &Arm) -> (Arm, Vec<String>) {
    let mut out = linearized(arm);
    let mut notes = vec!["springs linearized at zero deflection".to_string()];
    for (i, j) in out.joints.iter_mut().enumerate() {
        if i == 0 && j.link.mass_kg == 0.0 {
            // A point mass on the fixed axis has neither kinetic nor gravitational energy.
            j.link.mass_kg = 1e-3;
            j.link.com_m = [0.0; 3];
            notes.push(format!("link '{}': 1 g on its fixed axis for MuJoCo's positive mass (same dynamics)", j.name));
        }
        let before = j.link.inertia_com_kg_m2;
        if physical(&before) {
            continue;
        }
        if i == 0 {
            j.link.inertia_com_kg_m2 = completed_about_axis(&before, &j.axis);
            notes.push(format!("link '{}': inertia completed perpendicular to its fixed axis (same dynamics)", j.name));
        } else {
            j.link.inertia_com_kg_m2 = nearest_physical(&before);
            notes.push(format!(
                "link '{}': inertia {:?} -> {:?} kg m^2 (triangle inequality)",
                j.name, before, j.link.inertia_com_kg_m2
            ));
        }
    }
    (out, notes)
}

/// Raise the smallest principal moment so that `A + B ≥ C` (with a 1e-9 relative margin).
fn nearest_physical(inertia: &Mat3) -> Mat3 {
    let e = nalgebra::Matrix3::from_fn(|r, c| inertia[r][c]).symmetric_eigen();
    let mut v = e.eigenvalues;
    let order = {
        let mut o = [0, 1, 2];
        o.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        o
    };
    let (small, mid, large) = (order[0], order[1], order[2]);
    v[small] = v[small].max(v[large] - v[mid]) * (1.0 + 1e-9);
    let m = e.eigenvectors * nalgebra::Matrix3::from_diagonal(&v) * e.eigenvectors.transpose();
    core::array::from_fn(|r| core::array::from_fn(|c| 0.5 * (m[(r, c)] + m[(c, r)])))
}

/// MJCF joint names of link `i` and rotor `i` (the order of the plant's `q = [θ_l; θ_m]`).
pub fn joint_names(arm: &Arm) -> Vec<String> {
    let links = arm.joints.iter().map(|j| format!("link_{}", j.name));
    let rotors = arm.joints.iter().map(|j| format!("rotor_{}", j.name));
    links.chain(rotors).collect()
}

type Mat3 = [[f64; 3]; 3];

fn physical(inertia: &Mat3) -> bool {
    let e = nalgebra::Matrix3::from_fn(|r, c| inertia[r][c]).symmetric_eigenvalues();
    let tol = 1e-12 * e.amax();
    e.iter().all(|&v| v >= -tol) && (0..3).all(|k| e[k] <= e[(k + 1) % 3] + e[(k + 2) % 3] + tol)
}

/// `fullinertia="ixx iyy izz ixy ixz iyz"`.
fn full_inertia(i: &Mat3) -> String {
    format!("{:e} {:e} {:e} {:e} {:e} {:e}", i[0][0], i[1][1], i[2][2], i[0][1], i[0][2], i[1][2])
}

fn inertial(mass: f64, com: &[f64; 3], inertia: &Mat3) -> String {
    format!(
        "<inertial pos=\"{:e} {:e} {:e}\" mass=\"{mass:e}\" fullinertia=\"{}\"/>",
        com[0],
        com[1],
        com[2],
        full_inertia(inertia)
    )
}

/// Complete an inertia seen only about the fixed axis `a` (see the module doc).
fn completed_about_axis(inertia: &Mat3, a: &[f64; 3]) -> Mat3 {
    let add = |lambda: f64| -> Mat3 {
        core::array::from_fn(|r| {
            core::array::from_fn(|c| inertia[r][c] + lambda * (if r == c { 1.0 } else { 0.0 } - a[r] * a[c]))
        })
    };
    if physical(inertia) {
        return *inertia;
    }
    let trace = inertia[0][0] + inertia[1][1] + inertia[2][2];
    let (mut lo, mut hi) = (0.0, trace.max(1e-12));
    while !physical(&add(hi)) {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if physical(&add(mid)) { hi = mid } else { lo = mid }
    }
    // A 1e-9 relative margin: MuJoCo checks the triangle inequality on its own eigenvalues.
    add(hi * (1.0 + 1e-9))
}

/// The MJCF of `arm` (linear springs, physical inertias, no Coulomb friction, rotors on the
/// preceding link: what [`comparable`] makes),
/// integrated by MuJoCo's classical RK4 at `timestep_s`, contacts off.
pub fn to_mjcf(arm: &Arm, timestep_s: f64) -> Result<String, String> {
    if arm.mounting != RotorMounting::PrecedingLink {
        return Err("only rotors on the preceding link have an MJCF equivalent here".into());
    }
    for j in &arm.joints {
        let d = &j.drive;
        if d.link_coulomb_nm != 0.0 || d.motor_coulomb_nm != 0.0 {
            return Err(format!(
                "joint '{}': Coulomb friction (MuJoCo's frictionloss is a constraint, not the plant's smoothed law)",
                j.name
            ));
        }
        if !matches!(d.spring, SpringSpec::Linear { .. }) {
            return Err(format!("joint '{}': MuJoCo's tendon springs are linear (see `linearized`)", j.name));
        }
    }
    let g = arm.gravity_m_per_s2;
    let mut x = String::new();
    let _ = writeln!(x, "<mujoco model=\"{}\">", arm.name);
    let _ = writeln!(
        x,
        "  <option timestep=\"{timestep_s:e}\" integrator=\"RK4\" gravity=\"{:e} {:e} {:e}\">",
        g[0], g[1], g[2]
    );
    let _ = writeln!(x, "    <flag contact=\"disable\"/>\n  </option>");
    let _ = writeln!(x, "  <worldbody>");
    let mut closing = Vec::new();
    for (i, j) in arm.joints.iter().enumerate() {
        let indent = "  ".repeat(i + 2);
        let r = rpy_to_rotation(j.origin_rpy_rad);
        // The body frame's x and y axes in the parent frame: R's columns.
        let frame = format!(
            "pos=\"{:e} {:e} {:e}\" xyaxes=\"{:e} {:e} {:e} {:e} {:e} {:e}\"",
            j.origin_xyz_m[0],
            j.origin_xyz_m[1],
            j.origin_xyz_m[2],
            r[0][0],
            r[1][0],
            r[2][0],
            r[0][1],
            r[1][1],
            r[2][1]
        );
        let axis = format!("axis=\"{:e} {:e} {:e}\"", j.axis[0], j.axis[1], j.axis[2]);
        let d = &j.drive;
        let rotor =
            crate::dynamics::rotor_inertia(&j.axis, d.rotor_axial_inertia_kg_m2, d.rotor_transverse_inertia_kg_m2);
        if !physical(&rotor) {
            return Err(format!("joint '{}': rotor inertia violates the triangle inequality", j.name));
        }
        let _ = writeln!(x, "{indent}<body name=\"rotor_{}\" {frame}>", j.name);
        let _ = writeln!(x, "{indent}  {}", inertial(d.rotor_mass_kg, &[0.0; 3], &rotor));
        let _ = writeln!(
            x,
            "{indent}  <joint name=\"rotor_{}\" type=\"hinge\" {axis} damping=\"{:e}\"/>",
            j.name, d.motor_viscous_nm_s_per_rad
        );
        let _ = writeln!(x, "{indent}</body>");
        let link = j.link.inertia_com_kg_m2;
        if !(physical(&link) && j.link.mass_kg > 0.0) {
            return Err(format!(
                "link of joint '{}': zero mass or an inertia violating the triangle inequality (see `comparable`)",
                j.name
            ));
        }
        let _ = writeln!(x, "{indent}<body name=\"link_{}\" {frame}>", j.name);
        let _ = writeln!(x, "{indent}  {}", inertial(j.link.mass_kg, &j.link.com_m, &link));
        let _ = writeln!(
            x,
            "{indent}  <joint name=\"link_{}\" type=\"hinge\" {axis} damping=\"{:e}\"/>",
            j.name, d.link_viscous_nm_s_per_rad
        );
        closing.push(format!("{indent}</body>"));
    }
    for c in closing.iter().rev() {
        let _ = writeln!(x, "{c}");
    }
    let _ = writeln!(x, "  </worldbody>\n  <tendon>");
    for j in &arm.joints {
        let SpringSpec::Linear { stiffness_link_side_nm_per_rad: k } = j.drive.spring else { unreachable!() };
        let _ = writeln!(
            x,
            "    <fixed name=\"spring_{n}\" stiffness=\"{k:e}\" springlength=\"0 0\">\
             <joint joint=\"link_{n}\" coef=\"1\"/><joint joint=\"rotor_{n}\" coef=\"{:e}\"/></fixed>",
            -1.0 / j.drive.gear_ratio,
            n = j.name
        );
    }
    let _ = writeln!(x, "  </tendon>\n  <actuator>");
    for j in &arm.joints {
        let _ = writeln!(
            x,
            "    <motor name=\"motor_{n}\" joint=\"rotor_{n}\" gear=\"1\" ctrllimited=\"false\"/>",
            n = j.name
        );
    }
    let _ = writeln!(x, "  </actuator>\n</mujoco>");
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::load::load_named;

    #[test]
    fn puma6_exports_with_one_rotor_and_one_tendon_per_joint() {
        let (arm, notes) = comparable(&load_named("puma6").unwrap());
        assert_eq!(notes.len(), 4, "{notes:?}");
        let x = to_mjcf(&arm, 25e-6).unwrap();
        assert_eq!(x.matches("<body ").count(), 12);
        assert_eq!(x.matches("<fixed ").count(), 6);
        assert_eq!(x.matches("<motor ").count(), 6);
        assert!(to_mjcf(&load_named("puma6").unwrap(), 25e-6).is_err(), "harmonic-drive springs are not linear");
        assert!(to_mjcf(&linearized(&load_named("puma6").unwrap()), 25e-6).is_err(), "link 3's inertia");
    }

    #[test]
    fn completing_a_fixed_axis_inertia_keeps_the_axial_moment() {
        let i = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.35]];
        let c = completed_about_axis(&i, &[0.0, 0.0, 1.0]);
        assert!(physical(&c) && !physical(&i));
        assert_eq!(c[2][2], 0.35);
        assert!((c[0][0] - 0.175).abs() < 1e-9 && c[0][1] == 0.0);
        // puma6's link 3 (Armstrong et al.): 0.066 + 0.0125 < 0.086.
        let p = nearest_physical(&[[0.066, 0.0, 0.0], [0.0, 0.0125, 0.0], [0.0, 0.0, 0.086]]);
        assert!(physical(&p) && (p[1][1] - 0.02).abs() < 1e-9 && (p[2][2] - 0.086).abs() < 1e-15);
    }
}
