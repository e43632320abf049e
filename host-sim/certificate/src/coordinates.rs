//! Constant diagonal coordinate changes `q' = T q`, `T = diag(t)`.
//!
//! The proof of Section 8 uses only properties that survive any constant linear change of
//! coordinates that keeps the form (3.1): with `q = T⁻¹ q'` the plant becomes
//! `M' q̈' + C' q̇' + D' q̇' + r'(q') = B' u` with `M' = T⁻¹ M T⁻¹`, `C' = T⁻¹ C T⁻¹`,
//! `D_0' = T⁻¹ D_0 T⁻¹`, `R' = T⁻¹ R T⁻¹`, `r' = T⁻¹ r`, `B' = T⁻¹ B` (and `K_p`, `K_v` unchanged,
//! they act on the input `u`). `M'` stays symmetric positive definite, `C'` is the Christoffel
//! form of `M'` (so `Ṁ' − 2C'` stays skew), `R' + B'K_pB'ᵀ = T⁻¹(R + BK_pBᵀ)T⁻¹` stays positive
//! definite, and `V_1` (8.19) is the same function of the state: only the norm bounds change.
//! host-sim's `tests/certificate_runs/paper.rs` checks each of these numerically.
//!
//! Motor-side coordinates (`T = I`) are the paper's. Link-side coordinates `[θ_l; θ_m/N]` express
//! the rotor inertia as the reflected `N²J` and the motor-side reference speed as the link speed,
//! which is what makes the norm bounds comparable between links and rotors.

use nalgebra::{DMatrix, DVector};

/// A diagonal change of coordinates `q' = diag(scale) q` on `q = [θ_l; θ_m]`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Coordinates {
    /// Short label for reports.
    pub name: String,
    /// `t_i > 0`, length `n = 2m`.
    pub scale: Vec<f64>,
}

impl Coordinates {
    /// The paper's coordinates `q = [θ_l; θ_m]` (`T = I`).
    pub fn motor_side(joints: usize) -> Self {
        Self { name: "motor-side".into(), scale: vec![1.0; 2 * joints] }
    }

    /// `q' = [θ_l; θ_m / N]`.
    pub fn link_side(gear_ratio: &[f64]) -> Self {
        let mut scale = vec![1.0; gear_ratio.len()];
        scale.extend(gear_ratio.iter().map(|n| 1.0 / n));
        Self { name: "link-side".into(), scale }
    }

    /// `q' = [ℓ θ_l; s θ_m / N]` per joint: the family the diagonal-scaling search explores.
    pub fn scaled(name: &str, gear_ratio: &[f64], link_scale: &[f64], motor_scale: &[f64]) -> Self {
        let mut scale: Vec<f64> = link_scale.to_vec();
        scale.extend(gear_ratio.iter().zip(motor_scale).map(|(n, s)| s / n));
        Self { name: name.into(), scale }
    }

    /// Number of coordinates.
    pub fn dof(&self) -> usize {
        self.scale.len()
    }

    /// A force-type bilinear form (`M`, `R`, `D_0`, `∂M/∂q_i`, `C`): `T⁻¹ A T⁻¹`.
    pub fn form(&self, a: &DMatrix<f64>) -> DMatrix<f64> {
        DMatrix::from_fn(a.nrows(), a.ncols(), |r, c| a[(r, c)] / (self.scale[r] * self.scale[c]))
    }

    /// A generalized force (`r`, `e`, `D(q̇)`): `T⁻¹ f`.
    pub fn force(&self, f: &DVector<f64>) -> DVector<f64> {
        DVector::from_fn(f.len(), |r, _| f[r] / self.scale[r])
    }

    /// A displacement or velocity: `T v`.
    pub fn displacement(&self, v: &DVector<f64>) -> DVector<f64> {
        DVector::from_fn(v.len(), |r, _| v[r] * self.scale[r])
    }

    /// The input matrix `B' = T⁻¹ B` (`n × m`).
    pub fn input_matrix(&self, b: &DMatrix<f64>) -> DMatrix<f64> {
        DMatrix::from_fn(b.nrows(), b.ncols(), |r, c| b[(r, c)] / self.scale[r])
    }

    /// A derivative along coordinate `i` of a form: `∂A'/∂q'_i = T⁻¹ (∂A/∂q_i) T⁻¹ / t_i`.
    pub fn form_derivative(&self, i: usize, da: &DMatrix<f64>) -> DMatrix<f64> {
        self.form(da) / self.scale[i]
    }
}
