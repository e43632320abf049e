//! The lock-step link between host-sim and a drive firmware: framed, checksummed messages over
//! any byte stream (a UART, a pipe). The host sends the whole configuration once, then one
//! measurement + reference per tick; the firmware answers every tick with its [`Output`].
//!
//! Frame, little-endian: `A5 5A`, kind (u8, [`Kind`]), payload length (u16), payload,
//! CRC-32 ([`fw_core::blob::crc32`]) of kind, length and payload. A reader hunts for the sync
//! bytes, so it resynchronizes after garbage; a frame with a bad checksum, an unknown kind or a
//! length beyond [`MAX_PAYLOAD`] is reported ([`LinkError`]), never acted upon.
//!
//! Session: firmware `Ready` (protocol version, joint counts built in) → host `Config`
//! ([`fw_core::blob`] configuration) → firmware `Accepted` (joint count) or `Rejected`
//! ([`Rejection`]: the decode or validation error, as the target computed it) → host `Tick`
//! ([`crate::pil`] tick record) → firmware `Output` ([`crate::pil`] output record), repeated →
//! host `Stop` (the firmware ends the emulation with status 0). A frame the firmware cannot use
//! is answered with `LinkError` (one [`LinkError`] code byte).

use fw_core::blob::{config_blob_len, crc32_update};
use fw_core::{BlobError, ConfigError, Field, PdBlock};

/// Protocol version carried by `Ready`.
pub const PROTOCOL_VERSION: u8 = 1;
/// Start of every frame.
pub const SYNC: [u8; 2] = [0xA5, 0x5A];
/// Sync, kind and length.
pub const HEADER_BYTES: usize = 5;
/// Largest payload: a 7-joint configuration.
pub const MAX_PAYLOAD: usize = config_blob_len(7);
/// Largest frame on the wire.
pub const MAX_FRAME: usize = HEADER_BYTES + MAX_PAYLOAD + 4;

/// Message kinds (stable values).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// Host → firmware: a configuration blob.
    Config = b'C',
    /// Host → firmware: one tick's measurement and reference.
    Tick = b'T',
    /// Host → firmware: end the session (the firmware exits with status 0).
    Stop = b'S',
    /// Firmware → host, at start: `[PROTOCOL_VERSION, joint-count mask (bit m−1)]`.
    Ready = b'R',
    /// Firmware → host: configuration decoded and validated; `[M]`.
    Accepted = b'A',
    /// Firmware → host: configuration refused; an encoded [`Rejection`].
    Rejected = b'N',
    /// Firmware → host: one tick's output.
    Output = b'O',
    /// Firmware → host: the last frame was unusable; `[LinkError code]`.
    LinkError = b'E',
}

impl Kind {
    /// The kind with this byte value.
    pub const fn from_code(code: u8) -> Option<Kind> {
        Some(match code {
            b'C' => Kind::Config,
            b'T' => Kind::Tick,
            b'S' => Kind::Stop,
            b'R' => Kind::Ready,
            b'A' => Kind::Accepted,
            b'N' => Kind::Rejected,
            b'O' => Kind::Output,
            b'E' => Kind::LinkError,
            _ => return None,
        })
    }
}

/// What is wrong with a frame or a payload (stable codes: they cross the link).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum LinkError {
    /// The CRC does not match.
    ChecksumMismatch = 1,
    /// The announced payload length exceeds [`MAX_PAYLOAD`].
    TooLong = 2,
    /// Unknown message kind.
    UnknownKind = 3,
    /// The payload length does not fit the kind (or the configured joint count).
    BadLength = 4,
    /// A tick arrived before a configuration was accepted.
    NotConfigured = 5,
    /// A kind the receiver does not expect in this direction or state.
    UnexpectedKind = 6,
    /// The payload does not decode (unknown code inside it).
    BadPayload = 7,
}

impl LinkError {
    /// The error with this code.
    pub const fn from_code(code: u8) -> Option<LinkError> {
        Some(match code {
            1 => LinkError::ChecksumMismatch,
            2 => LinkError::TooLong,
            3 => LinkError::UnknownKind,
            4 => LinkError::BadLength,
            5 => LinkError::NotConfigured,
            6 => LinkError::UnexpectedKind,
            7 => LinkError::BadPayload,
            _ => return None,
        })
    }
}

impl core::fmt::Display for LinkError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            LinkError::ChecksumMismatch => "frame checksum mismatch",
            LinkError::TooLong => "frame length beyond the largest payload",
            LinkError::UnknownKind => "unknown message kind",
            LinkError::BadLength => "payload length does not fit the message",
            LinkError::NotConfigured => "tick before an accepted configuration",
            LinkError::UnexpectedKind => "message not expected here",
            LinkError::BadPayload => "payload does not decode",
        })
    }
}

