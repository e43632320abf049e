//! fw-core on ST's B-G431B-ESC1 (STM32G431CB, 170 MHz Cortex-M4F): wiring only, the control law
//! is fw-core's.
//!
//! - Control tick: TIM6 update interrupt at [`CONTROL_RATE_HZ`] (10 kHz), highest priority.
//! - Motor encoder: TIM4 in quadrature mode on the board's encoder connector J8 (A = PB6,
//!   B = PB7), [`MOTOR_COUNTS_PER_REV`] counts per motor revolution; velocity by a first-order
//!   filtered difference (a drive would use its own observer).
//! - Link-side encoder: optional, behind [`LinkEncoder`]; none is wired on this board, so the
//!   shipped configuration uses FF7 (which needs none).
//! - Torque: handed to the drive's current loop through [`CurrentLoop`]. The FOC current loop
//!   itself (ADC sampling, Park/Clarke, PWM on TIM1) is out of scope: [`UnconnectedCurrentLoop`]
//!   keeps the command and drives nothing.
//! - Setpoints: [`Setpoints`] with a watchdog — a new setpoint must arrive every
//!   [`WATCHDOG_TICKS`] ticks, else the reference freezes at the last angle with zero velocity
//!   (the controller then holds position) and `watchdog_expired` is raised. The transport (UART,
//!   CAN-FD) writes through [`Setpoints::push`]; it is not wired here.
//!
//! Untested without hardware: everything that touches a pin. `cargo xtask test` only builds it.
#![no_std]
#![no_main]

use core::cell::RefCell;
use critical_section::Mutex;
use embassy_stm32::interrupt;
use embassy_stm32::interrupt::{InterruptExt, Priority};
use embassy_stm32::time::Hertz;
use embassy_stm32::timer::low_level::Timer;
use embassy_stm32::timer::qei::{Config as QeiConfig, Qei};
use fw_core::{Controller, FeedforwardSpec, Measurement, Reference};

/// Control rate, Hz.
pub const CONTROL_RATE_HZ: u32 = 10_000;
/// Motor encoder counts per motor revolution (quadrature, ×4).
pub const MOTOR_COUNTS_PER_REV: u32 = 4096;
/// Ticks without a setpoint before the watchdog freezes the reference (50 ms).
pub const WATCHDOG_TICKS: u32 = CONTROL_RATE_HZ / 20;

/// The drive's current loop: turns a motor-side torque command into phase currents.
pub trait CurrentLoop {
    /// Command a motor torque, N·m (already saturated by fw-core).
    fn set_torque_nm(&mut self, torque_nm: f32);
}

/// A current loop that records the command and drives nothing (FOC is out of scope here).
#[derive(Debug, Default)]
pub struct UnconnectedCurrentLoop {
    /// Last command, N·m.
    pub last_torque_nm: f32,
}

impl CurrentLoop for UnconnectedCurrentLoop {
    fn set_torque_nm(&mut self, torque_nm: f32) {
        self.last_torque_nm = torque_nm;
    }
}

/// A link-side angle sensor (after the spring), for FF8.
pub trait LinkEncoder {
    /// `(θ_l, θ̇_l)`, rad and rad/s, or `None` if absent.
    fn read(&mut self) -> Option<(f32, f32)>;
}

/// No link-side sensor.
#[derive(Debug, Default)]
pub struct NoLinkEncoder;

impl LinkEncoder for NoLinkEncoder {
    fn read(&mut self) -> Option<(f32, f32)> {
        None
    }
}

/// The latest setpoint and the watchdog that guards it.
#[derive(Debug)]
pub struct Setpoints {
    reference: Reference<f32, 1>,
    ticks_since_update: u32,
    /// The stream stalled: the reference is frozen at its last angle with zero velocity.
    pub watchdog_expired: bool,
}

impl Setpoints {
    const fn new() -> Self {
        Self {
            reference: Reference { link_angle_rad: [0.0], link_velocity_rad_per_s: [0.0] },
            ticks_since_update: 0,
            watchdog_expired: false,
        }
    }

    /// A new setpoint from the transport.
    pub fn push(&mut self, link_angle_rad: f32, link_velocity_rad_per_s: f32) {
        self.reference =
            Reference { link_angle_rad: [link_angle_rad], link_velocity_rad_per_s: [link_velocity_rad_per_s] };
        self.ticks_since_update = 0;
        self.watchdog_expired = false;
    }

    /// The reference for this tick.
    fn tick(&mut self) -> Reference<f32, 1> {
        self.ticks_since_update = self.ticks_since_update.saturating_add(1);
        if self.ticks_since_update > WATCHDOG_TICKS {
            self.watchdog_expired = true;
            self.reference.link_velocity_rad_per_s = [0.0];
        }
        self.reference
    }
}

