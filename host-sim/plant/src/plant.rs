//! The full flexible-joint plant (3.1): `M(q) q̈ + C(q, q̇) q̇ + D(q̇) + r(q) = B u`, with
//! `q = [θ_l; θ_m]`, `r = [g_l + N k_1; −k_1]` from fw-core's model, `B = [0; I]`.
//!
//! Forward dynamics: `M` by CRBA, `C q̇` by RNEA (sharing the joint transforms, without
//! allocating), then a Cholesky solve of `M` or, opt-in ([`Solver::LinkSchur`]), of the `m × m`
//! Schur complement onto the link coordinates, the rotor block `diag(J)` being constant. With
//! `n = 2m ≤ 14` coordinates the factorization is a few hundred flops and exact up to
//! round-off, so an `O(n)` articulated-body solve would buy little here.

use crate::arm::{Arm, Drive};
use crate::dynamics::{Dynamics, MAX_BODIES};
use crate::integrate::System;
use fw_core::{ArmModel, ConfigError};

/// Coulomb friction is smoothed as `F_c tanh(v / v_s)` with this `v_s`, rad/s, so the ODE stays
/// Lipschitz; `tanh(v)·v ≥ 0` keeps the friction dissipative.
pub const COULOMB_SMOOTHING_RAD_PER_S: f64 = 1e-3;

/// The smoothed Coulomb friction `F_c tanh(v / v_s)`, N·m, of level `coulomb_nm` at velocity `v`.
pub fn coulomb_friction_nm(velocity_rad_per_s: f64, coulomb_nm: f64) -> f64 {
    coulomb_nm * (velocity_rad_per_s / COULOMB_SMOOTHING_RAD_PER_S).tanh()
}

type SolverBuffers = (Option<nalgebra::DMatrix<f64>>, nalgebra::DVector<f64>);

std::thread_local! {
    /// The mass matrix and right-hand side of [`Plant::derivative`]'s solve, kept per thread so
    /// that no step allocates.
    static SOLVER: std::cell::RefCell<SolverBuffers> =
        std::cell::RefCell::new((None, nalgebra::DVector::zeros(0)));
}

/// Plant state `x = [θ_l; θ_m; θ̇_l; θ̇_m]` (length `4m`).
pub type PlantState = Vec<f64>;

/// Why an arm cannot be simulated with `M` joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlantError {
    /// The arm has a different number of joints.
    JointCount {
        /// Joints in the arm.
        arm: usize,
        /// Joints requested.
        requested: usize,
    },
    /// fw-core rejected the model (springs, gravity table).
    Model(ConfigError),
}

impl std::fmt::Display for PlantError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlantError::JointCount { arm, requested } => write!(f, "arm has {arm} joints, {requested} requested"),
            PlantError::Model(e) => write!(f, "arm model: {e}"),
        }
    }
}
impl std::error::Error for PlantError {}

/// The plant of an `M`-joint arm.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant<const M: usize> {
    dynamics: Dynamics,
    model: ArmModel<f64, M>,
    drives: [Drive; M],
    solver: Solver,
}

/// How [`Plant::derivative`] solves `M q̈ = f`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Solver {
    /// The default: Cholesky of the full `2m × 2m` mass matrix, bit for bit the reference
    /// ([`Plant::derivative_reference`]).
    #[default]
    Full,
    /// Faster than [`Solver::Full`] (about 1.25× per RK4 step on puma6) and equal to it up to
    /// round-off, so opt-in: the `f32` controller's rounding turns the round-off into a changed
    /// last printed digit of the demo's table (puma6, cascaded, final error 6.2983 → 6.2984 mrad).
    /// The rotors' composite inertias are used as the constants they are, and `M q̈ = f` is
    /// solved by the Schur complement onto the link coordinates. The rotor block `M_22 = diag(J)` is
    /// constant and diagonal, so `(M_11 − M_12 J⁻¹ M_21) θ̈_l = f_l − M_12 J⁻¹ f_m` needs one
    /// `m × m` Cholesky, then `θ̈_m = J⁻¹ (f_m − M_21 θ̈_l)`.
    LinkSchur,
    /// [`Plant::derivative_reference`]: the implementation before the allocation-free path,
    /// through [`Plant::forces`], for comparisons.
    Reference,
}

