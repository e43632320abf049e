//! The SDP certificate checked along a simulated run: `V(t)` against the envelope
//! `e^{−σt}(V(0) − V_∞) + V_∞` and every hypothesis at every tick (`|w_i| ≤ w̄_i` with the `w`
//! of the applied torque, the region, the desired-velocity box, no saturation). A crossing while
//! the hypotheses hold is an error ([`SdpEnvelopeViolated`]): a bug in the maths or the code.

use super::certificate::SdpCertificate;
use super::springs::deflection_rad;
use crate::envelope;
use crate::error_system::{ErrorSystem, FeedforwardKind};
use crate::ticks::Tick;
use nalgebra::DMatrix;

/// The SDP certificate's check along a run: per tick `V`, its envelope, and the hypotheses.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SdpRunCheck {
    /// Ticks where some `|w_i| > w̄_i`.
    pub disturbance_violations: usize,
    /// Largest `|w_i|/w̄_i`.
    pub worst_disturbance_ratio: f64,
    /// Ticks outside the region `Σ(Δθ̇_j/γ_j)² ≤ 1`.
    pub region_violations: usize,
    /// Ticks with `|θ̇_dj|` above the certificate's box.
    pub velocity_box_violations: usize,
    /// Ticks with saturation.
    pub saturated_ticks: usize,
    /// Rows where a motor-error hypothesis of the sampled-data term (`|Δθ_m| ≤ E`,
    /// `|Δθ̇_m| ≤ Γ`, `|Δθ̈_m| ≤ A`) failed.
    pub motor_hypothesis_violations: usize,
    /// Rows where the link tube `w̄` assumes (`|Δθ_l| ≤ T`, where the certificate states one) failed.
    pub link_tube_violations: usize,
    /// Rows where a nonlinear spring's actual or desired deflection left its stated range.
    pub deflection_range_violations: usize,
    /// Rows where the applied torque left the sampled-data bound around the continuous law:
    /// `|u − u_c(t)| > floor + (held + d h) · rate` (a loop slower or later than modelled).
    pub hold_violations: usize,
    /// Largest `|u − u_c|` over that bound.
    pub worst_hold_ratio: f64,
    /// Rows checked (ticks and, when given, integrator substeps).
    pub rows_checked: usize,
    /// All hypotheses held at every tick.
    pub hypotheses_hold: bool,
    /// `min_t (envelope − V)/envelope`.
    pub min_envelope_margin: f64,
    /// Ticks above the envelope by at most [`crate::envelope::ENVELOPE_RELATIVE_TOLERANCE`]
    /// (round-off; larger crossings are errors).
    pub round_off_envelope_crossings: usize,
    /// Largest `V/envelope` after one time constant `1/σ`.
    pub max_envelope_ratio: f64,
    /// Largest `‖Δθ_l‖` over the second half of the run, rad.
    pub measured_ultimate_link_error_rad: f64,
    /// Bound / measured.
    pub conservatism_ratio: f64,
    /// Largest `|Δθ_l,i|` per joint over the second half of the run, rad.
    pub measured_ultimate_joint_error_rad: Vec<f64>,
    /// Per joint: the certificate's ultimate joint bound / the measured one.
    pub joint_conservatism_ratio: Vec<f64>,
}

/// `V` of a certified run crossed its envelope while every hypothesis held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SdpEnvelopeViolated {
    /// s
    pub time_s: f64,
    /// `V(t)`.
    pub v: f64,
    /// Envelope at `t`.
    pub envelope: f64,
}

impl std::fmt::Display for SdpEnvelopeViolated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "SDP-certified run crossed its envelope at t = {:.4} s: V = {:.6e} > {:.6e} with every hypothesis holding",
            self.time_s, self.v, self.envelope
        )
    }
}
impl std::error::Error for SdpEnvelopeViolated {}

