//! The drive side of the link in QEMU: `boards/qemu-m4f`'s `drive_link` (UART receive path, spsc
//! hand-off, SysTick control tick) against a host that stalls, dies, sends a corrupt
//! configuration or a storm of corrupt frames — each must end in the watchdog's fault and the
//! safe torque within the configured ticks — and the deployment split: feedforward frames at
//! 1/10 of the tick rate, the firmware's outputs equal bit for bit to a host replay of the same
//! frames through the same fw-core code (`fw_core::wire::drive::LinkInputs`).
//!
//! Ignored in a plain `cargo test` (they need `qemu-system-arm` and the ELF); `cargo xtask test`
//! builds `drive_link` and runs them with `--ignored`. The ELF is `FW_DRIVE_LINK_ELF` or
//! `drive_link` beside the default `closed_loop`. One QEMU at a time (a lock). The timer runs
//! on host time: 300 ms per tick in the fault tests, so a loaded machine does not make a healthy
//! host look stalled, and 10 s in the split's lock-step runs, which do not use it.

use fw_core::feedforward::FeedforwardOutput;
use fw_core::wire::blob::config_blob_len;
use fw_core::wire::drive::LinkInputs;
use fw_core::wire::link::{FeedforwardFrame, Kind, LinkError, Rejection, Watchdog, feedforward_len};
use fw_core::wire::pil;
use fw_core::{BlobError, Config, Controller, Fault, FaultCode, Measurement, Output, Reference, VelocityFeedbackSpec};
use host_sim::controllers::qemu::{Link, QemuController, QemuError, QemuOptions};
use host_sim::scenario::{Experiment, Scenario, scenario_path};
use plant::closed_loop::{self, Stepper, TraceRow};
use plant::load::load_named;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{Duration, Instant};

const TICK_MS: u64 = 300;
/// The split's lock-step runs do not exercise the timer: a period far above any scheduling gap
/// of a loaded host keeps a timer tick from slipping between two lock-step ticks.
const LOCK_STEP_TICK_MS: u64 = 10_000;
static ONE_QEMU: Mutex<()> = Mutex::new(());

fn firmware() -> PathBuf {
    std::env::var_os("FW_DRIVE_LINK_ELF")
        .map_or_else(|| QemuOptions::default_firmware().with_file_name("drive_link"), PathBuf::from)
}

fn options(tick_ms: u64) -> QemuOptions {
    let mut o = QemuOptions::for_ticks(firmware(), Link::Uart, 2_000);
    o.firmware_args = vec![format!("tick_ms={tick_ms}")];
    o
}

fn experiment<const M: usize>(arm: &str, duration_s: f64) -> Experiment<M> {
    let s = Scenario::from_file(&scenario_path(arm)).unwrap();
    let mut e = s.build::<M>(&load_named(arm).unwrap()).unwrap();
    e.timing.duration_s = duration_s;
    e
}

fn bytes<const M: usize>(o: &Output<f32, M>) -> Vec<u8> {
    let mut b = vec![0u8; pil::output_len(M)];
    pil::encode_output(o, &mut b);
    b
}

/// The firmware and its replay: every frame sent to one is fed to the other, every output of
/// the firmware must equal the replay's bit for bit.
struct Session<const M: usize> {
    qemu: QemuController<M>,
    replay: Controller<f32, M>,
    inputs: LinkInputs<M>,
    split: bool,
    /// Frames other than `Output` received while waiting for one.
    others: Vec<Result<(Kind, Vec<u8>), LinkError>>,
    /// Outputs checked so far.
    ticks: usize,
}

