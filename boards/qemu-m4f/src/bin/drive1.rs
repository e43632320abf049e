//! A drive-shaped application for the footprint figures: spong1's model compiled in (as exported
//! by host-sim), validated at start-up, FF8 + PD stepped 1,000 times; linked into 128 KiB flash /
//! 32 KiB RAM. Prints the stack high-water marks of validation and of the steps.
#![no_std]
#![no_main]

use cortex_m_rt::entry;

#[entry]
fn main() -> ! {
    qemu_m4f::drive_app(board_common::arms::spong1::ARM_MODEL)
}
