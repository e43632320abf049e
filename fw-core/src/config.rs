//! Controller configuration, validated once into a [`Controller`].

use crate::controller::{Controller, Limits};
use crate::error::{ConfigError, Field, PdBlock};
use crate::feedback::VelocityFeedbackSpec;
use crate::feedforward::{self, Feedforward, FeedforwardSpec, RMatrix};
use crate::linalg;
use crate::model::{ArmModel, ArmModelSpec};
use crate::scalar::{Real, SIN_COS_F32_ACCURATE_RANGE_RAD};

/// Everything the controller needs, as the user writes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config<const M: usize> {
    /// Arm model (gear ratios, springs, gravity).
    pub model: ArmModelSpec<M>,
    /// Feedforward mode.
    pub feedforward: FeedforwardSpec<M>,
    /// `K_p` (diagonal: each joint's drive feeds back its own motor angle error), N·m/rad, ≥ 0.
    pub position_gain_nm_per_rad: [f64; M],
    /// `C_v` per joint.
    pub velocity_feedback: [VelocityFeedbackSpec; M],
    /// Control sample period, s (the only time quantity the step depends on).
    pub sample_period_s: f64,
    /// Measurement/reference ranges and torque saturation.
    pub limits: Limits<f64, M>,
    /// The plant's linear link-side damping `b_l`, N·m·s/rad, if known: only used to report
    /// Assumption 8.1 (`D_0 + B K_v Bᵀ > 0`), which depends on the plant, not the controller.
    pub plant_link_damping_nm_s_per_rad: Option<[f64; M]>,
}

/// Assumption 8.1, `D_0 + B K_v Bᵀ > 0`: with `B = [0; I]` and `K_v > 0` it holds iff every
/// link has positive viscous damping. Reported, never enforced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Assumption81 {
    /// All links damped.
    Holds,
    /// This joint's link damping is zero: the Section 8 analysis does not apply as written.
    FailsNoLinkDamping {
        /// Zero-based joint index.
        joint: u8,
    },
    /// No plant damping was given.
    Unknown,
}

/// Facts established by validation, for logging and for the host's certificate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidationReport<const M: usize> {
    /// Assumption 8.1 status.
    pub assumption_8_1: Assumption81,
    /// `η_i`, the strict-passivity constant (6.11) of each discretized `C_v`, N·m·s/rad.
    pub velocity_passivity_margin_nm_s_per_rad: [f64; M],
}

fn finite_at_least(value: f64, min_exclusive: Option<f64>, field: Field, joint: usize) -> Result<f64, ConfigError> {
    let joint = joint as u8;
    if !value.is_finite() {
        return Err(ConfigError::NonFinite { field, joint });
    }
    match min_exclusive {
        Some(min) if value <= min => Err(ConfigError::NotPositive { field, joint }),
        None if value < 0.0 => Err(ConfigError::Negative { field, joint }),
        _ => Ok(value),
    }
}

impl<const M: usize> Config<M> {
    /// The `R` that FF8 uses and that Assumption 6.1 is checked with: the user's, or the
    /// springs' linear part (also for FF7 and the rigid baseline, whose analysis uses it).
    pub fn r_matrix(&self, model: &ArmModel<f64, M>) -> RMatrix<M> {
        match self.feedforward {
            FeedforwardSpec::Ff8 { r: Some(r) } => r,
            _ => RMatrix::spring_linear_part(model),
        }
    }

    /// Validate everything once and build the controller in scalar `S`.
    ///
    /// Checks, in order: the model; gains; the sample period; each `C_v` (strictly passive and
    /// stable after discretization); limits; `R` (finite, symmetric; for FF8 `R_12`
    /// invertible); Assumption 6.1 (`R + B K_p Bᵀ > 0`).
    pub fn validate<S: Real>(&self) -> Result<Controller<S, M>, ConfigError> {
        let model = self.model.validate()?;
        for (i, &kp) in self.position_gain_nm_per_rad.iter().enumerate() {
            finite_at_least(kp, None, Field::PositionGain, i)?;
        }
        let period = finite_at_least(self.sample_period_s, Some(0.0), Field::SamplePeriod, 0)?;
        let mut filters = [crate::feedback::DiscreteFilter {
            b0: 0.0,
            b1: 0.0,
            a1: 0.0,
            passivity_margin_nm_s_per_rad: 0.0,
            dc_gain_nm_s_per_rad: 0.0,
        }; M];
        for (i, (out, spec)) in filters.iter_mut().zip(self.velocity_feedback.iter()).enumerate() {
            *out = spec.discretize(period, i)?;
        }
        let l = &self.limits;
        for i in 0..M {
            finite_at_least(l.torque_limit_nm[i], Some(0.0), Field::TorqueLimit, i)?;
            finite_at_least(l.link_angle_limit_rad[i], Some(0.0), Field::LinkAngleLimit, i)?;
            finite_at_least(l.link_velocity_limit_rad_per_s[i], Some(0.0), Field::LinkVelocityLimit, i)?;
            finite_at_least(l.motor_angle_limit_rad[i], Some(0.0), Field::MotorAngleLimit, i)?;
            finite_at_least(l.motor_velocity_limit_rad_per_s[i], Some(0.0), Field::MotorVelocityLimit, i)?;
            if l.link_angle_limit_rad[i] > SIN_COS_F32_ACCURATE_RANGE_RAD {
                return Err(ConfigError::LinkAngleLimitBeyondTrigRange { joint: i as u8 });
            }
        }
        let r = self.r_matrix(&model);
        let feedforward = match self.feedforward {
            FeedforwardSpec::RigidNone => Feedforward::RigidNone,
            FeedforwardSpec::Ff7 => Feedforward::Ff7,
            FeedforwardSpec::Ff8 { .. } => Feedforward::Ff8(feedforward::build_ff8::<S, M>(&model, &r)?),
        };
        // Assumption 6.1 on the symmetric R: [[R11, R12], [R12ᵀ, R22 + K_p]] > 0.
        let a22 = linalg::mat_sub(&r.r22, &linalg::diag(&self.position_gain_nm_per_rad.map(|k| -k)));
        linalg::is_block_positive_definite(&r.r11, &r.r12, &a22).map_err(|motor_block| {
            ConfigError::Assumption61Violated {
                block: if motor_block { PdBlock::MotorBlock } else { PdBlock::SchurComplement },
            }
        })?;
        let assumption_8_1 = match self.plant_link_damping_nm_s_per_rad {
            None => Assumption81::Unknown,
            Some(b) => {
                for (i, &bi) in b.iter().enumerate() {
                    finite_at_least(bi, None, Field::LinkDamping, i)?;
                }
                match b.iter().position(|&bi| bi <= 0.0) {
                    Some(j) => Assumption81::FailsNoLinkDamping { joint: j as u8 },
                    None => Assumption81::Holds,
                }
            }
        };
        let report = ValidationReport {
            assumption_8_1,
            velocity_passivity_margin_nm_s_per_rad: filters.map(|f| f.passivity_margin_nm_s_per_rad),
        };
        Ok(Controller::from_validated(
            model.cast(),
            feedforward,
            self.position_gain_nm_per_rad.map(S::from_f64),
            filters.map(|f| f.cast()),
            l.cast(),
            report,
        ))
    }
}
