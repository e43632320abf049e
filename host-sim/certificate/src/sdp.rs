//! A matrix-weighted Lyapunov certificate found by semidefinite programming and verified exactly.
//!
//! **Candidate.** `V = ½ΔθᵀQΔθ + ΔθᵀΠᵀM(θ)Δθ̇ + ½μΔθ̇ᵀM(θ)Δθ̇` — `μ` times the paper's `V_1`
//! (8.19) with `P + cD_v → Q/μ` and `cI → Π/μ`, `Q` symmetric, `Π` a full constant matrix, `μ > 0`
//! (the weight makes the family closed under scaling, so normalizing `V ≥ ½κ₀‖Δθ_l‖²` costs
//! nothing) — on the exact error system of [`super::error_system`],
//! `MΔθ̈ + C(θ,θ̇)Δθ̇ + D_vΔθ̇ + PΔθ = e`.
//!
//! **Derivative.** With `Ṁ = C + Cᵀ` (Christoffel `C`, so `½Ṁ − C` is skew and
//! `ΔθᵀΠᵀ(Ṁ − C)Δθ̇ = ΔθᵀΠᵀCᵀΔθ̇`), `Π`, `Q`, `μ` constant, along the error system, exactly:
//!
//! `V̇ = Δθᵀ(Q − μP − ΠᵀD_v)Δθ̇ + Δθ̇ᵀ(ΠᵀM − μD_v)Δθ̇ − ΔθᵀΠᵀPΔθ + ΔθᵀΠᵀC(θ,θ̇)ᵀΔθ̇
//! + (ΠΔθ + μΔθ̇)ᵀe`
//!
//! (the test `dissipation_matrix_reproduces_v_dot_along_the_exact_motion` checks this, with the
//! structure of `e` below, against a finite difference of `V` along simulated motion).
//!
//! **Structure of `e`** (Section 8.3.1, sharpened). With `C(θ,a)b = C(θ,b)a` (Christoffel symbols
//! are symmetric) and the integral mean value `r̄(θ) − r̄(θ_d) = ḠΔθ`, `Ḡ = ∫₀¹∇r̄(θ_d + sΔθ)ds`:
//!
//! `e = w − C(θ,θ̇_d)Δθ̇ − s_g ḠΔθ`,  `w = −Mθ̈_d − C(θ,θ̇_d)θ̇_d − D_0θ̇_d − D_1(θ̇) [− r̄(θ_d) − Rθ_d]`,
//!
//! `s_g = 1` for FF7 and the rigid baseline (the bracket for the rigid baseline only), `s_g = 0`
//! for FF8 (its `r̄` terms cancel). The `C(θ,θ̇_d)Δθ̇` and `ḠΔθ` parts enter the LMI as
//! structured terms, not as norms; only `w` is a disturbance, bounded per component
//! `|w_i| ≤ w̄_i` (a priori from the desired-state samples over every configuration, plus
//! [`SdpOptions::disturbance_margin`]). `V̇`'s one cubic term `ΔθᵀΠᵀC(θ,θ̇)ᵀΔθ̇` is kept as a
//! structured term with `θ̇ = θ̇_d + Δθ̇` in the box `|θ̇_j| ≤ sup|θ̇_dj| + γ_j`, which holds on the
//! **region** `Σ_j (Δθ̇_j/γ_j)² ≤ 1` (link velocities): the paper's `γ_e` argument, made an LMI.
//!
//! **Configuration dependence.** For planar arms (parallel joint axes) `M(θ)`, each Christoffel
//! slice `C^(j)(θ)` (`C(θ,a) = Σ_j a_j C^(j)(θ)`) and `∇r̄(θ)` are affine in the features
//! `cos`, `sin` of the partial sums `θ_i + … + θ_k` of link angles ([`Parametrization::planar`]).
//! The affine forms are fitted by least squares and then **checked** at fresh random
//! configurations (rejected above [`SdpOptions::fit_tolerance`]: e.g. a spatial arm). Each
//! feature (and each product `a_j × feature` in `C`) is an independent parameter in its range,
//! every matrix of the LMIs is affine in these parameters, so LMIs at the vertices of the
//! parameter box hold at every configuration, velocity in the box, and every `ξ` of the mean
//! value (rigorous for the stated affine dependence, conservative since correlated features such
//! as `sin θ_2`, `cos θ_2` are treated as independent).
//!
//! **LMIs** (in link-side coordinates `[θ_l; θ_m/N]` for conditioning; `V` is invariant), for fixed
//! `σ > 0`, variables `Q`, `Π`, `μ`, `Λ = diag(λ)`, level `ℓ`: at every vertex
//! `[[S(p) + (σ/2)H(p), ½[Πᵀ; μI]], [·, −Λ]] ⪯ 0` with `V̇ = zᵀS(p)z + (ΠΔθ + μΔθ̇)ᵀw`,
//! `z = (Δθ, Δθ̇)`, `V = ½zᵀH(θ)z`; this is the dissipation inequality `V̇ ≤ −σV + Σλ_iw_i²`
//! (S-procedure with a diagonal multiplier). Further `H(p) ⪰ κLᵀL` (`L` picks `Δθ_l`, so
//! `‖Δθ_l‖² ≤ 2V/κ`), `H(p) ⪰ 2ℓFᵀF` (`V ≤ ℓ` lies inside the region), `V(0) ≤ ℓ` and
//! `V_∞ = Σλ_iw̄_i²/σ ≤ ℓ` (so the sublevel set `{V ≤ max(V(0), V_∞)}` is invariant and the region
//! hypothesis holds for all time). The SDP minimizes `V_∞` (Clarabel); `σ` is searched (log grid
//! plus golden section) for the smallest ultimate bound `sqrt(2V_∞/κ)` on `‖Δθ_l‖`.
//!
//! **Verification.** Clarabel is solved with a margin (`σ(1+δ)` and `(1−δ)Λ`); afterwards every
//! vertex LMI is re-assembled from the returned `Q`, `Π`, `λ` at the nominal `σ` and its largest
//! eigenvalue (after a Jacobi congruence scaling) must be negative beyond rounding; `κ` and the
//! region level are recomputed exactly (Cholesky, eigenvalues) and `max(V(0), V_∞) ≤ ℓ` is checked
//! with those values. Only then is the result a certificate:
//! `V(t) ≤ e^{−σt}(V(0) − V_∞) + V_∞`, ultimate `‖Δθ_l‖ ≤ sqrt(2V_∞/κ)`. [`reverify`] repeats
//! the check from the certificate's numbers alone; [`check_sdp_run`] checks `V` against the
//! envelope and every hypothesis along a simulated run (a crossing with the hypotheses holding is
//! an error). The SDP is posed in scaled units (quasi-static deflection, `ω = sqrt(P_ii/M_ii)`):
//! positive congruences and scalings of each cone constraint, so equivalent.
//!
//! **What it does not do.** Only planar arms (others are rejected by the fit, not attempted);
//! the quasi-static deflection `K⁻¹e_nom(t)` is not subtracted (the whole `w` is a disturbance);
//! static `K_v` only; the a-priori `w̄` is a time-sampled supremum.
//!
//! **Assumptions** (listed in every certificate): the continuous-time loop (the firmware is
//! sampled; sampling, quantization and `f32` rounding are outside `w̄` unless the margin covers
//! them — the run check tests `|w_i| ≤ w̄_i` with the `e` of the applied torque), exact plant
//! parameters, static `K_v`, no saturation, linear springs with the controller's `R` their linear
//! part, the desired-state suprema taken over time samples (FF8: over the run's ticks, an
//! a-posteriori bound), planar (affine-in-features) dynamics as checked by the fit.

