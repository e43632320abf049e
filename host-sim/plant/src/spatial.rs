//! Spatial vector algebra (Featherstone, *Rigid Body Dynamics Algorithms*, ch. 2), generic over
//! the scalar so the same code yields `M(q)` in `f64` and its exact derivatives `∂M/∂q_i` with
//! dual numbers (for the Christoffel `C`).
//!
//! Motion vectors are `[ω; v]`, force vectors `[n; f]`. A [`Transform`] `X = (E, r)` maps motion
//! vectors from frame A to frame B, where `E` rotates A-coordinates into B-coordinates and `r` is
//! B's origin in A-coordinates: `X m = [E ω; E (v − r × ω)]`.

use fw_core::Real;
use fw_core::scalar::Lift;

/// 3-vector.
pub type V3<T> = [T; 3];
/// 3×3 matrix, row-major.
pub type M3<T> = [[T; 3]; 3];
/// 6-vector.
pub type V6<T> = [T; 6];
/// 6×6 matrix, row-major.
pub type M6<T> = [[T; 6]; 6];

/// `a × b`.
pub fn cross<T: Real>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// `A v`.
pub fn mul3<T: Real>(a: &M3<T>, v: &V3<T>) -> V3<T> {
    core::array::from_fn(|i| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2])
}

/// `Aᵀ v`.
pub fn mul3t<T: Real>(a: &M3<T>, v: &V3<T>) -> V3<T> {
    core::array::from_fn(|i| a[0][i] * v[0] + a[1][i] * v[1] + a[2][i] * v[2])
}

/// `A B`.
pub fn matmul3<T: Real>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    core::array::from_fn(|i| core::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j]))
}

/// Rotation by `angle` about unit `axis` (Rodrigues), as the matrix mapping rotated-frame
/// coordinates into the original frame.
pub fn axis_angle<T: Lift<f64>>(axis: &V3<f64>, angle: T) -> M3<T> {
    let (s, c) = angle.sin_cos();
    let t = T::ONE - c;
    let [x, y, z] = *axis;
    [
        [c + t.scale(x * x), t.scale(x * y) - s.scale(z), t.scale(x * z) + s.scale(y)],
        [t.scale(y * x) + s.scale(z), c + t.scale(y * y), t.scale(y * z) - s.scale(x)],
        [t.scale(z * x) - s.scale(y), t.scale(z * y) + s.scale(x), c + t.scale(z * z)],
    ]
}

/// A Plücker transform `X = (E, r)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform<T> {
    /// Rotation from A-coordinates to B-coordinates.
    pub e: M3<T>,
    /// B's origin in A-coordinates.
    pub r: V3<T>,
}

impl<T: Real> Transform<T> {
    /// `X_2 X_1`: first `self` (A→B), then `next` (B→C).
    pub fn then(&self, next: &Transform<T>) -> Transform<T> {
        // E = E2 E1, r = r1 + E1ᵀ r2
        let r2 = mul3t(&self.e, &next.r);
        Transform { e: matmul3(&next.e, &self.e), r: core::array::from_fn(|i| self.r[i] + r2[i]) }
    }

    /// `X m` for a motion vector.
    pub fn motion(&self, m: &V6<T>) -> V6<T> {
        let w = [m[0], m[1], m[2]];
        let v = [m[3], m[4], m[5]];
        let rw = cross(&self.r, &w);
        let ew = mul3(&self.e, &w);
        let ev = mul3(&self.e, &[v[0] - rw[0], v[1] - rw[1], v[2] - rw[2]]);
        [ew[0], ew[1], ew[2], ev[0], ev[1], ev[2]]
    }

    /// `Xᵀ f` for a force vector given in B: the same force in A.
    pub fn force_back(&self, f: &V6<T>) -> V6<T> {
        let n = mul3t(&self.e, &[f[0], f[1], f[2]]);
        let lin = mul3t(&self.e, &[f[3], f[4], f[5]]);
        let rf = cross(&self.r, &lin);
        [n[0] + rf[0], n[1] + rf[1], n[2] + rf[2], lin[0], lin[1], lin[2]]
    }

    /// The 6×6 motion transform matrix.
    pub fn matrix(&self) -> M6<T> {
        let mut x = [[T::ZERO; 6]; 6];
        for j in 0..6 {
            let mut unit = [T::ZERO; 6];
            unit[j] = T::ONE;
            let col = self.motion(&unit);
            for i in 0..6 {
                x[i][j] = col[i];
            }
        }
        x
    }
}

/// Spatial inertia of a rigid body about its frame origin, from mass, centre of mass `c` and the
/// rotational inertia `Ī` about the centre of mass: `[[Ī + m c× c×ᵀ, m c×], [m c×ᵀ, m 1]]`.
pub fn rigid_body_inertia(mass: f64, com: &V3<f64>, inertia_com: &M3<f64>) -> M6<f64> {
    let cx = [[0.0, -com[2], com[1]], [com[2], 0.0, -com[0]], [-com[1], com[0], 0.0]];
    let mut m = [[0.0; 6]; 6];
    for i in 0..3 {
        for j in 0..3 {
            // c× c×ᵀ = −c× c×
            let cc: f64 = -(0..3).map(|k| cx[i][k] * cx[k][j]).sum::<f64>();
            m[i][j] = inertia_com[i][j] + mass * cc;
            m[i][j + 3] = mass * cx[i][j];
            m[i + 3][j] = mass * cx[j][i];
        }
        m[i + 3][i + 3] = mass;
    }
    m
}

/// `A v`.
pub fn mul6<T: Real>(a: &M6<T>, v: &V6<T>) -> V6<T> {
    core::array::from_fn(|i| {
        let mut acc = T::ZERO;
        for j in 0..6 {
            acc += a[i][j] * v[j];
        }
        acc
    })
}

