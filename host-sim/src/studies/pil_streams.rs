//! Streams for the processor-in-the-loop agreement test: closed-loop runs of the shipped
//! scenarios with the `f32` controller, recording every measurement and reference the controller
//! saw (`pil_in.bin`) and every output it produced (`expected.bin`), in `fw_core::wire::pil`'s
//! format. The firmware replays `pil_in.bin` and must reproduce `expected.bin` byte for byte.
//! `expected_q32.bin` holds the fixed-point (`Q32`) controller's outputs on the same ticks, for
//! the FPU-less firmware (`boards/qemu-nofpu`).

use crate::studies::demo::scenario_path;
use crate::output::write_atomic;
use crate::scenario::{FeedforwardName, Scenario};
use fw_core::wire::pil;
use plant::closed_loop;
use plant::load::load_named;
use plant::plant::Plant;
use std::path::Path;

/// The cases: shipped scenario × feedforward (1, 2 and 6 joints; FF7 and FF8).
pub const CASES: &[(&str, FeedforwardName)] = &[
    ("spong1", FeedforwardName::Ff7),
    ("spong1", FeedforwardName::Ff8),
    ("planar2", FeedforwardName::Ff7),
    ("planar2", FeedforwardName::Ff8),
    ("puma6", FeedforwardName::Ff7),
    ("puma6", FeedforwardName::Ff8),
];

fn case_m<const M: usize>(name: &str, ff: FeedforwardName, duration_s: f64, dir: &Path) -> Result<u32, String> {
    let path = scenario_path(name);
    let mut s = Scenario::from_file(&path).map_err(|e| e.to_string())?;
    s.controller.feedforward = ff;
    // Real sensors, so the inputs are not smooth: quantized, noisy, delayed.
    s.sensors.quantize = true;
    s.sensors.angle_noise_rad = 1e-5;
    s.sensors.velocity_noise_rad_per_s = 0.05;
    s.sensors.delay_samples = 1;
    let arm = load_named(&s.arm).map_err(|e| e.to_string())?;
    let (config, trajectory, mut timing, sensors) = s.build::<M>(&arm, &path).map_err(|e| e.to_string())?;
    timing.duration_s = duration_s;
    let plant = Plant::<M>::new(&arm).map_err(|e| e.to_string())?;
    let mut controller: fw_core::Controller<f32, M> = config.validate().map_err(|e| e.to_string())?;
    let mut ticks: Vec<u8> = Vec::new();
    let mut expected: Vec<u8> = Vec::new();
    let (mut tick_buf, mut out_buf) = (vec![0u8; pil::tick_len(M)], vec![0u8; pil::output_len(M)]);
    let mut count = 0u32;
    closed_loop::run_observed(
        &plant,
        &mut controller,
        &trajectory,
        &timing,
        &sensors,
        |_| {},
        |m, r, o| {
            pil::encode_tick(m, r, &mut tick_buf);
            ticks.extend_from_slice(&tick_buf);
            pil::encode_output(o, &mut out_buf);
            expected.extend_from_slice(&out_buf);
            count += 1;
        },
    )
    .map_err(|e| e.to_string())?;
    let mut input = vec![0u8; pil::header_len(M)];
    pil::encode_header(&config, count, &mut input).map_err(|e| format!("{e:?}"))?;
    let expected_q32 = replay_q32(&config, &ticks)?;
    input.extend_from_slice(&ticks);
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    write_atomic(&dir.join("pil_in.bin"), &input).map_err(|e| e.to_string())?;
    write_atomic(&dir.join("expected.bin"), &expected).map_err(|e| e.to_string())?;
    write_atomic(&dir.join("expected_q32.bin"), &expected_q32).map_err(|e| e.to_string())?;
    Ok(count)
}

/// The fixed-point controller's outputs on the recorded `ticks` (encoded as the firmware reads
/// them), as the FPU-less firmware must write them.
fn replay_q32<const M: usize>(config: &fw_core::Config<M>, ticks: &[u8]) -> Result<Vec<u8>, String> {
    let mut c: fw_core::Controller<fw_core::Q32, M> = config.validate().map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    let mut buf = vec![0u8; pil::output_len_q32(M)];
    for tick in ticks.chunks_exact(pil::tick_len(M)) {
        let (m, r) = pil::decode_tick::<M>(tick).map_err(|e| format!("{e:?}"))?;
        let (m, r) = pil::tick_to_q32(&m, &r);
        pil::encode_output_q32(&c.step(&m, &r), &mut buf);
        out.extend_from_slice(&buf);
    }
    Ok(out)
}

/// Write every case under `out/<scenario>-<ff>/`; returns `(case directory name, ticks)`.
pub fn write_streams(out: &Path, duration_s: f64) -> Result<Vec<(String, u32)>, String> {
    let mut done = Vec::new();
    for &(name, ff) in CASES {
        let case = format!("{name}-{ff:?}").to_lowercase();
        let dir = out.join(&case);
        let arm = load_named(name).map_err(|e| e.to_string())?;
        let ticks = match arm.joint_count() {
            1 => case_m::<1>(name, ff, duration_s, &dir)?,
            2 => case_m::<2>(name, ff, duration_s, &dir)?,
            6 => case_m::<6>(name, ff, duration_s, &dir)?,
            n => return Err(format!("{name}: {n} joints not built into the PIL firmware")),
        };
        done.push((case, ticks));
    }
    Ok(done)
}
