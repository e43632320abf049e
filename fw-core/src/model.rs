//! The arm model the feedforward needs: gear ratios, joint springs and gravity — the terms of
//! `r(θ) = g(θ) + k(θ)` (3.2), split as in (3.11):
//! `r_1 = g_l(θ_l) + N k_1(δ)`, `r_2 = −k_1(δ)`, `δ = N θ_l − θ_m`.

use crate::error::{ConfigError, Field};
use crate::gravity::{GravityModel, GravitySpec};
use crate::scalar::Real;
use crate::spring::{SpringLaw, SpringSpec};
use crate::validate::{coefficient, positive};

/// Compile-time check of the joint count: `1 ≤ M ≤ 7`.
pub(crate) struct JointCount<const M: usize>;
impl<const M: usize> JointCount<M> {
    pub(crate) const OK: () = assert!(M >= 1 && M <= 7, "fw-core supports 1 to 7 joints");
}

/// Arm data as the user writes it (catalog springs, URDF-style gravity table), f64, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmModelSpec<const M: usize> {
    /// Gear ratio `N_i > 0` (motor angle per link angle at zero deflection).
    pub gear_ratio: [f64; M],
    /// Link-side spring data per joint.
    pub springs: [SpringSpec; M],
    /// Gravity table.
    pub gravity: GravitySpec<M>,
}

/// Validated arm model in scalar `S`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmModel<S, const M: usize> {
    gear_ratio: [S; M],
    /// `1/N`, so the step multiplies instead of dividing.
    inv_gear_ratio: [S; M],
    /// `1/(N K)`, `K` the spring's slope at zero: FF8's `R_12⁻¹` for the springs' `R`, and FF7's
    /// `θ̇_md` divisor for a linear spring.
    inv_stiffness_gear: [S; M],
    springs: [SpringLaw<S>; M],
    gravity: GravityModel<S, M>,
}

impl<const M: usize> ArmModelSpec<M> {
    /// Validate every parameter and express the springs on the motor side.
    pub fn validate(&self) -> Result<ArmModel<f64, M>, ConfigError> {
        let () = JointCount::<M>::OK;
        for (i, &n) in self.gear_ratio.iter().enumerate() {
            positive(n, Field::GearRatio, i)?;
        }
        let mut springs = [SpringLaw::Linear { stiffness_nm_per_rad: 0.0, compliance_rad_per_nm: 0.0 }; M];
        for (i, (out, spec)) in springs.iter_mut().zip(self.springs.iter()).enumerate() {
            *out = spec.to_motor_side(self.gear_ratio[i], i)?;
        }
        Ok(ArmModel {
            gear_ratio: self.gear_ratio,
            inv_gear_ratio: self.gear_ratio.map(|n| 1.0 / n),
            inv_stiffness_gear: core::array::from_fn(|i| {
                1.0 / (springs[i].stiffness_at_zero_nm_per_rad() * self.gear_ratio[i])
            }),
            springs,
            gravity: self.gravity.validate()?,
        })
    }
}

impl<const M: usize> ArmModel<f64, M> {
    /// Whether every number of the model survives the conversion to `S`.
    pub(crate) fn check_fits<S: Real>(&self) -> Result<(), ConfigError> {
        for i in 0..M {
            coefficient::<S>(self.gear_ratio[i], Field::GearRatio, i)?;
            coefficient::<S>(self.inv_gear_ratio[i], Field::GearRatio, i)?;
            coefficient::<S>(self.inv_stiffness_gear[i], Field::SpringStiffness, i)?;
            self.springs[i].check_fits::<S>(i)?;
        }
        self.gravity.check_fits::<S>()
    }

    /// Convert to the controller's scalar.
    pub fn cast<S: Real>(&self) -> ArmModel<S, M> {
        ArmModel {
            gear_ratio: self.gear_ratio.map(S::from_f64),
            inv_gear_ratio: self.inv_gear_ratio.map(S::from_f64),
            inv_stiffness_gear: self.inv_stiffness_gear.map(S::from_f64),
            springs: self.springs.map(|s| s.cast()),
            gravity: self.gravity.cast(),
        }
    }
}

impl<S: Real, const M: usize> ArmModel<S, M> {
    /// Gear ratios `N_i`.
    pub fn gear_ratio(&self) -> &[S; M] {
        &self.gear_ratio
    }
    /// `1/N_i`.
    pub fn inv_gear_ratio(&self) -> &[S; M] {
        &self.inv_gear_ratio
    }
    /// `1/(N_i K_i)`, `K_i` the spring's slope at zero deflection, rad/(N·m).
    pub fn inv_stiffness_gear(&self) -> &[S; M] {
        &self.inv_stiffness_gear
    }
    /// Motor-side spring laws `k_1`.
    pub fn springs(&self) -> &[SpringLaw<S>; M] {
        &self.springs
    }
    /// Gravity model `g_l`.
    pub fn gravity(&self) -> &GravityModel<S, M> {
        &self.gravity
    }

    /// Motor-side deflection `δ = N θ_l − θ_m`, rad.
    #[inline]
    pub fn deflection_rad(&self, link_angle_rad: &[S; M], motor_angle_rad: &[S; M]) -> [S; M] {
        core::array::from_fn(|i| self.gear_ratio[i] * link_angle_rad[i] - motor_angle_rad[i])
    }

    /// Motor-side spring torques `k_1(δ)`, N·m.
    #[inline]
    pub fn spring_torques_nm(&self, link_angle_rad: &[S; M], motor_angle_rad: &[S; M]) -> [S; M] {
        let d = self.deflection_rad(link_angle_rad, motor_angle_rad);
        core::array::from_fn(|i| self.springs[i].torque_nm(d[i]))
    }

    /// `r(θ) = [g_l(θ_l) + N k_1(δ); −k_1(δ)]` (3.2), (3.11): link-side then motor-side, N·m.
    pub fn r(&self, link_angle_rad: &[S; M], motor_angle_rad: &[S; M]) -> ([S; M], [S; M]) {
        let g = self.gravity.torques(link_angle_rad);
        let k = self.spring_torques_nm(link_angle_rad, motor_angle_rad);
        (core::array::from_fn(|i| g[i] + self.gear_ratio[i] * k[i]), k.map(|x| -x))
    }

    /// Potential energy of gravity and springs, J (for plant energy checks).
    pub fn potential_energy_j(&self, link_angle_rad: &[S; M], motor_angle_rad: &[S; M]) -> S {
        let d = self.deflection_rad(link_angle_rad, motor_angle_rad);
        let mut e = self.gravity.potential_energy_j(link_angle_rad);
        for (s, di) in self.springs.iter().zip(d.iter()) {
            e += s.potential_energy_j(*di);
        }
        e
    }
}
