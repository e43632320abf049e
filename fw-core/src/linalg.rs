//! Small fixed-size linear algebra.
//!
//! Validation (f64, once) uses nalgebra's Cholesky for positive-definiteness and a pivoting
//! Gauss–Jordan inverse of our own (nalgebra's LU has panicking paths). The per-tick step only
//! multiplies [`BlockMatrix`]es by vectors.

use crate::scalar::Real;
use nalgebra::{Cholesky, SMatrix};

/// `M × M` row-major matrix.
pub type Mat<S, const M: usize> = [[S; M]; M];

/// The `M × M` identity.
pub fn identity<const M: usize>() -> Mat<f64, M> {
    core::array::from_fn(|i| core::array::from_fn(|j| if i == j { 1.0 } else { 0.0 }))
}

/// `A B`.
pub fn mat_mul<const M: usize>(a: &Mat<f64, M>, b: &Mat<f64, M>) -> Mat<f64, M> {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..M).map(|k| a[i][k] * b[k][j]).sum()))
}

/// `A − B`.
pub fn mat_sub<const M: usize>(a: &Mat<f64, M>, b: &Mat<f64, M>) -> Mat<f64, M> {
    core::array::from_fn(|i| core::array::from_fn(|j| a[i][j] - b[i][j]))
}

/// `diag(d)`.
pub fn diag<const M: usize>(d: &[f64; M]) -> Mat<f64, M> {
    core::array::from_fn(|i| core::array::from_fn(|j| if i == j { d[i] } else { 0.0 }))
}

/// Infinity norm (max absolute row sum).
pub fn norm_inf<const M: usize>(a: &Mat<f64, M>) -> f64 {
    a.iter().map(|row| row.iter().map(|x| libm::fabs(*x)).sum::<f64>()).fold(0.0, f64::max)
}

/// Inverse by Gauss–Jordan elimination with partial pivoting; `None` if a pivot is exactly zero
/// or not finite. Callers judge conditioning with [`norm_inf`] of the matrix and its inverse.
pub fn inverse<const M: usize>(a: &Mat<f64, M>) -> Option<Mat<f64, M>> {
    let mut m = *a;
    let mut inv = identity::<M>();
    for col in 0..M {
        let (pivot_row, pivot_abs) = (col..M)
            .map(|r| (r, libm::fabs(m[r][col])))
            .fold((col, -1.0), |best, cand| if cand.1 > best.1 { cand } else { best });
        if !(pivot_abs > 0.0 && pivot_abs.is_finite()) {
            return None;
        }
        m.swap(col, pivot_row);
        inv.swap(col, pivot_row);
        let p = m[col][col];
        for j in 0..M {
            m[col][j] /= p;
            inv[col][j] /= p;
        }
        for r in 0..M {
            if r != col {
                let f = m[r][col];
                if f != 0.0 {
                    for j in 0..M {
                        m[r][j] -= f * m[col][j];
                        inv[r][j] -= f * inv[col][j];
                    }
                }
            }
        }
    }
    inv.iter().all(|row| row.iter().all(|x| x.is_finite())).then_some(inv)
}

/// Smallest eigenvalue the Jacobi-scaled matrix (unit diagonal) must exceed to count as
/// positive definite: a semidefinite matrix must not pass on round-off.
pub const PD_MARGIN: f64 = 1e-9;

/// Positive-definiteness, with margin [`PD_MARGIN`], of the symmetric block matrix
/// `A = [[A11, A12], [A12ᵀ, A22]]`: after the scaling `D^{-1/2} A D^{-1/2}`, `D = diag(A)`, both
/// `Â22 − m I > 0` and `Â11 − m I − Â12 (Â22 − m I)⁻¹ Â12ᵀ > 0` (Schur complement).
/// `Err(true)` when the motor block `A22` fails, `Err(false)` when the complement (or `A11`) fails.
pub fn is_block_positive_definite<const M: usize>(
    a11: &Mat<f64, M>,
    a12: &Mat<f64, M>,
    a22: &Mat<f64, M>,
) -> Result<(), bool> {
    if (0..M).any(|i| a22[i][i].is_nan() || a22[i][i] <= 0.0) {
        return Err(true);
    }
    if (0..M).any(|i| a11[i][i].is_nan() || a11[i][i] <= 0.0) {
        return Err(false);
    }
    let s1: [f64; M] = core::array::from_fn(|i| 1.0 / libm::sqrt(a11[i][i]));
    let s2: [f64; M] = core::array::from_fn(|i| 1.0 / libm::sqrt(a22[i][i]));
    let shift = |i: usize, j: usize| if i == j { PD_MARGIN } else { 0.0 };
    let b11 = SMatrix::<f64, M, M>::from_fn(|i, j| s1[i] * a11[i][j] * s1[j] - shift(i, j));
    let b12 = SMatrix::<f64, M, M>::from_fn(|i, j| s1[i] * a12[i][j] * s2[j]);
    let b22 = SMatrix::<f64, M, M>::from_fn(|i, j| s2[i] * a22[i][j] * s2[j] - shift(i, j));
    let chol = Cholesky::new(b22).ok_or(true)?;
    let x = chol.solve(&b12.transpose()); // B22⁻¹ B12ᵀ
    let schur = b11 - b12 * x;
    let sym = (schur + schur.transpose()) * 0.5;
    Cholesky::new(sym).map(|_| ()).ok_or(false)
}

