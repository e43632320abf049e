//! The configuration dependence of a serial revolute chain as exact trigonometric polynomials,
//! and suprema and Lipschitz constants over all configurations derived from their coefficients.
//!
//! **Why exact.** In a serial chain of revolute joints the pose of body `k` is a product of
//! constant transforms and one rotation `R(θ_i)` per joint `i ≤ k`, so every entry of its pose
//! and of its body Jacobian `J_k` is a polynomial of degree ≤ 1 in each `(cos θ_i, sin θ_i)`.
//! `M(θ) = Σ_k J_kᵀ I_k J_k` (links and rotors; a rotor is symmetric about its axis, so its
//! angle does not enter) is therefore of degree ≤ 2 in each pair, i.e. a trigonometric
//! polynomial of degree ≤ 2 in each angle, and so is every derivative of it. Gravity
//! `g = Σ_k m_k J_{v,k}ᵀ g_0` is of degree ≤ 1 in each angle. A trigonometric polynomial of
//! degree ≤ `K` in each of `d` angles is determined by its values on the `(2K+1)^d` grid
//! `θ_a = 2πj/(2K+1)`: the real discrete Fourier transform along each axis is exact
//! ([`TrigPolynomial::interpolate`]). The claim is then checked at random configurations
//! ([`TrigPolynomial::max_residual`]): a prismatic joint, or any dependence of higher degree,
//! fails it.
//!
//! **Bounds.** Write `P(θ) = Σ_b A_b φ_b(θ)`, `φ_b = Π_a φ_{b_a}(θ_a)` with `φ ∈ {1, cos kθ,
//! sin kθ}`, and group the terms by their frequency tuple `f` (`f_a = k` of `b_a`). Within a group
//! the vector `(φ_b)_b` is the Kronecker product of one unit vector `(cos f_aθ_a, sin f_aθ_a)`
//! (or `1`) per axis, so it has unit norm and `‖P_f(θ)‖₂ ≤ ‖[A_b]_b‖₂` (the blocks side by
//! side). Differentiating along axis `a` maps `(cos, sin)` to `f_a(−sin, cos)`, again unit norm
//! times `f_a`. Hence, for every `θ`,
//!
//! `‖P(θ)‖₂ ≤ Σ_f ‖G_f‖₂` and `‖∂P/∂θ_a(θ)‖₂ ≤ L_a = Σ_f f_a ‖G_f‖₂`,
//!
//! `G_f` the group's blocks side by side (`‖G_f‖₂² = λ_max(Σ_b A_b A_bᵀ)`). Coefficients the
//! transform leaves at round-off level are dropped and their Frobenius norms added to both bounds
//! (times the largest frequency for `L_a`), so the bounds hold for the polynomial that was
//! interpolated, not only for its kept terms. Any function `q(θ)` that is 1-Lipschitz in `P` (a
//! norm, an extreme eigenvalue by Weyl's inequality) then changes by at most `Σ_a L_a|Δθ_a|`,
//! which turns the maximum of `q` on a grid into a proven supremum.

use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Degree per angle of a serial revolute chain's `M(θ)` and its derivatives (module docs).
pub const MASS_DEGREE: usize = 2;
/// Degree per angle of a serial revolute chain's gravity torques (module docs).
pub const GRAVITY_DEGREE: usize = 1;
/// Coefficients below this fraction of the largest value are round-off of the transform: dropped,
/// with their size added to the bounds.
const CHOP_RELATIVE: f64 = 1e-13;

/// A matrix-valued trigonometric polynomial of degree ≤ `degree` in each of `axes` angles.
#[derive(Clone, Debug, PartialEq)]
pub struct TrigPolynomial {
    axes: usize,
    degree: usize,
    rows: usize,
    cols: usize,
    /// Basis tuple (per axis: 0 → 1, `2k−1` → `cos kθ`, `2k` → `sin kθ`) → coefficient.
    terms: BTreeMap<Vec<u8>, DMatrix<f64>>,
    /// Frobenius norms of the dropped coefficients, summed.
    dropped: f64,
}

/// The frequency of one axis's basis index.
pub(crate) fn frequency(basis: u8) -> usize {
    usize::from(basis).div_ceil(2)
}

/// `φ_b(θ)` for one axis.
pub(crate) fn basis_value(basis: u8, angle: f64) -> f64 {
    let k = frequency(basis) as f64;
    match basis {
        0 => 1.0,
        b if b % 2 == 1 => (k * angle).cos(),
        _ => (k * angle).sin(),
    }
}