/// A firmware's byte stream under the frames: blocking reads and writes of whole buffers.
pub trait ByteLink {
    /// Transport failure (closed, I/O error).
    type Error;
    /// Fill `buf` completely.
    fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), Self::Error>;
    /// Send all of `buf`.
    fn write_all(&mut self, buf: &[u8]) -> Result<(), Self::Error>;
}

/// Encode a frame into `out` (at least `HEADER_BYTES + payload.len() + 4` bytes); returns its
/// length. A payload beyond [`MAX_PAYLOAD`] or a short `out` is refused.
pub fn encode_frame(kind: Kind, payload: &[u8], out: &mut [u8]) -> Result<usize, LinkError> {
    let len = payload.len();
    if len > MAX_PAYLOAD {
        return Err(LinkError::TooLong);
    }
    let total = HEADER_BYTES + len + 4;
    let frame = out.get_mut(..total).ok_or(LinkError::BadLength)?;
    let (head, rest) = frame.split_at_mut(HEADER_BYTES);
    let (body, crc) = rest.split_at_mut(len);
    head.copy_from_slice(&[SYNC[0], SYNC[1], kind as u8, len as u8, (len >> 8) as u8]);
    body.copy_from_slice(payload);
    crc.copy_from_slice(&frame_crc(kind as u8, len as u16, payload).to_le_bytes());
    Ok(total)
}

fn frame_crc(kind: u8, len: u16, payload: &[u8]) -> u32 {
    let [l0, l1] = len.to_le_bytes();
    crc32_update(crc32_update(0, &[kind, l0, l1]), payload)
}

/// A received frame: its kind and payload length (the payload is in the caller's buffer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameHeader {
    /// Kind.
    pub kind: Kind,
    /// Payload bytes.
    pub len: usize,
}

/// Read the next frame into `buf` (payload at `buf[..len]`) with `read_exact` (fill the whole
/// slice or fail): hunts for the sync bytes, then reads kind, length, payload and CRC. The outer
/// `Result` is the transport's; the inner one says whether the frame is usable. After an inner
/// error the stream is left just past the bad frame's header (too long) or its CRC, so the next
/// call resynchronizes.
pub fn read_frame<E>(
    mut read_exact: impl FnMut(&mut [u8]) -> Result<(), E>,
    buf: &mut [u8; MAX_PAYLOAD],
) -> Result<Result<FrameHeader, LinkError>, E> {
    // Header in one read when the stream is in sync; otherwise slide a byte at a time.
    let mut head = [0u8; HEADER_BYTES];
    read_exact(&mut head)?;
    while head[..2] != SYNC {
        head.copy_within(1.., 0);
        read_exact(&mut head[HEADER_BYTES - 1..])?;
    }
    let [_, _, kind, l0, l1] = head;
    let len = usize::from(u16::from_le_bytes([l0, l1]));
    if len > MAX_PAYLOAD {
        return Ok(Err(LinkError::TooLong));
    }
    let payload = buf.get_mut(..len).unwrap_or(&mut []);
    read_exact(payload)?;
    let mut crc = [0u8; 4];
    read_exact(&mut crc)?;
    if frame_crc(kind, len as u16, payload) != u32::from_le_bytes(crc) {
        return Ok(Err(LinkError::ChecksumMismatch));
    }
    Ok(Kind::from_code(kind).map(|kind| FrameHeader { kind, len }).ok_or(LinkError::UnknownKind))
}

/// Why the firmware refused a configuration, as it reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rejection {
    /// The configuration blob did not decode.
    Blob(BlobError),
    /// fw-core's validation on the target rejected it.
    Config(ConfigError),
    /// The firmware has no controller built for this joint count.
    JointCountNotBuilt {
        /// Joints announced by the blob.
        joints: u8,
    },
}

impl core::fmt::Display for Rejection {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Rejection::Blob(e) => write!(f, "configuration blob: {e}"),
            Rejection::Config(e) => write!(f, "validation on the target: {e}"),
            Rejection::JointCountNotBuilt { joints } => write!(f, "no controller built for {joints} joints"),
        }
    }
}

/// Encoded size of a [`Rejection`].
pub const REJECTION_BYTES: usize = 20;

const CLASS_BLOB: u8 = 1;
const CLASS_CONFIG: u8 = 2;
const CLASS_JOINTS: u8 = 3;