/// Generalized forces acting on the plant at a state, for checking a model (`host-sim dynamics`).
#[derive(Clone, Debug, PartialEq)]
pub struct Forces {
    /// `M(q)`.
    pub mass_matrix: Vec<Vec<f64>>,
    /// `C(q, q̇) q̇`.
    pub bias: Vec<f64>,
    /// `g(q)` (link rows from fw-core's gravity model, motor rows zero).
    pub gravity: Vec<f64>,
    /// `k(q) = [N k_1; −k_1]`.
    pub spring: Vec<f64>,
    /// `D(q̇)`.
    pub friction: Vec<f64>,
}

impl<const M: usize> Plant<M> {
    /// Build the plant of `arm`.
    pub fn new(arm: &Arm) -> Result<Self, PlantError> {
        let spec = arm.arm_model_spec::<M>().ok_or(PlantError::JointCount { arm: arm.joint_count(), requested: M })?;
        let model = spec.validate().map_err(PlantError::Model)?;
        Ok(Self {
            dynamics: Dynamics::new(arm),
            model,
            drives: core::array::from_fn(|i| arm.joints[i].drive),
            solver: Solver::default(),
        })
    }

    /// The plant solving with `solver`.
    pub fn with_solver(mut self, solver: Solver) -> Self {
        self.solver = solver;
        self
    }

    /// How the plant solves for the accelerations.
    pub fn solver(&self) -> Solver {
        self.solver
    }

    /// The fw-core model the plant uses (the controller is configured from the same spec).
    pub fn model(&self) -> &ArmModel<f64, M> {
        &self.model
    }

    /// The rigid-body dynamics.
    pub fn dynamics(&self) -> &Dynamics {
        &self.dynamics
    }

    /// The drives.
    pub fn drives(&self) -> &[Drive; M] {
        &self.drives
    }

    fn split(x: &[f64]) -> ([f64; M], [f64; M], &[f64], &[f64]) {
        let ql: [f64; M] = core::array::from_fn(|i| x[i]);
        let qm: [f64; M] = core::array::from_fn(|i| x[M + i]);
        (ql, qm, &x[..2 * M], &x[2 * M..])
    }

    /// All generalized forces at state `x`.
    pub fn forces(&self, x: &[f64]) -> Forces {
        let (ql, qm, q, qd) = Self::split(x);
        let g = self.model.gravity().torques(&ql);
        let k = self.model.spring_torques_nm(&ql, &qm);
        let n = self.model.gear_ratio();
        let mut gravity = vec![0.0; 2 * M];
        let mut spring = vec![0.0; 2 * M];
        let mut friction = vec![0.0; 2 * M];
        for i in 0..M {
            let d = &self.drives[i];
            gravity[i] = g[i];
            spring[i] = n[i] * k[i];
            spring[M + i] = -k[i];
            friction[i] = d.link_viscous_nm_s_per_rad * qd[i] + coulomb_friction_nm(qd[i], d.link_coulomb_nm);
            friction[M + i] =
                d.motor_viscous_nm_s_per_rad * qd[M + i] + coulomb_friction_nm(qd[M + i], d.motor_coulomb_nm);
        }
        Forces { mass_matrix: self.dynamics.mass_matrix(q), bias: self.dynamics.bias(q, qd), gravity, spring, friction }
    }

