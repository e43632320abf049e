//! A verified SDP certificate: its numbers, `V` and its envelope, and the initial error of the
//! run it is for.

use crate::coordinates::Coordinates;
use crate::error_system::FeedforwardKind;
use nalgebra::{DMatrix, DVector};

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

    /// The state of a run's row `tick` (its first, for the run's own `V(0)`).
    pub fn at(tick: &crate::ticks::Tick) -> Self {
        Self {
            configuration_rad: &tick.desired.angle + &tick.angle_error,
            angle_error: tick.angle_error.clone(),
            velocity_error: tick.velocity_error.clone(),
        }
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
    /// A spatial arm's multipliers `τ` of the cover's norm-bounded remainders (`lmi.rs`,
    /// `Margins`; empty for a planar arm).
    pub multipliers: Vec<f64>,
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
    /// Ultimate bound on each `|Δθ_l,i|`, rad: `sqrt(2V_∞ max_θ (LH(θ)⁻¹Lᵀ)_ii)` (at most the
    /// Euclidean bound; the maximum over `θ` is attained at a mass vertex, `H⁻¹` being convex).
    pub ultimate_joint_error_bound_rad: Vec<f64>,
    /// Bound on each `|Δθ_l,i|` for all `t ≥ 0`, rad (level `max(V(0), V_∞)`).
    pub joint_error_bound_rad: Vec<f64>,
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
    /// The nonlinear springs' stated deflection ranges and sectors (`springs.rs`; empty: every
    /// spring linear).
    pub springs: Vec<super::springs::SpringSector>,
    /// The sampled-data part of `disturbance_bound` (working coordinates, N·m).
    pub sampled_disturbance_bound: Vec<f64>,
    /// The motor-error hypotheses that part assumes (checked along the run).
    pub motor_error_hypotheses: super::sampled_terms::MotorErrorHypotheses,
    /// Whether those hypotheses are proven from the certified set (the fixed point of
    /// `derived.rs`) or only checked along the run.
    pub motor_error_basis: MotorErrorBasis,
    /// The desired-state suprema (`θ̇_d` box, `w̄`) are proven between the samples.
    pub time_suprema_proven: bool,
    /// Per joint, the bound `sup|u_ff| + K_pE + K_vΓ + δ̄` on `|u|` over the certified set, N·m
    /// (`derived.rs`; empty: not bounded — FF8, or `certify` alone).
    pub torque_bound_nm: Vec<f64>,
    /// `torque_bound_nm` is within every drive limit: saturation proven absent. Otherwise "no
    /// saturation" stays a hypothesis the run check tests.
    pub saturation_proven_absent: bool,
    /// The loop it is for.
    pub sampled_data: crate::sampled::SampledData,
    /// A priori (FF7, rigid) or a posteriori (FF8: its `θ̇_d` box and `w̄` come from the run).
    pub knowledge: crate::paper::constants::Knowledge,
    /// Seconds (fit, SDPs, verification).
    pub solve_time_s: f64,
    /// SDPs solved (Clarabel calls, vertex-generation rounds included).
    pub sdp_solves: usize,
    /// Where the time went (wall-clock seconds summed over candidates).
    pub profile: SdpProfile,
}

/// How the motor-error hypotheses `(E, Γ, A)` of the sampled-data term are established.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[expect(clippy::large_enum_variant, reason = "one per certificate, built once: boxing would buy nothing")]
pub enum MotorErrorBasis {
    /// Stated and checked at every row of the run (a posteriori), with why they are not derived.
    Checked {
        /// Why not derived (e.g. the fixed point did not close, or it was not attempted).
        reason: String,
    },
    /// Every hypothesis strictly above the bound derived from the certified set (a priori).
    Derived {
        /// The derived bounds `(E', Γ', A')`, motor side.
        derived: super::sampled_terms::MotorErrorBounds,
        /// Re-solves after the first search before it closed.
        iterations: usize,
        /// The hypotheses the first search took (the fraction rules of [`super::SdpOptions`]).
        started_from: super::sampled_terms::MotorErrorBounds,
    },
}

/// Why an SDP certificate is a posteriori: what of it relies on the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum BasisReason {
    /// FF8: its `θ̇_d` box and `w̄` are taken from the run's own ticks.
    OwnTicks,
    /// The desired-state suprema are over the time samples only (widened by a margin).
    TimeSamples,
    /// The sampled-data term's motor-error margins `(E, Γ, A)` are assumed and checked on the run.
    MotorMargins,
    /// The torque bound on the certified set exceeds a drive limit (or is not computed): "no
    /// saturation" is a hypothesis checked on the run.
    Saturation,
}

impl BasisReason {
    /// Tag in a basis column.
    pub fn tag(self) -> &'static str {
        match self {
            Self::OwnTicks => "own ticks",
            Self::TimeSamples => "time samples",
            Self::MotorMargins => "E,Γ,A",
            Self::Saturation => "no sat.",
        }
    }

    /// What the tag means (a legend).
    pub fn meaning(self) -> &'static str {
        match self {
            Self::OwnTicks => "FF8's θ̇_d box and w̄ are taken from the run's own ticks",
            Self::TimeSamples => "desired-state suprema over the time samples only, widened by a margin",
            Self::MotorMargins => {
                "the sampled-data term assumes motor-error margins |Δθ_m| ≤ E, |Δθ̇_m| ≤ Γ, |Δθ̈_m| ≤ A, checked on the run \
                 (the fixed point that derives them did not close)"
            }
            Self::Saturation => {
                "the torque bound sup|u_ff| + K_pE + K_vΓ + δ̄ on the certified set exceeds a drive limit: no saturation is \
                 checked on the run"
            }
        }
    }
}

