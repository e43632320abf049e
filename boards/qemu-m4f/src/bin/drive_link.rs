//! The drive side of the link: a UART receive path and a timer-driven control tick, as a drive
//! would run them, over `fw_core::wire::link` frames.
//!
//! - Receive path (the main loop, UART0 polled): parses frames; `Tick` (measurement +
//!   reference) and `Feedforward` frames are decoded here and handed to the control tick through
//!   a lock-free `heapless::spsc` queue of 8 slots, of which the last is kept for a tick's
//!   measurement sample (a feedforward storm cannot starve the measurement). `Config`, `Watchdog`
//!   and `Stop` are handled here; a corrupt or refused configuration leaves the running
//!   controller as it was.
//! - Control tick (the SysTick exception): drains the queue into the held inputs
//!   (`fw_core::wire::drive::LinkInputs`: the hold rule and the ages) and steps the controller.
//!   A `Tick` frame pends it at once and restarts the timer; without one, the timer fires every
//!   `tick_ms` (`-append tick_ms=N`, default 300: QEMU's SysTick runs on host time) and the tick
//!   runs on the held sample, one tick older, so a host that stops or dies reaches the watchdog's
//!   fault and the safe torque within the configured number of ticks. The timer runs from the
//!   first `Tick` after a configuration. Every tick answers with an `Output` frame.
//!
//! `-append mode=insn` runs the instruction-count harness instead (receive path per frame, the
//! queue hand-off, on in-memory frames; no UART, no timer). Exit status: 0 after `Stop`, 2 bad
//! command line, 3 link closed, 101 panic. At `Stop` the counters go to semihosting stderr.
#![no_std]
#![no_main]

use core::cell::RefCell;
use core::hint::black_box;
use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m::interrupt::{self, Mutex};
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{SCB, SYST};
use cortex_m_rt::{entry, exception};
use fw_core::wire::blob::config_joint_count;
use fw_core::wire::drive::LinkInputs;
use fw_core::wire::link::{self, ByteLink, FeedforwardFrame, Kind, LinkError, Rejection, Watchdog};
use fw_core::wire::pil;
use fw_core::{Config, Controller, Measurement, Reference};
use heapless::spsc::{Consumer, Producer, Queue};
use qemu_m4f::link_io::Uart0;
use qemu_m4f::{region_end, region_start};

/// Joint counts built in, bit `m − 1` (announced in `Ready`).
const JOINT_MASK: u8 = 0b10_0011;
/// The largest shape built in: queue messages carry this many joints.
const MAX_M: usize = 6;
/// heapless 0.8's queue holds `N − 1`: 8 slots.
const QUEUE_N: usize = 9;
/// Slots a feedforward frame may fill: all but the last.
const FEEDFORWARD_SLOTS: usize = QUEUE_N - 2;
/// Largest frame this firmware sends.
const TX_FRAME_BYTES: usize = link::HEADER_BYTES + pil::output_len(MAX_M) + 4;
/// SysTick's reference clock on mps2-an386 (QEMU): 1 MHz.
const REFCLK_HZ: u32 = 1_000_000;

/// What the receive path hands to the control tick (widened to [`MAX_M`] joints).
#[derive(Clone, Copy, Debug)]
enum Msg {
    Sample(Measurement<f32, MAX_M>, Reference<f32, MAX_M>),
    Feedforward(FeedforwardFrame<MAX_M>),
}

type LinkQueue = Queue<Msg, QUEUE_N>;

/// One shape's controller and held inputs.
struct Drive<const M: usize> {
    controller: Controller<f32, M>,
    inputs: LinkInputs<M>,
}

#[allow(clippy::large_enum_variant)]
enum Active {
    Idle,
    M1(Drive<1>),
    M2(Drive<2>),
    M6(Drive<6>),
}

/// The control tick's state, shared with the receive path only to install a configuration.
struct Tick {
    active: Active,
    split: bool,
    /// The timer runs from the first sample after a configuration.
    armed: bool,
    consumer: Consumer<'static, Msg, QUEUE_N>,
}

static TICK: Mutex<RefCell<Option<Tick>>> = Mutex::new(RefCell::new(None));
/// Frames dropped because the queue was full (feedforward: its slots; samples: every slot).
static FEEDFORWARD_QUEUE_FULL: AtomicU32 = AtomicU32::new(0);
static SAMPLES_QUEUE_FULL: AtomicU32 = AtomicU32::new(0);
static LINK_ERRORS: AtomicU32 = AtomicU32::new(0);
static TIMER_TICKS: AtomicU32 = AtomicU32::new(0);

