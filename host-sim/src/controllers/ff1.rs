//! FF1 (5.1)–(5.2), the exact inverse of the flexible-joint model, for arms without gyroscopic
//! coupling (`M_12 = 0`, Section 3.2.4: De Luca's case): the sweep's reference for what a
//! perfect model-based feedforward achieves, beside the simplified FF7/FF8 that fw-core ships.
//!
//! With `M_12 = 0`, the first `m` rows of (5.1) are the rigid inverse dynamics plus the spring:
//! `τ_d(t) = M_11(θ_ld) θ̈_ld + C_11 θ̇_ld + D_ℓ θ̇_ld + g(θ_ld)` and `N k_1(δ_d) = −τ_d`, so
//! `θ_md = N θ_ld − δ_d` (Example 5.1 with a strictly upper triangular `M_12` that is zero). The
//! motor rows (5.2) give `u_ff = J θ̈_md + D_m(θ̇_md) − k_1(δ_d)`. `θ̇_md` and `θ̈_md` need `τ̇_d`
//! and `τ̈_d`, i.e. the reference up to its fourth derivative: they come from one pass of the
//! plant's own recursive Newton–Euler and fw-core's gravity model in hyper-dual time jets, and
//! `δ̇_d`, `δ̈_d` from the spring law's slope and curvature (so a smooth nonlinear spring is
//! exact too).
//!
//! This is host-side: it needs the full rigid-body model and the trajectory's jerk and snap. The
//! feedback around it is fw-core's own ([`Controller::step_with_feedforward`], the drive side of
//! the deployment split), so FF1, FF7 and FF8 differ only in the feedforward.

use fw_core::feedforward::FeedforwardOutput;
use fw_core::scalar::Lift;
use fw_core::{
    Config, ConfigError, Controller, Dual, FeedforwardSpec, GravityModel, InputAge, Measurement, Output, Real,
    Reference, SpringLaw,
};
use plant::closed_loop::Stepper;
use plant::plant::{Plant, coulomb_friction_nm};
use plant::trajectory::Trajectory;
use std::convert::Infallible;

/// A second-order time jet: `re.re = f`, `re.du = du.re = ḟ`, `du.du = f̈`.
type Jet = Dual<Dual<f64>>;

fn jet(value: f64, rate: f64, second: f64) -> Jet {
    Dual::new(Dual::new(value, rate), Dual::new(rate, second))
}

/// Why FF1 cannot be built for an arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ExactInverseError {
    /// The rotors are coupled to the links (`M_12 ≠ 0`, or `M_22` not constant): the rotors sit on
    /// moving links. FF1 then needs the iterative solution of Example 5.1 (reference derivatives
    /// of order `2(i+1)`), which is not implemented.
    GyroscopicCoupling {
        /// Largest `|M_12|` entry or `M_22` variation seen, relative to the largest `|M|` entry.
        relative_size: f64,
    },
    /// Link-side Coulomb friction: its time derivative (needed for `θ̈_md`) is a Dirac at each
    /// velocity reversal, so no exact inverse exists.
    LinkCoulombFriction {
        /// Joint index.
        joint: usize,
    },
    /// The feedback configuration is invalid (fw-core's validation).
    Controller(ConfigError),
}

impl std::fmt::Display for ExactInverseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::GyroscopicCoupling { relative_size } => write!(
                f,
                "FF1 needs M_12 = 0 (rotors not carried by moving links); this arm's rotor coupling is {relative_size:.1e} of its largest inertia"
            ),
            Self::LinkCoulombFriction { joint } => {
                write!(f, "FF1 needs no link-side Coulomb friction (joint {joint} has some): its rate is a Dirac")
            }
            Self::Controller(e) => write!(f, "feedback configuration: {e}"),
        }
    }
}

impl std::error::Error for ExactInverseError {}

/// Relative size below which `M_12` counts as zero (it is structurally zero, so rounding only).
const DECOUPLED_TOLERANCE: f64 = 1e-12;

