//! The search for the best certificate: for each region factor (the region `Σ(Δθ̇_j/γ_j)² ≤ 1`
//! with `γ_j` a multiple of `sup|θ̇_dj|`), one SDP per `σ` on a log grid, then a golden section on
//! `log σ` around the best grid point; every candidate is verified exactly, and the smallest
//! verified ultimate bound `sqrt(2V_∞/κ)` on `‖Δθ_l‖` wins.

use super::certificate::{SdpCertificate, SdpInitial, SdpProfile};
use super::error::SdpError;
use super::lmi::{Decision, Problem};
use super::options::SdpOptions;
use super::setup::Setup;
use super::solve::{Scaling, solve};
use super::verify::{Verified, verify};
use crate::error_system::{Desired, ErrorSystem};
use crate::paper::constants::Knowledge;
use nalgebra::DMatrix;

/// Find, verify and return the SDP certificate for `system` along the desired-state samples
/// `desired` (a priori for FF7 and the rigid baseline; FF8's are the run's) from `initial`.
pub fn certify<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &[Desired],
    initial: &SdpInitial,
    options: &SdpOptions,
) -> Result<SdpCertificate, SdpError> {
    let start = std::time::Instant::now();
    let setup = Setup::new(system, desired, initial, options)?;
    let mut profile = SdpProfile { setup_s: start.elapsed().as_secs_f64(), ..SdpProfile::default() };
    let n = setup.n;
    let scaling = Scaling::new(&setup.p, &setup.dynamics.mass.constant, &setup.w_bar);
    let factors: Vec<f64> = if setup.coupled.is_empty() { vec![f64::INFINITY] } else { options.region_factors.clone() };
    let mut best: Option<SdpCertificate> = None;
    let mut last_failure = String::from("nothing tried");
    let mut solves = 0usize;
    for &factor in &factors {
        let region = setup.region(factor, options);
        let t = std::time::Instant::now();
        let (problem, parameters) = Problem::new(&setup, &region, options)?;
        profile.assembly_s += t.elapsed().as_secs_f64();
        // Bound for one σ: verified or an explanation.
        let mut attempt = |sigma: f64| -> Option<(f64, Decision, Verified)> {
            solves += 1;
            let d = match solve(&problem, &scaling, sigma, options.solve_margin, &mut profile) {
                Ok(d) => d,
                Err(e) => {
                    last_failure = e;
                    return None;
                }
            };
            let t = std::time::Instant::now();
            let verified = verify(&problem, &d, sigma);
            profile.verify_s += t.elapsed().as_secs_f64();
            match verified {
                Ok(v) => Some(((2.0 * v.ultimate_v / v.kappa).sqrt(), d, v)),
                Err(e) => {
                    last_failure = format!("σ = {sigma:.4} 1/s: {e}");
                    None
                }
            }
        };
        let mut best_here: Option<(f64, f64, Decision, Verified)> = None;
        for &sigma in &options.sigma_grid_per_s {
            if let Some((b, d, v)) = attempt(sigma)
                && best_here.as_ref().is_none_or(|x| b < x.0)
            {
                best_here = Some((b, sigma, d, v));
            }
        }
        let Some((_, s_best, _, _)) = best_here.as_ref() else { continue };
        // Golden section on log σ between the grid neighbours of the best point.
        let grid = &options.sigma_grid_per_s;
        let idx = grid.iter().position(|s| s == s_best).unwrap_or(0);
        let (mut lo, mut hi) = (grid[idx.saturating_sub(1)].ln(), grid[(idx + 1).min(grid.len() - 1)].ln());
        let ratio = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..options.golden_iterations {
            let a = hi - ratio * (hi - lo);
            let b = lo + ratio * (hi - lo);
            let fa = attempt(a.exp());
            let fb = attempt(b.exp());
            let va = fa.as_ref().map_or(f64::INFINITY, |x| x.0);
            let vb = fb.as_ref().map_or(f64::INFINITY, |x| x.0);
            for cand in [fa, fb].into_iter().flatten() {
                if best_here.as_ref().is_none_or(|x| cand.0 < x.0) {
                    let sigma = if cand.0 == va { a.exp() } else { b.exp() };
                    best_here = Some((cand.0, sigma, cand.1, cand.2));
                }
            }
            if va < vb {
                hi = b;
            } else {
                lo = a;
            }
        }
        let (bound, sigma, d, v) = best_here.expect("checked above");
        if best.as_ref().is_some_and(|b| b.ultimate_link_error_bound_rad <= bound) {
            continue;
        }
        let rows = |a: &DMatrix<f64>| (0..n).map(|r| (0..n).map(|c| a[(r, c)]).collect()).collect();
        best = Some(SdpCertificate {
            coordinates: setup.coordinates.clone(),
            q: rows(&d.q),
            pi: rows(&d.pi),
            kinetic_weight: d.mu,
            lambda: d.lambda.iter().copied().collect(),
            disturbance_bound: setup.w_bar.iter().copied().collect(),
            desired_velocity_bound: setup.velocity_box.clone(),
            region_rad_per_s: region.clone(),
            sigma_per_s: sigma,
            initial_v: v.initial_v,
            ultimate_v: v.ultimate_v,
            region_level: v.region_level,
            kappa: v.kappa,
            hessian_min_eigenvalue: v.hessian_min,
            ultimate_link_error_bound_rad: bound,
            link_error_bound_rad: (2.0 * v.initial_v.max(v.ultimate_v) / v.kappa).sqrt(),
            worst_vertex_eigenvalue: v.worst_eigenvalue,
            vertices: problem.vertices.len(),
            parameters: parameters.clone(),
            feedforward: system.kind,
            method: format!(
                "matrix-weighted V (8.19 with Q, Π), dissipation LMI V̇ ≤ −σV + Σλ_i w_i² at {} vertices of a {}-parameter box \
                 (features {}), region Σ(Δθ̇_j/γ_j)² ≤ 1 with γ = {factor}×sup|θ̇_dj|, Clarabel SDP per σ (log grid + golden section, \
                 {solves} solves so far), candidate re-verified by exact eigenvalues at every vertex",
                problem.vertices.len(),
                parameters.len(),
                setup.labels.join(", "),
            ),
            knowledge: Knowledge::of(system.kind),
            assumptions: assumptions(system, options),
            solve_time_s: 0.0,
            sdp_solves: 0,
            profile: SdpProfile::default(),
        });
    }
    let mut cert = best.ok_or(SdpError::Infeasible { last: last_failure })?;
    cert.solve_time_s = start.elapsed().as_secs_f64();
    cert.sdp_solves = solves;
    cert.profile = profile;
    Ok(cert)
}

