//! Configuration errors (returned once, by validation) and run-time faults (flagged by `step`).

use core::fmt;

use crate::codes::stable_codes;

stable_codes! {
    /// The configuration field a [`ConfigError`] refers to. The numeric values are stable (they
    /// cross the C ABI): never renumber.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    #[cfg_attr(feature = "defmt", derive(defmt::Format))]
    pub enum Field {
        /// Gear ratio `N` (motor turns per link turn).
        GearRatio = 0,
        /// A spring stiffness (`K`, `K1`, `K2`, `K3`).
        SpringStiffness = 1,
        /// Cubic coefficient `K_3` of a hardening spring.
        SpringCubicCoefficient = 2,
        /// A harmonic-drive torque breakpoint `T1`/`T2`.
        SpringTorqueBreakpoint = 3,
        /// Gravity vector of the base frame.
        GravityVector = 4,
        /// Joint origin (translation or roll/pitch/yaw) in the parent frame.
        JointOrigin = 5,
        /// Joint axis.
        JointAxis = 6,
        /// Link mass.
        LinkMass = 7,
        /// Link centre of mass.
        LinkCenterOfMass = 8,
        /// Rotor mass.
        RotorMass = 9,
        /// Position gain `K_p`.
        PositionGain = 10,
        /// Static velocity gain `K_v`, or the gain of the velocity filter.
        VelocityGain = 11,
        /// Zero of the lead/lag velocity filter.
        FilterZero = 12,
        /// Pole of the lead/lag velocity filter.
        FilterPole = 13,
        /// Controller sample period.
        SamplePeriod = 14,
        /// Motor-side torque limit.
        TorqueLimit = 15,
        /// Link-angle limit (measurement and reference range).
        LinkAngleLimit = 16,
        /// Link-velocity limit.
        LinkVelocityLimit = 17,
        /// Motor-angle limit.
        MotorAngleLimit = 18,
        /// Motor-velocity limit.
        MotorVelocityLimit = 19,
        /// The FF8 matrix `R`.
        RMatrix = 20,
        /// Plant link damping given for the Assumption 8.1 report.
        LinkDamping = 21,
        /// Largest motor-encoder change per tick ([`crate::Supervision::max_motor_step_rad`]).
        MaxMotorStep = 22,
        /// Largest link-encoder change per tick ([`crate::Supervision::max_link_step_rad`]).
        MaxLinkStep = 23,
        /// The drive's rated link-side deflection
        /// ([`crate::Supervision::max_link_side_deflection_rad`]).
        MaxLinkSideDeflection = 24,
        /// Motor over-speed limit ([`crate::Supervision::max_motor_speed_rad_per_s`]).
        MaxMotorSpeed = 25,
        /// Torque slew limit ([`crate::Supervision::torque_rate_limit_nm_per_s`]).
        TorqueRateLimit = 26,
    }
}