/// Check `M_12 = 0` and `M_22` constant at a spread of configurations.
fn check_decoupled<const M: usize>(plant: &Plant<M>) -> Result<[f64; M], ExactInverseError> {
    let dynamics = plant.dynamics();
    let at = |k: usize| -> Vec<f64> {
        // Deterministic spread over (−π, π) in every coordinate, link and motor.
        (0..2 * M).map(|i| ((k * 7 + i * 13 + 3) % 29) as f64 / 29.0 * 6.2 - 3.1).collect()
    };
    let m0 = dynamics.mass_matrix(&at(0));
    let rotor_inertia: [f64; M] = core::array::from_fn(|i| m0[M + i][M + i]);
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for k in 0..16 {
        let m = dynamics.mass_matrix(&at(k));
        for (r, row) in m.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                scale = scale.max(v.abs());
                if (r < M) != (c < M) {
                    worst = worst.max(v.abs());
                } else if r >= M {
                    worst = worst.max((v - m0[r][c]).abs());
                }
            }
        }
    }
    let relative_size = worst / scale.max(f64::MIN_POSITIVE);
    if relative_size > DECOUPLED_TOLERANCE {
        return Err(ExactInverseError::GyroscopicCoupling { relative_size });
    }
    Ok(rotor_inertia)
}

/// FF1 around fw-core's feedback: a [`Stepper`] for the closed loop.
#[derive(Debug)]
pub struct ExactInverse<'a, S, const M: usize> {
    plant: &'a Plant<M>,
    trajectory: Trajectory<M>,
    gravity: GravityModel<Jet, M>,
    /// Spring laws in dual numbers, for the slope's derivative `k_1''`.
    springs_dual: [SpringLaw<Dual<f64>>; M],
    rotor_axial_inertia_kg_m2: [f64; M],
    controller: Controller<S, M>,
    sample_period_s: f64,
    tick: u64,
    deflection_guess_rad: [f64; M],
}

impl<'a, S: Real, const M: usize> ExactInverse<'a, S, M> {
    /// FF1 for `plant` along `trajectory`, with the feedback gains, limits and sample period of
    /// `config` (its feedforward choice is ignored).
    pub fn new(plant: &'a Plant<M>, config: &Config<M>, trajectory: &Trajectory<M>) -> Result<Self, ExactInverseError> {
        let rotor_axial_inertia_kg_m2 = check_decoupled(plant)?;
        if let Some(joint) = plant.drives().iter().position(|d| d.link_coulomb_nm != 0.0) {
            return Err(ExactInverseError::LinkCoulombFriction { joint });
        }
        let controller = Config { feedforward: FeedforwardSpec::RigidNone, ..*config }
            .validate::<S>()
            .map_err(ExactInverseError::Controller)?;
        Ok(Self {
            plant,
            trajectory: trajectory.clone(),
            gravity: plant.model().gravity().cast(),
            springs_dual: core::array::from_fn(|i| plant.model().springs()[i].cast()),
            rotor_axial_inertia_kg_m2,
            controller,
            sample_period_s: config.sample_period_s,
            tick: 0,
            deflection_guess_rad: [0.0; M],
        })
    }

