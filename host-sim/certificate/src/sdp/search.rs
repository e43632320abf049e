//! The search for the best certificate: for each region factor (the region `Σ(Δθ̇_j/γ_j)² ≤ 1`
//! with `γ_j` a multiple of `sup|θ̇_dj|`), SDPs along a walk on a log grid of `σ` towards smaller
//! bounds, then a golden section on `log σ` around the best grid point; the factors walked the
//! same way ([`SdpOptions::bracketing`]). Every candidate is verified exactly, and the smallest
//! verified ultimate bound `sqrt(2V_∞/κ)` on `‖Δθ_l‖` wins.

use super::certificate::{MotorErrorBasis, SdpCertificate, SdpInitial, SdpProfile};
use super::error::SdpError;
use super::lmi::{Decision, Problem};
use super::options::SdpOptions;
use super::setup::Setup;
use super::solve::{Scaling, solve};
use super::springs::SpringSector;
use super::verify::{Verified, scaled_max_eigenvalue, verify};
use crate::error_system::{DesiredSamples, ErrorSystem};
use crate::paper::constants::Knowledge;
use crate::sampled::SampledData;
use nalgebra::DMatrix;
use rayon::prelude::*;

/// One verified candidate: bound, `σ`, decision, verified numbers.
type Candidate = (f64, f64, Decision, Verified);

/// One searched region: factor, half-widths, problem, parameter labels, its best candidate.
type Searched = (f64, Vec<f64>, Problem, Vec<String>, Candidate);

/// The outcome of one region factor's `σ` search.
struct FactorSearch {
    best: Option<Candidate>,
    solves: usize,
    profile: SdpProfile,
    last_failure: Option<String>,
}

/// Keep `cand` if it is strictly better than `best` (ties keep the earlier candidate).
fn keep(best: &mut Option<Candidate>, cand: Option<Candidate>) {
    if let Some(c) = cand
        && best.as_ref().is_none_or(|x| c.0 < x.0)
    {
        *best = Some(c);
    }
}

/// Solve at `σ` with vertex generation ([`SdpOptions::vertex_batch`]) from the working set
/// `active` (grown in place), then verify the candidate exactly at every vertex.
fn attempt(
    problem: &Problem,
    scaling: &Scaling,
    options: &SdpOptions,
    active: &mut Vec<usize>,
    sigma: f64,
) -> (Result<Candidate, String>, SdpProfile) {
    let mut profile = SdpProfile::default();
    if options.vertex_batch == 0 || active.is_empty() {
        *active = (0..problem.vertices.len()).collect();
    }
    let d = loop {
        let d = match solve(
            problem,
            active,
            scaling,
            sigma,
            (options.solve_margin, options.solver_tolerance),
            &mut profile,
        ) {
            Ok(d) => d,
            Err(e) => return (Err(e), profile),
        };
        if active.len() == problem.vertices.len() {
            break d;
        }
        // The vertices outside the working set that the candidate violates, worst first.
        let t = std::time::Instant::now();
        let mut violated: Vec<(f64, usize)> = (0..problem.vertices.len())
            .filter(|i| !active.contains(i))
            .filter_map(|i| {
                let (top, tol) = scaled_max_eigenvalue(&problem.dissipation(&d, &problem.vertices[i], sigma, 1.0));
                (top > -tol).then_some((top, i))
            })
            .collect();
        profile.verify_s += t.elapsed().as_secs_f64();
        if violated.is_empty() {
            break d;
        }
        violated.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        active.extend(violated.iter().take(options.vertex_batch).map(|x| x.1));
        active.sort_unstable();
    };
    let t = std::time::Instant::now();
    let verified = verify(problem, &d, sigma);
    if options.working_set_slack > 0.0 && verified.is_ok() && active.len() < problem.vertices.len() {
        // Carry to the next σ only the vertices near activity at this candidate: the next SDP
        // is smaller, and a vertex it then violates joins again (the exact check decides).
        active.retain(|&i| {
            scaled_max_eigenvalue(&problem.dissipation(&d, &problem.vertices[i], sigma, 1.0)).0
                > -options.working_set_slack
        });
        if active.is_empty() {
            active.push(0);
        }
    }
    profile.verify_s += t.elapsed().as_secs_f64();
    match verified {
        Ok(v) => (Ok(((2.0 * v.ultimate_v / v.kappa).sqrt(), sigma, d, v)), profile),
        Err(e) => (Err(format!("σ = {sigma:.4} 1/s: {e}")), profile),
    }
}

