//! Gravity torques `g_l(θ_l)` of a serial arm of revolute joints, O(M) per evaluation.
//!
//! The table follows URDF conventions, so an arm exported from its URDF needs no conversion:
//! joint `i` sits at `origin` (translation, then roll/pitch/yaw `R = R_z(yaw) R_y(pitch) R_x(roll)`)
//! in the frame of link `i−1` (the base for `i = 0`), rotates about `axis` given in its own frame,
//! and carries link `i` whose centre of mass is `link_com_m` in that frame. Rotor `i` is a mass on
//! joint `i`'s axis at its origin, carried by link `i−1` (docs/DESIGN.md: its stator is fixed to link
//! `i−1`); a balanced rotor adds no motor-side gravity, so `g_m = 0`.
//!
//! Validation rotates every joint frame so that its axis is the local `z`; the per-tick
//! evaluation then needs one sine/cosine and two 3×3 constant rotations per joint:
//! a forward pass carries the gravity vector into each link frame, a backward pass accumulates
//! each subtree's mass and first moment about the joint, and
//! `g_i = ∂P/∂θ_i = γ_i,x h_i,y − γ_i,y h_i,x` (gravity `γ_i` and first moment `h_i` in frame `i`).

use crate::error::{ConfigError, Field};
use crate::scalar::{Dual, Lift, Real};
use crate::validate::{fits, non_negative};

/// One joint of the gravity table, as written in a URDF (f64, SI).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct JointGravitySpec {
    /// Joint origin translation in the parent link frame, m.
    pub origin_xyz_m: [f64; 3],
    /// Joint origin roll, pitch, yaw (URDF `rpy`), rad.
    pub origin_rpy_rad: [f64; 3],
    /// Rotation axis in the joint frame (normalized at validation).
    pub axis: [f64; 3],
    /// Mass of link `i`, kg.
    pub link_mass_kg: f64,
    /// Centre of mass of link `i` in the joint frame, m.
    pub link_com_m: [f64; 3],
    /// Mass of rotor `i` (on the axis at the joint origin, carried by link `i−1`), kg.
    pub rotor_mass_kg: f64,
}

impl JointGravitySpec {
    /// A massless joint about `axis` at `origin_xyz_m`, no rotation of the frame.
    pub const fn revolute(origin_xyz_m: [f64; 3], axis: [f64; 3]) -> Self {
        Self {
            origin_xyz_m,
            origin_rpy_rad: [0.0; 3],
            axis,
            link_mass_kg: 0.0,
            link_com_m: [0.0; 3],
            rotor_mass_kg: 0.0,
        }
    }
}

/// The gravity table of an `M`-joint serial arm (f64, SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GravitySpec<const M: usize> {
    /// Gravitational acceleration in the base frame, m/s² (e.g. `[0, 0, -9.81]`).
    pub gravity_m_per_s2: [f64; 3],
    /// Joints from the base outwards.
    pub joints: [JointGravitySpec; M],
}

/// One joint of the validated gravity table, in axis-aligned frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointGravity<S> {
    /// Constant rotation from the aligned parent frame to this aligned joint frame at zero angle
    /// (row-major; the joint then rotates about the local `z`).
    pub fixed_rotation: [[S; 3]; 3],
    /// Joint origin in the aligned parent frame, m.
    pub origin_m: [S; 3],
    /// Link centre of mass in the aligned joint frame, m.
    pub link_com_m: [S; 3],
    /// Link mass, kg.
    pub link_mass_kg: S,
    /// Rotor mass at the joint origin, kg.
    pub rotor_mass_kg: S,
}

/// Validated gravity model `g_l(θ_l)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GravityModel<S, const M: usize> {
    gravity_m_per_s2: [S; 3],
    /// `F_0ᵀ γ_0`: gravity in the first joint's aligned frame at zero angle, a constant.
    gravity_first_joint_frame: [S; 3],
    /// Per joint: link first moment `m_i c_i` (aligned joint frame), a constant.
    link_first_moment: [[S; 3]; M],
    /// Per joint: `(mass beyond joint i, rotor i+1 included) · origin_{i+1}`, a constant (zero
    /// for the last joint).
    carried_first_moment: [[S; 3]; M],
    joints: [JointGravity<S>; M],
}