/// What an SDP certificate assumes (listed in it).
fn assumptions<const M: usize>(system: &ErrorSystem<'_, M>, options: &SdpOptions) -> Vec<String> {
    let knowledge = Knowledge::of(system.kind);
    vec![
        format!(
            "continuous-time loop: the {} sampling, quantization and f32 rounding are covered only as far as the \
             disturbance margin covers them (the run check tests |w_i| ≤ w̄_i with the applied torque)",
            crate::report::rate_label(system.sample_period_s)
        ),
        "exact plant parameters (the controller's model is the plant's, checked field by field), static K_v, no \
         torque saturation"
            .into(),
        "springs linear at every deflection (decided from the law) with the controller's R their linear part \
         (r̄ = gravity)"
            .into(),
        "M, the Christoffel slices and ∇r̄ affine in the stated trigonometric features (fit checked at random \
         configurations); features treated as independent in [−1, 1]"
            .into(),
        format!(
            "desired-state suprema (θ̇_d box, w̄) over the time samples, widened by {:.0} % ({}{})",
            100.0 * options.disturbance_margin,
            knowledge.label(),
            if knowledge == Knowledge::APosteriori { ": FF8's are the run's own ticks" } else { "" }
        ),
        format!(
            "envelope crossings up to {:.0e} of the certificate's level counted as round-off",
            crate::envelope::ENVELOPE_RELATIVE_TOLERANCE
        ),
    ]
}
