//! The configuration dependence made affine: `M(θ)`, the Christoffel slices `C^(j)(θ)` and
//! `∇r̄(θ)` of a planar arm as affine functions of the features `cos`, `sin` of the partial sums
//! `θ_i + … + θ_k` ([`Parametrization::planar`]), fitted by least squares and **checked** at
//! fresh random configurations (rejected above
//! [`SdpOptions::fit_tolerance`](super::SdpOptions::fit_tolerance): e.g. a spatial arm).
//! Each feature ranges over `[−1, 1]`: the parameter box whose vertices [`super::lmi`] builds.

use super::error::SdpError;
use crate::coordinates::Coordinates;
use crate::error_system::{ErrorSystem, christoffel_slices, mass_derivatives, mass_matrix};
use crate::trig::{ChainPolynomials, MASS_DEGREE, TrigPolynomial};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use std::collections::{BTreeMap, BTreeSet};

/// A trigonometric function of a partial sum of link angles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Feature {
    /// `cos(θ_first + … + θ_last)` (0-based link indices, inclusive).
    Cos {
        /// First link.
        first: usize,
        /// Last link.
        last: usize,
    },
    /// `sin(θ_first + … + θ_last)`.
    Sin {
        /// First link.
        first: usize,
        /// Last link.
        last: usize,
    },
    /// `Π_a φ_{b_a}(θ_a)` with `φ_0 = 1`, `φ_{2k−1} = cos kθ`, `φ_{2k} = sin kθ`: one basis term of
    /// a serial chain's exact trigonometric polynomial ([`crate::trig`]). Axes past the chain's
    /// joints are `0`.
    Product {
        /// Per-axis basis index.
        basis: [u8; MAX_PRODUCT_AXES],
    },
}

/// Joints a [`Feature::Product`] can span.
pub const MAX_PRODUCT_AXES: usize = 8;

impl Feature {
    /// Value at link angles `link_rad`.
    pub fn value(&self, link_rad: &[f64]) -> f64 {
        match *self {
            Feature::Cos { first, last } => link_rad[first..=last].iter().sum::<f64>().cos(),
            Feature::Sin { first, last } => link_rad[first..=last].iter().sum::<f64>().sin(),
            Feature::Product { basis } => {
                basis.iter().zip(link_rad).map(|(&b, &t)| crate::trig::basis_value(b, t)).product()
            }
        }
    }

    /// `Σ_a w_a r_a` with `w_a` the feature's slope along link `a` (`1` on a partial sum's links,
    /// the frequency `k` for a product's `cos kθ_a`, `sin kθ_a`): since every factor is within
    /// `[−1, 1]` with unit-bounded derivatives, `|φ(θ) − φ(θ')| ≤ Σ_a w_a|θ_a − θ'_a|`,
    /// `|φ̇| ≤ Σ_a w_a|θ̇_a|` and `|φ̈| ≤ Σ_a w_a|θ̈_a| + (Σ_a w_a|θ̇_a|)²`.
    pub fn weighted(&self, r: &[f64]) -> f64 {
        match *self {
            Feature::Cos { first, last } | Feature::Sin { first, last } => r[first..=last].iter().sum(),
            Feature::Product { basis } => {
                basis.iter().zip(r).map(|(&b, &x)| crate::trig::frequency(b) as f64 * x).sum()
            }
        }
    }

    /// Report label, 1-based joints: `cos(θ1+θ2)`.
    pub fn label(&self) -> String {
        let (f, first, last) = match *self {
            Feature::Cos { first, last } => ("cos", first, last),
            Feature::Sin { first, last } => ("sin", first, last),
            Feature::Product { basis } => {
                let factors: Vec<String> = basis
                    .iter()
                    .enumerate()
                    .filter(|(_, b)| **b != 0)
                    .map(|(a, &b)| {
                        let k = crate::trig::frequency(b);
                        let trig = if b % 2 == 1 { "cos" } else { "sin" };
                        if k == 1 { format!("{trig} θ{}", a + 1) } else { format!("{trig} {k}θ{}", a + 1) }
                    })
                    .collect();
                return factors.join("·");
            }
        };
        let sum: Vec<String> = (first..=last).map(|i| format!("θ{}", i + 1)).collect();
        format!("{f}({})", sum.join("+"))
    }
}

