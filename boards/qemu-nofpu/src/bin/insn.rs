//! Instructions per `step` without an FPU: for each shipped shape (spong1 M=1, planar2 M=2,
//! puma6 M=6) and feedforward (rigid, FF7, FF8), the fixed-point (`Q32`) controller — and for
//! comparison `Q16` (`I16F16`) and the soft-float `f32` controller on spong1 and puma6 — steps
//! between `region_start`/`region_end` on three different warmed-up ticks.
//! Prints one label line per counted region, in order; the counting plugin prints the counts.
//! The first region is empty (marker overhead).
#![no_std]
#![no_main]

use board_common::arms;
use board_common::measure::config;
use core::hint::black_box;
use cortex_m_rt::entry;
use fw_core::{ArmModelSpec, Controller, FeedforwardSpec, Q16, Q32, Real};
use qemu_nofpu::{inputs, region_end, region_start};
use semihosting::println;

fn measure<S: Real, const M: usize>(scalar: &str, name: &str, model: ArmModelSpec<M>) {
    for (label, ff) in [
        ("rigid", FeedforwardSpec::RigidNone),
        ("FF7", FeedforwardSpec::Ff7),
        ("FF8", FeedforwardSpec::Ff8 { r: None }),
    ] {
        let mut c: Controller<S, M> = match config(model, ff).validate() {
            Ok(c) => c,
            Err(e) => {
                // Only the variant: formatting its f64 fields would pull in float printing.
                println!("error {name} {label}: {}", config_error_name(&e));
                semihosting::process::exit(1)
            }
        };
        for k in 0..50 {
            let (m, r) = inputs::<S, M>(&model.gear_ratio, k);
            black_box(c.step(&m, &r));
        }
        for k in [50u32, 400, 777] {
            let (m, r) = black_box(inputs::<S, M>(&model.gear_ratio, k));
            println!("label {name} M={M} {label} {scalar} tick={k}");
            region_start();
            let out = c.step(&m, &r);
            region_end();
            if out.fault.is_some() {
                println!("error {name} {label}: fault {:?}", out.fault);
                semihosting::process::exit(1)
            }
            black_box(out);
        }
    }
}

fn config_error_name(e: &fw_core::ConfigError) -> &'static str {
    use fw_core::ConfigError::*;
    match e {
        OutOfScalarRange { .. } => "out of scalar range",
        BelowScalarResolution { .. } => "below scalar resolution",
        _ => "configuration rejected",
    }
}

#[entry]
fn main() -> ! {
    println!("label empty");
    region_start();
    region_end();
    measure::<Q32, 1>("q32", "spong1", arms::spong1::ARM_MODEL);
    measure::<Q32, 2>("q32", "planar2", arms::planar2::ARM_MODEL);
    measure::<Q32, 6>("q32", "puma6", arms::puma6::ARM_MODEL);
    measure::<Q16, 1>("q16", "spong1", arms::spong1::ARM_MODEL);
    measure::<Q16, 6>("q16", "puma6", arms::puma6::ARM_MODEL);
    measure::<f32, 1>("f32-soft", "spong1", arms::spong1::ARM_MODEL);
    measure::<f32, 6>("f32-soft", "puma6", arms::puma6::ARM_MODEL);
    semihosting::process::exit(0)
}
