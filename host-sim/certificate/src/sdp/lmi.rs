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

/// `M_0`, `Ḡ_0` and the springs' part of `Ḡ_0` (the constants the box parameters add to).
type Constants = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);

/// The two ends of the springs' energy form ([`Problem::spring_bounds`]).
type SpringBounds = (DMatrix<f64>, DMatrix<f64>);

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
    /// The norm bounds on what the matrices above leave out (a box of the spatial cover; zero for
    /// the planar vertices, which are exact).
    pub(super) margins: Margins,
}

/// Norm bounds on the configuration remainders of one vertex of a cover box (`cover.rs`):
/// `‖M(θ) − M‖ ≤ ε_M`, `‖C(θ,θ̇_d) − C_d‖ ≤ ε_d`, `‖C(θ,Δθ̇) − C_e‖ ≤ ε_e`, `‖Ḡ − G‖ ≤ ε_G`, every
/// remainder `E` acting on the link rows only (`S_lᵀES_l`); and the nonlinear springs' mean slopes
/// `κ̄_j` about their sector centres, `|κ̄_j − κ_c,j| ≤ h_j` ([`Problem::spring_rows`]).
///
/// **How they enter** (norm-bounded uncertainty, Petersen's lemma). Each remainder adds to `zᵀLz`
/// (the dissipation matrix of [`Problem::dissipation`]) a term `(A_i z)ᵀE_i(B_i z)` with `A_i`
/// affine in the decision and `B_i` constant ([`Problem::uncertainties`]): `M` in `ΠᵀM` and the
/// `σH` term, `A = S_l[σΠ, Π + ½σμI]`, `B = [0, S_l]`; `C_e` and the first `C_d` in
/// `ΠᵀC(θ,θ̇)ᵀ`, `A = S_l[Π, 0]`, `B = [0, S_l]` (`ε_e + ε_d`); `C_d` in `−ΠᵀC(θ,θ̇_d)` and
/// `−μC(θ,θ̇_d)`, `A = S_l[Π, μI]`, `B = [0, S_l]`; `Ḡ` in `−s_gΠᵀḠ`, `−s_gμḠᵀ`, `A = S_l[Π, μI]`,
/// `B = [S_l, 0]`; spring `j` in `−s_gΠᵀḠ`, `A = f_jᵀ[Π, 0]`, `B = f_jᵀ[I, 0]` (`F_j = f_jf_jᵀ`;
/// its `μ` term cancels). Since `(Az)ᵀE(Bz) ≤ ε‖Az‖‖Bz‖ ≤ ‖Az‖²/(4τ) + τε²‖Bz‖²` for any
/// `τ > 0`, `L + Σ_i (τ_iε_i²B_iᵀB_i + A_iᵀA_i/(4τ_i)) ⪯ 0` (by a Schur complement an LMI in the
/// decision and `τ`) implies the dissipation inequality at every configuration of the box. The
/// springs' energy-rate term is added at its worst sign. Likewise
/// `H(θ) ⪰ H(c_k) − τ_Hε_M²BᵀB − AᵀA/(4τ_H)` with `A = S_l[2Π, μI]`, `B = [0, S_l]`
/// ([`Problem::lower_hessian`]). The multipliers `τ` are decision variables shared by every box,
/// stated in the certificate and used by every check.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Margins {
    /// `ε_M`.
    pub(super) mass: f64,
    /// `ε_d`.
    pub(super) desired_coriolis: f64,
    /// `ε_e`.
    pub(super) error_coriolis: f64,
    /// `ε_G`.
    pub(super) gradient: f64,
    /// `Σ_j h_j ‖F_j‖` (for the derived acceleration bound only).
    pub(super) spring: f64,
}

/// The multipliers `τ` of [`Margins`], in [`Decision::multipliers`].
pub(super) mod tau {
    /// `M` in the dissipation LMI.
    pub(in super::super) const MASS: usize = 0;
    /// `C_e` and `C_d` in `ΠᵀC(θ,θ̇)ᵀ`.
    pub(in super::super) const CORIOLIS: usize = 1;
    /// `C_d` in `−ΠᵀC(θ,θ̇_d)`, `−μC(θ,θ̇_d)`.
    pub(in super::super) const DESIRED_CORIOLIS: usize = 2;
    /// `Ḡ`.
    pub(in super::super) const GRADIENT: usize = 3;
    /// `M` in `H`.
    pub(in super::super) const HESSIAN: usize = 4;
    /// Spring `j`: `SPRINGS + j`.
    pub(in super::super) const SPRINGS: usize = 5;
}

