//! Support for the FPU-less QEMU firmware: instruction-count markers, the measured controller
//! configuration and deterministic inputs, generic over the scalar so the fixed-point step and
//! the soft-float `f32` step are measured on the same ticks.
#![no_std]

use core::sync::atomic::{AtomicU32, Ordering};
use fw_core::{ArmModelSpec, Config, FeedforwardSpec, Limits, Measurement, Real, Reference, VelocityFeedbackSpec};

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

/// The configuration measured for an arm, the same as `boards/qemu-m4f` measures in `f32`: its
/// exported model, `ff`, `K_p = 1`, static `K_v = 0.01`, 10 kHz.
pub fn config<const M: usize>(model: ArmModelSpec<M>, ff: FeedforwardSpec<M>) -> Config<M> {
    let n = model.gear_ratio;
    Config {
        model,
        feedforward: ff,
        position_gain_nm_per_rad: [1.0; M],
        velocity_feedback: [VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.01 }; M],
        sample_period_s: 1e-4,
        limits: Limits {
            torque_limit_nm: [3.0; M],
            link_angle_limit_rad: [6.3; M],
            link_velocity_limit_rad_per_s: [20.0; M],
            motor_angle_limit_rad: core::array::from_fn(|i| n[i] * 7.3),
            motor_velocity_limit_rad_per_s: core::array::from_fn(|i| n[i] * 40.0),
        },
        plant_link_damping_nm_s_per_rad: None,
    }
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
