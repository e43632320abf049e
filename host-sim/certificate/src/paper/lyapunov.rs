//! The Lyapunov function `V_1` (8.19) and its derivative along the error system (8.20), (8.6).
//!
//! `V_1 = ½ Δθᵀ P Δθ + c Δθᵀ M(θ) Δθ̇ + ½ Δθ̇ᵀ M(θ) Δθ̇ + (c/2) Δθᵀ D_v Δθ` with
//! `P = R + B K_p Bᵀ`, `D_v = D_0 + B K_v Bᵀ`. It is the same function in every constant
//! coordinate system (each term is a scalar built from a form and two displacements), so it is
//! evaluated in the motor-side coordinates of the plant.

use nalgebra::{DMatrix, DVector};

/// `V_1` of (8.19) with cross-term weight `c` (1/s).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PaperLyapunov {
    /// `c ≥ 0`.
    pub c: f64,
}

/// What `V_1` needs at one instant (motor-side coordinates).
#[derive(Clone, Copy, Debug)]
pub struct ErrorState<'a> {
    /// `M(θ)`.
    pub mass: &'a DMatrix<f64>,
    /// `Δθ`.
    pub angle_error: &'a DVector<f64>,
    /// `Δθ̇`.
    pub velocity_error: &'a DVector<f64>,
}

impl PaperLyapunov {
    /// `V_1` (8.19).
    pub fn value(&self, p: &DMatrix<f64>, dv: &DMatrix<f64>, s: &ErrorState<'_>) -> f64 {
        let (dq, dqd, m) = (s.angle_error, s.velocity_error, s.mass);
        0.5 * dq.dot(&(p * dq))
            + self.c * dq.dot(&(m * dqd))
            + 0.5 * dqd.dot(&(m * dqd))
            + 0.5 * self.c * dq.dot(&(dv * dq))
    }

    /// `∇_{Δθ̇} V_1 = c M Δθ + M Δθ̇` (8.27).
    pub fn velocity_gradient(&self, s: &ErrorState<'_>) -> DVector<f64> {
        s.mass * (s.angle_error * self.c + s.velocity_error)
    }

    /// `V̇_2` exactly, from (8.20) with the variation `e` in place of `B u_2` (8.6):
    /// `−c Δθᵀ P Δθ + c Δθᵀ (Ṁ − C_C) Δθ̇ − Δθ̇ᵀ (D_v − c M) Δθ̇ + (c Δθ + Δθ̇)ᵀ e`.
    /// Uses the skew-symmetry of `½Ṁ − C_C` (Christoffel `C` only).
    pub fn derivative(
        &self,
        p: &DMatrix<f64>,
        dv: &DMatrix<f64>,
        s: &ErrorState<'_>,
        mass_rate: &DMatrix<f64>,
        coriolis: &DMatrix<f64>,
        e: &DVector<f64>,
    ) -> f64 {
        let (dq, dqd, m, c) = (s.angle_error, s.velocity_error, s.mass, self.c);
        -c * dq.dot(&(p * dq)) + c * dq.dot(&((mass_rate - coriolis) * dqd)) - dqd.dot(&((dv - m * c) * dqd))
            + (dq * c + dqd).dot(e)
    }
}

/// `V_1` at one state as a function of `c`: `V_1 = base + c · per_c` (8.19 is affine in `c`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct InitialV {
    /// `½ΔθᵀPΔθ + ½Δθ̇ᵀMΔθ̇`.
    pub base: f64,
    /// `ΔθᵀMΔθ̇ + ½ΔθᵀD_vΔθ`.
    pub per_c: f64,
}

impl InitialV {
    /// Zero error.
    pub const ZERO: Self = Self { base: 0.0, per_c: 0.0 };

    /// At error state `s`.
    pub fn new(p: &DMatrix<f64>, dv: &DMatrix<f64>, s: &ErrorState<'_>) -> Self {
        let v0 = PaperLyapunov { c: 0.0 }.value(p, dv, s);
        let v1 = PaperLyapunov { c: 1.0 }.value(p, dv, s);
        Self { base: v0, per_c: v1 - v0 }
    }

    /// `V_1` for this `c`.
    pub fn at(&self, c: f64) -> f64 {
        self.base + c * self.per_c
    }
}