impl<const M: usize> Session<M> {
    fn start(config: &Config<M>, watchdog: Watchdog, tick_ms: u64) -> Self {
        let mut qemu = QemuController::<M>::start(&options(tick_ms), config).unwrap();
        qemu.send(Kind::Watchdog, &watchdog.encode()).unwrap();
        assert_eq!(qemu.expect(Kind::Accepted).unwrap(), [M as u8]);
        let mut c = *config;
        watchdog.apply(&mut c.supervision);
        Self {
            qemu,
            replay: c.validate().unwrap(),
            inputs: LinkInputs::new(),
            split: watchdog.split,
            others: Vec::new(),
            ticks: 0,
        }
    }

    fn next_output(&mut self) -> Vec<u8> {
        loop {
            match self.qemu.receive(Kind::Output).unwrap() {
                Ok((Kind::Output, payload)) => return payload,
                other => self.others.push(other),
            }
        }
    }

    /// The replay's next tick must be what the firmware sent.
    fn check(&mut self, got: Vec<u8>, what: &str) -> Output<f32, M> {
        let want = self.inputs.step(&mut self.replay, self.split);
        let k = self.ticks;
        self.ticks += 1;
        if got != bytes(&want) {
            let got = pil::decode_output::<M>(&got);
            panic!("{what} {k}: firmware and replay differ\nfirmware {got:?}\nreplay {want:?}");
        }
        want
    }

    fn tick(&mut self, m: &Measurement<f32, M>, r: &Reference<f32, M>) -> Output<f32, M> {
        let mut t = vec![0u8; pil::tick_len(M)];
        pil::encode_tick(m, r, &mut t);
        self.qemu.send(Kind::Tick, &t).unwrap();
        self.inputs.sample(m, r);
        let got = self.next_output();
        self.check(got, "tick")
    }

    fn feedforward(&mut self, frame: &FeedforwardFrame<M>) {
        let mut p = vec![0u8; feedforward_len(M)];
        frame.encode(&mut p).unwrap();
        self.qemu.send(Kind::Feedforward, &p).unwrap();
        self.inputs.offer_feedforward(frame);
    }

    /// The next output without a `Tick` from the host: the firmware's timer tick.
    fn timer_tick(&mut self) -> Output<f32, M> {
        let got = self.next_output();
        self.check(got, "timer tick")
    }
}

/// A slow motion of spong1's single joint (gear 100): tick `k`'s sample, motor speed 2 rad/s.
fn sample(k: u32) -> (Measurement<f32, 1>, Reference<f32, 1>) {
    let q = 0.1 + 1e-4 * k as f32;
    let m = Measurement {
        link_angle_rad: [q],
        link_velocity_rad_per_s: [0.02],
        motor_angle_rad: [100.0 * q + 0.003],
        motor_velocity_rad_per_s: [2.0],
    };
    (m, Reference { link_angle_rad: [q + 1e-3], link_velocity_rad_per_s: [0.02] })
}

fn spong1() -> (Config<1>, f32) {
    let c = experiment::<1>("spong1", 0.1).config;
    let VelocityFeedbackSpec::Static { gain_nm_s_per_rad } = c.velocity_feedback[0] else {
        panic!("spong1: static K_v")
    };
    (c, gain_nm_s_per_rad as f32)
}

fn healthy_ticks(s: &mut Session<1>, n: u32) -> Measurement<f32, 1> {
    let mut last = sample(0).0;
    for k in 0..n {
        let (m, r) = sample(k);
        let out = s.tick(&m, &r);
        assert_eq!(out.fault, None, "tick {k}");
        last = m;
    }
    last
}

