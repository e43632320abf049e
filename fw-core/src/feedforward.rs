//! The simplified feedforward of Section 5: FF7 (5.29)–(5.31) and FF8 (5.36)–(5.39).
//!
//! Both produce the desired motor state `(θ_md, θ̇_md)` that the motor-state feedback tracks and
//! the feedforward torque `u_ff`. A third mode, [`FeedforwardSpec::RigidNone`], is the rigid-joint
//! reference `θ_md = N θ_ld`, `u_ff = 0` that drive firmware uses today — a baseline, not part of
//! the paper's design.

use crate::error::{ConfigError, Field};
use crate::linalg::{self, BlockMatrix, Mat};
use crate::model::ArmModel;
use crate::scalar::Real;
use crate::spring::SpringLaw;
use crate::validate::fits;

/// The matrix `R` of the split `r(θ) = r̄(θ) + Rθ` (3.9), in `M × M` blocks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RMatrix<const M: usize> {
    /// `R_11` (link–link).
    pub r11: Mat<f64, M>,
    /// `R_12` (link rows, motor columns); must be invertible for FF8.
    pub r12: Mat<f64, M>,
    /// `R_21` (motor rows, link columns).
    pub r21: Mat<f64, M>,
    /// `R_22` (motor–motor).
    pub r22: Mat<f64, M>,
}

impl<const M: usize> RMatrix<M> {
    /// The linear part of the springs, `[[K N², −K N], [−K N, K]]` with `K` the motor-side
    /// stiffness at zero deflection: FF8's natural `R` (and the `R` of the paper's Section 6.1
    /// note, `K_e = K`).
    pub fn spring_linear_part(model: &ArmModel<f64, M>) -> Self {
        let k: [f64; M] = core::array::from_fn(|i| model.springs()[i].stiffness_at_zero_nm_per_rad());
        let n = model.gear_ratio();
        Self {
            r11: linalg::diag(&core::array::from_fn(|i| k[i] * n[i] * n[i])),
            r12: linalg::diag(&core::array::from_fn(|i| -k[i] * n[i])),
            r21: linalg::diag(&core::array::from_fn(|i| -k[i] * n[i])),
            r22: linalg::diag(&k),
        }
    }

    fn check(&self) -> Result<(), ConfigError> {
        let blocks = [&self.r11, &self.r12, &self.r21, &self.r22];
        if blocks.iter().any(|b| b.iter().flatten().any(|x| !x.is_finite())) {
            return Err(ConfigError::NonFinite { field: Field::RMatrix, joint: 0 });
        }
        let scale = blocks.iter().flat_map(|b| b.iter().flatten()).fold(0.0f64, |m, x| m.max(libm::fabs(*x)));
        let tol = 1e-9 * scale;
        let asym = |a: f64, b: f64| libm::fabs(a - b) > tol;
        for i in 0..M {
            for j in 0..M {
                if asym(self.r11[i][j], self.r11[j][i]) {
                    return Err(ConfigError::RNotSymmetric { row: i as u8, col: j as u8 });
                }
                if asym(self.r22[i][j], self.r22[j][i]) {
                    return Err(ConfigError::RNotSymmetric { row: (M + i) as u8, col: (M + j) as u8 });
                }
                if asym(self.r12[i][j], self.r21[j][i]) {
                    return Err(ConfigError::RNotSymmetric { row: i as u8, col: (M + j) as u8 });
                }
            }
        }
        Ok(())
    }
}

/// Which feedforward the controller runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FeedforwardSpec<const M: usize> {
    /// Rigid-joint reference `θ_md = N θ_ld`, `θ̇_md = N θ̇_ld`, `u_ff = 0` (a baseline).
    RigidNone,
    /// FF7 (5.29)–(5.31): from the desired link state only; no link sensors needed.
    Ff7,
    /// FF8 (5.36)–(5.39): uses measured `θ_l, θ_m` (and their rates for `θ̇_md`). `r: None`
    /// selects [`RMatrix::spring_linear_part`].
    Ff8 {
        /// User `R` (symmetric, `R_12` invertible), or `None` for the springs' linear part.
        r: Option<RMatrix<M>>,
    },
}

