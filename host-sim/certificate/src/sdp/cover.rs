//! Spatial arms: the configurations the arm can be at, covered by boxes along the desired path,
//! with the configuration dependence inside each box bounded by derived Lipschitz constants.
//!
//! **Why not the planar vertices.** A spatial chain's `M(θ)`, `C^(j)(θ)`, `∇r̄(θ)` are exact
//! trigonometric polynomials with dozens to hundreds of product terms ([`crate::trig`],
//! [`super::features::chain_affine_dynamics`]); one box parameter per term gives `2^k` vertices
//! and a box of independent terms far larger than the torus (where `M` need not even be positive
//! definite). The certificate only needs the configurations the arm is at: the link tube
//! `|Δθ_l,i| ≤ T_i` around the desired path (a hypothesis like `E, Γ, A`, derived by the fixed
//! point of `derived.rs` from the certified set, else checked along the run).
//!
//! **The cover.** Consecutive desired samples are grouped while their link angles stay within
//! [`super::SdpOptions::cover_half_width_rad`] of the group's midpoint and their velocities within
//! a tenth of the velocity box. Box `k` has centre `c_k` (the group's midpoint) and half-widths
//! `r_k,a = spread_a/2 + h_s sup|θ̇_d,a| + T_a`: it contains `θ_d(t)` for every `t` between the
//! group's first sample and the next group's (the velocity box is proven between samples, FF8:
//! the run's), and every `θ` in the tube around it, so every segment `θ_d + s Δθ_l` of the mean
//! value `Ḡ`. For `θ` in the box, with `L_a ≥ sup‖∂A/∂θ_a‖₂` ([`AffineMatrix::lipschitz`]):
//! `‖A(θ) − A(c_k)‖₂ ≤ Σ_a L_a r_k,a`. So, in each box,
//! - `‖M(θ) − M(c_k)‖ ≤ ε_M`, `‖Ḡ − ∇r̄(c_k)‖ ≤ ε_G`, `‖C^(j)(θ) − C^(j)(c_k)‖ ≤ ε_j`;
//! - `‖C(θ, θ̇_d) − C(c_k, v_k)‖ ≤ ε_d = Σ_j (|v_k,j| + Δv_k,j) ε_j + Σ_j Δv_k,j ‖C^(j)(c_k)‖`,
//!   `v_k` the midpoint of the group's desired velocities, `Δv_k,j` its half-spread plus
//!   `h_s sup|θ̈_d,j|`;
//! - `‖C(θ, Δθ̇) − C(c_k, Δθ̇)‖ ≤ ε_e = Σ_j γ_j ε_j` on the region `|Δθ̇_j| ≤ γ_j`, where
//!   `C(c_k, Δθ̇)` is affine in `Δθ̇` and enters as box parameters (its vertices).
//!
//! How these norm-bounded remainders enter the LMIs (one multiplier `τ` per kind, Petersen's lemma)
//! is `Margins` in `lmi.rs`.

use super::features::{AffineDynamics, AffineMatrix};
use crate::coordinates::Coordinates;
use crate::error_system::Desired;
use nalgebra::{DMatrix, DVector};

/// One configuration box of the cover (working coordinates).
#[derive(Clone, Debug)]
pub(super) struct CoverBox {
    /// `c_k`, link angles, rad.
    #[cfg_attr(not(test), expect(dead_code, reason = "read by the tests"))]
    pub(super) centre_rad: Vec<f64>,
    /// `r_k`, rad.
    #[cfg_attr(not(test), expect(dead_code, reason = "read by the tests"))]
    pub(super) half_width_rad: Vec<f64>,
    /// `M(c_k)`.
    pub(super) mass: DMatrix<f64>,
    /// `C^(j)(c_k)`, `j = 0..n`.
    pub(super) slices: Vec<DMatrix<f64>>,
    /// `∇r̄(c_k)` (the configuration-dependent part: gravity).
    pub(super) gradient: DMatrix<f64>,
    /// `v_k`.
    pub(super) desired_velocity: DVector<f64>,
    /// `ε_M`.
    pub(super) mass_margin: f64,
    /// `ε_d`.
    pub(super) desired_coriolis_margin: f64,
    /// `ε_G`.
    pub(super) gradient_margin: f64,
    /// `ε_j` per velocity coordinate.
    pub(super) slice_margin: Vec<f64>,
}

/// The boxes and what they assume.
#[derive(Clone, Debug)]
pub(super) struct Cover {
    /// The boxes along the path.
    pub(super) boxes: Vec<CoverBox>,
    /// The link tube `T`, rad.
    pub(super) tube_rad: Vec<f64>,
    /// Largest box half-width (over boxes and links), rad.
    pub(super) largest_half_width_rad: f64,
}