/// The `σ` search of one region (`problem`): the log grid, then a golden section on `log σ`
/// between the grid neighbours of the best point, each iteration reusing the interior point of
/// the previous one. Sequential, so the vertex working set carries from one `σ` to the next.
fn search_factor(problem: &Problem, scaling: &Scaling, options: &SdpOptions) -> FactorSearch {
    // The first and the last vertex (a single vertex LMI already bounds the objective below).
    let mut active: Vec<usize> = vec![0, problem.vertices.len() - 1];
    active.dedup();
    let mut attempt = |sigma: f64| attempt(problem, scaling, options, &mut active, sigma);
    let mut out = FactorSearch { best: None, solves: 0, profile: SdpProfile::default(), last_failure: None };
    let record = |out: &mut FactorSearch, (r, p): (Result<Candidate, String>, SdpProfile)| -> Option<Candidate> {
        out.solves += p.candidates;
        out.profile.candidates += 1;
        out.profile.assembly_s += p.assembly_s;
        out.profile.clarabel_s += p.clarabel_s;
        out.profile.verify_s += p.verify_s;
        out.profile.clarabel_iterations += p.clarabel_iterations;
        out.profile.largest_working_set = out.profile.largest_working_set.max(p.largest_working_set);
        match r {
            Ok(c) => Some(c),
            Err(e) => {
                out.last_failure = Some(e);
                None
            }
        }
    };
    let grid = &options.sigma_grid_per_s;
    let mut values: Vec<Option<f64>> = vec![None; grid.len()];
    let mut evaluate = |out: &mut FactorSearch, i: usize| -> f64 {
        if let Some(v) = values[i] {
            return v;
        }
        let c = record(out, attempt(grid[i]));
        let v = c.as_ref().map_or(f64::INFINITY, |x| x.0);
        keep(&mut out.best, c);
        values[i] = Some(v);
        v
    };
    if options.bracketing && !grid.is_empty() {
        // Walk the grid from its middle in the direction the bound decreases, and stop at the
        // first grid point no better than its predecessor: the whole grid's minimum when the
        // bound is unimodal in σ (it is, on every arm measured; docs/results.md).
        let mid = grid.len() / 2;
        let f_mid = evaluate(&mut out, mid);
        let up = mid + 1 < grid.len() && evaluate(&mut out, mid + 1) < f_mid;
        if f_mid.is_infinite() && !up {
            // Nothing feasible near the middle: every grid point.
            for i in 0..grid.len() {
                evaluate(&mut out, i);
            }
        } else {
            let (mut i, mut f) = if up { (mid + 1, evaluate(&mut out, mid + 1)) } else { (mid, f_mid) };
            loop {
                let next = if up { i + 1 } else { i.wrapping_sub(1) };
                if next >= grid.len() {
                    break;
                }
                let f_next = evaluate(&mut out, next);
                if f_next >= f {
                    break;
                }
                (i, f) = (next, f_next);
            }
        }
    } else {
        for i in 0..grid.len() {
            evaluate(&mut out, i);
        }
    }
    let Some(s_best) = out.best.as_ref().map(|x| x.1) else { return out };
    let idx = grid.iter().position(|s| *s == s_best).unwrap_or(0);
    let (mut lo, mut hi) = (grid[idx.saturating_sub(1)].ln(), grid[(idx + 1).min(grid.len() - 1)].ln());
    if options.golden_iterations == 0 {
        return out;
    }
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let value = |c: &Option<Candidate>| c.as_ref().map_or(f64::INFINITY, |x| x.0);
    let (mut a, mut b) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
    let mut fa = record(&mut out, attempt(a.exp()));
    let mut fb = record(&mut out, attempt(b.exp()));
    for iteration in 0..options.golden_iterations {
        let (va, vb) = (value(&fa), value(&fb));
        keep(&mut out.best, fa.clone());
        keep(&mut out.best, fb.clone());
        if iteration + 1 == options.golden_iterations {
            break;
        }
        if va < vb {
            hi = b;
            (b, fb) = (a, fa);
            a = hi - ratio * (hi - lo);
            fa = record(&mut out, attempt(a.exp()));
        } else {
            lo = a;
            (a, fa) = (b, fb);
            b = lo + ratio * (hi - lo);
            fb = record(&mut out, attempt(b.exp()));
        }
    }
    out
}

