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

/// Largest relative rounding a coefficient (gain, stiffness, gear ratio and its inverse, filter
/// coefficient, spring breakpoint) or a limit may suffer in the controller's scalar: its
/// relative error becomes the relative error of a torque term or of a fault threshold. `f32`
/// rounds by ≤ 6e-8; `I32F32` by ≤ 2.3e-10 / |value|, i.e. ≤ 1e-7 for every coefficient of the
/// shipped arms; `I16F16` passes only coefficients ≥ 7.6e-4.
pub const COEFFICIENT_MAX_RELATIVE_ROUNDING: f64 = 0.01;

/// `value` converts to `S` without saturating or overflowing (absolute quantities: angles,
/// lengths, masses, torques, worst-case signal magnitudes).
pub(crate) fn fits<S: Real>(value: f64, field: Field, joint: usize) -> Result<(), ConfigError> {
    if S::from_f64(value).is_finite() {
        Ok(())
    } else {
        Err(ConfigError::OutOfScalarRange { field, joint: joint as u8 })
    }
}

/// [`fits`], and a non-zero `value` rounds by at most [`COEFFICIENT_MAX_RELATIVE_ROUNDING`].
pub(crate) fn coefficient<S: Real>(value: f64, field: Field, joint: usize) -> Result<(), ConfigError> {
    fits::<S>(value, field, joint)?;
    let rounded = S::from_f64(value).to_f64();
    if value != 0.0 && libm::fabs(rounded - value) > COEFFICIENT_MAX_RELATIVE_ROUNDING * libm::fabs(value) {
        return Err(ConfigError::BelowScalarResolution { field, joint: joint as u8 });
    }
    Ok(())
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
    /// Every limit and gain fits `S` and resolves to [`COEFFICIENT_MAX_RELATIVE_ROUNDING`], and
    /// so do the worst-case magnitudes of the step's signals for inputs inside the limits:
    /// `θ_md`, `θ̇_md` (`N θ_l,max`, `N θ̇_l,max`, plus the gravity deflection `ḡ/(N k_min)` and
    /// its rate), the gravity torque bound `ḡ` and its rate `ḡ Σ θ̇_l,max`, the position-error
    /// torque `K_p (θ_m,max + θ_md,max)` and the velocity-feedback output
    /// `‖h‖₁ (θ̇_m,max + θ̇_md,max)`. Beyond these the arithmetic saturates, never wraps.
    fn check_signal_ranges<S: Real>(
        &self,
        model: &ArmModel<f64, M>,
        filters: &[crate::feedback::DiscreteFilter; M],
    ) -> Result<(), ConfigError> {
        let l = &self.limits;
        let gravity_nm = model.gravity().torque_bound_nm();
        let link_speed_sum: f64 = l.link_velocity_limit_rad_per_s.iter().sum();
        fits::<S>(gravity_nm * (1.0 + link_speed_sum), Field::GravityVector, 0)?;
        for i in 0..M {
            coefficient::<S>(self.position_gain_nm_per_rad[i], Field::PositionGain, i)?;
            coefficient::<S>(l.torque_limit_nm[i], Field::TorqueLimit, i)?;
            coefficient::<S>(l.link_angle_limit_rad[i], Field::LinkAngleLimit, i)?;
            coefficient::<S>(l.link_velocity_limit_rad_per_s[i], Field::LinkVelocityLimit, i)?;
            coefficient::<S>(l.motor_angle_limit_rad[i], Field::MotorAngleLimit, i)?;
            coefficient::<S>(l.motor_velocity_limit_rad_per_s[i], Field::MotorVelocityLimit, i)?;
            let n = model.gear_ratio()[i];
            let deflection = gravity_nm / (n * model.springs()[i].min_stiffness_nm_per_rad());
            let motor_angle_desired = n * l.link_angle_limit_rad[i] + deflection;
            let motor_velocity_desired = n * l.link_velocity_limit_rad_per_s[i] + deflection * link_speed_sum;
            fits::<S>(motor_angle_desired, Field::LinkAngleLimit, i)?;
            fits::<S>(motor_velocity_desired, Field::LinkVelocityLimit, i)?;
            let position_error = l.motor_angle_limit_rad[i] + motor_angle_desired;
            fits::<S>(position_error, Field::MotorAngleLimit, i)?;
            fits::<S>(self.position_gain_nm_per_rad[i] * position_error, Field::PositionGain, i)?;
            let velocity_error = l.motor_velocity_limit_rad_per_s[i] + motor_velocity_desired;
            fits::<S>(velocity_error, Field::MotorVelocityLimit, i)?;
            fits::<S>(filters[i].l1_gain_nm_s_per_rad() * velocity_error, Field::VelocityGain, i)?;
        }
        Ok(())
    }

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
    /// stable after discretization); limits; that every number fits `S` and resolves to
    /// [`COEFFICIENT_MAX_RELATIVE_ROUNDING`] (model, filters — whose rounded coefficients must
    /// still be strictly passive —, gains, limits, and the worst-case signal magnitudes of
    /// `check_signal_ranges`); `R` (finite, symmetric; for FF8 `R_12` invertible, its products
    /// representable); Assumption 6.1 (`R + B K_p Bᵀ > 0`, with `K_p` rounded to `S`).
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
        model.check_fits::<S>()?;
        for i in 0..M {
            filters[i].check_fits::<S>(i)?;
        }
        self.check_signal_ranges::<S>(&model, &filters)?;
        let r = self.r_matrix(&model);
        let feedforward = match self.feedforward {
            FeedforwardSpec::RigidNone => Feedforward::RigidNone,
            FeedforwardSpec::Ff7 => Feedforward::Ff7,
            FeedforwardSpec::Ff8 { .. } => Feedforward::Ff8(feedforward::build_ff8::<S, M>(&model, &r)?),
        };
        // Assumption 6.1 on the symmetric R: [[R11, R12], [R12ᵀ, R22 + K_p]] > 0, with the K_p
        // the step will use (rounded to S).
        let kp_rounded = self.position_gain_nm_per_rad.map(|k| S::from_f64(k).to_f64());
        let a22 = linalg::mat_sub(&r.r22, &linalg::diag(&kp_rounded.map(|k| -k)));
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
