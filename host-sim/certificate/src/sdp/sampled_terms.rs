//! The sampled-data disturbance of [`crate::sampled`] as a bound on the motor rows of `w̄`, and
//! the hypotheses on the motor error it uses (checked at every integrator substep of a run).
//!
//! Motor side, joint `i` (`N` its gear ratio, `h` the period, `d` the delay):
//! `δ̄_i = h sup|u̇_ff| + K_p q̄ + K_p((d+1)h Γ + d h V_1) + K_v((d+1)h A + d h V_2) + ρ̄`, with
//! - `V_1 ≥ sup|θ̇_md|`, `V_2 ≥ sup|θ̈_md|`: the desired-state samples plus the proven margins of
//!   `time_bounds.rs` (FF7, rigid); FF8: the run's ticks (a posteriori);
//! - `sup|u̇_ff| ≤ sup|ġ|/N` for FF7 (`u_ff = −k(δ_d) = g/N`), `0` for the rigid baseline; FF8's
//!   is not derived here (FF8 is a posteriori);
//! - `Γ ≥ |Δθ̇_m|`, `A ≥ |Δθ̈_m|`, `E ≥ |Δθ_m|`: **hypotheses**, either explicit
//!   ([`super::SdpOptions::motor_error_hypotheses`], set by the fixed point of `derived.rs`, which
//!   proves them from the certified set when it closes) or fixed from the reference
//!   (`Γ = max(f V_1, γ_0)`, `E = max(f sup|θ_md − θ_md(0)|, ε_0)` with
//!   `f` = [`super::SdpOptions::motor_error_fraction`], and `A = max(a V_2, α_0)` with
//!   `a` = [`super::SdpOptions::motor_acceleration_factor`]: the motor error a fraction of the
//!   motor's desired motion, its acceleration that of the desired one; the rigid baseline's
//!   rotor accelerates beyond `θ̈_md = Nθ̈_ld` to deflect the spring) and checked along the run at every substep, like the region and
//!   no-saturation hypotheses — a hypothesis, not a derived bound;
//! - `ρ̄` the controller's rounding: for a floating scalar of unit roundoff `u`, with
//!   `γ_k = ku/(1 − ku)` and the stated count `k = 16` of roundings along any path of the torque
//!   expression `u_ff − K_p(θ̂_m − (Nθ_ld − δ_d)) − K_v(θ̂̇_m − (Nθ̇_ld + δ̇_d))` (conversions in,
//!   products, sums), the standard bound `γ_k Σ|terms|`, the terms bounded by
//!   `|θ̂_m| ≤ X + E`, `|Nθ_ld| ≤ X + |δ_d|`, `|θ̂̇_m| ≤ V_1 + Γ`, plus the gravity evaluation
//!   error `(s_e + γ_k) Σ_s|c_s|` (fw-core's `sin_cos_f32` absolute error `s_e = 2.5e-7` on its
//!   accurate range; `Σ_s|c_s| = Σ_f|G_f|_ii`, the gravity coefficients, read off the affine
//!   `∇g`) entering `u_ff` with `1/N`, `θ_md` with `K_p/(NK)`, and `θ̇_md` with
//!   `K_v sup|θ̇_l|/(NK)`. A fixed-point scalar's rounding is not derived here: refused.

use super::features::AffineDynamics;
use super::springs::SpringSector;
use super::time_bounds::DesiredRates;
use crate::coordinates::Coordinates;
use crate::error_system::{Desired, DesiredSamples, ErrorSystem, FeedforwardKind};
use crate::sampled::{LoopScalar, SampledData};
use nalgebra::DVector;

/// Roundings along any path of the torque expression (module docs).
pub const ROUNDINGS: f64 = 16.0;
/// fw-core's `sin_cos_f32` absolute error on its accurate range (its test asserts it).
pub const SIN_COS_F32_ABS_ERROR: f64 = 2.5e-7;
/// Floors of the hypotheses `Γ` (rad/s), `A` (rad/s²), `E` (rad), motor side.
pub const HYPOTHESIS_FLOORS: [f64; 3] = [0.05, 0.5, 0.01];

