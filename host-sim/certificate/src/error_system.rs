//! The error system of Section 8 for a concrete arm and controller, in motor-side coordinates.
//!
//! With `θ_d = [θ_ld; θ_md]` the desired state the controller tracks (its `θ_md` from FF7, FF8 or
//! the rigid baseline), `P = R + B K_p Bᵀ` and `D_v = D_0 + B K_v Bᵀ`, the plant (3.1) with
//! `u = w − K_p Bᵀ Δθ − K_v Bᵀ Δθ̇` is exactly
//!
//! `M(θ) Δθ̈ + C_C(θ, θ̇) Δθ̇ + D_v Δθ̇ + P Δθ = e`,
//! `e = B w − M(θ) θ̈_d − C_C(θ, θ̇) θ̇_d − D_0 θ̇_d − D_1(θ̇) − r̄(θ) − R θ_d`,
//!
//! the error equation (6.9) of the canonical FF4 with the variation `e` of Section 8.3.1
//! (`e = 0` for FF4). For FF7 (`B u_ff = r(θ_d)`) this is the paper's
//! `e = −M θ̈_d − C_C θ̇_d − D_0 θ̇_d + r̄(θ_d) − r̄(θ)`, plus the Coulomb friction `−D_1(θ̇)` the
//! paper leaves out; for FF8 the `r̄` terms cancel. [`ErrorSystem::perturbation`] evaluates `e`
//! from the torque actually applied, so sampling, quantization and `f32` rounding are in it.

use fw_core::{
    Config, Controller, Dual, FeedforwardSpec, Limits, Measurement, Output, RMatrix, Reference, VelocityFeedbackSpec,
};
use nalgebra::{DMatrix, DVector};
use plant::plant::Plant;
use plant::trajectory::{RateBounds, Sample, Trajectory};

/// Which feedforward the controller runs, as the certificate needs to know it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FeedforwardKind {
    /// `θ_md = N θ_ld`, `u_ff = 0`.
    Rigid,
    /// (5.29)–(5.31).
    Ff7,
    /// (5.36)–(5.39).
    Ff8,
}

impl FeedforwardKind {
    /// Of a controller configuration.
    pub fn of<const M: usize>(spec: &FeedforwardSpec<M>) -> Self {
        match spec {
            FeedforwardSpec::RigidNone => Self::Rigid,
            FeedforwardSpec::Ff7 => Self::Ff7,
            FeedforwardSpec::Ff8 { .. } => Self::Ff8,
        }
    }

    /// Report label.
    pub fn label(self) -> &'static str {
        match self {
            Self::Rigid => "rigid",
            Self::Ff7 => "FF7",
            Self::Ff8 => "FF8",
        }
    }
}

/// Why a configuration has no Section 8 certificate at all.
#[derive(Clone, Debug, PartialEq)]
pub enum NotApplicable {
    /// Proposition 8.1 is proven for a static `C_v = K_v` only.
    DynamicVelocityFeedback {
        /// Joint with a filter.
        joint: usize,
    },
    /// The controller configuration does not validate.
    Config(fw_core::ConfigError),
    /// The controller's model (its `Config::model`, or the link damping it was validated against)
    /// differs from the plant's. The error equation, and FF7's `w̄`, assume they are equal: a
    /// model error would be a disturbance no bound contains, so the certificate refuses.
    ModelMismatch {
        /// The differing field of `ArmModelSpec` (or `Config`).
        field: &'static str,
        /// Its joint (`None` for arm-wide data such as the gravity vector).
        joint: Option<usize>,
    },
    /// The trace's tick spacing is not the controller's sample period.
    SamplePeriodMismatch {
        /// `Config::sample_period_s`, s.
        config_s: f64,
        /// Mean spacing of the trace's ticks, s.
        trace_s: f64,
    },
}

impl std::fmt::Display for NotApplicable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::DynamicVelocityFeedback { joint } => write!(
                f,
                "joint {joint} uses a lead/lag C_v: Proposition 8.1 (and so the certificate) covers static K_v only"
            ),
            Self::Config(e) => write!(f, "controller configuration: {e}"),
            Self::ModelMismatch { field, joint } => {
                let at = joint.map_or(String::new(), |j| format!(" of joint {j}"));
                write!(
                    f,
                    "the controller's model differs from the plant's ({field}{at}): the certificate assumes exact \
                     parameters and has no model-error term, so it refuses"
                )
            }
            Self::SamplePeriodMismatch { config_s, trace_s } => write!(
                f,
                "the trace's ticks are {trace_s:.6e} s apart but the controller's sample period is {config_s:.6e} s"
            ),
        }
    }
}