/// `(code, field or column, joint or row, x, y)`; codes 10..=22 are the magnitudes of the
/// C ABI's `FWC_E_*` values.
fn config_error_code(e: &ConfigError) -> (u8, u8, u8, f64, f64) {
    match *e {
        ConfigError::NonFinite { field, joint } => (10, field as u8, joint, 0.0, 0.0),
        ConfigError::NotPositive { field, joint } => (11, field as u8, joint, 0.0, 0.0),
        ConfigError::Negative { field, joint } => (12, field as u8, joint, 0.0, 0.0),
        ConfigError::SpringBreakpointsNotIncreasing { joint } => (13, 0, joint, 0.0, 0.0),
        ConfigError::ZeroAxis { joint } => (14, 0, joint, 0.0, 0.0),
        ConfigError::LinkAngleLimitBeyondTrigRange { joint } => (15, 0, joint, 0.0, 0.0),
        ConfigError::RNotSymmetric { row, col } => (16, col, row, 0.0, 0.0),
        ConfigError::R12Singular { condition_estimate } => (17, 0, 0, condition_estimate, 0.0),
        ConfigError::Assumption61Violated { block: PdBlock::MotorBlock } => (18, 0, 0, 0.0, 0.0),
        ConfigError::Assumption61Violated { block: PdBlock::SchurComplement } => (19, 0, 0, 0.0, 0.0),
        ConfigError::FilterNotStrictlyPassive { joint, min_real_part, pole_magnitude } => {
            (20, 0, joint, min_real_part, pole_magnitude)
        }
        ConfigError::OutOfScalarRange { field, joint } => (21, field as u8, joint, 0.0, 0.0),
        ConfigError::BelowScalarResolution { field, joint } => (22, field as u8, joint, 0.0, 0.0),
    }
}

fn blob_error_code(e: &BlobError) -> (u8, u32, u32) {
    let w = |x: usize| u32::try_from(x).unwrap_or(u32::MAX);
    match *e {
        BlobError::BufferTooSmall { needed } => (1, w(needed), 0),
        BlobError::Truncated { needed, found } => (2, w(needed), w(found)),
        BlobError::BadMagic => (3, 0, 0),
        BlobError::UnsupportedVersion { found } => (4, u32::from(found), 0),
        BlobError::JointCountMismatch { found, expected } => (5, u32::from(found), u32::from(expected)),
        BlobError::BadSpringTag { joint, tag } => (6, u32::from(joint), u32::from(tag)),
        BlobError::ChecksumMismatch => (7, 0, 0),
        BlobError::BadFeedforwardTag { tag } => (8, u32::from(tag), 0),
        BlobError::BadVelocityFeedbackTag { joint, tag } => (9, u32::from(joint), u32::from(tag)),
        BlobError::BadPresenceFlag { flag } => (10, u32::from(flag), 0),
    }
}

impl Rejection {
    /// Encode as `class, code, …` ([`REJECTION_BYTES`]): class 1 blob error (code, two bytes
    /// reserved, two u32 fields), class 2 validation error (code, field or column, joint or row,
    /// two f64 fields), class 3 joint count not built (count).
    pub fn encode(&self) -> [u8; REJECTION_BYTES] {
        let mut out = [0u8; REJECTION_BYTES];
        match self {
            Rejection::Blob(e) => {
                let (code, a, b) = blob_error_code(e);
                out[0] = CLASS_BLOB;
                out[1] = code;
                out[4..8].copy_from_slice(&a.to_le_bytes());
                out[8..12].copy_from_slice(&b.to_le_bytes());
            }
            Rejection::Config(e) => {
                let (code, field, joint, x, y) = config_error_code(e);
                out[..4].copy_from_slice(&[CLASS_CONFIG, code, field, joint]);
                out[4..12].copy_from_slice(&x.to_le_bytes());
                out[12..20].copy_from_slice(&y.to_le_bytes());
            }
            Rejection::JointCountNotBuilt { joints } => {
                out[0] = CLASS_JOINTS;
                out[1] = *joints;
            }
        }
        out
    }

