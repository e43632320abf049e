//! Rigid-body dynamics of the tree of link and rotor bodies (Featherstone's spatial algebra):
//! the mass matrix `M(q)` by the composite-rigid-body algorithm, the bias `C(q, q̇) q̇` (and,
//! as a cross-check, gravity) by recursive Newton–Euler, and the Christoffel-form `C(q, q̇)` of
//! (3.4)ff from the exact derivatives `∂M/∂q_i` (dual numbers through the same CRBA).
//!
//! Coordinates `q = [θ_l; θ_m]` (docs/DESIGN.md). Body `i < m` is link `i`; body `m + i` is rotor
//! `i`, a body spinning about joint `i`'s axis at joint `i`'s origin, parented to link `i−1`
//! ([`RotorMounting::PrecedingLink`]) or, for [`RotorMounting::Inertial`], to the base with only
//! its axial inertia (its mass and transverse inertia are then rigidly added to link `i−1`).

use crate::arm::{Arm, RotorMounting};
use crate::spatial::{self, M6, Transform, V6};
use fw_core::Real;
use fw_core::gravity::rpy_to_rotation;
use fw_core::scalar::{Dual, Lift};

/// The most bodies [`Dynamics::mass_matrix_and_bias_into`] handles: two per joint of the largest
/// arm fw-core supports (7 joints).
pub const MAX_BODIES: usize = 14;

/// Velocities, accelerations and forces of the bodies, RNEA's scratch.
type RneaScratch<'a, T> = (&'a mut [V6<T>], &'a mut [V6<T>], &'a mut [V6<T>]);

/// One body of the kinematic tree.
#[derive(Clone, Debug, PartialEq)]
struct TreeBody {
    parent: Option<usize>,
    /// Parent body frame → this joint's frame at `q_i = 0`.
    tree: Transform<f64>,
    /// Unit joint axis in the joint frame.
    axis: [f64; 3],
    /// Spatial inertia in the body frame.
    inertia: M6<f64>,
}

/// The tree and its constant data; evaluation takes `q`, `q̇`.
#[derive(Clone, Debug, PartialEq)]
pub struct Dynamics {
    joints: usize,
    bodies: Vec<TreeBody>,
    gravity_m_per_s2: [f64; 3],
    /// For a rotor on a preceding link: its inertia in the parent's frame, which does not depend
    /// on the rotor angle (a symmetric rotor with its mass on its axis looks the same at every
    /// angle). Used by [`Dynamics::mass_matrix_and_bias_into_constant_rotors`].
    rotor_in_parent: Vec<Option<M6<f64>>>,
}

