//! Reference trajectories for the link angles.

/// Septic smooth step `s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷` on `τ ∈ [0, 1]`: zero velocity,
/// acceleration and jerk at both ends (C³ when held at the ends). Returns `(s, ds/dτ, d²s/dτ²)`.
pub fn smooth_step(tau: f64) -> (f64, f64, f64) {
    let [s, ds, dds, _, _] = smooth_step_derivatives(tau);
    (s, ds, dds)
}

/// `s` and its first four derivatives in `τ` (held outside `[0, 1]`: the snap jumps at the ends,
/// which an exact inverse of a flexible joint feels as a torque step).
pub fn smooth_step_derivatives(tau: f64) -> [f64; 5] {
    if tau <= 0.0 {
        return [0.0; 5];
    }
    if tau >= 1.0 {
        return [1.0, 0.0, 0.0, 0.0, 0.0];
    }
    septic(tau)
}

/// The septic polynomial and its first four derivatives at `t` (not held).
fn septic(t: f64) -> [f64; 5] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        t3 * t * (35.0 + t * (-84.0 + t * (70.0 - 20.0 * t))),
        t3 * (140.0 + t * (-420.0 + t * (420.0 - 140.0 * t))),
        t2 * (420.0 + t * (-1680.0 + t * (2100.0 - 840.0 * t))),
        t * (840.0 + t * (-5040.0 + t * (8400.0 - 4200.0 * t))),
        840.0 + t * (-10080.0 + t * (25200.0 - 16800.0 * t)),
    ]
}

/// Proven bounds `S_k ≥ sup_{τ ∈ [0,1]} |s⁽ᵏ⁾(τ)|` of the smooth step's derivatives, `k = 0..=4`
/// (held outside `[0, 1]`, where the derivatives are zero, so these bound every `τ`).
///
/// Derived, not sampled: `s⁽⁵⁾ = 840(−12 + 60τ − 60τ²)` and `−12 ≤ −12 + 60τ − 60τ² ≤ 3` on
/// `[0, 1]`, so `|s⁽⁵⁾| ≤ 10080`; then, from the top down, `S_k = max over a grid of step Δ of
/// |s⁽ᵏ⁾| + S_{k+1} Δ/2` (every `τ` is within `Δ/2` of a grid point, and `s⁽ᵏ⁾` is
/// `S_{k+1}`-Lipschitz). The grid maxima are attained values, so each `S_k` is within
/// `S_{k+1} Δ/2` of the true supremum (e.g. `S_1 = 35/16 + 3e-6`).
pub fn smooth_step_derivative_bounds() -> [f64; 5] {
    const POINTS: usize = 20_000;
    let delta = 1.0 / POINTS as f64;
    let mut max = [0.0f64; 5];
    for k in 0..=POINTS {
        let d = septic(k as f64 * delta);
        for (m, v) in max.iter_mut().zip(d) {
            *m = m.max(v.abs());
        }
    }
    let mut bounds = [0.0; 5];
    let mut above = 10080.0;
    for k in (0..5).rev() {
        bounds[k] = max[k] + above * delta / 2.0;
        above = bounds[k];
    }
    bounds
}

/// Proven bounds on the reference's time derivatives: `bounds[k-1][i] ≥ sup_t |θ_i⁽ᵏ⁾(t)|`,
/// `k = 1, 2, 3`, over all `t` (the reference is held outside its duration).
pub type RateBounds<const M: usize> = [[f64; M]; 3];

/// A sequence of rest-to-rest moves through `waypoints_rad`, each taking `move_s` and followed by
/// a hold of `hold_s`. `speed_scale` divides every time: the same path, faster or slower.
#[derive(Clone, Debug, PartialEq)]
pub struct PointToPoint<const M: usize> {
    /// Start configuration, then one configuration per move, rad.
    pub waypoints_rad: Vec<[f64; M]>,
    /// Duration of each move at `speed_scale = 1`, s.
    pub move_s: f64,
    /// Hold after each move at `speed_scale = 1`, s.
    pub hold_s: f64,
    /// Time scaling: 2 runs the path twice as fast.
    pub speed_scale: f64,
}

/// The reference and its first four time derivatives, `[θ, θ̇, θ̈, θ⃛, θ⁽⁴⁾]` (rad, rad/s, …,
/// rad/s⁴), for an exact inverse (FF1) that differentiates the rigid inverse dynamics twice.
pub type Derivatives<const M: usize> = [[f64; M]; 5];

