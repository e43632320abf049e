//! The motor-error hypotheses of the sampled-data term proven from the certified set (a fixed
//! point around [`certify`]), and the torque saturation proven absent on that set.
//!
//! **The loop.** The sampled-data part `δ̄` of `w̄` (`sampled_terms.rs`) assumes
//! `|Δθ_m,i| ≤ E_i`, `|Δθ̇_m,i| ≤ Γ_i`, `|Δθ̈_m,i| ≤ A_i`. A certificate found under those
//! hypotheses has an invariant set `{V ≤ ℓ*}`, `ℓ* = max(V(0), V_∞)`, and on it the motor
//! error is bounded by `(E', Γ', A')` ([`super::verify::derived_motor_bounds`]: `row_gains` on the
//! motor rows of `z` for `E'`, `Γ'`; the error equation `MΔθ̈ = w − K(p)z` with `‖w‖ ≤ ‖w̄‖`, the
//! vertex maximum of `λ_max(KH⁻¹Kᵀ)` and the vertex minimum of `λ_min(M)` for `A'`). Hypotheses
//! `(E, Γ, A)` → `w̄` → SDP → `ℓ*` → derived `(E', Γ', A')`. If every derived value is strictly
//! below its hypothesis, the hypotheses are proven. Otherwise the hypotheses become the derived
//! values × (1 + [`SdpOptions::fixed_point_margin`]) and the SDP is re-solved at the found `σ` and
//! region (one SDP; a full search only if that fails), at most
//! [`SdpOptions::fixed_point_iterations`] times. If it does not close, the last verified
//! certificate of the first search is kept (its hypotheses, the smallest tried, give the smallest
//! bound) with its hypotheses stated and checked along the run (a posteriori,
//! [`MotorErrorBasis::Checked`] says why).
//!
//! **The link tube.** `w = a_0 + Σ_f φ_f(θ) a_f` (`setup.rs`) is bounded over every configuration
//! unless a tube `|Δθ_l,i| ≤ T_i` is stated; then over the configurations within it of `θ_ld`,
//! `|a_0 + Σ_f φ_f(θ_ld) a_f| + Σ_f ε_f|a_f|` (each feature moves by at most `ε_f`), which drops the
//! worst configuration of the torus for the ones the arm is at. The tube is a hypothesis like
//! `E, Γ, A`: its derived value is the certified set's per-joint link bound
//! `sqrt(2ℓ* max_p (LH(p)⁻¹Lᵀ)_ii)`, and it takes part in the same fixed point and the same
//! first-exit argument (`Δθ_l` is continuous). The first search states no tube; each re-solve states
//! the derived values × (1 + margin), the tube among them. Once the fixed point has closed, it
//! goes on while the closed bound shrinks by at least 1 % ([`TIGHTENING`]), and the smallest
//! closed bound is kept.
//!
//! **Why closing proves them (first exit time).** Let `T` be the supremum of the times `t` such
//! that the hypotheses hold on `[0, t)`. At `t = 0`, `V(0) ≤ ℓ*`, so the state lies in the set
//! and the derived bounds hold: `E' < E`, `Γ' < Γ`, and `A' < A` since `w(0)` obeys `w̄` (the
//! hold error at `t` involves the motor error over the window `[t − (d+1)h, t)` of the zero-order
//! hold and the delay only; before `t = 0` the loop holds its initial state, covered by the
//! state at `0`). So `T > 0` by continuity of `Δθ_m`, `Δθ̇_m` and right-continuity of `Δθ̈_m` (the
//! held torque is right-continuous). On `[0, T)` the hypotheses hold on every hold/delay window,
//! so `|w| ≤ w̄`, the dissipation inequality holds and `V ≤ ℓ*`. If `T` were finite, at `T` the
//! state is in the closed set `{V ≤ ℓ*}` (continuity), so `|Δθ_m(T)| ≤ E' < E`,
//! `|Δθ̇_m(T)| ≤ Γ' < Γ`, and `w(T)` obeys `w̄` (its window lies in `[0, T)`), so
//! `|Δθ̈_m(T)| ≤ A' < A`; by the same continuity the strict inequalities persist on
//! `[T, T + ε)`: a contradiction. So the hypotheses hold for all time, and the certificate is a
//! priori. The run check still tests them at every row.
//!
//! **Saturation** (FF7, rigid). `u_c = u_ff − K_pΔθ_m − K_vΔθ̇_m` is the continuous law and
//! `|u − u_c| ≤ δ̄` the sampled-data bound, so on the certified set
//! `|u_i| ≤ sup|u_ff,i| + K_p E_i + K_v Γ_i + δ̄_i` (the derived `E'`, `Γ'` when it closed). FF7's
//! `u_ff = r_2(θ_d) = (Rθ_d)_m + r̄_m(θ_d)`, its sup over time the samples' plus
//! `h_s Σ_j |R_mj| sup|θ̇_dj|` (the proven velocity box; `r̄_m = 0` for linear springs with rotors
//! on their axes; a nonlinear spring's `u_ff = k_1(δ_d)` moves at most `k_max/K` times faster); the rigid baseline's `u_ff = 0`. Within every drive limit, saturation is
//! proven absent ([`SdpCertificate::saturation_proven_absent`]); above one, "no saturation"
//! stays a hypothesis the run check tests and the basis says so. (Refusing instead would lose
//! spong1 FF7: its bound is 1.33 N·m against a 0.5 N·m limit, the sum of separate suprema.) FF8's
//! `u_ff` reads the measured state: not bounded here, the run check counts its saturated ticks.