/// Find, verify and return the SDP certificate for `system` along the desired-state samples
/// `desired` (a priori for FF7 and the rigid baseline; FF8's are the run's) from `initial`.
/// The region factors are searched in parallel; the winner is the smallest verified bound, ties
/// broken by the factor's index, so the result does not depend on the number of threads.
pub fn certify<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &DesiredSamples,
    sampled: &SampledData,
    initial: &SdpInitial,
    options: &SdpOptions,
) -> Result<SdpCertificate, SdpError> {
    // Clarabel's cones are ~10×10: OpenBLAS's worker threads only contend with rayon's.
    static SINGLE_THREADED_BLAS: std::sync::Once = std::sync::Once::new();
    SINGLE_THREADED_BLAS.call_once(blas_src::single_threaded);
    let start = std::time::Instant::now();
    let setup = Setup::new(system, desired, sampled, initial, options)?;
    let mut profile = SdpProfile { setup_s: start.elapsed().as_secs_f64(), ..SdpProfile::default() };
    let n = setup.n;
    let scaling = Scaling::new(&setup.p, &setup.dynamics.mass.constant, &setup.w_bar);
    let factors: Vec<f64> = if setup.coupled.is_empty() { vec![f64::INFINITY] } else { options.region_factors.clone() };
    let search = |factor: f64| -> FactorResult {
        let region = setup.region(factor, options);
        let t = std::time::Instant::now();
        let (problem, parameters) = Problem::new(&setup, &region, options)?;
        let assembly_s = t.elapsed().as_secs_f64();
        let scaling = scaling.with_multipliers(&problem);
        let mut found = search_factor(&problem, &scaling, options);
        found.profile.assembly_s += assembly_s;
        Ok((factor, region, problem, parameters, found))
    };
    let searched = search_factors(&factors, options.bracketing, &search);
    let mut best: Option<Searched> = None;
    let mut last_failure = String::from("nothing tried");
    let mut solves = 0usize;
    for r in searched.into_iter().flatten() {
        let (factor, region, problem, parameters, found) = r?;
        solves += found.solves;
        profile.assembly_s += found.profile.assembly_s;
        profile.clarabel_s += found.profile.clarabel_s;
        profile.verify_s += found.profile.verify_s;
        profile.candidates += found.profile.candidates;
        profile.clarabel_iterations += found.profile.clarabel_iterations;
        profile.largest_working_set = profile.largest_working_set.max(found.profile.largest_working_set);
        if let Some(e) = found.last_failure {
            last_failure = e;
        }
        let Some(cand) = found.best else { continue };
        if best.as_ref().is_some_and(|b| b.4.0 <= cand.0) {
            continue;
        }
        best = Some((factor, region, problem, parameters, cand));
    }
    let (factor, region, problem, parameters, (bound, sigma, d, v)) =
        best.ok_or(SdpError::Infeasible { last: last_failure })?;
    let rows = |a: &DMatrix<f64>| (0..n).map(|r| (0..n).map(|c| a[(r, c)]).collect()).collect();
    Ok(SdpCertificate {
        coordinates: setup.coordinates.clone(),
        q: rows(&d.q),
        pi: rows(&d.pi),
        kinetic_weight: d.mu,
        lambda: d.lambda.iter().copied().collect(),
        multipliers: d.multipliers.clone(),
        disturbance_bound: setup.w_bar.iter().copied().collect(),
        desired_velocity_bound: setup.velocity_box.clone(),
        region_rad_per_s: region,
        sigma_per_s: sigma,
        initial_v: v.initial_v,
        ultimate_v: v.ultimate_v,
        region_level: v.region_level,
        kappa: v.kappa,
        hessian_min_eigenvalue: v.hessian_min,
        ultimate_link_error_bound_rad: bound,
        link_error_bound_rad: (2.0 * v.initial_v.max(v.ultimate_v) / v.kappa).sqrt(),
        ultimate_joint_error_bound_rad: v.joint_bounds(v.ultimate_v),
        joint_error_bound_rad: v.joint_bounds(v.initial_v.max(v.ultimate_v)),
        worst_vertex_eigenvalue: v.worst_eigenvalue,
        vertices: problem.vertices.len(),
        method: format!(
            "matrix-weighted V (8.19 with Q, Π), dissipation LMI V̇ ≤ −σV + Σλ_i w_i² at {} vertices of a {}-parameter box \
             ({}), region Σ(Δθ̇_j/γ_j)² ≤ 1 with γ = {factor}×sup|θ̇_dj|, Clarabel SDP per σ (log grid + golden section, \
             {solves} solves), candidate re-verified by exact eigenvalues at every vertex",
            problem.vertices.len(),
            parameters.len(),
            match &setup.cover {
                Some(c) => format!(
                    "per box of a cover of the path: {} configuration boxes, half-widths ≤ {:.3e} rad including the link \
                     tube |Δθ_l| ≤ {:.3e} rad; M, C, ∇r̄ exact at each centre, their derived Lipschitz remainders \
                     norm-bounded with multipliers τ",
                    c.boxes.len(),
                    c.largest_half_width_rad,
                    c.tube_rad.iter().copied().fold(0.0, f64::max)
                ),
                None => format!("features {}", setup.labels.join(", ")),
            },
        ),
        parameters,
        feedforward: system.kind,
        knowledge: Knowledge::of(system.kind),
        assumptions: assumptions(system, desired.proven(), sampled, options, &setup.springs, setup.cover.is_some()),
        springs: setup.springs.clone(),
        sampled_disturbance_bound: setup.sampled_bound.iter().copied().collect(),
        motor_error_hypotheses: setup.hypotheses.clone(),
        motor_error_basis: MotorErrorBasis::Checked { reason: "stated, not derived (certify alone)".into() },
        time_suprema_proven: desired.proven(),
        torque_bound_nm: Vec::new(),
        saturation_proven_absent: false,
        sampled_data: sampled.clone(),
        solve_time_s: start.elapsed().as_secs_f64(),
        sdp_solves: solves,
        profile,
    })
}

