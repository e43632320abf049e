//! A matrix-weighted Lyapunov certificate found by semidefinite programming and verified exactly.
//!
//! **Candidate.** `V = ½ΔθᵀQΔθ + ΔθᵀΠᵀM(θ)Δθ̇ + ½μΔθ̇ᵀM(θ)Δθ̇` — `μ` times the paper's `V_1`
//! (8.19) with `P + cD_v → Q/μ` and `cI → Π/μ`, `Q` symmetric, `Π` a full constant matrix, `μ > 0`
//! (the weight makes the family closed under scaling, so normalizing `V ≥ ½κ₀‖Δθ_l‖²` costs
//! nothing) — on the exact error system of [`crate::error_system`],
//! `MΔθ̈ + C(θ,θ̇)Δθ̇ + D_vΔθ̇ + PΔθ = e`.
//!
//! **Derivative.** With `Ṁ = C + Cᵀ` (Christoffel `C`, so `½Ṁ − C` is skew and
//! `ΔθᵀΠᵀ(Ṁ − C)Δθ̇ = ΔθᵀΠᵀCᵀΔθ̇`), `Π`, `Q`, `μ` constant, along the error system, exactly:
//!
//! `V̇ = Δθᵀ(Q − μP − ΠᵀD_v)Δθ̇ + Δθ̇ᵀ(ΠᵀM − μD_v)Δθ̇ − ΔθᵀΠᵀPΔθ + ΔθᵀΠᵀC(θ,θ̇)ᵀΔθ̇
//! + (ΠΔθ + μΔθ̇)ᵀe`
//!
//! (the unit test `dissipation_matrix_reproduces_v_dot_along_the_exact_motion` checks this, with
//! the structure of `e` below, against a finite difference of `V` along simulated motion).
//!
//! **Structure of `e`** (Section 8.3.1, sharpened). With `C(θ,a)b = C(θ,b)a` (Christoffel symbols
//! are symmetric) and the integral mean value `r̄(θ) − r̄(θ_d) = ḠΔθ`, `Ḡ = ∫₀¹∇r̄(θ_d + sΔθ)ds`:
//!
//! `e = w − C(θ,θ̇_d)Δθ̇ − s_g ḠΔθ`,  `w = −Mθ̈_d − C(θ,θ̇_d)θ̇_d − D_0θ̇_d − D_1(θ̇) [− r̄(θ_d) − Rθ_d]`,
//!
//! `s_g = 1` for FF7 and the rigid baseline (the bracket for the rigid baseline only), `s_g = 0`
//! for FF8 (its `r̄` terms cancel). The `C(θ,θ̇_d)Δθ̇` and `ḠΔθ` parts enter the LMI as
//! structured terms, not as norms; only `w` is a disturbance, bounded per component
//! `|w_i| ≤ w̄_i` (a priori from the desired-state samples over every configuration, or over the
//! configurations within a stated link tube `|Δθ_l,i| ≤ T_i` of the desired one, whichever is
//! smaller, plus [`SdpOptions::disturbance_margin`]; the tube is a hypothesis of the fixed point in
//! `derived.rs`). `V̇`'s one cubic term `ΔθᵀΠᵀC(θ,θ̇)ᵀΔθ̇` is kept as a
//! structured term with `C(θ,θ̇) = C(θ,θ̇_d) + C(θ,Δθ̇)` (`C` is linear in its velocity
//! argument): `C(θ,θ̇_d)` is **one** parameter set, shared with `e`'s `C(θ,θ̇_d)Δθ̇` (the two are
//! the same matrix at every instant, so they are never at different vertices), with `θ̇_d` in the
//! box `|θ̇_dj| ≤ sup|θ̇_dj|`; `C(θ,Δθ̇)` has its own set with `|Δθ̇_j| ≤ γ_j`, which holds on the
//! **region** `Σ_j (Δθ̇_j/γ_j)² ≤ 1` (link velocities): the paper's `γ_e` argument, made an LMI.
//!
//! **Configuration dependence.** For planar arms (parallel joint axes) `M(θ)`, each Christoffel
//! slice `C^(j)(θ)` (`C(θ,a) = Σ_j a_j C^(j)(θ)`) and `∇r̄(θ)` are affine in the features
//! `cos`, `sin` of the partial sums `θ_i + … + θ_k` of link angles ([`Parametrization::planar`]).
//! The affine forms are fitted by least squares and then **checked** at fresh random
//! configurations (rejected above [`SdpOptions::fit_tolerance`]: e.g. a spatial arm). Each
//! feature (and each product `θ̇_dj × feature`, `Δθ̇_j × feature` in `C`) is an independent
//! parameter in its range,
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
//! hypothesis holds for all time). The SDP minimizes `V_∞` (Clarabel); `σ` is searched (a walk
//! on a log grid from its middle towards smaller bounds, then a golden section) for the smallest
//! ultimate bound `sqrt(2V_∞/κ)` on `‖Δθ_l‖`, and the region factors likewise.
//!
//! **Verification.** Clarabel is solved with a margin (`σ(1+δ)` and `(1−δ)Λ`); afterwards every
//! vertex LMI is re-assembled from the returned `Q`, `Π`, `λ` at the nominal `σ` and its largest
//! eigenvalue (after a Jacobi congruence scaling) must be negative beyond rounding; `κ` and the
//! region level are recomputed exactly (Cholesky, eigenvalues) and `max(V(0), V_∞) ≤ ℓ` is checked
//! with those values. Only then is the result a certificate:
//! `V(t) ≤ e^{−σt}(V(0) − V_∞) + V_∞`, ultimate `‖Δθ_l‖ ≤ sqrt(2V_∞/κ)` and, per joint,
//! `|Δθ_l,i| ≤ sqrt(2V_∞ max_θ (LH(θ)⁻¹Lᵀ)_ii)` (Cauchy–Schwarz in the `H` inner product; the
//! maximum over the box is at a mass vertex since `H ↦ cᵀH⁻¹c` is convex and `H` affine). [`reverify`] repeats
//! the check from the certificate's numbers alone; [`check_sdp_run`] checks `V` against the
//! envelope and every hypothesis along a simulated run (a crossing with the hypotheses holding is
//! an error). The SDP is posed in scaled units (quasi-static deflection, `ω = sqrt(P_ii/M_ii)`):
//! positive congruences and scalings of each cone constraint, so equivalent.
//!
//! **What it does not do.** Only planar arms by default (others are rejected by the fit). The cover
//! of `cover.rs` takes any serial chain, but on rrr3 its remainders together leave the SDP
//! infeasible so far, so it is opt-in;
//! the quasi-static deflection `K⁻¹e_nom(t)` is not subtracted (the whole `w` is a disturbance);
//! static `K_v` only; the velocity region is a fixed grid of factors, not sized from the
//! certified set. The sampled-data term's motor-error hypotheses are derived from the certified
//! set by the fixed point of `derived.rs` when it closes (else checked along the run).
//!
//! **Assumptions** (listed in every certificate): the sampled loop of [`crate::LoopModel`] (the
//! hold, delay, quantization and rounding bounded in `w̄`'s motor rows by `sampled_terms.rs`,
//! under motor-error hypotheses derived from the certified set by `derived.rs`, or tested at every
//! row when its fixed point does not close), exact plant parameters, static `K_v`, no saturation
//! (proven on the certified set for FF7 and rigid by `derived.rs`), the controller's `R` the
//! springs' linear part and a nonlinear spring within its stated deflection range (`springs.rs`:
//! a sector parameter in `Ḡ`; the range derived with `E, Γ, A` when the fixed point closes), the desired-state suprema proven between samples (`time_bounds.rs`; FF8: over the
//! run's ticks, an a-posteriori bound), planar (affine-in-features) dynamics as checked by the fit.
//!
//! **Files.**
//! - `features.rs`: the trigonometric features and the checked affine fit of `M`, `C^(j)`, `∇r̄`.
//! - `cover.rs`: any serial chain's configurations along the desired path as boxes with derived
//!   Lipschitz remainders (opt-in, [`SdpOptions::configuration_cover`]; the remainders enter
//!   the LMIs as norm-bounded uncertainties, `lmi.rs`'s `Margins`).
//! - `time_bounds.rs`: the desired state's derivative bounds and the Lipschitz margins of `w̄`.
//! - `sampled_terms.rs`: the sampled-data part of `w̄` and its hypotheses.
//! - `setup.rs`: what every SDP of one certification shares (applicability, the fit, `w̄`, the
//!   velocity box, the matrices in working coordinates).
//! - `lmi.rs`: the vertices of the parameter box, the decision, the dissipation matrix.
//! - `solve.rs`: the SDP of one `σ` posed for Clarabel in scaled units.
//! - `verify.rs`: the exact, solver-independent check of a candidate, and [`reverify`].
//! - `search.rs`: the region-factor and `σ` search, [`certify`].
//! - `springs.rs`: a nonlinear spring's stated deflection range and the slope sector over it.
//! - `derived.rs`: the motor-error hypotheses proven by a fixed point around [`certify`]
//!   ([`certify_a_priori`]), and saturation proven absent.
//! - `check.rs`: the certificate along a simulated run, [`check_sdp_run`].
//! - `certificate.rs`, `options.rs`, `error.rs`: [`SdpCertificate`] and its `V`, [`SdpOptions`],
//!   [`SdpError`].
//! - `tests.rs`: the `V̇` identity behind the LMIs against the exact motion (needs the internals).

mod certificate;
mod check;
mod cover;
mod derived;
mod error;
mod features;
mod lmi;
mod options;
mod sampled_terms;
mod search;
mod setup;
mod solve;
mod springs;
mod time_bounds;
mod verify;

#[cfg(test)]
mod tests;

pub use certificate::{BasisReason, MotorErrorBasis, SdpCertificate, SdpInitial, SdpProfile};
pub use check::{SdpEnvelopeViolated, SdpRunCheck, check_sdp_run};
pub use derived::{certify_a_priori, derived_bounds, torque_needed};
pub use error::SdpError;
pub use features::{AffineDynamics, AffineMatrix, Feature, Parametrization, affine_dynamics, chain_affine_dynamics};
pub use options::SdpOptions;
pub use sampled_terms::{MotorErrorBounds, MotorErrorHypotheses};
pub use search::certify;
pub use setup::disturbance_and_velocity_bounds;
pub use springs::{SpringSector, deflection_rad};
pub use verify::reverify;