fn sample_of<const M: usize>(d: &Derivatives<M>) -> Sample<M> {
    Sample { angle_rad: d[0], velocity_rad_per_s: d[1], acceleration_rad_per_s2: d[2] }
}

/// A sample of the reference: angle, velocity, acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const M: usize> {
    /// rad
    pub angle_rad: [f64; M],
    /// rad/s
    pub velocity_rad_per_s: [f64; M],
    /// rad/s²
    pub acceleration_rad_per_s2: [f64; M],
}

impl<const M: usize> PointToPoint<M> {
    /// Total duration, s.
    pub fn duration_s(&self) -> f64 {
        (self.waypoints_rad.len().saturating_sub(1)) as f64 * (self.move_s + self.hold_s) / self.speed_scale
    }

    /// The reference at time `t_s` (held at the ends outside `[0, duration]`).
    pub fn sample(&self, t_s: f64) -> Sample<M> {
        sample_of(&self.derivatives(t_s))
    }

    /// Proven `sup_t |θ_i⁽ᵏ⁾|`, `k = 1..=3`: a move from `a` to `b` of duration `T` has
    /// `θ⁽ᵏ⁾ = (b − a) s⁽ᵏ⁾(τ)/Tᵏ`, so the bound is `max over moves |b_i − a_i| S_k / Tᵏ`.
    pub fn rate_bounds(&self) -> RateBounds<M> {
        let s = smooth_step_derivative_bounds();
        let move_s = self.move_s / self.speed_scale;
        let mut out = [[0.0f64; M]; 3];
        for pair in self.waypoints_rad.windows(2) {
            for (k, row) in out.iter_mut().enumerate() {
                for i in 0..M {
                    let v = (pair[1][i] - pair[0][i]).abs() * s[k + 1] / move_s.powi(k as i32 + 1);
                    row[i] = row[i].max(v);
                }
            }
        }
        out
    }

    /// The reference and four derivatives at `t_s`.
    pub fn derivatives(&self, t_s: f64) -> Derivatives<M> {
        let move_s = self.move_s / self.speed_scale;
        let period = (self.move_s + self.hold_s) / self.speed_scale;
        let moves = self.waypoints_rad.len().saturating_sub(1);
        let mut out = [[0.0; M]; 5];
        let Some(first) = self.waypoints_rad.first() else {
            return out;
        };
        if moves == 0 || t_s <= 0.0 {
            out[0] = *first;
            return out;
        }
        let k = ((t_s / period) as usize).min(moves - 1);
        let local = t_s - k as f64 * period;
        let (a, b) = (self.waypoints_rad[k], self.waypoints_rad[k + 1]);
        let s = smooth_step_derivatives(local / move_s);
        let mut time_scale = 1.0;
        for (order, row) in out.iter_mut().enumerate() {
            *row = core::array::from_fn(|i| {
                if order == 0 { a[i] + (b[i] - a[i]) * s[0] } else { (b[i] - a[i]) * s[order] * time_scale }
            });
            time_scale /= move_s;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_step_derivatives_and_end_conditions() {
        assert_eq!(smooth_step(0.0), (0.0, 0.0, 0.0));
        let (s, ds, dds) = smooth_step(1.0);
        assert!((s - 1.0).abs() < 1e-12 && ds.abs() < 1e-12 && dds.abs() < 1e-12);
        for i in 1..100 {
            let t = i as f64 / 100.0;
            let h = 1e-6;
            let (s, ds, dds) = smooth_step(t);
            assert!((ds - (smooth_step(t + h).0 - smooth_step(t - h).0) / (2.0 * h)).abs() < 1e-6);
            assert!((dds - (smooth_step(t + h).1 - smooth_step(t - h).1) / (2.0 * h)).abs() < 1e-5);
            assert!((0.0..=1.0).contains(&s));
        }
    }

    #[test]
    fn speed_scale_compresses_time() {
        let mut p =
            PointToPoint { waypoints_rad: vec![[0.0], [1.0], [0.0]], move_s: 1.0, hold_s: 0.5, speed_scale: 1.0 };
        let slow = p.sample(0.5);
        assert_eq!(p.duration_s(), 3.0);
        p.speed_scale = 2.0;
        assert_eq!(p.duration_s(), 1.5);
        let fast = p.sample(0.25);
        assert!((fast.angle_rad[0] - slow.angle_rad[0]).abs() < 1e-12);
        assert!((fast.velocity_rad_per_s[0] - 2.0 * slow.velocity_rad_per_s[0]).abs() < 1e-12);
        // Second move comes back.
        assert!((p.sample(1.5).angle_rad[0]).abs() < 1e-12);
        assert!((p.sample(0.6).angle_rad[0] - 1.0).abs() < 1e-12);
    }
}

/// Per-joint sinusoids `θ_i(t) = center_i + amplitude_i sin(2π f_i s t + phase_i)` (`s` the speed
/// scale). The default phase `−π/2` starts each joint at rest at `center − amplitude`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sinusoid<const M: usize> {
    /// rad
    pub center_rad: [f64; M],
    /// rad
    pub amplitude_rad: [f64; M],
    /// Hz at speed scale 1.
    pub frequency_hz: [f64; M],
    /// rad
    pub phase_rad: [f64; M],
    /// Time scaling.
    pub speed_scale: f64,
    /// Length, s (at the given speed).
    pub duration_s: f64,
}

impl<const M: usize> Sinusoid<M> {
    /// Proven `sup_t |θ_i⁽ᵏ⁾| = |A_i| ωᵢᵏ`, `k = 1..=3`.
    pub fn rate_bounds(&self) -> RateBounds<M> {
        core::array::from_fn(|k| {
            core::array::from_fn(|i| {
                let w = std::f64::consts::TAU * (self.frequency_hz[i] * self.speed_scale).abs();
                self.amplitude_rad[i].abs() * w.powi(k as i32 + 1)
            })
        })
    }

