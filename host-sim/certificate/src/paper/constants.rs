//! The bound constants of Section 3.3 for an arm, its gains and a trajectory, in given
//! coordinates.
//!
//! Suprema over configurations are evaluated on a periodic grid of link angles and then widened
//! by a Lipschitz margin `L̂ · (h/2)√d` (`h` the grid step, `d` the grid dimension, `L̂` the largest
//! slope between neighbouring grid points): a **sampled estimate**, not a proof — the margin is
//! only as good as `L̂`. `M(θ)` does not depend on the first joint angle (rotating the whole arm
//! about joint 1's axis changes no kinetic energy), so its grid skips that joint; gravity's does
//! not. Matrix-only constants (`α_p, γ_p, α_v, γ_v, γ_D0`) are exact.

use crate::coordinates::Coordinates;
use crate::error_system::{ErrorSystem, christoffel_slices, dense_r, mass_derivatives, mass_matrix};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// Extremes of one quantity over the grid.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Extremes {
    /// Largest sampled value.
    pub max: f64,
    /// Smallest sampled value.
    pub min: f64,
    /// `L̂ · (h/2)√d`; zero when the quantity is configuration-independent.
    pub margin: f64,
}

impl Extremes {
    /// Sampled supremum plus margin.
    pub fn sup(&self) -> f64 {
        self.max + self.margin
    }
    /// Sampled infimum minus margin.
    pub fn inf(&self) -> f64 {
        self.min - self.margin
    }
}

/// A periodic grid on `[−π, π)^dims` with `points_per_joint` points per axis.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Grid {
    /// Grid dimension.
    pub dims: usize,
    /// Points per axis.
    pub points_per_joint: usize,
}

impl Grid {
    /// Number of points.
    pub fn points(&self) -> usize {
        self.points_per_joint.pow(self.dims as u32)
    }

    fn step_rad(&self) -> f64 {
        std::f64::consts::TAU / self.points_per_joint as f64
    }

    /// Largest distance from any configuration to its nearest grid point, rad.
    pub fn max_gap_rad(&self) -> f64 {
        0.5 * self.step_rad() * (self.dims as f64).sqrt()
    }

    fn index(&self, flat: usize) -> Vec<usize> {
        let mut rest = flat;
        (0..self.dims)
            .map(|_| {
                let i = rest % self.points_per_joint;
                rest /= self.points_per_joint;
                i
            })
            .collect()
    }

    fn angles(&self, flat: usize) -> Vec<f64> {
        self.index(flat).iter().map(|&i| -std::f64::consts::PI + (i as f64 + 0.5) * self.step_rad()).collect()
    }

    /// Evaluate `f` (returning `outputs` values) at every point, in parallel; extremes and
    /// Lipschitz margins per output.
    pub fn evaluate(&self, outputs: usize, f: impl Fn(&[f64]) -> Vec<f64> + Sync) -> Vec<Extremes> {
        let values: Vec<Vec<f64>> = (0..self.points()).into_par_iter().map(|p| f(&self.angles(p))).collect();
        let h = self.step_rad();
        let mut slope = vec![0.0f64; outputs];
        if self.points_per_joint > 1 {
            for (p, v) in values.iter().enumerate() {
                let idx = self.index(p);
                let mut stride = 1;
                for i in idx {
                    // Periodic neighbour along this axis.
                    let next = if i + 1 == self.points_per_joint { p - stride * i } else { p + stride };
                    for q in 0..outputs {
                        slope[q] = slope[q].max((values[next][q] - v[q]).abs() / h);
                    }
                    stride *= self.points_per_joint;
                }
            }
        }
        let gap = if self.dims == 0 { 0.0 } else { self.max_gap_rad() };
        (0..outputs)
            .map(|q| Extremes {
                max: values.iter().map(|v| v[q]).fold(f64::NEG_INFINITY, f64::max),
                min: values.iter().map(|v| v[q]).fold(f64::INFINITY, f64::min),
                margin: slope[q] * gap,
            })
            .collect()
    }
}

/// Spectral norm.
pub fn norm2(a: &DMatrix<f64>) -> f64 {
    a.singular_values().max()
}

/// Extreme eigenvalues of a symmetric matrix.
pub fn sym_eig_range(a: &DMatrix<f64>) -> (f64, f64) {
    let e = a.clone().symmetric_eigenvalues();
    (e.min(), e.max())
}