/// Why a configuration was rejected. `joint` is zero-based.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ConfigError {
    /// A parameter is NaN or infinite.
    NonFinite {
        /// Which parameter.
        field: Field,
        /// Which joint (0 for arm-wide fields).
        joint: u8,
    },
    /// A parameter that must be strictly positive is not.
    NotPositive {
        /// Which parameter.
        field: Field,
        /// Which joint (0 for arm-wide fields).
        joint: u8,
    },
    /// A parameter that must be non-negative is negative.
    Negative {
        /// Which parameter.
        field: Field,
        /// Which joint (0 for arm-wide fields).
        joint: u8,
    },
    /// Harmonic-drive breakpoints must satisfy `0 < T1 < T2`.
    SpringBreakpointsNotIncreasing {
        /// Which joint.
        joint: u8,
    },
    /// A joint axis has zero length.
    ZeroAxis {
        /// Which joint.
        joint: u8,
    },
    /// A link-angle limit exceeds the range where the `f32` sine/cosine keeps its accuracy.
    LinkAngleLimitBeyondTrigRange {
        /// Which joint.
        joint: u8,
    },
    /// `R` must be symmetric: the storage function `½ Δθᵀ(R + B K_p Bᵀ)Δθ` of (6.3) has the
    /// time derivative `Δθ̇ᵀ(R + B K_p Bᵀ)Δθ` that (6.4) uses only for symmetric `R`.
    RNotSymmetric {
        /// Row of the first asymmetric entry (0-based, in `[θ_l; θ_m]` order).
        row: u8,
        /// Column of that entry.
        col: u8,
    },
    /// `R_12` is singular or so ill-conditioned (∞-norm condition estimate above `1e12`) that
    /// (5.38) cannot be evaluated reliably.
    R12Singular {
        /// ∞-norm condition number estimate (`+∞` when exactly singular).
        condition_estimate: f64,
    },
    /// Assumption 6.1 fails: `R + B K_p Bᵀ` is not positive definite.
    Assumption61Violated {
        /// Which Cholesky factorization failed: the motor block `R_22 + K_p`, or the Schur
        /// complement `R_11 − R_12 (R_22 + K_p)⁻¹ R_21`.
        block: PdBlock,
    },
    /// A velocity filter `C_v` is not strictly passive (or not stable) after discretization.
    FilterNotStrictlyPassive {
        /// Which joint.
        joint: u8,
        /// `min over the unit circle of Re C_v(e^{jΩ})` (must be > 0), N·m·s/rad.
        min_real_part: f64,
        /// Discrete pole magnitude (must be < 1).
        pole_magnitude: f64,
    },
    /// A configuration value, or a worst-case signal magnitude derived from the limits (e.g.
    /// `N θ_l,max`, `K_p (θ_m,max + N θ_l,max)`), does not fit the controller's scalar: it would
    /// saturate (fixed point) or overflow to infinity (`f32`).
    OutOfScalarRange {
        /// Which parameter (for a derived magnitude: the limit or gain that drives it).
        field: Field,
        /// Which joint (0 for arm-wide fields).
        joint: u8,
    },
    /// A gain, stiffness, ratio or limit rounds in the controller's scalar by more than
    /// [`crate::scalar::COEFFICIENT_MAX_RELATIVE_ROUNDING`] (it is too small for a fixed-point
    /// format's resolution, or subnormal in `f32`).
    BelowScalarResolution {
        /// Which parameter.
        field: Field,
        /// Which joint (0 for arm-wide fields).
        joint: u8,
    },
    /// A link-side monitor (encoder step, spring deflection) is configured but the controller
    /// never reads the link sensors (only FF8 does): the monitor would be silently inert.
    LinkSensorsNotRead {
        /// Which monitor.
        field: Field,
    },
}

/// The block of `R + B K_p Bᵀ` whose positive-definiteness test failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum PdBlock {
    /// `R_22 + K_p` (motor block).
    MotorBlock,
    /// `R_11 − R_12 (R_22 + K_p)⁻¹ R_21`.
    SchurComplement,
}

stable_codes! {
    /// The stable code of each [`ConfigError`] variant (the two blocks of
    /// [`ConfigError::Assumption61Violated`] have one each): what the link's rejection carries and,
    /// negated, what the C ABI returns (`FWC_E_*`). Never renumber.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    #[cfg_attr(feature = "defmt", derive(defmt::Format))]
    pub enum ConfigErrorCode {
        /// [`ConfigError::NonFinite`].
        NonFinite = 10,
        /// [`ConfigError::NotPositive`].
        NotPositive = 11,
        /// [`ConfigError::Negative`].
        Negative = 12,
        /// [`ConfigError::SpringBreakpointsNotIncreasing`].
        SpringBreakpointsNotIncreasing = 13,
        /// [`ConfigError::ZeroAxis`].
        ZeroAxis = 14,
        /// [`ConfigError::LinkAngleLimitBeyondTrigRange`].
        LinkAngleLimitBeyondTrigRange = 15,
        /// [`ConfigError::RNotSymmetric`].
        RNotSymmetric = 16,
        /// [`ConfigError::R12Singular`].
        R12Singular = 17,
        /// [`ConfigError::Assumption61Violated`] in [`PdBlock::MotorBlock`].
        Assumption61MotorBlock = 18,
        /// [`ConfigError::Assumption61Violated`] in [`PdBlock::SchurComplement`].
        Assumption61SchurComplement = 19,
        /// [`ConfigError::FilterNotStrictlyPassive`].
        FilterNotStrictlyPassive = 20,
        /// [`ConfigError::OutOfScalarRange`].
        OutOfScalarRange = 21,
        /// [`ConfigError::BelowScalarResolution`].
        BelowScalarResolution = 22,
        /// [`ConfigError::LinkSensorsNotRead`].
        LinkSensorsNotRead = 23,
    }
}

