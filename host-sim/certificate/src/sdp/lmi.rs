//! The LMIs of one SDP: the vertices of the parameter box, the decision variables, and the
//! dissipation matrix `[[S(p) + (σ/2)H(p), ½[Πᵀ; μI]], [·, −Λ]]` of the derivation in [`super`].
//!
//! Each feature of [`super::features`] (and each product `a_j × feature` in `C`) is an
//! independent parameter in its range and every matrix of the LMIs is affine in these
//! parameters, so LMIs at the `2^k` vertices of the box hold on the whole box.

use super::certificate::value_working;
use super::error::SdpError;
use super::features::AffineDynamics;
use super::options::SdpOptions;
use super::setup::Setup;
use nalgebra::{DMatrix, DVector};

/// One box parameter: which matrix it enters and its contribution at `+1`.
#[derive(Clone, Debug)]
pub(super) struct Param {
    label: String,
    group: Group,
    matrix: DMatrix<f64>,
    /// The feature it multiplies (none: the constant part of a Christoffel slice).
    #[cfg_attr(not(test), expect(dead_code, reason = "read by the tests' `parameters_of`"))]
    feature: Option<usize>,
    /// The velocity coordinate `j` it multiplies and its half-width (Coriolis groups only).
    #[cfg_attr(not(test), expect(dead_code, reason = "read by the tests' `parameters_of`"))]
    velocity: Option<(usize, f64)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Group {
    Mass,
    /// `C(θ, θ̇_d)`: in `e` and, through `C(θ, θ̇) = C(θ, θ̇_d) + C(θ, Δθ̇)`, in `V̇`'s cubic term
    /// (one parameter for both, so the two are never at different values).
    CoriolisDesired,
    /// `C(θ, Δθ̇)`: the rest of `C(θ, θ̇)` in `V̇`'s cubic term.
    CoriolisError,
    Gradient,
    /// The mean remainder slope `κ̄_i` of a nonlinear spring over `[δ_d, δ]` (`springs.rs`): part
    /// of `Ḡ`.
    Spring,
    /// `(κ̄_i − k̃'(δ_d))δ̇_d,i`, the rate term of the spring's energy in `V` (`springs.rs`).
    SpringRate,
}

/// The matrices of one vertex (working coordinates).
#[derive(Clone, Debug)]
pub(super) struct Vertex {
    /// `M`.
    pub(super) mass: DMatrix<f64>,
    /// `C(θ, θ̇)`.
    pub(super) coriolis_actual: DMatrix<f64>,
    /// `C(θ, θ̇_d)`.
    pub(super) coriolis_desired: DMatrix<f64>,
    /// `Ḡ`, the mean `∇r̄`.
    pub(super) gradient: DMatrix<f64>,
    /// The nonlinear springs' part `Σκ̄_j b_jb_jᵀ` of `Ḡ` (its `μ` term cancels against the springs'
    /// energy in `V`).
    pub(super) spring: DMatrix<f64>,
    /// `Σ_j (κ̄_j − k̃'_j(δ_d))δ̇_d,j b_jb_jᵀ`: `μ` times it enters `V̇`'s `ΔθΔθ` block.
    pub(super) spring_rate: DMatrix<f64>,
}

/// Everything fixed during one SDP.
#[derive(Debug)]
pub(super) struct Problem {
    /// `n = 2m`.
    pub(super) n: usize,
    /// `P = R + BK_pBᵀ`.
    pub(super) p: DMatrix<f64>,
    /// `D_v = D_0 + BK_vBᵀ`.
    pub(super) dv: DMatrix<f64>,
    /// `s_g` (1: FF7 and rigid; 0: FF8).
    pub(super) gradient_weight: f64,
    /// The vertex matrices.
    pub(super) vertices: Vec<Vertex>,
    /// The box parameters (for [`Problem::at`]).
    pub(super) params: Vec<Param>,
    /// The constant parts `M_0`, `∇r̄_0` (with the springs' sector centres) and that centre part
    /// alone, the parameters add to.
    pub(super) constants: (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
    /// `Σ_j m_lo,j b_jb_jᵀ`, `Σ_j m_hi,j b_jb_jᵀ` (`m` the remainder slope range): the springs'
    /// energy in `V` lies between `½Δθᵀ(·)Δθ` of the two.
    pub(super) spring_bounds: (DMatrix<f64>, DMatrix<f64>),
    /// The springs' energy term `Σ_j B_j` at `t = 0` (`springs.rs`).
    pub(super) initial_spring_energy: f64,
    /// Distinct `M` vertices (for `H`).
    pub(super) mass_vertices: Vec<DMatrix<f64>>,
    /// `w̄`.
    pub(super) disturbance: DVector<f64>,
    /// `L`: picks `Δθ_l` out of `z`.
    pub(super) link: DMatrix<f64>,
    /// `F`: the region is `‖Fz‖ ≤ 1` (none when `C` depends on no velocity).
    pub(super) region: Option<DMatrix<f64>>,
    /// `M(θ(0))`, `Δθ(0)`, `Δθ̇(0)`.
    pub(super) initial: (DMatrix<f64>, DVector<f64>, DVector<f64>),
    /// The nonlinear springs' sectors (for the derived deflection bounds).
    pub(super) springs: Vec<super::springs::SpringSector>,
}

/// Decision variables: `Q` (upper triangle), `Π` (all entries), `μ`, `λ`, `ℓ`.
#[derive(Clone, Debug)]
pub(super) struct Decision {
    /// `Q`.
    pub(super) q: DMatrix<f64>,
    /// `Π`.
    pub(super) pi: DMatrix<f64>,
    /// Kinetic weight `μ > 0` (`V/μ` is in the paper's family; `μ` makes it scale-free).
    pub(super) mu: f64,
    /// `λ`.
    pub(super) lambda: DVector<f64>,
    /// The level `ℓ`.
    pub(super) level: f64,
}

impl Problem {
    /// The vertex problem of `setup` for region half-widths `region`, and the labels of the
    /// box parameters.
    pub(super) fn new(setup: &Setup, region: &[f64], options: &SdpOptions) -> Result<(Self, Vec<String>), SdpError> {
        let Setup { n, dynamics, labels, coupled, gradient_weight, .. } = setup;
        let (n, gradient_weight) = (*n, *gradient_weight);
        let velocity_box = &setup.velocity_box;
        // |Δθ̇_j| ≤ γ_j on the region; C is linear in its velocity argument.
        let error_box: Vec<f64> = (0..n).map(|j| if coupled.contains(&j) { region[j] } else { 0.0 }).collect();
        let desired_box: Vec<f64> = (0..n).map(|j| if coupled.contains(&j) { velocity_box[j] } else { 0.0 }).collect();
        let mut params: Vec<Param> = dynamics
            .mass
            .terms
            .iter()
            .map(|(f, a)| Param {
                label: format!("M: {} ∈ ±1", labels[*f]),
                group: Group::Mass,
                matrix: a.clone(),
                feature: Some(*f),
                velocity: None,
            })
            .collect();
        params.extend(vertex_params(dynamics, &desired_box, Group::CoriolisDesired, labels));
        params.extend(vertex_params(dynamics, &error_box, Group::CoriolisError, labels));
        if gradient_weight > 0.0 {
            params.extend(dynamics.rbar_gradient.terms.iter().map(|(f, a)| Param {
                label: format!("∇r̄: {} ∈ ±1", labels[*f]),
                group: Group::Gradient,
                matrix: a.clone(),
                feature: Some(*f),
                velocity: None,
            }));
        }
        let mut gradient_constant = dynamics.rbar_gradient.constant.clone();
        let mut spring_constant = DMatrix::zeros(n, n);
        let mut spring_bounds = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        for sector in setup.energy_springs() {
            let j = sector.joint;
            let m = n / 2;
            let form = setup.coordinates.form(&sector.deflection_form(m, 1.0 / setup.coordinates.scale[m + j]));
            let (lo, hi) = sector.remainder_slope_range();
            spring_constant += &form * (0.5 * (lo + hi));
            spring_bounds.0 += &form * lo;
            spring_bounds.1 += &form * hi;
            if hi > lo {
                params.push(Param {
                    label: format!("κ̄{} ∈ [{lo:.4e}, {hi:.4e}] N·m/rad", j + 1),
                    group: Group::Spring,
                    matrix: &form * (0.5 * (hi - lo)),
                    feature: None,
                    velocity: None,
                });
                let rate = (hi - lo) * sector.desired_deflection_rate_rad_per_s;
                if rate > 0.0 {
                    params.push(Param {
                        label: format!("(κ̄{0} − k̃'(δ_d))δ̇_d{0} ∈ ±{rate:.4e} N·m/(rad·s)", j + 1),
                        group: Group::SpringRate,
                        matrix: form * rate,
                        feature: None,
                        velocity: None,
                    });
                }
            }
        }
        gradient_constant += &spring_constant;
        if params.len() > options.max_parameters {
            return Err(SdpError::TooManyVertices { parameters: params.len(), limit: options.max_parameters });
        }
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
        let mut problem = Problem {
            n,
            p: setup.p.clone(),
            dv: setup.dv.clone(),
            gradient_weight,
            vertices: Vec::new(),
            params: params.clone(),
            constants: (dynamics.mass.constant.clone(), gradient_constant, spring_constant),
            spring_bounds,
            initial_spring_energy: setup.initial_spring_energy,
            mass_vertices,
            disturbance: setup.w_bar.clone(),
            link: setup.link.clone(),
            region: region_matrix,
            initial: setup.initial_w.clone(),
            springs: setup.springs.clone(),
        };
        problem.vertices = (0..1usize << params.len())
            .map(|bits| {
                let signs: Vec<f64> = (0..params.len()).map(|i| if bits >> i & 1 == 1 { 1.0 } else { -1.0 }).collect();
                problem.at(&signs)
            })
            .collect();
        Ok((problem, params.into_iter().map(|p| p.label).collect()))
    }