    /// FF1's `(θ_md, θ̇_md, u_ff)` and `θ̈_md` at `t_s`, in f64.
    pub fn feedforward_at(&mut self, t_s: f64) -> (FeedforwardOutput<f64, M>, [f64; M]) {
        let d = self.trajectory.derivatives(t_s);
        let angle: [Jet; M] = core::array::from_fn(|i| jet(d[0][i], d[1][i], d[2][i]));
        let velocity: [Jet; M] = core::array::from_fn(|i| jet(d[1][i], d[2][i], d[3][i]));
        let acceleration: [Jet; M] = core::array::from_fn(|i| jet(d[2][i], d[3][i], d[4][i]));
        // Motor coordinates enter with zero jets: with M_12 = 0 they do not touch the link rows.
        let pad = |x: &[Jet; M]| -> Vec<Jet> { x.iter().copied().chain((0..M).map(|_| jet(0.0, 0.0, 0.0))).collect() };
        let rigid =
            self.plant.dynamics().inverse_dynamics_generic(&pad(&angle), &pad(&velocity), &pad(&acceleration), false);
        let gravity = self.gravity.torques(&angle);
        let model = self.plant.model();
        let n = model.gear_ratio();
        let mut out = FeedforwardOutput {
            motor_angle_desired_rad: [0.0; M],
            motor_velocity_desired_rad_per_s: [0.0; M],
            torque_nm: [0.0; M],
            inexact_mask: 0,
        };
        let mut motor_acceleration = [0.0; M];
        for i in 0..M {
            let drive = &self.plant.drives()[i];
            let tau = rigid[i] + gravity[i] + velocity[i].scale(drive.link_viscous_nm_s_per_rad);
            // N k_1(δ) = −τ: the spring torque each joint must carry, motor side, and its rates.
            let target = tau.scale(-1.0 / n[i]);
            let (k, k_rate, k_second) = (target.re.re, target.re.du, target.du.du);
            let inverse = model.springs()[i].inverse(k, self.deflection_guess_rad[i]);
            if !inverse.converged {
                out.inexact_mask |= 1 << i;
            }
            let delta = inverse.deflection_rad;
            self.deflection_guess_rad[i] = delta;
            let slope = self.springs_dual[i].stiffness_nm_per_rad(Dual::new(delta, 1.0));
            let delta_rate = k_rate / slope.re;
            let delta_second = (k_second - slope.du * delta_rate * delta_rate) / slope.re;
            let theta = n[i] * d[0][i] - delta;
            let theta_rate = n[i] * d[1][i] - delta_rate;
            let theta_second = n[i] * d[2][i] - delta_second;
            out.motor_angle_desired_rad[i] = theta;
            out.motor_velocity_desired_rad_per_s[i] = theta_rate;
            out.torque_nm[i] = self.rotor_axial_inertia_kg_m2[i] * theta_second
                + drive.motor_viscous_nm_s_per_rad * theta_rate
                + coulomb_friction_nm(theta_rate, drive.motor_coulomb_nm)
                - k;
            motor_acceleration[i] = theta_second;
        }
        (out, motor_acceleration)
    }
}

impl<S: Real, const M: usize> Stepper<M> for ExactInverse<'_, S, M> {
    type Scalar = S;
    type Error = Infallible;

    /// The closed loop samples tick `k` at `t = k T`; FF1 evaluates its own trajectory there (it
    /// needs derivatives the [`Reference`] does not carry).
    fn step(
        &mut self,
        measurement: &Measurement<S, M>,
        reference: &Reference<S, M>,
    ) -> Result<Output<S, M>, Infallible> {
        self.step_with_age(measurement, reference, &InputAge::FRESH)
    }

    /// The feedforward frame is this tick's (age 0); the measurement's age goes to fw-core's
    /// watchdog.
    fn step_with_age(
        &mut self,
        measurement: &Measurement<S, M>,
        _reference: &Reference<S, M>,
        age: &InputAge,
    ) -> Result<Output<S, M>, Infallible> {
        let t = self.tick as f64 * self.sample_period_s;
        self.tick += 1;
        let (ff, _) = self.feedforward_at(t);
        let cast = |a: &[f64; M]| a.map(S::from_f64);
        let ff = FeedforwardOutput {
            motor_angle_desired_rad: cast(&ff.motor_angle_desired_rad),
            motor_velocity_desired_rad_per_s: cast(&ff.motor_velocity_desired_rad_per_s),
            torque_nm: cast(&ff.torque_nm),
            inexact_mask: ff.inexact_mask,
        };
        Ok(self.controller.step_with_feedforward_and_age(measurement, &ff, age))
    }
}
