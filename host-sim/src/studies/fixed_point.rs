//! The fixed-point controller measured against the `f32` one (`host-sim fixed-point`):
//!
//! - **Same streams.** Measurement/reference streams are replayed through fresh `f32`, fixed-point
//!   and `f64` controllers: random streams inside the scenario's limits, and the streams an `f32`
//!   closed loop with quantized, noisy, delayed sensors produced. Reported: max and RMS of
//!   `|u_fixed − u_f32|`, and of each against `f64` (which of the two is off).
//! - **Closed loop.** The fixed-point controller drives the plant itself; reported: max and RMS
//!   over time of `|e_fixed(t) − e_f32(t)|`, `e = θ_l − θ_ld` per joint, and both runs' max `|e|`.
//!
//! The Section 8 certificate is checked along `Q32` runs like along any other (a scenario with
//! `controller.scalar = "i32f32"` runs and is certified as the `f32` one is); this study measures
//! how far the fixed-point controller's torques and tracking errors are from the `f32` ones.

use crate::controllers::ControllerKind;
use crate::scenario::{Experiment, ScalarName, Scenario, ScenarioError, scenario_path};
use fw_core::{Config, ConfigError, Controller, Measurement, Q16, Q32, Real, Reference};
use plant::closed_loop::{self, RunError, Sensors, TraceRow};
use plant::load::{LoadError, load_named};
use rand::{RngExt, SeedableRng};

/// Why a fixed-point case could not be measured.
#[derive(Debug, thiserror::Error)]
pub enum FixedPointError {
    /// The scenario (file, fields, plant).
    #[error("{0}")]
    Scenario(ScenarioError),
    /// The arm.
    #[error("{0}")]
    Arm(LoadError),
    /// fw-core rejected the configuration.
    #[error("{0}")]
    Controller(ConfigError),
    /// A closed loop failed.
    #[error("{0}")]
    Run(RunError),
    /// Not a fixed-point scalar.
    #[error("scalar {0}: expected i32f32 or i16f16")]
    NotFixedPoint(ScalarName),
    /// An arm outside fw-core's 1 to 7 joints.
    #[error("{scenario}: {joints} joints: 1 to 7 supported")]
    JointCount {
        /// The scenario.
        scenario: String,
        /// Its arm's joints.
        joints: usize,
    },
}

/// Max and RMS of a difference over all ticks and joints.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Difference {
    /// Largest absolute difference.
    pub max: f64,
    /// Root mean square over ticks × joints.
    pub rms: f64,
}

impl Difference {
    fn of(pairs: impl Iterator<Item = (f64, f64)>) -> Self {
        let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0usize);
        for (a, b) in pairs {
            let d = (a - b).abs();
            max = max.max(d);
            sum += d * d;
            n += 1;
        }
        Self { max, rms: if n == 0 { 0.0 } else { (sum / n as f64).sqrt() } }
    }
}

/// Torque differences on one set of streams, N·m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StreamComparison {
    /// Ticks replayed.
    pub ticks: usize,
    /// `|u_fixed − u_f32|`.
    pub fixed_vs_f32: Difference,
    /// `|u_fixed − u_f64|`.
    pub fixed_vs_f64: Difference,
    /// `|u_f32 − u_f64|`.
    pub f32_vs_f64: Difference,
}

/// Both controllers closing the loop on the plant (and an `f64` one as the reference).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ClosedLoopComparison {
    /// `|e_fixed(t) − e_f32(t)|`, rad.
    pub link_error_difference_rad: Difference,
    /// `|e_fixed(t) − e_f64(t)|`, rad.
    pub fixed_vs_f64_rad: Difference,
    /// `|e_f32(t) − e_f64(t)|`, rad.
    pub f32_vs_f64_rad: Difference,
    /// max `|e|` of the `f32` run, rad.
    pub f32_max_link_error_rad: f64,
    /// max `|e|` of the fixed-point run, rad.
    pub fixed_max_link_error_rad: f64,
    /// max `|u_fixed(t) − u_f32(t)|` along the two (diverging) runs, N·m.
    pub torque_difference_nm: Difference,
    /// The fixed-point run's first fault, as `(time s, code, joint)`.
    pub fixed_fault: Option<(f64, u8, u8)>,
}