/// Configuration-dependent constants (sampled estimates, see the module docs).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ConfigurationBounds {
    /// `α_M = inf σ_min M(θ)`.
    pub inertia_min: Extremes,
    /// `γ_M = sup ‖M(θ)‖`.
    pub inertia_max: Extremes,
    /// `γ_D = sup Σ_i ‖∂M/∂q_i‖`.
    pub mass_derivative: Extremes,
    /// `γ_C` of (3.31), `‖C_C(θ, w)‖ ≤ γ_C ‖w‖`, bounded per configuration by
    /// `(Σ_i ‖C^(i)‖²)^{1/2}` (Cauchy–Schwarz over the direction of `w`).
    pub coriolis: Extremes,
    /// `sup ‖∇g(θ)‖` (gravity part of `∇r̄`).
    pub gravity_gradient: Extremes,
    /// `sup ‖g(θ)‖`.
    pub gravity: Extremes,
    /// `sup ‖∇(r̄ − g)‖` over the deflection range: the springs' nonlinear remainder plus a
    /// non-spring `R`'s constant offset (zero for linear springs with the springs' `R`).
    pub spring_remainder_gradient: f64,
    /// `sup ‖r̄ − g‖` over the deflection range, linear springs with the springs' `R`: zero.
    pub spring_remainder: f64,
    /// Deflections `|δ_i| ≤` this the spring bounds hold for (twice the largest static
    /// deflection under gravity; unbounded for a linear spring): an assumption the run check
    /// verifies.
    pub deflection_range_rad: Vec<f64>,
    /// Grid of `M`-quantities.
    pub inertia_grid: Grid,
    /// Grid of gravity quantities.
    pub gravity_grid: Grid,
}

impl ConfigurationBounds {
    /// `γ_R = sup ‖∇r̄‖ ≤ sup ‖∇g‖ + sup ‖∇(r̄ − g)‖`.
    pub fn rbar_gradient(&self) -> f64 {
        self.gravity_gradient.sup() + self.spring_remainder_gradient
    }
    /// `sup ‖r̄‖ ≤ sup ‖g‖ + sup ‖r̄ − g‖`.
    pub fn rbar_max(&self) -> f64 {
        self.gravity.sup() + self.spring_remainder
    }
}

/// Gains and damping (exact).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GainBounds {
    /// `α_p = σ_min(R + B K_p Bᵀ)`.
    pub alpha_p: f64,
    /// `γ_p = ‖R + B K_p Bᵀ‖`.
    pub gamma_p: f64,
    /// `α_v = σ_min(D_0 + B K_v Bᵀ)` (Assumption 8.1 needs it > 0: link damping).
    pub alpha_v: f64,
    /// `γ_v = ‖D_0 + B K_v Bᵀ‖`.
    pub gamma_v: f64,
    /// `γ_D0 = ‖D_0‖`.
    pub gamma_d0: f64,
    /// `‖D_1‖ ≤ ‖F_c‖`: Coulomb friction, which the paper's `e` leaves out.
    pub coulomb: f64,
}

/// Whether a trajectory bound is known before the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Knowledge {
    /// From the reference alone (FF7, rigid: `θ_md` is a function of `θ_ld`).
    APriori,
    /// From the closed-loop run (FF8: `θ_md` depends on the measured `θ_l`).
    APosteriori,
}

impl Knowledge {
    /// Of a feedforward: the one place that decides it (FF8's `θ_md` depends on the measured
    /// link angle, so its trajectory bounds and `w̄` are taken from the run).
    pub fn of(kind: crate::error_system::FeedforwardKind) -> Self {
        match kind {
            crate::error_system::FeedforwardKind::Ff8 => Self::APosteriori,
            _ => Self::APriori,
        }
    }

    /// What every printer shows.
    pub fn label(self) -> &'static str {
        match self {
            Self::APriori => "a priori",
            Self::APosteriori => "a posteriori",
        }
    }
}

/// `γ_d = sup ‖θ̇_d‖`, `γ_dd = sup ‖θ̈_d‖` (in the coordinates), and `sup ‖R θ_d‖`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TrajectoryBounds {
    /// `γ_d`.
    pub velocity: f64,
    /// `γ_dd`.
    pub acceleration: f64,
    /// `sup ‖R θ_d‖` (enters the rigid baseline's `e`).
    pub r_theta_d: f64,
    /// A priori or a posteriori.
    pub knowledge: Knowledge,
}

impl TrajectoryBounds {
    /// Maxima of the norms over samples `(θ_d, θ̇_d, θ̈_d)` in motor-side coordinates.
    pub fn from_samples<'a>(
        samples: impl IntoIterator<Item = (&'a DVector<f64>, &'a DVector<f64>, &'a DVector<f64>)>,
        r: &DMatrix<f64>,
        coordinates: &Coordinates,
        knowledge: Knowledge,
    ) -> Self {
        let mut b = Self { velocity: 0.0, acceleration: 0.0, r_theta_d: 0.0, knowledge };
        for (q, v, a) in samples {
            b.velocity = b.velocity.max(coordinates.displacement(v).norm());
            b.acceleration = b.acceleration.max(coordinates.displacement(a).norm());
            b.r_theta_d = b.r_theta_d.max(coordinates.force(&(r * q)).norm());
        }
        b
    }
}

/// All constants of one certificate evaluation.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BoundConstants {
    /// Coordinates they hold in.
    pub coordinates: String,
    /// Configuration suprema.
    pub configuration: ConfigurationBounds,
    /// Gains.
    pub gains: GainBounds,
}