fn exit(status: i32) -> ! {
    semihosting::process::exit(status)
}

fn narrow<const M: usize>(a: &[f32; MAX_M]) -> [f32; M] {
    core::array::from_fn(|i| a.get(i).copied().unwrap_or(0.0))
}

fn widen<const M: usize>(a: &[f32; M]) -> [f32; MAX_M] {
    core::array::from_fn(|i| a.get(i).copied().unwrap_or(0.0))
}

/// Frames go out whole: from the control tick, or from the receive path with the tick held off.
/// (`Uart0::init` only re-writes the enable bits.)
fn send_raw(kind: Kind, payload: &[u8]) {
    let mut frame = [0u8; TX_FRAME_BYTES];
    if let Ok(n) = link::encode_frame(kind, payload, &mut frame)
        && Uart0::init().write_all(frame.get(..n).unwrap_or(&[])).is_err()
    {
        exit(3)
    }
}

fn send(kind: Kind, payload: &[u8]) {
    interrupt::free(|_| send_raw(kind, payload));
}

impl<const M: usize> Drive<M> {
    fn take(&mut self, msg: &Msg) {
        match msg {
            Msg::Sample(m, r) => {
                let m = Measurement {
                    link_angle_rad: narrow(&m.link_angle_rad),
                    link_velocity_rad_per_s: narrow(&m.link_velocity_rad_per_s),
                    motor_angle_rad: narrow(&m.motor_angle_rad),
                    motor_velocity_rad_per_s: narrow(&m.motor_velocity_rad_per_s),
                };
                let r = Reference {
                    link_angle_rad: narrow(&r.link_angle_rad),
                    link_velocity_rad_per_s: narrow(&r.link_velocity_rad_per_s),
                };
                self.inputs.sample(&m, &r);
            }
            Msg::Feedforward(f) => {
                let ff = &f.feedforward;
                let frame = FeedforwardFrame::<M> {
                    sequence: f.sequence,
                    feedforward: fw_core::feedforward::FeedforwardOutput {
                        motor_angle_desired_rad: narrow(&ff.motor_angle_desired_rad),
                        motor_velocity_desired_rad_per_s: narrow(&ff.motor_velocity_desired_rad_per_s),
                        torque_nm: narrow(&ff.torque_nm),
                        inexact_mask: 0,
                    },
                };
                self.inputs.offer_feedforward(&frame);
            }
        }
    }

    fn step(&mut self, split: bool) {
        let out = self.inputs.step(&mut self.controller, split);
        let mut record = [0u8; pil::output_len(MAX_M)];
        let record = record.get_mut(..pil::output_len(M)).unwrap_or(&mut []);
        pil::encode_output(&out, record);
        send_raw(Kind::Output, record);
    }
}

/// SysTick's counter wrapped since the last read (COUNTFLAG, cleared by the read): a real
/// timeout, not a tick pended by the receive path.
fn timer_wrapped() -> bool {
    // SAFETY: a read of the always-present SysTick CSR; only this exception reads it.
    unsafe { (*SYST::PTR).csr.read() & (1 << 16) != 0 }
}

/// Restart the countdown (a tick just ran on a fresh sample) and drop a timeout pended meanwhile.
fn restart_timer() {
    // SAFETY: any write to SysTick CVR clears it and COUNTFLAG; the reload value is kept.
    unsafe { (*SYST::PTR).cvr.write(0) };
    SCB::clear_pendst();
}

/// The control tick.
fn control_tick(t: &mut Tick) {
    let timed_out = timer_wrapped();
    let mut fresh = false;
    while let Some(msg) = t.consumer.dequeue() {
        fresh |= matches!(msg, Msg::Sample(..));
        match &mut t.active {
            Active::Idle => {}
            Active::M1(d) => d.take(&msg),
            Active::M2(d) => d.take(&msg),
            Active::M6(d) => d.take(&msg),
        }
    }
    if !(fresh || (timed_out && t.armed)) {
        return;
    }
    t.armed = true;
    if !fresh {
        TIMER_TICKS.fetch_add(1, Ordering::Relaxed);
    }
    let split = t.split;
    match &mut t.active {
        Active::Idle => {}
        Active::M1(d) => d.step(split),
        Active::M2(d) => d.step(split),
        Active::M6(d) => d.step(split),
    }
    if fresh {
        restart_timer();
    }
}

