//! The exact check that makes a solver's candidate a certificate, independent of the solver:
//! every vertex LMI re-assembled from the candidate's `Q`, `Π`, `μ`, `λ` at the nominal `σ` must
//! have a negative largest eigenvalue beyond rounding (after a Jacobi congruence scaling); `κ` and
//! the region level are recomputed (Cholesky, eigenvalues) and `max(V(0), V_∞) ≤ ℓ` is checked
//! with those values. [`reverify`] repeats it from a certificate's numbers alone.

use super::certificate::{MotorErrorBasis, SdpCertificate, SdpInitial};
use super::error::SdpError;
use super::lmi::{Decision, Problem};
use super::options::SdpOptions;
use super::sampled_terms::MotorErrorBounds;
use super::setup::Setup;
use crate::error_system::{DesiredSamples, ErrorSystem};
use crate::sampled::SampledData;
use nalgebra::DMatrix;

/// `λ_max(D A D)` with `D = diag(1/sqrt|A_ii|)` (a congruence: same inertia as `A`), and the
/// rounding tolerance of that eigenvalue.
pub(super) fn scaled_max_eigenvalue(a: &DMatrix<f64>) -> (f64, f64) {
    let n = a.nrows();
    let d: Vec<f64> = (0..n).map(|i| 1.0 / a[(i, i)].abs().max(f64::MIN_POSITIVE).sqrt()).collect();
    let s = DMatrix::from_fn(n, n, |r, c| a[(r, c)] * d[r] * d[c]);
    let s = (&s + s.transpose()) * 0.5;
    let eig = s.clone().symmetric_eigen();
    let max = eig.eigenvalues.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (max, 64.0 * f64::EPSILON * s.norm() * n as f64)
}

/// Largest `k` with `H − k·GᵀG ⪰ 0`: `1/λ_max(G H⁻¹ Gᵀ)` (needs `H ≻ 0`).
pub(super) fn max_multiple(h: &DMatrix<f64>, g: &DMatrix<f64>) -> Option<f64> {
    let ch = h.clone().cholesky()?;
    let x = ch.solve(&g.transpose());
    let s = g * x;
    let s = (&s + s.transpose()) * 0.5;
    let top = s.symmetric_eigen().eigenvalues.iter().copied().fold(0.0, f64::max);
    Some(if top > 0.0 { 1.0 / top } else { f64::INFINITY })
}

/// `diag(G H⁻¹ Gᵀ)` (needs `H ≻ 0`): on `½zᵀHz ≤ ℓ`, `|g_iᵀz| ≤ sqrt(2ℓ (GH⁻¹Gᵀ)_ii)`
/// (Cauchy–Schwarz in the `H` inner product; equality at `z ∝ H⁻¹g_i`).
pub(super) fn row_gains(h: &DMatrix<f64>, g: &DMatrix<f64>) -> Option<Vec<f64>> {
    let x = h.clone().cholesky()?.solve(&g.transpose());
    Some((0..g.nrows()).map(|i| g.row(i).transpose().dot(&x.column(i))).collect())
}