/// Gains and damping in `coordinates`.
pub fn gain_bounds<const M: usize>(system: &ErrorSystem<'_, M>, coordinates: &Coordinates) -> GainBounds {
    let (alpha_p, gamma_p) = sym_eig_range(&coordinates.form(&system.p));
    let (alpha_v, gamma_v) = sym_eig_range(&coordinates.form(&system.dv));
    GainBounds {
        alpha_p,
        gamma_p,
        alpha_v,
        gamma_v,
        gamma_d0: sym_eig_range(&coordinates.form(&system.d0)).1,
        coulomb: coordinates.force(&system.coulomb_nm).norm(),
    }
}

/// Configuration suprema in `coordinates`, `points_per_joint` grid points per joint axis.
pub fn configuration_bounds<const M: usize>(
    system: &ErrorSystem<'_, M>,
    coordinates: &Coordinates,
    points_per_joint: usize,
) -> ConfigurationBounds {
    let plant = system.plant();
    let model = plant.model();
    let n_gear = *model.gear_ratio();
    let inertia_grid = Grid { dims: M - 1, points_per_joint };
    let full = |tail: &[f64]| -> Vec<f64> {
        let mut q = vec![0.0; 2 * M];
        for (i, a) in tail.iter().enumerate() {
            q[i + 1] = *a;
        }
        for i in 0..M {
            q[M + i] = n_gear[i] * q[i];
        }
        q
    };
    let inertia = inertia_grid.evaluate(4, |tail| {
        let q = full(tail);
        let (lo, hi) = sym_eig_range(&coordinates.form(&mass_matrix(plant, &q)));
        let dm: Vec<DMatrix<f64>> =
            mass_derivatives(plant, &q).iter().enumerate().map(|(i, d)| coordinates.form_derivative(i, d)).collect();
        let sum_dm: f64 = dm.iter().map(norm2).sum();
        let c = christoffel_slices(&dm).iter().map(|c| norm2(c).powi(2)).sum::<f64>().sqrt();
        vec![lo, hi, sum_dm, c]
    });
    let (inertia_min, inertia_max, mass_derivative, coriolis) = (inertia[0], inertia[1], inertia[2], inertia[3]);
    let gravity_grid = Grid { dims: M, points_per_joint };
    let gravity_model = model.gravity();
    // Outputs: ‖∇g‖, ‖g‖, then |g_i| per joint (bounds the static deflections).
    let gravity_stats = gravity_grid.evaluate(2 + M, |angles| {
        let ql: [f64; M] = core::array::from_fn(|i| angles[i]);
        let g = gravity_model.torques(&ql);
        let grad = DMatrix::from_fn(M, M, |r, c| {
            let e: [f64; M] = core::array::from_fn(|k| if k == c { 1.0 } else { 0.0 });
            gravity_model.torques_and_rate(&ql, &e).1[r] / (coordinates.scale[r] * coordinates.scale[c])
        });
        let gv = DVector::from_fn(M, |r, _| g[r] / coordinates.scale[r]);
        let mut out = vec![norm2(&grad), gv.norm()];
        out.extend(g.iter().map(|v| v.abs()));
        out
    });
    let (gravity_gradient, gravity) = (gravity_stats[0], gravity_stats[1]);
    // Springs: the nonlinear remainder k̃(δ) = k_1(δ) − Kδ enters r̄ as [N k̃; −k̃], a rank-one
    // block per joint with norm |k̃|·‖[N/t_l; −1/t_m]‖ (and its slope likewise, squared vector).
    let mut spring_remainder_gradient = 0.0f64;
    let mut spring_remainder = 0.0f64;
    let mut deflection_range_rad = Vec::with_capacity(M);
    for i in 0..M {
        let spring = &model.springs()[i];
        let static_deflection = spring.inverse(gravity_stats[2 + i].sup() / n_gear[i], 0.0).deflection_rad.abs();
        let range = (2.0 * static_deflection).max(1e-6);
        // A spring linear everywhere (decided from its law) has no remainder: no range to assume.
        let linear = spring.is_linear();
        deflection_range_rad.push(if linear { f64::INFINITY } else { range });
        let v2 = (n_gear[i] / coordinates.scale[i]).powi(2) + coordinates.scale[M + i].powi(-2);
        for k in 0..=2000 {
            let d = -range + range * k as f64 / 1000.0;
            let (value, slope) = spring.nonlinear_remainder(d);
            spring_remainder_gradient = spring_remainder_gradient.max(slope.abs() * v2);
            spring_remainder = spring_remainder.max(value.abs() * v2.sqrt());
        }
    }
    // A user R differing from the springs' linear part shifts ∇r̄ by the constant −(R − R_spring).
    let r_spring = dense_r(&fw_core::RMatrix::spring_linear_part(model));
    let offset = norm2(&coordinates.form(&(&system.r - r_spring)));
    spring_remainder_gradient += offset;
    ConfigurationBounds {
        inertia_min,
        inertia_max,
        mass_derivative,
        coriolis,
        gravity_gradient,
        gravity,
        spring_remainder_gradient,
        spring_remainder,
        deflection_range_rad,
        inertia_grid,
        gravity_grid,
    }
}