impl TrigPolynomial {
    /// Interpolate `f` (a `rows × cols` matrix of `axes` angles) on the `(2·degree+1)^axes` grid.
    /// Exact when `f` is a trigonometric polynomial of that degree per angle; check it with
    /// [`Self::max_residual`].
    pub fn interpolate(
        axes: usize,
        degree: usize,
        (rows, cols): (usize, usize),
        f: impl Fn(&[f64]) -> DMatrix<f64> + Sync,
    ) -> Self {
        let n = 2 * degree + 1;
        let points = n.pow(axes as u32);
        let entries = rows * cols;
        let step = std::f64::consts::TAU / n as f64;
        let index = |mut flat: usize| -> Vec<usize> {
            (0..axes)
                .map(|_| {
                    let j = flat % n;
                    flat /= n;
                    j
                })
                .collect()
        };
        let mut values: Vec<f64> = (0..points)
            .into_par_iter()
            .flat_map_iter(|p| {
                let angles: Vec<f64> = index(p).iter().map(|&j| j as f64 * step).collect();
                let v = f(&angles);
                assert_eq!(v.shape(), (rows, cols), "interpolated function's shape");
                v.as_slice().to_vec()
            })
            .collect();
        let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // The real DFT along each axis in turn: values at j = 0..n → coefficients of
        // [1, cos θ, sin θ, …, cos Kθ, sin Kθ].
        let mut stride = 1;
        let mut fiber = vec![0.0; n * entries];
        for _ in 0..axes {
            for base in 0..points {
                if (base / stride) % n != 0 {
                    continue;
                }
                for j in 0..n {
                    let at = (base + j * stride) * entries;
                    fiber[j * entries..(j + 1) * entries].copy_from_slice(&values[at..at + entries]);
                }
                for b in 0..n {
                    let k = frequency(b as u8) as f64;
                    let at = (base + b * stride) * entries;
                    for e in 0..entries {
                        let mut s = 0.0;
                        for j in 0..n {
                            let phase = k * j as f64 * step;
                            let w = match b {
                                0 => 1.0,
                                b if b % 2 == 1 => 2.0 * phase.cos(),
                                _ => 2.0 * phase.sin(),
                            };
                            s += w * fiber[j * entries + e];
                        }
                        values[at + e] = s / n as f64;
                    }
                }
            }
            stride *= n;
        }
        let mut terms = BTreeMap::new();
        let mut dropped = 0.0;
        for (p, chunk) in values.chunks_exact(entries).enumerate() {
            let a = DMatrix::from_column_slice(rows, cols, chunk);
            if a.amax() > CHOP_RELATIVE * scale {
                terms.insert(index(p).iter().map(|&j| j as u8).collect(), a);
            } else {
                dropped += a.norm();
            }
        }
        Self { axes, degree, rows, cols, terms, dropped }
    }

    /// The zero polynomial.
    pub fn zero(axes: usize, degree: usize, (rows, cols): (usize, usize)) -> Self {
        Self { axes, degree, rows, cols, terms: BTreeMap::new(), dropped: 0.0 }
    }

    /// The polynomial with coefficients `terms` (basis tuples as in [`Self::interpolate`]) and
    /// `dropped` the Frobenius norms of coefficients left out, summed.
    pub fn from_terms(
        axes: usize,
        degree: usize,
        (rows, cols): (usize, usize),
        terms: BTreeMap<Vec<u8>, DMatrix<f64>>,
        dropped: f64,
    ) -> Self {
        Self { axes, degree, rows, cols, terms, dropped }
    }

    /// The coefficients by basis tuple (per axis: 0 → 1, `2k−1` → `cos kθ`, `2k` → `sin kθ`).
    pub fn terms(&self) -> &BTreeMap<Vec<u8>, DMatrix<f64>> {
        &self.terms
    }

    /// Frobenius norms of the coefficients left out as round-off, summed.
    pub fn dropped(&self) -> f64 {
        self.dropped
    }

    /// Number of angles.
    pub fn axes(&self) -> usize {
        self.axes
    }

    /// Kept terms.
    pub fn term_count(&self) -> usize {
        self.terms.len()
    }