/// Timer ticks until the fault: the healthy ones (ages 1..=limit) and the one that trips must
/// come at the expected count, spaced by the timer.
fn timer_ticks_until_fault(s: &mut Session<1>, limit: u32, code: FaultCode) -> Output<f32, 1> {
    let started = Instant::now();
    for j in 1..=limit {
        let out = s.timer_tick();
        assert_eq!(out.fault, None, "timer tick {j} (age {j} ≤ limit {limit})");
    }
    let out = s.timer_tick();
    let elapsed = started.elapsed();
    assert_eq!(out.fault, Some(Fault { code, joint: 0 }), "timer tick {} (age {} > {limit})", limit + 1, limit + 1);
    // The timer, not a burst: at least `limit` periods (less a margin for the first, which
    // started at the last healthy tick).
    let floor = Duration::from_millis(TICK_MS * u64::from(limit));
    assert!(elapsed >= floor, "{} timer ticks in {elapsed:?}", limit + 1);
    eprintln!(
        "fault {} after {} timer ticks ({:.2} s, {:.0} ms per tick)",
        code as u8,
        limit + 1,
        elapsed.as_secs_f64(),
        elapsed.as_secs_f64() * 1e3 / f64::from(limit + 1)
    );
    out
}

#[test]
#[ignore = "needs qemu-system-arm and the drive_link firmware: cargo xtask test runs it"]
fn a_stalled_host_trips_reference_stale_and_the_drive_damps() {
    let _one = ONE_QEMU.lock();
    let (config, kv) = spong1();
    let w = Watchdog { max_measurement_age_ticks: None, max_reference_age_ticks: Some(5), split: false };
    let mut s = Session::start(&config, w, TICK_MS);
    let last = healthy_ticks(&mut s, 20);
    // The host stalls: nothing more arrives, the pipe stays open.
    let out = timer_ticks_until_fault(&mut s, 5, FaultCode::ReferenceStale);
    // Damping only on the last (held) motor speed: −K_v θ̇_m.
    assert_eq!(out.torque_nm, [-(kv * last.motor_velocity_rad_per_s[0])]);
    assert!(out.torque_nm[0] != 0.0);
    // Latched: the next timer tick keeps it.
    assert_eq!(s.timer_tick().fault, out.fault);
    assert!(s.others.is_empty(), "{:?}", s.others);
    s.qemu.stop().unwrap();
}

#[test]
#[ignore = "needs qemu-system-arm and the drive_link firmware: cargo xtask test runs it"]
fn a_killed_host_trips_measurement_stale_and_the_torque_goes_to_zero() {
    let _one = ONE_QEMU.lock();
    let (config, _) = spong1();
    let w = Watchdog { max_measurement_age_ticks: Some(3), max_reference_age_ticks: None, split: false };
    let mut s = Session::start(&config, w, TICK_MS);
    healthy_ticks(&mut s, 20);
    // The host's end of the UART closes (the process died).
    s.qemu.close_input();
    let out = timer_ticks_until_fault(&mut s, 3, FaultCode::MeasurementStale);
    assert_eq!(out.torque_nm, [0.0]);
    assert_eq!(s.timer_tick().torque_nm, [0.0]);
    s.qemu.kill();
}

#[test]
#[ignore = "needs qemu-system-arm and the drive_link firmware: cargo xtask test runs it"]
fn a_corrupt_configuration_mid_run_is_refused_and_the_watchdog_still_trips() {
    let _one = ONE_QEMU.lock();
    let (config, _) = spong1();
    let w = Watchdog { max_measurement_age_ticks: Some(3), max_reference_age_ticks: None, split: false };
    let mut s = Session::start(&config, w, TICK_MS);
    healthy_ticks(&mut s, 10);
    let mut blob = vec![0u8; config_blob_len(1)];
    config.to_blob(&mut blob).unwrap();
    blob[40] ^= 0x10;
    s.qemu.send(Kind::Config, &blob).unwrap();
    let reply = s.qemu.receive(Kind::Rejected).unwrap();
    assert!(
        matches!(
            QemuController::<1>::interpret(reply, Kind::Accepted),
            Err(QemuError::Rejected(Rejection::Blob(BlobError::ChecksumMismatch)))
        ),
        "corrupt blob must be refused"
    );
    // The running controller kept its state; the host sends nothing more.
    timer_ticks_until_fault(&mut s, 3, FaultCode::MeasurementStale);
    // Alive: a good tick is answered (the fault stays latched).
    let (m, r) = sample(50);
    assert_eq!(s.tick(&m, &r).fault, Some(Fault { code: FaultCode::MeasurementStale, joint: 0 }));
    s.qemu.stop().unwrap();
}