/// Per-joint bounds on the motor error, motor side, and the configuration tube on the link error:
/// hypotheses the certificate's `w̄` takes, or the bounds `derived.rs` derives from a certified set.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MotorErrorBounds {
    /// On `|Δθ_m,i|`, rad.
    pub angle_rad: Vec<f64>,
    /// On `|Δθ̇_m,i|`, rad/s.
    pub velocity_rad_per_s: Vec<f64>,
    /// On `|Δθ̈_m,i|`, rad/s².
    pub acceleration_rad_per_s2: Vec<f64>,
    /// The configuration tube `|Δθ_l,i| ≤ this`, rad (link side): `w̄` is then taken over the
    /// configurations within it of the desired one (`setup.rs`) instead of over every one. `None`:
    /// no such hypothesis (every configuration).
    pub link_angle_rad: Option<Vec<f64>>,
    /// The deflection range `|δ_i|, |δ_d,i| ≤ this`, rad (motor side) of the nonlinear springs
    /// (`springs.rs`; `∞` for a linear spring). `None`: the default rule of `springs.rs`.
    pub deflection_rad: Option<Vec<f64>>,
}

impl MotorErrorBounds {
    /// Every bound of `self` strictly below the same bound of `other`.
    pub fn strictly_below(&self, other: &Self) -> bool {
        let below = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x < y);
        // No tube stated: nothing to prove of the link error.
        let optional = |a: &Option<Vec<f64>>, b: &Option<Vec<f64>>| match (a, b) {
            (_, None) => true,
            (Some(a), Some(b)) => below(a, b),
            (None, Some(_)) => false,
        };
        // A linear spring states no range (∞ on both sides): nothing to prove.
        let finite = |v: &Option<Vec<f64>>| {
            v.as_ref().map(|v| v.iter().map(|x| if x.is_finite() { *x } else { f64::MAX }).collect::<Vec<f64>>())
        };
        below(&self.angle_rad, &other.angle_rad)
            && below(&self.velocity_rad_per_s, &other.velocity_rad_per_s)
            && below(&self.acceleration_rad_per_s2, &other.acceleration_rad_per_s2)
            && optional(&self.link_angle_rad, &other.link_angle_rad)
            && match (finite(&self.deflection_rad), finite(&other.deflection_rad)) {
                (Some(a), Some(b)) => a.iter().zip(&b).all(|(x, y)| x < y || (*x == f64::MAX && *y == f64::MAX)),
                (a, b) => optional(&a, &b),
            }
    }

    /// Shape and range for an arm of `m` joints: `m` values per bound, a tube's `≥ 0`.
    pub(super) fn validate(&self, m: usize) -> Result<(), String> {
        let bounds = [&self.angle_rad, &self.velocity_rad_per_s, &self.acceleration_rad_per_s2];
        if bounds.iter().any(|v| v.len() != m)
            || self.link_angle_rad.as_ref().is_some_and(|t| t.len() != m || t.iter().any(|x| x.is_nan() || *x < 0.0))
            || self.deflection_rad.as_ref().is_some_and(|t| t.len() != m || t.iter().any(|x| x.is_nan() || *x <= 0.0))
        {
            return Err(format!(
                "explicit motor-error hypotheses need {m} values per bound (a tube: {m} values ≥ 0; deflection ranges: {m} \
                 values > 0)"
            ));
        }
        Ok(())
    }

    /// Every bound times `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        let s = |v: &[f64]| v.iter().map(|x| x * factor).collect();
        Self {
            angle_rad: s(&self.angle_rad),
            velocity_rad_per_s: s(&self.velocity_rad_per_s),
            acceleration_rad_per_s2: s(&self.acceleration_rad_per_s2),
            link_angle_rad: self.link_angle_rad.as_deref().map(s),
            deflection_rad: self.deflection_rad.as_deref().map(s),
        }
    }
}

/// The hypotheses on the motor error the sampled-data term uses (motor side, per joint).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MotorErrorHypotheses {
    /// `E ≥ |Δθ_m,i|`, rad.
    pub angle_rad: Vec<f64>,
    /// `Γ ≥ |Δθ̇_m,i|`, rad/s.
    pub velocity_rad_per_s: Vec<f64>,
    /// `A ≥ |Δθ̈_m,i|`, rad/s².
    pub acceleration_rad_per_s2: Vec<f64>,
    /// The configuration tube `|Δθ_l,i| ≤ this`, rad, that `w̄` assumes (`None`: none).
    pub link_angle_rad: Option<Vec<f64>>,
    /// The deflection ranges `|δ_i|, |δ_d,i| ≤ this`, rad (motor side; `∞` for a linear spring)
    /// the spring sectors assume (`None`: every spring linear).
    pub deflection_rad: Option<Vec<f64>>,
    /// The held torque's drift rate `sup|u̇_ff| + K_pΓ + K_vA`, N·m/s (motor side): the run check
    /// tests `|u − u_c(t)| ≤ floor + (held + d h) · rate` at every row, `u_c` the continuous law.
    pub hold_rate_nm_per_s: Vec<f64>,
    /// The rest of `δ̄`: quantization, the delay's reference skew, rounding, N·m (motor side).
    pub hold_floor_nm: Vec<f64>,
    /// `d h`, s.
    pub delay_s: f64,
}