    /// `P(θ)`.
    pub fn at(&self, angles: &[f64]) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(self.rows, self.cols);
        for (b, a) in &self.terms {
            let w: f64 = b.iter().zip(angles).map(|(&b, &t)| basis_value(b, t)).product();
            out += a * w;
        }
        out
    }

    /// Largest `|P(θ) − f(θ)|` (entries) at `samples` random configurations in `[−π, π)`, and
    /// the largest `|f|` seen there.
    pub fn max_residual(&self, samples: usize, seed: u64, f: impl Fn(&[f64]) -> DMatrix<f64>) -> (f64, f64) {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let (mut residual, mut scale) = (0.0f64, 0.0f64);
        for _ in 0..samples {
            let a: Vec<f64> =
                (0..self.axes).map(|_| rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)).collect();
            let v = f(&a);
            residual = residual.max((self.at(&a) - &v).amax());
            scale = scale.max(v.amax());
        }
        (residual, scale)
    }

    /// The same polynomial with every coefficient mapped by the linear `map` (a change of
    /// coordinates, picking a row), the dropped part scaled by `map`'s gain `gain ≥ ‖map‖`.
    pub fn map(&self, gain: f64, map: impl Fn(&DMatrix<f64>) -> DMatrix<f64>) -> Self {
        let terms: BTreeMap<Vec<u8>, DMatrix<f64>> = self.terms.iter().map(|(b, a)| (b.clone(), map(a))).collect();
        let (rows, cols) = terms.values().next().map_or((self.rows, self.cols), |a| a.shape());
        Self { rows, cols, terms, dropped: self.dropped * gain, ..*self }
    }

    /// `∂P/∂θ_axis`, exact.
    pub fn derivative(&self, axis: usize) -> Self {
        let mut terms = BTreeMap::new();
        for (b, a) in &self.terms {
            let k = frequency(b[axis]) as f64;
            if b[axis] == 0 {
                continue;
            }
            // d/dθ cos kθ = −k sin kθ (index +1); d/dθ sin kθ = k cos kθ (index −1).
            let mut to = b.clone();
            let sign = if b[axis] % 2 == 1 {
                to[axis] += 1;
                -k
            } else {
                to[axis] -= 1;
                k
            };
            terms.insert(to, a * sign);
        }
        Self {
            axes: self.axes,
            degree: self.degree,
            rows: self.rows,
            cols: self.cols,
            terms,
            dropped: self.dropped * self.degree as f64,
        }
    }

    /// `Σ_i w_i P_i` term by term (the polynomials must have equal axes and shape).
    pub fn combine(parts: &[(f64, &Self)]) -> Self {
        let first = parts[0].1;
        let mut terms: BTreeMap<Vec<u8>, DMatrix<f64>> = BTreeMap::new();
        let mut dropped = 0.0;
        for (w, p) in parts {
            assert_eq!((p.axes, p.rows, p.cols), (first.axes, first.rows, first.cols), "combined polynomials' shapes");
            for (b, a) in &p.terms {
                let e = terms.entry(b.clone()).or_insert_with(|| DMatrix::zeros(p.rows, p.cols));
                *e += a * *w;
            }
            dropped += w.abs() * p.dropped;
        }
        let degree = parts.iter().map(|(_, p)| p.degree).max().unwrap_or(0);
        Self { axes: first.axes, degree, rows: first.rows, cols: first.cols, terms, dropped }
    }

    /// Entry-wise assembly `Q_rc = Σ_s w_s (P_{i_s})_{r_s c_s}` (e.g. Christoffel symbols from
    /// the derivatives of `M`): `entry(r, c)` lists the `(weight, polynomial, row, col)`.
    pub fn assemble(
        (rows, cols): (usize, usize),
        parts: &[&Self],
        entry: impl Fn(usize, usize) -> Vec<(f64, usize, usize, usize)>,
    ) -> Self {
        let first = parts[0];
        let mut terms: BTreeMap<Vec<u8>, DMatrix<f64>> = BTreeMap::new();
        let mut dropped = 0.0f64;
        for r in 0..rows {
            for c in 0..cols {
                for (w, p, pr, pc) in entry(r, c) {
                    for (b, a) in &parts[p].terms {
                        terms.entry(b.clone()).or_insert_with(|| DMatrix::zeros(rows, cols))[(r, c)] += w * a[(pr, pc)];
                    }
                    dropped += w.abs() * parts[p].dropped;
                }
            }
        }
        let degree = parts.iter().map(|p| p.degree).max().unwrap_or(0);
        Self { axes: first.axes, degree, rows, cols, terms, dropped }
    }

    /// Spectral norms `‖G_f‖₂` of the frequency groups, with their frequency tuples.
    fn group_norms(&self) -> Vec<(Vec<usize>, f64)> {
        let mut gram: BTreeMap<Vec<usize>, DMatrix<f64>> = BTreeMap::new();
        for (b, a) in &self.terms {
            let f: Vec<usize> = b.iter().map(|&x| frequency(x)).collect();
            *gram.entry(f).or_insert_with(|| DMatrix::zeros(self.rows, self.rows)) += a * a.transpose();
        }
        gram.into_iter().map(|(f, g)| (f, g.symmetric_eigenvalues().max().max(0.0).sqrt())).collect()
    }

    /// `sup_θ ‖P(θ)‖₂ ≤ Σ_f ‖G_f‖₂` (module docs).
    pub fn norm_bound(&self) -> f64 {
        self.group_norms().iter().map(|(_, n)| n).sum::<f64>() + self.dropped
    }

    /// Per axis `a`: `sup_θ ‖∂P/∂θ_a(θ)‖₂ ≤ Σ_f f_a ‖G_f‖₂` (module docs).
    pub fn lipschitz(&self) -> Vec<f64> {
        let groups = self.group_norms();
        (0..self.axes)
            .map(|a| groups.iter().map(|(f, n)| f[a] as f64 * n).sum::<f64>() + self.degree as f64 * self.dropped)
            .collect()
    }
}