    /// The reference at `t_s`.
    pub fn sample(&self, t_s: f64) -> Sample<M> {
        sample_of(&self.derivatives(t_s))
    }

    /// The reference and four derivatives at `t_s`.
    pub fn derivatives(&self, t_s: f64) -> Derivatives<M> {
        let t = t_s.max(0.0);
        let mut out = [[0.0; M]; 5];
        for i in 0..M {
            let w = std::f64::consts::TAU * self.frequency_hz[i] * self.speed_scale;
            let (s, c) = (w * t + self.phase_rad[i]).sin_cos();
            let a = self.amplitude_rad[i];
            out[0][i] = self.center_rad[i] + a * s;
            out[1][i] = a * w * c;
            out[2][i] = -a * w * w * s;
            out[3][i] = -a * w * w * w * c;
            out[4][i] = a * w * w * w * w * s;
        }
        out
    }
}

/// A reference trajectory.
#[derive(Clone, Debug, PartialEq)]
pub enum Trajectory<const M: usize> {
    /// Rest-to-rest moves.
    PointToPoint(PointToPoint<M>),
    /// Sinusoids.
    Sinusoid(Sinusoid<M>),
}

impl<const M: usize> Trajectory<M> {
    /// The reference at `t_s`.
    pub fn sample(&self, t_s: f64) -> Sample<M> {
        match self {
            Trajectory::PointToPoint(p) => p.sample(t_s),
            Trajectory::Sinusoid(s) => s.sample(t_s),
        }
    }
    /// The reference and four derivatives at `t_s`.
    pub fn derivatives(&self, t_s: f64) -> Derivatives<M> {
        match self {
            Trajectory::PointToPoint(p) => p.derivatives(t_s),
            Trajectory::Sinusoid(s) => s.derivatives(t_s),
        }
    }
    /// Proven bounds on the time derivatives, see [`RateBounds`].
    pub fn rate_bounds(&self) -> RateBounds<M> {
        match self {
            Trajectory::PointToPoint(p) => p.rate_bounds(),
            Trajectory::Sinusoid(s) => s.rate_bounds(),
        }
    }
    /// Natural length, s.
    pub fn duration_s(&self) -> f64 {
        match self {
            Trajectory::PointToPoint(p) => p.duration_s(),
            Trajectory::Sinusoid(s) => s.duration_s,
        }
    }
}

#[cfg(test)]
mod sinusoid_tests {
    use super::*;