#[exception]
fn SysTick() {
    interrupt::free(|cs| {
        if let Some(t) = TICK.borrow(cs).borrow_mut().as_mut() {
            control_tick(t);
        }
    });
}

fn decode_sample<const M: usize>(payload: &[u8]) -> Result<Msg, LinkError> {
    if payload.len() != pil::tick_len(M) {
        return Err(LinkError::BadLength);
    }
    let (m, r) = pil::decode_tick::<M>(payload).map_err(|_| LinkError::BadLength)?;
    Ok(Msg::Sample(
        Measurement {
            link_angle_rad: widen(&m.link_angle_rad),
            link_velocity_rad_per_s: widen(&m.link_velocity_rad_per_s),
            motor_angle_rad: widen(&m.motor_angle_rad),
            motor_velocity_rad_per_s: widen(&m.motor_velocity_rad_per_s),
        },
        Reference {
            link_angle_rad: widen(&r.link_angle_rad),
            link_velocity_rad_per_s: widen(&r.link_velocity_rad_per_s),
        },
    ))
}

fn decode_feedforward<const M: usize>(payload: &[u8]) -> Result<Msg, LinkError> {
    let f = FeedforwardFrame::<M>::decode(payload)?;
    let ff = &f.feedforward;
    Ok(Msg::Feedforward(FeedforwardFrame {
        sequence: f.sequence,
        feedforward: fw_core::feedforward::FeedforwardOutput {
            motor_angle_desired_rad: widen(&ff.motor_angle_desired_rad),
            motor_velocity_desired_rad_per_s: widen(&ff.motor_velocity_desired_rad_per_s),
            torque_nm: widen(&ff.torque_nm),
            inexact_mask: 0,
        },
    }))
}

/// The receive path of a data frame (`Tick` or `Feedforward`) for `joints`: decode it and hand
/// it to the control tick. `Ok(true)`: a sample was queued (pend the tick).
#[inline(never)]
fn receive(
    producer: &mut Producer<'_, Msg, QUEUE_N>,
    joints: u8,
    kind: Kind,
    payload: &[u8],
) -> Result<bool, LinkError> {
    let msg = match (kind, joints) {
        (_, 0) => return Err(LinkError::NotConfigured),
        (Kind::Tick, 1) => decode_sample::<1>(payload)?,
        (Kind::Tick, 2) => decode_sample::<2>(payload)?,
        (Kind::Tick, _) => decode_sample::<6>(payload)?,
        (_, 1) => decode_feedforward::<1>(payload)?,
        (_, 2) => decode_feedforward::<2>(payload)?,
        (_, _) => decode_feedforward::<6>(payload)?,
    };
    let sample = matches!(msg, Msg::Sample(..));
    if !sample && producer.len() >= FEEDFORWARD_SLOTS {
        FEEDFORWARD_QUEUE_FULL.fetch_add(1, Ordering::Relaxed);
        return Ok(false);
    }
    if producer.enqueue(msg).is_err() {
        SAMPLES_QUEUE_FULL.fetch_add(1, Ordering::Relaxed);
    }
    Ok(sample)
}

fn build<const M: usize>(blob: &[u8], watchdog: Option<&Watchdog>) -> Result<Drive<M>, Rejection> {
    let mut config = Config::<M>::from_blob(blob).map_err(Rejection::Blob)?;
    if let Some(w) = watchdog {
        w.apply(&mut config.supervision);
    }
    let controller = config.validate().map_err(Rejection::Config)?;
    Ok(Drive { controller, inputs: LinkInputs::new() })
}

fn configure(blob: &[u8], watchdog: Option<&Watchdog>) -> Result<(Active, u8), Rejection> {
    let joints = config_joint_count(blob).map_err(Rejection::Blob)?;
    let active = match joints {
        1 => Active::M1(build(blob, watchdog)?),
        2 => Active::M2(build(blob, watchdog)?),
        6 => Active::M6(build(blob, watchdog)?),
        _ => return Err(Rejection::JointCountNotBuilt { joints }),
    };
    Ok((active, joints))
}