impl MotorErrorHypotheses {
    /// `E`, `Γ`, `A`.
    pub fn bounds(&self) -> MotorErrorBounds {
        MotorErrorBounds {
            angle_rad: self.angle_rad.clone(),
            velocity_rad_per_s: self.velocity_rad_per_s.clone(),
            acceleration_rad_per_s2: self.acceleration_rad_per_s2.clone(),
            link_angle_rad: self.link_angle_rad.clone(),
            deflection_rad: self.deflection_rad.clone(),
        }
    }

    /// `δ̄_i = floor + (d + 1) h · rate`, N·m (motor side): the bound on `|u − u_c|` the term
    /// puts in `w̄`, for the loop's period `period_s`.
    pub fn hold_bound_nm(&self, period_s: f64) -> Vec<f64> {
        self.hold_floor_nm
            .iter()
            .zip(&self.hold_rate_nm_per_s)
            .map(|(f, r)| f + (self.delay_s + period_s) * r)
            .collect()
    }
}

/// `δ̄` (working coordinates, motor rows; link rows zero) and the hypotheses it uses (`explicit`
/// as validated by `Setup::new`, [`MotorErrorBounds::validate`]).
pub(super) fn sampled_terms<const M: usize>(
    system: &ErrorSystem<'_, M>,
    coordinates: &Coordinates,
    dynamics: &AffineDynamics,
    desired: &DesiredSamples,
    rates: Option<&DesiredRates>,
    data: &SampledData,
    (fraction, acceleration_factor, explicit, springs): (f64, f64, Option<&MotorErrorBounds>, &[SpringSector]),
) -> Result<(DVector<f64>, MotorErrorHypotheses), String> {
    if let LoopScalar::Fixed { .. } = data.scalar
        && data.period_s > 0.0
    {
        return Err("the rounding of a fixed-point controller is not derived: no sampled-data certificate".into());
    }
    let n = 2 * M;
    let step_s = desired.step_s;
    let gear = *system.plant().model().gear_ratio();
    let sup = |f: &dyn Fn(&Desired) -> f64| desired.iter().map(f).fold(0.0, f64::max);
    let start = desired.first().map_or(0.0, |d| d.angle[M]);
    let mut out = DVector::zeros(n);
    let mut hyp = MotorErrorHypotheses {
        angle_rad: vec![],
        velocity_rad_per_s: vec![],
        acceleration_rad_per_s2: vec![],
        link_angle_rad: explicit.and_then(|b| b.link_angle_rad.clone()),
        deflection_rad: (!springs.is_empty()).then(|| {
            (0..M).map(|i| springs.iter().find(|s| s.joint == i).map_or(f64::INFINITY, |s| s.range_rad)).collect()
        }),
        hold_rate_nm_per_s: vec![],
        hold_floor_nm: vec![],
        delay_s: data.delay_samples as f64 * data.period_s,
    };
    let form = coordinates.form(&system.r);
    for i in 0..M {
        let m = M + i;
        let (kp, kv, ni) = (system.kp[i], system.kv[i], gear[i]);
        // Motor side = N × working coordinates for angles and their rates.
        let margin = |k: usize| rates.map_or(0.0, |r| ni * r.rates[k][m] * step_s);
        let v1 = sup(&|d| d.velocity[m].abs()) + margin(1);
        let v2 = sup(&|d| d.acceleration[m].abs()) + rates.map_or(0.0, |r| ni * r.rates[2][m] * step_s);
        let x = sup(&|d| d.angle[m].abs()) + margin(0);
        let travel = sup(&|d| (d.angle[m] - start).abs()) + margin(0);
        let [g0, a0, e0] = HYPOTHESIS_FLOORS;
        let (gamma, accel, err) = match explicit {
            Some(b) => (b.velocity_rad_per_s[i], b.acceleration_rad_per_s2[i], b.angle_rad[i]),
            None => ((fraction * v1).max(g0), (acceleration_factor * v2).max(a0), (fraction * travel).max(e0)),
        };
        let (h, delay) = (data.period_s, data.delay_samples as f64);
        let ff_rate = match (system.kind, rates) {
            (FeedforwardKind::Ff7, Some(r)) => r.gravity_rate[i] / ni,
            _ => 0.0,
        };
        let rate = ff_rate + kp * gamma + kv * accel;
        let skew = kp * data.motor_half_count_rad[i] + delay * h * (kp * v1 + kv * v2);
        let hold = (delay + 1.0) * h * rate + skew;
        let u = data.unit_roundoff();
        let rounding = if u == 0.0 || h == 0.0 {
            0.0
        } else {
            let gk = ROUNDINGS * u / (1.0 - ROUNDINGS * u);
            // Gravity coefficients Σ_s|c_s| of row i, the static deflection |δ_d| = |g|/(NK) ≤ that/(NK).
            let coefficients: f64 = dynamics.rbar_gradient.terms.iter().map(|(_, a)| a[(i, i)].abs()).sum();
            let nk = form[(i, i)] / ni; // N K (motor side) from N²K.
            // A nonlinear spring's |δ_d| is within its stated range (springs.rs).
            let deflection = springs.iter().find(|s| s.joint == i).map_or(coefficients / nk, |s| s.range_rad);
            let link_speed = rates.map_or(v1 / ni, |r| r.rates[0][i]);
            let rigid = system.kind == FeedforwardKind::Rigid;
            let gravity_error = if rigid { 0.0 } else { (SIN_COS_F32_ABS_ERROR + gk) * coefficients };
            let u_ff = if rigid { 0.0 } else { coefficients / ni };
            let linear = gk * (u_ff + kp * (2.0 * x + err + 2.0 * deflection) + kv * (2.0 * v1 + gamma));
            match springs.iter().find(|s| s.joint == i) {
                None => linear + gravity_error * (1.0 / ni + kp / nk + kv * link_speed / nk),
                Some(sector) => {
                    linear
                        + nonlinear_spring_rounding(
                            sector,
                            ni,
                            (kp, kv),
                            gk,
                            u,
                            gravity_error,
                            coefficients,
                            link_speed,
                        )
                }
            }
        };
        out[m] = hold + rounding;
        hyp.hold_rate_nm_per_s.push(rate);
        hyp.hold_floor_nm.push(skew + rounding);
        hyp.angle_rad.push(err);
        hyp.velocity_rad_per_s.push(gamma);
        hyp.acceleration_rad_per_s2.push(accel);
    }
    // Motor-side torques to working coordinates.
    Ok((coordinates.force(&out), hyp))
}