/// `θ_d`, `θ̇_d`, `θ̈_d` (length `n = 2m`, motor side).
#[derive(Clone, Debug, PartialEq)]
pub struct Desired {
    /// rad
    pub angle: DVector<f64>,
    /// rad/s
    pub velocity: DVector<f64>,
    /// rad/s²
    pub acceleration: DVector<f64>,
}

/// The arm, the controller's constant matrices and its desired-state map.
#[derive(Debug)]
pub struct ErrorSystem<'a, const M: usize> {
    plant: &'a Plant<M>,
    /// Feedforward in use.
    pub kind: FeedforwardKind,
    /// `R` of the split (3.9) (the controller's; the springs' linear part unless FF8 names one).
    pub r: DMatrix<f64>,
    /// `B = [0; I]`.
    pub b: DMatrix<f64>,
    /// `D_0 = diag(b_l, b_m)`.
    pub d0: DMatrix<f64>,
    /// `R + B K_p Bᵀ`.
    pub p: DMatrix<f64>,
    /// `D_0 + B K_v Bᵀ`.
    pub dv: DMatrix<f64>,
    /// `K_p`, N·m/rad.
    pub kp: [f64; M],
    /// `K_v`, N·m·s/rad.
    pub kv: [f64; M],
    /// Coulomb friction levels `F_c` (link rows, motor rows), N·m: `‖D_1(θ̇)‖ ≤ ‖F_c‖`.
    pub coulomb_nm: DVector<f64>,
    /// The drives' torque limits `Limits::torque_limit_nm`, N·m (motor side).
    pub torque_limit_nm: [f64; M],
    /// The controller's sample period `Config::sample_period_s`, s (what the certificate states
    /// as its sampling; [`crate::certify_run`] checks that the trace ran at it).
    pub sample_period_s: f64,
    /// The same controller code in dual numbers: `θ_md` and its time derivative exactly.
    desired: Controller<Dual<f64>, M>,
}

impl<'a, const M: usize> ErrorSystem<'a, M> {
    /// Build from the plant and the controller configuration.
    pub fn new(plant: &'a Plant<M>, config: &Config<M>) -> Result<Self, NotApplicable> {
        let mut kv = [0.0; M];
        for (i, v) in config.velocity_feedback.iter().enumerate() {
            match v {
                VelocityFeedbackSpec::Static { gain_nm_s_per_rad } => kv[i] = *gain_nm_s_per_rad,
                VelocityFeedbackSpec::LeadLag { .. } => {
                    return Err(NotApplicable::DynamicVelocityFeedback { joint: i });
                }
            }
        }
        model_mismatch(plant, config)?;
        let n = 2 * M;
        let r = dense_r(&config.r_matrix(plant.model()));
        let b = DMatrix::from_fn(n, M, |i, j| if i == M + j { 1.0 } else { 0.0 });
        let drives = plant.drives();
        let d0 = DMatrix::from_fn(n, n, |i, j| match (i == j, i < M) {
            (false, _) => 0.0,
            (true, true) => drives[i].link_viscous_nm_s_per_rad,
            (true, false) => drives[i - M].motor_viscous_nm_s_per_rad,
        });
        let kp = config.position_gain_nm_per_rad;
        let gain = |g: &[f64; M]| DMatrix::from_fn(n, n, |i, j| if i == j && i >= M { g[i - M] } else { 0.0 });
        let p = &r + gain(&kp);
        let dv = &d0 + gain(&kv);
        let coulomb_nm =
            DVector::from_fn(n, |i, _| if i < M { drives[i].link_coulomb_nm } else { drives[i - M].motor_coulomb_nm });
        // Wide limits: the dual controller only evaluates the feedforward, it never guards a plant.
        // Finite and modest enough that the signal bounds validation derives from them (e.g.
        // the gravity rate ∇g·θ̇_l) stay representable.
        let wide = [1e9; M];
        let torque_limit_nm = config.limits.torque_limit_nm;
        let config = Config {
            limits: Limits {
                torque_limit_nm: wide,
                link_angle_limit_rad: [fw_core::scalar::SIN_COS_F32_ACCURATE_RANGE_RAD; M],
                link_velocity_limit_rad_per_s: wide,
                motor_angle_limit_rad: wide,
                motor_velocity_limit_rad_per_s: wide,
            },
            ..*config
        };
        let desired = config.validate::<Dual<f64>>().map_err(NotApplicable::Config)?;
        Ok(Self {
            plant,
            kind: FeedforwardKind::of(&config.feedforward),
            r,
            b,
            d0,
            p,
            dv,
            kp,
            kv,
            coulomb_nm,
            torque_limit_nm,
            sample_period_s: config.sample_period_s,
            desired,
        })
    }