/// Hand a new controller to the control tick (queued frames of the old one are dropped).
fn install(active: Active, split: bool) {
    interrupt::free(|cs| {
        if let Some(t) = TICK.borrow(cs).borrow_mut().as_mut() {
            while t.consumer.dequeue().is_some() {}
            t.active = active;
            t.split = split;
            t.armed = false;
        }
    });
}

fn report_counters() {
    let (accepted, stale) = interrupt::free(|cs| match TICK.borrow(cs).borrow().as_ref().map(|t| &t.active) {
        Some(Active::M1(d)) => (d.inputs.feedforward_accepted, d.inputs.feedforward_stale),
        Some(Active::M2(d)) => (d.inputs.feedforward_accepted, d.inputs.feedforward_stale),
        Some(Active::M6(d)) => (d.inputs.feedforward_accepted, d.inputs.feedforward_stale),
        _ => (0, 0),
    });
    semihosting::eprintln!(
        "drive_link: ff_accepted={accepted} ff_stale={stale} ff_queue_full={} samples_queue_full={} link_errors={} timer_ticks={}",
        FEEDFORWARD_QUEUE_FULL.load(Ordering::Relaxed),
        SAMPLES_QUEUE_FULL.load(Ordering::Relaxed),
        LINK_ERRORS.load(Ordering::Relaxed),
        TIMER_TICKS.load(Ordering::Relaxed),
    );
}

fn link_error(e: LinkError) {
    LINK_ERRORS.fetch_add(1, Ordering::Relaxed);
    send(Kind::LinkError, &[e as u8]);
}

fn serve(mut uart: Uart0, mut producer: Producer<'static, Msg, QUEUE_N>) -> ! {
    send(Kind::Ready, &[link::PROTOCOL_VERSION, JOINT_MASK]);
    let mut buf = [0u8; link::MAX_PAYLOAD];
    // The last accepted configuration, which a `Watchdog` frame re-validates with its limits.
    let mut blob = [0u8; link::MAX_PAYLOAD];
    let mut blob_len = 0usize;
    let mut joints = 0u8;
    loop {
        let header = match link::read_frame(|b| uart.read_exact(b), &mut buf) {
            Err(_) => exit(3),
            Ok(Err(e)) => {
                link_error(e);
                continue;
            }
            Ok(Ok(h)) => h,
        };
        let payload = buf.get(..header.len).unwrap_or(&[]);
        match header.kind {
            Kind::Tick | Kind::Feedforward => match receive(&mut producer, joints, header.kind, payload) {
                Ok(true) => SCB::set_pendst(),
                Ok(false) => {}
                Err(e) => link_error(e),
            },
            Kind::Config => match configure(payload, None) {
                Ok((active, m)) => {
                    install(active, false);
                    joints = m;
                    blob_len = payload.len();
                    if let (Some(dst), Some(src)) = (blob.get_mut(..blob_len), payload.get(..blob_len)) {
                        dst.copy_from_slice(src);
                    }
                    send(Kind::Accepted, &[m]);
                }
                Err(rejection) => send(Kind::Rejected, &rejection.encode()),
            },
            Kind::Watchdog => match Watchdog::decode(payload) {
                Err(e) => link_error(e),
                Ok(_) if blob_len == 0 => link_error(LinkError::NotConfigured),
                Ok(w) => match configure(blob.get(..blob_len).unwrap_or(&[]), Some(&w)) {
                    Ok((active, m)) => {
                        install(active, w.split);
                        send(Kind::Accepted, &[m]);
                    }
                    Err(rejection) => send(Kind::Rejected, &rejection.encode()),
                },
            },
            Kind::Stop => {
                report_counters();
                exit(0)
            }
            Kind::Ready | Kind::Accepted | Kind::Rejected | Kind::Output | Kind::LinkError => {
                link_error(LinkError::UnexpectedKind)
            }
        }
    }
}

/// An in-memory byte stream for the instruction counts.
struct Memory<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Memory<'_> {
    fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), ()> {
        let src = self.bytes.get(self.at..self.at + buf.len()).ok_or(())?;
        buf.copy_from_slice(src);
        self.at += buf.len();
        Ok(())
    }
}

