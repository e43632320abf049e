//! Instructions per `step`: for each shipped shape (spong1 M=1, planar2 M=2, puma6 M=6) and
//! feedforward (FF7, FF8), a warmed-up controller steps between `region_start`/`region_end` on
//! three different inputs. Prints one label line per counted region, in order; the counting
//! plugin prints the counts. The first region is empty (marker overhead).
#![no_std]
#![no_main]

use board_common::arms;
use board_common::measure::config;
use core::hint::black_box;
use cortex_m_rt::entry;
use fw_core::{ArmModelSpec, Controller, FeedforwardSpec};
use qemu_m4f::{inputs, region_end, region_start};
use semihosting::println;

fn measure<const M: usize>(name: &str, model: ArmModelSpec<M>) {
    for (label, ff) in [
        ("rigid", FeedforwardSpec::RigidNone),
        ("FF7", FeedforwardSpec::Ff7),
        ("FF8", FeedforwardSpec::Ff8 { r: None }),
    ] {
        let mut c: Controller<f32, M> = match config(model, ff).validate() {
            Ok(c) => c,
            Err(e) => {
                println!("error {name} {label}: {e}");
                semihosting::process::exit(1)
            }
        };
        for k in 0..50 {
            let (m, r) = inputs(&model.gear_ratio, k);
            black_box(c.step(&m, &r));
        }
        for k in [50u32, 400, 777] {
            let (m, r) = black_box(inputs(&model.gear_ratio, k));
            println!("label {name} M={M} {label} tick={k}");
            region_start();
            let out = c.step(&m, &r);
            region_end();
            black_box(out);
        }
    }
}

#[entry]
fn main() -> ! {
    println!("label empty");
    region_start();
    region_end();
    measure("spong1", arms::spong1::ARM_MODEL);
    measure("planar2", arms::planar2::ARM_MODEL);
    measure("puma6", arms::puma6::ARM_MODEL);
    semihosting::process::exit(0)
}
