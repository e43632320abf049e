//! Nonlinear springs (harmonic drive, cubic) in the SDP certificate: a **stated deflection range**
//! and the sector it implies.
//!
//! **The sector.** Joint `i`'s spring torque is `k_1(δ_i)` (motor side, `δ_i = θ_m,i − N_iθ_l,i`),
//! `K_i = k_1'(0)` the linear part the controller's `R` holds, `k̃ = k_1 − Kδ` the remainder in
//! `r̄`. By the mean value theorem `k̃(δ) − k̃(δ_d) = κ̄ (δ − δ_d)` with `κ̄ = ∫₀¹ k̃'(δ_d + sΔδ) ds`,
//! and when `|δ|, |δ_d| ≤ D_i` the segment stays in `[−D_i, D_i]`, so
//! `κ̄ ∈ [min k_1' − K, max k_1' − K]` over it ([`fw_core::SpringLaw::stiffness_range_nm_per_rad`],
//! exact from the law's data). The spring's part of `Ḡ = ∫∇r̄` is `κ̄ bbᵀ` with
//! `b = ∂δ/∂q = e_{m,i} − N_i e_{l,i}`: one more box parameter per nonlinear joint, entering the
//! LMIs where `Ḡ` does (`lmi.rs`; FF8's `r̄` terms cancel, so it has none).
//!
//! **The range** `D_i` is a hypothesis like the motor-error bounds of `sampled_terms.rs`: stated
//! ([`super::MotorErrorBounds::deflection_rad`], set by the fixed point of `derived.rs`, which
//! proves it from the certified set `|δ_i| ≤ sup|δ_d,i| + sqrt(2ℓ* max_p bᵀH(p)⁻¹b)` when it
//! closes) or, without one, twice the larger of `sup|δ_d,i|` and the static deflection under the
//! largest gravity torque on the samples. The run check tests `|δ_i| ≤ D_i` and `|δ_d,i| ≤ D_i` at
//! every row.
//!
//! **FF7's desired deflection** `δ_d = k_1⁻¹(s)`, `s = g_i(θ_ld)/N_i` (5.30), moves with
//! `δ̇_d = ṡ/k_1'`, `δ̈_d = s̈/k_1' − k_1''ṡ²/k_1'³` (`time_bounds.rs` bounds both with
//! `k_1' ≥ k_min`, `|k_1''| ≤` [`fw_core::SpringLaw::curvature_bound_nm_per_rad2`] on the range).
//! The three-segment law's `k_1''` jumps at the blend edges, so `θ̈_md` jumps and `θ⃛_md` has no
//! bound; its variation over one desired-sample step `h_s` is bounded instead by
//! `h_s sup|θ⃛_ld| + 2 sup|δ̈_d|/N` (the only use of that rate is as a variation over `h_s`).

use crate::error_system::{DesiredSamples, ErrorSystem};
use nalgebra::DMatrix;

/// Floor of a default deflection range, rad (motor side).
pub const DEFLECTION_RANGE_FLOOR_RAD: f64 = 1e-3;

/// The stated range and the sector of one nonlinear spring.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SpringSector {
    /// Joint index (0-based).
    pub joint: usize,
    /// The stated range: `|δ|, |δ_d| ≤ this`, rad (motor side).
    pub range_rad: f64,
    /// `sup|δ_d|` over the desired samples plus the rate margin between them, rad.
    pub desired_deflection_rad: f64,
    /// `K = k_1'(0)`, N·m/rad (motor side).
    pub linear_stiffness_nm_per_rad: f64,
    /// `[min, max]` of `k_1'` over the range, N·m/rad.
    pub stiffness_range_nm_per_rad: (f64, f64),
    /// `sup|k_1''|` over the range, N·m/rad².
    pub curvature_bound_nm_per_rad2: f64,
    /// `sup|δ̇_d|`, rad/s: FF7's `sup|ġ|/(N k_min)` (`time_bounds.rs`), zero for the rigid
    /// baseline; without proven rates the largest difference quotient of the samples (a
    /// posteriori, as the certificate's basis then says).
    pub desired_deflection_rate_rad_per_s: f64,
}

