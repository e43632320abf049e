//! One elastic joint driving one link (Spong 1987), with fw-core's spring and gravity models:
//!
//! `I θ̈_l + b_l θ̇_l + g_l(θ_l) + N k_1(δ) = 0`, `J θ̈_m + b_m θ̇_m − k_1(δ) = u`,
//! `δ = N θ_l − θ_m`.
//!
//! For a single link whose rotor is mounted on the base this is the exact model (3.1): the
//! rotor's angular velocity is `θ̇_m`, so `M = diag(I, J)` and there is no gyroscopic coupling.

use fw_core::{ArmModel, ArmModelSpec, ConfigError};

/// Plant state.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct State {
    /// θ_l, rad
    pub link_angle_rad: f64,
    /// θ̇_l, rad/s
    pub link_velocity_rad_per_s: f64,
    /// θ_m, rad (motor side)
    pub motor_angle_rad: f64,
    /// θ̇_m, rad/s
    pub motor_velocity_rad_per_s: f64,
}

impl State {
    fn axpy(&self, h: f64, d: &State) -> State {
        State {
            link_angle_rad: self.link_angle_rad + h * d.link_angle_rad,
            link_velocity_rad_per_s: self.link_velocity_rad_per_s + h * d.link_velocity_rad_per_s,
            motor_angle_rad: self.motor_angle_rad + h * d.motor_angle_rad,
            motor_velocity_rad_per_s: self.motor_velocity_rad_per_s + h * d.motor_velocity_rad_per_s,
        }
    }
}

/// The single-joint plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingleJointPlant {
    /// Gear ratio, spring and gravity: the same model the controller is configured with.
    pub model: ArmModel<f64, 1>,
    /// Link inertia about the joint axis, kg·m².
    pub link_inertia_kg_m2: f64,
    /// Rotor axial inertia, motor side, kg·m².
    pub rotor_inertia_kg_m2: f64,
    /// Link-side viscous friction `b_l`, N·m·s/rad.
    pub link_viscous_nm_s_per_rad: f64,
    /// Motor-side viscous friction `b_m`, N·m·s/rad.
    pub motor_viscous_nm_s_per_rad: f64,
}