    /// The plant.
    pub fn plant(&self) -> &Plant<M> {
        self.plant
    }

    /// The dual controller's output for reference `reference` and plant state `x` with rate
    /// `x_rate`: every field's dual part is its time derivative along the motion.
    pub fn dual_output(&mut self, reference: &Sample<M>, x: &[f64], x_rate: &[f64]) -> Output<Dual<f64>, M> {
        let d = |re: f64, du: f64| Dual::new(re, du);
        let measurement = Measurement {
            link_angle_rad: core::array::from_fn(|i| d(x[i], x_rate[i])),
            motor_angle_rad: core::array::from_fn(|i| d(x[M + i], x_rate[M + i])),
            link_velocity_rad_per_s: core::array::from_fn(|i| d(x[2 * M + i], x_rate[2 * M + i])),
            motor_velocity_rad_per_s: core::array::from_fn(|i| d(x[3 * M + i], x_rate[3 * M + i])),
        };
        let r = Reference {
            link_angle_rad: core::array::from_fn(|i| d(reference.angle_rad[i], reference.velocity_rad_per_s[i])),
            link_velocity_rad_per_s: core::array::from_fn(|i| {
                d(reference.velocity_rad_per_s[i], reference.acceleration_rad_per_s2[i])
            }),
        };
        self.desired.reset();
        self.desired.step(&measurement, &r)
    }

    /// `θ_d, θ̇_d, θ̈_d` at reference sample `reference` and plant state `x` with `ẋ` (FF8 reads
    /// the measured state, so its `θ̈_md` needs the plant's acceleration; FF7 and the rigid
    /// baseline ignore `x`).
    pub fn desired(&mut self, reference: &Sample<M>, x: &[f64], x_rate: &[f64]) -> Desired {
        let out = self.dual_output(reference, x, x_rate);
        let n = 2 * M;
        let pick = |i: usize, link: f64, motor: f64| if i < M { link } else { motor };
        Desired {
            angle: DVector::from_fn(n, |i, _| {
                pick(i, reference.angle_rad[i % M], out.motor_angle_desired_rad[i % M].re)
            }),
            velocity: DVector::from_fn(n, |i, _| {
                pick(i, reference.velocity_rad_per_s[i % M], out.motor_velocity_desired_rad_per_s[i % M].re)
            }),
            acceleration: DVector::from_fn(n, |i, _| {
                pick(i, reference.acceleration_rad_per_s2[i % M], out.motor_velocity_desired_rad_per_s[i % M].du)
            }),
        }
    }

    /// `r̄(θ) = r(θ) − R θ` (3.9), motor side.
    pub fn rbar(&self, x: &[f64]) -> DVector<f64> {
        let f = self.plant.forces(x);
        let q = DVector::from_fn(2 * M, |i, _| x[i]);
        DVector::from_fn(2 * M, |i, _| f.gravity[i] + f.spring[i]) - &self.r * q
    }

    /// The variation `e` (module docs) at state `x` for the applied torque `u_nm`.
    pub fn perturbation(&self, x: &[f64], u_nm: &[f64; M], desired: &Desired) -> DVector<f64> {
        let n = 2 * M;
        let coriolis = self.plant.dynamics().coriolis_christoffel(&x[..n], &x[n..2 * n]);
        self.perturbation_with_coriolis(x, u_nm, desired, &DMatrix::from_fn(n, n, |r, c| coriolis[r][c]))
    }