/// A chain that is not trigonometric of the stated degree (a prismatic joint, or a model the
/// theorem of the module docs does not cover).
#[derive(Clone, Debug, PartialEq)]
pub struct NotTrigonometric {
    /// `M(θ)` or `g(θ)`.
    pub quantity: &'static str,
    /// Largest residual at the check configurations over the largest entry there.
    pub relative_residual: f64,
}

impl std::fmt::Display for NotTrigonometric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} is not a trigonometric polynomial of the serial-revolute degree (relative residual {:.1e})",
            self.quantity, self.relative_residual
        )
    }
}

/// Largest relative residual accepted: the interpolation is exact up to floating-point rounding.
pub const CHAIN_RESIDUAL_TOLERANCE: f64 = 1e-9;

/// A plant's configuration dependence as exact polynomials in its link angles `θ_l` (`q` =
/// `[θ_l; θ_m]`, `n = 2m`; the rotor angles do not enter).
#[derive(Clone, Debug, PartialEq)]
pub struct ChainPolynomials {
    /// `M(θ)`, `n × n`.
    pub mass: TrigPolynomial,
    /// `∂M/∂q_i`, `i = 0..n` (zero for the rotor angles).
    pub mass_derivatives: Vec<TrigPolynomial>,
    /// The Christoffel slices `C^(i)` of [`crate::error_system::christoffel_slices`].
    pub christoffel: Vec<TrigPolynomial>,
    /// The controller model's gravity torques `g(θ_l)`, `m × 1`.
    pub gravity: TrigPolynomial,
    /// `∇g`, `m × m` (column `c`: `∂g/∂θ_c`).
    pub gravity_gradient: TrigPolynomial,
}