type Mat3 = [[f64; 3]; 3];

fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}
fn transpose(a: &Mat3) -> Mat3 {
    core::array::from_fn(|i| core::array::from_fn(|j| a[j][i]))
}
fn mat_vec(a: &Mat3, v: &[f64; 3]) -> [f64; 3] {
    core::array::from_fn(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

/// URDF roll/pitch/yaw: `R_z(yaw) R_y(pitch) R_x(roll)`.
pub fn rpy_to_rotation(rpy: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = libm::sincos(rpy[0]);
    let (sp, cp) = libm::sincos(rpy[1]);
    let (sy, cy) = libm::sincos(rpy[2]);
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// A rotation whose third column is the unit vector `a` (maps local `z` onto `a`).
fn align_z_to(a: [f64; 3]) -> Mat3 {
    if a == [0.0, 0.0, 1.0] {
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    }
    if a == [0.0, 0.0, -1.0] {
        return [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]];
    }
    let helper = if libm::fabs(a[0]) < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let d: f64 = (0..3).map(|k| helper[k] * a[k]).sum();
    let x0: [f64; 3] = core::array::from_fn(|k| helper[k] - d * a[k]);
    let nx = libm::sqrt(x0.iter().map(|v| v * v).sum());
    let x: [f64; 3] = x0.map(|v| v / nx);
    let y = [a[1] * x[2] - a[2] * x[1], a[2] * x[0] - a[0] * x[2], a[0] * x[1] - a[1] * x[0]];
    [[x[0], y[0], a[0]], [x[1], y[1], a[1]], [x[2], y[2], a[2]]]
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl<const M: usize> GravitySpec<M> {
    /// Validate the table and convert it to axis-aligned frames.
    pub fn validate(&self) -> Result<GravityModel<f64, M>, ConfigError> {
        if !finite3(&self.gravity_m_per_s2) {
            return Err(ConfigError::NonFinite { field: Field::GravityVector, joint: 0 });
        }
        let mut joints = [JointGravity {
            fixed_rotation: [[0.0; 3]; 3],
            origin_m: [0.0; 3],
            link_com_m: [0.0; 3],
            link_mass_kg: 0.0,
            rotor_mass_kg: 0.0,
        }; M];
        let mut parent_alignment: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for (i, (spec, out)) in self.joints.iter().zip(joints.iter_mut()).enumerate() {
            let joint = i as u8;
            if !finite3(&spec.origin_xyz_m) || !finite3(&spec.origin_rpy_rad) {
                return Err(ConfigError::NonFinite { field: Field::JointOrigin, joint });
            }
            if !finite3(&spec.axis) {
                return Err(ConfigError::NonFinite { field: Field::JointAxis, joint });
            }
            let norm = libm::sqrt(spec.axis.iter().map(|v| v * v).sum());
            if norm < 1e-9 {
                return Err(ConfigError::ZeroAxis { joint });
            }
            for (value, field) in [(spec.link_mass_kg, Field::LinkMass), (spec.rotor_mass_kg, Field::RotorMass)] {
                non_negative(value, field, i)?;
            }
            if !finite3(&spec.link_com_m) {
                return Err(ConfigError::NonFinite { field: Field::LinkCenterOfMass, joint });
            }
            let axis = spec.axis.map(|v| v / norm);
            let alignment = align_z_to(axis);
            let parent_t = transpose(&parent_alignment);
            out.fixed_rotation = mat_mul(&mat_mul(&parent_t, &rpy_to_rotation(spec.origin_rpy_rad)), &alignment);
            out.origin_m = mat_vec(&parent_t, &spec.origin_xyz_m);
            out.link_com_m = mat_vec(&transpose(&alignment), &spec.link_com_m);
            out.link_mass_kg = spec.link_mass_kg;
            out.rotor_mass_kg = spec.rotor_mass_kg;
            parent_alignment = alignment;
        }
        let g = self.gravity_m_per_s2;
        let f0 = joints.first().map_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], |j| j.fixed_rotation);
        let gravity_first_joint_frame = core::array::from_fn(|j| f0[0][j] * g[0] + f0[1][j] * g[1] + f0[2][j] * g[2]);
        let link_first_moment = joints.map(|j| j.link_com_m.map(|c| c * j.link_mass_kg));
        let mut carried_first_moment = [[0.0; 3]; M];
        let mut beyond = 0.0;
        for i in (0..M).rev() {
            if let Some(child) = joints.get(i + 1) {
                carried_first_moment[i] = child.origin_m.map(|o| beyond * o);
            }
            beyond += joints[i].link_mass_kg + joints[i].rotor_mass_kg;
        }
        Ok(GravityModel {
            gravity_m_per_s2: g,
            gravity_first_joint_frame,
            link_first_moment,
            carried_first_moment,
            joints,
        })
    }
}

impl<const M: usize> GravityModel<f64, M> {
    /// Whether every number of the table fits `S` (absolute quantities: range only).
    pub(crate) fn check_fits<S: Real>(&self) -> Result<(), ConfigError> {
        let all = |v: &[f64; 3], field: Field, joint: usize| v.iter().try_for_each(|&x| fits::<S>(x, field, joint));
        all(&self.gravity_m_per_s2, Field::GravityVector, 0)?;
        all(&self.gravity_first_joint_frame, Field::GravityVector, 0)?;
        for (i, j) in self.joints.iter().enumerate() {
            j.fixed_rotation.iter().try_for_each(|row| all(row, Field::JointOrigin, i))?;
            all(&j.origin_m, Field::JointOrigin, i)?;
            all(&j.link_com_m, Field::LinkCenterOfMass, i)?;
            fits::<S>(j.link_mass_kg, Field::LinkMass, i)?;
            fits::<S>(j.rotor_mass_kg, Field::RotorMass, i)?;
            all(&self.link_first_moment[i], Field::LinkCenterOfMass, i)?;
            all(&self.carried_first_moment[i], Field::JointOrigin, i)?;
        }
        Ok(())
    }

    /// A bound on every `|g_l,i(θ_l)|`, N·m: `|γ| Σ_j (|m_j c_j| + |carried first moment_j|)`
    /// (each subtree's first moment is at most the sum of its parts').
    pub(crate) fn torque_bound_nm(&self) -> f64 {
        let norm = |v: &[f64; 3]| libm::sqrt(v.iter().map(|x| x * x).sum());
        let moments: f64 = (0..M).map(|i| norm(&self.link_first_moment[i]) + norm(&self.carried_first_moment[i])).sum();
        norm(&self.gravity_m_per_s2) * moments
    }

    /// Convert to the controller's scalar.
    pub fn cast<S: Real>(&self) -> GravityModel<S, M> {
        let c3 = |v: [f64; 3]| v.map(S::from_f64);
        GravityModel {
            gravity_m_per_s2: c3(self.gravity_m_per_s2),
            gravity_first_joint_frame: c3(self.gravity_first_joint_frame),
            link_first_moment: self.link_first_moment.map(c3),
            carried_first_moment: self.carried_first_moment.map(c3),
            joints: self.joints.map(|j| JointGravity {
                fixed_rotation: j.fixed_rotation.map(c3),
                origin_m: c3(j.origin_m),
                link_com_m: c3(j.link_com_m),
                link_mass_kg: S::from_f64(j.link_mass_kg),
                rotor_mass_kg: S::from_f64(j.rotor_mass_kg),
            }),
        }
    }
}

impl<S: Real, const M: usize> GravityModel<S, M> {
    /// The validated joints (axis-aligned frames).
    pub fn joints(&self) -> &[JointGravity<S>; M] {
        &self.joints
    }

    /// `g_l(θ_l)`, N·m, link side: the generalized gravity force `∂P/∂θ_l` in (3.1)–(3.2).
    #[inline]
    pub fn torques(&self, link_angle_rad: &[S; M]) -> [S; M] {
        self.kernel::<S>(link_angle_rad)
    }

    /// `(g_l(θ_l), ∇g_l(θ_l)·θ̇_l)`: the torques and their rate along `θ̇_l`, one pass with dual
    /// numbers. The rate is what (5.31) and the FF8 velocity need.
    #[inline]
    pub fn torques_and_rate(&self, link_angle_rad: &[S; M], link_velocity_rad_per_s: &[S; M]) -> ([S; M], [S; M]) {
        let q: [Dual<S>; M] = core::array::from_fn(|i| Dual::new(link_angle_rad[i], link_velocity_rad_per_s[i]));
        let g = self.kernel::<Dual<S>>(&q);
        (g.map(|d| d.re), g.map(|d| d.du))
    }

    #[inline(always)]
    fn kernel<T: Lift<S>>(&self, q: &[T; M]) -> [T; M] {
        // Forward: gravity vector and (sin, cos) of each joint, in each link frame.
        let mut gamma: [[T; 3]; M] = [[T::ZERO; 3]; M];
        let mut trig: [(T, T); M] = [(T::ZERO, T::ZERO); M];
        let mut parent = [T::ZERO; 3];
        for (i, ((joint, qi), (g_out, t_out))) in
            self.joints.iter().zip(q.iter()).zip(gamma.iter_mut().zip(trig.iter_mut())).enumerate()
        {
            let f = &joint.fixed_rotation;
            // v = Fᵀ γ_parent (a constant for the first joint)
            let v: [T; 3] = if i == 0 {
                self.gravity_first_joint_frame.map(T::lift)
            } else {
                core::array::from_fn(|j| parent[0].scale(f[0][j]) + parent[1].scale(f[1][j]) + parent[2].scale(f[2][j]))
            };
            let (s, c) = qi.sin_cos();
            *g_out = if i == 0 {
                // Constant v: scale instead of full products.
                let g0 = self.gravity_first_joint_frame;
                [c.scale(g0[0]) + s.scale(g0[1]), c.scale(g0[1]) - s.scale(g0[0]), T::lift(g0[2])]
            } else {
                [c * v[0] + s * v[1], c * v[1] - s * v[0], v[2]]
            };
            *t_out = (s, c);
            parent = *g_out;
        }
        // Backward: subtree first moment h_i about joint i (frame i) and subtree mass.
        let mut torque = [T::ZERO; M];
        let mut h_child = [T::ZERO; 3];
        let mut child: Option<(&JointGravity<S>, (T, T))> = None;
        for i in (0..M).rev() {
            let joint = &self.joints[i];
            let g = gamma[i];
            let first = self.link_first_moment[i];
            let h = if let Some((cj, (s, c))) = child {
                // m_i c_i + F_{i+1} R_z(θ_{i+1}) h_{i+1} + (mass beyond) · origin_{i+1}
                let rz = [c * h_child[0] - s * h_child[1], s * h_child[0] + c * h_child[1], h_child[2]];
                let f = &cj.fixed_rotation;
                let carried = self.carried_first_moment[i];
                let h: [T; 3] = core::array::from_fn(|k| {
                    rz[0].scale(f[k][0]) + rz[1].scale(f[k][1]) + rz[2].scale(f[k][2]) + T::lift(first[k] + carried[k])
                });
                torque[i] = g[0] * h[1] - g[1] * h[0];
                h
            } else {
                // Last joint: its subtree's first moment is the constant m c.
                torque[i] = g[0].scale(first[1]) - g[1].scale(first[0]);
                first.map(T::lift)
            };
            h_child = h;
            child = Some((joint, trig[i]));
        }
        torque
    }

    /// Potential energy `P(θ_l) = −Σ m γ·p` of links and rotors, J, from world-frame forward
    /// kinematics (a second, independent evaluation: `g_l = ∇P` is checked against it).
    pub fn potential_energy_j(&self, link_angle_rad: &[S; M]) -> S {
        let mut rot = [[S::ONE, S::ZERO, S::ZERO], [S::ZERO, S::ONE, S::ZERO], [S::ZERO, S::ZERO, S::ONE]];
        let mut pos = [S::ZERO; 3];
        let mut energy = S::ZERO;
        let g = self.gravity_m_per_s2;
        let dot = |a: &[S; 3]| a[0] * g[0] + a[1] * g[1] + a[2] * g[2];
        for (joint, q) in self.joints.iter().zip(link_angle_rad.iter()) {
            let r3 = |m: &[[S; 3]; 3], v: &[S; 3]| -> [S; 3] {
                core::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
            };
            let offset = r3(&rot, &joint.origin_m);
            pos = core::array::from_fn(|k| pos[k] + offset[k]);
            energy -= joint.rotor_mass_kg * dot(&pos);
            let f = &joint.fixed_rotation;
            let rf: [[S; 3]; 3] = core::array::from_fn(|i| {
                core::array::from_fn(|j| rot[i][0] * f[0][j] + rot[i][1] * f[1][j] + rot[i][2] * f[2][j])
            });
            let (s, c) = q.sin_cos();
            rot = core::array::from_fn(|i| [c * rf[i][0] + s * rf[i][1], c * rf[i][1] - s * rf[i][0], rf[i][2]]);
            let com = r3(&rot, &joint.link_com_m);
            let com_world: [S; 3] = core::array::from_fn(|k| pos[k] + com[k]);
            energy -= joint.link_mass_kg * dot(&com_world);
        }
        energy
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) const G: f64 = 9.81;

    /// Planar 2R arm in the vertical x–z plane, angles from the horizontal, positive lifts the
    /// arm (axes along −y). Link lengths l1, COMs lc1, lc2 on the link x axes.
    pub(crate) fn planar2(m1: f64, m2: f64, rotor2: f64, l1: f64, lc1: f64, lc2: f64) -> GravitySpec<2> {
        GravitySpec {
            gravity_m_per_s2: [0.0, 0.0, -G],
            joints: [
                JointGravitySpec {
                    link_mass_kg: m1,
                    link_com_m: [lc1, 0.0, 0.0],
                    rotor_mass_kg: 0.7,
                    ..JointGravitySpec::revolute([0.0, 0.0, 0.3], [0.0, -1.0, 0.0])
                },
                JointGravitySpec {
                    link_mass_kg: m2,
                    link_com_m: [lc2, 0.0, 0.0],
                    rotor_mass_kg: rotor2,
                    ..JointGravitySpec::revolute([l1, 0.0, 0.0], [0.0, -1.0, 0.0])
                },
            ],
        }
    }

    #[test]
    fn single_link_closed_form() {
        let spec = GravitySpec {
            gravity_m_per_s2: [0.0, 0.0, -G],
            joints: [JointGravitySpec {
                link_mass_kg: 2.0,
                link_com_m: [0.4, 0.0, 0.0],
                ..JointGravitySpec::revolute([0.0, 0.0, 0.0], [0.0, -1.0, 0.0])
            }],
        };
        let g = spec.validate().unwrap();
        for i in -20..=20 {
            let q = i as f64 * 0.3;
            let t = g.torques(&[q])[0];
            assert!((t - 2.0 * G * 0.4 * libm::cos(q)).abs() < 1e-12, "{q}: {t}");
        }
    }

    #[test]
    fn planar_two_link_with_rotor_mass_closed_form() {
        let (m1, m2, mr2, l1, lc1, lc2) = (3.0, 2.0, 0.5, 0.6, 0.25, 0.3);
        let g = planar2(m1, m2, mr2, l1, lc1, lc2).validate().unwrap();
        for &(q1, q2) in &[(0.0, 0.0), (0.4, -1.1), (-2.0, 2.5), (1.3, 0.2)] {
            let t = g.torques(&[q1, q2]);
            let c1 = libm::cos(q1);
            let c12 = libm::cos(q1 + q2);
            let g2 = m2 * lc2 * G * c12;
            let g1 = (m1 * lc1 + (m2 + mr2) * l1) * G * c1 + g2;
            assert!((t[0] - g1).abs() < 1e-12 && (t[1] - g2).abs() < 1e-12, "{t:?} vs {g1}, {g2}");
        }
    }

    /// A 6-joint arm with arbitrary origins, rotations and axes.
    pub(crate) fn spatial6() -> GravitySpec<6> {
        let j = |xyz: [f64; 3], rpy: [f64; 3], axis: [f64; 3], m: f64, com: [f64; 3], mr: f64| JointGravitySpec {
            origin_xyz_m: xyz,
            origin_rpy_rad: rpy,
            axis,
            link_mass_kg: m,
            link_com_m: com,
            rotor_mass_kg: mr,
        };
        GravitySpec {
            gravity_m_per_s2: [0.3, -0.2, -9.81],
            joints: [
                j([0.0, 0.0, 0.5], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 8.0, [0.0, 0.05, 0.1], 1.0),
                j([0.1, 0.0, 0.2], [1.57, 0.0, 0.3], [0.0, 0.0, 1.0], 17.4, [0.068, 0.006, -0.016], 0.9),
                j([0.43, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 1.0, 1.0], 4.8, [0.0, -0.07, 0.014], 0.7),
                j([0.02, 0.43, 0.0], [-1.57, 0.0, 0.0], [1.0, 0.0, 0.0], 0.82, [0.0, 0.0, -0.019], 0.3),
                j([0.0, 0.0, 0.0], [1.57, 0.4, 0.0], [0.3, -0.4, 0.87], 0.34, [0.0, 0.0, 0.0], 0.2),
                j([0.0, 0.0, 0.06], [0.0, 0.0, -0.7], [0.0, -1.0, 0.0], 0.09, [0.0, 0.0, 0.032], 0.1),
            ],
        }
    }

    fn raw_potential<const M: usize>(spec: &GravitySpec<M>, q: &[f64; M]) -> f64 {
        // Direct URDF kinematics: T_i = T_{i-1} · origin · Rot(axis, q), Rodrigues rotation.
        let mut rot: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut pos = [0.0; 3];
        let mut p = 0.0;
        let dot = |a: [f64; 3]| (0..3).map(|k| a[k] * spec.gravity_m_per_s2[k]).sum::<f64>();
        for (j, &qi) in spec.joints.iter().zip(q.iter()) {
            let o = mat_vec(&rot, &j.origin_xyz_m);
            pos = core::array::from_fn(|k| pos[k] + o[k]);
            p -= j.rotor_mass_kg * dot(pos);
            let n = libm::sqrt(j.axis.iter().map(|v| v * v).sum());
            let [x, y, z] = j.axis.map(|v| v / n);
            let (s, c) = libm::sincos(qi);
            let t = 1.0 - c;
            let rod = [
                [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
                [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
                [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
            ];
            rot = mat_mul(&mat_mul(&rot, &rpy_to_rotation(j.origin_rpy_rad)), &rod);
            let com = mat_vec(&rot, &j.link_com_m);
            p -= j.link_mass_kg * dot(core::array::from_fn(|k| pos[k] + com[k]));
        }
        p
    }

    #[test]
    fn torques_are_the_gradient_of_the_urdf_potential_energy() {
        let spec = spatial6();
        let g = spec.validate().unwrap();
        let configs = [[0.0; 6], [0.3, -0.7, 1.2, 2.0, -0.4, 0.9], [-2.5, 1.1, 0.2, -1.7, 3.0, -0.1]];
        for q in configs {
            // The model's own potential agrees with independent URDF kinematics...
            assert!((g.potential_energy_j(&q) - raw_potential(&spec, &q)).abs() < 1e-10);
            // ...and its torques are that potential's gradient.
            let t = g.torques(&q);
            for i in 0..6 {
                let h = 1e-6;
                let mut qp = q;
                let mut qm = q;
                qp[i] += h;
                qm[i] -= h;
                let fd = (raw_potential(&spec, &qp) - raw_potential(&spec, &qm)) / (2.0 * h);
                assert!((t[i] - fd).abs() < 1e-6, "joint {i}: {} vs {fd}", t[i]);
            }
        }
    }

    #[test]
    fn rate_is_the_directional_derivative() {
        let g = spatial6().validate().unwrap();
        let q = [0.3, -0.7, 1.2, 2.0, -0.4, 0.9];
        let v = [1.0, -0.5, 2.0, 0.3, -1.5, 0.7];
        let (t, rate) = g.torques_and_rate(&q, &v);
        assert_eq!(t, g.torques(&q));
        let h = 1e-6;
        let tp = g.torques(&core::array::from_fn(|i| q[i] + h * v[i]));
        let tm = g.torques(&core::array::from_fn(|i| q[i] - h * v[i]));
        for i in 0..6 {
            let fd = (tp[i] - tm[i]) / (2.0 * h);
            assert!((rate[i] - fd).abs() < 1e-6, "joint {i}: {} vs {fd}", rate[i]);
        }
    }

    #[test]
    fn f32_model_matches_f64() {
        let g64 = spatial6().validate().unwrap();
        let g32 = g64.cast::<f32>();
        let q = [0.3, -0.7, 1.2, 2.0, -0.4, 0.9];
        let t64 = g64.torques(&q);
        let t32 = g32.torques(&q.map(|x| x as f32));
        for i in 0..6 {
            assert!((f64::from(t32[i]) - t64[i]).abs() < 2e-5 * (1.0 + t64[0].abs()), "{i}");
        }
    }

    #[test]
    fn q32_model_matches_f64_better_than_f32_does() {
        // Torques and rates (dual numbers) along a sweep of angles and speeds, relative to
        // 1 + |value|. Q32's error is the integer sine's 1e-9 times moments (≈ 30 N·m) times
        // speeds (≈ 10 rad/s), ~1e-7 absolute; f32's is its sine's 2.5e-7 times the same.
        let g64 = spatial6().validate().unwrap();
        let gq = g64.cast::<crate::Q32>();
        let g32 = g64.cast::<f32>();
        let (mut worst_q32, mut worst_f32) = (0.0f64, 0.0f64);
        let rel = |a: f64, b: f64| (a - b).abs() / (1.0 + b.abs());
        for k in 0..200 {
            let q: [f64; 6] = core::array::from_fn(|i| -3.0 + 0.03 * k as f64 + 0.7 * i as f64);
            let v: [f64; 6] = core::array::from_fn(|i| 5.0 - 0.05 * k as f64 + i as f64);
            let (t64, r64) = g64.torques_and_rate(&q, &v);
            let (tq, rq) = gq.torques_and_rate(&q.map(crate::Q32::from_f64), &v.map(crate::Q32::from_f64));
            let (t32, r32) = g32.torques_and_rate(&q.map(|x| x as f32), &v.map(|x| x as f32));
            for i in 0..6 {
                worst_q32 = worst_q32.max(rel(tq[i].to_f64(), t64[i])).max(rel(rq[i].to_f64(), r64[i]));
                worst_f32 = worst_f32.max(rel(f64::from(t32[i]), t64[i])).max(rel(f64::from(r32[i]), r64[i]));
            }
        }
        assert!(worst_q32 < 2e-7 && worst_q32 < worst_f32 / 10.0, "Q32 {worst_q32:e}, f32 {worst_f32:e}");
    }

    #[test]
    fn invalid_tables_name_the_joint_and_field() {
        let mut spec = spatial6();
        spec.joints[4].axis = [0.0; 3];
        assert_eq!(spec.validate().unwrap_err(), ConfigError::ZeroAxis { joint: 4 });
        let mut spec = spatial6();
        spec.joints[2].link_mass_kg = -1.0;
        assert_eq!(spec.validate().unwrap_err(), ConfigError::Negative { field: Field::LinkMass, joint: 2 });
        let mut spec = spatial6();
        spec.joints[1].origin_rpy_rad[2] = f64::INFINITY;
        assert_eq!(spec.validate().unwrap_err(), ConfigError::NonFinite { field: Field::JointOrigin, joint: 1 });
    }
}
