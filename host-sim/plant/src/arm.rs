//! The description of an elastic-joint arm: links (as a URDF gives them) and drives (gear,
//! rotor, spring, friction, limits, encoders), and its conversion to fw-core's model.

use fw_core::{ArmModelSpec, GravitySpec, JointGravitySpec, SpringSpec};

/// Mass properties of a body in its own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertial {
    /// kg
    pub mass_kg: f64,
    /// Centre of mass, m.
    pub com_m: [f64; 3],
    /// Rotational inertia about the centre of mass, in the body frame's axes, kg·m².
    pub inertia_com_kg_m2: [[f64; 3]; 3],
}

/// Where a rotor's stator sits (Section 3.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RotorMounting {
    /// Stator `i` fixed to link `i−1` (the base for `i = 1`): the rotor moves with that link and
    /// spins about joint `i`'s axis, giving the strictly upper triangular gyroscopic `M_12`
    /// (Section 3.2.3).
    #[default]
    PrecedingLink,
    /// The rotor's spin is referred to an inertial frame: its axial kinetic energy is
    /// `½ J θ̇_m²` alone and `M_12 = 0` (Section 3.2.4). Its mass and transverse inertia still
    /// ride on link `i−1`.
    Inertial,
}

/// The drive of one joint (motor side unless named otherwise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// Gear ratio `N` (motor angle per link angle).
    pub gear_ratio: f64,
    /// Rotor inertia about its spin axis, kg·m².
    pub rotor_axial_inertia_kg_m2: f64,
    /// Rotor inertia about an axis across its spin axis, through its centre, kg·m².
    pub rotor_transverse_inertia_kg_m2: f64,
    /// Rotor mass (on the joint axis, at the joint origin), kg.
    pub rotor_mass_kg: f64,
    /// Link-side spring law.
    pub spring: SpringSpec,
    /// Link-side viscous friction, N·m·s/rad.
    pub link_viscous_nm_s_per_rad: f64,
    /// Link-side Coulomb friction, N·m.
    pub link_coulomb_nm: f64,
    /// Motor-side viscous friction, N·m·s/rad.
    pub motor_viscous_nm_s_per_rad: f64,
    /// Motor-side Coulomb friction, N·m.
    pub motor_coulomb_nm: f64,
    /// Motor torque limit, N·m.
    pub torque_limit_nm: f64,
    /// Motor encoder counts per motor revolution (`None`: ideal).
    pub motor_encoder_counts_per_rev: Option<u32>,
    /// Link-side encoder counts per link revolution (`None`: ideal).
    pub link_encoder_counts_per_rev: Option<u32>,
}

/// A joint's range as the URDF gives it.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointLimits {
    /// `[lower, upper]`, rad (`None`: continuous, or a revolute joint without `<limit>`).
    pub position_rad: Option<[f64; 2]>,
    /// `effort`, N·m at the link (`None`: not given).
    pub effort_nm: Option<f64>,
    /// `velocity`, rad/s (`None`: not given).
    pub velocity_rad_per_s: Option<f64>,
}

/// One revolute joint with the link it moves and its drive.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// URDF joint name.
    pub name: String,
    /// Joint origin in the parent link frame, m.
    pub origin_xyz_m: [f64; 3],
    /// Joint origin roll/pitch/yaw, rad.
    pub origin_rpy_rad: [f64; 3],
    /// Unit rotation axis in the joint frame.
    pub axis: [f64; 3],
    /// The child link's mass properties in the joint frame.
    pub link: Inertial,
    /// The drive.
    pub drive: Drive,
    /// Position, effort and velocity limits (the URDF's, tightened by the drives file).
    pub limits: JointLimits,
}

/// A serial elastic-joint arm.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    /// Arm name.
    pub name: String,
    /// Gravity in the base frame, m/s².
    pub gravity_m_per_s2: [f64; 3],
    /// Rotor mounting (for every joint).
    pub mounting: RotorMounting,
    /// Joints from the base outwards.
    pub joints: Vec<Joint>,
}

impl Arm {
    /// Number of elastic joints `m` (the plant has `2m` coordinates).
    pub fn joint_count(&self) -> usize {
        self.joints.len()
    }

    /// fw-core's model of this arm (gear ratios, springs, gravity of links and rotors): the one
    /// model both the controller and the plant use. `None` if `M` is not the joint count.
    pub fn arm_model_spec<const M: usize>(&self) -> Option<ArmModelSpec<M>> {
        if self.joints.len() != M {
            return None;
        }
        let j = |i: usize| &self.joints[i];
        Some(ArmModelSpec {
            gear_ratio: core::array::from_fn(|i| j(i).drive.gear_ratio),
            springs: core::array::from_fn(|i| j(i).drive.spring),
            gravity: GravitySpec {
                gravity_m_per_s2: self.gravity_m_per_s2,
                joints: core::array::from_fn(|i| JointGravitySpec {
                    origin_xyz_m: j(i).origin_xyz_m,
                    origin_rpy_rad: j(i).origin_rpy_rad,
                    axis: j(i).axis,
                    link_mass_kg: j(i).link.mass_kg,
                    link_com_m: j(i).link.com_m,
                    rotor_mass_kg: j(i).drive.rotor_mass_kg,
                }),
            },
        })
    }
}
