//! Suprema over time **proven**, not sampled: bounds on the time derivatives of the desired
//! state `θ_d(t)` (working coordinates) from the proven bounds on the link reference's
//! derivatives ([`plant::trajectory::RateBounds`]) and the checked affine form of `∇r̄ = ∇g`,
//! and from those the Lipschitz constants of `w̄`'s integrand and of `|θ̇_d|`.
//!
//! **Why it covers the time between samples.** A function `f` with `|ḟ| ≤ L` on `[t_0, t_K + h]`
//! sampled every `h` at `t_0, …, t_K` satisfies `sup|f| ≤ max_k |f(t_k)| + L h` (every `t` is
//! within `h` of a sample). `w̄_i` is the supremum of `F_i(t) = Σ_k |a_{k,i}(t)|` (the affine
//! parts of `w` in the features, see `setup.rs`), and `F_i` is Lipschitz with
//! `Σ_k sup|ȧ_{k,i}|`: a sum of absolute values of `C¹` functions.
//!
//! **The desired state's derivatives.** Link side `θ_ld` is the reference: `R_k = sup|θ_ld⁽ᵏ⁾|`,
//! `k = 1, 2, 3`, proven by the trajectory. Motor side, in link-side coordinates `θ_md/N`:
//! - rigid baseline: `θ_md/N = θ_ld`;
//! - FF7 with linear springs: (5.35) is
//!   `θ_md/N = θ_ld + g(θ_ld)/(N²K)` per joint, so `d⁽ᵏ⁾(θ_md/N) = θ_ld⁽ᵏ⁾ + y⁽ᵏ⁻¹⁾/(N²K)` with
//!   `y = ∇g(θ_ld) θ̇_ld = d g/dt`; with a nonlinear spring `δ_d = k_1⁻¹(g/N)`, whose
//!   `|δ̇_d| ≤ |y|/(N k_min)`, `|δ̈_d| ≤ |ẏ|/(N k_min) + k''_max δ̇²/k_min` on the stated range, and
//!   the third row is the variation of `θ̈_md/N` over one sample step per step (`springs.rs`).
//!
//! With `∇g = G_0 + Σ_f φ_f(θ) G_f` (the checked features: `cos` or `sin` of a partial sum of
//! link angles, or a product of `cos kθ_a`, `sin kθ_a`; with slopes `w_fa` of
//! [`Feature::weighted`], `|φ_f| ≤ 1`, `|φ̇_f| ≤ Σ_a w_fa|θ̇_a|`,
//! `|φ̈_f| ≤ Σ_a w_fa|θ̈_a| + (Σ_a w_fa|θ̇_a|)²`) and `|·|` taken entrywise,
//! `Ĝ = |G_0| + Σ_f |G_f|`, `p_f⁽ᵏ⁾ = Σ_a w_fa R_k,a`:
//! - `|y| ≤ Ĝ R_1`,
//! - `|ẏ| ≤ Σ_f p_f⁽¹⁾ |G_f| R_1 + Ĝ R_2`,
//! - `|ÿ| ≤ Σ_f (p_f⁽²⁾ + (p_f⁽¹⁾)²) |G_f| R_1 + 2 Σ_f p_f⁽¹⁾ |G_f| R_2 + Ĝ R_3`,
//!
//! from `ẏ = Σ φ̇_f G_f θ̇ + ∇g θ̈` and `ÿ = Σ φ̈_f G_f θ̇ + 2 Σ φ̇_f G_f θ̈ + ∇g θ⃛`.

use super::features::{AffineDynamics, Feature};
use super::springs::SpringSector;
use crate::coordinates::Coordinates;
use crate::error_system::{ErrorSystem, FeedforwardKind};
use nalgebra::{DMatrix, DVector};

