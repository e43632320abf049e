//! The closed loop through the firmware: host-sim's plant stepped in lock-step with
//! `boards/qemu-m4f`'s `closed_loop` binary on QEMU's Cortex-M4F must give the in-process `f32`
//! run's trace bit for bit; configurations invalid on the target and corrupt frames must come
//! back as typed errors.
//!
//! These need `qemu-system-arm` and the firmware ELF, so they are ignored in a plain
//! `cargo test`; `cargo xtask test` builds the firmware and runs them with `--ignored` (a missing
//! ELF or QEMU is then a failure, not a skip). The ELF is taken from `FW_CLOSED_LOOP_ELF` or the
//! workspace's `target/thumbv7em-none-eabihf/release/closed_loop`.

use fw_core::wire::link::{self, Kind, LinkError, Rejection};
use fw_core::wire::pil;
use fw_core::{BlobError, Config, ConfigError, Controller, FeedforwardSpec, Field, PdBlock, RMatrix};
use host_sim::controllers::ControllerKind;
use host_sim::controllers::qemu::{Link, QemuController, QemuError, QemuExit, QemuOptions};
use host_sim::scenario::{ControllerSite, Experiment, FieldError, ScalarName, Scenario, ScenarioError, scenario_path};
use host_sim::trace::{Column, Group};
use plant::closed_loop::{self, Sensors, Stepper, Timing};
use plant::load::load_named;
use plant::plant::Plant;
use plant::trajectory::Trajectory;
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn firmware() -> PathBuf {
    std::env::var_os("FW_CLOSED_LOOP_ELF").map_or_else(QemuOptions::default_firmware, PathBuf::from)
}

fn options(link: Link) -> QemuOptions {
    QemuOptions::for_ticks(firmware(), link, 10_000)
}

/// A shipped scenario with `ff`, real sensors (quantized, noisy, delayed: the inputs are not
/// smooth) and `duration_s`.
fn case<const M: usize>(
    arm: &str,
    ff: ControllerKind,
    duration_s: f64,
) -> (Plant<M>, Config<M>, Trajectory<M>, Timing, Sensors) {
    let path = scenario_path(arm);
    let mut s = Scenario::from_file(&path).unwrap();
    s.controller.kind = ff;
    s.sensors.quantize = true;
    s.sensors.angle_noise_rad = 1e-5;
    s.sensors.velocity_noise_rad_per_s = 0.05;
    s.sensors.delay_samples = 1;
    let arm = load_named(arm).unwrap();
    let Experiment { plant, config, trajectory, mut timing, sensors, .. } = s.build::<M>(&arm).unwrap();
    timing.duration_s = duration_s;
    (plant, config, trajectory, timing, sensors)
}

/// Every output record and trace row of a run, and the loop's ticks per second.
fn record<C: Stepper<M, Scalar = f32>, const M: usize>(
    c: &mut C,
    (plant, _, trajectory, timing, sensors): &(Plant<M>, Config<M>, Trajectory<M>, Timing, Sensors),
) -> (Vec<u8>, Vec<closed_loop::TraceRow<M>>, f64)
where
    C::Error: std::fmt::Debug,
{
    let mut outputs = Vec::new();
    let mut buf = vec![0u8; pil::output_len(M)];
    let started = Instant::now();
    let (trace, _) = closed_loop::run_observed(
        plant,
        c,
        trajectory,
        timing,
        sensors,
        |_| {},
        |_, _, o| {
            pil::encode_output(o, &mut buf);
            outputs.extend_from_slice(&buf);
        },
    )
    .unwrap();
    let ticks_per_s = trace.len() as f64 / started.elapsed().as_secs_f64();
    (outputs, trace, ticks_per_s)
}

