//! The concrete controller instances board firmware links.
//!
//! `fw-core` is generic over the joint count and the scalar, so building it alone for a target
//! compiles none of the step. These non-generic, never-inlined entry points monomorphize the
//! step for the shapes we ship (`f32` for FPU parts, the fixed-point [`Q32`] for parts without
//! one; 1, 2 and 6 joints), so a cross build of this crate compiles the real per-tick code for the
//! MCU, and board crates and instruction counts have one symbol per shape. [`arms`] holds the
//! shipped arms' models, exported from host-sim; [`pil`] the firmware's PIL replay loop (the
//! record formats and the framed link the host and the firmware share are
//! [`fw_core::wire`]); [`measure`] the configuration the QEMU figures are measured on;
//! `semihosting` (the feature of that name) the QEMU boards' PIL firmware `main`.
#![no_std]

pub mod arms;
pub mod measure;
pub mod pil;
#[cfg(feature = "semihosting")]
pub mod semihosting;

use fw_core::{Controller, Measurement, Output, Q32, Reference};

/// The signature of the instances below, for firmware that picks one by joint count.
pub type StepFn<const M: usize> =
    fn(&mut Controller<f32, M>, &Measurement<f32, M>, &Reference<f32, M>) -> Output<f32, M>;

macro_rules! instance {
    ($name:ident, $s:ty, $m:literal, $what:literal) => {
        #[doc = concat!("One control tick of ", $what, " controller with this many joints.")]
        #[inline(never)]
        pub fn $name(
            controller: &mut Controller<$s, $m>,
            measurement: &Measurement<$s, $m>,
            reference: &Reference<$s, $m>,
        ) -> Output<$s, $m> {
            controller.step(measurement, reference)
        }
    };
}

instance!(step_f32_m1, f32, 1, "an `f32`");
instance!(step_f32_m2, f32, 2, "an `f32`");
instance!(step_f32_m6, f32, 6, "an `f32`");
instance!(step_q32_m1, Q32, 1, "a fixed-point (`I32F32`)");
instance!(step_q32_m2, Q32, 2, "a fixed-point (`I32F32`)");
instance!(step_q32_m6, Q32, 6, "a fixed-point (`I32F32`)");
