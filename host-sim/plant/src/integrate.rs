//! ODE integrators for the plant: fixed-step classical RK4 and adaptive Dormand–Prince 5(4).

/// `ẋ = f(t, x)`, written into `dx`.
pub trait System {
    /// State dimension.
    fn dim(&self) -> usize;
    /// Evaluate the right-hand side.
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]);
}

fn axpy(out: &mut [f64], x: &[f64], terms: &[(f64, &[f64])]) {
    for i in 0..out.len() {
        let mut v = x[i];
        for (a, k) in terms {
            v += a * k[i];
        }
        out[i] = v;
    }
}

/// One classical Runge–Kutta step of size `h` (4 evaluations).
pub fn rk4_step<S: System>(sys: &S, t: f64, x: &mut [f64], h: f64) {
    /// States up to this size (every arm of up to 8 joints) keep the stages on the stack.
    const STACK: usize = 32;
    let n = sys.dim();
    if n <= STACK {
        let mut stages = [[0.0; STACK]; 5];
        let [k1, k2, k3, k4, tmp] = &mut stages;
        rk4_stages(sys, t, x, h, [&mut k1[..n], &mut k2[..n], &mut k3[..n], &mut k4[..n], &mut tmp[..n]]);
    } else {
        let mut stages: Vec<Vec<f64>> = (0..5).map(|_| vec![0.0; n]).collect();
        let [k1, k2, k3, k4, tmp] = &mut stages[..] else { unreachable!() };
        rk4_stages(sys, t, x, h, [k1, k2, k3, k4, tmp]);
    }
}

fn rk4_stages<S: System>(sys: &S, t: f64, x: &mut [f64], h: f64, [k1, k2, k3, k4, tmp]: [&mut [f64]; 5]) {
    let n = x.len();
    sys.rhs(t, x, k1);
    axpy(tmp, x, &[(0.5 * h, k1)]);
    sys.rhs(t + 0.5 * h, tmp, k2);
    axpy(tmp, x, &[(0.5 * h, k2)]);
    sys.rhs(t + 0.5 * h, tmp, k3);
    axpy(tmp, x, &[(h, k3)]);
    sys.rhs(t + h, tmp, k4);
    for i in 0..n {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// Error-controlled Dormand–Prince 5(4) (the `ode45`/`RK45` pair), local extrapolation, FSAL.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri54 {
    /// Relative tolerance per component.
    pub rtol: f64,
    /// Absolute tolerance per component.
    pub atol: f64,
    /// Largest step, s.
    pub max_step_s: f64,
    /// Smallest step before giving up, s.
    pub min_step_s: f64,
}

/// Counters of an adaptive run.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
    /// Last accepted step size, s (a good first guess for the next interval).
    pub last_step_s: f64,
}

/// The adaptive integrator could not meet its tolerance above its minimum step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTooSmall {
    /// Time reached, s.
    pub time_s: f64,
}

impl std::fmt::Display for StepTooSmall {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "adaptive step fell below its minimum at t = {} s", self.time_s)
    }
}
impl std::error::Error for StepTooSmall {}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// 5th-order weights minus 4th-order weights (error estimate).
const E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

impl Dopri54 {
    /// Integrate `x` from `t0` to `t1`, starting with step `h0` (0 picks `(t1 − t0)/10`).
    pub fn integrate<S: System>(
        &self,
        sys: &S,
        t0: f64,
        t1: f64,
        x: &mut [f64],
        h0: f64,
    ) -> Result<Stats, StepTooSmall> {
        let n = sys.dim();
        let mut k: Vec<Vec<f64>> = (0..7).map(|_| vec![0.0; n]).collect();
        let mut tmp = vec![0.0; n];
        let mut stats = Stats::default();
        let mut t = t0;
        let mut h = if h0 > 0.0 { h0 } else { (t1 - t0) / 10.0 }.min(self.max_step_s);
        sys.rhs(t, x, &mut k[0]);
        stats.evaluations += 1;
        while t < t1 {
            let last = t + h >= t1;
            let step = if last { t1 - t } else { h };
            for s in 1..7 {
                for i in 0..n {
                    let mut v = x[i];
                    for j in 0..s {
                        v += step * A[s][j] * k[j][i];
                    }
                    tmp[i] = v;
                }
                let (done, rest) = k.split_at_mut(s);
                let _ = done;
                sys.rhs(t + C[s] * step, &tmp, &mut rest[0]);
                stats.evaluations += 1;
            }
            // tmp holds the 5th-order solution (stage 7 is evaluated at it: FSAL).
            let mut err = 0.0;
            for i in 0..n {
                let e: f64 = (0..7).map(|s| E[s] * k[s][i]).sum::<f64>() * step;
                let scale = self.atol + self.rtol * x[i].abs().max(tmp[i].abs());
                err += (e / scale).powi(2);
            }
            let err = (err / n as f64).sqrt();
            if err <= 1.0 {
                t = if last { t1 } else { t + step };
                x.copy_from_slice(&tmp);
                k.swap(0, 6);
                stats.accepted += 1;
                stats.last_step_s = step;
            } else {
                stats.rejected += 1;
            }
            let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
            h = (step * factor).min(self.max_step_s);
            if h < self.min_step_s && t < t1 {
                return Err(StepTooSmall { time_s: t });
            }
        }
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator ẍ = −ω² x.
    struct Oscillator(f64);
    impl System for Oscillator {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = x[1];
            dx[1] = -self.0 * self.0 * x[0];
        }
    }

    #[test]
    fn rk4_is_fourth_order() {
        let sys = Oscillator(2.0);
        let err = |h: f64| {
            let mut x = [1.0, 0.0];
            let steps = (1.0 / h).round() as usize;
            for k in 0..steps {
                rk4_step(&sys, k as f64 * h, &mut x, h);
            }
            (x[0] - f64::cos(2.0)).abs()
        };
        let ratio = err(0.01) / err(0.005);
        assert!((14.0..18.0).contains(&ratio), "error ratio {ratio} (16 for 4th order)");
    }

    #[test]
    fn dopri_meets_its_tolerance() {
        let sys = Oscillator(30.0);
        for rtol in [1e-6, 1e-9, 1e-12] {
            let d = Dopri54 { rtol, atol: rtol * 1e-3, max_step_s: 1.0, min_step_s: 1e-12 };
            let mut x = [1.0, 0.0];
            let stats = d.integrate(&sys, 0.0, 2.0, &mut x, 0.0).unwrap();
            let e = (x[0] - f64::cos(60.0)).abs();
            assert!(e < 2000.0 * rtol, "rtol {rtol}: error {e:e} after {stats:?}");
        }
    }
}