use super::certificate::{MotorErrorBasis, SdpCertificate, SdpInitial};
use super::error::SdpError;
use super::lmi::{Decision, Problem};
use super::options::SdpOptions;
use super::sampled_terms::MotorErrorBounds;
use super::search::certify;
use super::setup::Setup;
use super::verify::{derived_motor_bounds, verify};
use crate::error_system::{DesiredSamples, ErrorSystem, FeedforwardKind};
use crate::sampled::SampledData;

/// A closed certificate replaces the best closed one only if its bound is smaller by this fraction.
const TIGHTENING: f64 = 0.01;

/// [`certify`], then the fixed point of the module docs: the certificate with
/// [`MotorErrorBasis::Derived`] when it closes, else the first search's with
/// [`MotorErrorBasis::Checked`]; with the torque bound on its set and whether it excludes saturation.
pub fn certify_a_priori<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &DesiredSamples,
    sampled: &SampledData,
    initial: &SdpInitial,
    options: &SdpOptions,
) -> Result<SdpCertificate, SdpError> {
    let start = std::time::Instant::now();
    let mut cert = certify(system, desired, sampled, initial, options)?;
    let started_from = cert.motor_error_hypotheses.bounds();
    // Kept when the fixed point does not close: its hypotheses are the smallest, so its bound is.
    let first = cert.clone();
    let mut solves = cert.sdp_solves;
    let mut iterations = 0;
    // The closed certificate with the smallest bound so far.
    let mut best: Option<(SdpCertificate, MotorErrorBasis)> = None;
    let mut not_closed = String::new();
    loop {
        let stated = cert.motor_error_hypotheses.bounds();
        let derived = derived_bounds(system, desired, sampled, initial, &cert, options)?;
        if derived.strictly_below(&stated) {
            let bound = cert.ultimate_link_error_bound_rad;
            // Closed: keep it if it is tighter, and go on shrinking the tube while that pays.
            if best.as_ref().is_some_and(|(b, _)| bound >= b.ultimate_link_error_bound_rad * (1.0 - TIGHTENING)) {
                break;
            }
            best = Some((
                cert.clone(),
                MotorErrorBasis::Derived { derived: derived.clone(), iterations, started_from: started_from.clone() },
            ));
        } else {
            not_closed = format!(
                "the fixed point did not close in {iterations} re-solves: derived {derived:?} not all below the stated \
                 {stated:?}"
            );
        }
        if iterations == options.fixed_point_iterations {
            break;
        }
        iterations += 1;
        let next = SdpOptions {
            motor_error_hypotheses: Some(derived.scaled(1.0 + options.fixed_point_margin)),
            ..options.clone()
        };
        // At the found σ and region first: one SDP.
        let at = SdpOptions {
            sigma_grid_per_s: vec![cert.sigma_per_s],
            golden_iterations: 0,
            region_factors: vec![region_factor(&cert, options)],
            ..next.clone()
        };
        let found = certify(system, desired, sampled, initial, &at)
            .or_else(|_| certify(system, desired, sampled, initial, &next));
        match found {
            Ok(c) => {
                solves += c.sdp_solves;
                cert = c;
            }
            Err(e) => {
                not_closed =
                    format!("re-solve {iterations} with the derived hypotheses failed ({e}); kept the first search's");
                break;
            }
        }
    }
    let basis = match best {
        Some((closed, basis)) => {
            cert = closed;
            basis
        }
        None => {
            cert = first;
            MotorErrorBasis::Checked { reason: not_closed }
        }
    };
    cert.assumptions.push(match &basis {
        MotorErrorBasis::Derived { derived, iterations, .. } => format!(
            "E, Γ, A{} proven from the certified set {{V ≤ max(V(0), V_∞)}} (fixed point closed after {iterations} re-solves; \
             derived E' = {:.3e} rad, Γ' = {:.3e} rad/s, A' = {:.3e} rad/s², each below its hypothesis)",
            match &cert.motor_error_hypotheses.link_angle_rad {
                Some(t) => format!(
                    " and the link tube |Δθ_l| ≤ {:.3e} rad (w̄ over the configurations within it)",
                    t.iter().copied().fold(0.0, f64::max)
                ),
                None => String::new(),
            } + &match &cert.motor_error_hypotheses.deflection_rad {
                Some(d) => format!(
                    " and the springs' deflection ranges {:?} rad",
                    d.iter().map(|x| format!("{x:.3e}")).collect::<Vec<_>>()
                ),
                None => String::new(),
            },
            derived.angle_rad.iter().copied().fold(0.0, f64::max),
            derived.velocity_rad_per_s.iter().copied().fold(0.0, f64::max),
            derived.acceleration_rad_per_s2.iter().copied().fold(0.0, f64::max),
        ),
        MotorErrorBasis::Checked { reason } => format!("E, Γ, A not derived: {reason}"),
    });
    cert.motor_error_basis = basis;
    cert.sdp_solves = solves;
    if system.kind != FeedforwardKind::Ff8 {
        let needs = torque_needed(system, desired, &cert);
        cert.saturation_proven_absent = needs.iter().zip(system.torque_limit_nm.iter()).all(|(n, l)| n <= l);
        let joints: Vec<String> = needs
            .iter()
            .zip(system.torque_limit_nm.iter())
            .enumerate()
            .map(|(i, (n, l))| format!("joint {}: {n:.4} of {l:.4} N·m", i + 1))
            .collect();
        cert.assumptions.push(format!(
            "torque on the certified set ≤ sup|u_ff| + K_pE + K_vΓ + δ̄ ({}): saturation {}",
            joints.join(", "),
            if cert.saturation_proven_absent { "proven absent" } else { "not excluded, checked on the run" }
        ));
        cert.torque_bound_nm = needs;
    }
    cert.solve_time_s = start.elapsed().as_secs_f64();
    Ok(cert)
}

