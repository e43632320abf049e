//! Arms and configurations shared by the integration tests and the benchmark.
#![allow(dead_code)]

use fw_core::*;

pub const G: f64 = 9.81;

pub fn limits<const M: usize>() -> Limits<f64, M> {
    Limits {
        torque_limit_nm: [5.0; M],
        link_angle_limit_rad: [7.0; M],
        link_velocity_limit_rad_per_s: [20.0; M],
        motor_angle_limit_rad: [2000.0; M],
        motor_velocity_limit_rad_per_s: [3000.0; M],
    }
}

pub fn config<const M: usize>(model: ArmModelSpec<M>, feedforward: FeedforwardSpec<M>) -> Config<M> {
    Config {
        model,
        feedforward,
        position_gain_nm_per_rad: [2.0; M],
        velocity_feedback: [VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.05 }; M],
        sample_period_s: 1e-4,
        limits: limits(),
        plant_link_damping_nm_s_per_rad: None,
        supervision: fw_core::Supervision::OFF,
    }
}

/// Single link in a vertical plane, angle from the horizontal, lifting for positive angles:
/// `g_l = m g l_c cos θ`.
pub const SINGLE_MASS_KG: f64 = 2.0;
pub const SINGLE_COM_M: f64 = 0.3;

pub fn single_link(spring: SpringSpec, gear_ratio: f64) -> ArmModelSpec<1> {
    ArmModelSpec {
        gear_ratio: [gear_ratio],
        springs: [spring],
        gravity: GravitySpec {
            gravity_m_per_s2: [0.0, 0.0, -G],
            joints: [JointGravitySpec {
                link_mass_kg: SINGLE_MASS_KG,
                link_com_m: [SINGLE_COM_M, 0.0, 0.0],
                rotor_mass_kg: 0.4,
                ..JointGravitySpec::revolute([0.0, 0.0, 0.2], [0.0, -1.0, 0.0])
            }],
        },
    }
}

/// Planar 2R arm in a vertical plane; rotor 2 (mass `PLANAR_ROTOR2_KG`) sits at joint 2 on link 1.
pub const PLANAR: (f64, f64, f64, f64, f64) = (3.0, 2.0, 0.6, 0.25, 0.3); // m1, m2, l1, lc1, lc2
pub const PLANAR_ROTOR2_KG: f64 = 0.8;

pub fn planar2(springs: [SpringSpec; 2], gear_ratio: [f64; 2]) -> ArmModelSpec<2> {
    let (m1, m2, l1, lc1, lc2) = PLANAR;
    ArmModelSpec {
        gear_ratio,
        springs,
        gravity: GravitySpec {
            gravity_m_per_s2: [0.0, 0.0, -G],
            joints: [
                JointGravitySpec {
                    link_mass_kg: m1,
                    link_com_m: [lc1, 0.0, 0.0],
                    rotor_mass_kg: 1.1,
                    ..JointGravitySpec::revolute([0.0, 0.0, 0.4], [0.0, -1.0, 0.0])
                },
                JointGravitySpec {
                    link_mass_kg: m2,
                    link_com_m: [lc2, 0.0, 0.0],
                    rotor_mass_kg: PLANAR_ROTOR2_KG,
                    ..JointGravitySpec::revolute([l1, 0.0, 0.0], [0.0, -1.0, 0.0])
                },
            ],
        },
    }
}

/// `(g_1, g_2)` of [`planar2`] by hand: rotor 2 is a point mass at the end of link 1.
pub fn planar2_gravity(q1: f64, q2: f64) -> (f64, f64) {
    let (m1, m2, l1, lc1, lc2) = PLANAR;
    let g2 = m2 * lc2 * G * (q1 + q2).cos();
    let g1 = (m1 * lc1 + (m2 + PLANAR_ROTOR2_KG) * l1) * G * q1.cos() + g2;
    (g1, g2)
}

/// A Puma-560-like 6-joint arm: link masses and centres of mass from Armstrong, Khatib &
/// Burdick (1986) as tabulated in Corke's Robotics Toolbox, standard-DH geometry written as URDF
/// origins, gear ratios of the Puma's drives, harmonic-drive-like springs.
pub fn puma_like(spring: SpringSpec) -> ArmModelSpec<6> {
    use core::f64::consts::FRAC_PI_2;
    let j = |xyz: [f64; 3], roll: f64, m: f64, com: [f64; 3], rotor: f64| JointGravitySpec {
        origin_xyz_m: xyz,
        origin_rpy_rad: [roll, 0.0, 0.0],
        axis: [0.0, 0.0, 1.0],
        link_mass_kg: m,
        link_com_m: com,
        rotor_mass_kg: rotor,
    };
    ArmModelSpec {
        gear_ratio: [62.61, 107.815, 53.7063, 76.0364, 71.923, 76.686],
        springs: [spring; 6],
        gravity: GravitySpec {
            gravity_m_per_s2: [0.0, 0.0, -G],
            joints: [
                j([0.0, 0.0, 0.6718], 0.0, 0.0, [0.0; 3], 0.0),
                j([0.0, 0.0, 0.0], -FRAC_PI_2, 17.4, [0.068, 0.006, -0.016], 1.0),
                j([0.4318, 0.0, 0.15005], 0.0, 4.8, [0.0, -0.070, 0.014], 0.8),
                j([0.0203, -0.4318, 0.0], FRAC_PI_2, 0.82, [0.0, 0.0, -0.019], 0.4),
                j([0.0, 0.0, 0.0], -FRAC_PI_2, 0.34, [0.0; 3], 0.3),
                j([0.0, 0.0, 0.0], FRAC_PI_2, 0.09, [0.0, 0.0, 0.032], 0.2),
            ],
        },
    }
}

pub fn linear(k_link: f64) -> SpringSpec {
    SpringSpec::Linear { stiffness_link_side_nm_per_rad: k_link }
}

pub fn cubic(k_link: f64) -> SpringSpec {
    SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad: k_link, cubic_link_side_nm_per_rad3: 2.0e4 * k_link }
}

pub fn harmonic() -> SpringSpec {
    SpringSpec::HarmonicDrive {
        k1_link_side_nm_per_rad: 3.1e4,
        k2_link_side_nm_per_rad: 5.0e4,
        k3_link_side_nm_per_rad: 5.7e4,
        t1_link_side_nm: 14.0,
        t2_link_side_nm: 48.0,
    }
}

/// All spring laws, for tests that must hold for every one.
pub fn all_springs() -> [SpringSpec; 3] {
    [linear(2.0e4), cubic(2.0e4), harmonic()]
}

/// xorshift64*, reproducible without a dependency.
pub struct Rng(pub u64);
impl Rng {
    /// Uniform in [-1, 1).
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }
}