/// Validated FF8 data: every inverse and product of (5.38)–(5.39), computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ff8<S, const M: usize> {
    /// `R_12⁻¹`.
    r12_inv: BlockMatrix<S, M>,
    /// `R_12⁻¹ R_11`.
    r12_inv_r11: BlockMatrix<S, M>,
    /// `R_22 R_12⁻¹`.
    r22_r12_inv: BlockMatrix<S, M>,
    /// `R_21 − R_22 R_12⁻¹ R_11`.
    schur: BlockMatrix<S, M>,
    /// `R − R_spring` blocks: `r̄` is evaluated as the spring's nonlinear remainder minus these,
    /// so the large linear spring terms never cancel in floating point.
    delta_r: [BlockMatrix<S, M>; 4],
    /// `R` is exactly the springs' linear part: (5.38)–(5.39) reduce to per-joint scalars
    /// (`R_12⁻¹ = −(K N)⁻¹` — the model's [`ArmModel::inv_stiffness_gear`] —,
    /// `R_22 R_12⁻¹ = −N⁻¹`, `R_21 − R_22 R_12⁻¹ R_11 = 0`).
    spring_r: bool,
}

/// Validated feedforward.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Feedforward<S, const M: usize> {
    /// See [`FeedforwardSpec::RigidNone`].
    RigidNone,
    /// See [`FeedforwardSpec::Ff7`].
    Ff7,
    /// See [`FeedforwardSpec::Ff8`].
    Ff8(Ff8<S, M>),
}

/// What the feedforward hands to the feedback each tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeedforwardOutput<S, const M: usize> {
    /// `θ_md`, rad (motor side).
    pub motor_angle_desired_rad: [S; M],
    /// `θ̇_md`, rad/s (motor side).
    pub motor_velocity_desired_rad_per_s: [S; M],
    /// `u_ff`, N·m (motor side).
    pub torque_nm: [S; M],
    /// Bit `i` set when joint `i`'s FF7 spring inverse missed its residual tolerance.
    pub inexact_mask: u8,
}

/// Build the FF8 data for `r` (validated model in f64).
pub(crate) fn build_ff8<S: Real, const M: usize>(
    model: &ArmModel<f64, M>,
    r: &RMatrix<M>,
) -> Result<Ff8<S, M>, ConfigError> {
    r.check()?;
    let r12_inv = linalg::inverse(&r.r12).ok_or(ConfigError::R12Singular { condition_estimate: f64::INFINITY })?;
    let condition_estimate = linalg::norm_inf(&r.r12) * linalg::norm_inf(&r12_inv);
    if condition_estimate.is_nan() || condition_estimate > 1e12 {
        return Err(ConfigError::R12Singular { condition_estimate });
    }
    let spring = RMatrix::spring_linear_part(model);
    let r12_inv_r11 = linalg::mat_mul(&r12_inv, &r.r11);
    let r22_r12_inv = linalg::mat_mul(&r.r22, &r12_inv);
    let schur = linalg::mat_sub(&r.r21, &linalg::mat_mul(&r22_r12_inv, &r.r11));
    let d = |a: &Mat<f64, M>, b: &Mat<f64, M>| BlockMatrix::from_f64::<S>(&linalg::mat_sub(a, b));
    let spring_r = [(&r.r11, &spring.r11), (&r.r12, &spring.r12), (&r.r21, &spring.r21), (&r.r22, &spring.r22)]
        .iter()
        .all(|(a, b)| a == b);
    let delta = [
        linalg::mat_sub(&r.r11, &spring.r11),
        linalg::mat_sub(&r.r12, &spring.r12),
        linalg::mat_sub(&r.r21, &spring.r21),
        linalg::mat_sub(&r.r22, &spring.r22),
    ];
    for m in [&r12_inv, &r12_inv_r11, &r22_r12_inv, &schur].into_iter().chain(delta.iter()) {
        m.iter().flatten().try_for_each(|&x| fits::<S>(x, Field::RMatrix, 0))?;
    }
    Ok(Ff8 {
        spring_r,
        r12_inv: BlockMatrix::from_f64(&r12_inv),
        r12_inv_r11: BlockMatrix::from_f64(&r12_inv_r11),
        r22_r12_inv: BlockMatrix::from_f64(&r22_r12_inv),
        schur: BlockMatrix::from_f64(&schur),
        delta_r: [d(&r.r11, &spring.r11), d(&r.r12, &spring.r12), d(&r.r21, &spring.r21), d(&r.r22, &spring.r22)],
    })
}