    /// The parameter values of a state: features `phi` at `θ`, `phi_gradient` for `Ḡ` (the
    /// features' means over the segment `θ_d + sΔθ`), desired and error velocities (working
    /// coordinates). Inside the box (`|s_i| ≤ 1`) exactly when the state meets the hypotheses.
    #[cfg(test)]
    pub(super) fn parameters_of(
        &self,
        phi: &[f64],
        phi_gradient: &[f64],
        desired_velocity: &[f64],
        error_velocity: &[f64],
    ) -> Vec<f64> {
        self.params
            .iter()
            .map(|p| {
                let feature = |values: &[f64]| p.feature.map_or(1.0, |f| values[f]);
                let velocity = |values: &[f64]| p.velocity.map_or(1.0, |(j, half)| values[j] / half);
                match p.group {
                    Group::Mass => feature(phi),
                    Group::Gradient => feature(phi_gradient),
                    Group::CoriolisDesired => feature(phi) * velocity(desired_velocity),
                    Group::CoriolisError => feature(phi) * velocity(error_velocity),
                    // Linear springs only in the tests that call this.
                    Group::Spring | Group::SpringRate => f64::NAN,
                }
            })
            .collect()
    }

    /// The matrices at the point `s` of the parameter box (a vertex when every `s_i = ±1`).
    pub(super) fn at(&self, s: &[f64]) -> Vertex {
        point(&self.constants, &self.params, self.n, s)
    }

