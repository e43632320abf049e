//! Fixed-point processor-in-the-loop replay: reads `pil_in.bin` (fw_core::wire::pil format) from
//! the host through semihosting, validates the configuration on the target (soft-float `f64`, as
//! a drive does at start-up), runs fw-core's `Q32` step on every recorded tick and writes every
//! output to `pil_q32_out.bin`, which must equal the host's `expected_q32.bin` byte for byte. The
//! loop is board-common's, shared with the M4F build.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use fw_core::Q32;
// Links the shared panic handler.
use qemu_nofpu as _;

#[entry]
fn main() -> ! {
    board_common::semihosting::pil_main::<Q32>(c"pil_q32_out.bin")
}
