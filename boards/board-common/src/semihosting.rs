//! The QEMU boards' PIL replay firmware over semihosting files (feature `semihosting`): one
//! `main` for every scalar, so each board's `pil` binary only names its scalar and output file.

use crate::pil::{self, ReplayError, ReplayScalar};
use core::ffi::CStr;
use semihosting::fs::File;
use semihosting::io::{Read, Write};
use semihosting::println;

/// The stream the host writes into QEMU's working directory.
pub const PIL_INPUT: &CStr = c"pil_in.bin";

/// Exit status of a replay that could not finish (the boards' panic handler exits with 101).
const FAILED: i32 = 2;

fn fail(what: impl core::fmt::Display) -> ! {
    println!("pil: {what}");
    semihosting::process::exit(FAILED)
}

/// Replay [`PIL_INPUT`] in `S` ([`pil::replay`]) and write the output records to `output`, next
/// to it; print one console line and exit with status 0, or 2 with the reason.
pub fn pil_main<S: ReplayScalar>(output: &'static CStr) -> ! {
    let Ok(mut input) = File::open(PIL_INPUT) else { fail("cannot open pil_in.bin") };
    let create = || File::create(output).map(|mut file| move |bytes: &[u8]| file.write_all(bytes));
    match pil::replay::<S, _, _>(|buf| input.read_exact(buf), create) {
        Ok(done) => {
            println!("pil: {} ticks, M = {}{}", done.ticks, done.joints, S::CONSOLE_TAG);
            semihosting::process::exit(0)
        }
        Err(ReplayError::CreateOutput(_)) => {
            fail(format_args!("cannot create {}", output.to_str().unwrap_or("output")))
        }
        Err(e) => fail(e),
    }
}
