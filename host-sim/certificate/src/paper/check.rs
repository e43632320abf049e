//! The paper's certificate checked along a simulated run (the ticks of [`crate::ticks`]).
//!
//! At every tick: `V_2(t) = V_1(Δθ, Δθ̇)` on the simulated error, the envelope of the
//! certificate, the certificate's hypotheses as they hold on this run (`‖e‖ ≤ χ‖x‖ + ρ` with the
//! `e` of the torque actually applied, `‖Δθ‖ ≤ γ_e`, deflections in the range the spring bounds
//! hold for, no torque saturation), and `V̇_2` exactly (8.6), for the paper's "less
//! conservative" route: the smallest `ρ̂` with `V̇_2 ≤ −σ̂V_2 + ρ̂` at every tick, over a range of
//! `σ̂` — an **a-posteriori** check of this run, not a guarantee (it says nothing about other
//! runs, and holds only at the ticks).
//!
//! A certified run whose hypotheses hold at every tick but whose `V_2` crosses the envelope is a
//! bug in this maths or code: [`check_run`] returns [`EnvelopeViolated`].

use super::lyapunov::PaperLyapunov;
use super::proposition::PaperCertificate;
use crate::coordinates::Coordinates;
use crate::envelope;
use crate::ticks::Tick;
use nalgebra::DMatrix;

/// A certified run crossed its envelope while every hypothesis held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvelopeViolated {
    /// s
    pub time_s: f64,
    /// `V_2(t)`.
    pub v: f64,
    /// The envelope at `t`.
    pub envelope: f64,
}

impl std::fmt::Display for EnvelopeViolated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "certified run crossed its envelope at t = {:.4} s: V_2 = {:.6e} > {:.6e} with every hypothesis holding — a bug in the certificate",
            self.time_s, self.v, self.envelope
        )
    }
}
impl std::error::Error for EnvelopeViolated {}

/// Per-tick values of the check.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CheckRow {
    /// s
    pub time_s: f64,
    /// `V_2(t)`.
    pub v: f64,
    /// `V̇_2(t)` from (8.6).
    pub v_rate: f64,
    /// `‖e‖` in the certificate's coordinates.
    pub perturbation_norm: f64,
    /// `χ‖x‖ + ρ`.
    pub perturbation_bound: f64,
    /// `‖Δθ‖` in the certificate's coordinates.
    pub angle_error_norm: f64,
    /// `‖Δθ_l‖`, rad.
    pub link_error_norm_rad: f64,
}

/// What the check found.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunCheck {
    /// Certified a priori (all conditions).
    pub certified: bool,
    /// Ticks where `‖e‖ > χ‖x‖ + ρ`.
    pub perturbation_bound_violations: usize,
    /// Largest `‖e‖ / (χ‖x‖ + ρ)`.
    pub worst_perturbation_ratio: f64,
    /// Ticks where `‖Δθ‖ > γ_e`.
    pub region_violations: usize,
    /// Ticks where a deflection left the range of the spring bounds.
    pub deflection_range_violations: usize,
    /// Ticks with torque saturation.
    pub saturated_ticks: usize,
    /// Every hypothesis held at every tick.
    pub hypotheses_hold: bool,
    /// `min_t (envelope − V_2)/envelope` (negative: crossed).
    pub min_envelope_margin: f64,
    /// Ticks above the envelope by at most [`crate::envelope::ENVELOPE_RELATIVE_TOLERANCE`]
    /// (round-off; larger crossings are errors).
    pub round_off_envelope_crossings: usize,
    /// Largest `‖Δθ_l‖` over the second half of the run, rad (the measured ultimate error).
    pub measured_ultimate_link_error_rad: f64,
    /// The certificate's ultimate bound on `‖Δθ_l‖`, rad.
    pub certified_ultimate_link_error_rad: f64,
    /// Bound / measured.
    pub conservatism_ratio: f64,
    /// A-posteriori route: `(σ̂, ρ̂)` minimizing `ρ̂/σ̂` with `V̇_2 ≤ −σ̂V_2 + ρ̂` at every tick.
    pub a_posteriori_sigma_rho: (f64, f64),
    /// A-posteriori ultimate bound on `‖Δθ_l‖` from `V_2 ≤ ρ̂/σ̂` and `α_1`, rad.
    pub a_posteriori_link_error_bound_rad: f64,
    /// Per tick.
    #[serde(skip)]
    pub rows: Vec<CheckRow>,
}