impl SpringSector {
    /// The range of the mean remainder slope `κ̄` (module docs), N·m/rad.
    pub fn remainder_slope_range(&self) -> (f64, f64) {
        let (lo, hi) = self.stiffness_range_nm_per_rad;
        (lo - self.linear_stiffness_nm_per_rad, hi - self.linear_stiffness_nm_per_rad)
    }

    /// `bbᵀ` (motor-side coordinates, `n × n`): the form `κ̄` multiplies.
    pub(super) fn deflection_form(&self, m: usize, gear: f64) -> DMatrix<f64> {
        let mut b = nalgebra::DVector::zeros(2 * m);
        b[self.joint] = -gear;
        b[m + self.joint] = 1.0;
        &b * b.transpose()
    }
}

/// Motor-side deflection `δ_i = θ_m,i − N_iθ_l,i` of joint `i` at `q = [θ_l; θ_m]` (motor side).
pub fn deflection_rad(q: &[f64], m: usize, joint: usize, gear: f64) -> f64 {
    q[m + joint] - gear * q[joint]
}

/// The sectors of `system`'s nonlinear springs: ranges `stated` (per joint, `∞` for a linear
/// spring) or the default rule of the module docs. Their `desired_deflection_rad` is the samples'
/// until [`check_desired_deflection`] adds the margin between them.
pub(super) fn spring_sectors<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &DesiredSamples,
    stated: Option<&[f64]>,
) -> Result<Vec<SpringSector>, String> {
    let model = system.plant().model();
    let gear = *model.gear_ratio();
    let gravity = model.gravity();
    let mut out = Vec::new();
    for (joint, spring) in model.springs().iter().enumerate() {
        if spring.is_linear() {
            continue;
        }
        let n = gear[joint];
        let sup = |f: &dyn Fn(&crate::error_system::Desired) -> f64| desired.iter().map(f).fold(0.0, f64::max);
        let desired_deflection = sup(&|d| deflection_rad(d.angle.as_slice(), M, joint, n).abs());
        let range = match stated {
            Some(s) => s[joint],
            None => {
                let torque = sup(&|d| {
                    let ql: [f64; M] = core::array::from_fn(|k| d.angle[k]);
                    gravity.torques(&ql)[joint].abs()
                });
                let inverse = spring.inverse(torque / n, torque / (n * spring.min_stiffness_nm_per_rad()));
                let static_deflection = if inverse.converged {
                    inverse.deflection_rad.abs()
                } else {
                    torque / (n * spring.min_stiffness_nm_per_rad())
                };
                (2.0 * desired_deflection.max(static_deflection)).max(DEFLECTION_RANGE_FLOOR_RAD)
            }
        };
        if !(range.is_finite() && range > 0.0) {
            return Err(format!(
                "joint {}: the nonlinear spring needs a finite deflection range > 0, got {range}",
                joint + 1
            ));
        }
        out.push(SpringSector {
            joint,
            range_rad: range,
            desired_deflection_rad: desired_deflection,
            linear_stiffness_nm_per_rad: spring.stiffness_at_zero_nm_per_rad(),
            stiffness_range_nm_per_rad: spring.stiffness_range_nm_per_rad(range),
            curvature_bound_nm_per_rad2: spring.curvature_bound_nm_per_rad2(range),
            desired_deflection_rate_rad_per_s: desired
                .windows(2)
                .map(|w| {
                    let at = |d: &crate::error_system::Desired| deflection_rad(d.angle.as_slice(), M, joint, n);
                    (at(&w[1]) - at(&w[0])).abs() / desired.step_s
                })
                .fold(0.0, f64::max),
        });
    }
    Ok(out)
}