impl ChainPolynomials {
    /// Interpolate `plant`'s `M` and its model's gravity, and check both at random
    /// configurations (random rotor angles too).
    pub fn of<const M: usize>(plant: &plant::plant::Plant<M>) -> Result<Self, NotTrigonometric> {
        let n = 2 * M;
        let q_of = |a: &[f64], motor: &[f64]| -> Vec<f64> { a.iter().chain(motor).copied().collect() };
        let zeros = [0.0; M];
        let mass = TrigPolynomial::interpolate(M, MASS_DEGREE, (n, n), |a| {
            crate::error_system::mass_matrix(plant, &q_of(a, &zeros))
        });
        let motor: Vec<f64> = (0..M).map(|i| 0.7 * i as f64 - 1.1).collect();
        let (res, scale) = mass.max_residual(32, 0x7219, |a| crate::error_system::mass_matrix(plant, &q_of(a, &motor)));
        let check = |quantity, res: f64, scale: f64| {
            let relative_residual = res / scale.max(f64::MIN_POSITIVE);
            if relative_residual > CHAIN_RESIDUAL_TOLERANCE {
                Err(NotTrigonometric { quantity, relative_residual })
            } else {
                Ok(())
            }
        };
        check("M(θ)", res, scale)?;
        let model = plant.model().gravity();
        let torques = |a: &[f64]| {
            let ql: [f64; M] = core::array::from_fn(|i| a[i]);
            DMatrix::from_column_slice(M, 1, &model.torques(&ql))
        };
        let gravity = TrigPolynomial::interpolate(M, GRAVITY_DEGREE, (M, 1), torques);
        let (res, scale) = gravity.max_residual(32, 0x7220, torques);
        check("g(θ)", res, scale)?;
        let mut mass_derivatives: Vec<TrigPolynomial> = (0..M).map(|i| mass.derivative(i)).collect();
        mass_derivatives.extend((0..M).map(|_| TrigPolynomial::zero(M, MASS_DEGREE, (n, n))));
        let parts: Vec<&TrigPolynomial> = mass_derivatives.iter().collect();
        // C^(i)_kj = ½(∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k), only link-angle derivatives non-zero.
        let christoffel = (0..n)
            .map(|i| {
                TrigPolynomial::assemble((n, n), &parts, |k, j| {
                    let mut e = Vec::new();
                    if i < M {
                        e.push((0.5, i, k, j));
                    }
                    if j < M {
                        e.push((0.5, j, k, i));
                    }
                    if k < M {
                        e.push((-0.5, k, i, j));
                    }
                    e
                })
            })
            .collect();
        let columns: Vec<TrigPolynomial> = (0..M).map(|c| gravity.derivative(c)).collect();
        let parts: Vec<&TrigPolynomial> = columns.iter().collect();
        let gravity_gradient = TrigPolynomial::assemble((M, M), &parts, |r, c| vec![(1.0, c, r, 0)]);
        Ok(Self { mass, mass_derivatives, christoffel, gravity, gravity_gradient })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A polynomial with known coefficients: `[[1 + 2cos θ0 sin 2θ1, 3 sin θ0], [cos 2θ1, 0]]`.
    fn known(a: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(
            2,
            2,
            &[1.0 + 2.0 * a[0].cos() * (2.0 * a[1]).sin(), 3.0 * a[0].sin(), (2.0 * a[1]).cos(), 0.0],
        )
    }

    #[test]
    fn interpolation_recovers_the_coefficients_and_values() {
        let p = TrigPolynomial::interpolate(2, 2, (2, 2), known);
        // Terms: constant, cos θ0 sin 2θ1, sin θ0, cos 2θ1.
        assert_eq!(p.term_count(), 4, "{:?}", p.terms.keys().collect::<Vec<_>>());
        assert!((p.terms[&vec![1, 4]][(0, 0)] - 2.0).abs() < 1e-14);
        assert!((p.terms[&vec![2, 0]][(0, 1)] - 3.0).abs() < 1e-14);
        let (res, scale) = p.max_residual(200, 7, known);
        assert!(res < 1e-13 * scale, "{res}");
        // A cos 3θ term is beyond degree 2: the residual check sees it.
        let cubic = |a: &[f64]| known(a) + DMatrix::from_element(2, 2, 0.1 * (3.0 * a[0]).cos());
        let q = TrigPolynomial::interpolate(2, 2, (2, 2), cubic);
        assert!(q.max_residual(200, 7, cubic).0 > 0.05);
    }

    #[test]
    fn derivative_and_bounds_match_closed_forms() {
        let p = TrigPolynomial::interpolate(2, 2, (2, 2), known);
        let d1 = p.derivative(1);
        let a = [0.3f64, -1.2];
        // ∂/∂θ1: [[4 cos θ0 cos 2θ1, 0], [−2 sin 2θ1, 0]].
        let want = DMatrix::from_row_slice(
            2,
            2,
            &[4.0 * a[0].cos() * (2.0 * a[1]).cos(), 0.0, -2.0 * (2.0 * a[1]).sin(), 0.0],
        );
        assert!((d1.at(&a) - want).amax() < 1e-13);
        // Groups: f = (0,0): ‖[[1,0],[0,0]]‖ = 1; (1,2): the cos θ0 sin 2θ1 block, 2; (1,0): 3;
        // (0,2): 1. Norm bound 7; L_0 = 2 + 3 = 5; L_1 = 2·2 + 2·1 = 6.
        assert!((p.norm_bound() - 7.0).abs() < 1e-12, "{}", p.norm_bound());
        let l = p.lipschitz();
        assert!((l[0] - 5.0).abs() < 1e-12 && (l[1] - 6.0).abs() < 1e-12, "{l:?}");
        // The bounds hold at dense samples (and are not far above them here).
        let mut worst = [0.0f64; 3];
        for i in 0..200 {
            for j in 0..200 {
                let t = [i as f64 * 0.0314, j as f64 * 0.0314];
                worst[0] = worst[0].max(p.at(&t).norm());
                worst[1] = worst[1].max(p.derivative(0).at(&t).norm());
                worst[2] = worst[2].max(d1.at(&t).norm());
            }
        }
        assert!(worst[0] <= p.norm_bound() && worst[1] <= l[0] && worst[2] <= l[1], "{worst:?}");
    }

    #[test]
    fn combine_and_assemble_are_linear_term_by_term() {
        let p = TrigPolynomial::interpolate(2, 2, (2, 2), known);
        let d0 = p.derivative(0);
        let s = TrigPolynomial::combine(&[(2.0, &p), (-1.0, &d0)]);
        let t = TrigPolynomial::assemble((1, 1), &[&p, &d0], |_, _| vec![(1.0, 0, 0, 1), (0.5, 1, 1, 0)]);
        let a = [1.1, 0.4];
        assert!((s.at(&a) - (p.at(&a) * 2.0 - d0.at(&a))).amax() < 1e-13);
        assert!((t.at(&a)[(0, 0)] - (p.at(&a)[(0, 1)] + 0.5 * d0.at(&a)[(1, 0)])).abs() < 1e-13);
    }
    fn chain_matches_the_plant<const M: usize>(name: &str) {
        let arm = plant::load::load_named(name).unwrap();
        let plant = plant::plant::Plant::<M>::new(&arm).unwrap();
        let p = ChainPolynomials::of(&plant).unwrap_or_else(|e| panic!("{name}: {e}"));
        let gravity = plant.model().gravity();
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        let l = p.mass.lipschitz();
        let (mut worst_norm, mut worst_slope) = (0.0f64, vec![0.0f64; M]);
        for _ in 0..300 {
            let a: Vec<f64> = (0..M).map(|_| rng.random_range(-3.2..3.2)).collect();
            let q: Vec<f64> = a.iter().copied().chain((0..M).map(|_| rng.random_range(-9.0..9.0))).collect();
            let exact = crate::error_system::mass_derivatives(&plant, &q);
            let slices = crate::error_system::christoffel_slices(&exact);
            let scale = exact.iter().chain(&slices).map(|d| d.amax()).fold(1e-300, f64::max);
            for i in 0..2 * M {
                assert!((p.mass_derivatives[i].at(&a) - &exact[i]).amax() < 1e-9 * scale, "{name}: ∂M/∂q_{i}");
                assert!((p.christoffel[i].at(&a) - &slices[i]).amax() < 1e-9 * scale, "{name}: C^({i})");
            }
            let ql: [f64; M] = core::array::from_fn(|i| a[i]);
            let grad = p.gravity_gradient.at(&a);
            for c in 0..M {
                let e: [f64; M] = core::array::from_fn(|k| if k == c { 1.0 } else { 0.0 });
                let rate = gravity.torques_and_rate(&ql, &e).1;
                for r in 0..M {
                    assert!((grad[(r, c)] - rate[r]).abs() < 1e-9 * grad.amax().max(1e-300), "{name}: ∇g");
                }
            }
            let m = crate::error_system::mass_matrix(&plant, &q);
            let spectral = |m: &DMatrix<f64>| m.singular_values().max();
            worst_norm = worst_norm.max(spectral(&m));
            for (ax, w) in worst_slope.iter_mut().enumerate() {
                let mut b = q.clone();
                b[ax] += 1e-6;
                *w = w.max(spectral(&(crate::error_system::mass_matrix(&plant, &b) - &m)) / 1e-6);
            }
        }
        // The derived bounds hold at every sample (a difference quotient over 1e-6 rad: its
        // second-order error is far below the tolerance; its round-off is ~1e-16/1e-6 of ‖M‖).
        assert!(worst_norm <= p.mass.norm_bound(), "{name}: ‖M‖ {worst_norm} > {}", p.mass.norm_bound());
        for ax in 0..M {
            let round_off = 1e-8 * worst_norm;
            assert!(
                worst_slope[ax] <= l[ax] * (1.0 + 1e-4) + round_off,
                "{name}: axis {ax}: slope {} > {}",
                worst_slope[ax],
                l[ax]
            );
        }
        // Joint 1's axis is fixed in the base: M does not depend on θ_1.
        assert!(l[0] < 1e-9 * p.mass.norm_bound(), "{name}: L_0 = {}", l[0]);
    }

    #[test]
    fn shipped_chains_are_exact_trigonometric_polynomials() {
        chain_matches_the_plant::<2>("planar2");
        chain_matches_the_plant::<3>("rrr3");
        chain_matches_the_plant::<3>("ypr3");
        chain_matches_the_plant::<6>("puma6");
    }
}
