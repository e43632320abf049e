//! The paper's certificate, faithfully: Proposition 8.1 (FF4 canonical, Christoffel `C`, PD
//! feedback) and the robustness argument of 8.1 with the FF7/FF8 bounds of 8.3.1.
//!
//! Corrections a careful reading needs (each has a test, in `paper/tests.rs` or in host-sim's
//! `tests/certificate_runs/paper.rs`):
//! - the lower bound of `V_1` is `α‖x‖²` with `α = min(α_1, α_2)` (the text drops the `α`);
//! - with `∇_{Δθ̇}V_1 = M(cΔθ + Δθ̇)` the `M⁻¹` of (8.6) cancels, so `ζ = 1 + c` (the NOTE
//!   opening 8.3), not `β/α_M`;
//! - for Christoffel `C`, `Ṁ − C_C = C_Cᵀ`, so (3.33) holds with `γ_C2 = γ_C` (not `γ_C + γ_D`);
//! - with gravity, `r̄ = g + …` when `R` is the springs' matrix, so `γ_R = sup‖∇g‖ ≠ 0`: FF7
//!   pays it in `χ`, FF8 does not;
//! - the local assumption `‖Δθ‖ ≤ γ_e` behind `γ_2` is itself established by sublevel-set
//!   invariance: `V̄ = max(V_2(0), ρ_2/σ_2) ≤ α_1 γ_e²`;
//! - Coulomb friction (absent from the paper's `e`) adds `‖F_c‖` to `ρ`;
//! - `‖e‖ ≤ a‖Δθ‖ + b‖Δθ̇‖ + ρ ≤ (a² + b²)^{1/2}‖x‖ + ρ` (Cauchy–Schwarz) gives `χ`.
//!
//! Choice of `c`, `γ_e` and the `ε`'s (the objective): among all choices meeting every
//! condition, minimize the ultimate bound on the link-angle error `‖Δθ_l‖`; if none does,
//! maximize the worst condition's margin (so the report says how far the best choice is).
//! `ε_2` minimizes `κ` and `ε_3` maximizes `γ` in closed form; `ε² = 2ε_m²` minimizes the
//! ultimate set `ρ_2/σ_2 = κ(ζρ/(γ − ζχ))²` (then `σ_2 = (γ − ζχ)/(2κ)`).

use super::constants::{BoundConstants, TrajectoryBounds};
use super::lyapunov::InitialV;
use crate::error_system::FeedforwardKind;

/// One condition `lhs < rhs` of the certificate.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Condition {
    /// What it is.
    pub name: &'static str,
    /// Left side.
    pub lhs: f64,
    /// Right side.
    pub rhs: f64,
}

impl Condition {
    /// `lhs < rhs`.
    pub fn holds(&self) -> bool {
        self.lhs < self.rhs
    }

    /// `log10(lhs/rhs)` when both are positive (how many decades it fails by; negative when it
    /// holds), `+∞`/`−∞` otherwise.
    pub fn decades(&self) -> f64 {
        if self.lhs > 0.0 && self.rhs > 0.0 {
            (self.lhs / self.rhs).log10()
        } else if self.holds() {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        }
    }
}

/// The perturbation bound `‖e‖ ≤ χ‖x‖ + ρ` (8.12) of a feedforward, 8.3.1 plus Coulomb.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PerturbationBound {
    /// Coefficient of `‖Δθ‖` (`γ_R` for FF7, 0 otherwise).
    pub angle_coefficient: f64,
    /// Coefficient of `‖Δθ̇‖` (`γ_C γ_d`).
    pub velocity_coefficient: f64,
    /// `χ = (a² + b²)^{1/2}`.
    pub chi: f64,
    /// `ρ = γ_M γ_dd + γ_C γ_d² + γ_D0 γ_d + ‖F_c‖` (+ `sup‖r̄‖ + sup‖Rθ_d‖` for the rigid baseline).
    pub rho: f64,
}

