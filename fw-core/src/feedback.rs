//! The model-independent velocity feedback `C_v` of (6.8): a strictly passive, BIBO-stable map
//! of the motor velocity error.
//!
//! Strict passivity (6.11) for a discrete linear filter `H(z)` with zero initial state is
//! `Σ w_k y_k ≥ η Σ w_k²` with `η = min_Ω Re H(e^{jΩ}) > 0` (Parseval). The lead/lag is
//! discretized with the bilinear (Tustin) map, which sends the imaginary axis onto the unit
//! circle, so the continuous filter's `Re H(jω) ≥ K min(z/p, 1)` carries over exactly; the check
//! is nevertheless done on the discrete coefficients that run.

use crate::error::{ConfigError, Field};
use crate::scalar::Real;
use crate::validate::{coefficient, positive};

/// Velocity feedback of one joint, as configured (motor side, SI).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)
)]
pub enum VelocityFeedbackSpec {
    /// `C_v(w) = K_v w`.
    Static {
        /// `K_v > 0`, N·m·s/rad.
        gain_nm_s_per_rad: f64,
    },
    /// `C_v(s) = K_v (s + z)/(s + p)`: a lead (`z < p`) or lag (`z > p`) filter.
    LeadLag {
        /// High-frequency gain `K_v > 0`, N·m·s/rad.
        gain_nm_s_per_rad: f64,
        /// Zero `z > 0`, rad/s.
        zero_rad_per_s: f64,
        /// Pole `p > 0`, rad/s.
        pole_rad_per_s: f64,
    },
}

/// A validated first-order discrete filter `y_k = b0 w_k + b1 w_{k−1} − a1 y_{k−1}`
/// (transposed direct form II, one state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityFilter<S> {
    b0: S,
    b1: S,
    a1: S,
    dc_gain_nm_s_per_rad: S,
}

/// Coefficients and their passivity figures, f64.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteFilter {
    /// Numerator `b0`.
    pub b0: f64,
    /// Numerator `b1`.
    pub b1: f64,
    /// Denominator `a1` (pole at `−a1`).
    pub a1: f64,
    /// `η = min_Ω Re H(e^{jΩ})`, N·m·s/rad: the strict-passivity constant of (6.11).
    pub passivity_margin_nm_s_per_rad: f64,
    /// `H(1)`, N·m·s/rad.
    pub dc_gain_nm_s_per_rad: f64,
}

impl DiscreteFilter {
    /// `min over Ω of Re H(e^{jΩ})` for `|a1| < 1`: `Re H` is a Möbius function of `cos Ω`
    /// (`(b0 + a1 b1 + (a1 b0 + b1) cos Ω)/(1 + a1² + 2 a1 cos Ω)`), hence monotone, so the
    /// minimum is at `Ω = 0` or `Ω = π`.
    fn min_real_part(b0: f64, b1: f64, a1: f64) -> f64 {
        let at_dc = (b0 + b1) / (1.0 + a1);
        let at_nyquist = (b0 - b1) / (1.0 - a1);
        at_dc.min(at_nyquist)
    }
}

impl VelocityFeedbackSpec {
    /// Discretize at `sample_period_s` (validated > 0) and check strict passivity and stability.
    pub fn discretize(&self, sample_period_s: f64, joint: usize) -> Result<DiscreteFilter, ConfigError> {
        let j = joint as u8;
        let check = |v: f64, field: Field| positive(v, field, joint);
        let (b0, b1, a1) = match *self {
            VelocityFeedbackSpec::Static { gain_nm_s_per_rad } => {
                (check(gain_nm_s_per_rad, Field::VelocityGain)?, 0.0, 0.0)
            }
            VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad, zero_rad_per_s, pole_rad_per_s } => {
                let k = check(gain_nm_s_per_rad, Field::VelocityGain)?;
                let z = check(zero_rad_per_s, Field::FilterZero)?;
                let p = check(pole_rad_per_s, Field::FilterPole)?;
                // Tustin: s = (2/T)(1 − z⁻¹)/(1 + z⁻¹).
                let w = 2.0 / sample_period_s;
                let den = w + p;
                (k * (w + z) / den, k * (z - w) / den, (p - w) / den)
            }
        };
        let pole_magnitude = libm::fabs(a1);
        let min_real_part =
            if pole_magnitude < 1.0 { DiscreteFilter::min_real_part(b0, b1, a1) } else { f64::NEG_INFINITY };
        if !(pole_magnitude < 1.0 && min_real_part > 0.0) {
            return Err(ConfigError::FilterNotStrictlyPassive { joint: j, min_real_part, pole_magnitude });
        }
        Ok(DiscreteFilter {
            b0,
            b1,
            a1,
            passivity_margin_nm_s_per_rad: min_real_part,
            dc_gain_nm_s_per_rad: (b0 + b1) / (1.0 + a1),
        })
    }
}

impl DiscreteFilter {
    /// Whether the coefficients survive the conversion to `S`, and the filter that actually runs
    /// — the rounded coefficients — is still strictly passive and stable.
    pub(crate) fn check_fits<S: Real>(&self, joint: usize) -> Result<(), ConfigError> {
        coefficient::<S>(self.b0, Field::VelocityGain, joint)?;
        coefficient::<S>(self.b1, Field::VelocityGain, joint)?;
        coefficient::<S>(self.a1, Field::FilterPole, joint)?;
        coefficient::<S>(self.dc_gain_nm_s_per_rad, Field::VelocityGain, joint)?;
        let q = |x: f64| S::from_f64(x).to_f64();
        let (b0, b1, a1) = (q(self.b0), q(self.b1), q(self.a1));
        let pole_magnitude = libm::fabs(a1);
        let min_real_part = if pole_magnitude < 1.0 { Self::min_real_part(b0, b1, a1) } else { f64::NEG_INFINITY };
        if pole_magnitude < 1.0 && min_real_part > 0.0 {
            Ok(())
        } else {
            Err(ConfigError::FilterNotStrictlyPassive { joint: joint as u8, min_real_part, pole_magnitude })
        }
    }