use super::coordinates::Coordinates;
use super::error_system::{
    Desired, ErrorSystem, FeedforwardKind, christoffel_slices, dense_r, mass_derivatives, mass_matrix,
};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, PSDTriangleConeT, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};

/// A trigonometric function of a partial sum of link angles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Feature {
    /// `cos(θ_first + … + θ_last)` (0-based link indices, inclusive).
    Cos {
        /// First link.
        first: usize,
        /// Last link.
        last: usize,
    },
    /// `sin(θ_first + … + θ_last)`.
    Sin {
        /// First link.
        first: usize,
        /// Last link.
        last: usize,
    },
}

impl Feature {
    /// Value at link angles `link_rad`.
    pub fn value(&self, link_rad: &[f64]) -> f64 {
        match *self {
            Feature::Cos { first, last } => link_rad[first..=last].iter().sum::<f64>().cos(),
            Feature::Sin { first, last } => link_rad[first..=last].iter().sum::<f64>().sin(),
        }
    }

    /// Report label, 1-based joints: `cos(θ1+θ2)`.
    pub fn label(&self) -> String {
        let (f, first, last) = match *self {
            Feature::Cos { first, last } => ("cos", first, last),
            Feature::Sin { first, last } => ("sin", first, last),
        };
        let sum: Vec<String> = (first..=last).map(|i| format!("θ{}", i + 1)).collect();
        format!("{f}({})", sum.join("+"))
    }
}

/// The features `M(θ)`, `C^(j)(θ)` and `∇r̄(θ)` are claimed affine in.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Parametrization {
    /// Features (each ranges over `[−1, 1]`).
    pub features: Vec<Feature>,
}

impl Parametrization {
    /// Planar arm with `m` parallel revolute joints: `cos`, `sin` of every `θ_i + … + θ_k`.
    pub fn planar(m: usize) -> Self {
        let mut features = Vec::new();
        for first in 0..m {
            for last in first..m {
                features.push(Feature::Cos { first, last });
                features.push(Feature::Sin { first, last });
            }
        }
        Self { features }
    }
}

/// An affine matrix function `A(φ) = A_0 + Σ_k φ_k A_k` over the features that matter.
#[derive(Clone, Debug, PartialEq)]
pub struct AffineMatrix {
    /// `A_0`.
    pub constant: DMatrix<f64>,
    /// `(feature index, A_k)` for the features with `A_k ≠ 0`.
    pub terms: Vec<(usize, DMatrix<f64>)>,
    /// Largest fit residual at the check configurations (absolute, max entry).
    pub residual: f64,
}

impl AffineMatrix {
    /// Evaluate at feature values `phi`.
    pub fn at(&self, phi: &[f64]) -> DMatrix<f64> {
        self.terms.iter().fold(self.constant.clone(), |acc, (k, a)| acc + a * phi[*k])
    }
}

/// `M`, the Christoffel slices and `∇r̄` of an arm as affine functions of the features, in the
/// working coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct AffineDynamics {
    /// The features.
    pub parametrization: Parametrization,
    /// `M(θ)`.
    pub mass: AffineMatrix,
    /// `C^(j)(θ)`, `j = 0..n` (velocity coordinate `j`).
    pub christoffel: Vec<AffineMatrix>,
    /// `∇r̄(θ)` (`n × n`).
    pub rbar_gradient: AffineMatrix,
}

/// Why no SDP certificate was produced.
#[derive(Clone, Debug, PartialEq)]
pub enum SdpError {
    /// The configuration is outside what the method covers.
    Unsupported(String),
    /// The stated parametrization does not reproduce a matrix of the arm.
    NotAffine {
        /// Which matrix.
        quantity: String,
        /// Largest residual, relative to the matrix's size.
        relative_residual: f64,
    },
    /// The parameter box has too many vertices.
    TooManyVertices {
        /// Parameters.
        parameters: usize,
        /// The limit on parameters.
        limit: usize,
    },
    /// No `σ` gave a feasible, verified SDP.
    Infeasible {
        /// The last solver status or verification failure.
        last: String,
    },
    /// The solver's candidate did not pass the exact check.
    Verification(String),
}

impl std::fmt::Display for SdpError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Unsupported(s) => write!(f, "SDP certificate not applicable: {s}"),
            Self::NotAffine { quantity, relative_residual } => write!(
                f,
                "{quantity} is not affine in the stated features (relative residual {relative_residual:.2e}): not a planar arm?"
            ),
            Self::TooManyVertices { parameters, limit } => {
                write!(f, "{parameters} box parameters (2^{parameters} vertices) exceed the limit of {limit}")
            }
            Self::Infeasible { last } => write!(f, "no verified SDP solution for any σ tried (last: {last})"),
            Self::Verification(s) => write!(f, "SDP candidate failed the exact check: {s}"),
        }
    }
}
impl std::error::Error for SdpError {}

/// Search effort and margins.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SdpOptions {
    /// `σ` grid (1/s), log spaced, before the golden-section refinement.
    pub sigma_grid_per_s: Vec<f64>,
    /// Golden-section iterations on `log σ` around the best grid point.
    pub golden_iterations: usize,
    /// Region half-widths `γ_j` tried, as multiples of `max(sup|θ̇_dj|, min_region_rad_per_s)`
    /// (the feasible `σ` range narrows as the region shrinks; every factor is searched).
    pub region_factors: Vec<f64>,
    /// Floor of the region scale, rad/s.
    pub min_region_rad_per_s: f64,
    /// Relative widening of each `w̄_i` (time sampling of the suprema, controller sampling).
    pub disturbance_margin: f64,
    /// Relative margin `δ` the SDP is solved with (`σ(1+δ)`, `(1−δ)Λ`).
    pub solve_margin: f64,
    /// Largest fit residual, relative to the matrix's largest entry.
    pub fit_tolerance: f64,
    /// Largest number of box parameters (2^k vertex LMIs).
    pub max_parameters: usize,
}