    #[test]
    fn sinusoid_derivatives_and_default_rest_start() {
        let s = Sinusoid {
            center_rad: [0.2],
            amplitude_rad: [0.5],
            frequency_hz: [0.7],
            phase_rad: [-std::f64::consts::FRAC_PI_2],
            speed_scale: 1.5,
            duration_s: 3.0,
        };
        let a = s.sample(0.0);
        assert!((a.angle_rad[0] - (0.2 - 0.5)).abs() < 1e-12 && a.velocity_rad_per_s[0].abs() < 1e-12);
        let h = 1e-6;
        let (p, m, c) = (s.sample(1.1 + h), s.sample(1.1 - h), s.sample(1.1));
        assert!(((p.angle_rad[0] - m.angle_rad[0]) / (2.0 * h) - c.velocity_rad_per_s[0]).abs() < 1e-7);
        assert!(
            ((p.velocity_rad_per_s[0] - m.velocity_rad_per_s[0]) / (2.0 * h) - c.acceleration_rad_per_s2[0]).abs()
                < 1e-6
        );
    }

    #[test]
    fn rate_bounds_hold_at_a_fine_grid_and_are_tight() {
        let s = smooth_step_derivative_bounds();
        // Closed forms: max s' = 140/64 and max |s'''| = 52.5, both at τ = 1/2; |s''''| = 840 at the ends.
        assert!(s[1] >= 140.0 / 64.0 && s[1] < 140.0 / 64.0 + 1e-3, "{s:?}");
        assert!(s[3] >= 52.5 && s[3] < 52.5 + 0.5, "{s:?}");
        assert!(s[4] >= 840.0 && s[4] < 841.0, "{s:?}");
        let p2p = Trajectory::PointToPoint(PointToPoint {
            waypoints_rad: vec![[0.0, 0.3], [1.0, -0.4], [0.2, 0.1]],
            move_s: 1.2,
            hold_s: 0.3,
            speed_scale: 1.7,
        });
        let sine = Trajectory::Sinusoid(Sinusoid {
            center_rad: [0.1, 0.0],
            amplitude_rad: [0.5, -0.2],
            frequency_hz: [0.7, 1.3],
            phase_rad: [0.3, -1.0],
            speed_scale: 1.5,
            duration_s: 3.0,
        });
        for traj in [p2p, sine] {
            let b = traj.rate_bounds();
            let mut seen = [[0.0f64; 2]; 3];
            for k in 0..=40_000 {
                let d = traj.derivatives(k as f64 * 1e-4);
                for order in 0..3 {
                    for i in 0..2 {
                        assert!(d[order + 1][i].abs() <= b[order][i], "order {} joint {i}", order + 1);
                        seen[order][i] = seen[order][i].max(d[order + 1][i].abs());
                    }
                }
            }
            for order in 0..3 {
                for i in 0..2 {
                    assert!(seen[order][i] > 0.99 * b[order][i], "loose: order {} {seen:?} {b:?}", order + 1);
                }
            }
        }
    }

    #[test]
    fn every_derivative_order_is_the_rate_of_the_one_before() {
        let p2p = Trajectory::PointToPoint(PointToPoint {
            waypoints_rad: vec![[0.0, 0.3], [1.0, -0.4], [0.2, 0.1]],
            move_s: 1.2,
            hold_s: 0.3,
            speed_scale: 1.7,
        });
        let sine = Trajectory::Sinusoid(Sinusoid {
            center_rad: [0.1, 0.0],
            amplitude_rad: [0.5, 0.2],
            frequency_hz: [0.7, 1.3],
            phase_rad: [0.3, -1.0],
            speed_scale: 1.5,
            duration_s: 3.0,
        });
        let h = 1e-6;
        for traj in [p2p, sine] {
            for t in [0.13, 0.41, 0.62, 1.0, 1.23] {
                let (p, m, c) = (traj.derivatives(t + h), traj.derivatives(t - h), traj.derivatives(t));
                for order in 0..4 {
                    for i in 0..2 {
                        let fd = (p[order][i] - m[order][i]) / (2.0 * h);
                        let tol = 1e-5 * (1.0 + c[order + 1][i].abs());
                        assert!((fd - c[order + 1][i]).abs() < tol, "t {t} order {order}: {fd} vs {}", c[order + 1][i]);
                    }
                }
                assert_eq!(traj.sample(t).acceleration_rad_per_s2, c[2]);
            }
        }
    }
}