    /// [`Self::perturbation`] given `C(θ, θ̇)` at `x` (Christoffel form) already computed.
    pub fn perturbation_with_coriolis(
        &self,
        x: &[f64],
        u_nm: &[f64; M],
        desired: &Desired,
        coriolis: &DMatrix<f64>,
    ) -> DVector<f64> {
        let n = 2 * M;
        let f = self.plant.forces(x);
        let q = DVector::from_fn(n, |i, _| x[i]);
        let qd = DVector::from_fn(n, |i, _| x[n + i]);
        let dq = &q - &desired.angle;
        let dqd = &qd - &desired.velocity;
        let w = DVector::from_fn(M, |i, _| u_nm[i] + self.kp[i] * dq[M + i] + self.kv[i] * dqd[M + i]);
        let mass = DMatrix::from_fn(n, n, |r, c| f.mass_matrix[r][c]);
        let viscous = &self.d0 * &qd;
        let coulomb = DVector::from_fn(n, |i, _| f.friction[i] - viscous[i]);
        let rbar = DVector::from_fn(n, |i, _| f.gravity[i] + f.spring[i]) - &self.r * &q;
        &self.b * w
            - mass * &desired.acceleration
            - coriolis * &desired.velocity
            - &self.d0 * &desired.velocity
            - coulomb
            - rbar
            - &self.r * &desired.angle
    }
}

/// `Err` naming the first field where the controller's model differs from the plant's: gear
/// ratios, spring laws, the gravity table (link masses, centres of mass, rotor masses, joint
/// origins and axes, the gravity vector) and the link damping the configuration states. Exact
/// comparison of the validated models: both are built from one `ArmModelSpec` in every shipped
/// scenario, so any difference is a real model error.
pub fn model_mismatch<const M: usize>(plant: &Plant<M>, config: &Config<M>) -> Result<(), NotApplicable> {
    let mine = config.model.validate().map_err(NotApplicable::Config)?;
    let theirs = plant.model();
    let mismatch = |field, joint| Err(NotApplicable::ModelMismatch { field, joint });
    for i in 0..M {
        if mine.gear_ratio()[i] != theirs.gear_ratio()[i] {
            return mismatch("gear_ratio", Some(i));
        }
        if mine.springs()[i] != theirs.springs()[i] {
            return mismatch("springs", Some(i));
        }
        let (a, b) = (&mine.gravity().joints()[i], &theirs.gravity().joints()[i]);
        let fields = [
            ("link_mass_kg", a.link_mass_kg != b.link_mass_kg),
            ("link_com_m", a.link_com_m != b.link_com_m),
            ("rotor_mass_kg", a.rotor_mass_kg != b.rotor_mass_kg),
            ("origin_xyz_m", a.origin_m != b.origin_m),
            ("origin_rpy_rad/axis", a.fixed_rotation != b.fixed_rotation),
        ];
        if let Some((field, _)) = fields.iter().find(|(_, differs)| *differs) {
            return mismatch(field, Some(i));
        }
        if let Some(d) = config.plant_link_damping_nm_s_per_rad
            && d[i] != plant.drives()[i].link_viscous_nm_s_per_rad
        {
            return mismatch("plant_link_damping_nm_s_per_rad", Some(i));
        }
    }
    if mine.gravity() != theirs.gravity() {
        return mismatch("gravity_m_per_s2", None);
    }
    if mine != *theirs {
        return mismatch("model", None);
    }
    Ok(())
}

/// The Christoffel slices `C^(i)` with `C(q, w) = Σ_i w_i C^(i)`:
/// `C^(i)_kj = ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)` (Section 3.1), from `∂M/∂q_i`.
pub fn christoffel_slices(mass_derivatives: &[DMatrix<f64>]) -> Vec<DMatrix<f64>> {
    let n = mass_derivatives.len();
    (0..n)
        .map(|i| {
            DMatrix::from_fn(n, n, |k, j| {
                0.5 * (mass_derivatives[i][(k, j)] + mass_derivatives[j][(k, i)] - mass_derivatives[k][(i, j)])
            })
        })
        .collect()
}

