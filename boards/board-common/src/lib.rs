//! The concrete controller instances board firmware links.
//!
//! `fw-core` is generic over the joint count and the scalar, so building it alone for a target
//! compiles none of the step. These non-generic, never-inlined entry points monomorphize the
//! step for the shapes we ship (f32; 1, 2 and 6 joints), so a cross build of this crate compiles
//! the real per-tick code for the MCU, and board crates (and, later, instruction counts) have one
//! symbol per shape. [`arms`] holds the shipped arms' models, exported from host-sim; [`pil`]
//! and [`link`] the record formats and the framed link the host and the firmware share.
#![no_std]

pub mod arms;
pub mod link;
pub mod pil;

use fw_core::{Controller, Measurement, Output, Reference};

/// The signature of the instances below, for firmware that picks one by joint count.
pub type StepFn<const M: usize> =
    fn(&mut Controller<f32, M>, &Measurement<f32, M>, &Reference<f32, M>) -> Output<f32, M>;

macro_rules! instance {
    ($name:ident, $m:literal) => {
        /// One control tick of an `f32` controller with this many joints.
        #[inline(never)]
        pub fn $name(
            controller: &mut Controller<f32, $m>,
            measurement: &Measurement<f32, $m>,
            reference: &Reference<f32, $m>,
        ) -> Output<f32, $m> {
            controller.step(measurement, reference)
        }
    };
}

instance!(step_f32_m1, 1);
instance!(step_f32_m2, 2);
instance!(step_f32_m6, 6);