fn counter(stderr: &str, name: &str) -> u32 {
    stderr
        .split_whitespace()
        .find_map(|w| w.strip_prefix(&format!("{name}=")))
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{name} not in firmware stderr: {stderr}"))
}

#[test]
#[ignore = "needs qemu-system-arm and the drive_link firmware: cargo xtask test runs it"]
fn a_storm_of_corrupt_frames_ends_in_the_fault_and_the_firmware_survives() {
    let _one = ONE_QEMU.lock();
    let (config, _) = spong1();
    let w = Watchdog { max_measurement_age_ticks: Some(3), max_reference_age_ticks: None, split: false };
    let mut s = Session::start(&config, w, TICK_MS);
    healthy_ticks(&mut s, 10);
    // 900 corrupt frames: checksum flipped, unknown kind (resealed), wrong tick length; garbage
    // without sync bytes between them.
    let (m, r) = sample(3);
    let mut tick = vec![0u8; pil::tick_len(1)];
    pil::encode_tick(&m, &r, &mut tick);
    let mut storm = Vec::new();
    let mut buf = vec![0u8; fw_core::wire::link::MAX_FRAME];
    for i in 0..900u32 {
        let n = match i % 3 {
            0 => {
                let n = fw_core::wire::link::encode_frame(Kind::Tick, &tick, &mut buf).unwrap();
                buf[n - 1] ^= 0x55;
                n
            }
            1 => fw_core::wire::link::encode_frame(Kind::Tick, &tick[..tick.len() - 4], &mut buf).unwrap(),
            _ => {
                let n = fw_core::wire::link::encode_frame(Kind::Tick, &tick, &mut buf).unwrap();
                buf[2] = b'?';
                let crc = fw_core::wire::blob::crc32_update(
                    fw_core::wire::blob::crc32_update(0, &[b'?', tick.len() as u8, 0]),
                    &tick,
                );
                buf[n - 4..n].copy_from_slice(&crc.to_le_bytes());
                n
            }
        };
        storm.extend_from_slice(&buf[..n]);
        storm.extend((0..i % 7).map(|j| (0x11 * (j + 1)) as u8));
    }
    let started = Instant::now();
    s.qemu.send_raw(&storm).unwrap();
    timer_ticks_until_fault(&mut s, 3, FaultCode::MeasurementStale);
    // Alive after the storm: the 900 refusals arrive, then a good tick is answered.
    while s.others.len() < 900 {
        match s.qemu.receive(Kind::LinkError).unwrap() {
            Ok((Kind::Output, payload)) => {
                s.check(payload, "timer tick during the storm");
            }
            other => s.others.push(other),
        }
    }
    let codes: Vec<u8> = s
        .others
        .iter()
        .map(|f| match f {
            Ok((Kind::LinkError, p)) if p.len() == 1 => p[0],
            other => panic!("unexpected frame {other:?}"),
        })
        .collect();
    let count = |e: LinkError| codes.iter().filter(|&&c| c == e as u8).count();
    assert_eq!(
        (count(LinkError::ChecksumMismatch), count(LinkError::BadLength), count(LinkError::UnknownKind)),
        (300, 300, 300)
    );
    let (m, r) = sample(60);
    assert!(s.tick(&m, &r).fault.is_some());
    eprintln!(
        "storm of 900 corrupt frames ({} bytes) absorbed in {:.2} s",
        storm.len(),
        started.elapsed().as_secs_f64()
    );
    let stderr = s.qemu.stop_with_stderr().unwrap();
    assert_eq!(counter(&stderr, "link_errors"), 900);
}