/// The features `M(θ)`, `C^(j)(θ)` and `∇r̄(θ)` are claimed affine in.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Parametrization {
    /// Features (each ranges over `[−1, 1]`).
    pub features: Vec<Feature>,
}

impl Parametrization {
    /// Planar arm with `m` parallel revolute joints: `cos`, `sin` of every `θ_i + … + θ_k`.
    pub fn planar(m: usize) -> Self {
        let mut features = Vec::new();
        for first in 0..m {
            for last in first..m {
                features.push(Feature::Cos { first, last });
                features.push(Feature::Sin { first, last });
            }
        }
        Self { features }
    }
}

/// An affine matrix function `A(φ) = A_0 + Σ_k φ_k A_k` over the features that matter.
#[derive(Clone, Debug, PartialEq)]
pub struct AffineMatrix {
    /// `A_0`.
    pub constant: DMatrix<f64>,
    /// `(feature index, A_k)` for the features with `A_k ≠ 0`.
    pub terms: Vec<(usize, DMatrix<f64>)>,
    /// Largest fit residual at the check configurations (absolute, max entry).
    pub residual: f64,
}

impl AffineMatrix {
    /// Evaluate at feature values `phi`.
    pub fn at(&self, phi: &[f64]) -> DMatrix<f64> {
        self.terms.iter().fold(self.constant.clone(), |acc, (k, a)| acc + a * phi[*k])
    }

    /// Evaluate at link angles `link_rad`.
    pub fn at_angles(&self, features: &[Feature], link_rad: &[f64]) -> DMatrix<f64> {
        self.terms.iter().fold(self.constant.clone(), |acc, (k, a)| acc + a * features[*k].value(link_rad))
    }

    /// Per link `a`, `L_a ≥ sup_θ ‖∂A/∂θ_a(θ)‖₂` ([`TrigPolynomial::lipschitz`], derived from the
    /// coefficients; the fit's residual is added to both ends); `None` unless every feature is a
    /// [`Feature::Product`].
    pub fn lipschitz(&self, features: &[Feature], axes: usize) -> Option<Vec<f64>> {
        let mut terms = BTreeMap::new();
        terms.insert(vec![0u8; axes], self.constant.clone());
        for (k, a) in &self.terms {
            let Feature::Product { basis } = features[*k] else { return None };
            terms.insert(basis[..axes].to_vec(), a.clone());
        }
        let shape = self.constant.shape();
        // The residual bounds entries: its Frobenius norm is at most √(entries) times it.
        let residual = self.residual * ((shape.0 * shape.1) as f64).sqrt();
        Some(TrigPolynomial::from_terms(axes, MASS_DEGREE, shape, terms, residual).lipschitz())
    }
}

/// `M`, the Christoffel slices and `∇r̄` of an arm as affine functions of the features, in the
/// working coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct AffineDynamics {
    /// The features.
    pub parametrization: Parametrization,
    /// `M(θ)`.
    pub mass: AffineMatrix,
    /// `C^(j)(θ)`, `j = 0..n` (velocity coordinate `j`).
    pub christoffel: Vec<AffineMatrix>,
    /// `∇r̄(θ)` (`n × n`).
    pub rbar_gradient: AffineMatrix,
}

