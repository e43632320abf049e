//! The loop as it runs, for the certificates: the sample period, the sensor model and the
//! controller's scalar of a run's experiment ([`LoopModel`], one source: the scenario), and the
//! sampled-data disturbance they add to the continuous-time error system ([`SampledData`]).
//!
//! **Why a disturbance on the continuous-time error system, not a lifted discrete LMI.** The
//! certificate's `V`, its vertex LMIs and the invariant-set argument are those of the
//! continuous-time error system; every effect of the digital loop enters it through one place,
//! the torque: the applied `u_k` differs from the continuous law `u_c(t)` by a bounded amount.
//! Adding that bound to the motor rows of `w̄` keeps the LMIs as they are (only `w̄` grows), keeps
//! the bound's terms readable one by one, and costs `O(h)` at the 10 kHz rates shipped, where a
//! lifted LMI would add the intersample state to every vertex LMI.
//!
//! **The terms** (motor side, joint `i`, held over `[t_k, t_k + h)`, delay `d` samples, the
//! controller reading `θ̂_m = θ_m(t_{k−d}) + q`, `|q| ≤` half a count, and the true velocity):
//! `u_k − u_c(t) = [u_ff(t_k) − u_ff(t)] − K_p q + K_p(∫_{t_{k−d}}^t Δθ̇_m + ∫_{t_{k−d}}^{t_k} θ̇_md)
//! + K_v(∫_{t_{k−d}}^t Δθ̈_m + ∫_{t_{k−d}}^{t_k} θ̈_md) + ρ`, so
//! `|u_k − u_c(t)| ≤ h sup|u̇_ff| + K_p q̄ + K_p((d+1)h Γ + d h sup|θ̇_md|) + K_v((d+1)h A + d h sup|θ̈_md|) + ρ̄`
//! with `Γ ≥ |Δθ̇_m|`, `A ≥ |Δθ̈_m|` (see [`SampledData`]) and `ρ̄` the scalar's rounding.
//! Gaussian sensor noise is unbounded: a noisy loop is refused ([`NoisySensors`]).

use plant::closed_loop::Sensors;
use plant::plant::Plant;
use plant::trajectory::{RateBounds, Trajectory};

/// The controller's number type, as the rounding bound needs it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum LoopScalar {
    /// IEEE `f64`.
    F64,
    /// IEEE `f32` (fw-core's `sin_cos_f32` for the gravity terms).
    F32,
    /// Fixed point with absolute resolution `lsb` (fw-core's `Q32`/`Q16`).
    Fixed {
        /// Value of one least significant bit.
        lsb: f64,
    },
}

/// The digital loop of a run: one source, the run's experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopModel<const M: usize> {
    /// Control period `h`, s.
    pub sample_period_s: f64,
    /// Measurement delay, samples.
    pub delay_samples: usize,
    /// Motor encoder counts per revolution when angles are quantized (per joint).
    pub motor_counts_per_rev: [Option<u32>; M],
    /// Link encoder counts per revolution when angles are quantized (per joint; FF8 reads them).
    pub link_counts_per_rev: [Option<u32>; M],
    /// Angle noise standard deviation, rad.
    pub angle_noise_rad: f64,
    /// Velocity noise standard deviation, rad/s.
    pub velocity_noise_rad_per_s: f64,
    /// The controller's scalar.
    pub scalar: LoopScalar,
    /// Proven bounds on the reference's time derivatives.
    pub reference_rates: Option<RateBounds<M>>,
}

impl<const M: usize> LoopModel<M> {
    /// From the experiment's plant (encoder resolutions of the drive files), sensors, period,
    /// scalar and trajectory.
    pub fn new(
        plant: &Plant<M>,
        sensors: &Sensors,
        sample_period_s: f64,
        scalar: LoopScalar,
        trajectory: &Trajectory<M>,
    ) -> Self {
        let drives = plant.drives();
        let counts = |c: fn(&plant::arm::Drive) -> Option<u32>| {
            core::array::from_fn(|i| if sensors.quantize { c(&drives[i]) } else { None })
        };
        Self {
            sample_period_s,
            delay_samples: sensors.delay_samples,
            motor_counts_per_rev: counts(|d| d.motor_encoder_counts_per_rev),
            link_counts_per_rev: counts(|d| d.link_encoder_counts_per_rev),
            angle_noise_rad: sensors.angle_noise_rad,
            velocity_noise_rad_per_s: sensors.velocity_noise_rad_per_s,
            scalar,
            reference_rates: Some(trajectory.rate_bounds()),
        }
    }