/// The region factor of `cert` (its half-widths over `max(sup|θ̇_dj|, floor)`; `∞` without one).
fn region_factor(cert: &SdpCertificate, options: &SdpOptions) -> f64 {
    cert.region_rad_per_s
        .iter()
        .zip(&cert.desired_velocity_bound)
        .find(|(g, _)| g.is_finite())
        .map_or(f64::INFINITY, |(g, v)| g / v.max(options.min_region_rad_per_s))
}

/// `(E', Γ', A')` of `cert` (module docs), recomputed from its numbers: its stated hypotheses
/// give `w̄`, its `Q`, `Π`, `μ`, `λ` at its `σ` the verified level `ℓ* = max(V(0), V_∞)`.
pub fn derived_bounds<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &DesiredSamples,
    sampled: &SampledData,
    initial: &SdpInitial,
    cert: &SdpCertificate,
    options: &SdpOptions,
) -> Result<MotorErrorBounds, SdpError> {
    let options = SdpOptions { motor_error_hypotheses: Some(cert.motor_error_hypotheses.bounds()), ..options.clone() };
    let setup = Setup::new(system, desired, sampled, initial, &options)?;
    let (problem, _) = Problem::new(&setup, &cert.region_rad_per_s, &options)?;
    let d = Decision::of(cert);
    let v = verify(&problem, &d, cert.sigma_per_s).map_err(SdpError::Verification)?;
    derived_motor_bounds(&problem, &d, &v, &setup.coordinates.scale)
        .ok_or_else(|| SdpError::Verification("H(θ) is not positive definite".into()))
}

/// Per joint, the bound `sup|u_ff| + K_pE + K_vΓ + δ̄` on `|u|` over the certified set of `cert`,
/// N·m (module docs; FF7 and the rigid baseline).
pub fn torque_needed<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &DesiredSamples,
    cert: &SdpCertificate,
) -> Vec<f64> {
    let n = 2 * M;
    let bounds = match &cert.motor_error_basis {
        MotorErrorBasis::Derived { derived, .. } => derived.clone(),
        MotorErrorBasis::Checked { .. } => cert.motor_error_hypotheses.bounds(),
    };
    let hold = cert.motor_error_hypotheses.hold_bound_nm(cert.sampled_data.period_s);
    let scale = &cert.coordinates.scale;
    (0..M)
        .map(|i| {
            let m = M + i;
            let feedforward = if system.kind == FeedforwardKind::Rigid {
                0.0
            } else {
                let at_samples = desired
                    .iter()
                    .map(|d| {
                        let mut x = d.angle.as_slice().to_vec();
                        x.extend(std::iter::repeat_n(0.0, n));
                        (system.rbar(&x)[m] + (&system.r * &d.angle)[m]).abs()
                    })
                    .fold(0.0, f64::max);
                // u_ff = k_1(δ_d): its rate k_1'(δ_d) δ̇_d, k_1' ≤ k_max on a nonlinear spring's range.
                let stiffening = cert
                    .springs
                    .iter()
                    .find(|s| s.joint == i)
                    .map_or(1.0, |s| s.stiffness_range_nm_per_rad.1 / s.linear_stiffness_nm_per_rad);
                let rate: f64 = stiffening
                    * (0..n).map(|j| system.r[(m, j)].abs() * cert.desired_velocity_bound[j] / scale[j]).sum::<f64>();
                at_samples + desired.step_s * rate
            };
            feedforward
                + system.kp[i] * bounds.angle_rad[i]
                + system.kv[i] * bounds.velocity_rad_per_s[i]
                + hold.get(i).copied().unwrap_or(0.0)
        })
        .collect()
}