impl Margins {
    pub(super) fn is_zero(&self) -> bool {
        *self == Self::default()
    }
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
    /// Distinct `M` vertices (for `H`), each with its remainder bound `ε_M` (0: exact).
    pub(super) mass_vertices: Vec<(DMatrix<f64>, f64)>,
    /// A spatial cover's springs: `f_j` (`F_j = f_jf_jᵀ`, working coordinates), the half-width
    /// `h_j` of `κ̄_j` about its sector centre, and the energy-rate bound `(κ_hi − κ_lo)sup|δ̇_d|`
    /// ([`Margins`]; empty for planar vertices, whose springs are box parameters).
    pub(super) spring_rows: Vec<(DVector<f64>, f64, f64)>,
    /// Number of multipliers `τ` ([`tau`]; 0 for planar vertices).
    pub(super) multipliers: usize,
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
    /// The multipliers `τ > 0` of a spatial cover ([`Margins`], [`tau`]; empty otherwise).
    pub(super) multipliers: Vec<f64>,
}

impl Decision {
    /// The decision `certificate` states (level 0: the checks recompute it).
    pub(super) fn of(certificate: &super::certificate::SdpCertificate) -> Self {
        Self {
            q: certificate.q_matrix(),
            pi: certificate.pi_matrix(),
            mu: certificate.kinetic_weight,
            lambda: DVector::from_column_slice(&certificate.lambda),
            level: 0.0,
            multipliers: certificate.multipliers.clone(),
        }
    }
}