fn identity3() -> [[f64; 3]; 3] {
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

fn transpose3(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    core::array::from_fn(|i| core::array::from_fn(|j| a[j][i]))
}

fn add6(a: &mut M6<f64>, b: &M6<f64>) {
    for i in 0..6 {
        for j in 0..6 {
            a[i][j] += b[i][j];
        }
    }
}

/// A symmetric rotor's inertia about its centre: `J_t (1 − a aᵀ) + J a aᵀ`.
pub(crate) fn rotor_inertia(axis: &[f64; 3], axial: f64, transverse: f64) -> [[f64; 3]; 3] {
    core::array::from_fn(|i| {
        core::array::from_fn(|j| {
            let aa = axis[i] * axis[j];
            let id = if i == j { 1.0 } else { 0.0 };
            transverse * (id - aa) + axial * aa
        })
    })
}

impl Dynamics {
    /// Build the tree of `2m` bodies from the arm description.
    pub fn new(arm: &Arm) -> Self {
        let m = arm.joints.len();
        let mut bodies = Vec::with_capacity(2 * m);
        let trees: Vec<Transform<f64>> = arm
            .joints
            .iter()
            .map(|j| Transform { e: transpose3(&rpy_to_rotation(j.origin_rpy_rad)), r: j.origin_xyz_m })
            .collect();
        for (i, j) in arm.joints.iter().enumerate() {
            bodies.push(TreeBody {
                parent: i.checked_sub(1),
                tree: trees[i],
                axis: j.axis,
                inertia: spatial::rigid_body_inertia(j.link.mass_kg, &j.link.com_m, &j.link.inertia_com_kg_m2),
            });
        }
        for (i, j) in arm.joints.iter().enumerate() {
            let d = &j.drive;
            match arm.mounting {
                RotorMounting::PrecedingLink => bodies.push(TreeBody {
                    parent: i.checked_sub(1),
                    tree: trees[i],
                    axis: j.axis,
                    inertia: spatial::rigid_body_inertia(
                        d.rotor_mass_kg,
                        &[0.0; 3],
                        &rotor_inertia(&j.axis, d.rotor_axial_inertia_kg_m2, d.rotor_transverse_inertia_kg_m2),
                    ),
                }),
                RotorMounting::Inertial => {
                    // Spin about a fixed axis: ½ J θ̇_m², nothing else.
                    bodies.push(TreeBody {
                        parent: None,
                        tree: Transform { e: identity3(), r: [0.0; 3] },
                        axis: j.axis,
                        inertia: spatial::rigid_body_inertia(
                            0.0,
                            &[0.0; 3],
                            &rotor_inertia(&j.axis, d.rotor_axial_inertia_kg_m2, 0.0),
                        ),
                    });
                    // Mass and transverse inertia carried rigidly by link i−1.
                    if i > 0 {
                        let rigid = spatial::rigid_body_inertia(
                            d.rotor_mass_kg,
                            &[0.0; 3],
                            &rotor_inertia(&j.axis, 0.0, d.rotor_transverse_inertia_kg_m2),
                        );
                        let in_parent = spatial::inertia_back(&trees[i].matrix(), &rigid);
                        add6(&mut bodies[i - 1].inertia, &in_parent);
                    }
                }
            }
        }
        let rotor_in_parent = (0..bodies.len())
            .map(|i| {
                let b = &bodies[i];
                (i >= m && b.parent.is_some()).then(|| spatial::inertia_back(&b.tree.matrix(), &b.inertia))
            })
            .collect();
        Self { joints: m, bodies, gravity_m_per_s2: arm.gravity_m_per_s2, rotor_in_parent }
    }

    /// Number of coordinates `n = 2m`.
    pub fn dof(&self) -> usize {
        2 * self.joints
    }

    fn up_transforms<T: Lift<f64>>(&self, q: &[T]) -> Vec<Transform<T>> {
        self.bodies
            .iter()
            .zip(q)
            .map(|(b, &qi)| {
                let tree = Transform { e: b.tree.e.map(|r| r.map(T::lift)), r: b.tree.r.map(T::lift) };
                let rot = spatial::axis_angle(&b.axis, qi);
                // Joint: child axes are the parent's rotated by `rot`; E = rotᵀ.
                let joint =
                    Transform { e: core::array::from_fn(|i| core::array::from_fn(|j| rot[j][i])), r: [T::ZERO; 3] };
                tree.then(&joint)
            })
            .collect()
    }

    fn motion_subspace<T: Lift<f64>>(axis: &[f64; 3]) -> V6<T> {
        [T::lift(axis[0]), T::lift(axis[1]), T::lift(axis[2]), T::ZERO, T::ZERO, T::ZERO]
    }

    /// `M(q)` by the composite-rigid-body algorithm (Featherstone Table 6.2), row-major `n × n`.
    pub fn mass_matrix_generic<T: Lift<f64>>(&self, q: &[T]) -> Vec<Vec<T>> {
        let n = self.bodies.len();
        let up = self.up_transforms(q);
        let up_m: Vec<M6<T>> = up.iter().map(|x| x.matrix()).collect();
        let mut composite: Vec<M6<T>> = self.bodies.iter().map(|b| spatial::lift6(&b.inertia)).collect();
        for i in (0..n).rev() {
            if let Some(p) = self.bodies[i].parent {
                let back = spatial::inertia_back(&up_m[i], &composite[i]);
                for r in 0..6 {
                    for c in 0..6 {
                        composite[p][r][c] += back[r][c];
                    }
                }
            }
        }
        let mut mass = vec![vec![T::ZERO; n]; n];
        for i in 0..n {
            let s_i = Self::motion_subspace::<T>(&self.bodies[i].axis);
            let mut f = spatial::mul6(&composite[i], &s_i);
            mass[i][i] = dot6(&s_i, &f);
            let mut j = i;
            while let Some(p) = self.bodies[j].parent {
                f = up[j].force_back(&f);
                j = p;
                let s_j = Self::motion_subspace::<T>(&self.bodies[j].axis);
                let mij = dot6(&s_j, &f);
                mass[i][j] = mij;
                mass[j][i] = mij;
            }
        }
        mass
    }

    /// `M(q)`.
    pub fn mass_matrix(&self, q: &[f64]) -> Vec<Vec<f64>> {
        self.mass_matrix_generic(q)
    }

    /// `∂M/∂q_k` for every `k` (exact, one dual-number CRBA per coordinate).
    pub fn mass_matrix_derivatives(&self, q: &[f64]) -> Vec<Vec<Vec<f64>>> {
        (0..q.len())
            .map(|k| {
                let qd: Vec<Dual<f64>> =
                    q.iter().enumerate().map(|(i, &x)| Dual::new(x, if i == k { 1.0 } else { 0.0 })).collect();
                self.mass_matrix_generic(&qd).into_iter().map(|row| row.into_iter().map(|d| d.du).collect()).collect()
            })
            .collect()
    }

    /// Recursive Newton–Euler inverse dynamics `τ = M q̈ + C q̇ (+ g if `with_gravity`)`.
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64], with_gravity: bool) -> Vec<f64> {
        self.inverse_dynamics_generic(q, qd, qdd, with_gravity)
    }

    /// [`Self::inverse_dynamics`] in any liftable scalar: with hyper-dual time jets of `q, q̇, q̈`
    /// it yields `τ`, `τ̇` and `τ̈` along a trajectory (the exact inverse FF1).
    pub fn inverse_dynamics_generic<T: Lift<f64>>(&self, q: &[T], qd: &[T], qdd: &[T], with_gravity: bool) -> Vec<T> {
        let n = self.bodies.len();
        let up = self.up_transforms::<T>(q);
        let mut v: Vec<V6<T>> = vec![[T::ZERO; 6]; n];
        let mut a: Vec<V6<T>> = vec![[T::ZERO; 6]; n];
        let mut f: Vec<V6<T>> = vec![[T::ZERO; 6]; n];
        let mut tau = vec![T::ZERO; n];
        self.rnea(&up, qd, qdd, with_gravity, (&mut v, &mut a, &mut f), &mut tau);
        tau
    }

    /// Recursive Newton–Euler over the joint transforms `up`, with scratch `(v, a, f)`.
    fn rnea<T: Lift<f64>>(
        &self,
        up: &[Transform<T>],
        qd: &[T],
        qdd: &[T],
        with_gravity: bool,
        (v, a, f): RneaScratch<'_, T>,
        tau: &mut [T],
    ) {
        let n = self.bodies.len();
        let g = self.gravity_m_per_s2;
        // Gravity as a fictitious base acceleration −g.
        let a_base: V6<T> = if with_gravity { [0.0, 0.0, 0.0, -g[0], -g[1], -g[2]] } else { [0.0; 6] }.map(T::lift);
        for i in 0..n {
            let s = Self::motion_subspace::<T>(&self.bodies[i].axis);
            let (vp, ap) = match self.bodies[i].parent {
                Some(p) => (up[i].motion(&v[p]), up[i].motion(&a[p])),
                None => ([T::ZERO; 6], up[i].motion(&a_base)),
            };
            v[i] = core::array::from_fn(|k| vp[k] + s[k] * qd[i]);
            let vxs = spatial::cross_motion(&v[i], &s);
            a[i] = core::array::from_fn(|k| ap[k] + s[k] * qdd[i] + vxs[k] * qd[i]);
            let inertia: M6<T> = spatial::lift6(&self.bodies[i].inertia);
            let ia = spatial::mul6(&inertia, &a[i]);
            let iv = spatial::mul6(&inertia, &v[i]);
            let vxiv = spatial::cross_force(&v[i], &iv);
            f[i] = core::array::from_fn(|k| ia[k] + vxiv[k]);
        }
        for i in (0..n).rev() {
            let s = Self::motion_subspace::<T>(&self.bodies[i].axis);
            tau[i] = dot6(&s, &f[i]);
            if let Some(p) = self.bodies[i].parent {
                let back = up[i].force_back(&f[i]);
                for k in 0..6 {
                    f[p][k] += back[k];
                }
            }
        }
    }

    /// `M(q)` (row-major into `mass[..n²]`) and `C(q, q̇) q̇` (into `bias[..n]`) in `f64`, without
    /// allocating and with the joint transforms computed once for both: the plant's right-hand
    /// side. The same floating-point operations as [`Self::mass_matrix`] and [`Self::bias`] in the
    /// same order, except the products with the structural zeros of the spatial transforms, which
    /// can change at most the sign of an exact zero (a test checks the values bit for bit).
    /// `mass` may be a column-major matrix's storage (`M` is symmetric). Returns `false`, touching
    /// nothing, for a tree of more than [`MAX_BODIES`] bodies.
    pub fn mass_matrix_and_bias_into(&self, q: &[f64], qd: &[f64], mass: &mut [f64], bias: &mut [f64]) -> bool {
        // Scratch arrays of exactly the tree's size (zeroing unused room costs as much as a body).
        self.mass_matrix_and_bias_dispatch(q, qd, mass, bias, false)
    }

    /// [`Self::mass_matrix_and_bias_into`] with each rotor's contribution to its link's composite
    /// inertia taken as the constant it is instead of transforming it at the rotor angle: 6
    /// fewer spatial transforms of an inertia on puma6, the same `M` up to round-off (not bit for bit).
    pub fn mass_matrix_and_bias_into_constant_rotors(
        &self,
        q: &[f64],
        qd: &[f64],
        mass: &mut [f64],
        bias: &mut [f64],
    ) -> bool {
        self.mass_matrix_and_bias_dispatch(q, qd, mass, bias, true)
    }

    fn mass_matrix_and_bias_dispatch(&self, q: &[f64], qd: &[f64], m: &mut [f64], b: &mut [f64], rotors: bool) -> bool {
        match self.bodies.len() {
            2 => self.mass_matrix_and_bias_sized::<2>(q, qd, m, b, rotors),
            4 => self.mass_matrix_and_bias_sized::<4>(q, qd, m, b, rotors),
            6 => self.mass_matrix_and_bias_sized::<6>(q, qd, m, b, rotors),
            8 => self.mass_matrix_and_bias_sized::<8>(q, qd, m, b, rotors),
            10 => self.mass_matrix_and_bias_sized::<10>(q, qd, m, b, rotors),
            12 => self.mass_matrix_and_bias_sized::<12>(q, qd, m, b, rotors),
            14 => self.mass_matrix_and_bias_sized::<14>(q, qd, m, b, rotors),
            _ => return false,
        }
        true
    }

    fn mass_matrix_and_bias_sized<const N: usize>(
        &self,
        q: &[f64],
        qd: &[f64],
        mass: &mut [f64],
        bias: &mut [f64],
        constant_rotors: bool,
    ) {
        let n = N;
        let up: [Transform<f64>; N] = core::array::from_fn(|i| {
            let b = &self.bodies[i];
            let rot = spatial::axis_angle(&b.axis, q[i]);
            let joint = Transform { e: core::array::from_fn(|r| core::array::from_fn(|c| rot[c][r])), r: [0.0; 3] };
            b.tree.then(&joint)
        });
        // CRBA (as `mass_matrix_generic`).
        let mut composite: [M6<f64>; N] = core::array::from_fn(|i| self.bodies[i].inertia);
        for i in (0..n).rev() {
            if let Some(p) = self.bodies[i].parent {
                let back = match &self.rotor_in_parent[i] {
                    Some(constant) if constant_rotors => *constant,
                    _ => spatial::inertia_back_transform(&up[i], &composite[i]),
                };
                for r in 0..6 {
                    for c in 0..6 {
                        composite[p][r][c] += back[r][c];
                    }
                }
            }
        }
        mass[..n * n].fill(0.0);
        for i in 0..n {
            let s_i = Self::motion_subspace::<f64>(&self.bodies[i].axis);
            let mut f = spatial::mul6(&composite[i], &s_i);
            mass[i * n + i] = dot6(&s_i, &f);
            let mut j = i;
            while let Some(p) = self.bodies[j].parent {
                f = up[j].force_back(&f);
                j = p;
                let s_j = Self::motion_subspace::<f64>(&self.bodies[j].axis);
                let mij = dot6(&s_j, &f);
                mass[i * n + j] = mij;
                mass[j * n + i] = mij;
            }
        }
        // RNEA with q̈ = 0, no gravity (as `bias`).
        let zero = [0.0; N];
        let (mut v, mut a, mut f) = ([[0.0; 6]; N], [[0.0; 6]; N], [[0.0; 6]; N]);
        self.rnea(&up, qd, &zero, false, (&mut v, &mut a, &mut f), &mut bias[..n]);
    }

    /// `C(q, q̇) q̇` (centrifugal, Coriolis and gyroscopic forces), by RNEA with `q̈ = 0`.
    pub fn bias(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        self.inverse_dynamics(q, qd, &vec![0.0; q.len()], false)
    }

    /// Gravity generalized forces by RNEA (an independent check of fw-core's gravity model).
    pub fn gravity_rnea(&self, q: &[f64]) -> Vec<f64> {
        let z = vec![0.0; q.len()];
        self.inverse_dynamics(q, &z, &z, true)
    }

    /// The Christoffel-form `C(q, q̇)`: `C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i`
    /// (Section 3.1), for which `Ṁ − 2C` is skew-symmetric.
    pub fn coriolis_christoffel(&self, q: &[f64], qd: &[f64]) -> Vec<Vec<f64>> {
        let dm = self.mass_matrix_derivatives(q);
        let n = q.len();
        let mut c = vec![vec![0.0; n]; n];
        for k in 0..n {
            for j in 0..n {
                c[k][j] = (0..n).map(|i| 0.5 * (dm[i][k][j] + dm[j][k][i] - dm[k][i][j]) * qd[i]).sum();
            }
        }
        c
    }

    /// `Ṁ(q, q̇) = Σ_i ∂M/∂q_i q̇_i` (3.4).
    pub fn mass_matrix_rate(&self, q: &[f64], qd: &[f64]) -> Vec<Vec<f64>> {
        let dm = self.mass_matrix_derivatives(q);
        let n = q.len();
        (0..n).map(|r| (0..n).map(|c| (0..n).map(|i| dm[i][r][c] * qd[i]).sum()).collect()).collect()
    }
}