    /// `ẋ` for motor torques `u` (N·m, motor side).
    ///
    /// `M` and `C q̇` come from [`Dynamics::mass_matrix_and_bias_into`] and the factorization
    /// reuses a per-thread buffer, so no allocation happens. With the default [`Solver::Full`]
    /// the floating-point operations are [`Self::derivative_reference`]'s (a test checks bit for
    /// bit); [`Solver::LinkSchur`] differs from it by round-off.
    pub fn derivative(&self, x: &[f64], u_nm: &[f64; M], dx: &mut [f64]) {
        let n = 2 * M;
        if n > MAX_BODIES || self.solver == Solver::Reference {
            return self.derivative_reference(x, u_nm, dx);
        }
        let (ql, qm, _, qd) = Self::split(x);
        let g = self.model.gravity().torques(&ql);
        let k = self.model.spring_torques_nm(&ql, &qm);
        let gear = self.model.gear_ratio();
        let mut bias = [0.0; MAX_BODIES];
        SOLVER.with(|cell| {
            let mut buffers = cell.borrow_mut();
            let (matrix, rhs) = &mut *buffers;
            let mut a = match matrix.take() {
                Some(m) if m.nrows() == n => m,
                _ => nalgebra::DMatrix::zeros(n, n),
            };
            if rhs.nrows() != n {
                *rhs = nalgebra::DVector::zeros(n);
            }
            // Symmetric: row-major is column-major.
            let (q, q_rate) = (&x[..n], &x[n..]);
            match self.solver {
                Solver::Full | Solver::Reference => {
                    self.dynamics.mass_matrix_and_bias_into(q, q_rate, a.as_mut_slice(), &mut bias)
                }
                Solver::LinkSchur => {
                    self.dynamics.mass_matrix_and_bias_into_constant_rotors(q, q_rate, a.as_mut_slice(), &mut bias)
                }
            };
            for i in 0..M {
                let d = &self.drives[i];
                let (link_friction, motor_friction) = (
                    d.link_viscous_nm_s_per_rad * qd[i] + coulomb_friction_nm(qd[i], d.link_coulomb_nm),
                    d.motor_viscous_nm_s_per_rad * qd[M + i] + coulomb_friction_nm(qd[M + i], d.motor_coulomb_nm),
                );
                // As `derivative_reference`: u − bias − friction − gravity − spring.
                rhs[i] = 0.0 - bias[i] - link_friction - g[i] - gear[i] * k[i];
                rhs[M + i] = u_nm[i] - bias[M + i] - motor_friction - 0.0 - -k[i];
            }
            if self.solver == Solver::LinkSchur {
                link_schur_solve::<M>(&a, rhs);
                *matrix = Some(a);
            } else {
                match nalgebra::Cholesky::new(a) {
                    Some(ch) => {
                        ch.solve_mut(rhs);
                        *matrix = Some(ch.unpack_dirty());
                    }
                    None => rhs.fill(f64::NAN),
                }
            }
            dx[..n].copy_from_slice(&x[n..]);
            dx[n..2 * n].copy_from_slice(rhs.as_slice());
        });
    }

    /// [`Self::derivative`] computed through [`Self::forces`] (allocating): the reference the
    /// fast path is checked against.
    pub fn derivative_reference(&self, x: &[f64], u_nm: &[f64; M], dx: &mut [f64]) {
        let f = self.forces(x);
        let n = 2 * M;
        let mass = nalgebra::DMatrix::from_fn(n, n, |r, c| f.mass_matrix[r][c]);
        let rhs = nalgebra::DVector::from_fn(n, |r, _| {
            let u = if r >= M { u_nm[r - M] } else { 0.0 };
            u - f.bias[r] - f.friction[r] - f.gravity[r] - f.spring[r]
        });
        // M is symmetric positive definite for every physical arm (checked in the tests); a
        // failed factorization means a broken arm description, reported as NaN accelerations.
        let qdd = match nalgebra::Cholesky::new(mass) {
            Some(ch) => ch.solve(&rhs),
            None => nalgebra::DVector::from_element(n, f64::NAN),
        };
        dx[..n].copy_from_slice(&x[n..]);
        for r in 0..n {
            dx[n + r] = qdd[r];
        }
    }

    /// Total energy `½ q̇ᵀ M q̇ + P_gravity + P_spring`, J.
    pub fn energy_j(&self, x: &[f64]) -> f64 {
        self.kinetic_energy_j(x) + self.potential_energy_j(x)
    }