/// A [`ConfigError`] as its stable code and its numbers ([`ConfigError::parts`]): the one
/// mapping every encoding of a validation error uses (the link's rejection record, the C ABI's
/// `fwc_error`). Slots a variant does not have are `None` or zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigErrorParts {
    /// Which error.
    pub code: ConfigErrorCode,
    /// The field, for the variants that name one.
    pub field: Option<Field>,
    /// The joint (for [`ConfigError::RNotSymmetric`]: the row).
    pub joint: u8,
    /// The column of [`ConfigError::RNotSymmetric`].
    pub col: u8,
    /// The condition estimate of [`ConfigError::R12Singular`], or the minimum real part of
    /// [`ConfigError::FilterNotStrictlyPassive`].
    pub x: f64,
    /// The pole magnitude of [`ConfigError::FilterNotStrictlyPassive`].
    pub y: f64,
}

impl ConfigError {
    /// This error's stable code and numbers.
    pub const fn parts(&self) -> ConfigErrorParts {
        use ConfigErrorCode as C;
        let none = ConfigErrorParts { code: C::NonFinite, field: None, joint: 0, col: 0, x: 0.0, y: 0.0 };
        match *self {
            ConfigError::NonFinite { field, joint } => ConfigErrorParts { field: Some(field), joint, ..none },
            ConfigError::NotPositive { field, joint } => {
                ConfigErrorParts { code: C::NotPositive, field: Some(field), joint, ..none }
            }
            ConfigError::Negative { field, joint } => {
                ConfigErrorParts { code: C::Negative, field: Some(field), joint, ..none }
            }
            ConfigError::SpringBreakpointsNotIncreasing { joint } => {
                ConfigErrorParts { code: C::SpringBreakpointsNotIncreasing, joint, ..none }
            }
            ConfigError::ZeroAxis { joint } => ConfigErrorParts { code: C::ZeroAxis, joint, ..none },
            ConfigError::LinkAngleLimitBeyondTrigRange { joint } => {
                ConfigErrorParts { code: C::LinkAngleLimitBeyondTrigRange, joint, ..none }
            }
            ConfigError::RNotSymmetric { row, col } => {
                ConfigErrorParts { code: C::RNotSymmetric, joint: row, col, ..none }
            }
            ConfigError::R12Singular { condition_estimate } => {
                ConfigErrorParts { code: C::R12Singular, x: condition_estimate, ..none }
            }
            ConfigError::Assumption61Violated { block: PdBlock::MotorBlock } => {
                ConfigErrorParts { code: C::Assumption61MotorBlock, ..none }
            }
            ConfigError::Assumption61Violated { block: PdBlock::SchurComplement } => {
                ConfigErrorParts { code: C::Assumption61SchurComplement, ..none }
            }
            ConfigError::FilterNotStrictlyPassive { joint, min_real_part, pole_magnitude } => ConfigErrorParts {
                code: C::FilterNotStrictlyPassive,
                joint,
                x: min_real_part,
                y: pole_magnitude,
                ..none
            },
            ConfigError::OutOfScalarRange { field, joint } => {
                ConfigErrorParts { code: C::OutOfScalarRange, field: Some(field), joint, ..none }
            }
            ConfigError::BelowScalarResolution { field, joint } => {
                ConfigErrorParts { code: C::BelowScalarResolution, field: Some(field), joint, ..none }
            }
            ConfigError::LinkSensorsNotRead { field } => {
                ConfigErrorParts { code: C::LinkSensorsNotRead, field: Some(field), ..none }
            }
        }
    }