struct Drive {
    controller: Controller<f32, 1>,
    encoder: Qei<'static, embassy_stm32::peripherals::TIM4>,
    tick_timer: Timer<'static, embassy_stm32::peripherals::TIM6>,
    last_count: u16,
    motor_turns_counts: i32,
    motor_velocity_rad_per_s: f32,
    current_loop: UnconnectedCurrentLoop,
    link: NoLinkEncoder,
}

static DRIVE: Mutex<RefCell<Option<Drive>>> = Mutex::new(RefCell::new(None));
/// The setpoint stream's landing place (written by the transport, read by the tick).
pub static SETPOINTS: Mutex<RefCell<Setpoints>> = Mutex::new(RefCell::new(Setpoints::new()));

const COUNT_TO_RAD: f32 = core::f32::consts::TAU / MOTOR_COUNTS_PER_REV as f32;
/// Velocity filter: first-order low-pass of the count difference at ~1 kHz.
const VELOCITY_ALPHA: f32 = 0.47;

fn tick(d: &mut Drive) {
    // Motor angle from the 16-bit quadrature counter, unwrapped.
    let count = d.encoder.count();
    let delta = count.wrapping_sub(d.last_count) as i16;
    d.last_count = count;
    d.motor_turns_counts = d.motor_turns_counts.wrapping_add(i32::from(delta));
    let raw_velocity = f32::from(delta) * COUNT_TO_RAD * CONTROL_RATE_HZ as f32;
    d.motor_velocity_rad_per_s += VELOCITY_ALPHA * (raw_velocity - d.motor_velocity_rad_per_s);
    let (link_angle, link_velocity) = d.link.read().unwrap_or((f32::NAN, f32::NAN));
    let measurement = Measurement {
        link_angle_rad: [link_angle],
        link_velocity_rad_per_s: [link_velocity],
        motor_angle_rad: [d.motor_turns_counts as f32 * COUNT_TO_RAD],
        motor_velocity_rad_per_s: [d.motor_velocity_rad_per_s],
    };
    let reference = critical_section::with(|cs| SETPOINTS.borrow_ref_mut(cs).tick());
    let out = d.controller.step(&measurement, &reference);
    d.current_loop.set_torque_nm(out.torque_nm[0]);
}

/// spong1's model (exported by host-sim into board-common), FF7, the demo scenario's gains.
fn drive_config() -> fw_core::Config<1> {
    let model = board_common::arms::spong1::ARM_MODEL;
    fw_core::Config {
        model,
        feedforward: FeedforwardSpec::Ff7,
        position_gain_nm_per_rad: [0.4],
        velocity_feedback: [fw_core::VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.006 }],
        sample_period_s: 1.0 / CONTROL_RATE_HZ as f64,
        limits: fw_core::Limits {
            torque_limit_nm: [0.5],
            link_angle_limit_rad: [3.5],
            link_velocity_limit_rad_per_s: [20.0],
            motor_angle_limit_rad: [model.gear_ratio[0] * 4.5],
            motor_velocity_limit_rad_per_s: [2000.0],
        },
        plant_link_damping_nm_s_per_rad: None,
        supervision: fw_core::Supervision::OFF,
    }
}

#[interrupt]
fn TIM6_DAC() {
    critical_section::with(|cs| {
        if let Some(d) = DRIVE.borrow_ref_mut(cs).as_mut() {
            d.tick_timer.clear_update_interrupt();
            tick(d);
        }
    });
}

#[cortex_m_rt::entry]
fn main() -> ! {
    let p = embassy_stm32::init(embassy_stm32::Config::default());
    // spong1's model as exported by host-sim, validated once at start-up; FF7 needs no link sensor.
    let config = drive_config();
    let Ok(controller) = config.validate::<f32>() else {
        // A rejected configuration never drives the motor.
        loop {
            cortex_m::asm::wfi();
        }
    };
    let encoder = Qei::new(p.TIM4, p.PB6, p.PB7, QeiConfig::default());
    let tick_timer = Timer::new(p.TIM6);
    tick_timer.set_frequency(Hertz(CONTROL_RATE_HZ), embassy_stm32::timer::low_level::RoundTo::Slower);
    tick_timer.enable_update_interrupt(true);
    let last_count = encoder.count();
    critical_section::with(|cs| {
        DRIVE.borrow_ref_mut(cs).replace(Drive {
            controller,
            encoder,
            tick_timer,
            last_count,
            motor_turns_counts: 0,
            motor_velocity_rad_per_s: 0.0,
            current_loop: UnconnectedCurrentLoop::default(),
            link: NoLinkEncoder,
        });
    });
    critical_section::with(|cs| {
        if let Some(d) = DRIVE.borrow_ref(cs).as_ref() {
            d.tick_timer.start();
        }
    });
    interrupt::TIM6_DAC.set_priority(Priority::P0);
    // SAFETY: the handler only touches state behind the critical-section mutex.
    unsafe { interrupt::TIM6_DAC.enable() };
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // Never drive the motor after a panic (fw-core itself has no panic path).
    loop {
        cortex_m::asm::wfi();
    }
}
