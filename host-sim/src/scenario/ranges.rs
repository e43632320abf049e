//! The numeric ranges a scenario's fields must lie in, checked before anything is allocated or
//! integrated: a field out of range is a [`FieldError::Range`] naming the field, its value and
//! the range (the file is named by the caller, [`super::ScenarioError::in_file`]).

use super::error::FieldError;
use super::schema::{IntegratorSection, Scenario, TrajectorySection};
use plant::arm::Arm;

/// The most controller ticks one run may have: its trace holds one row per tick (about
/// 0.1 to 0.8 kB a row for 1 to 7 joints), so this caps a run's trace at a few GB instead of
/// an allocation failure. 10⁷ ticks is 1000 s at 10 kHz.
pub const MAX_TICKS: usize = 10_000_000;
/// The fastest controller rate accepted, Hz (fw-core's drives run at 1 to 40 kHz).
pub const MAX_SAMPLE_RATE_HZ: f64 = 1.0e6;
/// The most RK4 steps per controller sample.
pub const MAX_SUBSTEPS: usize = 10_000;
/// The longest measurement delay, samples.
pub const MAX_DELAY_SAMPLES: usize = 1_000;
/// The most grid points of the certificate's configuration suprema (`points_per_joint^M`).
pub const MAX_GRID_POINTS: u128 = 10_000_000;

fn range(field: &str, value: impl std::fmt::Display, need: &str) -> FieldError {
    FieldError::Range { field: field.to_string(), value: value.to_string(), need: need.to_string() }
}

/// `value` finite and `> 0`.
fn positive(field: &str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() && value > 0.0 { Ok(()) } else { Err(range(field, value, "finite and > 0")) }
}

/// `value` finite and `>= 0`.
fn non_negative(field: &str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() && value >= 0.0 { Ok(()) } else { Err(range(field, value, "finite and >= 0")) }
}

/// Every entry finite.
fn finite_all(field: &str, values: &[f64]) -> Result<(), FieldError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(range(&format!("{field}[{i}]"), values[i], "finite")),
    }
}

/// The number of controller ticks of a run of `duration_s` at `sample_rate_hz` (the closed
/// loop's count: `round(duration / period)`), which must be `1..=MAX_TICKS`.
pub fn tick_count(duration_s: f64, sample_rate_hz: f64) -> Result<usize, FieldError> {
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(range("duration_s", duration_s, "finite and > 0"));
    }
    let ticks = (duration_s * sample_rate_hz).round();
    if ticks < 1.0 {
        return Err(FieldError::Ticks { duration_s, sample_rate_hz, ticks: 0.0, max: MAX_TICKS });
    }
    if ticks > MAX_TICKS as f64 {
        return Err(FieldError::Ticks { duration_s, sample_rate_hz, ticks, max: MAX_TICKS });
    }
    Ok(ticks as usize)
}