    /// The error [`Self::parts`] describes; `None` if its code needs a field and `parts` has none.
    /// Slots the code does not use are ignored.
    pub const fn from_parts(parts: &ConfigErrorParts) -> Option<ConfigError> {
        use ConfigErrorCode as C;
        let ConfigErrorParts { code, field, joint, col, x, y } = *parts;
        Some(match (code, field) {
            (C::NonFinite, Some(field)) => ConfigError::NonFinite { field, joint },
            (C::NotPositive, Some(field)) => ConfigError::NotPositive { field, joint },
            (C::Negative, Some(field)) => ConfigError::Negative { field, joint },
            (
                C::NonFinite
                | C::NotPositive
                | C::Negative
                | C::OutOfScalarRange
                | C::BelowScalarResolution
                | C::LinkSensorsNotRead,
                None,
            ) => {
                return None;
            }
            (C::SpringBreakpointsNotIncreasing, _) => ConfigError::SpringBreakpointsNotIncreasing { joint },
            (C::ZeroAxis, _) => ConfigError::ZeroAxis { joint },
            (C::LinkAngleLimitBeyondTrigRange, _) => ConfigError::LinkAngleLimitBeyondTrigRange { joint },
            (C::RNotSymmetric, _) => ConfigError::RNotSymmetric { row: joint, col },
            (C::R12Singular, _) => ConfigError::R12Singular { condition_estimate: x },
            (C::Assumption61MotorBlock, _) => ConfigError::Assumption61Violated { block: PdBlock::MotorBlock },
            (C::Assumption61SchurComplement, _) => {
                ConfigError::Assumption61Violated { block: PdBlock::SchurComplement }
            }
            (C::FilterNotStrictlyPassive, _) => {
                ConfigError::FilterNotStrictlyPassive { joint, min_real_part: x, pole_magnitude: y }
            }
            (C::OutOfScalarRange, Some(field)) => ConfigError::OutOfScalarRange { field, joint },
            (C::BelowScalarResolution, Some(field)) => ConfigError::BelowScalarResolution { field, joint },
            (C::LinkSensorsNotRead, Some(field)) => ConfigError::LinkSensorsNotRead { field },
        })
    }
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Field::GearRatio => "gear ratio",
            Field::SpringStiffness => "spring stiffness",
            Field::SpringCubicCoefficient => "spring cubic coefficient",
            Field::SpringTorqueBreakpoint => "spring torque breakpoint",
            Field::GravityVector => "gravity vector",
            Field::JointOrigin => "joint origin",
            Field::JointAxis => "joint axis",
            Field::LinkMass => "link mass",
            Field::LinkCenterOfMass => "link centre of mass",
            Field::RotorMass => "rotor mass",
            Field::PositionGain => "position gain K_p",
            Field::VelocityGain => "velocity gain K_v",
            Field::FilterZero => "velocity filter zero",
            Field::FilterPole => "velocity filter pole",
            Field::SamplePeriod => "sample period",
            Field::TorqueLimit => "torque limit",
            Field::LinkAngleLimit => "link angle limit",
            Field::LinkVelocityLimit => "link velocity limit",
            Field::MotorAngleLimit => "motor angle limit",
            Field::MotorVelocityLimit => "motor velocity limit",
            Field::RMatrix => "R matrix",
            Field::LinkDamping => "link damping",
            Field::MaxMotorStep => "motor encoder step limit",
            Field::MaxLinkStep => "link encoder step limit",
            Field::MaxLinkSideDeflection => "rated link-side deflection",
            Field::MaxMotorSpeed => "motor over-speed limit",
            Field::TorqueRateLimit => "torque rate limit",
        };
        f.write_str(s)
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ConfigError::NonFinite { field, joint } => write!(f, "{field} of joint {joint} is not finite"),
            ConfigError::NotPositive { field, joint } => write!(f, "{field} of joint {joint} must be > 0"),
            ConfigError::Negative { field, joint } => write!(f, "{field} of joint {joint} must be >= 0"),
            ConfigError::SpringBreakpointsNotIncreasing { joint } => {
                write!(f, "harmonic-drive spring of joint {joint}: need 0 < T1 < T2")
            }
            ConfigError::ZeroAxis { joint } => write!(f, "joint {joint} axis has zero length"),
            ConfigError::LinkAngleLimitBeyondTrigRange { joint } => write!(
                f,
                "link angle limit of joint {joint} exceeds {} rad, the accurate range of the f32 sin/cos",
                crate::scalar::SIN_COS_F32_ACCURATE_RANGE_RAD
            ),
            ConfigError::RNotSymmetric { row, col } => {
                write!(f, "R is not symmetric (entry {row},{col} differs from {col},{row})")
            }
            ConfigError::R12Singular { condition_estimate } => {
                write!(
                    f,
                    "R_12 is singular or ill-conditioned (condition ~{condition_estimate:e}); FF8 (5.38) needs it invertible"
                )
            }
            ConfigError::Assumption61Violated { block } => match block {
                PdBlock::MotorBlock => write!(f, "Assumption 6.1 fails: R_22 + K_p is not positive definite"),
                PdBlock::SchurComplement => write!(
                    f,
                    "Assumption 6.1 fails: R + B K_p B^T is not positive definite (Schur complement of the motor block)"
                ),
            },
            ConfigError::FilterNotStrictlyPassive { joint, min_real_part, pole_magnitude } => write!(
                f,
                "velocity filter of joint {joint} is not strictly passive: min Re C_v = {min_real_part:e} (need > 0), |pole| = {pole_magnitude} (need < 1)"
            ),
            ConfigError::OutOfScalarRange { field, joint } => {
                write!(f, "{field} of joint {joint} (or a signal bound derived from it) exceeds the scalar's range")
            }
            ConfigError::BelowScalarResolution { field, joint } => write!(
                f,
                "{field} of joint {joint} rounds by more than {} % in the scalar's resolution",
                crate::scalar::COEFFICIENT_MAX_RELATIVE_ROUNDING * 100.0
            ),
            ConfigError::LinkSensorsNotRead { field } => {
                write!(f, "{field} is set but this controller never reads the link sensors (only FF8 does)")
            }
        }
    }
}