/// Every figure of one scenario × controller × fixed-point scalar.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Scenario (shipped arm) name.
    pub scenario: String,
    /// Controller.
    pub controller: ControllerKind,
    /// `i32f32` or `i16f16`.
    pub scalar: ScalarName,
    /// Random streams inside the limits.
    pub random: StreamComparison,
    /// The `f32` closed loop's streams.
    pub closed_loop_streams: StreamComparison,
    /// Both controllers driving the plant.
    pub closed_loop: ClosedLoopComparison,
}

type Stream<const M: usize> = Vec<(Measurement<f64, M>, Reference<f64, M>)>;

/// Torques of a fresh controller of scalar `S` on `stream` (inputs converted from `f64`).
fn replay<S: Real, const M: usize>(config: &Config<M>, stream: &Stream<M>) -> Result<Vec<[f64; M]>, FixedPointError> {
    let mut c: Controller<S, M> = config.validate().map_err(FixedPointError::Controller)?;
    let cv = |v: &[f64; M]| v.map(S::from_f64);
    Ok(stream
        .iter()
        .map(|(m, r)| {
            let m = Measurement {
                link_angle_rad: cv(&m.link_angle_rad),
                link_velocity_rad_per_s: cv(&m.link_velocity_rad_per_s),
                motor_angle_rad: cv(&m.motor_angle_rad),
                motor_velocity_rad_per_s: cv(&m.motor_velocity_rad_per_s),
            };
            let r = Reference {
                link_angle_rad: cv(&r.link_angle_rad),
                link_velocity_rad_per_s: cv(&r.link_velocity_rad_per_s),
            };
            c.step(&m, &r).torque_nm.map(S::to_f64)
        })
        .collect())
}

fn flat<const M: usize>(a: &[[f64; M]], b: &[[f64; M]]) -> impl Iterator<Item = (f64, f64)> {
    a.iter().zip(b).flat_map(|(x, y)| x.iter().copied().zip(y.iter().copied()))
}

fn compare_streams<S: Real, const M: usize>(
    config: &Config<M>,
    stream: &Stream<M>,
) -> Result<StreamComparison, FixedPointError> {
    let (uf, u32_, u64_) =
        (replay::<S, M>(config, stream)?, replay::<f32, M>(config, stream)?, replay::<f64, M>(config, stream)?);
    Ok(StreamComparison {
        ticks: stream.len(),
        fixed_vs_f32: Difference::of(flat(&uf, &u32_)),
        fixed_vs_f64: Difference::of(flat(&uf, &u64_)),
        f32_vs_f64: Difference::of(flat(&u32_, &u64_)),
    })
}

/// `ticks` random ticks inside `config`'s limits, where the controller is not simply saturated:
/// link states uniform in 90 % of the link limits, motor states within a spring twist
/// (±0.05 rad, ±5 rad/s motor side) of `N θ_l`, references within 0.01 rad / 0.2 rad/s of the
/// link. Values are rounded to `f32` so every controller sees the same numbers.
pub fn random_stream<const M: usize>(config: &Config<M>, ticks: usize, seed: u64) -> Stream<M> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let l = &config.limits;
    let n = config.model.gear_ratio;
    let mut u = move |r: f64| f64::from((rng.random_range(-r..r)) as f32);
    (0..ticks)
        .map(|_| {
            let ql: [f64; M] = core::array::from_fn(|i| u(0.9 * l.link_angle_limit_rad[i]));
            let vl: [f64; M] = core::array::from_fn(|i| u(0.9 * l.link_velocity_limit_rad_per_s[i]));
            let m = Measurement {
                link_angle_rad: ql,
                link_velocity_rad_per_s: vl,
                motor_angle_rad: core::array::from_fn(|i| f64::from((n[i] * ql[i] + u(0.05)) as f32)),
                motor_velocity_rad_per_s: core::array::from_fn(|i| f64::from((n[i] * vl[i] + u(5.0)) as f32)),
            };
            let r = Reference {
                link_angle_rad: core::array::from_fn(|i| f64::from((ql[i] + u(0.01)) as f32)),
                link_velocity_rad_per_s: core::array::from_fn(|i| f64::from((vl[i] + u(0.2)) as f32)),
            };
            (m, r)
        })
        .collect()
}