/// The firmware's run equals the in-process one: every output (u, u_ff, θ_md, θ̇_md, masks,
/// fault) byte for byte, and so every plant state of the trace.
fn assert_identical<const M: usize>(arm: &str, ff: ControllerKind, duration_s: f64, link: Link) {
    let setup = case::<M>(arm, ff, duration_s);
    let mut host: Controller<f32, M> = setup.1.validate().unwrap();
    let (want, want_trace, _) = record(&mut host, &setup);
    let mut qemu = QemuController::<M>::start(&options(link), &setup.1).unwrap();
    let (got, got_trace, ticks_per_s) = record(&mut qemu, &setup);
    let stderr = qemu.stderr_text();
    qemu.stop().unwrap();
    let ticks = want_trace.len();
    assert_eq!(ticks, (duration_s * 1e4).round() as usize);
    assert_eq!(got_trace.len(), ticks);
    let first = got.chunks(pil::output_len(M)).zip(want.chunks(pil::output_len(M))).position(|(a, b)| a != b);
    assert_eq!(first, None, "{arm} {ff:?} {link:?}: first differing tick; QEMU stderr: {stderr}");
    assert_eq!(got, want);
    let bits = |t: &[closed_loop::TraceRow<M>]| -> Vec<u64> {
        t.iter()
            .flat_map(|r| r.link_angle_rad.iter().chain(&r.motor_angle_rad).chain(&r.torque_nm).copied())
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(&got_trace), bits(&want_trace), "{arm} {ff:?}: plant states differ");
    // Not a trivial run: the arm moved and the controller worked for it.
    let max_torque = want_trace.iter().flat_map(|r| r.torque_nm).fold(0.0, |m: f64, u| m.max(u.abs()));
    assert!(max_torque > 1e-3, "{arm}: max |u| = {max_torque}");
    assert!(want_trace.iter().all(|r| r.fault_code == 0));
    eprintln!(
        "{arm} (M = {M}) {ff:?}, {link:?} link: {ticks} ticks bit-identical to the in-process f32 run, \
         max |u| = {max_torque:.4} N·m, lock-step loop {ticks_per_s:.0} ticks/s"
    );
}

#[test]
#[ignore = "needs qemu-system-arm and the closed_loop firmware: cargo xtask test runs it"]
fn spong1_through_the_firmware_equals_the_in_process_run() {
    assert_identical::<1>("spong1", ControllerKind::Ff7, 0.3, Link::Pipe);
    assert_identical::<1>("spong1", ControllerKind::Ff8, 0.3, Link::Pipe);
}

#[test]
#[ignore = "needs qemu-system-arm and the closed_loop firmware: cargo xtask test runs it"]
fn multi_joint_arms_through_the_firmware_equal_the_in_process_run() {
    assert_identical::<2>("planar2", ControllerKind::Ff8, 0.3, Link::Pipe);
    assert_identical::<6>("puma6", ControllerKind::Ff7, 0.2, Link::Pipe);
}

#[test]
#[ignore = "needs qemu-system-arm and the closed_loop firmware: cargo xtask test runs it"]
fn the_uart_link_gives_the_same_trace() {
    assert_identical::<1>("spong1", ControllerKind::Ff7, 0.05, Link::Uart);
    assert_identical::<2>("planar2", ControllerKind::Ff8, 0.01, Link::Uart);
}

#[test]
#[ignore = "needs qemu-system-arm and the closed_loop firmware: cargo xtask test runs it"]
fn configurations_invalid_on_the_target_return_the_validation_error() {
    let (_, good, ..) = case::<2>("planar2", ControllerKind::Ff8, 0.01);
    let spring_r = RMatrix::spring_linear_part(&good.model.validate().unwrap());
    let mut negative_gain = good;
    negative_gain.position_gain_nm_per_rad[1] = -0.5;
    let mut beyond_trig = good;
    beyond_trig.limits.link_angle_limit_rad[0] = 5000.0;
    // R_12 nearly singular (condition ~1e15): the error carries a finite estimate.
    let mut r12 = spring_r.r12;
    r12[1][1] *= 1e-15;
    let transpose = |a: [[f64; 2]; 2]| [[a[0][0], a[1][0]], [a[0][1], a[1][1]]];
    let singular = Config {
        feedforward: FeedforwardSpec::Ff8 { r: Some(RMatrix { r12, r21: transpose(r12), ..spring_r }) },
        ..good
    };
    let unstable_motor_block = Config {
        feedforward: FeedforwardSpec::Ff8 {
            r: Some(RMatrix { r22: spring_r.r22.map(|row| row.map(|x| -x)), ..spring_r }),
        },
        ..good
    };
    let cases = [
        (negative_gain, ConfigError::Negative { field: Field::PositionGain, joint: 1 }),
        (beyond_trig, ConfigError::LinkAngleLimitBeyondTrigRange { joint: 0 }),
        (unstable_motor_block, ConfigError::Assumption61Violated { block: PdBlock::MotorBlock }),
    ];
    let mut qemu = QemuController::<2>::launch(&options(Link::Pipe)).unwrap();
    for (config, expected) in cases {
        // The host's validation and the target's agree, field, joint and all.
        assert_eq!(config.validate::<f32>().unwrap_err(), expected);
        assert_eq!(qemu.configure(&config), Err(QemuError::Rejected(Rejection::Config(expected))));
    }
    // An error carrying a number computed on the target (soft-float f64 on the M4F): the same
    // number as on the host.
    let host = singular.validate::<f32>().unwrap_err();
    assert!(
        matches!(host, ConfigError::R12Singular { condition_estimate } if condition_estimate.is_finite()),
        "{host:?}"
    );
    eprintln!("target and host agree on {host:?}");
    assert_eq!(qemu.configure(&singular), Err(QemuError::Rejected(Rejection::Config(host))));
    // The firmware stays up after refusals: a valid configuration is accepted and steps.
    qemu.configure(&good).unwrap();
    let mut host_controller: Controller<f32, 2> = good.validate().unwrap();
    let (m, r) = (fw_core::Measurement::default(), fw_core::Reference::default());
    assert_eq!(qemu.step(&m, &r).unwrap(), host_controller.step(&m, &r));
    qemu.stop().unwrap();
}