/// `Xᵀ I X` for an inertia `I` in B and the transform `X` (A→B): the inertia in A.
pub fn inertia_back<T: Real>(x: &M6<T>, inertia: &M6<T>) -> M6<T> {
    let mut ix = [[T::ZERO; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            let mut acc = T::ZERO;
            for k in 0..6 {
                acc += inertia[i][k] * x[k][j];
            }
            ix[i][j] = acc;
        }
    }
    let mut out = [[T::ZERO; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            let mut acc = T::ZERO;
            for k in 0..6 {
                acc += x[k][i] * ix[k][j];
            }
            out[i][j] = acc;
        }
    }
    out
}

/// [`inertia_back`]`(&x.matrix(), inertia)` without forming the 6×6 matrix and without the
/// products with its zero upper-right block: the same sums in the same order otherwise, so the
/// same values (up to the sign of an exact zero).
pub fn inertia_back_transform(x: &Transform<f64>, inertia: &M6<f64>) -> M6<f64> {
    let e = &x.e;
    let r = &x.r;
    // The lower-left block of `x.matrix()`: column j is `E (−(r × e_j))`, whose zero component
    // is skipped (as `motion` computes it, the other two terms in their order).
    let lower: M3<f64> = core::array::from_fn(|i| {
        [e[i][1] * -r[2] + e[i][2] * r[1], e[i][0] * r[2] + e[i][2] * -r[0], e[i][0] * -r[1] + e[i][1] * r[0]]
    });
    let mut xm = [[0.0; 6]; 6];
    for i in 0..3 {
        for j in 0..3 {
            xm[i][j] = e[i][j];
            xm[i + 3][j] = lower[i][j];
            xm[i + 3][j + 3] = e[i][j];
        }
    }
    let mut ix = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..3 {
            let mut acc = 0.0;
            for k in 0..6 {
                acc += inertia[i][k] * xm[k][j];
            }
            ix[i][j] = acc;
        }
        for j in 3..6 {
            let mut acc = 0.0;
            for k in 3..6 {
                acc += inertia[i][k] * xm[k][j];
            }
            ix[i][j] = acc;
        }
    }
    let mut out = [[0.0; 6]; 6];
    for j in 0..6 {
        for i in 0..3 {
            let mut acc = 0.0;
            for k in 0..6 {
                acc += xm[k][i] * ix[k][j];
            }
            out[i][j] = acc;
        }
        for i in 3..6 {
            let mut acc = 0.0;
            for k in 3..6 {
                acc += xm[k][i] * ix[k][j];
            }
            out[i][j] = acc;
        }
    }
    out
}

/// Spatial cross product for motion vectors, `v ×m`.
pub fn cross_motion<T: Real>(v: &V6<T>, m: &V6<T>) -> V6<T> {
    let w = [v[0], v[1], v[2]];
    let vl = [v[3], v[4], v[5]];
    let mw = [m[0], m[1], m[2]];
    let mv = [m[3], m[4], m[5]];
    let a = cross(&w, &mw);
    let b = cross(&w, &mv);
    let c = cross(&vl, &mw);
    [a[0], a[1], a[2], b[0] + c[0], b[1] + c[1], b[2] + c[2]]
}

/// Spatial cross product for force vectors, `v ×* f`.
pub fn cross_force<T: Real>(v: &V6<T>, f: &V6<T>) -> V6<T> {
    let w = [v[0], v[1], v[2]];
    let vl = [v[3], v[4], v[5]];
    let n = [f[0], f[1], f[2]];
    let fl = [f[3], f[4], f[5]];
    let a = cross(&w, &n);
    let b = cross(&vl, &fl);
    let c = cross(&w, &fl);
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], c[0], c[1], c[2]]
}

/// Lift a constant 6×6 matrix.
pub fn lift6<T: Lift<f64>>(a: &M6<f64>) -> M6<T> {
    a.map(|row| row.map(T::lift))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transform_composition_and_inverse_consistency() {
        let a = Transform { e: axis_angle(&[0.0, 0.0, 1.0], 0.4f64), r: [0.1, -0.2, 0.3] };
        let b = Transform { e: axis_angle(&[0.6, 0.0, 0.8], -1.1f64), r: [0.5, 0.0, -0.1] };
        let m = [0.3, -0.1, 0.7, 1.0, 2.0, -0.5];
        let ab = a.then(&b);
        let direct = ab.motion(&m);
        let stepwise = b.motion(&a.motion(&m));
        for i in 0..6 {
            assert!((direct[i] - stepwise[i]).abs() < 1e-12);
        }
        // Power is invariant: (X m)·f_B = m·(Xᵀ f_B).
        let f = [0.2, 0.9, -0.4, 1.5, -0.3, 0.8];
        let lhs: f64 = (0..6).map(|i| ab.motion(&m)[i] * f[i]).sum();
        let back = ab.force_back(&f);
        let rhs: f64 = (0..6).map(|i| m[i] * back[i]).sum();
        assert!((lhs - rhs).abs() < 1e-12);
    }

    #[test]
    fn rigid_body_inertia_gives_the_kinetic_energy_of_a_point_mass() {
        let inertia = rigid_body_inertia(2.0, &[0.3, 0.0, 0.0], &[[0.0; 3]; 3]);
        // Rotating about z at 1 rad/s: v_com = 0.3 m/s, T = ½ m v² = 0.09.
        let v = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let h = mul6(&inertia, &v);
        let t: f64 = 0.5 * (0..6).map(|i| v[i] * h[i]).sum::<f64>();
        assert!((t - 0.09).abs() < 1e-15);
    }
}