#[test]
#[ignore = "needs qemu-system-arm and the drive_link firmware: cargo xtask test runs it"]
fn a_feedforward_storm_cannot_starve_the_measurement() {
    let _one = ONE_QEMU.lock();
    let (config, _) = spong1();
    let w = Watchdog { max_measurement_age_ticks: Some(3), max_reference_age_ticks: Some(50), split: true };
    let mut qemu = QemuController::<1>::start(&options(TICK_MS), &config).unwrap();
    qemu.send(Kind::Watchdog, &w.encode()).unwrap();
    qemu.expect(Kind::Accepted).unwrap();
    // 200 valid feedforward frames and one tick in one burst: the queue keeps its last slot for
    // the tick's sample, so the tick is answered although most feedforward frames are dropped.
    let mut burst = Vec::new();
    let mut buf = vec![0u8; fw_core::wire::link::MAX_FRAME];
    let mut payload = vec![0u8; feedforward_len(1)];
    for seq in 1..=200u32 {
        let f = FeedforwardFrame::<1> {
            sequence: seq,
            feedforward: FeedforwardOutput {
                motor_angle_desired_rad: [10.0 + seq as f32 * 1e-3],
                motor_velocity_desired_rad_per_s: [0.0],
                torque_nm: [0.0],
                inexact_mask: 0,
            },
        };
        f.encode(&mut payload).unwrap();
        let n = fw_core::wire::link::encode_frame(Kind::Feedforward, &payload, &mut buf).unwrap();
        burst.extend_from_slice(&buf[..n]);
    }
    let (m, r) = sample(0);
    let mut tick = vec![0u8; pil::tick_len(1)];
    pil::encode_tick(&m, &r, &mut tick);
    let n = fw_core::wire::link::encode_frame(Kind::Tick, &tick, &mut buf).unwrap();
    burst.extend_from_slice(&buf[..n]);
    qemu.send_raw(&burst).unwrap();
    let out = pil::decode_output::<1>(&qemu.expect(Kind::Output).unwrap()).unwrap();
    assert_eq!(out.fault, None);
    let held = out.motor_angle_desired_rad[0];
    assert!((10.0..=10.2).contains(&held), "θ_md = {held} is one of the frames");
    let stderr = qemu.stop_with_stderr().unwrap();
    let (accepted, stale, full) =
        (counter(&stderr, "ff_accepted"), counter(&stderr, "ff_stale"), counter(&stderr, "ff_queue_full"));
    assert_eq!(accepted + stale + full, 200, "{stderr}");
    assert!(full > 0, "the storm overflowed the feedforward slots: {stderr}");
    assert_eq!(counter(&stderr, "samples_queue_full"), 0);
    eprintln!("feedforward storm: 200 frames, {accepted} accepted, {full} dropped (queue full), tick answered");
}

/// The deployment split as a [`Stepper`]: a central computer (fw-core's full controller, in
/// process) computes `(θ_md, θ̇_md, u_ff)` every `every` ticks and sends it as a feedforward
/// frame; the drive (the firmware, or its replay) runs the motor feedback every tick.
struct Split<'a, const M: usize> {
    central: Controller<f32, M>,
    every: usize,
    /// No feedforward frames from this tick on (a central computer that stops).
    missing_from: Option<usize>,
    /// At this tick, the previous frame again (late, not newer): must be dropped.
    late_at: Option<usize>,
    k: usize,
    sequence: u32,
    last: Option<FeedforwardFrame<M>>,
    drive: Drive<'a, M>,
    outputs: Vec<u8>,
}

enum Drive<'a, const M: usize> {
    Firmware(&'a mut Session<M>),
    Replay(Controller<f32, M>, LinkInputs<M>),
}

impl<'a, const M: usize> Split<'a, M> {
    fn new(config: &Config<M>, every: usize, drive: Drive<'a, M>) -> Self {
        Split {
            central: config.validate().unwrap(),
            every,
            missing_from: None,
            late_at: None,
            k: 0,
            sequence: 0,
            last: None,
            drive,
            outputs: Vec::new(),
        }
    }

