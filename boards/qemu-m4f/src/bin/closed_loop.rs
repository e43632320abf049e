//! Lock-step closed loop with host-sim: the host integrates the plant and sends each tick's
//! measurement + reference; this firmware runs fw-core's `f32` step (board-common's instances
//! for 1, 2 and 6 joints) and answers with the output, over `fw_core::wire::link` frames.
//!
//! The configuration arrives as a `fw_core::wire::blob` configuration and is decoded and validated
//! here, on the target; a refusal is reported with the target's own error. The link is chosen
//! by the command line (`-append link=pipe` or `-append link=uart`): named pipes through
//! semihosting file calls, or UART0 (`-serial stdio`). Exit status: 0 after `Stop`, 2 bad
//! command line or link not openable, 3 link closed, 101 panic.
#![no_std]
#![no_main]

use board_common::{StepFn, step_f32_m1, step_f32_m2, step_f32_m6};
use cortex_m_rt::entry;
use fw_core::wire::blob::config_joint_count;
use fw_core::wire::link::{self, ByteLink, Kind, LinkError, Rejection};
use fw_core::wire::pil;
use fw_core::{Config, Controller};
use qemu_m4f::link_io::{SemihostingPipes, Uart0};

/// Joint counts built in, bit `m − 1` (announced in `Ready`).
const JOINT_MASK: u8 = 0b10_0011;
/// Largest frame this firmware sends: an output of the largest shape built in.
const TX_FRAME_BYTES: usize = link::HEADER_BYTES + pil::output_len(6) + 4;

/// The configured controller, one variant per shape built in.
// One instance on the stack and no allocator: the largest shape sizes it either way.
#[allow(clippy::large_enum_variant)]
enum Active {
    Idle,
    M1(Controller<f32, 1>),
    M2(Controller<f32, 2>),
    M6(Controller<f32, 6>),
}

fn exit(status: i32) -> ! {
    semihosting::process::exit(status)
}

fn send<L: ByteLink>(link: &mut L, kind: Kind, payload: &[u8]) {
    let mut frame = [0u8; TX_FRAME_BYTES];
    let sent = match link::encode_frame(kind, payload, &mut frame) {
        Ok(n) => link.write_all(frame.get(..n).unwrap_or(&[])),
        Err(_) => Ok(()),
    };
    if sent.is_err() {
        exit(3)
    }
}

fn build<const M: usize>(blob: &[u8]) -> Result<Controller<f32, M>, Rejection> {
    let config = Config::<M>::from_blob(blob).map_err(Rejection::Blob)?;
    config.validate().map_err(Rejection::Config)
}

fn configure(blob: &[u8]) -> Result<(Active, u8), Rejection> {
    let joints = config_joint_count(blob).map_err(Rejection::Blob)?;
    let active = match joints {
        1 => Active::M1(build(blob)?),
        2 => Active::M2(build(blob)?),
        6 => Active::M6(build(blob)?),
        _ => return Err(Rejection::JointCountNotBuilt { joints }),
    };
    Ok((active, joints))
}

fn tick<L: ByteLink, const M: usize>(link: &mut L, c: &mut Controller<f32, M>, step: StepFn<M>, payload: &[u8]) {
    if payload.len() != pil::tick_len(M) {
        return send(link, Kind::LinkError, &[LinkError::BadLength as u8]);
    }
    let Ok((m, r)) = pil::decode_tick::<M>(payload) else {
        return send(link, Kind::LinkError, &[LinkError::BadLength as u8]);
    };
    let out = step(c, &m, &r);
    let mut record = [0u8; pil::output_len(6)];
    let record = record.get_mut(..pil::output_len(M)).unwrap_or(&mut []);
    pil::encode_output(&out, record);
    send(link, Kind::Output, record);
}

fn serve<L: ByteLink>(mut link: L) -> ! {
    send(&mut link, Kind::Ready, &[link::PROTOCOL_VERSION, JOINT_MASK]);
    let mut buf = [0u8; link::MAX_PAYLOAD];
    let mut active = Active::Idle;
    loop {
        let header = match link::read_frame(|b| link.read_exact(b), &mut buf) {
            Err(_) => exit(3),
            Ok(Err(e)) => {
                send(&mut link, Kind::LinkError, &[e as u8]);
                continue;
            }
            Ok(Ok(h)) => h,
        };
        let payload = buf.get(..header.len).unwrap_or(&[]);
        match header.kind {
            Kind::Config => {
                active = Active::Idle;
                match configure(payload) {
                    Ok((a, joints)) => {
                        active = a;
                        send(&mut link, Kind::Accepted, &[joints]);
                    }
                    Err(rejection) => send(&mut link, Kind::Rejected, &rejection.encode()),
                }
            }
            Kind::Tick => match &mut active {
                Active::Idle => send(&mut link, Kind::LinkError, &[LinkError::NotConfigured as u8]),
                Active::M1(c) => tick(&mut link, c, step_f32_m1, payload),
                Active::M2(c) => tick(&mut link, c, step_f32_m2, payload),
                Active::M6(c) => tick(&mut link, c, step_f32_m6, payload),
            },
            Kind::Stop => exit(0),
            Kind::Ready
            | Kind::Accepted
            | Kind::Rejected
            | Kind::Output
            | Kind::LinkError
            | Kind::Feedforward
            | Kind::Watchdog => send(&mut link, Kind::LinkError, &[LinkError::UnexpectedKind as u8]),
        }
    }
}

#[entry]
fn main() -> ! {
    let Ok(args) = semihosting::experimental::env::args::<128>() else { exit(2) };
    let mut link = None;
    for arg in &args {
        match arg {
            Ok("link=pipe") => link = Some(false),
            Ok("link=uart") => link = Some(true),
            _ => {}
        }
    }
    match link {
        Some(false) => match SemihostingPipes::open() {
            Ok(pipes) => serve(pipes),
            Err(_) => exit(2),
        },
        Some(true) => serve(Uart0::init()),
        None => {
            semihosting::eprintln!("closed_loop: pass -append link=pipe or -append link=uart");
            exit(2)
        }
    }
}