/// Proven bounds on the desired state's time derivatives (working coordinates, all `n`).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct DesiredRates {
    /// `sup|θ̇_d|`, `sup|θ̈_d|`, `sup|θ⃛_d|` per coordinate.
    pub(super) rates: [DVector<f64>; 3],
    /// `sup|d/dt g(θ_ld)|` (link rows; zero on motor rows), N·m/s.
    pub(super) gravity_rate: DVector<f64>,
    /// `sup|δ̇_d,i|` of each nonlinear spring's desired deflection (`springs`' order), rad/s: FF7's
    /// `|y|/(N k_min)`, zero for the rigid baseline (`δ_d = 0`).
    pub(super) deflection_rate: Vec<f64>,
}

/// The bounds of the module docs for `system`'s feedforward from the link reference's proven
/// `[sup|θ̇_ld|, sup|θ̈_ld|, sup|θ⃛_ld|]` per joint.
pub(super) fn desired_rates<const M: usize>(
    system: &ErrorSystem<'_, M>,
    coordinates: &Coordinates,
    dynamics: &AffineDynamics,
    reference: &[[f64; 3]],
    (springs, step_s): (&[SpringSector], f64),
) -> DesiredRates {
    let n = 2 * M;
    let link = |k: usize| DVector::from_fn(M, |i, _| reference[i][k]);
    let (r1, r2, r3) = (link(0), link(1), link(2));
    let block = |a: &DMatrix<f64>| a.view((0, 0), (M, M)).abs();
    let grad = &dynamics.rbar_gradient;
    let mut g_hat = block(&grad.constant);
    for (_, a) in &grad.terms {
        g_hat += block(a);
    }
    let partial = |f: &Feature, r: &DVector<f64>| f.weighted(r.as_slice());
    let features = &dynamics.parametrization.features;
    let mut y = &g_hat * &r1;
    let mut y1 = &g_hat * &r2;
    let mut y2 = &g_hat * &r3;
    for (f, a) in &grad.terms {
        let (p1, p2) = (partial(&features[*f], &r1), partial(&features[*f], &r2));
        let a = block(a);
        y1 += &a * &r1 * p1;
        y2 += &a * &r1 * (p2 + p1 * p1) + &a * &r2 * (2.0 * p1);
    }
    let form = coordinates.form(&system.r);
    let motor_gain = |i: usize| match system.kind {
        // θ_md/N = θ_ld + g/(N²K): N²K is the link diagonal of the springs' R in these coordinates.
        FeedforwardKind::Ff7 => 1.0 / form[(i, i)],
        _ => 0.0,
    };
    let both = |link: &DVector<f64>, extra: &DVector<f64>| {
        DVector::from_fn(n, |i, _| if i < M { link[i] } else { link[i - M] + motor_gain(i - M) * extra[i - M] })
    };
    let mut rates = [both(&r1, &y), both(&r2, &y1), both(&r3, &y2)];
    let mut deflection_rate = vec![0.0; springs.len()];
    if system.kind == FeedforwardKind::Ff7 {
        // A nonlinear spring's δ_d = k_1⁻¹(g/N) (springs.rs): the linear rows above are replaced.
        let gear = system.plant().model().gear_ratio();
        for (sector, rate) in springs.iter().zip(deflection_rate.iter_mut()) {
            let (i, n) = (sector.joint, gear[sector.joint]);
            let (k_min, _) = sector.stiffness_range_nm_per_rad;
            let deflection_rate = y[i] / (n * k_min);
            *rate = deflection_rate;
            let deflection_acceleration =
                y1[i] / (n * k_min) + sector.curvature_bound_nm_per_rad2 * deflection_rate * deflection_rate / k_min;
            rates[0][M + i] = r1[i] + deflection_rate / n;
            rates[1][M + i] = r2[i] + deflection_acceleration / n;
            // θ̈_md may jump (module docs of springs.rs): its variation over one step, per step.
            rates[2][M + i] = r3[i] + 2.0 * deflection_acceleration / (n * step_s.max(f64::MIN_POSITIVE));
        }
    }
    y.extend(std::iter::repeat_n(0.0, M));
    DesiredRates { rates, gravity_rate: y, deflection_rate }
}