/// The sensors of the comparison (as the PIL streams): quantized encoders, 1e-5 rad angle noise,
/// 0.05 rad/s velocity noise, one sample of delay.
pub fn realistic_sensors(base: Sensors) -> Sensors {
    Sensors { quantize: true, angle_noise_rad: 1e-5, velocity_noise_rad_per_s: 0.05, delay_samples: 1, ..base }
}

/// The closed loop of `experiment` (its duration replaced by `duration_s` if given) with a
/// fresh controller of scalar `S` and [`realistic_sensors`].
fn closed_loop_run<S: Real, const M: usize>(
    experiment: &Experiment<M>,
    duration_s: Option<f64>,
) -> Result<(Vec<TraceRow<M>>, closed_loop::Summary, Stream<M>), FixedPointError> {
    let Experiment { plant, config, trajectory, timing, sensors, .. } = experiment;
    let timing = closed_loop::Timing { duration_s: duration_s.unwrap_or(timing.duration_s), ..*timing };
    let mut controller: Controller<S, M> = config.validate().map_err(FixedPointError::Controller)?;
    let mut stream = Vec::new();
    let (trace, summary) = closed_loop::run_observed(
        plant,
        &mut controller,
        trajectory,
        &timing,
        &realistic_sensors(*sensors),
        |_| {},
        |m, r, _| {
            let w = |v: &[S; M]| v.map(S::to_f64);
            stream.push((
                Measurement {
                    link_angle_rad: w(&m.link_angle_rad),
                    link_velocity_rad_per_s: w(&m.link_velocity_rad_per_s),
                    motor_angle_rad: w(&m.motor_angle_rad),
                    motor_velocity_rad_per_s: w(&m.motor_velocity_rad_per_s),
                },
                Reference {
                    link_angle_rad: w(&r.link_angle_rad),
                    link_velocity_rad_per_s: w(&r.link_velocity_rad_per_s),
                },
            ));
        },
    )
    .map_err(FixedPointError::Run)?;
    Ok((trace, summary, stream))
}

