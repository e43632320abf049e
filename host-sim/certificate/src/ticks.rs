//! What both run checks need of a simulated run, computed once per tick: the desired state, the
//! error `Δθ`, `Δθ̇`, `M(θ)`, `Ṁ`, Christoffel `C`, the variation `e` of the torque actually
//! applied (so sampling, quantization and `f32` rounding are in it), deflections and saturation.

use crate::error_system::{Desired, ErrorSystem, mass_matrix};
use crate::paper::lyapunov::{ErrorState, InitialV};
use nalgebra::{DMatrix, DVector};
use plant::closed_loop::TraceRow;
use plant::trajectory::Sample;

/// Plant state `[θ_l; θ_m; θ̇_l; θ̇_m]` of a trace row.
pub fn state_of<const M: usize>(row: &TraceRow<M>) -> Vec<f64> {
    let mut x = Vec::with_capacity(4 * M);
    x.extend_from_slice(&row.link_angle_rad);
    x.extend_from_slice(&row.motor_angle_rad);
    x.extend_from_slice(&row.link_velocity_rad_per_s);
    x.extend_from_slice(&row.motor_velocity_rad_per_s);
    x
}

/// The reference sample of a trace row.
pub fn reference_of<const M: usize>(row: &TraceRow<M>) -> Sample<M> {
    Sample {
        angle_rad: row.link_angle_desired_rad,
        velocity_rad_per_s: row.link_velocity_desired_rad_per_s,
        acceleration_rad_per_s2: row.link_acceleration_desired_rad_per_s2,
    }
}

/// What the check needs of one tick, computed once and shared by every variant.
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    /// s
    pub time_s: f64,
    /// `θ_d, θ̇_d, θ̈_d`.
    pub desired: Desired,
    /// `Δθ`.
    pub angle_error: DVector<f64>,
    /// `Δθ̇`.
    pub velocity_error: DVector<f64>,
    /// `Δθ̈` under the applied torque.
    pub acceleration_error: DVector<f64>,
    /// The continuous-time control law `u_c(t)` at this state (f64, unclamped), N·m.
    pub continuous_torque_nm: Vec<f64>,
    /// The applied torque, N·m.
    pub torque_nm: Vec<f64>,
    /// How long the applied torque has been held, s (0 at a tick; see [`with_hold`]).
    pub held_s: f64,
    /// `M(θ)`.
    pub mass: DMatrix<f64>,
    /// `Ṁ(θ, θ̇)`.
    pub mass_rate: DMatrix<f64>,
    /// `C_C(θ, θ̇)`.
    pub coriolis: DMatrix<f64>,
    /// `e` of the applied torque.
    pub perturbation: DVector<f64>,
    /// Spring deflections `N θ_l − θ_m`, rad.
    pub deflection_rad: Vec<f64>,
    /// Any joint saturated.
    pub saturated: bool,
}

/// Tick rows and substep rows ([`plant::closed_loop::run_substeps`]) in time order (a tick
/// before the substep row that ends the previous period at the same instant, whose torque is
/// the held one).
pub fn merged<const M: usize>(trace: &[TraceRow<M>], substeps: &[TraceRow<M>]) -> Vec<TraceRow<M>> {
    merged_with_hold(trace, substeps).0
}

/// [`merged`], and how long each row's torque has been held (for [`with_hold`]): `0` at the
/// ticks, `t − t_k` at the substeps of period `k` (`substeps.len()/trace.len()` per period).
pub fn merged_with_hold<const M: usize>(
    trace: &[TraceRow<M>],
    substeps: &[TraceRow<M>],
) -> (Vec<TraceRow<M>>, Vec<f64>) {
    let per = substeps.len() / trace.len().max(1);
    let mut rows = Vec::with_capacity(trace.len() + substeps.len());
    for (k, tick) in trace.iter().enumerate() {
        rows.push((*tick, 0.0));
        for s in substeps.iter().skip(k * per).take(per) {
            rows.push((*s, s.time_s - tick.time_s));
        }
    }
    rows.into_iter().unzip()
}

/// Set each tick's hold time (from [`merged_with_hold`]).
pub fn with_hold(mut ticks: Vec<Tick>, held_s: &[f64]) -> Vec<Tick> {
    for (t, h) in ticks.iter_mut().zip(held_s) {
        t.held_s = *h;
    }
    ticks
}