/// The motor-error bounds `(E', Γ', A')` derived from the certified set `{V ≤ level}` of
/// candidate `d` (motor side, per joint; `scale` the working coordinates' `T`, motor row `1/N`),
/// and the link-error tube it implies (the per-joint bounds): the derivation is in `derived.rs`.
/// `None` when some `H(θ)` is not positive definite. The level is the verified
/// `ℓ* = max(V(0), V_∞)` of `verified`.
///
/// - `|Δθ_l,i|`: the verified per-joint bound at `ℓ*` ([`Verified::joint_bounds`]).
/// - a nonlinear spring's `|δ_j|`: `sup|δ_d,j| + sqrt(2ℓ* max bᵀH⁻¹b)`, `b` picking
///   `Δδ_j = Δθ_m,j − N_jΔθ_l,j` (`springs.rs`), the same vertex maximum.
/// - `|Δθ_m,i|`, `|Δθ̇_m,i|`: [`row_gains`] on the motor rows of `z`, maximized over the `M`
///   vertices (`H ↦ cᵀH⁻¹c` convex, `H` affine in the mass parameters).
/// - `|Δθ̈_m,i|`: the error system gives `MΔθ̈ = w − K(p)z` with
///   `K = [P + s_gḠ, C(θ,θ̇) + C(θ,θ̇_d) + D_v]`, affine in the box parameters like `H`. On
///   `½zᵀHz ≤ ℓ`, `‖Kz‖² ≤ 2ℓ λ_max(KH⁻¹Kᵀ)`, and `(K, H) ↦ KH⁻¹Kᵀ` is jointly matrix convex,
///   so `λ_max` of it is convex in the parameters: its maximum over the box is at a vertex.
///   `‖w‖ ≤ ‖w̄‖` (componentwise bound), and `‖M⁻¹‖ = 1/λ_min(M)` with `λ_min` concave and `M`
///   affine: its minimum over the box is at a mass vertex. So
///   `|Δθ̈_i| ≤ (‖w̄‖ + sqrt(2ℓ max_p λ_max(KH⁻¹Kᵀ))) / min_p λ_min(M)`, every constant derived;
///   where `M` has no parameter, the per-row bound of [`per_row_acceleration`] if smaller.
pub(super) fn derived_motor_bounds(
    problem: &Problem,
    d: &Decision,
    verified: &Verified,
    scale: &[f64],
) -> Option<MotorErrorBounds> {
    let level = verified.initial_v.max(verified.ultimate_v);
    let n = problem.n;
    let m = n / 2;
    let rows = |offset: usize| DMatrix::from_fn(m, 2 * n, |r, c| if c == offset + m + r { 1.0 } else { 0.0 });
    let (angle_rows, velocity_rows) = (rows(0), rows(n));
    let mut angle = vec![0.0_f64; m];
    let mut velocity = vec![0.0_f64; m];
    let mut mass_min = f64::INFINITY;
    // δ_j = θ_m,j − N_jθ_l,j = N_j(θ'_m,j − θ_l,j) in working coordinates.
    let deflection_rows = DMatrix::from_fn(problem.springs.len(), 2 * n, |r, c| {
        let j = problem.springs[r].joint;
        let gear = 1.0 / scale[m + j];
        if c == m + j {
            gear
        } else if c == j {
            -gear
        } else {
            0.0
        }
    });
    let mut deflection = vec![0.0_f64; problem.springs.len()];
    for (mass, margin) in &problem.mass_vertices {
        let h = problem.lower_hessian(d, mass, *margin);
        for (worst, g) in deflection.iter_mut().zip(row_gains(&h, &deflection_rows)?) {
            *worst = worst.max(g);
        }
        for (worst, g) in angle.iter_mut().zip(row_gains(&h, &angle_rows)?) {
            *worst = worst.max(g);
        }
        for (worst, g) in velocity.iter_mut().zip(row_gains(&h, &velocity_rows)?) {
            *worst = worst.max(g);
        }
        // Weyl: λ_min(M(θ)) ≥ λ_min(M(c_k)) − ε_M in a cover box.
        let e = mass.clone().symmetric_eigen().eigenvalues.iter().copied().fold(f64::INFINITY, f64::min) - margin;
        mass_min = mass_min.min(e);
    }
    if mass_min <= 0.0 {
        return None;
    }
    // sup ‖Kz‖ / sqrt(2ℓ) per vertex; in a cover box K(θ) = K(c_k) + [s_gE_G, E_e + 2E_d] on the
    // link rows (and the springs' κ̄ deviation on every angle row), so add s_gε_G sup‖S_lΔθ‖ +
    // s_gε_κ sup‖Δθ‖ + (ε_e + 2ε_d) sup‖S_lΔθ̇‖ (each from H's lower bound).
    let link_rows = |offset: usize| DMatrix::from_fn(m, 2 * n, |r, c| if c == offset + r { 1.0 } else { 0.0 });
    let (link_angles, link_velocities) = (link_rows(0), link_rows(n));
    let mut stiffness_gain = 0.0_f64;
    for v in &problem.vertices {
        let k = problem.error_gain(v);
        let h = problem.lower_hessian(d, &v.mass, v.margins.mass);
        let mut gain = (1.0 / max_multiple(&h, &k)?).sqrt();
        let mg = &v.margins;
        if !mg.is_zero() {
            let angles = DMatrix::from_fn(n, 2 * n, |r, c| if c == r { 1.0 } else { 0.0 });
            gain += problem.gradient_weight * mg.gradient / max_multiple(&h, &link_angles)?.sqrt()
                + problem.gradient_weight * mg.spring / max_multiple(&h, &angles)?.sqrt()
                + (mg.error_coriolis + 2.0 * mg.desired_coriolis) / max_multiple(&h, &link_velocities)?.sqrt();
        }
        stiffness_gain = stiffness_gain.max(gain * gain);
    }
    let acceleration = (problem.disturbance.norm() + (2.0 * level * stiffness_gain).sqrt()) / mass_min;
    let per_row = per_row_acceleration(problem, d, level);
    let motor = |g: f64, i: usize| (2.0 * level * g).sqrt() / scale[m + i];
    Some(MotorErrorBounds {
        angle_rad: (0..m).map(|i| motor(angle[i], i)).collect(),
        velocity_rad_per_s: (0..m).map(|i| motor(velocity[i], i)).collect(),
        acceleration_rad_per_s2: (0..m)
            .map(|i| per_row.as_ref().map_or(acceleration, |r| r[i].min(acceleration)) / scale[m + i])
            .collect(),
        link_angle_rad: Some(verified.joint_bounds(level).iter().zip(scale).map(|(b, s)| b / s).collect()),
        deflection_rad: (!problem.springs.is_empty()).then(|| {
            (0..m)
                .map(|j| {
                    problem
                        .springs
                        .iter()
                        .zip(&deflection)
                        .find(|(s, _)| s.joint == j)
                        .map_or(f64::INFINITY, |(s, g)| s.desired_deflection_rad + (2.0 * level * g).sqrt())
                })
                .collect()
        }),
    })
}