    fn offer(&mut self, f: &FeedforwardFrame<M>) {
        match &mut self.drive {
            Drive::Firmware(s) => s.feedforward(f),
            Drive::Replay(_, inputs) => {
                inputs.offer_feedforward(f);
            }
        }
    }
}

impl<const M: usize> Stepper<M> for Split<'_, M> {
    type Scalar = f32;
    type Error = QemuError;
    fn step(&mut self, m: &Measurement<f32, M>, r: &Reference<f32, M>) -> Result<Output<f32, M>, QemuError> {
        let k = self.k;
        self.k += 1;
        if k.is_multiple_of(self.every) && self.missing_from.is_none_or(|from| k < from) {
            let full = self.central.step(m, r);
            self.sequence += 1;
            let f = FeedforwardFrame {
                sequence: self.sequence,
                feedforward: FeedforwardOutput {
                    motor_angle_desired_rad: full.motor_angle_desired_rad,
                    motor_velocity_desired_rad_per_s: full.motor_velocity_desired_rad_per_s,
                    torque_nm: full.feedforward_torque_nm,
                    inexact_mask: 0,
                },
            };
            if let Some(previous) = self.last.replace(f)
                && self.late_at.is_some_and(|at| at <= k)
            {
                self.late_at = None;
                self.offer(&f);
                self.offer(&previous);
                return self.tick(m, r);
            }
            self.offer(&f);
        }
        self.tick(m, r)
    }
}

impl<const M: usize> Split<'_, M> {
    fn tick(&mut self, m: &Measurement<f32, M>, r: &Reference<f32, M>) -> Result<Output<f32, M>, QemuError> {
        let out = match &mut self.drive {
            Drive::Firmware(s) => s.tick(m, r),
            Drive::Replay(c, inputs) => {
                inputs.sample(m, r);
                inputs.step(c, true)
            }
        };
        self.outputs.extend(bytes(&out));
        Ok(out)
    }
}

fn max_link_error<const M: usize>(trace: &[TraceRow<M>]) -> f64 {
    trace
        .iter()
        .flat_map(|row| (0..M).map(move |i| (row.link_angle_rad[i] - row.link_angle_desired_rad[i]).abs()))
        .fold(0.0, f64::max)
}

/// Run `e` with the split; the firmware's run (if `firmware`) and the replay's must be equal
/// bit for bit. Returns the trace and the outputs.
fn split_run<const M: usize>(
    e: &Experiment<M>,
    watchdog: Watchdog,
    every: usize,
    firmware: bool,
    tweak: impl Fn(&mut Split<'_, M>),
) -> (Vec<TraceRow<M>>, Vec<Output<f32, M>>) {
    let run = |split: &mut Split<'_, M>| {
        closed_loop::run_observed(&e.plant, split, &e.trajectory, &e.timing, &e.sensors, |_| {}, |_, _, _| {})
            .unwrap()
            .0
    };
    let mut config = e.config;
    watchdog.apply(&mut config.supervision);
    let mut replay = Split::new(&e.config, every, Drive::Replay(config.validate().unwrap(), LinkInputs::new()));
    tweak(&mut replay);
    let want_trace = run(&mut replay);
    let outputs: Vec<Output<f32, M>> =
        replay.outputs.chunks(pil::output_len(M)).map(|b| pil::decode_output::<M>(b).unwrap()).collect();
    if firmware {
        let mut session = Session::start(&e.config, watchdog, LOCK_STEP_TICK_MS);
        let mut fw = Split::new(&e.config, every, Drive::Firmware(&mut session));
        tweak(&mut fw);
        let got_trace = run(&mut fw);
        let first = fw
            .outputs
            .chunks(pil::output_len(M))
            .zip(replay.outputs.chunks(pil::output_len(M)))
            .position(|(a, b)| a != b);
        assert_eq!(first, None, "first tick where the firmware and the replay differ");
        assert_eq!(fw.outputs, replay.outputs);
        let bits = |t: &[TraceRow<M>]| -> Vec<u64> {
            t.iter().flat_map(|r| r.link_angle_rad.iter().chain(&r.torque_nm).copied()).map(f64::to_bits).collect()
        };
        assert_eq!(bits(&got_trace), bits(&want_trace));
        drop(fw);
        let stderr = session.qemu.stop_with_stderr().unwrap();
        eprintln!("  firmware: {}", stderr.trim());
    }
    (want_trace, outputs)
}

