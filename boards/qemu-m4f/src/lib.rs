//! Support shared by the QEMU firmware binaries: instruction-count markers, stack painting, the
//! drive-shaped application, and the byte links of the lock-step closed loop.
//!
//! The unsafe code here is the firmware's, not fw-core's: reading and writing the stack region
//! for the high-water mark, exporting unmangled marker symbols, and the UART's registers.
#![no_std]

use board_common::measure::config;
use core::sync::atomic::{AtomicU32, Ordering};
use fw_core::{ArmModelSpec, Controller, FeedforwardSpec};

static MARK_A: AtomicU32 = AtomicU32::new(0);
static MARK_B: AtomicU32 = AtomicU32::new(0);

/// Start of a counted region (see `shared/tools/qemu-insn-count`).
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn region_start() {
    MARK_A.fetch_add(1, Ordering::Relaxed);
}

/// End of a counted region.
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn region_end() {
    MARK_B.fetch_add(3, Ordering::Relaxed);
}

/// Bottom of RAM: flip-link places the stack there, growing down towards it.
const RAM_ORIGIN: usize = 0x2000_0000;
const PAINT: u32 = 0xA5A5_5A5A;

/// Fill the unused stack (from the bottom of RAM to a little below the current stack pointer)
/// with a pattern.
#[inline(never)]
pub fn paint_stack() {
    let sp = cortex_m::register::msp::read() as usize;
    let mut p = RAM_ORIGIN;
    while p + 256 < sp {
        // SAFETY: [RAM_ORIGIN, sp − 256) is the unused part of the stack (flip-link layout), word aligned.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// Bytes between the initial stack pointer and the current one (the caller's frames).
#[inline(always)]
pub fn stack_in_use_bytes() -> usize {
    unsafe extern "C" {
        static _stack_start: u32;
    }
    core::ptr::addr_of!(_stack_start) as usize - cortex_m::register::msp::read() as usize
}

/// Bytes of stack ever used since [`paint_stack`]: distance from the initial stack pointer to
/// the lowest word that lost the pattern.
pub fn stack_high_water_bytes() -> usize {
    unsafe extern "C" {
        static _stack_start: u32;
    }
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let mut p = RAM_ORIGIN;
    // SAFETY: reads of the painted stack region.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

/// Deterministic, varied in-range inputs for tick `k` (a slow motion with a small tracking error).
pub fn inputs<const M: usize>(n: &[f64; M], k: u32) -> (fw_core::Measurement<f32, M>, fw_core::Reference<f32, M>) {
    let t = k as f32 * 1e-3;
    let ql: [f32; M] = core::array::from_fn(|i| 0.3 * fw_core::scalar::sin_cos_f32(t + i as f32).0);
    let vl: [f32; M] = core::array::from_fn(|i| 0.3 * fw_core::scalar::sin_cos_f32(t + i as f32).1);
    let m = fw_core::Measurement {
        link_angle_rad: ql,
        link_velocity_rad_per_s: vl,
        motor_angle_rad: core::array::from_fn(|i| n[i] as f32 * ql[i] + 0.01),
        motor_velocity_rad_per_s: core::array::from_fn(|i| n[i] as f32 * vl[i]),
    };
    let r = fw_core::Reference { link_angle_rad: core::array::from_fn(|i| ql[i] + 0.002), link_velocity_rad_per_s: vl };
    (m, r)
}

/// Panics end the emulation with status 101 (fw-core itself has no panic path: see
/// `boards/no-panic-check`).
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    semihosting::process::exit(101)
}

/// The drive-shaped application: `model` validated at start-up (FF8 + PD), stepped 1,000 times;
/// prints the stack high-water marks of validation and of the steps, and the controller's size.
pub fn drive_app<const M: usize>(model: ArmModelSpec<M>) -> ! {
    use core::hint::black_box;
    let base = stack_in_use_bytes();
    paint_stack();
    let c: Result<Controller<f32, M>, _> = config(black_box(model), FeedforwardSpec::Ff8 { r: None }).validate();
    let validate_stack = stack_high_water_bytes();
    let Ok(mut c) = c else { semihosting::process::exit(1) };
    let frame = stack_in_use_bytes();
    paint_stack();
    let mut acc = 0.0f32;
    for k in 0..1000 {
        let (m, r) = inputs(&model.gear_ratio, k);
        acc += c.step(&m, &r).torque_nm[0];
    }
    let step_stack = stack_high_water_bytes();
    black_box(acc);
    semihosting::println!(
        "stack main_frame={frame} validate={} step={} controller={}",
        validate_stack - base,
        step_stack - frame,
        core::mem::size_of::<Controller<f32, M>>()
    );
    semihosting::process::exit(0)
}

/// The two byte streams the lock-step closed loop runs over (`fw_core::wire::link` frames).
pub mod link_io {
    use fw_core::wire::link::ByteLink;
    use semihosting::fs::File;
    use semihosting::io::{Read, Write};

    /// The stream is gone (host closed it, or an I/O error): nothing left to serve.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub struct Closed;

    /// Two named pipes in QEMU's working directory, opened with semihosting file calls: one
    /// host read/write per message part, so ~30k round trips/s.
    #[derive(Debug)]
    pub struct SemihostingPipes {
        rx: File,
        tx: File,
    }

    impl SemihostingPipes {
        /// Host → firmware pipe.
        pub const TO_FIRMWARE: &core::ffi::CStr = c"to_firmware";
        /// Firmware → host pipe.
        pub const FROM_FIRMWARE: &core::ffi::CStr = c"from_firmware";

        /// Open both pipes, host → firmware first (the host opens them in the same order).
        pub fn open() -> Result<Self, Closed> {
            let rx = File::open(Self::TO_FIRMWARE).map_err(|_| Closed)?;
            let tx = File::create(Self::FROM_FIRMWARE).map_err(|_| Closed)?;
            Ok(Self { rx, tx })
        }
    }

    impl ByteLink for SemihostingPipes {
        type Error = Closed;
        fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), Closed> {
            self.rx.read_exact(buf).map_err(|_| Closed)
        }
        fn write_all(&mut self, buf: &[u8]) -> Result<(), Closed> {
            self.tx.write_all(buf).map_err(|_| Closed)
        }
    }

    /// mps2-an386's CMSDK APB UART0 (QEMU `-serial`), polled. QEMU's model holds one received
    /// byte and the host side delivers one per main-loop iteration: ~10 kB/s.
    #[derive(Debug)]
    pub struct Uart0(());

    const UART0: usize = 0x4000_4000;
    const DATA: usize = UART0;
    const STATE: usize = UART0 + 0x4;
    const CTRL: usize = UART0 + 0x8;
    const BAUDDIV: usize = UART0 + 0x10;
    const STATE_TX_FULL: u32 = 1 << 0;
    const STATE_RX_FULL: u32 = 1 << 1;
    const CTRL_TX_RX_ENABLE: u32 = 0b11;

    fn read(addr: usize) -> u32 {
        // SAFETY: a documented, always-mapped UART0 register of mps2-an386, word aligned.
        unsafe { core::ptr::read_volatile(addr as *const u32) }
    }

    fn write(addr: usize, value: u32) {
        // SAFETY: as in `read`.
        unsafe { core::ptr::write_volatile(addr as *mut u32, value) }
    }

    impl Uart0 {
        /// Enable transmitter and receiver (the baud divisor must be at least 16 for QEMU's
        /// model to accept it; it does not pace the bytes).
        pub fn init() -> Self {
            write(BAUDDIV, 16);
            write(CTRL, CTRL_TX_RX_ENABLE);
            Self(())
        }
    }

    impl ByteLink for Uart0 {
        type Error = Closed;
        fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), Closed> {
            for b in buf {
                while read(STATE) & STATE_RX_FULL == 0 {}
                *b = read(DATA) as u8;
            }
            Ok(())
        }
        fn write_all(&mut self, buf: &[u8]) -> Result<(), Closed> {
            for &b in buf {
                while read(STATE) & STATE_TX_FULL != 0 {}
                write(DATA, u32::from(b));
            }
            Ok(())
        }
    }
}
