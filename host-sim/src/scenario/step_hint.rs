//! Why a plant state became non-finite: the integration step against the springs. The stiffest
//! mode of the undamped linearization at the run's start, `ω² = λ_max(M(q)⁻¹ ∂k/∂q)`, against
//! the fixed RK4 step `h`: classic RK4 is unstable on the imaginary axis beyond
//! `ω·h = 2√2 ≈ 2.83`, so a stiff spring (stiffness 1e10) shows up as a diverged run that only
//! more substeps cure.

use super::build::Experiment;
use plant::closed_loop::Integrator;

/// RK4's stability limit on the imaginary axis, `2√2`.
pub const RK4_IMAGINARY_LIMIT: f64 = 2.0 * std::f64::consts::SQRT_2;

/// The stiffest spring mode of the plant at state `x` (link and motor angles first), rad/s:
/// `√λ_max` of `M⁻¹ K` with `K` the spring forces' Jacobian (central differences) and `M` the
/// mass matrix, by power iteration (the eigenvalues are real and non-negative: `M⁻¹K` is
/// similar to `L⁻¹ K L⁻ᵀ`). An estimate of a linearization, for a hint only.
pub fn stiffest_mode_rad_per_s<const M: usize>(plant: &plant::plant::Plant<M>, x: &[f64]) -> Option<f64> {
    let n = 2 * M;
    let mass = plant.forces(x).mass_matrix;
    let mut k = vec![vec![0.0; n]; n];
    for j in 0..n {
        let dq = 1e-7 * x[j].abs().max(1.0);
        let (mut plus, mut minus) = (x.to_vec(), x.to_vec());
        plus[j] += dq;
        minus[j] -= dq;
        let (fp, fm) = (plant.forces(&plus).spring, plant.forces(&minus).spring);
        for i in 0..n {
            k[i][j] = (fp[i] - fm[i]) / (2.0 * dq);
        }
    }
    let mut v = vec![1.0; n];
    let mut lambda = 0.0;
    for _ in 0..500 {
        let kv: Vec<f64> = (0..n).map(|i| (0..n).map(|j| k[i][j] * v[j]).sum()).collect();
        let w = solve(&mass, kv)?;
        let norm = w.iter().map(|a| a * a).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        let vnorm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        lambda = norm / vnorm;
        v = w.iter().map(|a| a / norm).collect();
    }
    Some(lambda.sqrt())
}

/// `a⁻¹ b` by Gaussian elimination with partial pivoting (`None`: singular).
fn solve(a: &[Vec<f64>], mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    let mut a: Vec<Vec<f64>> = a.to_vec();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    for c in (0..n).rev() {
        let s: f64 = (c + 1..n).map(|k| a[c][k] * b[k]).sum();
        b[c] = (b[c] - s) / a[c][c];
    }
    Some(b)
}

impl<const M: usize> Experiment<M> {
    /// What a diverged run says about the integration step: `ω·h` of the stiffest spring mode
    /// at the start against RK4's limit, and how many substeps would resolve it.
    pub fn step_hint(&self) -> String {
        let x = self.plant.equilibrium(&self.trajectory.sample(0.0).angle_rad);
        let Some(omega) = stiffest_mode_rad_per_s(&self.plant, &x) else {
            return "the stiffest spring mode could not be estimated".into();
        };
        match self.timing.integrator {
            Integrator::Rk4 { substeps } => {
                let h = self.timing.sample_period_s / substeps.max(1) as f64;
                let wh = omega * h;
                if wh > RK4_IMAGINARY_LIMIT {
                    let need = (substeps as f64 * wh / 2.5).ceil();
                    format!(
                        "the stiffest spring mode has ω ≈ {omega:.4e} rad/s and the RK4 step is h = {h:.4e} s: \
                         ω·h = {wh:.3} > 2.83 (2√2), RK4 is unstable; raise integrator.substeps to at least {need} \
                         (ω·h ≈ 2.5) or lower the stiffness"
                    )
                } else {
                    format!(
                        "ω·h = {wh:.3} ≤ 2.83 for the stiffest spring mode (ω ≈ {omega:.4e} rad/s, h = {h:.4e} s): \
                         the step resolves the springs, so the closed loop itself is unstable (gains, speed, limits)"
                    )
                }
            }
            Integrator::Dopri54 { .. } => format!(
                "the stiffest spring mode has ω ≈ {omega:.4e} rad/s; the adaptive integrator controls its step, so \
                 the closed loop itself is unstable (gains, speed, limits)"
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_joint_mode_is_the_closed_form() {
        // One joint without gyroscopic coupling (inertial mounting: M diagonal), motor-side spring
        // k_1 = k δ with δ = N θ_l − θ_m: K = k [[N², −N], [−N, 1]], whose one non-zero
        // eigenvalue against M is ω² = k (N²/M_11 + 1/M_22).
        let mut arm = plant::load::load_named("spong1").unwrap();
        arm.mounting = plant::arm::RotorMounting::Inertial;
        let p = plant::plant::Plant::<1>::new(&arm).unwrap();
        let x = p.equilibrium(&[0.3]);
        let m = p.forces(&x).mass_matrix;
        let n = p.model().gear_ratio()[0];
        let k = p.model().springs()[0].stiffness_at_zero_nm_per_rad();
        let want = (k * (n * n / m[0][0] + 1.0 / m[1][1])).sqrt();
        let got = stiffest_mode_rad_per_s(&p, &x).unwrap();
        assert!((got - want).abs() < 1e-5 * want, "{got} vs {want} (M = {m:?}, N = {n}, k = {k})");
    }
}