/// One region factor's search result.
type FactorResult = Result<(f64, Vec<f64>, Problem, Vec<String>, FactorSearch), SdpError>;

/// The best verified bound of a factor's result (`∞`: none, or an error).
fn bound_of(r: &FactorResult) -> f64 {
    r.as_ref().ok().and_then(|x| x.4.best.as_ref()).map_or(f64::INFINITY, |c| c.0)
}

/// Search the region factors, each with `search`; the results in the order of `factors` (`None`:
/// not searched). With `bracketing`, the two middle factors first (in parallel), then outwards
/// in the direction of the better one while the bound improves; if neither middle factor gives a
/// certificate, every other factor (in parallel). Without, every factor in parallel.
fn search_factors(
    factors: &[f64],
    bracketing: bool,
    search: &(dyn Fn(f64) -> FactorResult + Sync),
) -> Vec<Option<FactorResult>> {
    let all = |indices: Vec<usize>, out: &mut Vec<Option<FactorResult>>| {
        let found: Vec<(usize, FactorResult)> = indices.into_par_iter().map(|i| (i, search(factors[i]))).collect();
        for (i, r) in found {
            out[i] = Some(r);
        }
    };
    let mut out: Vec<Option<FactorResult>> = (0..factors.len()).map(|_| None).collect();
    if !bracketing || factors.len() <= 2 {
        all((0..factors.len()).collect(), &mut out);
        return out;
    }
    let (a, b) = (factors.len() / 2 - 1, factors.len() / 2);
    all(vec![a, b], &mut out);
    let value = |out: &[Option<FactorResult>], i: usize| out[i].as_ref().map_or(f64::INFINITY, bound_of);
    let (va, vb) = (value(&out, a), value(&out, b));
    if va.is_infinite() && vb.is_infinite() {
        all((0..factors.len()).filter(|i| *i != a && *i != b).collect(), &mut out);
        return out;
    }
    // Ties go to the earlier factor, as in the final choice.
    let (mut i, mut best, down) = if va <= vb { (a, va, true) } else { (b, vb, false) };
    loop {
        let next = if down { i.checked_sub(1) } else { Some(i + 1).filter(|n| *n < factors.len()) };
        let Some(next) = next else { break };
        out[next] = Some(search(factors[next]));
        let v = value(&out, next);
        if v >= best {
            break;
        }
        (i, best) = (next, v);
    }
    out
}