impl core::error::Error for ConfigError {}

stable_codes! {
    /// Stable numeric fault codes (they appear in logs and on the C ABI: never renumber). The
    /// first five predate the ranges; new codes are grouped by range: 1x measurement, 2x
    /// reference, 3x output, 4x watchdog (staleness), 5x mechanical limits. docs/faults.md is
    /// the one table of what each does (output, latch, clear, joint); a test keeps it in step.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    #[cfg_attr(feature = "defmt", derive(defmt::Format))]
    pub enum FaultCode {
        /// A measured angle or velocity is NaN or infinite.
        MeasurementNonFinite = 1,
        /// A measured angle or velocity is outside its configured limit.
        MeasurementOutOfRange = 2,
        /// A reference angle or velocity is NaN or infinite.
        ReferenceNonFinite = 3,
        /// A reference angle or velocity is outside its configured limit.
        ReferenceOutOfRange = 4,
        /// The computed torque was not finite (cannot happen for in-range inputs; a guard).
        OutputNonFinite = 5,
        /// The motor angle changed by more than the configured step in one tick (an encoder
        /// glitch, lost counts or a slipped magnet).
        MotorEncoderJump = 11,
        /// The link angle changed by more than the configured step in one tick.
        LinkEncoderJump = 12,
        /// The measurement is older than the configured number of ticks (the caller's age).
        MeasurementStale = 41,
        /// The reference (or the external feedforward frame) is older than the configured
        /// number of ticks: the host or the central computer stopped sending.
        ReferenceStale = 42,
        /// The spring deflection `|N θ_l − θ_m|` exceeds the drive's rated range.
        SpringDeflectionExceeded = 51,
        /// The motor speed `|θ̇_m|` exceeds the over-speed limit.
        MotorOverspeed = 52,
    }
}

impl FaultCode {
    /// Whether the fault concerns the whole arm rather than one joint (the watchdog faults):
    /// its [`Fault::joint`] is then 0 and means nothing.
    pub const fn is_arm_wide(self) -> bool {
        matches!(self, FaultCode::MeasurementStale | FaultCode::ReferenceStale)
    }

    /// The fault in a few words (its name in docs/faults.md).
    pub const fn describe(self) -> &'static str {
        match self {
            FaultCode::MeasurementNonFinite => "measurement not finite",
            FaultCode::MeasurementOutOfRange => "measurement out of range",
            FaultCode::ReferenceNonFinite => "reference not finite",
            FaultCode::ReferenceOutOfRange => "reference out of range",
            FaultCode::OutputNonFinite => "computed torque not finite",
            FaultCode::MotorEncoderJump => "motor encoder jump",
            FaultCode::LinkEncoderJump => "link encoder jump",
            FaultCode::MeasurementStale => "measurement stale",
            FaultCode::ReferenceStale => "reference stale",
            FaultCode::SpringDeflectionExceeded => "spring deflection beyond rated range",
            FaultCode::MotorOverspeed => "motor over-speed",
        }
    }
}

/// A latched fault: what happened first, and on which joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Fault {
    /// What was wrong.
    pub code: FaultCode,
    /// Zero-based joint index (0 for an arm-wide fault, see [`FaultCode::is_arm_wide`]).
    pub joint: u8,
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = self.code.describe();
        if self.code.is_arm_wide() {
            write!(f, "fault {} ({what}) on all joints", self.code as u8)
        } else {
            write!(f, "fault {} ({what}) on joint {}", self.code as u8, self.joint)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stable_codes_round_trip() {
        let fields = (0..=u8::MAX).filter_map(|c| Field::from_code(c).map(|f| (c, f as u8)));
        assert!(fields.clone().all(|(c, back)| c == back));
        assert_eq!(fields.count(), 27);
        let faults = (0..=u8::MAX).filter_map(|c| FaultCode::from_code(c).map(|f| (c, f as u8)));
        assert!(faults.clone().all(|(c, back)| c == back));
        assert_eq!(faults.count(), 11);
    }
}