/// The cover of the desired path `desired` (spacing `step_s`) and its tube `tube_rad`.
/// `velocity_box` and `acceleration_box` bound `|θ̇_d|`, `|θ̈_d|` between the samples (working
/// coordinates, `n` each).
pub(super) fn cover(
    dynamics: &AffineDynamics,
    coordinates: &Coordinates,
    desired: &[Desired],
    step_s: f64,
    (velocity_box, acceleration_box): (&[f64], &[f64]),
    tube_rad: &[f64],
    half_width_rad: f64,
) -> Option<Cover> {
    let m = tube_rad.len();
    let n = 2 * m;
    let features = &dynamics.parametrization.features;
    let lipschitz = |a: &AffineMatrix| a.lipschitz(features, m);
    let l_mass = lipschitz(&dynamics.mass)?;
    let l_gradient = lipschitz(&dynamics.rbar_gradient)?;
    let l_slices: Vec<Vec<f64>> = dynamics.christoffel.iter().map(lipschitz).collect::<Option<_>>()?;
    let link = |d: &Desired| -> Vec<f64> { (0..m).map(|a| d.angle[a]).collect() };
    let velocity = |d: &Desired| coordinates.displacement(&d.velocity);
    // Link angles move at most h_s sup|θ̇_la| between samples (plant units: working / scale).
    let between: Vec<f64> = (0..m).map(|a| step_s * velocity_box[a] / coordinates.scale[a]).collect();
    let velocity_spread: Vec<f64> = velocity_box.iter().map(|v| 0.1 * v.max(1e-6)).collect();
    let mut boxes = Vec::new();
    let mut largest = 0.0f64;
    let mut start = 0;
    while start < desired.len() {
        let (mut lo, mut hi) = (link(&desired[start]), link(&desired[start]));
        let (mut vlo, mut vhi) = (velocity(&desired[start]), velocity(&desired[start]));
        let mut end = start + 1;
        while end < desired.len() {
            let (q, v) = (link(&desired[end]), velocity(&desired[end]));
            let fits = (0..m).all(|a| hi[a].max(q[a]) - lo[a].min(q[a]) <= 2.0 * half_width_rad)
                && (0..n).all(|j| vhi[j].max(v[j]) - vlo[j].min(v[j]) <= 2.0 * velocity_spread[j]);
            if !fits {
                break;
            }
            for a in 0..m {
                lo[a] = lo[a].min(q[a]);
                hi[a] = hi[a].max(q[a]);
            }
            for j in 0..n {
                vlo[j] = vlo[j].min(v[j]);
                vhi[j] = vhi[j].max(v[j]);
            }
            end += 1;
        }
        let centre: Vec<f64> = (0..m).map(|a| 0.5 * (lo[a] + hi[a])).collect();
        let radius: Vec<f64> = (0..m).map(|a| 0.5 * (hi[a] - lo[a]) + between[a] + tube_rad[a]).collect();
        largest = radius.iter().copied().fold(largest, f64::max);
        let reach = |l: &[f64]| l.iter().zip(&radius).map(|(l, r)| l * r).sum::<f64>();
        let slices: Vec<DMatrix<f64>> = dynamics.christoffel.iter().map(|c| c.at_angles(features, &centre)).collect();
        let slice_margin: Vec<f64> = l_slices.iter().map(|l| reach(l)).collect();
        let v_mid = DVector::from_fn(n, |j, _| 0.5 * (vlo[j] + vhi[j]));
        let dv: Vec<f64> = (0..n).map(|j| 0.5 * (vhi[j] - vlo[j]) + step_s * acceleration_box[j]).collect();
        let desired_coriolis_margin =
            (0..n).map(|j| (v_mid[j].abs() + dv[j]) * slice_margin[j] + dv[j] * spectral_norm(&slices[j])).sum();
        boxes.push(CoverBox {
            centre_rad: centre.clone(),
            half_width_rad: radius.clone(),
            mass: dynamics.mass.at_angles(features, &centre),
            gradient: dynamics.rbar_gradient.at_angles(features, &centre),
            slices,
            desired_velocity: v_mid,
            mass_margin: reach(&l_mass),
            desired_coriolis_margin,
            gradient_margin: reach(&l_gradient),
            slice_margin,
        });
        start = end;
    }
    Some(Cover { boxes, tube_rad: tube_rad.to_vec(), largest_half_width_rad: largest })
}

/// `‖A‖₂`.
pub(super) fn spectral_norm(a: &DMatrix<f64>) -> f64 {
    a.clone().singular_values().iter().copied().fold(0.0, f64::max)
}
