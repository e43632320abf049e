//! Arm fixtures built in code (no URDF), for tests here and in the crates that use the plant
//! (moved from `dynamics`' tests so that other crates' tests can share them).

use crate::arm::{Arm, Drive, Inertial, Joint, RotorMounting};
use fw_core::SpringSpec;

/// A drive with gear ratio 100, a linear 10⁴ N·m/rad spring, no friction, no encoders.
pub fn drive(rotor_mass: f64, axial: f64, transverse: f64) -> Drive {
    Drive {
        gear_ratio: 100.0,
        rotor_axial_inertia_kg_m2: axial,
        rotor_transverse_inertia_kg_m2: transverse,
        rotor_mass_kg: rotor_mass,
        spring: SpringSpec::Linear { stiffness_link_side_nm_per_rad: 1e4 },
        link_viscous_nm_s_per_rad: 0.0,
        link_coulomb_nm: 0.0,
        motor_viscous_nm_s_per_rad: 0.0,
        motor_coulomb_nm: 0.0,
        torque_limit_nm: 1.0,
        motor_encoder_counts_per_rev: None,
        link_encoder_counts_per_rev: None,
    }
}

fn rod(mass: f64, com: f64, inertia_com: f64) -> Inertial {
    // Inertia about the body y axis (the planar arm rotates about −y).
    Inertial {
        mass_kg: mass,
        com_m: [com, 0.0, 0.0],
        inertia_com_kg_m2: [[0.001, 0.0, 0.0], [0.0, inertia_com, 0.0], [0.0, 0.0, inertia_com]],
    }
}

/// The [`planar2`] fixture's parameters: m1, m2, l1, lc1, lc2, I1, I2, rotor 2 mass, J1, J2.
pub const PLANAR2: (f64, f64, f64, f64, f64, f64, f64, f64, f64, f64) =
    (3.0, 2.0, 0.6, 0.25, 0.3, 0.05, 0.03, 0.8, 3e-5, 2e-5);

/// A planar two-link arm (both joints about −y) with known closed-form dynamics.
pub fn planar2(mounting: RotorMounting) -> Arm {
    let (m1, m2, l1, lc1, lc2, i1, i2, mr2, j1, j2) = PLANAR2;
    Arm {
        name: "planar2".into(),
        gravity_m_per_s2: [0.0, 0.0, -9.81],
        mounting,
        joints: vec![
            Joint {
                name: "j1".into(),
                origin_xyz_m: [0.0, 0.0, 0.3],
                origin_rpy_rad: [0.0; 3],
                axis: [0.0, -1.0, 0.0],
                link: rod(m1, lc1, i1),
                drive: drive(1.0, j1, 1e-4),
                limits: Default::default(),
            },
            Joint {
                name: "j2".into(),
                origin_xyz_m: [l1, 0.0, 0.0],
                origin_rpy_rad: [0.0; 3],
                axis: [0.0, -1.0, 0.0],
                link: rod(m2, lc2, i2),
                drive: drive(mr2, j2, 1e-4),
                limits: Default::default(),
            },
        ],
    }
}

/// A spatial 3-joint arm with a roll joint after a pitch joint, so `M_12` depends on `q`.
pub fn spatial3(mounting: RotorMounting) -> Arm {
    let link = |m: f64, c: [f64; 3]| Inertial {
        mass_kg: m,
        com_m: c,
        inertia_com_kg_m2: [[0.02, 0.001, 0.0], [0.001, 0.03, 0.002], [0.0, 0.002, 0.01]],
    };
    Arm {
        name: "spatial3".into(),
        gravity_m_per_s2: [0.0, 0.0, -9.81],
        mounting,
        joints: vec![
            Joint {
                name: "yaw".into(),
                origin_xyz_m: [0.0, 0.0, 0.4],
                origin_rpy_rad: [0.0; 3],
                axis: [0.0, 0.0, 1.0],
                link: link(4.0, [0.0, 0.02, 0.1]),
                drive: drive(0.6, 4e-5, 2e-4),
                limits: Default::default(),
            },
            Joint {
                name: "pitch".into(),
                origin_xyz_m: [0.0, 0.05, 0.2],
                origin_rpy_rad: [0.3, 0.0, 0.0],
                axis: [0.0, 1.0, 0.0],
                link: link(3.0, [0.2, 0.0, 0.01]),
                drive: drive(0.5, 3e-5, 1.5e-4),
                limits: Default::default(),
            },
            Joint {
                name: "roll".into(),
                origin_xyz_m: [0.4, 0.0, 0.0],
                origin_rpy_rad: [0.0, 0.2, -0.1],
                axis: [1.0, 0.0, 0.0],
                link: link(1.5, [0.1, 0.03, 0.0]),
                drive: drive(0.3, 1e-5, 8e-5),
                limits: Default::default(),
            },
        ],
    }
}