impl Scenario {
    /// Check every numeric field against its range (the arm's joint count and drives for the
    /// per-joint fields and the encoders); the tick count is checked once the duration is known
    /// ([`tick_count`]).
    pub(crate) fn check_ranges(&self, arm: &Arm) -> Result<(), FieldError> {
        let c = &self.controller;
        let rate = c.sample_rate_hz;
        if !(rate.is_finite() && rate > 0.0) {
            return Err(FieldError::SampleRate(rate));
        }
        if rate > MAX_SAMPLE_RATE_HZ {
            return Err(range("controller.sample_rate_hz", rate, &format!("<= {MAX_SAMPLE_RATE_HZ:e} Hz")));
        }
        finite_all("controller.position_gain_nm_per_rad", &c.position_gain_nm_per_rad)?;
        if let Some(v) = c.link_angle_limit_rad {
            positive("controller.link_angle_limit_rad", v)?;
        }
        if let Some(v) = c.link_velocity_limit_rad_per_s {
            positive("controller.link_velocity_limit_rad_per_s", v)?;
        }
        if let Some(d) = self.duration_s {
            // NaN, infinite, zero or negative: rejected before the trajectory is built.
            positive("duration_s", d)?;
        }
        self.check_trajectory()?;
        match self.integrator {
            IntegratorSection::Rk4 { substeps } if !(1..=MAX_SUBSTEPS).contains(&substeps) => {
                return Err(range("integrator.substeps", substeps, &format!("1 to {MAX_SUBSTEPS}")));
            }
            IntegratorSection::Dopri54 { rtol, atol } => {
                if !(rtol.is_finite() && rtol > 0.0 && rtol <= 1.0) {
                    return Err(range("integrator.rtol", rtol, "finite, > 0 and <= 1"));
                }
                positive("integrator.atol", atol)?;
            }
            IntegratorSection::Rk4 { .. } => {}
        }
        let s = &self.sensors;
        non_negative("sensors.angle_noise_rad", s.angle_noise_rad)?;
        non_negative("sensors.velocity_noise_rad_per_s", s.velocity_noise_rad_per_s)?;
        if s.delay_samples > MAX_DELAY_SAMPLES {
            return Err(range("sensors.delay_samples", s.delay_samples, &format!("<= {MAX_DELAY_SAMPLES}")));
        }
        for j in &arm.joints {
            for (side, counts) in
                [("motor", j.drive.motor_encoder_counts_per_rev), ("link", j.drive.link_encoder_counts_per_rev)]
            {
                if counts == Some(0) {
                    return Err(FieldError::EncoderCounts { arm: arm.name.clone(), joint: j.name.clone(), side });
                }
            }
        }
        if let Some(p) = self.certificate.points_per_joint {
            let grid = (p as u128).checked_pow(arm.joint_count() as u32).unwrap_or(u128::MAX);
            if p == 0 || grid > MAX_GRID_POINTS {
                return Err(range(
                    "certificate.points_per_joint",
                    p,
                    &format!(">= 1 with points^joints <= {MAX_GRID_POINTS:e} ({} joints)", arm.joint_count()),
                ));
            }
        }
        Ok(())
    }

    fn check_trajectory(&self) -> Result<(), FieldError> {
        match &self.trajectory {
            TrajectorySection::PointToPoint { waypoints_rad, move_s, hold_s, speed_scale } => {
                for (k, w) in waypoints_rad.iter().enumerate() {
                    finite_all(&format!("trajectory.waypoints_rad[{k}]"), w)?;
                }
                positive("trajectory.move_s", *move_s)?;
                non_negative("trajectory.hold_s", *hold_s)?;
                positive("trajectory.speed_scale", *speed_scale)
            }
            TrajectorySection::Sinusoid {
                center_rad,
                amplitude_rad,
                frequency_hz,
                phase_rad,
                speed_scale,
                duration_s,
            } => {
                finite_all("trajectory.center_rad", center_rad)?;
                finite_all("trajectory.amplitude_rad", amplitude_rad)?;
                finite_all("trajectory.frequency_hz", frequency_hz)?;
                if let Some(p) = phase_rad {
                    finite_all("trajectory.phase_rad", p)?;
                }
                positive("trajectory.speed_scale", *speed_scale)?;
                positive("trajectory.duration_s", *duration_s)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_count_is_the_closed_loops_count_and_is_bounded() {
        assert_eq!(tick_count(1.0, 10_000.0).unwrap(), 10_000);
        // Half a period rounds to one tick (round half away from zero), less to none.
        assert_eq!(tick_count(0.5e-4, 10_000.0).unwrap(), 1);
        assert!(matches!(tick_count(0.49e-4, 10_000.0), Err(FieldError::Ticks { .. })));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(tick_count(bad, 10_000.0), Err(FieldError::Range { .. })), "{bad}");
        }
        assert_eq!(tick_count(1000.0, 10_000.0).unwrap(), MAX_TICKS);
        let e = tick_count(1000.0001, 10_000.0).unwrap_err();
        assert!(e.to_string().contains("10000001 ticks"), "{e}");
    }
}