/// Check `certificate` along `ticks` (from [`crate::ticks::ticks`] with stride 1 or more).
pub fn check_sdp_run<const M: usize>(
    system: &ErrorSystem<'_, M>,
    certificate: &SdpCertificate,
    ticks: &[Tick],
) -> Result<SdpRunCheck, SdpEnvelopeViolated> {
    let n = 2 * M;
    let c = &certificate.coordinates;
    let mut out = SdpRunCheck {
        disturbance_violations: 0,
        worst_disturbance_ratio: 0.0,
        region_violations: 0,
        velocity_box_violations: 0,
        saturated_ticks: 0,
        motor_hypothesis_violations: 0,
        link_tube_violations: 0,
        deflection_range_violations: 0,
        hold_violations: 0,
        worst_hold_ratio: 0.0,
        rows_checked: ticks.len(),
        hypotheses_hold: true,
        min_envelope_margin: f64::INFINITY,
        round_off_envelope_crossings: 0,
        max_envelope_ratio: 0.0,
        measured_ultimate_link_error_rad: 0.0,
        conservatism_ratio: f64::NAN,
        measured_ultimate_joint_error_rad: vec![0.0; M],
        joint_conservatism_ratio: vec![f64::NAN; M],
    };
    let t0 = ticks.first().map_or(0.0, |t| t.time_s);
    let half = ticks.last().map_or(0.0, |t| 0.5 * (t.time_s + t0));
    let gradient_weight = if certificate.feedforward == FeedforwardKind::Ff8 { 0.0 } else { 1.0 };
    let mut values = Vec::with_capacity(ticks.len());
    for tick in ticks {
        let q = &tick.desired.angle + &tick.angle_error;
        let cd = system.plant().dynamics().coriolis_christoffel(q.as_slice(), tick.desired.velocity.as_slice());
        let cd = DMatrix::from_fn(n, n, |r, k| cd[r][k]);
        let mut x = q.as_slice().to_vec();
        x.extend(std::iter::repeat_n(0.0, n));
        let mut xd = tick.desired.angle.as_slice().to_vec();
        xd.extend(std::iter::repeat_n(0.0, n));
        let w = &tick.perturbation + cd * &tick.velocity_error + (system.rbar(&x) - system.rbar(&xd)) * gradient_weight;
        let w = c.force(&w);
        let ratio = (0..n).map(|i| w[i].abs() / certificate.disturbance_bound[i]).fold(0.0, f64::max);
        out.worst_disturbance_ratio = out.worst_disturbance_ratio.max(ratio);
        out.disturbance_violations += usize::from(ratio > 1.0);
        let v_err = c.displacement(&tick.velocity_error);
        let region: f64 = (0..n)
            .filter(|&j| certificate.region_rad_per_s[j].is_finite())
            .map(|j| (v_err[j] / certificate.region_rad_per_s[j]).powi(2))
            .sum();
        out.region_violations += usize::from(region > 1.0);
        let vd = c.displacement(&tick.desired.velocity);
        out.velocity_box_violations += usize::from((0..n).any(|j| {
            certificate.region_rad_per_s[j].is_finite()
                && vd[j].abs() > certificate.desired_velocity_bound[j] * (1.0 + 1e-12)
        }));
        out.saturated_ticks += usize::from(tick.saturated);
        let h = &certificate.motor_error_hypotheses;
        out.motor_hypothesis_violations += usize::from((0..M).any(|i| {
            tick.angle_error[M + i].abs() > h.angle_rad[i]
                || tick.velocity_error[M + i].abs() > h.velocity_rad_per_s[i]
                || tick.acceleration_error[M + i].abs() > h.acceleration_rad_per_s2[i]
        }));
        out.link_tube_violations +=
            usize::from(h.link_angle_rad.as_ref().is_some_and(|t| (0..M).any(|i| tick.angle_error[i].abs() > t[i])));
        // A nonlinear spring's stated range: the actual and the desired deflection (springs.rs).
        if let Some(range) = &h.deflection_rad {
            let gear = system.plant().model().gear_ratio();
            let beyond = (0..M).any(|i| {
                let actual = deflection_rad(q.as_slice(), M, i, gear[i]).abs();
                let wanted = deflection_rad(tick.desired.angle.as_slice(), M, i, gear[i]).abs();
                range[i].is_finite() && actual.max(wanted) > range[i]
            });
            out.deflection_range_violations += usize::from(beyond);
        }
        if certificate.sampled_data.period_s > 0.0 {
            let ratio = (0..M)
                .map(|i| {
                    let allowed = h.hold_floor_nm[i] + (tick.held_s + h.delay_s) * h.hold_rate_nm_per_s[i];
                    // Rounding of the comparison itself (the f64 law, N·m scale).
                    let slack = 1e-12 * (1.0 + tick.torque_nm[i].abs());
                    (tick.torque_nm[i] - tick.continuous_torque_nm[i]).abs() / (allowed + slack)
                })
                .fold(0.0, f64::max);
            out.worst_hold_ratio = out.worst_hold_ratio.max(ratio);
            out.hold_violations += usize::from(ratio > 1.0);
        }
        let v = certificate.value_at(system, tick);
        let link_error = tick.angle_error.rows(0, M).norm();
        if tick.time_s >= half {
            out.measured_ultimate_link_error_rad = out.measured_ultimate_link_error_rad.max(link_error);
            for (worst, e) in out.measured_ultimate_joint_error_rad.iter_mut().zip(tick.angle_error.rows(0, M).iter()) {
                *worst = worst.max(e.abs());
            }
        }
        values.push((tick.time_s, v));
    }
    out.hypotheses_hold = out.disturbance_violations == 0
        && out.region_violations == 0
        && out.velocity_box_violations == 0
        && out.saturated_ticks == 0
        && out.motor_hypothesis_violations == 0
        && out.link_tube_violations == 0
        && out.deflection_range_violations == 0
        && out.hold_violations == 0;
    for (t, v) in values {
        let envelope = certificate.envelope(t - t0);
        // Relative to the certificate's own scale (round-off in V, ~1e-31 at a zero error).
        let margin = envelope::relative_margin(v, envelope, envelope.max(certificate.ultimate_v));
        out.min_envelope_margin = out.min_envelope_margin.min(margin);
        let crossing = envelope::judge(margin);
        out.round_off_envelope_crossings += usize::from(crossing == envelope::Crossing::RoundOff);
        // After one time constant (at t0 the ratio is 1 by construction).
        if t - t0 >= 1.0 / certificate.sigma_per_s && envelope > 0.0 {
            out.max_envelope_ratio = out.max_envelope_ratio.max(v / envelope);
        }
        if out.hypotheses_hold && crossing == envelope::Crossing::Crossed {
            return Err(SdpEnvelopeViolated { time_s: t, v, envelope });
        }
    }
    out.conservatism_ratio = certificate.ultimate_link_error_bound_rad / out.measured_ultimate_link_error_rad;
    out.joint_conservatism_ratio = certificate
        .ultimate_joint_error_bound_rad
        .iter()
        .zip(&out.measured_ultimate_joint_error_rad)
        .map(|(b, m)| b / m)
        .collect();
    Ok(out)
}
