//! The configuration blob decoder (`fw_core::wire::blob`) on arbitrary bytes: raw, resealed
//! (CRCs recomputed, so the body is reached), or a shipped configuration with bytes XORed in
//! and resealed. Never a panic; an error is a `BlobError` that survives the link's
//! `Rejection` encoding; a decoded blob re-encodes to its canonical bytes (the input with the
//! unused slots zeroed) and the embedded model blob decodes to the same model; whatever
//! fw-core's validation accepts steps without panicking, within its torque limits.
#![no_main]

use fw_core::wire::blob::{config_blob_len, config_joint_count};
use fw_core::wire::link::Rejection;
use fw_core::{ArmModelSpec, BlobError, Config, Q32};
use libfuzzer_sys::fuzz_target;

fn decode<const M: usize>(blob: &[u8], ticks: &[u8]) {
    match Config::<M>::from_blob(blob) {
        Ok(config) => {
            let mut out = vec![0u8; config_blob_len(M)];
            let n = config.to_blob(&mut out).expect("a decoded configuration encodes");
            assert_eq!(n, config_blob_len(M));
            assert!(out == fuzz::canonical_config(blob, M), "re-encoding differs from the canonical input");
            let again = Config::<M>::from_blob(&out).expect("its own encoding decodes");
            let mut out2 = vec![0u8; n];
            again.to_blob(&mut out2).expect("encodes");
            assert_eq!(out, out2);
            // The model blob inside, alone.
            let start = n - 4 - fw_core::wire::blob::blob_len(M);
            let model = ArmModelSpec::<M>::from_blob(&out[start..n - 4]).expect("the embedded model decodes");
            let mut m = vec![0u8; fw_core::wire::blob::blob_len(M)];
            model.to_blob(&mut m).expect("encodes");
            assert!(m == out[start..n - 4]);
            if let Ok(c) = config.validate::<f32>() {
                fuzz::step_through(c, &config, ticks, 8, 1e-6);
            }
            if let Ok(c) = config.validate::<f64>() {
                fuzz::step_through(c, &config, ticks, 8, 1e-12);
            }
            let _ = config.validate::<Q32>();
        }
        Err(e) => rejection_round_trip(e),
    }
}

fn rejection_round_trip(e: BlobError) {
    assert!(!e.to_string().is_empty());
    let r = Rejection::Blob(e);
    assert_eq!(Rejection::decode(&r.encode()), Ok(r), "the link cannot carry {e:?}");
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    let blob = match mode % 3 {
        0 => rest.to_vec(),
        1 => {
            let mut b = rest.to_vec();
            if let Ok(m) = config_joint_count(&b) {
                fuzz::reseal_config(&mut b, usize::from(m));
            }
            b
        }
        _ => {
            let [pick, o0, o1, patch @ ..] = rest else { return };
            let (patch, ticks) = patch.split_at(patch.len().min(16));
            let mut b = fuzz::patched_seed(*pick, u16::from_le_bytes([*o0, *o1]), patch);
            if let Ok(m) = config_joint_count(&b) {
                fuzz::reseal_config(&mut b, usize::from(m));
            }
            b.extend_from_slice(ticks);
            b
        }
    };
    match config_joint_count(&blob) {
        Ok(1) => decode::<1>(&blob, tail(&blob, 1)),
        Ok(2) => decode::<2>(&blob, tail(&blob, 2)),
        Ok(3) => decode::<3>(&blob, tail(&blob, 3)),
        Ok(4) => decode::<4>(&blob, tail(&blob, 4)),
        Ok(5) => decode::<5>(&blob, tail(&blob, 5)),
        Ok(6) => decode::<6>(&blob, tail(&blob, 6)),
        Ok(7) => decode::<7>(&blob, tail(&blob, 7)),
        Ok(_) => {
            // No decoder for this count: the 1-joint one must refuse it, typed.
            let e = Config::<1>::from_blob(&blob);
            assert!(matches!(e, Err(BlobError::JointCountMismatch { .. } | BlobError::Truncated { .. })), "{e:?}");
        }
        Err(e) => rejection_round_trip(e),
    }
});

/// The bytes after the blob (the decoder ignores them): the ticks to step with.
fn tail(blob: &[u8], m: usize) -> &[u8] {
    blob.get(config_blob_len(m)..).unwrap_or(&[])
}