/// The error-system data of every `stride`-th row of `trace`.
pub fn ticks<const M: usize>(system: &mut ErrorSystem<'_, M>, trace: &[TraceRow<M>], stride: usize) -> Vec<Tick> {
    let n = 2 * M;
    let gear = *system.plant().model().gear_ratio();
    let to = |a: Vec<Vec<f64>>| DMatrix::from_fn(n, n, |r, c| a[r][c]);
    trace
        .iter()
        .step_by(stride.max(1))
        .map(|row| {
            let x = state_of(row);
            let mut x_rate = vec![0.0; 4 * M];
            system.plant().derivative(&x, &row.torque_nm, &mut x_rate);
            let desired = system.desired(&reference_of(row), &x, &x_rate);
            let continuous = system.dual_output(&reference_of(row), &x, &x_rate).torque_nm.map(|v| v.re).to_vec();
            let (q, qd) = (&x[..n], &x[n..]);
            // ∂M/∂q once for Ṁ, C and e (each would evaluate it again, 2m dual CRBAs).
            let dm = system.plant().dynamics().mass_matrix_derivatives(q);
            let coriolis = to(coriolis_of(&dm, qd));
            Tick {
                time_s: row.time_s,
                angle_error: DVector::from_column_slice(q) - &desired.angle,
                velocity_error: DVector::from_column_slice(qd) - &desired.velocity,
                acceleration_error: DVector::from_column_slice(&x_rate[n..]) - &desired.acceleration,
                continuous_torque_nm: continuous,
                torque_nm: row.torque_nm.to_vec(),
                held_s: 0.0,
                mass: mass_matrix(system.plant(), q),
                mass_rate: to(mass_rate_of(&dm, qd)),
                perturbation: system.perturbation_with_coriolis(&x, &row.torque_nm, &desired, &coriolis),
                coriolis,
                deflection_rad: (0..M).map(|i| gear[i] * x[i] - x[M + i]).collect(),
                saturated: row.saturated != 0,
                desired,
            }
        })
        .collect()
}

/// `Ṁ = Σ_i ∂M/∂q_i q̇_i` from `dm = ∂M/∂q`: `plant::dynamics::Dynamics::mass_matrix_rate`'s
/// arithmetic, in its order (bit for bit, a test holds it).
fn mass_rate_of(dm: &[Vec<Vec<f64>>], qd: &[f64]) -> Vec<Vec<f64>> {
    let n = qd.len();
    (0..n).map(|r| (0..n).map(|c| (0..n).map(|i| dm[i][r][c] * qd[i]).sum()).collect()).collect()
}

/// Christoffel `C(q, q̇)` from `dm = ∂M/∂q`: `Dynamics::coriolis_christoffel`'s arithmetic, in
/// its order (bit for bit, a test holds it).
fn coriolis_of(dm: &[Vec<Vec<f64>>], qd: &[f64]) -> Vec<Vec<f64>> {
    let n = qd.len();
    let mut c = vec![vec![0.0; n]; n];
    for k in 0..n {
        for j in 0..n {
            c[k][j] = (0..n).map(|i| 0.5 * (dm[i][k][j] + dm[j][k][i] - dm[k][i][j]) * qd[i]).sum();
        }
    }
    c
}

impl Tick {
    /// The error state `V_1` needs.
    pub(crate) fn state(&self) -> ErrorState<'_> {
        ErrorState { mass: &self.mass, angle_error: &self.angle_error, velocity_error: &self.velocity_error }
    }

    /// `V_1` at this tick as a function of `c`.
    pub fn initial_v(&self, p: &DMatrix<f64>, dv: &DMatrix<f64>) -> InitialV {
        InitialV::new(p, dv, &self.state())
    }
}

#[cfg(test)]
mod tests {
    use super::{coriolis_of, mass_rate_of};
    use plant::arm::RotorMounting;
    use plant::plant::Plant;
    use plant::testing::planar2;

    #[test]
    fn mass_rate_and_coriolis_from_one_derivative_are_the_plants_bit_for_bit() {
        let plant = Plant::<2>::new(&planar2(RotorMounting::PrecedingLink)).unwrap();
        let d = plant.dynamics();
        for (q, qd) in
            [([0.3, -1.2, 30.0, -120.0], [0.7, -2.1, 70.0, 3.0]), ([2.9, 0.4, -1.0, 5.0], [-0.2, 1.5, 0.1, -9.0])]
        {
            let dm = d.mass_matrix_derivatives(&q);
            let bits = |m: Vec<Vec<f64>>| m.into_iter().flatten().map(f64::to_bits).collect::<Vec<_>>();
            assert_eq!(bits(mass_rate_of(&dm, &qd)), bits(d.mass_matrix_rate(&q, &qd)));
            assert_eq!(bits(coriolis_of(&dm, &qd)), bits(d.coriolis_christoffel(&q, &qd)));
            // Not trivially: the elbow moves, so C ≠ 0.
            assert!(d.coriolis_christoffel(&q, &qd).iter().flatten().any(|v| v.abs() > 1e-3));
        }
    }
}
