//! Support for the FPU-less QEMU firmware: instruction-count markers and deterministic inputs,
//! generic over the scalar so the fixed-point step and the soft-float `f32` step are measured on
//! the same ticks (of `board_common::measure`'s configuration).
#![no_std]

use core::sync::atomic::{AtomicU32, Ordering};
use fw_core::{Measurement, Real, Reference};

static MARK_A: AtomicU32 = AtomicU32::new(0);
static MARK_B: AtomicU32 = AtomicU32::new(0);

/// Start of a counted region (see `shared/tools/qemu-insn-count`). thumbv6m has no atomic
/// read-modify-write; a load and a store are enough for a marker.
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn region_start() {
    MARK_A.store(MARK_A.load(Ordering::Relaxed).wrapping_add(1), Ordering::Relaxed);
}

/// End of a counted region.
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn region_end() {
    MARK_B.store(MARK_B.load(Ordering::Relaxed).wrapping_add(3), Ordering::Relaxed);
}

/// Deterministic, varied in-range inputs for tick `k` (a slow motion with a small tracking
/// error), computed in `f64` and converted to `S` outside the counted region.
pub fn inputs<S: Real, const M: usize>(n: &[f64; M], k: u32) -> (Measurement<S, M>, Reference<S, M>) {
    let t = f64::from(k) * 1e-3;
    let phase = |i: usize| t + i as f64;
    // A few terms of the Taylor series are plenty for test inputs and cheap in soft float.
    let sin = |x: f64| x - x * x * x / 6.0 + x * x * x * x * x / 120.0;
    let cos = |x: f64| 1.0 - x * x / 2.0 + x * x * x * x / 24.0;
    let ql: [f64; M] = core::array::from_fn(|i| 0.3 * sin(phase(i) - 3.0));
    let vl: [f64; M] = core::array::from_fn(|i| 0.3 * cos(phase(i) - 3.0));
    let c = |x: [f64; M]| x.map(S::from_f64);
    let m = Measurement {
        link_angle_rad: c(ql),
        link_velocity_rad_per_s: c(vl),
        motor_angle_rad: c(core::array::from_fn(|i| n[i] * ql[i] + 0.01)),
        motor_velocity_rad_per_s: c(core::array::from_fn(|i| n[i] * vl[i])),
    };
    let r = Reference { link_angle_rad: c(ql.map(|q| q + 0.002)), link_velocity_rad_per_s: c(vl) };
    (m, r)
}

/// Panics end the emulation with status 101 (fw-core itself has no panic path: see
/// `boards/no-panic-check`).
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    semihosting::process::exit(101)
}
