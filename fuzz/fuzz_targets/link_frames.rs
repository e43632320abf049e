//! The link frame reader (`fw_core::wire::link::read_frame`) on an arbitrary byte stream, raw
//! or with every frame-shaped run resealed (CRC recomputed), and the payload decoders a
//! receiver applies to what it accepts. Never a panic; the reader always makes progress and
//! ends at the end of the stream; a frame it accepts is exactly what `encode_frame` writes for
//! its kind and payload; tick, output, rejection, feedforward and watchdog payloads that decode
//! re-encode to the same (canonical) bytes.
#![no_main]

use fw_core::wire::blob::{config_joint_count, crc32_update};
use fw_core::wire::link::{
    self, FeedforwardFrame, HEADER_BYTES, Kind, LinkError, MAX_FRAME, MAX_PAYLOAD, Rejection, SYNC, Watchdog,
};
use fw_core::wire::pil;
use fw_core::{Config, Q32};
use libfuzzer_sys::fuzz_target;

/// Recompute the CRC of every `A5 5A kind len …` run whose payload and CRC fit in `bytes`.
fn reseal(bytes: &mut [u8]) {
    let mut i = 0;
    while i + HEADER_BYTES <= bytes.len() {
        if bytes[i..i + 2] != SYNC {
            i += 1;
            continue;
        }
        let len = usize::from(u16::from_le_bytes([bytes[i + 3], bytes[i + 4]]));
        let end = i + HEADER_BYTES + len + 4;
        if len > MAX_PAYLOAD || end > bytes.len() {
            i += 1;
            continue;
        }
        let crc = crc32_update(crc32_update(0, &bytes[i + 2..i + 5]), &bytes[i + HEADER_BYTES..end - 4]);
        bytes[end - 4..end].copy_from_slice(&crc.to_le_bytes());
        i = end;
    }
}

fn tick<const M: usize>(p: &[u8]) {
    let (m, r) = pil::decode_tick::<M>(p).expect("a tick of the right length decodes");
    let mut out = vec![0u8; pil::tick_len(M)];
    pil::encode_tick(&m, &r, &mut out);
    assert_eq!(out, p);
    let _ = pil::tick_to_q32(&m, &r);
}

fn output<const M: usize>(p: &[u8]) {
    match pil::decode_output::<M>(p) {
        Ok(o) => {
            let mut out = vec![0u8; pil::output_len(M)];
            pil::encode_output(&o, &mut out);
            let mut canonical = p.to_vec();
            if o.fault.is_none() {
                canonical[pil::output_len(M) - 1] = 0;
            }
            assert_eq!(out, canonical);
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

fn config<const M: usize>(p: &[u8]) {
    if let Ok(c) = Config::<M>::from_blob(p) {
        let _ = c.validate::<f32>();
        let _ = c.validate::<Q32>();
    }
}

macro_rules! by_joints {
    ($len:expr, $p:expr, $len_of:path, $f:ident) => {
        match $len {
            l if l == $len_of(1) => $f::<1>($p),
            l if l == $len_of(2) => $f::<2>($p),
            l if l == $len_of(3) => $f::<3>($p),
            l if l == $len_of(4) => $f::<4>($p),
            l if l == $len_of(5) => $f::<5>($p),
            l if l == $len_of(6) => $f::<6>($p),
            l if l == $len_of(7) => $f::<7>($p),
            _ => {}
        }
    };
}

fn payload(kind: Kind, p: &[u8]) {
    match kind {
        Kind::Tick => by_joints!(p.len(), p, pil::tick_len, tick),
        Kind::Output => by_joints!(p.len(), p, pil::output_len, output),
        Kind::Config => match config_joint_count(p) {
            Ok(1) => config::<1>(p),
            Ok(2) => config::<2>(p),
            Ok(3) => config::<3>(p),
            Ok(6) => config::<6>(p),
            Ok(7) => config::<7>(p),
            _ => {}
        },
        Kind::Rejected => {
            if let Ok(r) = Rejection::decode(p) {
                let once = r.encode();
                let twice = Rejection::decode(&once).expect("an encoded rejection decodes").encode();
                assert_eq!(once, twice, "{r:?} does not survive the link");
            }
        }
        Kind::LinkError => {
            if let [code] = p
                && let Some(e) = LinkError::from_code(*code)
            {
                assert_eq!(e.code(), *code);
            }
        }
        Kind::Feedforward => by_joints!(p.len(), p, link::feedforward_len, feedforward),
        Kind::Watchdog => {
            if let Ok(w) = Watchdog::decode(p) {
                assert_eq!(w.encode()[..], *p, "{w:?} is not canonical");
                assert!(!w.split || w.max_reference_age_ticks.is_some(), "split mode without a reference limit");
            }
        }
        Kind::Ready | Kind::Accepted | Kind::Stop => {}
    }
}

/// A feedforward payload of the right length always decodes and re-encodes bit for bit (its
/// values are range-checked by the step, not here).
fn feedforward<const M: usize>(p: &[u8]) {
    let f = FeedforwardFrame::<M>::decode(p).expect("a feedforward payload of the right length decodes");
    let mut out = vec![0u8; link::feedforward_len(M)];
    assert_eq!(f.encode(&mut out), Ok(out.len()));
    assert_eq!(out, p);
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    let mut stream = rest.to_vec();
    if mode & 1 == 1 {
        reseal(&mut stream);
    }
    let mut mem = fuzz::Memory { input: &stream, at: 0 };
    let mut buf = [0u8; MAX_PAYLOAD];
    let mut frame = [0u8; MAX_FRAME];
    let mut last = 0;
    while let Ok(r) = link::read_frame(|b| mem.read_exact(b), &mut buf) {
        assert!(mem.at > last, "the reader made no progress");
        last = mem.at;
        match r {
            Ok(h) => {
                let n = link::encode_frame(h.kind, &buf[..h.len], &mut frame).expect("an accepted frame re-encodes");
                assert!(
                    mem.at >= n && stream[mem.at - n..mem.at] == frame[..n],
                    "accepted frame differs from its encoding"
                );
                payload(h.kind, &buf[..h.len]);
            }
            Err(e) => assert_eq!(LinkError::from_code(e.code()), Some(e)),
        }
    }
    assert!(mem.at <= stream.len());
});
