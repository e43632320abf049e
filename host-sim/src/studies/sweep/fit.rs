//! Fits of the sweep: the measured convergence rate at rest, and least-squares slopes (the
//! exponents of the measured Tables 1–2).

use crate::trace::{Column, Group, Trace};

/// Length of the window, from the moment the reference stops, over which the rate at rest is
/// fitted: the same at every speed scale, so the rates compare (the final hold is at least the
/// scenario's extra 0.5 s).
pub const SETTLING_WINDOW_S: f64 = 0.5;

/// The measured convergence rate at rest: over the first [`SETTLING_WINDOW_S`] after the
/// reference stops for good, the least-squares slope of `−ln‖Δθ_l(t)‖`, fitted while the error is
/// above a thousandth of its value when the reference stopped. `None` if that stretch is shorter
/// than 50 ms or the error does not fall by 10× over it (a rest error: the rigid and cascaded
/// loops).
pub fn settling_rate_per_s(trace: &Trace) -> Option<f64> {
    let m = trace.joint_count();
    let columns = |g: Group| -> Vec<usize> { (0..m).map(|j| trace.index(Column::Joint(g, j))).collect() };
    let (desired, actual) = (columns(Group::LinkAngleDesired), columns(Group::LinkAngle));
    let time = trace.index(Column::Time);
    let rows: Vec<&[f64]> = trace.rows().collect();
    let last = rows.last()?;
    let at_rest = |r: &[f64]| desired.iter().all(|&d| r[d] == last[d]);
    let start = rows.iter().rposition(|r| !at_rest(r)).map_or(0, |k| k + 1);
    let error = |r: &[f64]| desired.iter().zip(&actual).map(|(&d, &a)| (r[a] - r[d]).powi(2)).sum::<f64>().sqrt();
    let t_stop = rows.get(start)?[time];
    let end = rows[start..].iter().position(|r| r[time] > t_stop + SETTLING_WINDOW_S).map_or(rows.len(), |k| start + k);
    let rest = &rows[start..end];
    let (first, final_row) = (rest.first()?, rest.last()?);
    if final_row[time] - first[time] < 0.05 || error(final_row) > 0.1 * error(first) {
        return None;
    }
    let floor = 1e-3 * error(first);
    let points: Vec<(f64, f64)> =
        rest.iter().filter(|r| error(r) > floor && error(r) > 0.0).map(|r| (r[time], error(r).ln())).collect();
    if points.len() < 10 {
        return None;
    }
    least_squares_slope(&points).map(|slope| -slope)
}

/// Least-squares slope of `log y` against `log x` (the exponent of `y ∝ x^k`).
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> =
        points.iter().filter(|(x, y)| *x > 0.0 && *y > 0.0).map(|(x, y)| (x.ln(), y.ln())).collect();
    least_squares_slope(&pts)
}

/// Least-squares slope of `y` against `x` (`None` for fewer than two points or constant `x`).
fn least_squares_slope(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant::closed_loop::TraceRow;

    #[test]
    fn log_log_slope_recovers_the_exponent() {
        let pts: Vec<(f64, f64)> = [0.25, 0.5, 1.0, 2.0].iter().map(|&x| (x, 3e-3 * x * x)).collect();
        assert!((log_log_slope(&pts).unwrap() - 2.0).abs() < 1e-12);
        assert!(log_log_slope(&pts[..1]).is_none());
    }

    fn synthetic_run(error: impl Fn(f64) -> f64) -> Trace {
        // One joint: the reference moves until t = 1 s, then rests at 0.5 rad for 1 s.
        let rows: Vec<TraceRow<1>> = (0..2000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let desired = if t < 1.0 { 0.5 * t } else { 0.5 };
                TraceRow {
                    time_s: t,
                    link_angle_desired_rad: [desired],
                    link_velocity_desired_rad_per_s: [0.0],
                    link_acceleration_desired_rad_per_s2: [0.0],
                    link_angle_rad: [desired + error(t)],
                    link_velocity_rad_per_s: [0.0],
                    motor_velocity_rad_per_s: [0.0],
                    motor_angle_rad: [0.0],
                    motor_angle_desired_rad: [0.0],
                    torque_nm: [0.0],
                    feedforward_torque_nm: [0.0],
                    saturated: 0,
                    fault_code: 0,
                }
            })
            .collect();
        Trace::from_rows(vec!["j".into()], &rows)
    }

    #[test]
    fn settling_rate_is_the_decay_rate_at_rest_and_none_for_a_rest_error() {
        let decaying = synthetic_run(|t| if t < 1.0 { 1e-3 } else { 1e-3 * (-7.0 * (t - 1.0)).exp() });
        let rate = settling_rate_per_s(&decaying).unwrap();
        assert!((rate - 7.0).abs() < 1e-6, "{rate}");
        // Only the first SETTLING_WINDOW_S counts: a slower tail after it does not change the rate.
        let two_rates = synthetic_run(|t| match t {
            t if t < 1.0 => 1e-3,
            t if t < 1.5 => 1e-3 * (-7.0 * (t - 1.0)).exp(),
            t => 1e-3 * (-3.5f64).exp() * (-(t - 1.5)).exp(),
        });
        let rate = settling_rate_per_s(&two_rates).unwrap();
        assert!((rate - 7.0).abs() < 0.05, "{rate}");
        // A rest error (the rigid loop's spring deflection) does not decay.
        assert_eq!(settling_rate_per_s(&synthetic_run(|_| 2e-3)), None);
    }
}