#[inline(always)]
fn sub_assign<S: Real, const M: usize>(acc: &mut [S; M], x: &[S; M]) {
    for (a, b) in acc.iter_mut().zip(x.iter()) {
        *a -= *b;
    }
}

/// Rigid baseline: `θ_md = N θ_ld`, `θ̇_md = N θ̇_ld`, `u_ff = 0`.
#[inline]
pub fn rigid<S: Real, const M: usize>(
    model: &ArmModel<S, M>,
    link_angle_desired_rad: &[S; M],
    link_velocity_desired_rad_per_s: &[S; M],
) -> FeedforwardOutput<S, M> {
    let n = model.gear_ratio();
    FeedforwardOutput {
        motor_angle_desired_rad: core::array::from_fn(|i| n[i] * link_angle_desired_rad[i]),
        motor_velocity_desired_rad_per_s: core::array::from_fn(|i| n[i] * link_velocity_desired_rad_per_s[i]),
        torque_nm: [S::ZERO; M],
        inexact_mask: 0,
    }
}

/// FF7 (5.29)–(5.31) for springs acting joint by joint (5.32), `g_m = 0`:
/// solve `g_l(θ_ld) + N k_1(N θ_ld − θ_md) = 0` (5.33) per joint, i.e.
/// `θ_md = N θ_ld − k_1⁻¹(−N⁻¹ g_l(θ_ld))` (5.35); then `u_ff = r_2 = −k_1(δ_d)` (5.34), and from
/// (5.31), with `∇_{θ_md} r_1 = −N k_1'` and `∇_{θ_ld} r_1 = ∇g_l + N k_1' N`,
/// `θ̇_md = N θ̇_ld + (N k_1'(δ_d))⁻¹ ∇g_l(θ_ld) θ̇_ld`.
///
/// `deflection_guess_rad` warm-starts the nonlinear spring inverse and is updated.
#[inline]
pub fn ff7<S: Real, const M: usize>(
    model: &ArmModel<S, M>,
    link_angle_desired_rad: &[S; M],
    link_velocity_desired_rad_per_s: &[S; M],
    deflection_guess_rad: &mut [S; M],
) -> FeedforwardOutput<S, M> {
    let (g, g_rate) = model.gravity().torques_and_rate(link_angle_desired_rad, link_velocity_desired_rad_per_s);
    let n = model.gear_ratio();
    let mut out = FeedforwardOutput {
        motor_angle_desired_rad: [S::ZERO; M],
        motor_velocity_desired_rad_per_s: [S::ZERO; M],
        torque_nm: [S::ZERO; M],
        inexact_mask: 0,
    };
    for i in 0..M {
        let spring = &model.springs()[i];
        let required_spring_torque = -g[i] * model.inv_gear_ratio()[i];
        let inv = spring.inverse(required_spring_torque, deflection_guess_rad[i]);
        let d = inv.deflection_rad;
        deflection_guess_rad[i] = d;
        if !inv.converged {
            out.inexact_mask |= 1 << i;
        }
        out.motor_angle_desired_rad[i] = n[i] * link_angle_desired_rad[i] - d;
        out.torque_nm[i] = -spring.torque_nm(d);
        let divisor = n[i] * spring.stiffness_nm_per_rad(d);
        let deflection_rate = match spring {
            SpringLaw::Linear { .. } => g_rate[i].div_by_constant(divisor, model.inv_stiffness_gear()[i]),
            _ => g_rate[i] / divisor,
        };
        out.motor_velocity_desired_rad_per_s[i] = n[i] * link_velocity_desired_rad_per_s[i] + deflection_rate;
    }
    out
}