/// Wall-clock seconds of one certification by phase (summed over candidates; with parallel
/// candidates the sums can exceed the elapsed time).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SdpProfile {
    /// Setup: applicability, the fit, `w̄`, the velocity box.
    pub setup_s: f64,
    /// Vertex problems and the solver's data (`A`, `b`, cones).
    pub assembly_s: f64,
    /// Clarabel.
    pub clarabel_s: f64,
    /// The exact re-verification of every candidate (and the vertex-generation checks).
    pub verify_s: f64,
    /// `σ` candidates tried (each verified exactly at every vertex when the solver returns one).
    pub candidates: usize,
    /// Interior-point iterations, summed over every Clarabel call.
    pub clarabel_iterations: usize,
    /// Largest vertex working set posed to Clarabel.
    pub largest_working_set: usize,
}

impl SdpCertificate {
    /// What of this certificate relies on the run (empty: a priori), from its fields: FF8's
    /// knowledge, unproven time suprema, motor-error hypotheses not derived.
    pub fn basis_reasons(&self) -> Vec<BasisReason> {
        let mut out = Vec::new();
        if self.knowledge == crate::paper::constants::Knowledge::APosteriori {
            out.push(BasisReason::OwnTicks);
        }
        if !self.time_suprema_proven {
            out.push(BasisReason::TimeSamples);
        }
        if matches!(self.motor_error_basis, MotorErrorBasis::Checked { .. }) {
            out.push(BasisReason::MotorMargins);
        }
        if !self.saturation_proven_absent {
            out.push(BasisReason::Saturation);
        }
        out
    }

    /// `a priori` or `a posteriori (tags)`: the one label every printer uses.
    pub fn basis_label(&self) -> String {
        let reasons = self.basis_reasons();
        if reasons.is_empty() {
            crate::paper::constants::Knowledge::APriori.label().into()
        } else {
            let tags: Vec<&str> = reasons.iter().map(|r| r.tag()).collect();
            format!("{} ({})", crate::paper::constants::Knowledge::APosteriori.label(), tags.join("; "))
        }
    }

    /// `Q` as a matrix.
    pub(super) fn q_matrix(&self) -> DMatrix<f64> {
        let n = self.q.len();
        DMatrix::from_fn(n, n, |r, c| self.q[r][c])
    }

    /// `Π` as a matrix.
    pub(super) fn pi_matrix(&self) -> DMatrix<f64> {
        let n = self.pi.len();
        DMatrix::from_fn(n, n, |r, c| self.pi[r][c])
    }

    /// The quadratic part of `V` (all of it with linear springs) at an error state given in plant
    /// (motor-side) coordinates: `mass = M(θ)`, `dq = Δθ`,
    /// `dqd = Δθ̇`.
    pub fn value(&self, mass: &DMatrix<f64>, dq: &DVector<f64>, dqd: &DVector<f64>) -> f64 {
        let (x, v, m) =
            (self.coordinates.displacement(dq), self.coordinates.displacement(dqd), self.coordinates.form(mass));
        value_working(&self.q_matrix(), &self.pi_matrix(), self.kinetic_weight, &m, &x, &v)
    }

    /// `V` at `tick`: [`Self::value`] plus `μ` times the nonlinear springs' energy term
    /// (`springs.rs`; FF7 and rigid, whose `V` holds it).
    pub fn value_at<const M: usize>(
        &self,
        system: &crate::error_system::ErrorSystem<'_, M>,
        tick: &crate::ticks::Tick,
    ) -> f64 {
        let quadratic = self.value(&tick.mass, &tick.angle_error, &tick.velocity_error);
        if self.feedforward == crate::error_system::FeedforwardKind::Ff8 || self.springs.is_empty() {
            return quadratic;
        }
        quadratic
            + self.kinetic_weight
                * super::springs::spring_energy_sum(
                    system,
                    &self.springs,
                    tick.desired.angle.as_slice(),
                    tick.angle_error.as_slice(),
                )
    }

    /// The envelope `e^{−σt}(V(0) − V_∞) + V_∞`.
    pub fn envelope(&self, t_s: f64) -> f64 {
        (-self.sigma_per_s * t_s).exp() * (self.initial_v - self.ultimate_v) + self.ultimate_v
    }
}

/// `V` in working coordinates: `x = Δθ'`, `v = Δθ̇'`, `m = M(θ)'`.
pub(super) fn value_working(
    q: &DMatrix<f64>,
    pi: &DMatrix<f64>,
    mu: f64,
    m: &DMatrix<f64>,
    x: &DVector<f64>,
    v: &DVector<f64>,
) -> f64 {
    0.5 * x.dot(&(q * x)) + (pi * x).dot(&(m * v)) + 0.5 * mu * v.dot(&(m * v))
}