#[test]
#[ignore = "needs qemu-system-arm and the closed_loop firmware: cargo xtask test runs it"]
fn corrupt_blobs_and_frames_come_back_as_typed_errors() {
    let (_, config, ..) = case::<1>("spong1", ControllerKind::Ff7, 0.01);
    let mut qemu = QemuController::<1>::launch(&options(Link::Pipe)).unwrap();
    let frame = |kind: Kind, payload: &[u8]| {
        let mut out = vec![0u8; link::MAX_FRAME];
        let n = link::encode_frame(kind, payload, &mut out).unwrap();
        out.truncate(n);
        out
    };
    let (m, r) = (fw_core::Measurement::<f32, 1>::default(), fw_core::Reference::<f32, 1>::default());
    let mut tick = vec![0u8; pil::tick_len(1)];
    pil::encode_tick(&m, &r, &mut tick);

    // A tick before any configuration.
    assert_eq!(qemu.step(&m, &r), Err(QemuError::FirmwareLinkError(LinkError::NotConfigured)));
    // Configuration blobs: one byte flipped (blob CRC), another joint count, one not built in.
    let mut blob = vec![0u8; fw_core::wire::blob::config_blob_len(1)];
    config.to_blob(&mut blob).unwrap();
    let mut flipped = blob.clone();
    flipped[60] ^= 0x08;
    assert_eq!(qemu.send_config_blob(&flipped), Err(QemuError::Rejected(Rejection::Blob(BlobError::ChecksumMismatch))));
    let rrr3_path = scenario_path("rrr3");
    let rrr3_scenario = Scenario::from_file(&rrr3_path).unwrap();
    let rrr3 = rrr3_scenario.build::<3>(&load_named("rrr3").unwrap()).unwrap().config;
    let mut blob3 = vec![0u8; fw_core::wire::blob::config_blob_len(3)];
    rrr3.to_blob(&mut blob3).unwrap();
    assert_eq!(qemu.send_config_blob(&blob3), Err(QemuError::Rejected(Rejection::JointCountNotBuilt { joints: 3 })));
    assert_eq!(
        qemu.send_config_blob(&blob[..100]),
        Err(QemuError::Rejected(Rejection::Blob(BlobError::Truncated { needed: blob.len(), found: 100 })))
    );
    qemu.configure(&config).unwrap();

    // Frames: a flipped payload bit (frame CRC), a wrong length, an unknown kind, garbage.
    let mut bad_crc = frame(Kind::Tick, &tick);
    bad_crc[link::HEADER_BYTES + 3] ^= 0x10;
    qemu.send_raw(&bad_crc).unwrap();
    assert_eq!(qemu.expect(Kind::Output), Err(QemuError::FirmwareLinkError(LinkError::ChecksumMismatch)));
    qemu.send_raw(&frame(Kind::Tick, &tick[..tick.len() - 4])).unwrap();
    assert_eq!(qemu.expect(Kind::Output), Err(QemuError::FirmwareLinkError(LinkError::BadLength)));
    let mut unknown = frame(Kind::Tick, &tick);
    unknown[2] = b'?';
    let body_end = unknown.len() - 4;
    let crc = fw_core::wire::blob::crc32(&unknown[2..body_end]);
    unknown[body_end..].copy_from_slice(&crc.to_le_bytes());
    qemu.send_raw(&unknown).unwrap();
    assert_eq!(qemu.expect(Kind::Output), Err(QemuError::FirmwareLinkError(LinkError::UnknownKind)));
    qemu.send_raw(&frame(Kind::Output, &[0; 8])).unwrap();
    assert_eq!(qemu.expect(Kind::Output), Err(QemuError::FirmwareLinkError(LinkError::UnexpectedKind)));
    // Garbage before a good frame is skipped, and the controller state is untouched by all of
    // the above: the next tick equals a fresh host controller's first.
    qemu.send_raw(&[0x00, 0xA5, 0x13, 0x5A, 0xA5]).unwrap();
    let mut host: Controller<f32, 1> = config.validate().unwrap();
    assert_eq!(qemu.step(&m, &r).unwrap(), host.step(&m, &r));

    // A frame cut short: the firmware waits for the rest, the host's deadline ends it.
    let mut short = QemuOptions::for_ticks(firmware(), Link::Pipe, 0);
    short.reply_timeout = Duration::from_millis(1500);
    let mut hung = QemuController::<1>::start(&short, &config).unwrap();
    hung.send_raw(&frame(Kind::Tick, &tick)[..10]).unwrap();
    let started = Instant::now();
    assert_eq!(hung.expect(Kind::Output), Err(QemuError::NoReply { waiting_for: Kind::Output, after_ms: 1500 }));
    assert!(started.elapsed() < Duration::from_secs(5));
    drop(hung);
    qemu.stop().unwrap();
}

