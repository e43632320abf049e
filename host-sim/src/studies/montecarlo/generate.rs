//! The Monte Carlo's cases: each one drawn from its own seed and written as scenario TOML text
//! (so a failing case is re-run by hand with `host-sim run case-NNNNN.toml`).
//!
//! A case `i` of a campaign with seed `s` draws from `StdRng::seed_from_u64(splitmix64(s ⊕ i))`,
//! so it is the same case whether the campaign is sharded or not. It takes the arm
//! `arms[i mod len]`, the controller (rigid, FF7 or FF8; fw-core's), the scalar (`f32` or
//! `f64`), the rate, gains, trajectory and sensors from that seed:
//! - gains: the arm's shipped scenario's `K_p` and `C_v` gains each scaled by a log-uniform
//!   factor in `[1/2, 2]`, redrawn until fw-core's `Config::validate` accepts them in the case's
//!   scalar and the velocity loop on the rotor alone is well inside its sampled-data limit
//!   (`K_v T / J_rotor ≤ 1`, the zero-order-hold limit being 2);
//! - the rate from 5, 8 and 10 kHz, with the substeps that keep the shipped 25 µs RK4 step;
//! - 1 or 2 septic point-to-point moves, each waypoint within `±0.6` rad of the previous one
//!   (the first within `±0.2` rad of the shipped scenario's start) and inside the URDF's joint
//!   limits less 0.05 rad, each move taking a random time in `[min_move_s, max_move_s]`;
//! - sensors: encoder quantization half the time, a one-sample delay a third of the time,
//!   the shipped ypr3 noise a fifth of the time;
//! - the fault mix ([`fault_mix`]): none (40 %), or one sensor fault with the monitor that must
//!   catch it on — a persistent motor-encoder jump of 2 rad against a 0.5 rad step limit (15 %),
//!   a one-tick NaN on a motor velocity (15 %), every frame dropped for 20 ticks against an age
//!   limit of 3 ticks (10 %) — starting at a random time in the middle 40 % of the run, or
//!   parameter error (20 %: link masses, inertias, stiffness, viscous friction, each joint's
//!   error uniform in ±30 %; the controller's model stays nominal);
//! - the certificate the scenario asks for: the paper's always, the SDP one for spong1 (cheap)
//!   and for planar2 only when asked (tens of CPU seconds a run); spatial arms are refused by
//!   the SDP search's planar fit, so it is not asked for.

use super::error::MonteCarloError;
use crate::controllers::ControllerKind;
use crate::scenario::{SCENARIOS_DIR, ScalarName, Scenario, TrajectorySection, scenario_path};
use fw_core::VelocityFeedbackSpec;
use plant::arm::Arm;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use std::fmt::Write;
use std::path::Path;

/// The arms a campaign runs by default: every shipped arm with a shipped scenario.
pub const DEFAULT_ARMS: [&str; 6] = ["spong1", "planar2", "rrr3", "ypr3", "puma6", "ur5"];

/// What a campaign draws from.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Number of cases.
    pub runs: usize,
    /// The campaign's seed.
    pub seed: u64,
    /// Arms (shipped names with a shipped scenario), taken round robin.
    pub arms: Vec<String>,
    /// Shortest move, s.
    pub min_move_s: f64,
    /// Longest move, s.
    pub max_move_s: f64,
    /// Hold after each move and after the last, s.
    pub hold_s: f64,
    /// Also search the SDP certificate for planar2 (tens of CPU seconds per run).
    pub sdp_planar2: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            runs: 1000,
            seed: 1,
            arms: DEFAULT_ARMS.map(String::from).to_vec(),
            min_move_s: 0.25,
            max_move_s: 0.8,
            hold_s: 0.15,
            sdp_planar2: false,
        }
    }
}

/// One drawn case.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Index in the campaign (0-based).
    pub index: usize,
    /// Its seed.
    pub seed: u64,
    /// Arm.
    pub arm: String,
    /// Controller.
    pub controller: ControllerKind,
    /// Scalar.
    pub scalar: ScalarName,
    /// Controller rate, Hz.
    pub sample_rate_hz: f64,
    /// Gain draws until fw-core accepted one (1 = the first).
    pub gain_draws: usize,
    /// The injected faults.
    pub faults: FaultMix,
    /// The scenario, as TOML text.
    pub toml: String,
}

