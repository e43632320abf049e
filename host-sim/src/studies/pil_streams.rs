//! Streams for the processor-in-the-loop agreement test: closed-loop runs of the shipped
//! scenarios with the `f32` controller, recording every measurement and reference the controller
//! saw (`pil_in.bin`) and every output it produced (`expected.bin`), in `fw_core::wire::pil`'s
//! format. The firmware replays `pil_in.bin` and must reproduce `expected.bin` byte for byte.
//! `expected_q32.bin` holds the fixed-point (`Q32`) controller's outputs on the same ticks, for
//! the FPU-less firmware (`boards/qemu-nofpu`).

use crate::controllers::ControllerKind;
use crate::output::write_atomic;
use crate::scenario::{Experiment, Scenario, ScenarioError, scenario_path};
use fw_core::wire::pil::{self, PilError};
use fw_core::{ConfigError, Controller, Q32};
use plant::closed_loop::{self, RunError};
use plant::load::{LoadError, load_named};
use std::path::{Path, PathBuf};

/// The cases: shipped scenario × controller (1, 2 and 6 joints; FF7 and FF8).
pub const CASES: &[(&str, ControllerKind)] = &[
    ("spong1", ControllerKind::Ff7),
    ("spong1", ControllerKind::Ff8),
    ("planar2", ControllerKind::Ff7),
    ("planar2", ControllerKind::Ff8),
    ("puma6", ControllerKind::Ff7),
    ("puma6", ControllerKind::Ff8),
];

/// Why the streams could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PilStreamsError {
    /// The scenario (file, fields, plant).
    #[error("{0}")]
    Scenario(ScenarioError),
    /// The arm.
    #[error("{0}")]
    Arm(LoadError),
    /// fw-core rejected the configuration.
    #[error("{0}")]
    Controller(ConfigError),
    /// The closed loop failed.
    #[error("{0}")]
    Run(RunError),
    /// A PIL record could not be encoded or decoded.
    #[error("{0:?}")]
    Record(PilError),
    /// A stream file could not be written.
    #[error("{0}")]
    Write(std::io::Error),
    /// The PIL firmware carries no controller for this joint count.
    #[error("{scenario}: {joints} joints not built into the PIL firmware")]
    JointCount {
        /// The scenario.
        scenario: String,
        /// Its arm's joints.
        joints: usize,
    },
}

fn case_m<const M: usize>(
    name: &str,
    controller: ControllerKind,
    duration_s: f64,
    dir: &Path,
) -> Result<u32, PilStreamsError> {
    let path = scenario_path(name);
    let mut s = Scenario::from_file(&path).map_err(PilStreamsError::Scenario)?;
    s.controller.kind = controller;
    // Real sensors, so the inputs are not smooth: quantized, noisy, delayed.
    s.sensors.quantize = true;
    s.sensors.angle_noise_rad = 1e-5;
    s.sensors.velocity_noise_rad_per_s = 0.05;
    s.sensors.delay_samples = 1;
    let arm = load_named(&s.arm).map_err(PilStreamsError::Arm)?;
    let mut experiment: Experiment<M> = s.build(&arm).map_err(|e| PilStreamsError::Scenario(e.in_file(&path)))?;
    experiment.timing.duration_s = duration_s;
    let config = experiment.config;
    let mut controller: Controller<f32, M> = config.validate().map_err(PilStreamsError::Controller)?;
    let mut ticks: Vec<u8> = Vec::new();
    let mut expected: Vec<u8> = Vec::new();
    let (mut tick_buf, mut out_buf) = (vec![0u8; pil::tick_len(M)], vec![0u8; pil::output_len(M)]);
    let mut count = 0u32;
    closed_loop::run_observed(
        &experiment.plant,
        &mut controller,
        &experiment.trajectory,
        &experiment.timing,
        &experiment.sensors,
        |_| {},
        |m, r, o| {
            pil::encode_tick(m, r, &mut tick_buf);
            ticks.extend_from_slice(&tick_buf);
            pil::encode_output(o, &mut out_buf);
            expected.extend_from_slice(&out_buf);
            count += 1;
        },
    )
    .map_err(PilStreamsError::Run)?;
    let mut input = vec![0u8; pil::header_len(M)];
    pil::encode_header(&config, count, &mut input).map_err(PilStreamsError::Record)?;
    let expected_q32 = replay_q32(&config, &ticks)?;
    input.extend_from_slice(&ticks);
    std::fs::create_dir_all(dir).map_err(PilStreamsError::Write)?;
    for (file, bytes) in [("pil_in.bin", &input), ("expected.bin", &expected), ("expected_q32.bin", &expected_q32)] {
        write_atomic(&dir.join(file), bytes).map_err(PilStreamsError::Write)?;
    }
    Ok(count)
}

/// The fixed-point controller's outputs on the recorded `ticks` (encoded as the firmware reads
/// them), as the FPU-less firmware must write them.
fn replay_q32<const M: usize>(config: &fw_core::Config<M>, ticks: &[u8]) -> Result<Vec<u8>, PilStreamsError> {
    let mut c: Controller<Q32, M> = config.validate().map_err(PilStreamsError::Controller)?;
    let mut out = Vec::new();
    let mut buf = vec![0u8; pil::output_len_q32(M)];
    for tick in ticks.chunks_exact(pil::tick_len(M)) {
        let (m, r) = pil::decode_tick::<M>(tick).map_err(PilStreamsError::Record)?;
        let (m, r) = pil::tick_to_q32(&m, &r);
        pil::encode_output_q32(&c.step(&m, &r), &mut buf);
        out.extend_from_slice(&buf);
    }
    Ok(out)
}

/// Write every case under `out/<scenario>-<controller>/`; returns `(case directory name, ticks)`.
pub fn write_streams(out: &Path, duration_s: f64) -> Result<Vec<(String, u32)>, PilStreamsError> {
    let mut done = Vec::new();
    for &(name, controller) in CASES {
        let case = format!("{name}-{}", controller.name());
        let dir: PathBuf = out.join(&case);
        let arm = load_named(name).map_err(PilStreamsError::Arm)?;
        let ticks = match arm.joint_count() {
            1 => case_m::<1>(name, controller, duration_s, &dir)?,
            2 => case_m::<2>(name, controller, duration_s, &dir)?,
            6 => case_m::<6>(name, controller, duration_s, &dir)?,
            joints => return Err(PilStreamsError::JointCount { scenario: name.into(), joints }),
        };
        done.push((case, ticks));
    }
    Ok(done)
}