/// Per motor row `i`, the bound on `|Δθ̈_m,i|` (working coordinates) when `M` is the same at every
/// vertex (no mass parameter: spong1), `None` otherwise: with `g = M⁻¹e_{m+i}`,
/// `|gᵀ(w − Kz)| ≤ Σ_j |g_j| w̄_j + sqrt(2ℓ max_p gᵀK(p)H⁻¹K(p)ᵀg)` (Cauchy–Schwarz on the set;
/// `H` constant, so the quadratic form is convex in the box parameters and its maximum is at a
/// vertex). Both it and the row-blind bound (which charges `‖w̄‖` to every row through
/// `1/λ_min(M)`) hold; [`derived_motor_bounds`] takes the smaller.
fn per_row_acceleration(problem: &Problem, d: &Decision, level: f64) -> Option<Vec<f64>> {
    let [(mass, 0.0)] = problem.mass_vertices.as_slice() else { return None };
    let (n, m) = (problem.n, problem.n / 2);
    let inverse = mass.clone().try_inverse()?;
    let h = problem.lower_hessian(d, mass, 0.0);
    let gains: Vec<DMatrix<f64>> = problem.vertices.iter().map(|v| problem.error_gain(v)).collect();
    (0..m)
        .map(|i| {
            let g = inverse.row(m + i).transpose();
            let forced: f64 = (0..n).map(|j| g[j].abs() * problem.disturbance[j]).sum();
            let mut gain = 0.0_f64;
            for k in &gains {
                let row = DMatrix::from_fn(1, 2 * n, |_, c| k.column(c).dot(&g));
                gain = gain.max(row_gains(&h, &row)?[0]);
            }
            Some(forced + (2.0 * level * gain).sqrt())
        })
        .collect()
}

/// Verified numbers of a candidate.
#[derive(Clone, Debug)]
pub(super) struct Verified {
    /// Largest scaled vertex eigenvalue (negative).
    pub(super) worst_eigenvalue: f64,
    /// `κ` with `H(θ) ⪰ κLᵀL` at every `M` vertex.
    pub(super) kappa: f64,
    /// Per joint `i`, `max_θ (L H(θ)⁻¹ Lᵀ)_ii` over the `M` vertices, rad² per unit of `V`/2:
    /// `|Δθ_l,i| ≤ sqrt(2V · link_gain_i)`. `H` is affine in the mass parameters and positive
    /// definite at their vertices, and `H ↦ cᵀH⁻¹c` is convex on positive definite matrices, so
    /// the maximum over the whole box is attained at a vertex.
    pub(super) link_gain: Vec<f64>,
    /// Largest level whose sublevel set lies in the region.
    pub(super) region_level: f64,
    /// Smallest eigenvalue of `H(θ)` over the `M` vertices.
    pub(super) hessian_min: f64,
    /// `V(0)`.
    pub(super) initial_v: f64,
    /// `V_∞`.
    pub(super) ultimate_v: f64,
}

