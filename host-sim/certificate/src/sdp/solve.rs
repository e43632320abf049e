//! The SDP of one `σ` posed for Clarabel: the decision in scaled units ([`Scaling`]), every
//! constraint as a PSD or nonnegative cone in `svec` form, the objective `V_∞`. The result is a
//! candidate only: [`super::verify`] decides.

use super::certificate::SdpProfile;
use super::lmi::{Decision, Problem, tau};
use super::verify::max_multiple;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, PSDTriangleConeT, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

/// Reference magnitudes that make the SDP's numbers `O(1)`: the quasi-static deflection
/// `x_ref = |P⁻¹| w̄`, `v_ref = ω x_ref` with `ω_i = sqrt(P_ii/M_ii)`, and `V_ref = ½Σ P_ii x_ref,i²`.
/// Only the conditioning depends on them: variables are scaled affinely and every cone constraint
/// by a positive diagonal congruence and a positive scalar, which leave each constraint equivalent.
#[derive(Clone, Debug)]
pub(super) struct Scaling {
    x: DVector<f64>,
    v: DVector<f64>,
    w: DVector<f64>,
    energy: f64,
    rate: f64,
    /// Typical sizes of a spatial cover's multipliers `τ` (the solver's unit of each).
    multipliers: Vec<f64>,
    /// Scale of the Schur rows of each multiplier.
    rows: Vec<f64>,
}

impl Scaling {
    /// For `P = p`, `M = mass` (the constant part of the affine `M(θ)`) and `w̄ = w_bar`.
    pub(super) fn new(p: &DMatrix<f64>, mass: &DMatrix<f64>, w_bar: &DVector<f64>) -> Self {
        let n = p.nrows();
        let p_inv = p.clone().try_inverse().unwrap_or_else(|| DMatrix::identity(n, n));
        let x = DVector::from_fn(n, |i, _| (0..n).map(|j| p_inv[(i, j)].abs() * w_bar[j]).sum::<f64>().max(1e-12));
        let omega = DVector::from_fn(n, |i, _| (p[(i, i)] / mass[(i, i)]).sqrt());
        let v = x.component_mul(&omega);
        let energy = 0.5 * (0..n).map(|i| p[(i, i)] * x[i] * x[i]).sum::<f64>();
        let w = DVector::from_fn(n, |i, _| w_bar[i].max(1e-12));
        let rate = omega.iter().copied().fold(0.0, f64::max);
        Self { x, v, w, energy, rate, multipliers: Vec::new(), rows: Vec::new() }
    }

    /// The same units with the multipliers `τ` of `problem`'s cover: each `τ_t ε_t²‖B_t z‖²` is of
    /// the order of the LMI's other entries (`V_ref ω` in the dissipation LMI, `V_ref` in `H`'s) at
    /// the largest `ε_t` and the reference `z`, and its Schur rows are scaled by `ε_t‖B_t z_ref‖`.
    pub(super) fn with_multipliers(&self, problem: &Problem) -> Self {
        let m = self.v.len() / 2;
        let link_v = self.v.rows(0, m).amax().max(1e-12);
        let link_x = self.x.rows(0, m).amax().max(1e-12);
        let largest = |f: &dyn Fn(&super::lmi::Margins) -> f64| {
            problem.vertices.iter().map(|v| f(&v.margins)).fold(0.0, f64::max).max(1e-12)
        };
        let mut rows = vec![1.0; problem.multipliers];
        for (t, row) in rows.iter_mut().enumerate() {
            *row = match t {
                tau::MASS | tau::HESSIAN => largest(&|g| g.mass) * link_v,
                tau::CORIOLIS => largest(&|g| g.error_coriolis + g.desired_coriolis) * link_v,
                tau::DESIRED_CORIOLIS => largest(&|g| g.desired_coriolis) * link_v,
                tau::GRADIENT => largest(&|g| g.gradient) * link_x,
                j => {
                    let (f, h, _) = &problem.spring_rows[j - tau::SPRINGS];
                    h * f.iter().zip(self.x.iter()).map(|(f, x)| (f * x).abs()).sum::<f64>().max(1e-12)
                }
            };
        }
        let multipliers = rows
            .iter()
            .enumerate()
            .map(|(t, e)| if t == tau::HESSIAN { self.energy / (e * e) } else { self.energy * self.rate / (e * e) })
            .collect();
        Self { multipliers, rows, ..self.clone() }
    }

    /// The decision of the solver's variables `y` (scaled units).
    fn decision(&self, y: &[f64]) -> Decision {
        let n = self.x.len();
        let sc = self;
        let mut q = DMatrix::zeros(n, n);
        let mut k = 0;
        for c in 0..n {
            for r in 0..=c {
                let v = y[k] * sc.energy / (sc.x[r] * sc.x[c]);
                q[(r, c)] = v;
                q[(c, r)] = v;
                k += 1;
            }
        }
        // ΔθᵀΠᵀMΔθ̇ ~ V_ref: Π_rc ~ V_ref/(x_c (M v)_r) ~ rate.
        let pi = DMatrix::from_fn(n, n, |r, c| y[k + r * n + c] * sc.rate);
        k += n * n;
        let mu = y[k];
        k += 1;
        let lambda = DVector::from_fn(n, |i, _| y[k + i] * sc.energy * sc.rate / (sc.w[i] * sc.w[i]));
        let multipliers = y[k + n + 1..].iter().zip(&sc.multipliers).map(|(y, t)| y * t).collect();
        Decision { q, pi, mu, lambda, level: y[k + n] * sc.energy, multipliers }
    }
}