/// The rounding terms a nonlinear spring adds to `ρ̄` (joint `sector.joint`, motor side, N·m):
/// the remainder `k̃` FF8's `u_ff` and `θ_md` evaluate (`|k̃| ≤ (k_max − K)D`, twice in each),
/// FF7's spring inverse (its residual `≤ 16u|τ|`, `τ ≤ Σ_s|c_s|/N`, moves `δ_d` by
/// `≤ 16u|τ|/k_min`) and the gravity error `e_g` through `δ_d` (`/(N k_min)`), each entering
/// `θ_md` with `K_p` and `θ̇_md = Nθ̇_ld + ġ/(N k_1'(δ_d))` with
/// `K_v (sup|ġ|/N) k''_max/k_min²` per unit of `δ_d` error (`sup|ġ| ≤ Σ_s|c_s| sup|θ̇_l|`), plus
/// the gravity error's own `K_v sup|θ̇_l|/(N k_min)` and `1/N`.
#[allow(clippy::too_many_arguments)]
fn nonlinear_spring_rounding(
    sector: &SpringSector,
    gear: f64,
    (kp, kv): (f64, f64),
    gk: f64,
    unit_roundoff: f64,
    gravity_error: f64,
    coefficients: f64,
    link_speed: f64,
) -> f64 {
    let (k_min, k_max) = sector.stiffness_range_nm_per_rad;
    let remainder = (k_max - sector.linear_stiffness_nm_per_rad).abs() * sector.range_rad;
    let evaluation = gk * 2.0 * remainder * (1.0 + kp / sector.linear_stiffness_nm_per_rad);
    let deflection_error = (16.0 * unit_roundoff * coefficients / gear + gravity_error / gear) / k_min;
    let gravity_rate = coefficients * link_speed;
    let slope_error = kv * (gravity_rate / gear) * sector.curvature_bound_nm_per_rad2 / (k_min * k_min);
    evaluation + deflection_error * (kp + slope_error) + gravity_error * (1.0 / gear + kv * link_speed / (gear * k_min))
}