/// A constant `M × M` matrix for the per-tick step, stored by structure so the common cases
/// (zero, diagonal) cost nothing or `M` multiplies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BlockMatrix<S, const M: usize> {
    /// All zeros.
    Zero,
    /// Diagonal.
    Diagonal([S; M]),
    /// General.
    Dense(Mat<S, M>),
}

impl<const M: usize> BlockMatrix<f64, M> {
    /// Classify `a` by its exact zero pattern and convert it to scalar `S`.
    pub fn from_f64<S: Real>(a: &Mat<f64, M>) -> BlockMatrix<S, M> {
        let off_diagonal_zero = (0..M).all(|i| (0..M).all(|j| i == j || a[i][j] == 0.0));
        if off_diagonal_zero {
            if (0..M).all(|i| a[i][i] == 0.0) {
                BlockMatrix::Zero
            } else {
                BlockMatrix::Diagonal(core::array::from_fn(|i| S::from_f64(a[i][i])))
            }
        } else {
            BlockMatrix::Dense(a.map(|row| row.map(S::from_f64)))
        }
    }
}

impl<S: Real, const M: usize> BlockMatrix<S, M> {
    /// `A x`.
    #[inline]
    pub fn mul_vec(&self, x: &[S; M]) -> [S; M] {
        match self {
            BlockMatrix::Zero => [S::ZERO; M],
            BlockMatrix::Diagonal(d) => core::array::from_fn(|i| d[i] * x[i]),
            BlockMatrix::Dense(a) => core::array::from_fn(|i| {
                let mut acc = S::ZERO;
                for (aij, xj) in a[i].iter().zip(x.iter()) {
                    acc += *aij * *xj;
                }
                acc
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_jordan_inverse_of_pivot_needing_matrix() {
        let a = [[0.0, 2.0, 1.0], [1.0, 0.0, -3.0], [4.0, 1.0, 0.5]];
        let inv = inverse(&a).unwrap();
        let p = mat_mul(&a, &inv);
        for i in 0..3 {
            for j in 0..3 {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((p[i][j] - e).abs() < 1e-14);
            }
        }
        assert!(inverse(&[[1.0, 2.0], [2.0, 4.0]]).is_none());
    }

    #[test]
    fn block_positive_definiteness_matches_full_cholesky() {
        // [[2, 1], [1, 1]] blocks of 1×1: PD; [[1, 2], [2, 1]]: indefinite; A22 < 0 fails first.
        assert_eq!(is_block_positive_definite(&[[2.0]], &[[1.0]], &[[1.0]]), Ok(()));
        assert_eq!(is_block_positive_definite(&[[1.0]], &[[2.0]], &[[1.0]]), Err(false));
        assert_eq!(is_block_positive_definite(&[[1.0]], &[[0.0]], &[[-1.0]]), Err(true));
        // Semidefinite (the spring R without position gain) fails despite round-off.
        let (k, n) = (2.0e4 / 1.0e4, 100.0);
        assert_eq!(is_block_positive_definite(&[[k * n * n]], &[[-k * n]], &[[k]]), Err(false));
        assert_eq!(is_block_positive_definite(&[[k * n * n]], &[[-k * n]], &[[k + 1e-3]]), Ok(()));
    }

    #[test]
    fn block_matrix_structure_and_product() {
        let x = [1.0f32, -2.0];
        assert_eq!(BlockMatrix::from_f64::<f32>(&[[0.0, 0.0], [0.0, 0.0]]), BlockMatrix::Zero);
        let d = BlockMatrix::from_f64::<f32>(&[[3.0, 0.0], [0.0, 4.0]]);
        assert!(matches!(d, BlockMatrix::Diagonal(_)));
        assert_eq!(d.mul_vec(&x), [3.0, -8.0]);
        let g = BlockMatrix::from_f64::<f32>(&[[1.0, 2.0], [3.0, 4.0]]);
        assert_eq!(g.mul_vec(&x), [-3.0, -5.0]);
    }
}