/// `∂M/∂q_i` as matrices.
pub fn mass_derivatives<const M: usize>(plant: &Plant<M>, q: &[f64]) -> Vec<DMatrix<f64>> {
    let n = 2 * M;
    plant.dynamics().mass_matrix_derivatives(q).into_iter().map(|d| DMatrix::from_fn(n, n, |r, c| d[r][c])).collect()
}

/// An `R` of the split (3.9) as one `2m × 2m` matrix `[[R_11, R_12], [R_21, R_22]]`.
pub fn dense_r<const M: usize>(r: &RMatrix<M>) -> DMatrix<f64> {
    DMatrix::from_fn(2 * M, 2 * M, |i, j| match (i < M, j < M) {
        (true, true) => r.r11[i][j],
        (true, false) => r.r12[i][j - M],
        (false, true) => r.r21[i - M][j],
        (false, false) => r.r22[i - M][j - M],
    })
}

/// Desired-state samples every `step_s`, and what bounds them between the samples.
///
/// With `reference_rates` (FF7 and the rigid baseline: the desired state is a function of the
/// reference alone), the suprema over time that the certificates need are **proven**: a sample
/// set every `step_s` covers every `t` of `[t_0, t_K + step_s]` within `step_s`, and each bounded
/// quantity gets the Lipschitz margin `step_s · sup|d/dt|`, its rate bounded from these proven
/// bounds on the link reference's derivatives (see `sdp::time_bounds`). Without them (FF8, whose
/// `θ_md` reads the measured state) the samples are the run's ticks: an a-posteriori bound.
#[derive(Clone, Debug, PartialEq)]
pub struct DesiredSamples {
    /// `θ_d, θ̇_d, θ̈_d` at `t_0 + k·step_s`.
    pub samples: Vec<Desired>,
    /// Spacing, s.
    pub step_s: f64,
    /// Proven `[sup|θ̇_ld,i|, sup|θ̈_ld,i|, sup|θ⃛_ld,i|]` per link joint `i` over all time.
    pub reference_rates: Option<Vec<[f64; 3]>>,
}

impl DesiredSamples {
    /// Samples whose in-between is not bounded (the run's own ticks: a posteriori).
    pub fn sampled(samples: Vec<Desired>, step_s: f64) -> Self {
        Self { samples, step_s, reference_rates: None }
    }

    /// Samples of a reference with proven derivative bounds `rates` (`[k-1][i] ≥ sup|θ_i⁽ᵏ⁾|`).
    pub fn with_rates<const M: usize>(samples: Vec<Desired>, step_s: f64, rates: &RateBounds<M>) -> Self {
        let per_joint = (0..M).map(|i| [rates[0][i], rates[1][i], rates[2][i]]).collect();
        Self { samples, step_s, reference_rates: Some(per_joint) }
    }

    /// Whether the suprema between samples are proven (a priori).
    pub fn proven(&self) -> bool {
        self.reference_rates.is_some()
    }
}

impl std::ops::Deref for DesiredSamples {
    type Target = [Desired];
    fn deref(&self) -> &[Desired] {
        &self.samples
    }
}

/// Desired-state samples along a trajectory every `step_s`, from `t = 0` to the trajectory's end
/// (it is held afterwards), with the trajectory's proven derivative bounds (FF7 and the rigid
/// baseline: a priori; FF8's would be those of a motionless plant, so it gets none).
pub fn desired_along<const M: usize>(
    system: &mut ErrorSystem<'_, M>,
    trajectory: &Trajectory<M>,
    step_s: f64,
) -> DesiredSamples {
    let steps = (trajectory.duration_s() / step_s).ceil() as usize;
    let x = vec![0.0; 4 * M];
    let samples = (0..=steps).map(|k| system.desired(&trajectory.sample(k as f64 * step_s), &x, &x)).collect();
    if system.kind == FeedforwardKind::Ff8 {
        DesiredSamples::sampled(samples, step_s)
    } else {
        DesiredSamples::with_rates(samples, step_s, &trajectory.rate_bounds())
    }
}

/// `M(q)` as a matrix.
pub fn mass_matrix<const M: usize>(plant: &Plant<M>, q: &[f64]) -> DMatrix<f64> {
    let m = plant.dynamics().mass_matrix(q);
    DMatrix::from_fn(2 * M, 2 * M, |r, c| m[r][c])
}