/// A case's injected faults.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultMix {
    /// For the CSV: `none`, `encoder_jump joint2 @0.412 s`, `model error ≤ 0.23`.
    pub label: String,
    /// The `[supervision]` and `[faults]` sections (empty: none).
    pub toml: String,
    /// Largest relative parameter error injected (0: the controller's model is exact).
    pub model_error: f64,
    /// Ticks the sensor fault may take to be flagged by its monitor: 0 for a jump or a NaN (the
    /// tick the bad sample arrives), the age limit for dropped frames (`None`: no sensor fault).
    pub allowed_latency_ticks: Option<u64>,
}

/// The largest healthy `|θ_m(k) − θ_m(k−1)|` the cases' encoder-jump monitor accepts, rad: the
/// fastest move the tests draw (0.6 rad in 0.1 s: a septic peak of 35/16 × 6 = 13.1 rad/s on
/// the link) through the largest shipped gear (120) at 5 kHz moves the motor by 0.32 rad a tick.
pub const MOTOR_STEP_LIMIT_RAD: f64 = 0.5;

/// The injected encoder jump, rad (beyond the limit plus any healthy step).
pub const ENCODER_JUMP_RAD: f64 = 2.0;

/// The cases' measurement age limit, ticks, and how long a drop lasts.
pub const AGE_LIMIT_TICKS: u64 = 3;
const DROP_TICKS: u64 = 20;

