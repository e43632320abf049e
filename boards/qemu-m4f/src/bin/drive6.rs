//! A drive-shaped application for the footprint figures: puma6's model compiled in (as exported
//! by host-sim), validated at start-up, FF8 + PD stepped 1,000 times; linked into 128 KiB flash /
//! 32 KiB RAM. Prints the stack high-water marks of validation and of the steps.
#![no_std]
#![no_main]

use board_common::arms::puma6::ARM_MODEL;
use core::hint::black_box;
use cortex_m_rt::entry;
use fw_core::{Controller, FeedforwardSpec};
use qemu_m4f::{config, inputs, paint_stack, stack_high_water_bytes, stack_in_use_bytes};
use semihosting::println;

#[entry]
fn main() -> ! {
    let base = stack_in_use_bytes();
    paint_stack();
    let c: Result<Controller<f32, 6>, _> = config(black_box(ARM_MODEL), FeedforwardSpec::Ff8 { r: None }).validate();
    let validate_stack = stack_high_water_bytes();
    let Ok(mut c) = c else { semihosting::process::exit(1) };
    let frame = stack_in_use_bytes();
    paint_stack();
    let mut acc = 0.0f32;
    for k in 0..1000 {
        let (m, r) = inputs(&ARM_MODEL.gear_ratio, k);
        acc += c.step(&m, &r).torque_nm[0];
    }
    let step_stack = stack_high_water_bytes();
    black_box(acc);
    println!(
        "stack main_frame={frame} validate={} step={} controller={}",
        validate_stack - base,
        step_stack - frame,
        core::mem::size_of::<Controller<f32, 6>>()
    );
    semihosting::process::exit(0)
}