/// Check `certificate` (in `coordinates`) along `ticks`; `p`, `dv` are the error system's
/// `R + BK_pBᵀ`, `D_0 + BK_vBᵀ`.
pub fn check_run(
    p: &DMatrix<f64>,
    dv: &DMatrix<f64>,
    certificate: &PaperCertificate,
    coordinates: &Coordinates,
    deflection_range_rad: &[f64],
    ticks: &[Tick],
) -> Result<RunCheck, EnvelopeViolated> {
    let m = deflection_range_rad.len();
    let lyapunov = PaperLyapunov { c: certificate.c };
    let (chi, rho) = (certificate.perturbation.chi, certificate.perturbation.rho);
    let mut rows = Vec::with_capacity(ticks.len());
    let mut check = RunCheck {
        certified: certificate.certified,
        perturbation_bound_violations: 0,
        worst_perturbation_ratio: 0.0,
        region_violations: 0,
        deflection_range_violations: 0,
        saturated_ticks: 0,
        hypotheses_hold: true,
        min_envelope_margin: f64::INFINITY,
        round_off_envelope_crossings: 0,
        measured_ultimate_link_error_rad: 0.0,
        certified_ultimate_link_error_rad: certificate.ultimate_link_error_bound_rad,
        conservatism_ratio: f64::NAN,
        a_posteriori_sigma_rho: (f64::NAN, f64::NAN),
        a_posteriori_link_error_bound_rad: f64::NAN,
        rows: Vec::new(),
    };
    let t0 = ticks.first().map_or(0.0, |r| r.time_s);
    for tick in ticks {
        let state = tick.state();
        let v = lyapunov.value(p, dv, &state);
        let v_rate = lyapunov.derivative(p, dv, &state, &tick.mass_rate, &tick.coriolis, &tick.perturbation);
        let dq_c = coordinates.displacement(&tick.angle_error);
        let x_norm = dq_c.norm().hypot(coordinates.displacement(&tick.velocity_error).norm());
        let e_norm = coordinates.force(&tick.perturbation).norm();
        let bound = chi * x_norm + rho;
        let ratio = e_norm / bound;
        check.worst_perturbation_ratio = check.worst_perturbation_ratio.max(ratio);
        if ratio > 1.0 {
            check.perturbation_bound_violations += 1;
        }
        if dq_c.norm() > certificate.gamma_e {
            check.region_violations += 1;
        }
        if tick.deflection_rad.iter().zip(deflection_range_rad).any(|(d, r)| d.abs() > *r) {
            check.deflection_range_violations += 1;
        }
        if tick.saturated {
            check.saturated_ticks += 1;
        }
        let link_error = tick.angle_error.rows(0, m).norm();
        rows.push(CheckRow {
            time_s: tick.time_s,
            v,
            v_rate,
            perturbation_norm: e_norm,
            perturbation_bound: bound,
            angle_error_norm: dq_c.norm(),
            link_error_norm_rad: link_error,
        });
    }
    check.hypotheses_hold = check.perturbation_bound_violations == 0
        && check.region_violations == 0
        && check.deflection_range_violations == 0
        && check.saturated_ticks == 0;
    let half = ticks.last().map_or(0.0, |r| 0.5 * (r.time_s + t0));
    for r in &rows {
        if r.time_s >= half {
            check.measured_ultimate_link_error_rad = check.measured_ultimate_link_error_rad.max(r.link_error_norm_rad);
        }
        if certificate.certified {
            let envelope = certificate.envelope(r.time_s - t0);
            // Relative slack for round-off in V (a sum of terms up to γ_p‖Δθ‖²): crate::envelope.
            let margin = envelope::relative_margin(r.v, envelope, envelope);
            check.min_envelope_margin = check.min_envelope_margin.min(margin);
            match envelope::judge(margin) {
                envelope::Crossing::None => {}
                envelope::Crossing::RoundOff => check.round_off_envelope_crossings += 1,
                envelope::Crossing::Crossed if check.hypotheses_hold => {
                    return Err(EnvelopeViolated { time_s: r.time_s, v: r.v, envelope });
                }
                envelope::Crossing::Crossed => {}
            }
        }
    }
    check.conservatism_ratio = check.certified_ultimate_link_error_rad / check.measured_ultimate_link_error_rad;
    // A posteriori: ρ̂(σ̂) = max (V̇ + σ̂ V), ultimate ρ̂/σ̂, minimized over σ̂ on a log grid.
    let mut best = (f64::NAN, f64::NAN, f64::INFINITY);
    for k in 0..=120 {
        let sigma = 10f64.powf(-3.0 + 7.0 * k as f64 / 120.0);
        let rho_hat = rows.iter().map(|r| r.v_rate + sigma * r.v).fold(f64::NEG_INFINITY, f64::max).max(0.0);
        if rho_hat / sigma < best.2 {
            best = (sigma, rho_hat, rho_hat / sigma);
        }
    }
    check.a_posteriori_sigma_rho = (best.0, best.1);
    let alpha_1 = certificate.alpha[0];
    let link_scale = coordinates.scale[..m].iter().copied().fold(f64::INFINITY, f64::min);
    check.a_posteriori_link_error_bound_rad =
        if alpha_1 > 0.0 { (best.2 / alpha_1).sqrt() / link_scale } else { f64::INFINITY };
    check.rows = rows;
    Ok(check)
}