fn max_of(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

fn case_m<S: Real, const M: usize>(
    scenario: &str,
    controller: ControllerKind,
    scalar: ScalarName,
    duration_s: Option<f64>,
    random_ticks: usize,
) -> Result<Case, FixedPointError> {
    let path = scenario_path(scenario);
    let mut s = Scenario::from_file(&path).map_err(FixedPointError::Scenario)?;
    s.controller.kind = controller;
    let arm = load_named(&s.arm).map_err(FixedPointError::Arm)?;
    let experiment = s.build::<M>(&arm).map_err(|e| FixedPointError::Scenario(e.in_file(&path)))?;
    let config = experiment.config;
    let (trace32, summary32, stream32) = closed_loop_run::<f32, M>(&experiment, duration_s)?;
    let (trace_fixed, summary_fixed, _) = closed_loop_run::<S, M>(&experiment, duration_s)?;
    let (trace64, _, _) = closed_loop_run::<f64, M>(&experiment, duration_s)?;
    let error = |t: &[TraceRow<M>]| -> Vec<[f64; M]> {
        t.iter().map(|r| core::array::from_fn(|i| r.link_angle_rad[i] - r.link_angle_desired_rad[i])).collect()
    };
    let torque = |t: &[TraceRow<M>]| -> Vec<[f64; M]> { t.iter().map(|r| r.torque_nm).collect() };
    Ok(Case {
        scenario: scenario.to_string(),
        controller,
        scalar,
        random: compare_streams::<S, M>(&config, &random_stream(&config, random_ticks, 0x5eed))?,
        closed_loop_streams: compare_streams::<S, M>(&config, &stream32)?,
        closed_loop: ClosedLoopComparison {
            link_error_difference_rad: Difference::of(flat(&error(&trace_fixed), &error(&trace32))),
            fixed_vs_f64_rad: Difference::of(flat(&error(&trace_fixed), &error(&trace64))),
            f32_vs_f64_rad: Difference::of(flat(&error(&trace32), &error(&trace64))),
            f32_max_link_error_rad: max_of(&summary32.max_link_error_rad),
            fixed_max_link_error_rad: max_of(&summary_fixed.max_link_error_rad),
            torque_difference_nm: Difference::of(flat(&torque(&trace_fixed), &torque(&trace32))),
            fixed_fault: summary_fixed.first_fault,
        },
    })
}

/// Measure one shipped scenario with FF7 or FF8 and the fixed-point scalar `scalar`
/// (`i32f32` or `i16f16`): closed loops of `duration_s` (default: the scenario's),
/// `random_ticks` random ticks.
pub fn case(
    scenario: &str,
    controller: ControllerKind,
    scalar: ScalarName,
    duration_s: Option<f64>,
    random_ticks: usize,
) -> Result<Case, FixedPointError> {
    fn go<const M: usize>(
        scenario: &str,
        controller: ControllerKind,
        scalar: ScalarName,
        duration_s: Option<f64>,
        random_ticks: usize,
    ) -> Result<Case, FixedPointError> {
        match scalar {
            ScalarName::I32F32 => case_m::<Q32, M>(scenario, controller, scalar, duration_s, random_ticks),
            ScalarName::I16F16 => case_m::<Q16, M>(scenario, controller, scalar, duration_s, random_ticks),
            other @ (ScalarName::F32 | ScalarName::F64) => Err(FixedPointError::NotFixedPoint(other)),
        }
    }
    let arm = load_named(scenario).map_err(FixedPointError::Arm)?;
    let n = arm.joint_count();
    plant::with_joint_count!(
        n,
        Err(FixedPointError::JointCount { scenario: scenario.into(), joints: n }),
        go(scenario, controller, scalar, duration_s, random_ticks)
    )
}

/// The two Markdown tables of `cases`: torques on the same streams, and closed loops.
pub fn table(cases: &[Case]) -> String {
    let mut md = String::from(
        "Torque on the same streams, N·m (max / RMS over ticks × joints):\n\n\
         | arm | FF | scalar | random: \\|u − u_f32\\| | closed-loop streams: \\|u − u_f32\\| | fixed: max \\|u − u_f64\\| | f32: max \\|u − u_f64\\| |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for c in cases {
        let (r, s) = (&c.random, &c.closed_loop_streams);
        md += &format!(
            "| {} | {} | {} | {:.1e} / {:.1e} | {:.1e} / {:.1e} | {:.1e} | {:.1e} |\n",
            c.scenario,
            c.controller.label(),
            c.scalar,
            r.fixed_vs_f32.max,
            r.fixed_vs_f32.rms,
            s.fixed_vs_f32.max,
            s.fixed_vs_f32.rms,
            s.fixed_vs_f64.max.max(r.fixed_vs_f64.max),
            s.f32_vs_f64.max.max(r.f32_vs_f64.max),
        );
    }
    md += "\nClosed loop, link error e = θ_l − θ_ld, rad (max / RMS over time × joints):\n\n\
           | arm | FF | scalar | \\|e − e_f32\\| | fixed: \\|e − e_f64\\| | f32: \\|e − e_f64\\| | max \\|e\\| f32 / fixed, mrad |\n\
           |---|---|---|---|---|---|---|\n";
    for c in cases {
        let l = &c.closed_loop;
        md += &format!(
            "| {} | {} | {} | {:.1e} / {:.1e} | {:.1e} / {:.1e} | {:.1e} / {:.1e} | {:.3} / {:.3}{} |\n",
            c.scenario,
            c.controller.label(),
            c.scalar,
            l.link_error_difference_rad.max,
            l.link_error_difference_rad.rms,
            l.fixed_vs_f64_rad.max,
            l.fixed_vs_f64_rad.rms,
            l.f32_vs_f64_rad.max,
            l.f32_vs_f64_rad.rms,
            1e3 * l.f32_max_link_error_rad,
            1e3 * l.fixed_max_link_error_rad,
            l.fixed_fault.map_or(String::new(), |(t, code, j)| format!(" (fault {code} joint {j} at {t:.3} s)")),
        );
    }
    md
}