/// The perturbation bound for `kind`.
pub fn perturbation_bound(kind: FeedforwardKind, k: &BoundConstants, t: &TrajectoryBounds) -> PerturbationBound {
    let cfg = &k.configuration;
    let gamma_m = cfg.inertia_max.sup();
    let gamma_c = cfg.coriolis.sup();
    let (gd, gdd) = (t.velocity, t.acceleration);
    let angle_coefficient = match kind {
        FeedforwardKind::Ff7 => cfg.rbar_gradient(),
        FeedforwardKind::Ff8 | FeedforwardKind::Rigid => 0.0,
    };
    let velocity_coefficient = gamma_c * gd;
    let mut rho = gamma_m * gdd + gamma_c * gd * gd + k.gains.gamma_d0 * gd + k.gains.coulomb;
    if kind == FeedforwardKind::Rigid {
        // u_ff = 0: e = −(M θ̈_d + C θ̇_d + D_0 θ̇_d + D_1 + r̄(θ) + R θ_d).
        rho += cfg.rbar_max() + t.r_theta_d;
    }
    PerturbationBound {
        angle_coefficient,
        velocity_coefficient,
        chi: angle_coefficient.hypot(velocity_coefficient),
        rho,
    }
}

/// Everything the certificate computed at one choice of `c`, `γ_e`, `ε_1`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PaperCertificate {
    /// Coordinates of the norm bounds.
    pub coordinates: String,
    /// Feedforward.
    pub feedforward: FeedforwardKind,
    /// `c` of (8.19), 1/s.
    pub c: f64,
    /// `c_v` (8.24).
    pub c_v: f64,
    /// `c_2` (8.31).
    pub c_2: f64,
    /// `γ_e`: the assumed bound on `‖Δθ‖` (∞ when `γ_I = 0` makes it unnecessary).
    pub gamma_e: f64,
    /// `ε_1²`, `ε_2²`, `ε_3²`, `ε²`.
    pub epsilon_sq: [f64; 4],
    /// `α_1, α_2` and `α = min` (8.22)–(8.23).
    pub alpha: [f64; 3],
    /// `κ_1, κ_2, κ` (8.25)–(8.26).
    pub kappa: [f64; 3],
    /// `γ_I = γ_C2 = γ_C`.
    pub gamma_i: f64,
    /// `γ_1, γ_2, γ` (8.30)–(8.32).
    pub gamma: [f64; 3],
    /// `ζ = 1 + c`.
    pub zeta: f64,
    /// The perturbation bound.
    pub perturbation: PerturbationBound,
    /// `σ_2` (8.17), 1/s (≤ 0 when not certified).
    pub sigma_2: f64,
    /// `ρ_2` (8.18).
    pub rho_2: f64,
    /// `ε_m²`.
    pub epsilon_m_sq: f64,
    /// `V_2(0)`.
    pub initial_v: f64,
    /// `ρ_2/σ_2`: the ultimate set `V_2 ≤ ρ_2/σ_2`.
    pub ultimate_v: f64,
    /// `(ρ_2/(σ_2 α_1))^{1/2}`: ultimate bound on `‖Δθ‖` in these coordinates.
    pub ultimate_error_bound: f64,
    /// The same bound on the physical link-angle error `‖Δθ_l‖`, rad.
    pub ultimate_link_error_bound_rad: f64,
    /// Every condition.
    pub conditions: Vec<Condition>,
    /// All conditions hold.
    pub certified: bool,
}

impl PaperCertificate {
    /// The envelope `V_2(t) ≤ e^{−σ_2 t}(V_2(0) − ρ_2/σ_2) + ρ_2/σ_2`.
    pub fn envelope(&self, t_s: f64) -> f64 {
        // Written without the cancellation of V_2(0) − ρ_2/σ_2 when ρ_2/σ_2 ≫ V_2(0).
        let decay = (-self.sigma_2 * t_s).exp();
        self.initial_v * decay - self.ultimate_v * (-self.sigma_2 * t_s).exp_m1()
    }

    /// The condition that fails by the most decades (the one to report), if any fails.
    pub fn worst_condition(&self) -> Option<&Condition> {
        self.conditions.iter().filter(|c| !c.holds()).max_by(|a, b| a.decades().total_cmp(&b.decades()))
    }

    /// Objective of the search: certified ones by their bound, others by their worst margin.
    pub(crate) fn score(&self) -> (u8, f64) {
        if self.certified {
            (0, self.ultimate_link_error_bound_rad)
        } else {
            (1, self.worst_condition().map_or(f64::INFINITY, Condition::decades))
        }
    }
}

/// The free parameters of the certificate (the rest follow in closed form).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choice {
    /// `c` of (8.19), 1/s.
    pub c: f64,
    /// `γ_e`, the assumed bound on `‖Δθ‖`.
    pub gamma_e: f64,
    /// `ε_1²` of (8.23).
    pub eps1_sq: f64,
}