    /// The sampled-data model the SDP certificate takes, or why the loop cannot be certified.
    pub fn sampled_data(&self) -> Result<SampledData, NoisySensors> {
        if self.angle_noise_rad > 0.0 || self.velocity_noise_rad_per_s > 0.0 {
            return Err(NoisySensors {
                angle_noise_rad: self.angle_noise_rad,
                velocity_noise_rad_per_s: self.velocity_noise_rad_per_s,
            });
        }
        let half_count = |c: &Option<u32>| c.filter(|c| *c > 0).map_or(0.0, |c| std::f64::consts::PI / f64::from(c));
        Ok(SampledData {
            period_s: self.sample_period_s,
            delay_samples: self.delay_samples,
            motor_half_count_rad: self.motor_counts_per_rev.iter().map(half_count).collect(),
            link_half_count_rad: self.link_counts_per_rev.iter().map(half_count).collect(),
            scalar: self.scalar,
        })
    }
}

/// The sensors add Gaussian noise, which no bounded disturbance covers: not certified.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoisySensors {
    /// rad
    pub angle_noise_rad: f64,
    /// rad/s
    pub velocity_noise_rad_per_s: f64,
}

impl std::fmt::Display for NoisySensors {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "[sensors] angle_noise_rad = {:e}, velocity_noise_rad_per_s = {:e}: Gaussian noise is unbounded, the \
             certificate assumes noise-free sensors",
            self.angle_noise_rad, self.velocity_noise_rad_per_s
        )
    }
}
impl std::error::Error for NoisySensors {}

/// The digital loop as the SDP certificate bounds it (see the module docs).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SampledData {
    /// `h`, s.
    pub period_s: f64,
    /// `d`, samples.
    pub delay_samples: usize,
    /// Half a motor encoder count per joint, rad (0: not quantized).
    pub motor_half_count_rad: Vec<f64>,
    /// Half a link encoder count per joint, rad (0: not quantized).
    pub link_half_count_rad: Vec<f64>,
    /// The controller's scalar.
    pub scalar: LoopScalar,
}

impl SampledData {
    /// The ideal continuous-time loop (no hold, no delay, exact arithmetic): no extra term.
    pub fn continuous(joints: usize) -> Self {
        Self {
            period_s: 0.0,
            delay_samples: 0,
            motor_half_count_rad: vec![0.0; joints],
            link_half_count_rad: vec![0.0; joints],
            scalar: LoopScalar::F64,
        }
    }

    /// Unit roundoff `u` of a floating scalar (`0` for fixed point, whose rounding is absolute).
    pub fn unit_roundoff(&self) -> f64 {
        match self.scalar {
            LoopScalar::F64 => f64::EPSILON / 2.0,
            LoopScalar::F32 => f64::from(f32::EPSILON) / 2.0,
            LoopScalar::Fixed { .. } => 0.0,
        }
    }

    /// How the assumption list states this loop.
    pub fn describe(&self) -> String {
        if self.period_s == 0.0 {
            return "the continuous-time loop (no hold, delay, quantization or rounding modelled)".into();
        }
        let counts = if self.motor_half_count_rad.iter().all(|q| *q == 0.0) {
            "unquantized angles".to_string()
        } else {
            let c: Vec<String> =
                self.motor_half_count_rad.iter().map(|q| format!("{:.0}", std::f64::consts::PI / q)).collect();
            format!("motor encoders of {} counts/rev", c.join(", "))
        };
        format!(
            "this sampled loop: zero-order hold at h = {:.3e} s ({:.0} Hz), sensor delay {} samples, {counts}, noise-free \
             sensors, {:?} controller arithmetic",
            self.period_s,
            1.0 / self.period_s,
            self.delay_samples,
            self.scalar
        )
    }
}
