//! Fixed-point processor-in-the-loop replay: reads `pil_in.bin` (board_common::pil format) from
//! the host through semihosting, validates the configuration on the target (soft-float `f64`, as
//! a drive does at start-up), runs fw-core's `Q32` step on every recorded tick and writes every
//! output to `pil_q32_out.bin`, which must equal the host's `expected_q32.bin` byte for byte.
#![no_std]
#![no_main]

use board_common::pil;
use cortex_m_rt::entry;
use fw_core::{Controller, Q32};
use semihosting::fs::File;
use semihosting::io::{Read, Write};
use semihosting::println;
// Links the shared panic handler.
use qemu_nofpu as _;

fn fail(what: &str) -> ! {
    println!("pil: {what}");
    semihosting::process::exit(2)
}

fn replay<const M: usize>(input: &mut File, header: &[u8]) -> ! {
    let (config, ticks, _) = pil::decode_header::<M>(header).unwrap_or_else(|_| fail("bad header"));
    let mut c: Controller<Q32, M> = config.validate().unwrap_or_else(|_| fail("configuration rejected"));
    let mut out = File::create(c"pil_q32_out.bin").unwrap_or_else(|_| fail("cannot create pil_q32_out.bin"));
    let mut tick = [0u8; 6 * 7 * 4];
    let mut obuf = [0u8; 4 * 7 * 8 + 4];
    for _ in 0..ticks {
        let t = &mut tick[..pil::tick_len(M)];
        input.read_exact(t).unwrap_or_else(|_| fail("stream truncated"));
        let (m, r) = pil::decode_tick::<M>(t).unwrap_or_else(|_| fail("bad tick"));
        let (m, r) = pil::tick_to_q32(&m, &r);
        let o = c.step(&m, &r);
        let ob = &mut obuf[..pil::output_len_q32(M)];
        pil::encode_output_q32(&o, ob);
        out.write_all(ob).unwrap_or_else(|_| fail("write failed"));
    }
    println!("pil: {ticks} ticks, M = {M}, Q32");
    semihosting::process::exit(0)
}

#[entry]
fn main() -> ! {
    let mut input = File::open(c"pil_in.bin").unwrap_or_else(|_| fail("cannot open pil_in.bin"));
    let mut header = [0u8; pil::header_len(7)];
    let prefix = pil::JOINT_COUNT_PREFIX_BYTES;
    input.read_exact(&mut header[..prefix]).unwrap_or_else(|_| fail("short header"));
    let m = pil::joint_count(&header).unwrap_or_else(|_| fail("not a PIL stream"));
    let rest = |h: &mut [u8], input: &mut File, len: usize| {
        input.read_exact(&mut h[prefix..len]).unwrap_or_else(|_| fail("short header"));
    };
    match m {
        1 => {
            rest(&mut header, &mut input, pil::header_len(1));
            replay::<1>(&mut input, &header[..pil::header_len(1)])
        }
        2 => {
            rest(&mut header, &mut input, pil::header_len(2));
            replay::<2>(&mut input, &header[..pil::header_len(2)])
        }
        6 => {
            rest(&mut header, &mut input, pil::header_len(6));
            replay::<6>(&mut input, &header[..pil::header_len(6)])
        }
        _ => fail("joint count not built into this firmware (1, 2, 6)"),
    }
}