/// The certificate at one choice of `c`, `γ_e`, `ε_1²`.
pub fn evaluate(
    k: &BoundConstants,
    t: &TrajectoryBounds,
    kind: FeedforwardKind,
    initial: &InitialV,
    link_scale_min: f64,
    choice: Choice,
) -> PaperCertificate {
    let Choice { c, gamma_e, eps1_sq } = choice;
    let initial_v = initial.at(c);
    let cfg = &k.configuration;
    let g = &k.gains;
    let alpha_m = cfg.inertia_min.inf();
    let gamma_m = cfg.inertia_max.sup();
    let gamma_i = cfg.coriolis.sup();
    let c_v = alpha_m * g.alpha_v / (2.0 * gamma_m * gamma_m)
        + ((alpha_m * g.alpha_v).powi(2) / (4.0 * gamma_m.powi(4)) + alpha_m * g.alpha_p / (gamma_m * gamma_m)).sqrt();
    let c_2 = g.alpha_v / gamma_m;
    // Lower bound (8.22)–(8.23).
    let alpha_1 = 0.5 * (g.alpha_p + c * g.alpha_v - c * gamma_m * eps1_sq);
    let alpha_2 = 0.5 * (alpha_m - c * gamma_m / eps1_sq);
    // Upper bound (8.25)–(8.26), ε_2² equalizing κ_1 and κ_2.
    let (qa, qb) = (c * gamma_m, g.gamma_p + c * g.gamma_v - gamma_m);
    let eps2_sq = if qa > 0.0 { (-qb + (qb * qb + 4.0 * qa * qa).sqrt()) / (2.0 * qa) } else { 1.0 };
    let kappa_1 = 0.5 * (g.gamma_p + c * g.gamma_v + c * gamma_m * eps2_sq);
    let kappa_2 = 0.5 * (gamma_m + c * gamma_m / eps2_sq);
    let kappa = kappa_1.max(kappa_2);
    // Derivative bound (8.30)–(8.32), ε_3² equalizing γ_1 and γ_2.
    let a = 0.5 * gamma_i * t.velocity;
    let gamma_e_term = if gamma_i > 0.0 { c * gamma_i * gamma_e } else { 0.0 };
    let b = g.alpha_v - c * gamma_m - gamma_e_term;
    let eps3_sq = if a > 0.0 && c > 0.0 {
        let p = b - c * g.alpha_p;
        (-p + (p * p + 4.0 * c * c * a * a).sqrt()) / (2.0 * c * a)
    } else {
        1.0
    };
    let gamma_1 = c * (g.alpha_p - a * eps3_sq);
    let gamma_2 = b - c * a / eps3_sq;
    let gamma = gamma_1.min(gamma_2);
    let zeta = 1.0 + c;
    let perturbation = perturbation_bound(kind, k, t);
    let (chi, rho) = (perturbation.chi, perturbation.rho);
    let margin = gamma - zeta * chi;
    let (eps_sq, eps_m_sq, sigma_2, rho_2) = if margin > 0.0 {
        let eps_m_sq = zeta * rho / margin;
        let eps_sq = 2.0 * eps_m_sq;
        let sigma_2 = if rho > 0.0 { (margin - zeta * rho / eps_sq) / kappa } else { margin / kappa };
        (eps_sq, eps_m_sq, sigma_2, zeta * rho * eps_sq / 4.0)
    } else {
        (f64::NAN, f64::NAN, margin / kappa, f64::NAN)
    };
    let ultimate_v = if margin > 0.0 { rho_2 / sigma_2 } else { f64::INFINITY };
    // Without ζχ < γ there is no ultimate set; the region condition then speaks of V_2(0) only.
    let v_bar = if margin > 0.0 { initial_v.max(ultimate_v) } else { initial_v };
    let ultimate_error_bound = if alpha_1 > 0.0 { (ultimate_v / alpha_1).sqrt() } else { f64::INFINITY };
    let conditions = vec![
        Condition { name: "M positive definite: 0 < α_M", lhs: 0.0, rhs: alpha_m },
        Condition { name: "Assumption 6.1: 0 < α_p", lhs: 0.0, rhs: g.alpha_p },
        Condition { name: "Assumption 8.1 (link damping): 0 < α_v", lhs: 0.0, rhs: g.alpha_v },
        Condition { name: "0 < c", lhs: 0.0, rhs: c },
        Condition { name: "c < c_v (8.24)", lhs: c, rhs: c_v },
        Condition { name: "c < c_2 (8.31)", lhs: c, rhs: c_2 },
        Condition { name: "V_1 lower bound: 0 < α_1", lhs: 0.0, rhs: alpha_1 },
        Condition { name: "V_1 lower bound: 0 < α_2", lhs: 0.0, rhs: alpha_2 },
        Condition { name: "V̇_1 bound (8.32): 0 < γ_1", lhs: 0.0, rhs: gamma_1 },
        Condition { name: "V̇_1 bound (8.32): 0 < γ_2", lhs: 0.0, rhs: gamma_2 },
        Condition { name: "perturbation (8.10): ζχ < γ", lhs: zeta * chi, rhs: gamma },
        Condition {
            name: "region: max(V_2(0), ρ_2/σ_2) ≤ α_1 γ_e²",
            lhs: v_bar,
            rhs: if gamma_e.is_infinite() { f64::INFINITY } else { alpha_1 * gamma_e * gamma_e * (1.0 + 1e-12) },
        },
    ];
    let certified = conditions.iter().all(Condition::holds);
    PaperCertificate {
        coordinates: k.coordinates.clone(),
        feedforward: kind,
        c,
        c_v,
        c_2,
        gamma_e,
        epsilon_sq: [eps1_sq, eps2_sq, eps3_sq, eps_sq],
        alpha: [alpha_1, alpha_2, alpha_1.min(alpha_2)],
        kappa: [kappa_1, kappa_2, kappa],
        gamma_i,
        gamma: [gamma_1, gamma_2, gamma],
        zeta,
        perturbation,
        sigma_2,
        rho_2,
        epsilon_m_sq: eps_m_sq,
        initial_v,
        ultimate_v,
        ultimate_error_bound,
        ultimate_link_error_bound_rad: ultimate_error_bound / link_scale_min,
        conditions,
        certified,
    }
}

