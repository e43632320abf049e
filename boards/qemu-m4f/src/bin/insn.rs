//! Instructions per `step`: for each shipped shape (spong1 M=1, planar2 M=2, puma6 M=6) and
//! feedforward (FF7, FF8), a warmed-up controller steps between `region_start`/`region_end` on
//! three different inputs. Prints one label line per counted region, in order; the counting
//! plugin prints the counts. The first region is empty (marker overhead). Rows `FF7+sup` and
//! `FF8+sup` step the same controller with every supervision monitor and the slew limit on
//! (`board_common::measure::supervised`, through `step_with_age`): what docs/faults.md costs.
#![no_std]
#![no_main]

use board_common::arms;
use board_common::measure::{config, supervised};
use core::hint::black_box;
use cortex_m_rt::entry;
use fw_core::{ArmModelSpec, Config, Controller, FeedforwardSpec, InputAge, Measurement, Output, Reference};
use qemu_m4f::{inputs, region_end, region_start};
use semihosting::println;

/// Warm `c` up with 50 ticks, then count `step` on three different inputs.
fn count<const M: usize, F>(name: &str, label: &str, n: &[f64; M], mut c: Controller<f32, M>, mut step: F)
where
    F: FnMut(&mut Controller<f32, M>, &Measurement<f32, M>, &Reference<f32, M>) -> Output<f32, M>,
{
    for k in 0..50 {
        let (m, r) = inputs(n, k);
        black_box(step(&mut c, &m, &r));
    }
    for k in [50u32, 400, 777] {
        let (m, r) = black_box(inputs(n, k));
        println!("label {name} M={M} {label} tick={k}");
        region_start();
        let out = step(&mut c, &m, &r);
        region_end();
        black_box(out);
    }
}

fn measure<const M: usize>(name: &str, model: ArmModelSpec<M>) {
    type Build<const M: usize> = fn(ArmModelSpec<M>, FeedforwardSpec<M>) -> Config<M>;
    let rows: [(&str, FeedforwardSpec<M>, Build<M>); 5] = [
        ("rigid", FeedforwardSpec::RigidNone, config),
        ("FF7", FeedforwardSpec::Ff7, config),
        ("FF8", FeedforwardSpec::Ff8 { r: None }, config),
        ("FF7+sup", FeedforwardSpec::Ff7, supervised),
        ("FF8+sup", FeedforwardSpec::Ff8 { r: None }, supervised),
    ];
    let age = black_box(InputAge { measurement_ticks: 1, reference_ticks: 3 });
    for (label, ff, build) in rows {
        let c: Controller<f32, M> = match build(model, ff).validate() {
            Ok(c) => c,
            Err(e) => {
                println!("error {name} {label}: {e}");
                semihosting::process::exit(1)
            }
        };
        if label.ends_with("+sup") {
            count(name, label, &model.gear_ratio, c, |c, m, r| c.step_with_age(m, r, &age));
        } else {
            count(name, label, &model.gear_ratio, c, |c, m, r| c.step(m, r));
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