impl SingleJointPlant {
    /// Build from the arm description shared with the controller.
    pub fn new(
        model: &ArmModelSpec<1>,
        link_inertia_kg_m2: f64,
        rotor_inertia_kg_m2: f64,
        link_viscous_nm_s_per_rad: f64,
        motor_viscous_nm_s_per_rad: f64,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            model: model.validate()?,
            link_inertia_kg_m2,
            rotor_inertia_kg_m2,
            link_viscous_nm_s_per_rad,
            motor_viscous_nm_s_per_rad,
        })
    }

    /// `ẋ` for motor torque `u`, N·m.
    pub fn derivative(&self, x: &State, u_nm: f64) -> State {
        let n = self.model.gear_ratio()[0];
        let spring = self.model.spring_torques_nm(&[x.link_angle_rad], &[x.motor_angle_rad])[0];
        let gravity = self.model.gravity().torques(&[x.link_angle_rad])[0];
        State {
            link_angle_rad: x.link_velocity_rad_per_s,
            link_velocity_rad_per_s: (-self.link_viscous_nm_s_per_rad * x.link_velocity_rad_per_s
                - gravity
                - n * spring)
                / self.link_inertia_kg_m2,
            motor_angle_rad: x.motor_velocity_rad_per_s,
            motor_velocity_rad_per_s: (u_nm + spring - self.motor_viscous_nm_s_per_rad * x.motor_velocity_rad_per_s)
                / self.rotor_inertia_kg_m2,
        }
    }

    /// One classical Runge–Kutta step of `h_s` with `u` held.
    pub fn rk4_step(&self, x: &State, u_nm: f64, h_s: f64) -> State {
        let k1 = self.derivative(x, u_nm);
        let k2 = self.derivative(&x.axpy(0.5 * h_s, &k1), u_nm);
        let k3 = self.derivative(&x.axpy(0.5 * h_s, &k2), u_nm);
        let k4 = self.derivative(&x.axpy(h_s, &k3), u_nm);
        let d = State {
            link_angle_rad: k1.link_angle_rad + 2.0 * k2.link_angle_rad + 2.0 * k3.link_angle_rad + k4.link_angle_rad,
            link_velocity_rad_per_s: k1.link_velocity_rad_per_s
                + 2.0 * k2.link_velocity_rad_per_s
                + 2.0 * k3.link_velocity_rad_per_s
                + k4.link_velocity_rad_per_s,
            motor_angle_rad: k1.motor_angle_rad
                + 2.0 * k2.motor_angle_rad
                + 2.0 * k3.motor_angle_rad
                + k4.motor_angle_rad,
            motor_velocity_rad_per_s: k1.motor_velocity_rad_per_s
                + 2.0 * k2.motor_velocity_rad_per_s
                + 2.0 * k3.motor_velocity_rad_per_s
                + k4.motor_velocity_rad_per_s,
        };
        x.axpy(h_s / 6.0, &d)
    }

    /// Total energy: kinetic + gravity + spring, J.
    pub fn energy_j(&self, x: &State) -> f64 {
        0.5 * self.link_inertia_kg_m2 * x.link_velocity_rad_per_s.powi(2)
            + 0.5 * self.rotor_inertia_kg_m2 * x.motor_velocity_rad_per_s.powi(2)
            + self.model.potential_energy_j(&[x.link_angle_rad], &[x.motor_angle_rad])
    }

    /// Static equilibrium with the link at `θ_l` (motor angle that balances gravity).
    pub fn equilibrium(&self, link_angle_rad: f64) -> State {
        let n = self.model.gear_ratio()[0];
        let g = self.model.gravity().torques(&[link_angle_rad])[0];
        let spring = &self.model.springs()[0];
        let d = spring.newton_inverse(-g / n, 0.0).deflection_rad;
        State { link_angle_rad, motor_angle_rad: n * link_angle_rad - d, ..State::default() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fw_core::{GravitySpec, JointGravitySpec, SpringSpec};

    fn plant(spring: SpringSpec, damping: (f64, f64)) -> SingleJointPlant {
        let spec = ArmModelSpec {
            gear_ratio: [50.0],
            springs: [spring],
            gravity: GravitySpec {
                gravity_m_per_s2: [0.0, 0.0, -9.81],
                joints: [JointGravitySpec {
                    link_mass_kg: 1.5,
                    link_com_m: [0.25, 0.0, 0.0],
                    ..JointGravitySpec::revolute([0.0; 3], [0.0, -1.0, 0.0])
                }],
            },
        };
        SingleJointPlant::new(&spec, 0.12, 4e-5, damping.0, damping.1).unwrap()
    }

    #[test]
    fn energy_is_conserved_without_damping_and_decays_with_it() {
        for spring in [
            SpringSpec::Linear { stiffness_link_side_nm_per_rad: 3.0e3 },
            SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad: 3.0e3, cubic_link_side_nm_per_rad3: 1.0e7 },
        ] {
            let p = plant(spring, (0.0, 0.0));
            let mut x = State { link_angle_rad: 0.3, motor_angle_rad: 50.0 * 0.3 + 0.2, ..State::default() };
            let e0 = p.energy_j(&x);
            for _ in 0..200_000 {
                x = p.rk4_step(&x, 0.0, 1e-5);
            }
            let drift = (p.energy_j(&x) - e0).abs() / e0.abs();
            assert!(drift < 1e-8, "{spring:?}: relative energy drift {drift:e} over 2 s");
            let damped = plant(spring, (0.05, 1e-4));
            let mut x = State { link_angle_rad: 0.3, motor_angle_rad: 50.0 * 0.3 + 0.2, ..State::default() };
            let mut e = damped.energy_j(&x);
            for _ in 0..20_000 {
                x = damped.rk4_step(&x, 0.0, 1e-5);
                let e1 = damped.energy_j(&x);
                assert!(e1 <= e + 1e-12 * e.abs());
                e = e1;
            }
        }
    }

    #[test]
    fn equilibrium_is_at_rest() {
        let p = plant(SpringSpec::Linear { stiffness_link_side_nm_per_rad: 3.0e3 }, (0.1, 1e-4));
        let x = p.equilibrium(0.7);
        // Holding needs the motor torque that balances the spring: u = −k_1 = g_l/N.
        let g = p.model.gravity().torques(&[0.7])[0];
        let d = p.derivative(&x, g / 50.0);
        assert!(d.link_velocity_rad_per_s.abs() < 1e-9 && d.motor_velocity_rad_per_s.abs() < 1e-6);
    }
}