fn the_split_on<const M: usize>(arm: &str, duration_s: f64) {
    let e = experiment::<M>(arm, duration_s);
    let w = Watchdog { max_measurement_age_ticks: Some(3), max_reference_age_ticks: Some(10), split: true };
    let (full, _) = split_run(&e, w, 1, false, |_| {});
    let (tenth, outs) = split_run(&e, w, 10, true, |_| {});
    assert!(outs.iter().all(|o| o.fault.is_none()));
    let (in_process, _) = closed_loop::run(
        &e.plant,
        &mut e.config.validate::<f32>().unwrap(),
        &e.trajectory,
        &e.timing,
        &e.sensors,
        |_| {},
    )
    .unwrap();
    eprintln!(
        "{arm} (M = {M}), {} ticks: firmware = replay bit for bit; max |e| = {:.3e} rad with FF at full rate, \
         {:.3e} rad at 1/10 rate (in-process full controller {:.3e} rad)",
        tenth.len(),
        max_link_error(&full),
        max_link_error(&tenth),
        max_link_error(&in_process)
    );
}

#[test]
#[ignore = "needs qemu-system-arm and the drive_link firmware: cargo xtask test runs it"]
fn the_deployment_split_at_a_tenth_of_the_tick_rate_equals_its_replay() {
    let _one = ONE_QEMU.lock();
    the_split_on::<1>("spong1", 0.1);
    the_split_on::<2>("planar2", 0.03);
    the_split_on::<6>("puma6", 0.01);
}

#[test]
#[ignore = "needs qemu-system-arm and the drive_link firmware: cargo xtask test runs it"]
fn a_late_frame_is_dropped_and_a_missing_one_is_held_then_faults_42() {
    let _one = ONE_QEMU.lock();
    let e = experiment::<1>("spong1", 0.02);
    let w = Watchdog { max_measurement_age_ticks: Some(3), max_reference_age_ticks: Some(10), split: true };
    // Frames every 10 ticks; at tick 50 the previous frame arrives again after the new one
    // (late: dropped); from tick 100 on none arrive.
    let (_, outs) = split_run(&e, w, 10, true, |s| {
        s.late_at = Some(50);
        s.missing_from = Some(100);
    });
    // The last frame was accepted at tick 90: ticks 90..=100 hold it (age 0..=10), tick 101
    // (age 11 > 10) trips 42 and the drive damps.
    for k in 90..=100 {
        assert_eq!(outs[k].fault, None, "tick {k}");
        assert_eq!(outs[k].motor_angle_desired_rad, outs[90].motor_angle_desired_rad, "held at tick {k}");
    }
    assert_eq!(outs[101].fault, Some(Fault { code: FaultCode::ReferenceStale, joint: 0 }));
    assert_eq!(outs[101].motor_angle_desired_rad, [0.0]);
    // After the late frame the drive still tracks the newer one.
    assert_ne!(outs[55].motor_angle_desired_rad, outs[45].motor_angle_desired_rad);
    eprintln!(
        "late frame at tick 50 dropped; missing frames from tick 100: output held to tick 100 \
         (θ_md = {:.5} rad), fault 42 at tick 101, torque {:.3e} N·m (damping)",
        outs[100].motor_angle_desired_rad[0], outs[101].torque_nm[0]
    );
}