/// Number of scalar variables: `Q` (upper triangle), `Π`, `μ`, `λ`, `ℓ`, and a spatial cover's
/// `multipliers` `τ`.
fn variables(n: usize, multipliers: usize) -> usize {
    n * (n + 1) / 2 + n * n + 1 + n + 1 + multipliers
}

/// `svec` of a symmetric matrix, Clarabel's `PSDTriangleConeT` order (upper triangle by columns,
/// off-diagonal entries times √2).
fn svec(a: &DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut out = Vec::with_capacity(n * (n + 1) / 2);
    for c in 0..n {
        for r in 0..=c {
            out.push(if r == c { a[(r, c)] } else { std::f64::consts::SQRT_2 * 0.5 * (a[(r, c)] + a[(c, r)]) });
        }
    }
    out
}

/// An affine matrix function of the decision.
type MatrixOf<'a> = Box<dyn Fn(&Decision) -> DMatrix<f64> + 'a>;

/// A constraint `F(y) ⪰ 0` (PSD) or `f(y) ≥ 0` (scalars) with `F` affine in `y`.
enum Constraint<'a> {
    /// `F(y) ⪰ 0`, posed as `s·D F(y) D ⪰ 0` with `D = diag(d)` (equivalent).
    Psd(MatrixOf<'a>, DVector<f64>, f64),
    Scalar(Box<dyn Fn(&Decision) -> f64 + 'a>),
}

/// Solve the SDP at `σ` in the units of `scaling`; returns the candidate (unverified).
/// Only the vertex LMIs of `active` (indices into `problem.vertices`) are posed: a relaxation,
/// whose candidate [`super::verify`] checks at every vertex. Time spent is added to `profile`.
pub(super) fn solve(
    problem: &Problem,
    active: &[usize],
    scaling: &Scaling,
    sigma: f64,
    (margin, tolerance): (f64, f64),
    profile: &mut SdpProfile,
) -> Result<Decision, String> {
    let start = std::time::Instant::now();
    let nv = variables(problem.n, problem.multipliers);
    let mut constraints: Vec<Constraint<'_>> = Vec::new();
    let sc = scaling;
    let zv: Vec<f64> = sc.x.iter().chain(sc.v.iter()).copied().collect();
    let zw: Vec<f64> = zv.iter().chain(sc.w.iter()).copied().collect();
    let (zv, zw) = (DVector::from_vec(zv), DVector::from_vec(zw));
    let rate_energy = 1.0 / (sc.energy * sc.rate);
    let zero = sc.decision(&vec![0.0; nv]);
    for v in active.iter().map(|&i| &problem.vertices[i]) {
        // −L ⪰ 0 at σ(1+δ) and (1−δ)Λ.
        let mut rows: Vec<f64> = zw.iter().copied().collect();
        if !v.margins.is_zero() {
            for (a, _, _, t) in problem.uncertainties(&zero, v, sigma) {
                rows.extend(std::iter::repeat_n(sc.rows[t], a.nrows()));
            }
        }
        let rows = DVector::from_vec(rows);
        constraints.push(Constraint::Psd(
            Box::new(move |d| -problem.dissipation(d, v, sigma * (1.0 + margin), 1.0 - margin)),
            rows,
            rate_energy,
        ));
    }
    // Normalization H ⪰ κ₀LᵀL with κ₀ the κ of ½ΔθᵀPΔθ (only fixes the scale of V).
    let kappa0 = max_multiple(&problem.p, &problem.link.columns(0, problem.n).clone_owned()).unwrap_or(1.0);
    let link_form = problem.link.transpose() * &problem.link * kappa0;
    for t in 0..problem.multipliers {
        // τ > 0 (its scale, `Scaling::multipliers`, is positive).
        constraints.push(Constraint::Scalar(Box::new(move |d| d.multipliers[t] / sc.multipliers[t])));
    }
    // H(θ) ⪰ X at every configuration: H(c) − X − τ_Hε²BᵀB − AᵀA/(4τ_H) ⪰ 0, posed by its Schur
    // complement [[H(c) − X − τ_Hε²BᵀB, ½Aᵀ], [½A, τ_HI]] ⪰ 0 (lmi.rs, Margins).
    let robust = move |d: &Decision, m: &DMatrix<f64>, margin: f64, x: &DMatrix<f64>| -> DMatrix<f64> {
        let h = problem.lower_hessian_at_centre(d, m) - x;
        if margin == 0.0 {
            return h;
        }
        let (a, b) = problem.hessian_uncertainty(d);
        let t = d.multipliers[tau::HESSIAN];
        let (k, size) = (a.nrows(), h.nrows());
        let mut out = DMatrix::zeros(size + k, size + k);
        out.view_mut((0, 0), (size, size)).copy_from(&(h - b.transpose() * &b * (t * margin * margin)));
        out.view_mut((size, 0), (k, size)).copy_from(&(&a * 0.5));
        out.view_mut((0, size), (size, k)).copy_from(&(a.transpose() * 0.5));
        for i in 0..k {
            out[(size + i, size + i)] = t;
        }
        out
    };
    let hessian_rows = |margin: f64| -> DVector<f64> {
        let extra = if margin > 0.0 { problem.n / 2 } else { 0 };
        let row = sc.rows.get(tau::HESSIAN).copied().unwrap_or(1.0);
        DVector::from_iterator(zv.len() + extra, zv.iter().copied().chain((0..extra).map(|_| row)))
    };
    for (m, margin) in &problem.mass_vertices {
        let lf = link_form.clone();
        let margin = *margin;
        constraints.push(Constraint::Psd(
            Box::new(move |d| robust(d, m, margin, &lf)),
            hessian_rows(margin),
            1.0 / sc.energy,
        ));
        if let Some(f) = &problem.region {
            let ff = f.transpose() * f * 2.0;
            constraints.push(Constraint::Psd(
                Box::new(move |d| robust(d, m, margin, &(&ff * d.level))),
                hessian_rows(margin),
                1.0 / sc.energy,
            ));
        }
    }
    if problem.region.is_some() {
        constraints.push(Constraint::Scalar(Box::new(|d| (d.level - problem.initial_v(d)) / sc.energy)));
        constraints.push(Constraint::Scalar(Box::new(move |d| (d.level - problem.ultimate_v(d, sigma)) / sc.energy)));
    } else {
        constraints.push(Constraint::Scalar(Box::new(|d| d.level)));
        constraints.push(Constraint::Scalar(Box::new(|d| -d.level)));
    }
    let unit = |k: usize| {
        let mut y = vec![0.0; nv];
        y[k] = 1.0;
        sc.decision(&y)
    };
    let units: Vec<Decision> = (0..nv).map(unit).collect();
    // A y + s = b, s in the cone: F(y) = F(0) + Σ y_k (F(e_k) − F(0)), b = F(0), A_k = −(F(e_k) − F(0)).
    let mut b = Vec::new();
    let mut columns: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nv];
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    let mut scalar_rows = Vec::new();
    let mut push_rows = |f0: Vec<f64>, fk: Vec<Vec<f64>>, b: &mut Vec<f64>| {
        let base = b.len();
        for (k, col) in fk.iter().enumerate() {
            for (r, v) in col.iter().enumerate() {
                let a = -(v - f0[r]);
                if a != 0.0 {
                    columns[k].push((base + r, a));
                }
            }
        }
        b.extend(f0);
    };
    for c in &constraints {
        if let Constraint::Psd(f, d, scale) = c {
            let posed = |y: &Decision| {
                let a = f(y);
                DMatrix::from_fn(a.nrows(), a.ncols(), |r, k| a[(r, k)] * d[r] * d[k] * scale)
            };
            let f0 = posed(&zero);
            cones.push(PSDTriangleConeT(f0.nrows()));
            push_rows(svec(&f0), units.iter().map(|u| svec(&posed(u))).collect(), &mut b);
        }
    }
    for c in &constraints {
        if let Constraint::Scalar(f) = c {
            scalar_rows.push(());
            push_rows(vec![f(&zero)], units.iter().map(|u| vec![f(u)]).collect(), &mut b);
        }
    }
    cones.push(NonnegativeConeT(scalar_rows.len()));
    let rows = b.len();
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for col in &columns {
        for (r, v) in col {
            rowval.push(*r);
            nzval.push(*v);
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(rows, nv, colptr, rowval, nzval);
    // Objective V_∞ / V_ref.
    let mut q = vec![0.0; nv];
    let lambda_start = variables(problem.n, 0) - 1 - problem.n;
    for i in 0..problem.n {
        // Σλ_i w̄_i² / (σ V_ref) per unit of the scaled variable.
        q[lambda_start + i] = problem.disturbance[i].powi(2) * sc.rate / (sc.w[i] * sc.w[i] * sigma);
    }
    let p = CscMatrix::<f64>::zeros((nv, nv));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .tol_gap_abs(tolerance)
        .tol_gap_rel(tolerance)
        .tol_feas(tolerance)
        // Small dense cones: nothing for a chordal decomposition to gain.
        .chordal_decomposition_enable(false)
        .build()
        .map_err(|e| format!("settings: {e:?}"))?;
    profile.assembly_s += start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| format!("setup: {e:?}"))?;
    solver.solve();
    profile.clarabel_s += start.elapsed().as_secs_f64();
    profile.candidates += 1;
    profile.clarabel_iterations += solver.solution.iterations as usize;
    profile.largest_working_set = profile.largest_working_set.max(active.len());
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(sc.decision(&solver.solution.x)),
        s => Err(format!("Clarabel: {s:?} at σ = {sigma:.4} 1/s")),
    }
}