impl Problem {
    /// The vertex problem of `setup` for region half-widths `region`, and the labels of the
    /// box parameters.
    pub(super) fn new(setup: &Setup, region: &[f64], options: &SdpOptions) -> Result<(Self, Vec<String>), SdpError> {
        if let Some(cover) = &setup.cover {
            return Self::cover(setup, cover, region, options);
        }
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
        let (springs, spring_constant, spring_bounds) = spring_params(setup);
        params.extend(springs);
        let mut gradient_constant = dynamics.rbar_gradient.constant.clone();
        gradient_constant += &spring_constant;
        if params.len() > options.max_parameters {
            return Err(SdpError::TooManyVertices { parameters: params.len(), limit: options.max_parameters });
        }
        let mass_params: Vec<&Param> = params.iter().filter(|p| p.group == Group::Mass).collect();
        let mass_vertices: Vec<(DMatrix<f64>, f64)> = (0..1usize << mass_params.len())
            .map(|bits| {
                let m = mass_params.iter().enumerate().fold(dynamics.mass.constant.clone(), |acc, (i, prm)| {
                    acc + &prm.matrix * if bits >> i & 1 == 1 { 1.0 } else { -1.0 }
                });
                (m, 0.0)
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
            spring_rows: Vec::new(),
            multipliers: 0,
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

    /// The problem of a spatial arm's cover (`cover.rs`): per box, the vertices of its
    /// `C(c_k, Δθ̇)` box (`|Δθ̇_j| ≤ γ_j`, `j` coupled) and of the springs' parameters, each with
    /// the box's [`Margins`]; `C(c_k, v_k)` is fixed in each box.
    fn cover(
        setup: &Setup,
        cover: &super::cover::Cover,
        region: &[f64],
        options: &SdpOptions,
    ) -> Result<(Self, Vec<String>), SdpError> {
        let n = setup.n;
        let (springs, spring_constant, spring_bounds) = spring_params(setup);
        // The springs' parameters as norm-bounded remainders (their matrices are `±` half-width
        // times `F_j`), not as vertices: every box would have `2^(2·springs)` times as many.
        let spring_rows = super::springs::rank_one_rows(&setup.coordinates, setup.energy_springs(), n);
        let spring_margin: f64 = spring_rows.iter().map(|(f, h, _)| h * f.norm_squared()).sum();
        let per_box = setup.coupled.len();
        if per_box > options.max_parameters {
            return Err(SdpError::TooManyVertices { parameters: per_box, limit: options.max_parameters });
        }
        let mut vertices = Vec::new();
        let mut mass_vertices = Vec::new();
        let mut first: Option<(Vec<Param>, Constants)> = None;
        for b in &cover.boxes {
            let params: Vec<Param> = setup
                .coupled
                .iter()
                .map(|&j| Param {
                    label: format!("Δθ̇{} ∈ ±{:.3} (per box: C^({0})(c_k))", j + 1, region[j]),
                    group: Group::CoriolisError,
                    matrix: &b.slices[j] * region[j],
                    feature: None,
                    velocity: Some((j, region[j])),
                })
                .collect();
            let desired = (0..n).fold(DMatrix::zeros(n, n), |acc, j| acc + &b.slices[j] * b.desired_velocity[j]);
            let margins = Margins {
                mass: b.mass_margin,
                desired_coriolis: b.desired_coriolis_margin,
                error_coriolis: setup.coupled.iter().map(|&j| region[j] * b.slice_margin[j]).sum(),
                gradient: if setup.gradient_weight > 0.0 { b.gradient_margin } else { 0.0 },
                spring: spring_margin,
            };
            let constants = (b.mass.clone(), &b.gradient + &spring_constant, spring_constant.clone());
            for bits in 0..1usize << params.len() {
                let signs: Vec<f64> = (0..params.len()).map(|i| if bits >> i & 1 == 1 { 1.0 } else { -1.0 }).collect();
                let mut v = point(&constants, &params, n, &signs);
                v.coriolis_actual += &desired;
                v.coriolis_desired += &desired;
                v.margins = margins;
                vertices.push(v);
            }
            mass_vertices.push((b.mass.clone(), b.mass_margin));
            first.get_or_insert((params, constants));
        }
        let (params, constants) = first.ok_or_else(|| SdpError::Unsupported("no desired-state samples".into()))?;
        let region_matrix = (!setup.coupled.is_empty()).then(|| {
            DMatrix::from_fn(setup.coupled.len(), 2 * n, |r, c| {
                if c == n + setup.coupled[r] { 1.0 / region[setup.coupled[r]] } else { 0.0 }
            })
        });
        let mut labels: Vec<String> = params.iter().map(|p| p.label.clone()).collect();
        labels.extend(springs.iter().map(|p| format!("{} (norm-bounded, a multiplier τ; not a vertex)", p.label)));
        let problem = Problem {
            n,
            p: setup.p.clone(),
            dv: setup.dv.clone(),
            gradient_weight: setup.gradient_weight,
            vertices,
            params,
            constants,
            spring_bounds,
            initial_spring_energy: setup.initial_spring_energy,
            mass_vertices,
            multipliers: tau::SPRINGS + spring_rows.len(),
            spring_rows,
            disturbance: setup.w_bar.clone(),
            link: setup.link.clone(),
            region: region_matrix,
            initial: setup.initial_w.clone(),
            springs: setup.springs.clone(),
        };
        Ok((problem, labels))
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
    ///
    /// At a cover box (`mass_margin = ε_M > 0`), less `τ_Hε_M²BᵀB + AᵀA/(4τ_H)`, `A = S_l[2Π, μI]`,
    /// `B = [0, S_l]`: a lower bound on `H(θ)` at every configuration of the box ([`Margins`]).
    pub(super) fn lower_hessian(&self, d: &Decision, mass: &DMatrix<f64>, mass_margin: f64) -> DMatrix<f64> {
        let mut h = self.lower_hessian_at_centre(d, mass);
        if mass_margin > 0.0 {
            let (a, b) = self.hessian_uncertainty(d);
            let t = d.multipliers[tau::HESSIAN];
            h -= b.transpose() * &b * (t * mass_margin * mass_margin) + a.transpose() * &a / (4.0 * t);
        }
        h
    }

    /// `H(c_k)` with the springs' energy at its lower bound (no configuration remainder).
    pub(super) fn lower_hessian_at_centre(&self, d: &Decision, mass: &DMatrix<f64>) -> DMatrix<f64> {
        let mut h = Self::hessian(d, mass);
        let n = self.n;
        let mut block = h.view((0, 0), (n, n)).clone_owned();
        block += &self.spring_bounds.0 * d.mu;
        h.view_mut((0, 0), (n, n)).copy_from(&block);
        h
    }

    /// `(A, B)` of `M`'s remainder in `H` ([`Margins`]): `A = S_l[2Π, μI]`, `B = [0, S_l]`.
    pub(super) fn hessian_uncertainty(&self, d: &Decision) -> (DMatrix<f64>, DMatrix<f64>) {
        let (n, m) = (self.n, self.n / 2);
        let a = DMatrix::from_fn(m, 2 * n, |r, c| {
            if c < n {
                2.0 * d.pi[(r, c)]
            } else if c - n == r {
                d.mu
            } else {
                0.0
            }
        });
        let b = DMatrix::from_fn(m, 2 * n, |r, c| if c == n + r { 1.0 } else { 0.0 });
        (a, b)
    }

    /// The remainders of vertex `v` as `(A_i, B_i, ε_i, τ index)` ([`Margins`]); `A_i`, `B_i` act
    /// on `z = (Δθ, Δθ̇)`.
    pub(super) fn uncertainties(
        &self,
        d: &Decision,
        v: &Vertex,
        sigma: f64,
    ) -> Vec<(DMatrix<f64>, DMatrix<f64>, f64, usize)> {
        let (n, m) = (self.n, self.n / 2);
        let mu = d.mu;
        // S_l[xΠ, yΠ + wI]: x S_lΠΔθ + y S_lΠΔθ̇ + w S_lΔθ̇.
        let decision_side = |x: f64, y: f64, w: f64| {
            DMatrix::from_fn(m, 2 * n, |r, c| {
                if c < n { x * d.pi[(r, c)] } else { y * d.pi[(r, c - n)] + if c - n == r { w } else { 0.0 } }
            })
        };
        // S_l[Π, μI]: S_l(ΠΔθ + μΔθ̇).
        let pi_mu = DMatrix::from_fn(m, 2 * n, |r, c| {
            if c < n {
                d.pi[(r, c)]
            } else if c - n == r {
                mu
            } else {
                0.0
            }
        });
        let link_rows = |offset: usize| DMatrix::from_fn(m, 2 * n, |r, c| if c == offset + r { 1.0 } else { 0.0 });
        let mg = &v.margins;
        let mut out = Vec::new();
        let mut push = |a: DMatrix<f64>, b: DMatrix<f64>, e: f64, t: usize| {
            if e > 0.0 {
                out.push((a, b, e, t));
            }
        };
        push(decision_side(sigma, 1.0, 0.5 * sigma * mu), link_rows(n), mg.mass, tau::MASS);
        push(decision_side(1.0, 0.0, 0.0), link_rows(n), mg.error_coriolis + mg.desired_coriolis, tau::CORIOLIS);
        push(pi_mu.clone(), link_rows(n), mg.desired_coriolis, tau::DESIRED_CORIOLIS);
        push(pi_mu, link_rows(0), self.gradient_weight * mg.gradient, tau::GRADIENT);
        if self.gradient_weight > 0.0 {
            for (j, (f, h, _)) in self.spring_rows.iter().enumerate() {
                let a = DMatrix::from_fn(1, 2 * n, |_, c| if c < n { f.dot(&d.pi.column(c)) } else { 0.0 });
                let b = DMatrix::from_fn(1, 2 * n, |_, c| if c < n { f[c] } else { 0.0 });
                push(a, b, *h, tau::SPRINGS + j);
            }
        }
        out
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
        for (f, _, rate) in &self.spring_rows {
            // The springs' energy rate at its worst sign (`μ(κ̄ − k̃'(δ_d))δ̇_d(f_jᵀΔθ)²`).
            let add = f * f.transpose() * (mu * rate * self.gradient_weight);
            let mut block = z.view((0, 0), (n, n)).clone_owned();
            block += add;
            z.view_mut((0, 0), (n, n)).copy_from(&block);
        }
        l.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&z);
        l.view_mut((0, 2 * n), (n, n)).copy_from(&(&d.pi.transpose() * 0.5));
        l.view_mut((2 * n, 0), (n, n)).copy_from(&(&d.pi * 0.5));
        for i in 0..n {
            l[(n + i, 2 * n + i)] = 0.5 * mu;
            l[(2 * n + i, n + i)] = 0.5 * mu;
            l[(2 * n + i, 2 * n + i)] = -lambda_scale * d.lambda[i];
        }
        if v.margins.is_zero() {
            return l;
        }
        // [[L + Σ τ_iε_i²B_iᵀB_i, ½A_iᵀ], [½A_i, −τ_iI]] (Schur complement of Margins).
        let terms = self.uncertainties(d, v, sigma);
        let extra: usize = terms.iter().map(|t| t.0.nrows()).sum();
        let mut out = DMatrix::zeros(3 * n + extra, 3 * n + extra);
        out.view_mut((0, 0), (3 * n, 3 * n)).copy_from(&l);
        let mut row = 3 * n;
        for (a, b, e, t) in terms {
            let t = d.multipliers[t];
            let bb = b.transpose() * &b * (t * e * e);
            let mut block = out.view((0, 0), (2 * n, 2 * n)).clone_owned();
            block += bb;
            out.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&block);
            let k = a.nrows();
            out.view_mut((row, 0), (k, 2 * n)).copy_from(&(&a * 0.5));
            out.view_mut((0, row), (2 * n, k)).copy_from(&(a.transpose() * 0.5));
            for i in 0..k {
                out[(row + i, row + i)] = -t;
            }
            row += k;
        }
        out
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
        margins: Margins::default(),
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

/// The nonlinear springs' parameters (`springs.rs`): per spring its mean remainder slope `κ̄` and
/// the rate term of its energy; the sector centres' part of `Ḡ` and the two ends of the springs'
/// energy form.
fn spring_params(setup: &Setup) -> (Vec<Param>, DMatrix<f64>, SpringBounds) {
    let n = setup.n;
    let mut params = Vec::new();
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
    (params, spring_constant, spring_bounds)
}