/// Count the receive path (frame read + decode + hand-off) of a `Tick` and a `Feedforward` frame
/// for `M` joints, and the hand-off alone (enqueue + dequeue of one message).
fn count<const M: usize>(name: &str) {
    let mut queue = LinkQueue::new();
    let (mut producer, mut consumer) = queue.split();
    let (m, r) = qemu_m4f::inputs::<M>(&[100.0; M], 77);
    let mut tick = [0u8; pil::tick_len(MAX_M)];
    let tick = tick.get_mut(..pil::tick_len(M)).unwrap_or(&mut []);
    pil::encode_tick(&m, &r, tick);
    let ff = FeedforwardFrame::<M> {
        sequence: 7,
        feedforward: fw_core::feedforward::FeedforwardOutput {
            motor_angle_desired_rad: m.motor_angle_rad,
            motor_velocity_desired_rad_per_s: m.motor_velocity_rad_per_s,
            torque_nm: r.link_angle_rad,
            inexact_mask: 0,
        },
    };
    let mut ff_payload = [0u8; link::feedforward_len(MAX_M)];
    let ff_len = ff.encode(&mut ff_payload).unwrap_or(0);
    let mut frames = [0u8; 2 * link::MAX_FRAME];
    let mut n = link::encode_frame(Kind::Tick, tick, &mut frames).unwrap_or(0);
    let at_ff = n;
    n += link::encode_frame(
        Kind::Feedforward,
        ff_payload.get(..ff_len).unwrap_or(&[]),
        frames.get_mut(n..).unwrap_or(&mut []),
    )
    .unwrap_or(0);
    let mut buf = [0u8; link::MAX_PAYLOAD];
    for (label, start) in [("tick frame", 0), ("feedforward frame", at_ff)] {
        for k in 0..3 {
            let mut input = Memory { bytes: black_box(frames.get(..n).unwrap_or(&[])), at: start };
            semihosting::println!("label {name} M={M} receive {label} tick={k}");
            region_start();
            if let Ok(Ok(h)) = link::read_frame(|b| input.read_exact(b), &mut buf) {
                black_box(receive(&mut producer, M as u8, h.kind, buf.get(..h.len).unwrap_or(&[])).ok());
            }
            region_end();
            black_box(consumer.dequeue());
        }
    }
    for (label, msg) in [
        ("hand-off sample", decode_sample::<M>(tick)),
        ("hand-off feedforward", decode_feedforward::<M>(ff_payload.get(..ff_len).unwrap_or(&[]))),
    ] {
        let Ok(msg) = msg else { exit(1) };
        for k in 0..3 {
            let msg = black_box(msg);
            semihosting::println!("label {name} M={M} {label} tick={k}");
            region_start();
            black_box(producer.enqueue(msg).is_ok());
            black_box(consumer.dequeue());
            region_end();
        }
    }
}

fn insn() -> ! {
    semihosting::println!("label empty");
    region_start();
    region_end();
    count::<1>("spong1");
    count::<6>("puma6");
    exit(0)
}

#[entry]
fn main() -> ! {
    let Ok(args) = semihosting::experimental::env::args::<128>() else { exit(2) };
    let mut tick_ms = 300u32;
    let mut bench = false;
    for arg in &args {
        match arg {
            Ok("mode=insn") => bench = true,
            Ok(a) if a.starts_with("tick_ms=") => match a.trim_start_matches("tick_ms=").parse::<u32>() {
                Ok(ms @ 1..=16_000) => tick_ms = ms,
                _ => {
                    semihosting::eprintln!("drive_link: tick_ms must be 1..=16000");
                    exit(2)
                }
            },
            _ => {}
        }
    }
    if bench {
        insn()
    }
    let Some(queue) = cortex_m::singleton!(: LinkQueue = Queue::new()) else { exit(1) };
    let (producer, consumer) = queue.split();
    interrupt::free(|cs| {
        TICK.borrow(cs).replace(Some(Tick { active: Active::Idle, split: false, armed: false, consumer }));
    });
    let Some(mut p) = cortex_m::Peripherals::take() else { exit(1) };
    let uart = Uart0::init();
    p.SYST.set_clock_source(SystClkSource::External);
    p.SYST.set_reload(tick_ms * (REFCLK_HZ / 1000) - 1);
    p.SYST.clear_current();
    p.SYST.enable_interrupt();
    p.SYST.enable_counter();
    serve(uart, producer)
}