/// Draw the fault mix of a case on `arm` lasting `duration_s` at `rate_hz` (module docs).
pub fn fault_mix(arm: &Arm, duration_s: f64, rate_hz: f64, rng: &mut StdRng) -> FaultMix {
    let n = arm.joint_count();
    let joint = arm.joints[rng.random_range(0..n)].name.clone();
    let start_s = duration_s * rng.random_range(0.3..0.7);
    let list = |v: &[f64]| format!("[{}]", v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "));
    let sensor = |supervision: String, entry: String, label: String, allowed: u64| FaultMix {
        label,
        toml: format!(
            "{supervision}
[faults]
seed = 1
[[faults.sensor]]
{entry}start_s = {start_s:?}

"
        ),
        model_error: 0.0,
        allowed_latency_ticks: Some(allowed),
    };
    let draw = rng.random_range(0.0..1.0);
    if draw < 0.4 {
        FaultMix { label: "none".into(), toml: String::new(), model_error: 0.0, allowed_latency_ticks: None }
    } else if draw < 0.55 {
        sensor(
            format!(
                "[supervision]
max_motor_step_rad = {}
",
                list(&vec![MOTOR_STEP_LIMIT_RAD; n])
            ),
            format!(
                "kind = \"encoder_jump\"\njoint = {joint:?}\nsignal = \"motor_angle\"\nsize = {ENCODER_JUMP_RAD:?}\n"
            ),
            format!("encoder_jump {joint} @{start_s:.3} s"),
            0,
        )
    } else if draw < 0.7 {
        sensor(
            String::new(),
            format!("kind = \"nan_burst\"\njoint = {joint:?}\nsignal = \"motor_velocity\"\nduration_s = 0.0\n"),
            format!("nan_burst {joint} @{start_s:.3} s"),
            0,
        )
    } else if draw < 0.8 {
        sensor(
            format!(
                "[supervision]
max_measurement_age_ticks = {AGE_LIMIT_TICKS}
"
            ),
            format!("kind = \"drop\"\nduration_s = {:?}\n", DROP_TICKS as f64 / rate_hz),
            format!("drop {DROP_TICKS} ticks @{start_s:.3} s"),
            AGE_LIMIT_TICKS,
        )
    } else {
        let mut worst = 0.0_f64;
        let mut errors = |rng: &mut StdRng| {
            let v: Vec<f64> = (0..n).map(|_| rng.random_range(-0.3..0.3)).collect();
            worst = v.iter().fold(worst, |w, e| w.max(e.abs()));
            list(&v)
        };
        let toml = format!(
            "[faults]
seed = 1
[faults.plant]
link_mass_error = {}
link_inertia_error = {}
stiffness_error = {}
viscous_friction_error = {}

",
            errors(rng),
            errors(rng),
            errors(rng),
            errors(rng)
        );
        FaultMix { label: format!("model error ≤ {worst:.2}"), toml, model_error: worst, allowed_latency_ticks: None }
    }
}

/// SplitMix64's finalizer: a case's seed from the campaign's seed and its index.
pub fn case_seed(seed: u64, index: usize) -> u64 {
    let mut z = (seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Gain draws before a case gives up (fw-core rejects none of the shipped arms' draws; the
/// bound keeps a bad arm from spinning).
const MAX_GAIN_DRAWS: usize = 64;

/// The arm's shipped scenario, the base the case varies.
fn base_scenario(arm: &str) -> Result<Scenario, MonteCarloError> {
    Scenario::from_file(&scenario_path(arm)).map_err(|e| MonteCarloError::Base { arm: arm.into(), source: Box::new(e) })
}

/// Case `index` of the campaign `options`.
pub fn case(options: &Options, index: usize) -> Result<Case, MonteCarloError> {
    let arm_name = options.arms.get(index % options.arms.len().max(1)).ok_or(MonteCarloError::NoArms)?.clone();
    let base = base_scenario(&arm_name)?;
    let arm = base
        .load_arm(Path::new(SCENARIOS_DIR))
        .map_err(|e| MonteCarloError::Base { arm: arm_name.clone(), source: Box::new(e) })?;
    let seed = case_seed(options.seed, index);
    let mut rng = StdRng::seed_from_u64(seed);
    let controller = [ControllerKind::Rigid, ControllerKind::Ff7, ControllerKind::Ff8][rng.random_range(0..3)];
    let scalar = if rng.random_range(0.0..1.0) < 0.75 { ScalarName::F32 } else { ScalarName::F64 };
    let sample_rate_hz: f64 = [5000.0, 8000.0, 10000.0][rng.random_range(0..3)];
    let substeps = (40_000.0 / sample_rate_hz).ceil() as usize;
    let (duration_s, trajectory) = trajectory_toml(&base, &arm, options, &mut rng);
    let sensors = sensors_toml(seed, &mut rng);
    let faults = fault_mix(&arm, duration_s, sample_rate_hz, &mut rng);
    let sdp = arm_name == "spong1" || (arm_name == "planar2" && options.sdp_planar2);
    // The paper certificate's grid: the default for 1-2 joints; for the spatial arms a coarse
    // grid and no scaling search (it certifies none of them at the default grid either, and the
    // default 24³ and 4⁶ grids cost seconds a run).
    let grid = match arm.joint_count() {
        0..=2 => String::new(),
        3 => "points_per_joint = 6\nsearch_scaling = false\n".into(),
        _ => "points_per_joint = 3\nsearch_scaling = false\n".into(),
    };
    for draw in 1..=MAX_GAIN_DRAWS {
        let controller_toml = controller_toml(&base, &arm, controller, scalar, sample_rate_hz, &mut rng);
        let mut toml = format!(
            "# host-sim montecarlo case {index} (campaign seed {}, case seed {seed}); re-run: host-sim run THIS_FILE --out DIR\n\
             arm = \"{arm_name}\"\nduration_s = {duration_s:?}\n\n{controller_toml}\n{trajectory}\n[integrator]\nmethod = \"rk4\"\nsubsteps = {substeps}\n\n{sensors}\n{}\
             [certificate]\nenabled = true\nsdp = {sdp}\n{grid}",
            options.seed, faults.toml
        );
        toml.push('\n');
        let scenario: Scenario = toml::from_str(&toml).map_err(|e| MonteCarloError::Generated {
            index,
            reason: e.to_string(),
            toml: toml.clone(),
        })?;
        if accepts(&scenario, &arm, scalar).is_ok() {
            return Ok(Case {
                index,
                seed,
                arm: arm_name,
                controller,
                scalar,
                sample_rate_hz,
                gain_draws: draw,
                faults,
                toml,
            });
        }
    }
    Err(MonteCarloError::NoValidGains { index, arm: arm_name, draws: MAX_GAIN_DRAWS })
}

/// A log-uniform factor in `[1/2, 2]`.
fn factor(rng: &mut StdRng) -> f64 {
    2f64.powf(rng.random_range(-1.0..1.0))
}

/// `[controller]` with the base scenario's gains scaled per joint, and the velocity loop's
/// sampled-data rule applied (`K_v T / J ≤ 1`, redrawn by the caller when fw-core refuses).
fn controller_toml(
    base: &Scenario,
    arm: &Arm,
    kind: ControllerKind,
    scalar: ScalarName,
    rate_hz: f64,
    rng: &mut StdRng,
) -> String {
    let c = &base.controller;
    let kp: Vec<String> = c.position_gain_nm_per_rad.iter().map(|k| format!("{:?}", k * factor(rng))).collect();
    let mut kv = String::new();
    for (i, v) in c.velocity_feedback.iter().enumerate() {
        let rotor_kg_m2 = arm.joints[i].drive.rotor_axial_inertia_kg_m2;
        let cap = rotor_kg_m2 * rate_hz; // K_v T / J ≤ 1
        let f = factor(rng);
        let _ = match *v {
            VelocityFeedbackSpec::Static { gain_nm_s_per_rad } => {
                writeln!(kv, "    {{ type = \"static\", gain_nm_s_per_rad = {:?} }},", (gain_nm_s_per_rad * f).min(cap))
            }
            VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad, zero_rad_per_s, pole_rad_per_s } => writeln!(
                kv,
                "    {{ type = \"lead-lag\", gain_nm_s_per_rad = {:?}, zero_rad_per_s = {zero_rad_per_s:?}, pole_rad_per_s = {pole_rad_per_s:?} }},",
                (gain_nm_s_per_rad * f).min(cap)
            ),
        };
    }
    format!(
        "[controller]\nkind = \"{}\"\nscalar = \"{}\"\nsample_rate_hz = {rate_hz:?}\nposition_gain_nm_per_rad = [{}]\nvelocity_feedback = [\n{kv}]\n",
        kind.name(),
        scalar.name(),
        kp.join(", ")
    )
}

/// `[trajectory]`: 1 or 2 random point-to-point moves inside the URDF's joint limits, and the
/// run's duration (the moves, their holds and one more hold).
fn trajectory_toml(base: &Scenario, arm: &Arm, options: &Options, rng: &mut StdRng) -> (f64, String) {
    let start: Vec<f64> = match &base.trajectory {
        TrajectorySection::PointToPoint { waypoints_rad, .. } => waypoints_rad[0].clone(),
        TrajectorySection::Sinusoid { center_rad, .. } => center_rad.clone(),
    };
    let bounds: Vec<[f64; 2]> = arm
        .joints
        .iter()
        .map(|j| {
            let [lo, hi] = j.limits.position_rad.unwrap_or([-std::f64::consts::PI, std::f64::consts::PI]);
            [lo + 0.05, hi - 0.05]
        })
        .collect();
    let clamp = |i: usize, v: f64| v.clamp(bounds[i][0], bounds[i][1]);
    let first: Vec<f64> = start.iter().enumerate().map(|(i, s)| clamp(i, s + rng.random_range(-0.2..0.2))).collect();
    let moves = rng.random_range(1..=2usize);
    let mut waypoints = vec![first];
    for _ in 0..moves {
        let prev = waypoints.last().cloned().unwrap_or_default();
        waypoints.push(prev.iter().enumerate().map(|(i, p)| clamp(i, p + rng.random_range(-0.6..0.6))).collect());
    }
    let move_s = if options.max_move_s > options.min_move_s {
        rng.random_range(options.min_move_s..options.max_move_s)
    } else {
        options.min_move_s
    };
    let rows: Vec<String> = waypoints
        .iter()
        .map(|w| format!("[{}]", w.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(", ")))
        .collect();
    let duration_s = moves as f64 * (move_s + options.hold_s) + options.hold_s;
    let text = format!(
        "[trajectory]\ntype = \"point-to-point\"\nwaypoints_rad = [{}]\nmove_s = {move_s:?}\nhold_s = {:?}\n",
        rows.join(", "),
        options.hold_s
    );
    (duration_s, text)
}

/// `[sensors]`: quantization, delay and noise drawn; link sensors on (FF8 reads them).
fn sensors_toml(seed: u64, rng: &mut StdRng) -> String {
    let quantize = rng.random_range(0.0..1.0) < 0.5;
    let delay = usize::from(rng.random_range(0.0..1.0) < 1.0 / 3.0);
    let noisy = rng.random_range(0.0..1.0) < 0.2;
    let (angle, velocity) = if noisy { (2e-6, 0.02) } else { (0.0, 0.0) };
    format!(
        "[sensors]\nquantize = {quantize}\nangle_noise_rad = {angle:?}\nvelocity_noise_rad_per_s = {velocity:?}\ndelay_samples = {delay}\nseed = {}\nlink_sensors = true\n",
        seed % (1 << 53)
    )
}

/// fw-core accepts the scenario's configuration in `scalar` (and the scenario builds).
fn accepts(s: &Scenario, arm: &Arm, scalar: ScalarName) -> Result<(), String> {
    fn go<const M: usize>(s: &Scenario, arm: &Arm, scalar: ScalarName) -> Result<(), String> {
        let e = s.build::<M>(arm).map_err(|e| e.to_string())?;
        let checked = match scalar {
            ScalarName::F32 => e.config.validate::<f32>().map(|_| ()),
            ScalarName::F64 => e.config.validate::<f64>().map(|_| ()),
            ScalarName::I32F32 => e.config.validate::<fw_core::Q32>().map(|_| ()),
            ScalarName::I16F16 => e.config.validate::<fw_core::Q16>().map(|_| ()),
        };
        checked.map_err(|e| format!("{e:?}"))
    }
    let n = arm.joint_count();
    plant::with_joint_count!(n, Err(format!("{n} joints")), go(s, arm, scalar))
}