#[test]
#[ignore = "needs qemu-system-arm and the closed_loop firmware: cargo xtask test runs it"]
fn a_firmware_that_exits_or_is_missing_is_an_error() {
    // The PIL replay binary finds no input in the pipes' directory and exits with status 2.
    let pil = firmware().with_file_name("pil");
    let opts = QemuOptions { firmware: pil, ..options(Link::Pipe) };
    let e = QemuController::<1>::launch(&opts).unwrap_err();
    assert_eq!(e, QemuError::Exited { waiting_for: Kind::Ready, exit: QemuExit::Status(2) });
    let opts = QemuOptions { firmware: firmware().with_file_name("no-such-firmware"), ..options(Link::Pipe) };
    assert_eq!(QemuController::<1>::launch(&opts).unwrap_err(), QemuError::FirmwareMissing);
    // A joint count the firmware does not carry is refused from its announcement.
    let e = QemuController::<3>::launch(&options(Link::Pipe)).unwrap_err();
    assert_eq!(e, QemuError::JointCountNotBuilt { joints: 3, built_mask: 0b10_0011 });
}

#[test]
#[ignore = "needs qemu-system-arm and the closed_loop firmware: cargo xtask test runs it"]
fn a_scenario_run_on_qemu_equals_the_in_process_run() {
    // What `host-sim run planar2.toml --controller qemu --compare` does.
    let path = scenario_path("planar2");
    let mut s = Scenario::from_file(&path).unwrap();
    s.duration_s = Some(0.2);
    let arm = s.load_arm(path.parent().unwrap()).unwrap();
    let site = ControllerSite::Qemu { firmware: firmware(), link: Link::Pipe };
    let on_target = s.run_on(&arm, &site, |_| {}).unwrap();
    let in_process = s.run(&arm, |_| {}).unwrap();
    let c = on_target.trace.compare(&in_process.trace);
    assert!(c.identical(), "{c:?}");
    assert_eq!((c.rows, c.max_torque_difference_nm), (2000, 0.0));
    // The comparison itself sees a one-ulp change in one torque.
    let mut tampered = on_target.trace.clone();
    let u = Column::Joint(Group::Torque, 0);
    tampered.set(1234, u, f64::from_bits(tampered.get(1234, u).to_bits() + 1));
    let c = tampered.compare(&in_process.trace);
    assert_eq!(c.first_difference_row, Some(1234));
    assert!(!c.identical() && c.max_torque_difference_nm > 0.0);
    // The firmware runs f32 only.
    s.controller.scalar = ScalarName::F64;
    assert!(matches!(s.run_on(&arm, &site, |_| {}), Err(ScenarioError::Field(FieldError::FirmwareNeedsF32))));
}