impl Default for SdpOptions {
    fn default() -> Self {
        Self {
            sigma_grid_per_s: (0..=8).map(|k| 10f64.powf(2.0 * k as f64 / 8.0)).collect(),
            golden_iterations: 4,
            region_factors: vec![40.0, 12.0, 4.0, 1.5],
            min_region_rad_per_s: 0.05,
            disturbance_margin: 0.05,
            solve_margin: 1e-4,
            fit_tolerance: 1e-9,
            max_parameters: 10,
        }
    }
}

/// The initial error of the run the certificate is for (plant coordinates).
#[derive(Clone, Debug, PartialEq)]
pub struct SdpInitial {
    /// `θ(0)`, rad (for `M(θ(0))`).
    pub configuration_rad: DVector<f64>,
    /// `Δθ(0)`.
    pub angle_error: DVector<f64>,
    /// `Δθ̇(0)`.
    pub velocity_error: DVector<f64>,
}

impl SdpInitial {
    /// Zero error at configuration `q`.
    pub fn zero(q: DVector<f64>) -> Self {
        let n = q.len();
        Self { configuration_rad: q, angle_error: DVector::zeros(n), velocity_error: DVector::zeros(n) }
    }
}

/// A verified SDP certificate.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SdpCertificate {
    /// Working coordinates of `q`, `pi`, the bounds.
    pub coordinates: Coordinates,
    /// `Q` (working coordinates), row-major `n × n`.
    pub q: Vec<Vec<f64>>,
    /// `Π` (working coordinates), row-major `n × n`.
    pub pi: Vec<Vec<f64>>,
    /// Kinetic weight `μ` (`V = ½ΔθᵀQΔθ + ΔθᵀΠᵀMΔθ̇ + ½μΔθ̇ᵀMΔθ̇`; `V/μ` is (8.19) with `Q/μ`, `Π/μ`).
    pub kinetic_weight: f64,
    /// Multipliers `λ_i` of the disturbance components.
    pub lambda: Vec<f64>,
    /// Disturbance bounds `w̄_i` (working coordinates, N·m).
    pub disturbance_bound: Vec<f64>,
    /// Desired-velocity box `sup|θ̇_dj|` (working coordinates, rad/s).
    pub desired_velocity_bound: Vec<f64>,
    /// Region half-widths `γ_j` on `Δθ̇_j` (working coordinates, rad/s; `∞` where `C` does not
    /// depend on `θ̇_j`).
    pub region_rad_per_s: Vec<f64>,
    /// Decay rate `σ`, 1/s.
    pub sigma_per_s: f64,
    /// `V(0)`.
    pub initial_v: f64,
    /// Ultimate level `V_∞ = Σλ_iw̄_i²/σ`.
    pub ultimate_v: f64,
    /// Largest level whose sublevel set lies in the region (`∞` without a region).
    pub region_level: f64,
    /// `κ` with `V ≥ ½κ‖Δθ_l‖²` at every configuration.
    pub kappa: f64,
    /// Smallest eigenvalue of `H(θ)` over the vertices (`V` positive definite when `> 0`).
    pub hessian_min_eigenvalue: f64,
    /// Ultimate bound on `‖Δθ_l‖`, rad.
    pub ultimate_link_error_bound_rad: f64,
    /// Bound on `‖Δθ_l‖` for all `t ≥ 0`, rad.
    pub link_error_bound_rad: f64,
    /// Worst verified vertex eigenvalue (scaled LMI; negative).
    pub worst_vertex_eigenvalue: f64,
    /// Number of vertex LMIs.
    pub vertices: usize,
    /// The box parameters.
    pub parameters: Vec<String>,
    /// Feedforward.
    pub feedforward: FeedforwardKind,
    /// How it was found and checked.
    pub method: String,
    /// What it assumes.
    pub assumptions: Vec<String>,
    /// Seconds (fit, SDPs, verification).
    pub solve_time_s: f64,
    /// SDPs solved.
    pub sdp_solves: usize,
}

impl SdpCertificate {
    fn q_matrix(&self) -> DMatrix<f64> {
        let n = self.q.len();
        DMatrix::from_fn(n, n, |r, c| self.q[r][c])
    }

    fn pi_matrix(&self) -> DMatrix<f64> {
        let n = self.pi.len();
        DMatrix::from_fn(n, n, |r, c| self.pi[r][c])
    }

    /// `V` at an error state given in plant (motor-side) coordinates: `mass = M(θ)`, `dq = Δθ`,
    /// `dqd = Δθ̇`.
    pub fn value(&self, mass: &DMatrix<f64>, dq: &DVector<f64>, dqd: &DVector<f64>) -> f64 {
        let (x, v, m) =
            (self.coordinates.displacement(dq), self.coordinates.displacement(dqd), self.coordinates.form(mass));
        value_working(&self.q_matrix(), &self.pi_matrix(), self.kinetic_weight, &m, &x, &v)
    }

    /// The envelope `e^{−σt}(V(0) − V_∞) + V_∞`.
    pub fn envelope(&self, t_s: f64) -> f64 {
        (-self.sigma_per_s * t_s).exp() * (self.initial_v - self.ultimate_v) + self.ultimate_v
    }
}

#[doc(hidden)] // pub for host-sim's tests/certificate_runs
pub fn value_working(
    q: &DMatrix<f64>,
    pi: &DMatrix<f64>,
    mu: f64,
    m: &DMatrix<f64>,
    x: &DVector<f64>,
    v: &DVector<f64>,
) -> f64 {
    0.5 * x.dot(&(q * x)) + (pi * x).dot(&(m * v)) + 0.5 * mu * v.dot(&(m * v))
}

