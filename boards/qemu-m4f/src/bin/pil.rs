//! Processor-in-the-loop replay: reads `pil_in.bin` (fw_core::wire::pil format) from the host
//! through semihosting, validates the configuration on the target, runs fw-core's f32 `step` on
//! every recorded tick and writes every output to `pil_out.bin`. Exit status 0 on success. The
//! loop is board-common's, shared with the FPU-less build.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
// Links the shared panic handler.
use qemu_m4f as _;

#[entry]
fn main() -> ! {
    board_common::semihosting::pil_main::<f32>(c"pil_out.bin")
}