/// Check candidate `d` of `problem` at `σ = sigma` exactly (module docs).
pub(super) fn verify(problem: &Problem, d: &Decision, sigma: f64) -> Result<Verified, String> {
    if d.multipliers.len() != problem.multipliers || d.multipliers.iter().any(|t| !(*t > 0.0 && t.is_finite())) {
        return Err(format!("multipliers τ {:?}: need {} positive", d.multipliers, problem.multipliers));
    }
    let mut worst = f64::NEG_INFINITY;
    for (i, v) in problem.vertices.iter().enumerate() {
        let l = problem.dissipation(d, v, sigma, 1.0);
        let (top, tol) = scaled_max_eigenvalue(&l);
        worst = worst.max(top);
        if top > -tol {
            return Err(format!("vertex {i}: λ_max = {top:.3e} (scaled) is not below −{tol:.1e}"));
        }
    }
    let mut kappa = f64::INFINITY;
    let mut region_level = f64::INFINITY;
    let mut hessian_min = f64::INFINITY;
    let mut link_gain = vec![0.0_f64; problem.link.nrows()];
    for (m, margin) in &problem.mass_vertices {
        let h = problem.lower_hessian(d, m, *margin);
        let e = h.clone().symmetric_eigen().eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
        hessian_min = hessian_min.min(e);
        kappa = kappa.min(max_multiple(&h, &problem.link).ok_or("H(θ) is not positive definite")?);
        let gains = row_gains(&h, &problem.link).ok_or("H(θ) is not positive definite")?;
        for (worst, g) in link_gain.iter_mut().zip(gains) {
            *worst = worst.max(g);
        }
        if let Some(f) = &problem.region {
            // V ≤ ℓ ⇒ ‖Fz‖² ≤ 2ℓ λ_max(F H⁻¹ Fᵀ) ≤ 1.
            region_level = region_level.min(0.5 * max_multiple(&h, f).ok_or("H(θ) is not positive definite")?);
        }
    }
    let initial_v = problem.initial_v(d);
    let ultimate_v = problem.ultimate_v(d, sigma);
    if d.lambda.iter().any(|l| *l < 0.0) {
        return Err("negative multiplier".into());
    }
    let top = initial_v.max(ultimate_v);
    if top > region_level * (1.0 - 1e-9) {
        return Err(format!("max(V(0), V_∞) = {top:.4e} exceeds the region level {region_level:.4e}"));
    }
    Ok(Verified { worst_eigenvalue: worst, kappa, link_gain, region_level, hessian_min, initial_v, ultimate_v })
}

impl Verified {
    /// Per-joint bound on `|Δθ_l,i|` where `V ≤ level`, rad.
    pub(super) fn joint_bounds(&self, level: f64) -> Vec<f64> {
        self.link_gain.iter().map(|g| (2.0 * level * g).sqrt()).collect()
    }
}

/// Re-verify `certificate` from scratch: rebuild the vertex LMIs for its region from `system`,
/// `desired` and `initial`, and check its `Q`, `Π`, `μ`, `λ` at its `σ` by exact eigenvalues,
/// recomputing `κ`, the region level and `V_∞`; errors unless every check passes and the
/// recomputed ultimate bounds (Euclidean and per joint) are no larger than the certificate's.
pub fn reverify<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &DesiredSamples,
    sampled: &SampledData,
    initial: &SdpInitial,
    certificate: &SdpCertificate,
    options: &SdpOptions,
) -> Result<(), SdpError> {
    // The certificate's own hypotheses give its w̄ (whatever rule or fixed point chose them).
    let stated = certificate.motor_error_hypotheses.bounds();
    let options = &SdpOptions { motor_error_hypotheses: Some(stated.clone()), ..options.clone() };
    let setup = Setup::new(system, desired, sampled, initial, options)?;
    let (problem, _) = Problem::new(&setup, &certificate.region_rad_per_s, options)?;
    let d = Decision::of(certificate);
    let v = verify(&problem, &d, certificate.sigma_per_s).map_err(SdpError::Verification)?;
    let bound = (2.0 * v.ultimate_v / v.kappa).sqrt();
    if bound > certificate.ultimate_link_error_bound_rad * (1.0 + 1e-9) {
        return Err(SdpError::Verification(format!(
            "recomputed ultimate bound {bound:.6e} rad exceeds the stated {:.6e} rad",
            certificate.ultimate_link_error_bound_rad
        )));
    }
    if let MotorErrorBasis::Derived { .. } = certificate.motor_error_basis {
        // A priori only if every stated hypothesis lies above what the certified set implies.
        let derived = derived_motor_bounds(&problem, &d, &v, &setup.coordinates.scale)
            .ok_or_else(|| SdpError::Verification("H(θ) is not positive definite".into()))?;
        if !derived.strictly_below(&stated) {
            return Err(SdpError::Verification(format!(
                "stated motor-error hypotheses {stated:?} are not all above the derived bounds {derived:?}"
            )));
        }
    }
    let stated = [
        ("ultimate", &certificate.ultimate_joint_error_bound_rad, v.ultimate_v),
        ("all-time", &certificate.joint_error_bound_rad, v.initial_v.max(v.ultimate_v)),
    ];
    for (what, stated, level) in stated {
        let recomputed = v.joint_bounds(level);
        if stated.len() != recomputed.len() {
            return Err(SdpError::Verification(format!(
                "{what} per-joint bounds: {} stated for {} joints",
                stated.len(),
                recomputed.len()
            )));
        }
        for (i, (b, s)) in recomputed.iter().zip(stated.iter()).enumerate() {
            if b.is_nan() || s.is_nan() || *b > s * (1.0 + 1e-9) {
                return Err(SdpError::Verification(format!(
                    "recomputed {what} bound of joint {} {b:.6e} rad exceeds the stated {s:.6e} rad",
                    i + 1
                )));
            }
        }
    }
    Ok(())
}
