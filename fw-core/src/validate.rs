//! The range checks validation is made of, shared by every module that validates a part of the
//! configuration: a number is finite and positive (or non-negative), it fits the controller's
//! scalar, and a coefficient also resolves in it to [`COEFFICIENT_MAX_RELATIVE_ROUNDING`].
//! Each returns the [`ConfigError`] naming the field and the joint.

use crate::error::{ConfigError, Field};
use crate::scalar::{COEFFICIENT_MAX_RELATIVE_ROUNDING, Real};

/// `value` is finite and `> 0`: else [`ConfigError::NonFinite`], then [`ConfigError::NotPositive`].
pub(crate) fn positive(value: f64, field: Field, joint: usize) -> Result<f64, ConfigError> {
    let joint = joint as u8;
    if !value.is_finite() {
        Err(ConfigError::NonFinite { field, joint })
    } else if value <= 0.0 {
        Err(ConfigError::NotPositive { field, joint })
    } else {
        Ok(value)
    }
}

/// `value` is finite and `≥ 0`: else [`ConfigError::NonFinite`], then [`ConfigError::Negative`].
pub(crate) fn non_negative(value: f64, field: Field, joint: usize) -> Result<f64, ConfigError> {
    let joint = joint as u8;
    if !value.is_finite() {
        Err(ConfigError::NonFinite { field, joint })
    } else if value < 0.0 {
        Err(ConfigError::Negative { field, joint })
    } else {
        Ok(value)
    }
}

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