/// `sup|ȧ_{k,i}|` per part `k` (`k = 0` the constant part, `k = f + 1` feature `f`), the parts
/// `a_0 = −A_0θ̈_d − Σ_j θ̇_dj C^(j)_0 θ̇_d − D_0θ̇_d [− r(θ_d)]`, `a_f = −A_f θ̈_d − Σ_j θ̇_dj C^(j)_f θ̇_d`
/// of `w` (working coordinates; the bracket for the rigid baseline, whose
/// `r̄(θ_d) + Rθ_d = r(θ_d) = [g(θ_ld); 0]`).
fn part_rates(dynamics: &AffineDynamics, d0: &DMatrix<f64>, rigid: bool, bounds: &DesiredRates) -> Vec<DVector<f64>> {
    let [r1, r2, r3] = &bounds.rates;
    let n = r1.len();
    let k = dynamics.parametrization.features.len();
    let mut parts = vec![DVector::<f64>::zeros(n); k + 1];
    parts[0] += dynamics.mass.constant.abs() * r3 + d0.abs() * r2;
    for (f, a) in &dynamics.mass.terms {
        parts[f + 1] += a.abs() * r3;
    }
    for (j, slice) in dynamics.christoffel.iter().enumerate() {
        // d/dt (θ̇_j C θ̇) = θ̈_j C θ̇ + θ̇_j C θ̈.
        let rate = |c: &DMatrix<f64>| c.abs() * r1 * r2[j] + c.abs() * r2 * r1[j];
        parts[0] += rate(&slice.constant);
        for (f, a) in &slice.terms {
            parts[f + 1] += rate(a);
        }
    }
    if rigid {
        parts[0] += &bounds.gravity_rate;
    }
    parts
}

/// `sup|Ḟ_i|` of `F_i = Σ_k |a_{k,i}|` (the parts of [`part_rates`]): `Σ_k sup|ȧ_{k,i}|`.
pub(super) fn disturbance_rate(
    dynamics: &AffineDynamics,
    d0: &DMatrix<f64>,
    rigid: bool,
    bounds: &DesiredRates,
) -> DVector<f64> {
    let n = bounds.rates[0].len();
    part_rates(dynamics, d0, rigid, bounds).iter().fold(DVector::zeros(n), |acc, p| acc + p)
}

/// `sup|Ḟ_i|` of the tube's `F_i = |a_0 + Σ_f φ_f(θ_ld) a_f|_i + Σ_f ε_f |a_{f,i}|` (`setup.rs`):
/// `Σ_k sup|ȧ_{k,i}|` (`|φ_f| ≤ 1`) `+ Σ_f p_f sup|a_{f,i}|` (`|φ̇_f| ≤ p_f = Σ_j w_fj sup|θ̇_lj|`)
/// `+ Σ_f ε_f sup|ȧ_{f,i}|`, with `sup|a_f| ≤ |A_f| sup|θ̈_d| + Σ_j |C^(j)_f| sup|θ̇_d| sup|θ̇_dj|`.
pub(super) fn tube_disturbance_rate(
    dynamics: &AffineDynamics,
    d0: &DMatrix<f64>,
    rigid: bool,
    bounds: &DesiredRates,
    epsilon: &[f64],
) -> DVector<f64> {
    let [r1, r2, _] = &bounds.rates;
    let parts = part_rates(dynamics, d0, rigid, bounds);
    let mut out = parts.iter().fold(DVector::zeros(r1.len()), |acc, p| acc + p);
    let features = &dynamics.parametrization.features;
    let mut size = vec![DVector::<f64>::zeros(r1.len()); features.len()];
    for (f, a) in &dynamics.mass.terms {
        size[*f] += a.abs() * r2;
    }
    for (j, slice) in dynamics.christoffel.iter().enumerate() {
        for (f, a) in &slice.terms {
            size[*f] += a.abs() * r1 * r1[j];
        }
    }
    for (f, feature) in features.iter().enumerate() {
        let p = feature.weighted(&r1.as_slice()[..r1.len() / 2]);
        out += &size[f] * p + &parts[f + 1] * epsilon[f];
    }
    out
}