/// FF8 (5.36)–(5.39) on measured `θ = [θ_l; θ_m]`:
/// `θ_md = −R_12⁻¹ [r̄_1(θ) + R_11 θ_ld]` (5.38),
/// `u_ff = r̄_2(θ) − R_22 R_12⁻¹ r̄_1(θ) + (R_21 − R_22 R_12⁻¹ R_11) θ_ld` (5.39),
/// `θ̇_md = −R_12⁻¹ [∇r̄_1(θ) θ̇ + R_11 θ̇_ld]`, with `r̄ = r − Rθ` (3.9).
///
/// `r̄` is evaluated as `[g_l + N k̃; −k̃] − (R − R_spring) θ`, `k̃ = k_1(δ) − K δ` the spring's
/// nonlinear remainder, which is the same function without the cancellation of large terms.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn ff8<S: Real, const M: usize>(
    model: &ArmModel<S, M>,
    params: &Ff8<S, M>,
    link_angle_rad: &[S; M],
    link_velocity_rad_per_s: &[S; M],
    motor_angle_rad: &[S; M],
    motor_velocity_rad_per_s: &[S; M],
    link_angle_desired_rad: &[S; M],
    link_velocity_desired_rad_per_s: &[S; M],
) -> FeedforwardOutput<S, M> {
    let (g, g_rate) = model.gravity().torques_and_rate(link_angle_rad, link_velocity_rad_per_s);
    let n = model.gear_ratio();
    let mut rbar1 = [S::ZERO; M];
    let mut rbar1_rate = [S::ZERO; M];
    let mut rbar2 = [S::ZERO; M];
    for i in 0..M {
        let spring = &model.springs()[i];
        let d = n[i] * link_angle_rad[i] - motor_angle_rad[i];
        let d_rate = n[i] * link_velocity_rad_per_s[i] - motor_velocity_rad_per_s[i];
        let (remainder, remainder_slope) = spring.nonlinear_remainder(d);
        let remainder_rate = remainder_slope * d_rate;
        rbar1[i] = g[i] + n[i] * remainder;
        rbar1_rate[i] = g_rate[i] + n[i] * remainder_rate;
        rbar2[i] = -remainder;
    }
    if params.spring_r {
        let inv_kn = model.inv_stiffness_gear();
        // R = R_spring: θ_md = N θ_ld + r̄_1/(K N), θ̇_md = N θ̇_ld + (d/dt r̄_1)/(K N),
        // u_ff = r̄_2 + r̄_1/N.
        return FeedforwardOutput {
            motor_angle_desired_rad: core::array::from_fn(|i| n[i] * link_angle_desired_rad[i] + rbar1[i] * inv_kn[i]),
            motor_velocity_desired_rad_per_s: core::array::from_fn(|i| {
                n[i] * link_velocity_desired_rad_per_s[i] + rbar1_rate[i] * inv_kn[i]
            }),
            torque_nm: core::array::from_fn(|i| rbar2[i] + rbar1[i] * model.inv_gear_ratio()[i]),
            inexact_mask: 0,
        };
    }
    let [d11, d12, d21, d22] = &params.delta_r;
    if !matches!((d11, d12, d21, d22), (BlockMatrix::Zero, BlockMatrix::Zero, BlockMatrix::Zero, BlockMatrix::Zero)) {
        sub_assign(&mut rbar1, &d11.mul_vec(link_angle_rad));
        sub_assign(&mut rbar1, &d12.mul_vec(motor_angle_rad));
        sub_assign(&mut rbar1_rate, &d11.mul_vec(link_velocity_rad_per_s));
        sub_assign(&mut rbar1_rate, &d12.mul_vec(motor_velocity_rad_per_s));
        sub_assign(&mut rbar2, &d21.mul_vec(link_angle_rad));
        sub_assign(&mut rbar2, &d22.mul_vec(motor_angle_rad));
    }
    let a = params.r12_inv.mul_vec(&rbar1);
    let b = params.r12_inv_r11.mul_vec(link_angle_desired_rad);
    let a_rate = params.r12_inv.mul_vec(&rbar1_rate);
    let b_rate = params.r12_inv_r11.mul_vec(link_velocity_desired_rad_per_s);
    let c = params.r22_r12_inv.mul_vec(&rbar1);
    let e = params.schur.mul_vec(link_angle_desired_rad);
    FeedforwardOutput {
        motor_angle_desired_rad: core::array::from_fn(|i| -(a[i] + b[i])),
        motor_velocity_desired_rad_per_s: core::array::from_fn(|i| -(a_rate[i] + b_rate[i])),
        torque_nm: core::array::from_fn(|i| rbar2[i] - c[i] + e[i]),
        inexact_mask: 0,
    }
}