    /// `K(p) = [P + s_gḠ, C(θ,θ̇) + C(θ,θ̇_d) + D_v]` at vertex `v`: the error system is
    /// `MΔθ̈ = w − Kz`.
    pub(super) fn error_gain(&self, v: &Vertex) -> DMatrix<f64> {
        let n = self.n;
        let mut k = DMatrix::zeros(n, 2 * n);
        k.view_mut((0, 0), (n, n)).copy_from(&(&self.p + &v.gradient * self.gradient_weight));
        k.view_mut((0, n), (n, n)).copy_from(&(&v.coriolis_actual + &v.coriolis_desired + &self.dv));
        k
    }

    /// `H(θ)` with `V = ½zᵀHz` at `M(θ) = mass`.
    pub(super) fn hessian(d: &Decision, mass: &DMatrix<f64>) -> DMatrix<f64> {
        let n = mass.nrows();
        let mut h = DMatrix::zeros(2 * n, 2 * n);
        let cross = mass * &d.pi;
        h.view_mut((0, 0), (n, n)).copy_from(&d.q);
        h.view_mut((n, 0), (n, n)).copy_from(&cross);
        h.view_mut((0, n), (n, n)).copy_from(&cross.transpose());
        h.view_mut((n, n), (n, n)).copy_from(&(mass * d.mu));
        h
    }

    /// `H` with the springs' energy at its lower bound: `V ≥ ½zᵀ(this)z` (`springs.rs`; `H` itself
    /// without nonlinear springs).
    pub(super) fn lower_hessian(&self, d: &Decision, mass: &DMatrix<f64>) -> DMatrix<f64> {
        let mut h = Self::hessian(d, mass);
        let n = self.n;
        let mut block = h.view((0, 0), (n, n)).clone_owned();
        block += &self.spring_bounds.0 * d.mu;
        h.view_mut((0, 0), (n, n)).copy_from(&block);
        h
    }