/// Add to each sector's `sup|δ_d|` the margin between the desired samples, `h_s sup|δ̇_d|`
/// (`deflection_rate`, in `sectors`' order, from `time_bounds.rs`; `None` when the samples are the
/// run's own ticks, an a-posteriori bound), and refuse a range the desired deflection leaves.
pub(super) fn check_desired_deflection(
    sectors: &mut [SpringSector],
    deflection_rate: Option<&[f64]>,
    step_s: f64,
) -> Result<(), String> {
    for (k, s) in sectors.iter_mut().enumerate() {
        let j = s.joint;
        if let Some(r) = deflection_rate {
            s.desired_deflection_rate_rad_per_s = r[k];
        }
        s.desired_deflection_rad += step_s * deflection_rate.map_or(0.0, |r| r[k]);
        if s.desired_deflection_rad > s.range_rad {
            return Err(format!(
                "joint {}: the desired deflection reaches {:.4e} rad, beyond the stated range {:.4e} rad",
                j + 1,
                s.desired_deflection_rad,
                s.range_rad
            ));
        }
    }
    Ok(())
}

/// `B = Ũ(δ) − Ũ(δ_d) − k̃(δ_d)(δ − δ_d)`, J: the Bregman divergence of the remainder's energy
/// `Ũ = U − ½Kδ²` (`Ũ' = k̃`), between `½m_lo Δδ²` and `½m_hi Δδ²` on the range.
pub fn spring_energy_j(spring: &fw_core::SpringLaw<f64>, deflection: f64, desired: f64) -> f64 {
    let k = spring.stiffness_at_zero_nm_per_rad();
    let remainder_energy = |d: f64| spring.potential_energy_j(d) - 0.5 * k * d * d;
    remainder_energy(deflection)
        - remainder_energy(desired)
        - spring.nonlinear_remainder(desired).0 * (deflection - desired)
}

/// `Σ_j B_j` over `sectors` at the desired state `desired_rad` plus the error `error_rad` (motor
/// side `[θ_l; θ_m]`): the springs' energy term of `V` per unit `μ`.
pub fn spring_energy_sum<const M: usize>(
    system: &ErrorSystem<'_, M>,
    sectors: &[SpringSector],
    desired_rad: &[f64],
    error_rad: &[f64],
) -> f64 {
    let model = system.plant().model();
    let gear = model.gear_ratio();
    let actual: Vec<f64> = desired_rad.iter().zip(error_rad).map(|(d, e)| d + e).collect();
    sectors
        .iter()
        .map(|s| {
            let j = s.joint;
            spring_energy_j(
                &model.springs()[j],
                deflection_rad(&actual, M, j, gear[j]),
                deflection_rad(desired_rad, M, j, gear[j]),
            )
        })
        .sum()
}

/// The springs `sectors` as `(f_j, h_j, rate_j)` in `coordinates` (`n` of them): `F_j = f_jf_jᵀ`
/// the deflection form, `h_j` the half-width of the mean remainder slope `κ̄_j` about its sector
/// centre, `rate_j = (κ_hi − κ_lo) sup|δ̇_d|` (the cover's norm-bounded springs, `lmi.rs`).
pub(super) fn rank_one_rows(
    coordinates: &crate::coordinates::Coordinates,
    sectors: &[SpringSector],
    n: usize,
) -> Vec<(nalgebra::DVector<f64>, f64, f64)> {
    let m = n / 2;
    sectors
        .iter()
        .filter_map(|sector| {
            let j = sector.joint;
            let form = coordinates.form(&sector.deflection_form(m, 1.0 / coordinates.scale[m + j]));
            let (lo, hi) = sector.remainder_slope_range();
            // Rank one: F = ffᵀ, f = F e_k / sqrt(F_kk) at the largest diagonal entry.
            let k = (0..n).max_by(|a, b| form[(*a, *a)].total_cmp(&form[(*b, *b)]))?;
            (form[(k, k)] > 0.0 && hi > lo).then(|| {
                let f = form.column(k) / form[(k, k)].sqrt();
                (f, 0.5 * (hi - lo), (hi - lo) * sector.desired_deflection_rate_rad_per_s)
            })
        })
        .collect()
}