/// What an SDP certificate assumes (listed in it).
fn assumptions<const M: usize>(
    system: &ErrorSystem<'_, M>,
    proven: bool,
    sampled: &SampledData,
    options: &SdpOptions,
    springs: &[SpringSector],
    cover: bool,
) -> Vec<String> {
    let knowledge = Knowledge::of(system.kind);
    let spring_assumption = if springs.is_empty() {
        "springs linear at every deflection (decided from the law) with the controller's R their linear part \
         (r̄ = gravity)"
            .to_string()
    } else {
        let each: Vec<String> = springs
            .iter()
            .map(|s| {
                let (lo, hi) = s.stiffness_range_nm_per_rad;
                format!(
                    "joint {}: |δ|, |δ_d| ≤ {:.4e} rad (sup|δ_d| = {:.4e}), k₁' ∈ [{lo:.4e}, {hi:.4e}] N·m/rad",
                    s.joint + 1,
                    s.range_rad,
                    s.desired_deflection_rad
                )
            })
            .collect();
        format!(
            "the controller's R the springs' linear part; nonlinear springs within a stated deflection range (motor \
             side, checked at every row; derived from the certified set when the fixed point closes), their remainder \
             in the sector of its exact slope range there ({})",
            each.join("; ")
        )
    };
    vec![
        format!(
            "{} (the controller's sample_period_s is the run's, {}); the hold, delay, quantization and rounding enter \
             w̄'s motor rows as a derived bound that assumes |Δθ_m| ≤ E, |Δθ̇_m| ≤ Γ, |Δθ̈_m| ≤ A (stated; checked at \
             every integrator substep of the run)",
            sampled.describe(),
            crate::report::rate_label(system.sample_period_s)
        ),
        "exact plant parameters (the controller's model is the plant's, checked field by field), static K_v, no \
         torque saturation"
            .into(),
        spring_assumption,
        if cover {
            "configurations within the link tube around the desired path (a hypothesis like E, Γ, A); M, the \
             Christoffel slices and ∇r̄ the chain's exact trigonometric polynomials, their remainders over each box of \
             the cover bounded by derived Lipschitz constants"
                .into()
        } else {
            "M, the Christoffel slices and ∇r̄ affine in the stated trigonometric features (fit checked at random \
             configurations); features treated as independent in [−1, 1]"
                .into()
        },
        if proven {
            format!(
                "desired-state suprema (θ̇_d box, w̄) over all time, proven: the samples plus a Lipschitz margin from \
                 the trajectory's derived derivative bounds ({}; then widened by a further {:.0} % safety factor)",
                knowledge.label(),
                100.0 * options.disturbance_margin
            )
        } else {
            format!(
                "desired-state suprema (θ̇_d box, w̄) over the time samples only, widened by {:.0} % ({}{})",
                100.0 * options.disturbance_margin,
                knowledge.label(),
                if knowledge == Knowledge::APosteriori { ": FF8's are the run's own ticks" } else { "" }
            )
        },
        format!(
            "envelope crossings up to {:.0e} of the certificate's level counted as round-off",
            crate::envelope::ENVELOPE_RELATIVE_TOLERANCE
        ),
    ]
}