    /// `[[S + (σ/2)H, ½[Πᵀ; I]], [·, −Λ]]` at vertex `v` (with nonlinear springs, `H` at the
    /// springs' energy's upper bound and their `μ` terms as in `springs.rs`).
    pub(super) fn dissipation(&self, d: &Decision, v: &Vertex, sigma: f64, lambda_scale: f64) -> DMatrix<f64> {
        let n = self.n;
        let sym = |a: &DMatrix<f64>| (a + a.transpose()) * 0.5;
        let pit = d.pi.transpose();
        let g = &v.gradient * self.gradient_weight;
        let mu = d.mu;
        let a11 = -(&pit * &self.p) - &pit * &g + &v.spring_rate * mu;
        // The springs' part of Ḡ in μΔθ̇ᵀe cancels against their energy's rate in V.
        let g_kinetic = &g - &v.spring * self.gradient_weight;
        let a12 = &d.q - &self.p * mu - &pit * &self.dv + &pit * v.coriolis_actual.transpose()
            - &pit * &v.coriolis_desired
            - g_kinetic.transpose() * mu;
        let a22 = &pit * &v.mass - (&self.dv + &v.coriolis_desired) * mu;
        let mut h = Self::hessian(d, &v.mass);
        let mut block = h.view((0, 0), (n, n)).clone_owned();
        block += &self.spring_bounds.1 * mu;
        h.view_mut((0, 0), (n, n)).copy_from(&block);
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

    /// `V(0)`.
    pub(super) fn initial_v(&self, d: &Decision) -> f64 {
        let (m, x, v) = &self.initial;
        value_working(&d.q, &d.pi, d.mu, m, x, v) + d.mu * self.initial_spring_energy
    }

    /// `V_∞ = Σλ_iw̄_i²/σ`.
    pub(super) fn ultimate_v(&self, d: &Decision, sigma: f64) -> f64 {
        d.lambda.iter().zip(self.disturbance.iter()).map(|(l, w)| l * w * w).sum::<f64>() / sigma
    }
}

/// The matrices at the point `s ∈ [−1, 1]^k` of the box of `params` (`constants`: `M_0`, `Ḡ_0`,
/// the springs' part of `Ḡ_0`).
fn point(
    (mass, gradient, spring): &(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
    params: &[Param],
    n: usize,
    s: &[f64],
) -> Vertex {
    let mut v = Vertex {
        mass: mass.clone(),
        coriolis_actual: DMatrix::zeros(n, n),
        coriolis_desired: DMatrix::zeros(n, n),
        gradient: gradient.clone(),
        spring: spring.clone(),
        spring_rate: DMatrix::zeros(n, n),
    };
    for (prm, &si) in params.iter().zip(s) {
        let step = &prm.matrix * si;
        match prm.group {
            Group::Mass => v.mass += step,
            Group::CoriolisDesired => {
                v.coriolis_actual += &step;
                v.coriolis_desired += step;
            }
            Group::CoriolisError => v.coriolis_actual += step,
            Group::Gradient => v.gradient += step,
            Group::Spring => {
                v.gradient += &step;
                v.spring += step;
            }
            Group::SpringRate => v.spring_rate += step,
        }
    }
    v
}

/// The parameters of `C(θ, a)` for velocities `|a_j| ≤ velocity_box[j]` (`a = θ̇_d` or `Δθ̇`,
/// by `group`): one per nonzero
/// constant part or feature term of each Christoffel slice.
fn vertex_params(dynamics: &AffineDynamics, velocity_box: &[f64], group: Group, labels: &[String]) -> Vec<Param> {
    let mut out = Vec::new();
    let tag = if group == Group::CoriolisError { "Δθ̇" } else { "θ̇_d" };
    for (j, slice) in dynamics.christoffel.iter().enumerate() {
        if velocity_box[j] == 0.0 {
            continue;
        }
        if slice.constant.amax() > 0.0 {
            out.push(Param {
                label: format!("{tag}{} ∈ ±{:.3}", j + 1, velocity_box[j]),
                group,
                matrix: &slice.constant * velocity_box[j],
                feature: None,
                velocity: Some((j, velocity_box[j])),
            });
        }
        for (f, a) in &slice.terms {
            out.push(Param {
                label: format!("{tag}{}·{} ∈ ±{:.3}", j + 1, labels[*f], velocity_box[j]),
                group,
                matrix: a * velocity_box[j],
                feature: Some(*f),
                velocity: Some((j, velocity_box[j])),
            });
        }
    }
    out
}