fn dot6<T: Real>(a: &V6<T>, b: &V6<T>) -> T {
    let mut acc = T::ZERO;
    for k in 0..6 {
        acc += a[k] * b[k];
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{PLANAR2 as P, planar2, spatial3};

    #[test]
    fn planar_two_link_mass_matrix_closed_form() {
        let (m1, m2, l1, lc1, lc2, i1, i2, mr2, j1, j2) = P;
        let d = Dynamics::new(&planar2(RotorMounting::PrecedingLink));
        for q2 in [0.0, 0.7, -2.1] {
            let q = [0.4, q2, 13.0, -7.0];
            let m = d.mass_matrix(&q);
            let c2 = f64::cos(q2);
            let m11 = i1 + m1 * lc1 * lc1 + mr2 * l1 * l1 + j2 + i2 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2);
            let m12 = i2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
            let m22 = i2 + m2 * lc2 * lc2;
            let expected = [[m11, m12, 0.0, j2], [m12, m22, 0.0, 0.0], [0.0, 0.0, j1, 0.0], [j2, 0.0, 0.0, j2]];
            for r in 0..4 {
                for c in 0..4 {
                    assert!(
                        (m[r][c] - expected[r][c]).abs() < 1e-12,
                        "M[{r}][{c}] = {} vs {}",
                        m[r][c],
                        expected[r][c]
                    );
                }
            }
        }
    }

    #[test]
    fn planar_two_link_bias_and_gravity_closed_form() {
        let (m1, m2, l1, lc1, lc2, _, _, mr2, _, _) = P;
        let d = Dynamics::new(&planar2(RotorMounting::PrecedingLink));
        let (q1, q2) = (0.4, 0.9);
        let q = [q1, q2, 5.0, -3.0];
        let qd = [1.3, -0.7, 40.0, 25.0];
        let h = m2 * l1 * lc2 * f64::sin(q2);
        let bias = d.bias(&q, &qd);
        let expected = [-h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]), h * qd[0] * qd[0], 0.0, 0.0];
        for k in 0..4 {
            assert!((bias[k] - expected[k]).abs() < 1e-11, "Cq̇[{k}] = {} vs {}", bias[k], expected[k]);
        }
        let g = d.gravity_rnea(&q);
        let g2 = m2 * lc2 * 9.81 * f64::cos(q1 + q2);
        let g1 = (m1 * lc1 + (m2 + mr2) * l1) * 9.81 * f64::cos(q1) + g2;
        assert!((g[0] - g1).abs() < 1e-11 && (g[1] - g2).abs() < 1e-11 && g[2].abs() < 1e-12 && g[3].abs() < 1e-12);
    }

    fn state(n: usize, seed: f64) -> (Vec<f64>, Vec<f64>) {
        let q = (0..n).map(|i| f64::sin(seed * (i as f64 + 1.3)) * 2.0).collect();
        let qd = (0..n).map(|i| f64::cos(seed * (i as f64 + 0.7)) * 3.0).collect();
        (q, qd)
    }

    #[test]
    fn mass_matrix_symmetric_positive_definite_and_structured() {
        for mounting in [RotorMounting::PrecedingLink, RotorMounting::Inertial] {
            let d = Dynamics::new(&spatial3(mounting));
            for seed in [0.3, 1.7, 4.1] {
                let (q, _) = state(6, seed);
                let m = d.mass_matrix(&q);
                let mat = nalgebra::DMatrix::from_fn(6, 6, |r, c| m[r][c]);
                assert!((&mat - mat.transpose()).amax() < 1e-14);
                assert!(nalgebra::Cholesky::new(mat).is_some(), "not positive definite");
                // M_12 (link rows, rotor columns): strictly upper triangular on a preceding link,
                // zero for inertial mounting.
                for i in 0..3 {
                    for j in 0..3 {
                        let v = m[i][3 + j];
                        match mounting {
                            RotorMounting::PrecedingLink if i < j => {}
                            _ => assert_eq!(v, 0.0, "M_12[{i}][{j}] ({mounting:?})"),
                        }
                    }
                }
                // M_22 = diag(J): the rotors' axial inertias.
                let j_axial = [4e-5, 3e-5, 1e-5];
                for i in 0..3 {
                    for j in 0..3 {
                        let e = if i == j { j_axial[i] } else { 0.0 };
                        assert!((m[3 + i][3 + j] - e).abs() < 1e-15);
                    }
                }
            }
        }
    }

    #[test]
    fn gyroscopic_coupling_depends_on_configuration_after_a_roll_joint() {
        let d = Dynamics::new(&spatial3(RotorMounting::PrecedingLink));
        // Rotor 3 spins about the roll axis; its coupling with the yaw link changes with pitch.
        let a = d.mass_matrix(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0])[0][5];
        let b = d.mass_matrix(&[0.0, 1.0, 0.0, 0.0, 0.0, 0.0])[0][5];
        assert!((a - b).abs() > 1e-7, "{a} {b}");
    }

    #[test]
    fn balanced_rotors_make_m_independent_of_motor_angles() {
        let d = Dynamics::new(&spatial3(RotorMounting::PrecedingLink));
        let m0 = d.mass_matrix(&[0.3, -0.5, 1.0, 0.0, 0.0, 0.0]);
        let m1 = d.mass_matrix(&[0.3, -0.5, 1.0, 17.0, -40.0, 3.3]);
        for r in 0..6 {
            for c in 0..6 {
                assert!((m0[r][c] - m1[r][c]).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn mdot_minus_two_c_is_skew_and_christoffel_c_matches_rnea() {
        for mounting in [RotorMounting::PrecedingLink, RotorMounting::Inertial] {
            let d = Dynamics::new(&spatial3(mounting));
            for seed in [0.9, 2.2] {
                let (q, qd) = state(6, seed);
                let c = d.coriolis_christoffel(&q, &qd);
                let mdot = d.mass_matrix_rate(&q, &qd);
                for r in 0..6 {
                    for k in 0..6 {
                        let s = (mdot[r][k] - 2.0 * c[r][k]) + (mdot[k][r] - 2.0 * c[k][r]);
                        assert!(s.abs() < 1e-12, "({r},{k}) {s:e}");
                    }
                }
                let cqd: Vec<f64> = (0..6).map(|r| (0..6).map(|k| c[r][k] * qd[k]).sum()).collect();
                let bias = d.bias(&q, &qd);
                for r in 0..6 {
                    assert!((cqd[r] - bias[r]).abs() < 1e-11 * (1.0 + bias[r].abs()), "{r}: {} vs {}", cqd[r], bias[r]);
                }
            }
        }
    }

    #[test]
    fn rnea_gravity_equals_fw_core_gravity_model() {
        // Two independent computations: spatial RNEA over the body tree vs fw-core's O(M) table.
        for mounting in [RotorMounting::PrecedingLink, RotorMounting::Inertial] {
            let arm = spatial3(mounting);
            let d = Dynamics::new(&arm);
            let model = arm.arm_model_spec::<3>().unwrap().validate().unwrap();
            for seed in [0.4, 3.3] {
                let (q, _) = state(6, seed);
                let g = d.gravity_rnea(&q);
                let gl = model.gravity().torques(&[q[0], q[1], q[2]]);
                for i in 0..3 {
                    assert!((g[i] - gl[i]).abs() < 1e-11, "{i}: {} vs {}", g[i], gl[i]);
                    assert!(g[3 + i].abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn inverse_dynamics_is_mass_matrix_times_acceleration_plus_bias() {
        let d = Dynamics::new(&spatial3(RotorMounting::PrecedingLink));
        let (q, qd) = state(6, 1.1);
        let qdd: Vec<f64> = (0..6).map(|i| 0.5 - 0.3 * i as f64).collect();
        let tau = d.inverse_dynamics(&q, &qd, &qdd, false);
        let m = d.mass_matrix(&q);
        let bias = d.bias(&q, &qd);
        for r in 0..6 {
            let e: f64 = (0..6).map(|k| m[r][k] * qdd[k]).sum::<f64>() + bias[r];
            assert!((tau[r] - e).abs() < 1e-11);
        }
    }
}