fn logspace(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
    let (a, b) = (lo.ln(), hi.ln());
    (0..n).map(move |i| (a + (b - a) * i as f64 / (n - 1).max(1) as f64).exp())
}

/// Search `c`, `γ_e`, `ε_1²` for the best certificate (module docs give the objective).
/// `link_scale_min` is the smallest link-coordinate scale (converts the bound to radians).
pub fn optimize(
    k: &BoundConstants,
    t: &TrajectoryBounds,
    kind: FeedforwardKind,
    initial: &InitialV,
    link_scale_min: f64,
) -> PaperCertificate {
    let probe = evaluate(k, t, kind, initial, link_scale_min, Choice { c: 1.0, gamma_e: f64::INFINITY, eps1_sq: 1.0 });
    let c_max = probe.c_v.min(probe.c_2);
    let c_hi = if c_max.is_finite() && c_max > 0.0 { c_max } else { 1.0 };
    let gamma_m = k.configuration.inertia_max.sup();
    let alpha_m = k.configuration.inertia_min.inf();
    let gamma_es: Vec<f64> = if probe.gamma_i > 0.0 { logspace(1e-7, 1e3, 61).collect() } else { vec![f64::INFINITY] };
    let mut best: Option<PaperCertificate> = None;
    for c in logspace(c_hi * 1e-7, c_hi * (1.0 - 1e-6), 81) {
        // ε_1² must lie in (c γ_M/α_M, (α_p + c α_v)/(c γ_M)).
        let lo = c * gamma_m / alpha_m.max(f64::MIN_POSITIVE);
        let hi = (k.gains.alpha_p + c * k.gains.alpha_v) / (c * gamma_m);
        let eps1: Vec<f64> =
            if lo < hi { logspace(lo, hi, 23).skip(1).take(21).collect() } else { vec![lo.sqrt() * hi.sqrt()] };
        for &gamma_e in &gamma_es {
            for &e1 in &eps1 {
                let cand = evaluate(k, t, kind, initial, link_scale_min, Choice { c, gamma_e, eps1_sq: e1 });
                if best.as_ref().is_none_or(|b| cand.score().partial_cmp(&b.score()) == Some(std::cmp::Ordering::Less))
                {
                    best = Some(cand);
                }
            }
        }
    }
    best.unwrap_or(probe)
}