    /// `½ q̇ᵀ M q̇`, J.
    pub fn kinetic_energy_j(&self, x: &[f64]) -> f64 {
        let (_, _, q, qd) = Self::split(x);
        let m = self.dynamics.mass_matrix(q);
        0.5 * (0..2 * M).map(|r| (0..2 * M).map(|c| qd[r] * m[r][c] * qd[c]).sum::<f64>()).sum::<f64>()
    }

    /// Gravity and spring potential, J.
    pub fn potential_energy_j(&self, x: &[f64]) -> f64 {
        let (ql, qm, _, _) = Self::split(x);
        self.model.potential_energy_j(&ql, &qm)
    }

    /// The state at rest with the links at `θ_l` and each motor where its spring holds gravity
    /// (`N k_1(δ) = −g_l`), i.e. FF7's `θ_md` for a resting reference.
    pub fn equilibrium(&self, link_angle_rad: &[f64; M]) -> PlantState {
        let g = self.model.gravity().torques(link_angle_rad);
        let n = self.model.gear_ratio();
        let mut x = vec![0.0; 4 * M];
        for i in 0..M {
            let d = self.model.springs()[i].newton_inverse(-g[i] / n[i], 0.0).deflection_rad;
            x[i] = link_angle_rad[i];
            x[M + i] = n[i] * link_angle_rad[i] - d;
        }
        x
    }
}

/// Solve `M q̈ = f` in place of `f` (see [`Solver::LinkSchur`]).
fn link_schur_solve<const M: usize>(mass: &nalgebra::DMatrix<f64>, f: &mut nalgebra::DVector<f64>) {
    let mut s = nalgebra::SMatrix::<f64, M, M>::zeros();
    let j: [f64; M] = core::array::from_fn(|i| mass[(M + i, M + i)]);
    // B = M_12 (link rows, rotor columns); S = M_11 − B J⁻¹ Bᵀ, g = f_l − B J⁻¹ f_m.
    let b_over_j = |r: usize, c: usize| mass[(r, M + c)] / j[c];
    let mut g = [0.0; M];
    for r in 0..M {
        for c in 0..=r {
            let mut v = mass[(r, c)];
            for k in 0..M {
                v -= b_over_j(r, k) * mass[(c, M + k)];
            }
            s[(r, c)] = v;
            s[(c, r)] = v;
        }
        let mut v = f[r];
        for k in 0..M {
            v -= b_over_j(r, k) * f[M + k];
        }
        g[r] = v;
    }
    let mut link = nalgebra::SVector::<f64, M>::from(g);
    match nalgebra::Cholesky::new(s) {
        Some(ch) => ch.solve_mut(&mut link),
        None => return f.fill(f64::NAN),
    }
    for c in 0..M {
        let mut v = f[M + c];
        for r in 0..M {
            v -= mass[(r, M + c)] * link[r];
        }
        f[M + c] = v / j[c];
    }
    for r in 0..M {
        f[r] = link[r];
    }
}

/// The plant with motor torques held constant (zero-order hold between controller ticks).
#[derive(Debug)]
pub struct Held<'a, const M: usize> {
    /// The plant.
    pub plant: &'a Plant<M>,
    /// Held motor torques, N·m.
    pub torque_nm: [f64; M],
}