/// Fit `f(θ)` (an `n × n` matrix) as affine in the features, and check the fit elsewhere.
fn fit(
    name: &str,
    parametrization: &Parametrization,
    m: usize,
    tolerance: f64,
    f: impl Fn(&[f64]) -> DMatrix<f64>,
) -> Result<AffineMatrix, SdpError> {
    let k = parametrization.features.len();
    let mut rng = rand::rngs::StdRng::seed_from_u64(0x5d9);
    let sample = |rng: &mut rand::rngs::StdRng| -> Vec<f64> { (0..m).map(|_| rng.random_range(-3.2..3.2)).collect() };
    let fit_points: Vec<Vec<f64>> = (0..(4 * (k + 1)).max(12)).map(|_| sample(&mut rng)).collect();
    let phi_row = |a: &[f64]| -> Vec<f64> {
        let mut r = vec![1.0];
        r.extend(parametrization.features.iter().map(|ft| ft.value(a)));
        r
    };
    let design = DMatrix::from_fn(fit_points.len(), k + 1, |r, c| phi_row(&fit_points[r])[c]);
    let values: Vec<DMatrix<f64>> = fit_points.iter().map(|a| f(a)).collect();
    let (rows, cols) = values[0].shape();
    let svd = design.clone().svd(true, true);
    let mut coeffs: Vec<DMatrix<f64>> = vec![DMatrix::zeros(rows, cols); k + 1];
    for r in 0..rows {
        for c in 0..cols {
            let y = DVector::from_fn(values.len(), |i, _| values[i][(r, c)]);
            let sol = svd.solve(&y, 1e-12).map_err(|e| SdpError::Unsupported(format!("least squares: {e}")))?;
            for j in 0..=k {
                coeffs[j][(r, c)] = sol[j];
            }
        }
    }
    let scale = values.iter().map(|v| v.amax()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    // Round-off of the least squares (entries ~1e-17 where the truth is 0) is chopped; the
    // residual check below is done on the chopped fit.
    for a in &mut coeffs {
        a.apply(|v| {
            if v.abs() <= tolerance * scale {
                *v = 0.0;
            }
        });
    }
    let mut terms = Vec::new();
    for (j, a) in coeffs.iter().enumerate().skip(1) {
        if a.amax() > tolerance * scale {
            terms.push((j - 1, a.clone()));
        }
    }
    let affine = AffineMatrix { constant: coeffs[0].clone(), terms, residual: 0.0 };
    let mut residual = 0.0f64;
    for _ in 0..24 {
        let a = sample(&mut rng);
        let phi: Vec<f64> = parametrization.features.iter().map(|ft| ft.value(&a)).collect();
        residual = residual.max((affine.at(&phi) - f(&a)).amax());
    }
    if residual > tolerance * scale {
        return Err(SdpError::NotAffine { quantity: name.into(), relative_residual: residual / scale });
    }
    Ok(AffineMatrix { residual, ..affine })
}

/// Fit `M`, the Christoffel slices and `∇r̄` of `system`'s arm in `coordinates`.
pub fn affine_dynamics<const M: usize>(
    system: &ErrorSystem<'_, M>,
    coordinates: &Coordinates,
    parametrization: &Parametrization,
    tolerance: f64,
) -> Result<AffineDynamics, SdpError> {
    let plant = system.plant();
    let n = 2 * M;
    // Rotor angles must not matter: evaluate at an arbitrary motor configuration.
    let q_of = |a: &[f64]| -> Vec<f64> {
        let mut q = a.to_vec();
        q.extend((0..M).map(|i| 0.7 * i as f64 - 1.1 + 0.3 * a[i]));
        q
    };
    let mass = fit("M(θ)", parametrization, M, tolerance, |a| coordinates.form(&mass_matrix(plant, &q_of(a))))?;
    let mut christoffel = Vec::with_capacity(n);
    for j in 0..n {
        let slice = fit(&format!("C^({})(θ)", j + 1), parametrization, M, tolerance, |a| {
            let dm: Vec<DMatrix<f64>> = mass_derivatives(plant, &q_of(a))
                .iter()
                .enumerate()
                .map(|(i, d)| coordinates.form_derivative(i, d))
                .collect();
            christoffel_slices(&dm)[j].clone()
        })?;
        christoffel.push(slice);
    }
    let gravity = plant.model().gravity();
    let rbar_gradient = fit("∇r̄(θ)", parametrization, M, tolerance, |a| {
        let ql: [f64; M] = core::array::from_fn(|i| a[i]);
        DMatrix::from_fn(n, n, |r, c| {
            if r < M && c < M {
                let e: [f64; M] = core::array::from_fn(|k| if k == c { 1.0 } else { 0.0 });
                gravity.torques_and_rate(&ql, &e).1[r] / (coordinates.scale[r] * coordinates.scale[c])
            } else {
                0.0
            }
        })
    })?;
    Ok(AffineDynamics { parametrization: parametrization.clone(), mass, christoffel, rbar_gradient })
}

/// One box parameter: which matrix it enters and its contribution at `+1`.
#[derive(Clone, Debug)]
struct Param {
    label: String,
    group: Group,
    matrix: DMatrix<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Group {
    Mass,
    /// `C(θ, θ̇)` in `V̇`'s cubic term.
    CoriolisActual,
    /// `C(θ, θ̇_d)` in `e`.
    CoriolisDesired,
    Gradient,
}

/// The matrices of one vertex (working coordinates).
#[derive(Clone, Debug)]
#[doc(hidden)] // pub for host-sim's tests/certificate_runs
pub struct Vertex {
    pub mass: DMatrix<f64>,
    pub coriolis_actual: DMatrix<f64>,
    pub coriolis_desired: DMatrix<f64>,
    pub gradient: DMatrix<f64>,
}

/// Everything fixed during one SDP.
#[derive(Debug)]
#[doc(hidden)] // pub for host-sim's tests/certificate_runs
pub struct Problem {
    pub n: usize,
    pub p: DMatrix<f64>,
    pub dv: DMatrix<f64>,
    pub gradient_weight: f64,
    pub vertices: Vec<Vertex>,
    /// Distinct `M` vertices (for `H`).
    pub mass_vertices: Vec<DMatrix<f64>>,
    pub disturbance: DVector<f64>,
    pub link: DMatrix<f64>,
    pub region: Option<DMatrix<f64>>,
    pub initial: (DMatrix<f64>, DVector<f64>, DVector<f64>),
    pub scaling: Scaling,
}

/// Reference magnitudes that make the SDP's numbers `O(1)`: the quasi-static deflection
/// `x_ref = |P⁻¹| w̄`, `v_ref = ω x_ref` with `ω_i = sqrt(P_ii/M_ii)`, and `V_ref = ½Σ P_ii x_ref,i²`.
/// Only the conditioning depends on them: variables are scaled affinely and every cone constraint
/// by a positive diagonal congruence and a positive scalar, which leave each constraint equivalent.
#[derive(Clone, Debug)]
#[doc(hidden)] // pub for host-sim's tests/certificate_runs
pub struct Scaling {
    x: DVector<f64>,
    v: DVector<f64>,
    w: DVector<f64>,
    energy: f64,
    rate: f64,
}

impl Scaling {
    /// Unit scaling (tests).
    pub fn unit(n: usize) -> Self {
        Self {
            x: DVector::from_element(n, 1.0),
            v: DVector::from_element(n, 1.0),
            w: DVector::from_element(n, 1.0),
            energy: 1.0,
            rate: 1.0,
        }
    }

    fn new(p: &DMatrix<f64>, mass: &DMatrix<f64>, w_bar: &DVector<f64>) -> Self {
        let n = p.nrows();
        let p_inv = p.clone().try_inverse().unwrap_or_else(|| DMatrix::identity(n, n));
        let x = DVector::from_fn(n, |i, _| (0..n).map(|j| p_inv[(i, j)].abs() * w_bar[j]).sum::<f64>().max(1e-12));
        let omega = DVector::from_fn(n, |i, _| (p[(i, i)] / mass[(i, i)]).sqrt());
        let v = x.component_mul(&omega);
        let energy = 0.5 * (0..n).map(|i| p[(i, i)] * x[i] * x[i]).sum::<f64>();
        let w = DVector::from_fn(n, |i, _| w_bar[i].max(1e-12));
        let rate = omega.iter().copied().fold(0.0, f64::max);
        Self { x, v, w, energy, rate }
    }
}

/// Decision variables: `Q` (upper triangle), `Π` (all entries), `λ`, `ℓ`.
#[derive(Clone, Debug)]
#[doc(hidden)] // pub for host-sim's tests/certificate_runs
pub struct Decision {
    pub q: DMatrix<f64>,
    pub pi: DMatrix<f64>,
    /// Kinetic weight `μ > 0` (`V/μ` is in the paper's family; `μ` makes it scale-free).
    pub mu: f64,
    pub lambda: DVector<f64>,
    pub level: f64,
}

impl Problem {
    fn variables(&self) -> usize {
        let n = self.n;
        n * (n + 1) / 2 + n * n + 1 + n + 1
    }

    fn decision(&self, y: &[f64]) -> Decision {
        let n = self.n;
        let sc = &self.scaling;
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
        Decision { q, pi, mu, lambda, level: y[k + n] * sc.energy }
    }

    fn hessian(d: &Decision, mass: &DMatrix<f64>) -> DMatrix<f64> {
        let n = mass.nrows();
        let mut h = DMatrix::zeros(2 * n, 2 * n);
        let cross = mass * &d.pi;
        h.view_mut((0, 0), (n, n)).copy_from(&d.q);
        h.view_mut((n, 0), (n, n)).copy_from(&cross);
        h.view_mut((0, n), (n, n)).copy_from(&cross.transpose());
        h.view_mut((n, n), (n, n)).copy_from(&(mass * d.mu));
        h
    }

    /// `[[S + (σ/2)H, ½[Πᵀ; I]], [·, −Λ]]` at vertex `v`.
    pub fn dissipation(&self, d: &Decision, v: &Vertex, sigma: f64, lambda_scale: f64) -> DMatrix<f64> {
        let n = self.n;
        let sym = |a: &DMatrix<f64>| (a + a.transpose()) * 0.5;
        let pit = d.pi.transpose();
        let g = &v.gradient * self.gradient_weight;
        let a11 = -(&pit * &self.p) - &pit * &g;
        let mu = d.mu;
        let a12 = &d.q - &self.p * mu - &pit * &self.dv + &pit * v.coriolis_actual.transpose()
            - &pit * &v.coriolis_desired
            - g.transpose() * mu;
        let a22 = &pit * &v.mass - (&self.dv + &v.coriolis_desired) * mu;
        let h = Self::hessian(d, &v.mass);
        let mut l = DMatrix::zeros(3 * n, 3 * n);
        l.view_mut((0, 0), (n, n)).copy_from(&sym(&a11));
        l.view_mut((0, n), (n, n)).copy_from(&(&a12 * 0.5));
        l.view_mut((n, 0), (n, n)).copy_from(&(a12.transpose() * 0.5));
        l.view_mut((n, n), (n, n)).copy_from(&sym(&a22));
        let mut z = l.view((0, 0), (2 * n, 2 * n)).clone_owned();
        z += h * (0.5 * sigma);
        l.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&z);
        l.view_mut((0, 2 * n), (n, n)).copy_from(&(&d.pi.transpose() * 0.5));
        l.view_mut((2 * n, 0), (n, n)).copy_from(&(&d.pi * 0.5));
        for i in 0..n {
            l[(n + i, 2 * n + i)] = 0.5 * mu;
            l[(2 * n + i, n + i)] = 0.5 * mu;
            l[(2 * n + i, 2 * n + i)] = -lambda_scale * d.lambda[i];
        }
        l
    }

    fn initial_v(&self, d: &Decision) -> f64 {
        let (m, x, v) = &self.initial;
        value_working(&d.q, &d.pi, d.mu, m, x, v)
    }

    fn ultimate_v(&self, d: &Decision, sigma: f64) -> f64 {
        d.lambda.iter().zip(self.disturbance.iter()).map(|(l, w)| l * w * w).sum::<f64>() / sigma
    }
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

/// Solve the SDP at `σ`; returns the candidate (unverified).
fn solve(problem: &Problem, sigma: f64, margin: f64) -> Result<Decision, String> {
    let nv = problem.variables();
    let mut constraints: Vec<Constraint<'_>> = Vec::new();
    let sc = &problem.scaling;
    let zv: Vec<f64> = sc.x.iter().chain(sc.v.iter()).copied().collect();
    let zw: Vec<f64> = zv.iter().chain(sc.w.iter()).copied().collect();
    let (zv, zw) = (DVector::from_vec(zv), DVector::from_vec(zw));
    let rate_energy = 1.0 / (sc.energy * sc.rate);
    for v in &problem.vertices {
        // −L ⪰ 0 at σ(1+δ) and (1−δ)Λ.
        constraints.push(Constraint::Psd(
            Box::new(move |d| -problem.dissipation(d, v, sigma * (1.0 + margin), 1.0 - margin)),
            zw.clone(),
            rate_energy,
        ));
    }
    // Normalization H ⪰ κ₀LᵀL with κ₀ the κ of ½ΔθᵀPΔθ (only fixes the scale of V).
    let kappa0 = max_multiple(&problem.p, &problem.link.columns(0, problem.n).clone_owned()).unwrap_or(1.0);
    let link_form = problem.link.transpose() * &problem.link * kappa0;
    for m in &problem.mass_vertices {
        let lf = link_form.clone();
        constraints.push(Constraint::Psd(Box::new(move |d| Problem::hessian(d, m) - &lf), zv.clone(), 1.0 / sc.energy));
        if let Some(f) = &problem.region {
            let ff = f.transpose() * f * 2.0;
            constraints.push(Constraint::Psd(
                Box::new(move |d| Problem::hessian(d, m) - &ff * d.level),
                zv.clone(),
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
    let zero = problem.decision(&vec![0.0; nv]);
    let unit = |k: usize| {
        let mut y = vec![0.0; nv];
        y[k] = 1.0;
        problem.decision(&y)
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
    let lambda_start = nv - 1 - problem.n;
    for i in 0..problem.n {
        // Σλ_i w̄_i² / (σ V_ref) per unit of the scaled variable.
        q[lambda_start + i] = problem.disturbance[i].powi(2) * sc.rate / (sc.w[i] * sc.w[i] * sigma);
    }
    let p = CscMatrix::<f64>::zeros((nv, nv));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        // Small dense cones: nothing for a chordal decomposition to gain.
        .chordal_decomposition_enable(false)
        .build()
        .map_err(|e| format!("settings: {e:?}"))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| format!("setup: {e:?}"))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(problem.decision(&solver.solution.x)),
        s => Err(format!("Clarabel: {s:?} at σ = {sigma:.4} 1/s")),
    }
}

/// `λ_max(D A D)` with `D = diag(1/sqrt|A_ii|)` (a congruence: same inertia as `A`), and the
/// rounding tolerance of that eigenvalue.
fn scaled_max_eigenvalue(a: &DMatrix<f64>) -> (f64, f64) {
    let n = a.nrows();
    let d: Vec<f64> = (0..n).map(|i| 1.0 / a[(i, i)].abs().max(f64::MIN_POSITIVE).sqrt()).collect();
    let s = DMatrix::from_fn(n, n, |r, c| a[(r, c)] * d[r] * d[c]);
    let s = (&s + s.transpose()) * 0.5;
    let eig = s.clone().symmetric_eigen();
    let max = eig.eigenvalues.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (max, 64.0 * f64::EPSILON * s.norm() * n as f64)
}

/// Largest `k` with `H − k·GᵀG ⪰ 0`: `1/λ_max(G H⁻¹ Gᵀ)` (needs `H ≻ 0`).
fn max_multiple(h: &DMatrix<f64>, g: &DMatrix<f64>) -> Option<f64> {
    let ch = h.clone().cholesky()?;
    let x = ch.solve(&g.transpose());
    let s = g * x;
    let s = (&s + s.transpose()) * 0.5;
    let top = s.symmetric_eigen().eigenvalues.iter().copied().fold(0.0, f64::max);
    Some(if top > 0.0 { 1.0 / top } else { f64::INFINITY })
}

/// Verified numbers of a candidate.
struct Verified {
    worst_eigenvalue: f64,
    kappa: f64,
    region_level: f64,
    hessian_min: f64,
    initial_v: f64,
    ultimate_v: f64,
}

fn verify(problem: &Problem, d: &Decision, sigma: f64) -> Result<Verified, String> {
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
    for m in &problem.mass_vertices {
        let h = Problem::hessian(d, m);
        let e = h.clone().symmetric_eigen().eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
        hessian_min = hessian_min.min(e);
        kappa = kappa.min(max_multiple(&h, &problem.link).ok_or("H(θ) is not positive definite")?);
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
    Ok(Verified { worst_eigenvalue: worst, kappa, region_level, hessian_min, initial_v, ultimate_v })
}

/// A priori `w̄_i` (working coordinates): sup over the desired samples and every configuration.
fn disturbance_bounds<const M: usize>(
    system: &ErrorSystem<'_, M>,
    coordinates: &Coordinates,
    dynamics: &AffineDynamics,
    desired: &[Desired],
) -> DVector<f64> {
    let n = 2 * M;
    let d0 = coordinates.form(&system.d0);
    let mut bound = DVector::<f64>::zeros(n);
    let k = dynamics.parametrization.features.len();
    for d in desired {
        let (qd, qdd) = (coordinates.displacement(&d.velocity), coordinates.displacement(&d.acceleration));
        // w = a_0 + Σ_k φ_k a_k, sup over φ ∈ [−1,1]^k = |a_0| + Σ|a_k|.
        let mut parts = vec![DVector::<f64>::zeros(n); k + 1];
        parts[0] -= &dynamics.mass.constant * &qdd + &d0 * &qd;
        for (f, a) in &dynamics.mass.terms {
            parts[f + 1] -= a * &qdd;
        }
        for (j, slice) in dynamics.christoffel.iter().enumerate() {
            parts[0] -= &slice.constant * &qd * qd[j];
            for (f, a) in &slice.terms {
                parts[f + 1] -= a * &qd * qd[j];
            }
        }
        if system.kind == FeedforwardKind::Rigid {
            // − r̄(θ_d) − Rθ_d, exact at the sample.
            let mut x = d.angle.as_slice().to_vec();
            x.extend(std::iter::repeat_n(0.0, n));
            parts[0] -= coordinates.force(&(system.rbar(&x) + &system.r * &d.angle));
        }
        for i in 0..n {
            let s: f64 = parts.iter().map(|p| p[i].abs()).sum();
            bound[i] = bound[i].max(s);
        }
    }
    bound + coordinates.force(&system.coulomb_nm)
}

fn vertex_params(dynamics: &AffineDynamics, velocity_box: &[f64], group: Group, labels: &[String]) -> Vec<Param> {
    let mut out = Vec::new();
    let tag = if group == Group::CoriolisActual { "θ̇" } else { "θ̇_d" };
    for (j, slice) in dynamics.christoffel.iter().enumerate() {
        if velocity_box[j] == 0.0 {
            continue;
        }
        if slice.constant.amax() > 0.0 {
            out.push(Param {
                label: format!("{tag}{} ∈ ±{:.3}", j + 1, velocity_box[j]),
                group,
                matrix: &slice.constant * velocity_box[j],
            });
        }
        for (f, a) in &slice.terms {
            out.push(Param {
                label: format!("{tag}{}·{} ∈ ±{:.3}", j + 1, labels[*f], velocity_box[j]),
                group,
                matrix: a * velocity_box[j],
            });
        }
    }
    out
}

/// What every SDP of one certification shares (working coordinates).
struct Setup {
    n: usize,
    coordinates: Coordinates,
    dynamics: AffineDynamics,
    labels: Vec<String>,
    w_bar: DVector<f64>,
    velocity_box: Vec<f64>,
    coupled: Vec<usize>,
    gradient_weight: f64,
    p: DMatrix<f64>,
    dv: DMatrix<f64>,
    link: DMatrix<f64>,
    initial_w: (DMatrix<f64>, DVector<f64>, DVector<f64>),
}

fn setup<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &[Desired],
    initial: &SdpInitial,
    options: &SdpOptions,
) -> Result<Setup, SdpError> {
    let n = 2 * M;
    let plant = system.plant();
    let model = plant.model();
    for (i, spring) in model.springs().iter().enumerate() {
        if [-0.05, -1e-3, 1e-3, 0.05].iter().any(|d| spring.nonlinear_remainder(*d).0 != 0.0) {
            return Err(SdpError::Unsupported(format!("joint {i} has a nonlinear spring")));
        }
    }
    let r_spring = dense_r(&fw_core::RMatrix::spring_linear_part(model));
    if (&system.r - r_spring).amax() > 1e-9 * system.r.amax() {
        return Err(SdpError::Unsupported("the controller's R is not the springs' linear part".into()));
    }
    if desired.is_empty() {
        return Err(SdpError::Unsupported("no desired-state samples".into()));
    }
    let gear = *model.gear_ratio();
    let coordinates = Coordinates::link_side(&gear);
    let parametrization = Parametrization::planar(M);
    let dynamics = affine_dynamics(system, &coordinates, &parametrization, options.fit_tolerance)?;
    let labels: Vec<String> = parametrization.features.iter().map(Feature::label).collect();
    let w_bar = disturbance_bounds(system, &coordinates, &dynamics, desired) * (1.0 + options.disturbance_margin);
    let velocity_box: Vec<f64> = (0..n)
        .map(|j| desired.iter().map(|d| (d.velocity[j] * coordinates.scale[j]).abs()).fold(0.0, f64::max))
        .collect();
    // Velocity coordinates C depends on: the region is needed on those.
    let coupled: Vec<usize> = (0..n)
        .filter(|&j| dynamics.christoffel[j].constant.amax() > 0.0 || !dynamics.christoffel[j].terms.is_empty())
        .collect();
    let gradient_weight = if system.kind == FeedforwardKind::Ff8 { 0.0 } else { 1.0 };
    let p = coordinates.form(&system.p);
    let dv = coordinates.form(&system.dv);
    let link = DMatrix::from_fn(M, 2 * n, |r, c| if r == c { 1.0 } else { 0.0 });
    let initial_w = (
        coordinates.form(&mass_matrix(plant, initial.configuration_rad.as_slice())),
        coordinates.displacement(&initial.angle_error),
        coordinates.displacement(&initial.velocity_error),
    );
    Ok(Setup {
        n,
        coordinates,
        dynamics,
        labels,
        w_bar,
        velocity_box,
        coupled,
        gradient_weight,
        p,
        dv,
        link,
        initial_w,
    })
}

impl Setup {
    /// Region half-widths `γ_j` for a factor.
    fn region(&self, factor: f64, options: &SdpOptions) -> Vec<f64> {
        (0..self.n)
            .map(|j| {
                if self.coupled.contains(&j) {
                    factor * self.velocity_box[j].max(options.min_region_rad_per_s)
                } else {
                    f64::INFINITY
                }
            })
            .collect()
    }

    /// The vertex problem for region half-widths `region`.
    fn problem(&self, region: &[f64], options: &SdpOptions) -> Result<(Problem, Vec<Param>), SdpError> {
        let Setup { n, dynamics, labels, coupled, gradient_weight, .. } = self;
        let (n, gradient_weight) = (*n, *gradient_weight);
        let velocity_box = &self.velocity_box;
        let actual_box: Vec<f64> =
            (0..n).map(|j| if coupled.contains(&j) { velocity_box[j] + region[j] } else { 0.0 }).collect();
        let desired_box: Vec<f64> = (0..n).map(|j| if coupled.contains(&j) { velocity_box[j] } else { 0.0 }).collect();
        let mut params: Vec<Param> = dynamics
            .mass
            .terms
            .iter()
            .map(|(f, a)| Param { label: format!("M: {} ∈ ±1", labels[*f]), group: Group::Mass, matrix: a.clone() })
            .collect();
        params.extend(vertex_params(dynamics, &actual_box, Group::CoriolisActual, labels));
        params.extend(vertex_params(dynamics, &desired_box, Group::CoriolisDesired, labels));
        if gradient_weight > 0.0 {
            params.extend(dynamics.rbar_gradient.terms.iter().map(|(f, a)| Param {
                label: format!("∇r̄: {} ∈ ±1", labels[*f]),
                group: Group::Gradient,
                matrix: a.clone(),
            }));
        }
        if params.len() > options.max_parameters {
            return Err(SdpError::TooManyVertices { parameters: params.len(), limit: options.max_parameters });
        }
        let vertices: Vec<Vertex> = (0..1usize << params.len())
            .map(|bits| {
                let mut v = Vertex {
                    mass: dynamics.mass.constant.clone(),
                    coriolis_actual: DMatrix::zeros(n, n),
                    coriolis_desired: DMatrix::zeros(n, n),
                    gradient: dynamics.rbar_gradient.constant.clone(),
                };
                for (i, prm) in params.iter().enumerate() {
                    let s = if bits >> i & 1 == 1 { 1.0 } else { -1.0 };
                    let target = match prm.group {
                        Group::Mass => &mut v.mass,
                        Group::CoriolisActual => &mut v.coriolis_actual,
                        Group::CoriolisDesired => &mut v.coriolis_desired,
                        Group::Gradient => &mut v.gradient,
                    };
                    *target += &prm.matrix * s;
                }
                v
            })
            .collect();
        let mass_params: Vec<&Param> = params.iter().filter(|p| p.group == Group::Mass).collect();
        let mass_vertices: Vec<DMatrix<f64>> = (0..1usize << mass_params.len())
            .map(|bits| {
                mass_params.iter().enumerate().fold(dynamics.mass.constant.clone(), |acc, (i, prm)| {
                    acc + &prm.matrix * if bits >> i & 1 == 1 { 1.0 } else { -1.0 }
                })
            })
            .collect();
        let region_matrix = if coupled.is_empty() {
            None
        } else {
            Some(DMatrix::from_fn(coupled.len(), 2 * n, |r, c| {
                if c == n + coupled[r] { 1.0 / region[coupled[r]] } else { 0.0 }
            }))
        };
        let problem = Problem {
            n,
            p: self.p.clone(),
            dv: self.dv.clone(),
            gradient_weight,
            vertices,
            mass_vertices,
            disturbance: self.w_bar.clone(),
            link: self.link.clone(),
            region: region_matrix,
            initial: self.initial_w.clone(),
            scaling: Scaling::new(&self.p, &dynamics.mass.constant, &self.w_bar),
        };
        Ok((problem, params))
    }
}

/// Find, verify and return the SDP certificate for `system` along the desired-state samples
/// `desired` (a priori for FF7 and the rigid baseline; FF8's are the run's) from `initial`.
pub fn certify<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &[Desired],
    initial: &SdpInitial,
    options: &SdpOptions,
) -> Result<SdpCertificate, SdpError> {
    let start = std::time::Instant::now();
    let setup = setup(system, desired, initial, options)?;
    let n = setup.n;
    let factors: Vec<f64> = if setup.coupled.is_empty() { vec![f64::INFINITY] } else { options.region_factors.clone() };
    let mut best: Option<SdpCertificate> = None;
    let mut last_failure = String::from("nothing tried");
    let mut solves = 0usize;
    for &factor in &factors {
        let region = setup.region(factor, options);
        let (problem, params) = setup.problem(&region, options)?;
        // Bound for one σ: verified or an explanation.
        let mut attempt = |sigma: f64| -> Option<(f64, Decision, Verified)> {
            solves += 1;
            let d = match solve(&problem, sigma, options.solve_margin) {
                Ok(d) => d,
                Err(e) => {
                    last_failure = e;
                    return None;
                }
            };
            match verify(&problem, &d, sigma) {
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
            parameters: params.iter().map(|p| p.label.clone()).collect(),
            feedforward: system.kind,
            method: format!(
                "matrix-weighted V (8.19 with Q, Π), dissipation LMI V̇ ≤ −σV + Σλ_i w_i² at {} vertices of a {}-parameter box \
                 (features {}), region Σ(Δθ̇_j/γ_j)² ≤ 1 with γ = {factor}×sup|θ̇_dj|, Clarabel SDP per σ (log grid + golden section, \
                 {solves} solves so far), candidate re-verified by exact eigenvalues at every vertex",
                problem.vertices.len(),
                params.len(),
                setup.labels.join(", "),
            ),
            assumptions: assumptions(system.kind, options),
            solve_time_s: 0.0,
            sdp_solves: 0,
        });
    }
    let mut cert = best.ok_or(SdpError::Infeasible { last: last_failure })?;
    cert.solve_time_s = start.elapsed().as_secs_f64();
    cert.sdp_solves = solves;
    Ok(cert)
}

/// Re-verify `certificate` from scratch: rebuild the vertex LMIs for its region from `system`,
/// `desired` and `initial`, and check its `Q`, `Π`, `μ`, `λ` at its `σ` by exact eigenvalues,
/// recomputing `κ`, the region level and `V_∞`; errors unless every check passes and the
/// recomputed ultimate bound matches the certificate's.
pub fn reverify<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &[Desired],
    initial: &SdpInitial,
    certificate: &SdpCertificate,
    options: &SdpOptions,
) -> Result<(), SdpError> {
    let setup = setup(system, desired, initial, options)?;
    let (problem, _) = setup.problem(&certificate.region_rad_per_s, options)?;
    let d = Decision {
        q: certificate.q_matrix(),
        pi: certificate.pi_matrix(),
        mu: certificate.kinetic_weight,
        lambda: DVector::from_column_slice(&certificate.lambda),
        level: 0.0,
    };
    let v = verify(&problem, &d, certificate.sigma_per_s).map_err(SdpError::Verification)?;
    let bound = (2.0 * v.ultimate_v / v.kappa).sqrt();
    if bound > certificate.ultimate_link_error_bound_rad * (1.0 + 1e-9) {
        return Err(SdpError::Verification(format!(
            "recomputed ultimate bound {bound:.6e} rad exceeds the stated {:.6e} rad",
            certificate.ultimate_link_error_bound_rad
        )));
    }
    Ok(())
}

fn assumptions(kind: FeedforwardKind, options: &SdpOptions) -> Vec<String> {
    vec![
        "continuous-time loop: the 10 kHz sampling, quantization and f32 rounding are covered only as far as the \
         disturbance margin covers them (the run check tests |w_i| ≤ w̄_i with the applied torque)"
            .into(),
        "exact plant parameters (the controller's model is the plant's), static K_v, no torque saturation".into(),
        "linear springs with the controller's R their linear part (r̄ = gravity)".into(),
        "M, the Christoffel slices and ∇r̄ affine in the stated trigonometric features (fit checked at random \
         configurations); features treated as independent in [−1, 1]"
            .into(),
        format!(
            "desired-state suprema (θ̇_d box, w̄) over the time samples, widened by {:.0} % ({})",
            100.0 * options.disturbance_margin,
            if kind == FeedforwardKind::Ff8 { "FF8: the run's own ticks, an a-posteriori bound" } else { "a priori" }
        ),
    ]
}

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
    /// All hypotheses held at every tick.
    pub hypotheses_hold: bool,
    /// `min_t (envelope − V)/envelope`.
    pub min_envelope_margin: f64,
    /// Largest `V/envelope` after one time constant `1/σ`.
    pub max_envelope_ratio: f64,
    /// Largest `‖Δθ_l‖` over the second half of the run, rad.
    pub measured_ultimate_link_error_rad: f64,
    /// Bound / measured.
    pub conservatism_ratio: f64,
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

/// Check `certificate` along `ticks` (from [`super::ticks::ticks`] with stride 1 or more).
pub fn check_sdp_run<const M: usize>(
    system: &ErrorSystem<'_, M>,
    certificate: &SdpCertificate,
    ticks: &[super::ticks::Tick],
) -> Result<SdpRunCheck, SdpEnvelopeViolated> {
    let n = 2 * M;
    let c = &certificate.coordinates;
    let mut out = SdpRunCheck {
        disturbance_violations: 0,
        worst_disturbance_ratio: 0.0,
        region_violations: 0,
        velocity_box_violations: 0,
        saturated_ticks: 0,
        hypotheses_hold: true,
        min_envelope_margin: f64::INFINITY,
        max_envelope_ratio: 0.0,
        measured_ultimate_link_error_rad: 0.0,
        conservatism_ratio: f64::NAN,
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
        let v = certificate.value(&tick.mass, &tick.angle_error, &tick.velocity_error);
        let link_error = tick.angle_error.rows(0, M).norm();
        if tick.time_s >= half {
            out.measured_ultimate_link_error_rad = out.measured_ultimate_link_error_rad.max(link_error);
        }
        values.push((tick.time_s, v));
    }
    out.hypotheses_hold = out.disturbance_violations == 0
        && out.region_violations == 0
        && out.velocity_box_violations == 0
        && out.saturated_ticks == 0;
    for (t, v) in values {
        let envelope = certificate.envelope(t - t0);
        // Relative to the certificate's own scale (round-off in V, ~1e-31 at a zero error).
        let margin = (envelope - v) / envelope.max(certificate.ultimate_v).max(f64::MIN_POSITIVE);
        out.min_envelope_margin = out.min_envelope_margin.min(margin);
        // After one time constant (at t0 the ratio is 1 by construction).
        if t - t0 >= 1.0 / certificate.sigma_per_s && envelope > 0.0 {
            out.max_envelope_ratio = out.max_envelope_ratio.max(v / envelope);
        }
        if out.hypotheses_hold && margin < -1e-9 {
            return Err(SdpEnvelopeViolated { time_s: t, v, envelope });
        }
    }
    out.conservatism_ratio = certificate.ultimate_link_error_bound_rad / out.measured_ultimate_link_error_rad;
    Ok(out)
}