/// Fit `f(θ)` (an `n × n` matrix) as affine in the features, and check the fit elsewhere.
fn fit(
    name: &str,
    parametrization: &Parametrization,
    m: usize,
    tolerance: f64,
    f: impl Fn(&[f64]) -> DMatrix<f64>,
) -> Result<AffineMatrix, SdpError> {
    let k = parametrization.features.len();
    let mut rng = rand::rngs::StdRng::seed_from_u64(0x5d9);
    let sample = |rng: &mut rand::rngs::StdRng| -> Vec<f64> { (0..m).map(|_| rng.random_range(-3.2..3.2)).collect() };
    let fit_points: Vec<Vec<f64>> = (0..(4 * (k + 1)).max(12)).map(|_| sample(&mut rng)).collect();
    let phi_row = |a: &[f64]| -> Vec<f64> {
        let mut r = vec![1.0];
        r.extend(parametrization.features.iter().map(|ft| ft.value(a)));
        r
    };
    let design = DMatrix::from_fn(fit_points.len(), k + 1, |r, c| phi_row(&fit_points[r])[c]);
    let values: Vec<DMatrix<f64>> = fit_points.iter().map(|a| f(a)).collect();
    let (rows, cols) = values[0].shape();
    let svd = design.clone().svd(true, true);
    let mut coeffs: Vec<DMatrix<f64>> = vec![DMatrix::zeros(rows, cols); k + 1];
    for r in 0..rows {
        for c in 0..cols {
            let y = DVector::from_fn(values.len(), |i, _| values[i][(r, c)]);
            let sol = svd.solve(&y, 1e-12).map_err(|e| SdpError::Unsupported(format!("least squares: {e}")))?;
            for j in 0..=k {
                coeffs[j][(r, c)] = sol[j];
            }
        }
    }
    let scale = values.iter().map(|v| v.amax()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    // Round-off of the least squares (entries ~1e-17 where the truth is 0) is chopped; the
    // residual check below is done on the chopped fit.
    for a in &mut coeffs {
        a.apply(|v| {
            if v.abs() <= tolerance * scale {
                *v = 0.0;
            }
        });
    }
    let mut terms = Vec::new();
    for (j, a) in coeffs.iter().enumerate().skip(1) {
        if a.amax() > tolerance * scale {
            terms.push((j - 1, a.clone()));
        }
    }
    let affine = AffineMatrix { constant: coeffs[0].clone(), terms, residual: 0.0 };
    let mut residual = 0.0f64;
    for _ in 0..24 {
        let a = sample(&mut rng);
        let phi: Vec<f64> = parametrization.features.iter().map(|ft| ft.value(&a)).collect();
        residual = residual.max((affine.at(&phi) - f(&a)).amax());
    }
    if residual > tolerance * scale {
        return Err(SdpError::NotAffine { quantity: name.into(), relative_residual: residual / scale });
    }
    Ok(AffineMatrix { residual, ..affine })
}

/// Fit `M`, the Christoffel slices and `∇r̄` of `system`'s arm in `coordinates`.
pub fn affine_dynamics<const M: usize>(
    system: &ErrorSystem<'_, M>,
    coordinates: &Coordinates,
    parametrization: &Parametrization,
    tolerance: f64,
) -> Result<AffineDynamics, SdpError> {
    let plant = system.plant();
    let n = 2 * M;
    // Rotor angles must not matter: evaluate at an arbitrary motor configuration.
    let q_of = |a: &[f64]| -> Vec<f64> {
        let mut q = a.to_vec();
        q.extend((0..M).map(|i| 0.7 * i as f64 - 1.1 + 0.3 * a[i]));
        q
    };
    let mass = fit("M(θ)", parametrization, M, tolerance, |a| coordinates.form(&mass_matrix(plant, &q_of(a))))?;
    let mut christoffel = Vec::with_capacity(n);
    for j in 0..n {
        let slice = fit(&format!("C^({})(θ)", j + 1), parametrization, M, tolerance, |a| {
            let dm: Vec<DMatrix<f64>> = mass_derivatives(plant, &q_of(a))
                .iter()
                .enumerate()
                .map(|(i, d)| coordinates.form_derivative(i, d))
                .collect();
            christoffel_slices(&dm)[j].clone()
        })?;
        christoffel.push(slice);
    }
    let gravity = plant.model().gravity();
    let rbar_gradient = fit("∇r̄(θ)", parametrization, M, tolerance, |a| {
        let ql: [f64; M] = core::array::from_fn(|i| a[i]);
        DMatrix::from_fn(n, n, |r, c| {
            if r < M && c < M {
                let e: [f64; M] = core::array::from_fn(|k| if k == c { 1.0 } else { 0.0 });
                gravity.torques_and_rate(&ql, &e).1[r] / (coordinates.scale[r] * coordinates.scale[c])
            } else {
                0.0
            }
        })
    })?;
    Ok(AffineDynamics { parametrization: parametrization.clone(), mass, christoffel, rbar_gradient })
}

/// `M`, the Christoffel slices and `∇r̄` of a serial revolute chain (spatial or planar) in the
/// working coordinates, exactly: the chain's trigonometric polynomials of [`crate::trig`]
/// (interpolated and checked there), one [`Feature::Product`] per basis term that occurs. The
/// residual of each matrix is the size of the coefficients the interpolation left out as
/// round-off.
pub fn chain_affine_dynamics<const M: usize>(
    system: &ErrorSystem<'_, M>,
    coordinates: &Coordinates,
) -> Result<AffineDynamics, SdpError> {
    if M > MAX_PRODUCT_AXES {
        return Err(SdpError::Unsupported(format!("{M} joints: products of at most {MAX_PRODUCT_AXES} angles")));
    }
    let n = 2 * M;
    let chain = ChainPolynomials::of(system.plant()).map_err(|e| SdpError::Unsupported(e.to_string()))?;
    // Working-coordinate coefficients by basis tuple.
    let mass: BTreeMap<Vec<u8>, DMatrix<f64>> =
        chain.mass.terms().iter().map(|(b, a)| (b.clone(), coordinates.form(a))).collect();
    let keys: BTreeSet<Vec<u8>> = chain.mass_derivatives.iter().flat_map(|p| p.terms().keys().cloned()).collect();
    let mut slices: Vec<BTreeMap<Vec<u8>, DMatrix<f64>>> = vec![BTreeMap::new(); n];
    for key in &keys {
        let dm: Vec<DMatrix<f64>> = chain
            .mass_derivatives
            .iter()
            .enumerate()
            .map(|(i, p)| {
                p.terms().get(key).map_or_else(|| DMatrix::zeros(n, n), |a| coordinates.form_derivative(i, a))
            })
            .collect();
        for (j, c) in christoffel_slices(&dm).into_iter().enumerate() {
            if c.amax() > 0.0 {
                slices[j].insert(key.clone(), c);
            }
        }
    }
    let gradient: BTreeMap<Vec<u8>, DMatrix<f64>> = chain
        .gravity_gradient
        .terms()
        .iter()
        .map(|(b, a)| {
            let g = DMatrix::from_fn(n, n, |r, c| {
                if r < M && c < M { a[(r, c)] / (coordinates.scale[r] * coordinates.scale[c]) } else { 0.0 }
            });
            (b.clone(), g)
        })
        .collect();
    let zero = vec![0u8; M];
    let all: BTreeSet<Vec<u8>> = mass
        .keys()
        .chain(slices.iter().flat_map(|s| s.keys()))
        .chain(gradient.keys())
        .filter(|k| **k != zero)
        .cloned()
        .collect();
    let index: BTreeMap<Vec<u8>, usize> = all.iter().enumerate().map(|(i, k)| (k.clone(), i)).collect();
    let features: Vec<Feature> = all
        .iter()
        .map(|k| {
            let mut basis = [0u8; MAX_PRODUCT_AXES];
            basis[..M].copy_from_slice(k);
            Feature::Product { basis }
        })
        .collect();
    let affine = |terms: &BTreeMap<Vec<u8>, DMatrix<f64>>, residual: f64| AffineMatrix {
        constant: terms.get(&zero).cloned().unwrap_or_else(|| DMatrix::zeros(n, n)),
        terms: terms.iter().filter(|(k, _)| **k != zero).map(|(k, a)| (index[k], a.clone())).collect(),
        residual,
    };
    let scale_min = coordinates.scale.iter().copied().fold(f64::INFINITY, f64::min);
    // Dropped coefficients (plant coordinates) through the diagonal change: gain ≤ 1/t_min².
    let form_gain = 1.0 / (scale_min * scale_min);
    let derivative_dropped: f64 = chain.mass_derivatives.iter().map(TrigPolynomial::dropped).sum();
    Ok(AffineDynamics {
        parametrization: Parametrization { features },
        mass: affine(&mass, chain.mass.dropped() * form_gain),
        christoffel: slices.iter().map(|s| affine(s, 1.5 * derivative_dropped * form_gain / scale_min)).collect(),
        rbar_gradient: affine(&gradient, chain.gravity_gradient.dropped() * form_gain),
    })
}