impl<const M: usize> System for Held<'_, M> {
    fn dim(&self) -> usize {
        4 * M
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        self.plant.derivative(x, &self.torque_nm, dx);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{Arm, RotorMounting};
    use crate::integrate::{Dopri54, rk4_step};
    use crate::testing::{planar2, spatial3};

    fn perturbed<const M: usize>(plant: &Plant<M>, ql: [f64; M]) -> PlantState {
        let mut x = plant.equilibrium(&ql);
        for i in 0..M {
            x[M + i] += 0.05 * (i as f64 + 1.0); // deflect the springs
            x[2 * M + i] = 0.8 - 0.3 * i as f64; // link velocities
            x[3 * M + i] = -20.0 + 15.0 * i as f64; // motor velocities
        }
        x
    }

    fn fast_path_is_bit_identical<const M: usize>(arm: &Arm) {
        let plant = Plant::<M>::new(arm).unwrap().with_solver(Solver::Full);
        for seed in 0..20 {
            let s = seed as f64;
            let x: Vec<f64> = (0..4 * M)
                .map(|i| {
                    let scale = if i < 2 * M { 2.0 } else { 30.0 };
                    scale * f64::sin(1.7 * s + 0.9 * i as f64 + 0.3)
                })
                .collect();
            let u: [f64; M] = core::array::from_fn(|i| f64::cos(s + i as f64));
            let (mut fast, mut reference) = (vec![0.0; 4 * M], vec![0.0; 4 * M]);
            plant.derivative(&x, &u, &mut fast);
            plant.derivative_reference(&x, &u, &mut reference);
            for i in 0..4 * M {
                assert_eq!(fast[i].to_bits(), reference[i].to_bits(), "{} seed {seed} [{i}]", arm.name);
            }
        }
    }

    #[test]
    fn the_full_solver_is_bit_identical_to_the_reference() {
        for name in crate::load::SHIPPED_ARMS {
            let arm = crate::load::load_named(name).unwrap();
            match arm.joint_count() {
                1 => fast_path_is_bit_identical::<1>(&arm),
                2 => fast_path_is_bit_identical::<2>(&arm),
                3 => fast_path_is_bit_identical::<3>(&arm),
                6 => fast_path_is_bit_identical::<6>(&arm),
                n => panic!("{n}"),
            }
        }
        for mounting in [RotorMounting::PrecedingLink, RotorMounting::Inertial] {
            fast_path_is_bit_identical::<3>(&spatial3(mounting));
            fast_path_is_bit_identical::<2>(&planar2(mounting));
        }
    }

    fn link_schur_agrees<const M: usize>(arm: &Arm) -> (f64, f64) {
        let full = Plant::<M>::new(arm).unwrap().with_solver(Solver::Full);
        let schur = full.clone().with_solver(Solver::LinkSchur);
        // Accelerations on random states, relative to the largest.
        let mut worst_rel = 0.0f64;
        for seed in 0..20 {
            let s = seed as f64;
            let x: Vec<f64> = (0..4 * M)
                .map(|i| (if i < 2 * M { 2.0 } else { 30.0 }) * f64::sin(1.7 * s + 0.9 * i as f64 + 0.3))
                .collect();
            let u: [f64; M] = core::array::from_fn(|i| f64::cos(s + i as f64));
            let (mut a, mut b) = (vec![0.0; 4 * M], vec![0.0; 4 * M]);
            full.derivative(&x, &u, &mut a);
            schur.derivative(&x, &u, &mut b);
            let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            worst_rel = (0..4 * M).fold(worst_rel, |w, i| w.max((a[i] - b[i]).abs() / scale));
        }
        // 0.1 s of motion at the plant's step (RK4, 25 µs): link angles.
        let mut xa = full.equilibrium(&core::array::from_fn(|i| 0.3 * (i as f64 + 1.0).sin()));
        for i in 0..M {
            xa[M + i] += 0.002 * (i as f64 + 1.0);
            xa[2 * M + i] = 0.5 - 0.15 * i as f64;
            xa[3 * M + i] = 20.0 - 7.0 * i as f64;
        }
        let mut xb = xa.clone();
        let torque = core::array::from_fn(|i| 0.05 * (1.0 - 0.3 * i as f64));
        let (ha, hb) = (Held { plant: &full, torque_nm: torque }, Held { plant: &schur, torque_nm: torque });
        let mut worst_angle = 0.0f64;
        for k in 0..4000 {
            rk4_step(&ha, k as f64 * 25e-6, &mut xa, 25e-6);
            rk4_step(&hb, k as f64 * 25e-6, &mut xb, 25e-6);
            worst_angle = (0..M).fold(worst_angle, |w, i| w.max((xa[i] - xb[i]).abs()));
        }
        (worst_rel, worst_angle)
    }

    #[test]
    fn the_link_schur_solver_agrees_with_the_full_cholesky_to_round_off() {
        for name in crate::load::SHIPPED_ARMS {
            let arm = crate::load::load_named(name).unwrap();
            let (rel, angle) = match arm.joint_count() {
                1 => link_schur_agrees::<1>(&arm),
                2 => link_schur_agrees::<2>(&arm),
                3 => link_schur_agrees::<3>(&arm),
                6 => link_schur_agrees::<6>(&arm),
                n => panic!("{n}"),
            };
            println!("{name}: max |Δq̈| / max |q̈| = {rel:.1e}, 0.1 s max |Δθ_l| = {angle:.1e} rad");
            assert!(rel < 1e-11 && angle < 1e-11, "{name}: {rel:e} {angle:e}");
        }
        for mounting in [RotorMounting::PrecedingLink, RotorMounting::Inertial] {
            let (rel, angle) = link_schur_agrees::<3>(&spatial3(mounting));
            assert!(rel < 1e-11 && angle < 1e-11, "spatial3 {mounting:?}: {rel:e} {angle:e}");
        }
    }

    #[test]
    fn energy_is_conserved_without_damping_adaptive_10_s() {
        for mounting in [RotorMounting::PrecedingLink, RotorMounting::Inertial] {
            let plant = Plant::<3>::new(&spatial3(mounting)).unwrap();
            let mut x = perturbed(&plant, [0.3, -0.6, 1.0]);
            let e0 = plant.energy_j(&x);
            let held = Held { plant: &plant, torque_nm: [0.0; 3] };
            let dp = Dopri54 { rtol: 1e-12, atol: 1e-12, max_step_s: 1e-2, min_step_s: 1e-12 };
            let (mut worst, mut ke_max, mut h) = (0.0f64, 0.0f64, 0.0);
            for k in 0..100 {
                let stats = dp.integrate(&held, 0.1 * k as f64, 0.1 * (k + 1) as f64, &mut x, h).unwrap();
                h = stats.last_step_s;
                worst = worst.max((plant.energy_j(&x) - e0).abs());
                ke_max = ke_max.max(plant.kinetic_energy_j(&x));
            }
            // Relative to the energy that sloshes between kinetic and potential.
            let relative = worst / ke_max;
            assert!(relative < 1e-8, "{mounting:?}: drift {relative:e} of the kinetic energy scale {ke_max} J");
        }
    }

    #[test]
    fn energy_never_increases_with_damping_and_no_input() {
        let mut arm = planar2(RotorMounting::PrecedingLink);
        for j in &mut arm.joints {
            j.drive.link_viscous_nm_s_per_rad = 0.2;
            j.drive.link_coulomb_nm = 0.3;
            j.drive.motor_viscous_nm_s_per_rad = 1e-4;
            j.drive.motor_coulomb_nm = 2e-3;
        }
        let plant = Plant::<2>::new(&arm).unwrap();
        let mut x = perturbed(&plant, [0.2, 0.5]);
        let held = Held { plant: &plant, torque_nm: [0.0; 2] };
        let mut e = plant.energy_j(&x);
        let e0 = e;
        for k in 0..20_000 {
            rk4_step(&held, k as f64 * 1e-4, &mut x, 1e-4);
            let e1 = plant.energy_j(&x);
            assert!(e1 <= e + 1e-9 * e0.abs(), "energy rose at step {k}: {e} -> {e1}");
            e = e1;
        }
        assert!(e < e0 - 1.0, "friction dissipated only {} J", e0 - e);
    }

    #[test]
    fn equilibrium_holds_with_the_feedforward_torque() {
        let plant = Plant::<3>::new(&spatial3(RotorMounting::PrecedingLink)).unwrap();
        let ql = [0.4, -0.3, 0.8];
        let x = plant.equilibrium(&ql);
        // u = −k_1 on each motor (= g_l/N, FF7's u_ff) keeps it at rest.
        let k = plant.model().spring_torques_nm(&ql, &core::array::from_fn(|i| x[3 + i]));
        let mut dx = vec![0.0; 12];
        plant.derivative(&x, &k.map(|v| -v), &mut dx);
        assert!(dx.iter().all(|v| v.abs() < 1e-9), "{dx:?}");
    }
}