    /// `Σ_k |h_k|` of the impulse response (`h_0 = b0`, `h_k = (b1 − a1 b0)(−a1)^{k−1}`): the
    /// largest `|y|` for `|w| ≤ 1`, which bounds the filter's output and state.
    pub(crate) fn l1_gain_nm_s_per_rad(&self) -> f64 {
        libm::fabs(self.b0) + libm::fabs(self.b1 - self.a1 * self.b0) / (1.0 - libm::fabs(self.a1))
    }

    /// Convert to the controller's scalar.
    pub fn cast<S: Real>(&self) -> VelocityFilter<S> {
        VelocityFilter {
            b0: S::from_f64(self.b0),
            b1: S::from_f64(self.b1),
            a1: S::from_f64(self.a1),
            dc_gain_nm_s_per_rad: S::from_f64(self.dc_gain_nm_s_per_rad),
        }
    }
}

impl<S: Real> VelocityFilter<S> {
    /// One sample: output `C_v(w)` for input `w`, updating the filter `state`.
    #[inline(always)]
    pub fn apply(&self, state: &mut S, w: S) -> S {
        let y = self.b0 * w + *state;
        *state = self.b1 * w - self.a1 * y;
        y
    }

    /// Steady-state gain `H(1)`; the damping used for the safe torque after a fault.
    #[inline(always)]
    pub fn dc_gain_nm_s_per_rad(&self) -> S {
        self.dc_gain_nm_s_per_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    /// xorshift64*, so the signals are reproducible without a dependency.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    fn energy_ratio(filter: &DiscreteFilter, signal: &[f64]) -> f64 {
        let f = filter.cast::<f64>();
        let mut state = 0.0;
        let (mut wy, mut ww) = (0.0, 0.0);
        for &w in signal {
            wy += w * f.apply(&mut state, w);
            ww += w * w;
        }
        wy / ww
    }

    #[test]
    fn discrete_passivity_energy_inequality_holds_on_random_signals() {
        let specs = [
            VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.02 },
            VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: 0.05, zero_rad_per_s: 20.0, pole_rad_per_s: 400.0 },
            VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: 0.05, zero_rad_per_s: 900.0, pole_rad_per_s: 30.0 },
            VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: 1.0, zero_rad_per_s: 5.0e3, pole_rad_per_s: 2.0e4 },
        ];
        let mut rng = Rng(0x1234_5678_9abc_def1);
        for spec in specs {
            let f = spec.discretize(1e-4, 0).unwrap();
            let eta = f.passivity_margin_nm_s_per_rad;
            let mut worst = f64::INFINITY;
            for trial in 0..200 {
                let len = 50 + trial * 7;
                // White noise, random walks (low frequency) and alternating sequences (Nyquist).
                let signal: Vec<f64> = match trial % 3 {
                    0 => (0..len).map(|_| rng.next()).collect(),
                    1 => (0..len)
                        .scan(0.0, |s, _| {
                            *s += rng.next();
                            Some(*s)
                        })
                        .collect(),
                    _ => (0..len).map(|k| if k % 2 == 0 { 1.0 } else { -1.0 } * (1.0 + 0.1 * rng.next())).collect(),
                };
                worst = worst.min(energy_ratio(&f, &signal));
            }
            assert!(worst >= eta * (1.0 - 1e-9), "{spec:?}: Σwy/Σw² = {worst} < η = {eta}");
            // The bound is tight: it is approached by a signal at the minimizing frequency.
            assert!(worst <= 1.5 * eta, "{spec:?}: bound {eta} not approached ({worst})");
        }
    }

    #[test]
    fn tustin_preserves_the_continuous_real_part_bound() {
        let (k, z, p) = (0.05, 20.0, 400.0);
        let f = VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: k, zero_rad_per_s: z, pole_rad_per_s: p }
            .discretize(1e-4, 0)
            .unwrap();
        // Lead filter: min Re at DC = K z/p; DC gain K z/p.
        assert!((f.passivity_margin_nm_s_per_rad - k * z / p).abs() < 1e-12);
        assert!((f.dc_gain_nm_s_per_rad - k * z / p).abs() < 1e-12);
    }

    #[test]
    fn non_passive_filters_are_rejected() {
        let bad = VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: 0.1, zero_rad_per_s: -5.0, pole_rad_per_s: 50.0 };
        assert_eq!(
            bad.discretize(1e-3, 2).unwrap_err(),
            ConfigError::NotPositive { field: Field::FilterZero, joint: 2 }
        );
        let bad = VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.0 };
        assert_eq!(
            bad.discretize(1e-3, 1).unwrap_err(),
            ConfigError::NotPositive { field: Field::VelocityGain, joint: 1 }
        );
        // A pole beyond what the period can represent is still a valid Tustin filter (|a1| < 1):
        let ok = VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: 0.1, zero_rad_per_s: 1.0, pole_rad_per_s: 1e9 };
        assert!(ok.discretize(1e-3, 0).is_ok());
    }

    #[test]
    fn strict_passivity_check_itself_catches_a_negative_real_part() {
        // Coefficients of a non-minimum-phase filter: Re H(−1) = (b0 − b1)/(1 − a1) < 0.
        let m = DiscreteFilter::min_real_part(1.0, 2.0, 0.0);
        assert!(m < 0.0);
    }
}