    /// Decode what [`Self::encode`] wrote.
    pub fn decode(bytes: &[u8]) -> Result<Rejection, LinkError> {
        let b: &[u8; REJECTION_BYTES] = bytes.try_into().map_err(|_| LinkError::BadLength)?;
        let u32_at = |i: usize| u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        let f64_at = |i: usize| {
            let mut x = [0u8; 8];
            x.copy_from_slice(&b[i..i + 8]);
            f64::from_le_bytes(x)
        };
        let small = |x: u32| u8::try_from(x).map_err(|_| LinkError::BadPayload);
        let (a, c) = (u32_at(4), u32_at(8));
        match b[0] {
            CLASS_BLOB => Ok(Rejection::Blob(match b[1] {
                1 => BlobError::BufferTooSmall { needed: a as usize },
                2 => BlobError::Truncated { needed: a as usize, found: c as usize },
                3 => BlobError::BadMagic,
                4 => BlobError::UnsupportedVersion { found: u16::try_from(a).map_err(|_| LinkError::BadPayload)? },
                5 => BlobError::JointCountMismatch { found: small(a)?, expected: small(c)? },
                6 => BlobError::BadSpringTag { joint: small(a)?, tag: small(c)? },
                7 => BlobError::ChecksumMismatch,
                8 => BlobError::BadFeedforwardTag { tag: small(a)? },
                9 => BlobError::BadVelocityFeedbackTag { joint: small(a)?, tag: small(c)? },
                10 => BlobError::BadPresenceFlag { flag: small(a)? },
                _ => return Err(LinkError::BadPayload),
            })),
            CLASS_CONFIG => {
                let field = || Field::from_code(b[2]).ok_or(LinkError::BadPayload);
                let joint = b[3];
                let (x, y) = (f64_at(4), f64_at(12));
                Ok(Rejection::Config(match b[1] {
                    10 => ConfigError::NonFinite { field: field()?, joint },
                    11 => ConfigError::NotPositive { field: field()?, joint },
                    12 => ConfigError::Negative { field: field()?, joint },
                    13 => ConfigError::SpringBreakpointsNotIncreasing { joint },
                    14 => ConfigError::ZeroAxis { joint },
                    15 => ConfigError::LinkAngleLimitBeyondTrigRange { joint },
                    16 => ConfigError::RNotSymmetric { row: joint, col: b[2] },
                    17 => ConfigError::R12Singular { condition_estimate: x },
                    18 => ConfigError::Assumption61Violated { block: PdBlock::MotorBlock },
                    19 => ConfigError::Assumption61Violated { block: PdBlock::SchurComplement },
                    20 => ConfigError::FilterNotStrictlyPassive { joint, min_real_part: x, pole_magnitude: y },
                    21 => ConfigError::OutOfScalarRange { field: field()?, joint },
                    22 => ConfigError::BelowScalarResolution { field: field()?, joint },
                    _ => return Err(LinkError::BadPayload),
                }))
            }
            CLASS_JOINTS => Ok(Rejection::JointCountNotBuilt { joints: b[1] }),
            _ => Err(LinkError::BadPayload),
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use fw_core::blob::crc32;
    use std::vec::Vec;

    /// An in-memory input stream.
    struct Memory {
        input: Vec<u8>,
        at: usize,
    }
    impl Memory {
        fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), ()> {
            let src = self.input.get(self.at..self.at + buf.len()).ok_or(())?;
            buf.copy_from_slice(src);
            self.at += buf.len();
            Ok(())
        }
    }

    fn frame(kind: Kind, payload: &[u8]) -> Vec<u8> {
        let mut out = std::vec![0u8; MAX_FRAME];
        let n = encode_frame(kind, payload, &mut out).unwrap();
        out.truncate(n);
        out
    }

    fn read_all(bytes: Vec<u8>) -> Vec<Result<(Kind, Vec<u8>), LinkError>> {
        let mut link = Memory { input: bytes, at: 0 };
        let mut buf = [0u8; MAX_PAYLOAD];
        let mut got = Vec::new();
        while let Ok(r) = read_frame(|b| link.read_exact(b), &mut buf) {
            got.push(r.map(|h| (h.kind, buf[..h.len].to_vec())));
        }
        got
    }

    #[test]
    fn frames_round_trip_and_resynchronize_after_garbage() {
        let config = [7u8; MAX_PAYLOAD];
        let mut bytes = std::vec![0x00, 0xA5, 0x13, 0xA5];
        bytes.extend(frame(Kind::Tick, &[1, 2, 3]));
        bytes.extend([0x5A, 0xA5]);
        bytes.extend(frame(Kind::Config, &config));
        bytes.extend(frame(Kind::Stop, &[]));
        let got = read_all(bytes);
        assert_eq!(
            got,
            std::vec![
                Ok((Kind::Tick, std::vec![1, 2, 3])),
                Ok((Kind::Config, config.to_vec())),
                Ok((Kind::Stop, Vec::new()))
            ]
        );
    }

    #[test]
    fn bad_frames_are_reported_and_the_next_one_is_read() {
        let good = frame(Kind::Output, &[9; 28]);
        let mut flipped = frame(Kind::Tick, &[5; 24]);
        flipped[10] ^= 0x04;
        let mut unknown = frame(Kind::Tick, &[5; 24]);
        unknown[2] = b'?';
        // Reseal so only the kind is wrong.
        let crc = frame_crc(b'?', 24, &[5; 24]);
        let n = unknown.len();
        unknown[n - 4..].copy_from_slice(&crc.to_le_bytes());
        let too_long = [0xA5, 0x5A, b'T', 0xFF, 0xFF];
        let mut bytes = Vec::new();
        for part in [&flipped[..], &good, &unknown, &good, &too_long, &good] {
            bytes.extend_from_slice(part);
        }
        let payload = std::vec![9; 28];
        assert_eq!(
            read_all(bytes),
            std::vec![
                Err(LinkError::ChecksumMismatch),
                Ok((Kind::Output, payload.clone())),
                Err(LinkError::UnknownKind),
                Ok((Kind::Output, payload.clone())),
                Err(LinkError::TooLong),
                Ok((Kind::Output, payload)),
            ]
        );
        let mut small = [0u8; 8];
        assert_eq!(encode_frame(Kind::Tick, &[0; 4], &mut small), Err(LinkError::BadLength));
        let mut big = std::vec![0u8; MAX_FRAME + 8];
        assert_eq!(encode_frame(Kind::Config, &[0; MAX_PAYLOAD + 1], &mut big), Err(LinkError::TooLong));
    }

    #[test]
    fn frame_crc_is_the_crc_of_the_concatenation() {
        let payload = [1u8, 2, 3, 250];
        assert_eq!(frame_crc(b'T', 4, &payload), crc32(&[b'T', 4, 0, 1, 2, 3, 250]));
    }

    #[test]
    fn every_rejection_round_trips() {
        let mut all = std::vec![
            Rejection::JointCountNotBuilt { joints: 4 },
            Rejection::Blob(BlobError::BufferTooSmall { needed: 3000 }),
            Rejection::Blob(BlobError::Truncated { needed: 3000, found: 12 }),
            Rejection::Blob(BlobError::BadMagic),
            Rejection::Blob(BlobError::UnsupportedVersion { found: 513 }),
            Rejection::Blob(BlobError::JointCountMismatch { found: 6, expected: 2 }),
            Rejection::Blob(BlobError::BadSpringTag { joint: 3, tag: 9 }),
            Rejection::Blob(BlobError::ChecksumMismatch),
            Rejection::Blob(BlobError::BadFeedforwardTag { tag: 200 }),
            Rejection::Blob(BlobError::BadVelocityFeedbackTag { joint: 5, tag: 2 }),
            Rejection::Blob(BlobError::BadPresenceFlag { flag: 3 }),
        ];
        for field in (0..=u8::MAX).filter_map(Field::from_code) {
            all.push(Rejection::Config(ConfigError::NonFinite { field, joint: 1 }));
            all.push(Rejection::Config(ConfigError::NotPositive { field, joint: 2 }));
            all.push(Rejection::Config(ConfigError::Negative { field, joint: 6 }));
        }
        for e in [
            ConfigError::SpringBreakpointsNotIncreasing { joint: 2 },
            ConfigError::ZeroAxis { joint: 3 },
            ConfigError::LinkAngleLimitBeyondTrigRange { joint: 4 },
            ConfigError::RNotSymmetric { row: 1, col: 9 },
            ConfigError::R12Singular { condition_estimate: f64::INFINITY },
            ConfigError::R12Singular { condition_estimate: 3.5e13 },
            ConfigError::Assumption61Violated { block: PdBlock::MotorBlock },
            ConfigError::Assumption61Violated { block: PdBlock::SchurComplement },
            ConfigError::FilterNotStrictlyPassive { joint: 1, min_real_part: -1.25e-3, pole_magnitude: 0.999 },
        ] {
            all.push(Rejection::Config(e));
        }
        for r in all {
            assert_eq!(Rejection::decode(&r.encode()), Ok(r), "{r}");
        }
        assert_eq!(Rejection::decode(&[0; 5]), Err(LinkError::BadLength));
        assert_eq!(Rejection::decode(&[9; REJECTION_BYTES]), Err(LinkError::BadPayload));
        let mut bad_field = Rejection::Config(ConfigError::Negative { field: Field::TorqueLimit, joint: 0 }).encode();
        bad_field[2] = 200;
        assert_eq!(Rejection::decode(&bad_field), Err(LinkError::BadPayload));
    }

    #[test]
    fn stable_codes_round_trip() {
        for c in 0..=u8::MAX {
            if let Some(k) = Kind::from_code(c) {
                assert_eq!(k as u8, c);
            }
            if let Some(e) = LinkError::from_code(c) {
                assert_eq!(e as u8, c);
            }
        }
    }
}
