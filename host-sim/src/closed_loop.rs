//! Sampled-data closed loop: the plant integrated between ticks, the controller's torque held
//! (zero-order hold) over each sample period, exactly as a drive runs it.

use crate::single_joint::{SingleJointPlant, State};
use crate::trajectory::PointToPoint;
use fw_core::{Controller, Measurement, Real, Reference};

/// One logged tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceRow {
    /// s
    pub time_s: f64,
    /// θ_ld, rad
    pub link_angle_desired_rad: f64,
    /// θ_l, rad
    pub link_angle_rad: f64,
    /// θ_m, rad
    pub motor_angle_rad: f64,
    /// θ_md, rad
    pub motor_angle_desired_rad: f64,
    /// u, N·m
    pub torque_nm: f64,
    /// u_ff, N·m
    pub feedforward_torque_nm: f64,
    /// Torque saturated this tick.
    pub saturated: bool,
}

/// Tracking figures of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// max |θ_l − θ_ld|, rad
    pub max_link_error_rad: f64,
    /// RMS of θ_l − θ_ld, rad
    pub rms_link_error_rad: f64,
    /// |θ_l − θ_ld| at the end, rad
    pub final_link_error_rad: f64,
    /// max |u|, N·m
    pub max_torque_nm: f64,
    /// Fraction of ticks with saturated torque.
    pub saturated_fraction: f64,
    /// Whether any tick faulted.
    pub faulted: bool,
}

/// Run `controller` against `plant` along `trajectory` for `duration_s`.
///
/// The plant starts at rest in equilibrium at the trajectory's start; each sample period is
/// `substeps` RK4 steps. Link sensors are ideal (the controller reads what FF8 needs).
pub fn run_single_joint<S: Real>(
    plant: &SingleJointPlant,
    controller: &mut Controller<S, 1>,
    trajectory: &PointToPoint<1>,
    duration_s: f64,
    sample_period_s: f64,
    substeps: usize,
) -> (Vec<TraceRow>, Summary) {
    let ticks = (duration_s / sample_period_s).round() as usize;
    let h = sample_period_s / substeps as f64;
    let mut x: State = plant.equilibrium(trajectory.sample(0.0).angle_rad[0]);
    let mut trace = Vec::with_capacity(ticks);
    let (mut max_e, mut sum_e2, mut max_u, mut sat, mut faulted) = (0.0f64, 0.0, 0.0f64, 0usize, false);
    for k in 0..ticks {
        let t = k as f64 * sample_period_s;
        let r = trajectory.sample(t);
        let s = S::from_f64;
        let m = Measurement {
            link_angle_rad: [s(x.link_angle_rad)],
            link_velocity_rad_per_s: [s(x.link_velocity_rad_per_s)],
            motor_angle_rad: [s(x.motor_angle_rad)],
            motor_velocity_rad_per_s: [s(x.motor_velocity_rad_per_s)],
        };
        let reference =
            Reference { link_angle_rad: [s(r.angle_rad[0])], link_velocity_rad_per_s: [s(r.velocity_rad_per_s[0])] };
        let out = controller.step(&m, &reference);
        let u = out.torque_nm[0].to_f64();
        let e = x.link_angle_rad - r.angle_rad[0];
        max_e = max_e.max(e.abs());
        sum_e2 += e * e;
        max_u = max_u.max(u.abs());
        sat += usize::from(out.saturated.any());
        faulted |= out.fault.is_some();
        trace.push(TraceRow {
            time_s: t,
            link_angle_desired_rad: r.angle_rad[0],
            link_angle_rad: x.link_angle_rad,
            motor_angle_rad: x.motor_angle_rad,
            motor_angle_desired_rad: out.motor_angle_desired_rad[0].to_f64(),
            torque_nm: u,
            feedforward_torque_nm: out.feedforward_torque_nm[0].to_f64(),
            saturated: out.saturated.any(),
        });
        for _ in 0..substeps {
            x = plant.rk4_step(&x, u, h);
        }
    }
    let final_e = trace.last().map_or(0.0, |row| (row.link_angle_rad - row.link_angle_desired_rad).abs());
    let n = ticks.max(1) as f64;
    let summary = Summary {
        max_link_error_rad: max_e,
        rms_link_error_rad: (sum_e2 / n).sqrt(),
        final_link_error_rad: final_e,
        max_torque_nm: max_u,
        saturated_fraction: sat as f64 / n,
        faulted,
    };
    (trace, summary)
}
