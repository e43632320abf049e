//! The lock-step link between host-sim and a drive firmware: framed, checksummed messages over
//! any byte stream (a UART, a pipe). The host sends the whole configuration once, then one
//! measurement + reference per tick; the firmware answers every tick with its [`crate::Output`].
//!
//! Frame, little-endian: `A5 5A`, kind (u8, [`Kind`]), payload length (u16), payload,
//! CRC-32 ([`super::blob::crc32`]) of kind, length and payload. A reader hunts for the sync
//! bytes, so it resynchronizes after garbage; a frame with a bad checksum, an unknown kind or a
//! length beyond [`MAX_PAYLOAD`] is reported ([`LinkError`]), never acted upon.
//!
//! Session: firmware `Ready` (protocol version, joint counts built in) → host `Config`
//! ([`super::blob`] configuration) → firmware `Accepted` (joint count) or `Rejected`
//! ([`Rejection`]: the decode or validation error, as the target computed it) → host `Tick`
//! ([`super::pil`] tick record) → firmware `Output` ([`super::pil`] output record), repeated →
//! host `Stop` (the firmware ends the emulation with status 0). A frame the firmware cannot use
//! is answered with `LinkError` (one [`LinkError`] code byte).
//!
//! The drive firmware (`boards/qemu-m4f`'s `drive_link`) also takes `Watchdog` ([`Watchdog`]:
//! the age limits and the split-mode flag, answered with `Accepted` or `Rejected`) and, in split
//! mode, `Feedforward` frames ([`FeedforwardFrame`]: `(θ_md, θ̇_md, u_ff)` with a sequence number,
//! not answered) from a central computer; it runs a tick on each `Tick` and, on its own timer,
//! when none arrives ([`super::drive`] holds the inputs and counts their ages).

use super::blob::{BlobError, config_blob_len, crc32_update};
use crate::codes::stable_codes;
use crate::error::{ConfigError, ConfigErrorCode, ConfigErrorParts, Field};
use crate::feedforward::FeedforwardOutput;
use crate::supervision::Supervision;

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

stable_codes! {
    /// Message kinds (stable values).
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
        /// Host → drive: an external feedforward ([`FeedforwardFrame`]) for the split mode.
        Feedforward = b'F',
        /// Host → drive: the watchdog's age limits and the split-mode flag ([`Watchdog`]).
        Watchdog = b'W',
    }
}

stable_codes! {
    /// What is wrong with a frame or a payload (stable codes: they cross the link).
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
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

/// Payload bytes of a `Feedforward` frame for `m` joints: the sequence number, then per joint
/// `θ_md, θ̇_md, u_ff` (`f32`).
pub const fn feedforward_len(m: usize) -> usize {
    4 + 12 * m
}

/// The deployment split's transport: one feedforward sample computed centrally (the model
/// side, at a lower rate), for [`crate::Controller::step_with_feedforward_and_age`] on the drive.
/// The sequence number orders frames: the drive accepts only a newer one
/// ([`super::drive::LinkInputs::offer_feedforward`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeedforwardFrame<const M: usize> {
    /// Sender's counter, incremented per frame (compared in serial-number arithmetic).
    pub sequence: u32,
    /// `θ_md`, `θ̇_md`, `u_ff` (motor side); `inexact_mask` does not cross the wire (decoded 0).
    pub feedforward: FeedforwardOutput<f32, M>,
}

impl<const M: usize> FeedforwardFrame<M> {
    /// Write the payload ([`feedforward_len`]`(M)` bytes) into `out`; a short `out` is refused.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, LinkError> {
        let out = out.get_mut(..feedforward_len(M)).ok_or(LinkError::BadLength)?;
        let (seq, joints) = out.split_at_mut(4);
        seq.copy_from_slice(&self.sequence.to_le_bytes());
        let f = &self.feedforward;
        for (i, j) in joints.chunks_exact_mut(12).enumerate() {
            j[..4].copy_from_slice(&f.motor_angle_desired_rad[i].to_le_bytes());
            j[4..8].copy_from_slice(&f.motor_velocity_desired_rad_per_s[i].to_le_bytes());
            j[8..].copy_from_slice(&f.torque_nm[i].to_le_bytes());
        }
        Ok(feedforward_len(M))
    }

    /// Read a payload of exactly [`feedforward_len`]`(M)` bytes. The values are not range
    /// checked here: the step checks them (a non-finite or out-of-range feedforward is a
    /// reference fault).
    pub fn decode(bytes: &[u8]) -> Result<Self, LinkError> {
        if bytes.len() != feedforward_len(M) {
            return Err(LinkError::BadLength);
        }
        let f32_at = |i: usize| f32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        Ok(Self {
            sequence: u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
            feedforward: FeedforwardOutput {
                motor_angle_desired_rad: core::array::from_fn(|i| f32_at(4 + 12 * i)),
                motor_velocity_desired_rad_per_s: core::array::from_fn(|i| f32_at(8 + 12 * i)),
                torque_nm: core::array::from_fn(|i| f32_at(12 + 12 * i)),
                inexact_mask: 0,
            },
        })
    }
}

/// Payload bytes of a `Watchdog` frame.
pub const WATCHDOG_BYTES: usize = 9;

/// The link watchdog as the host sets it: the age limits of [`Supervision`] (ticks; `None` off)
/// and whether the drive runs the split (ticks take the held [`FeedforwardFrame`] instead of
/// the tick's reference). Applied over the configuration's supervision, which it overrides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Watchdog {
    /// [`Supervision::max_measurement_age_ticks`].
    pub max_measurement_age_ticks: Option<u32>,
    /// [`Supervision::max_reference_age_ticks`]; in split mode the feedforward frame's age.
    pub max_reference_age_ticks: Option<u32>,
    /// Split mode: the drive steps with the external feedforward.
    pub split: bool,
}

const WATCHDOG_MEASUREMENT: u8 = 1;
const WATCHDOG_REFERENCE: u8 = 2;
const WATCHDOG_SPLIT: u8 = 4;

impl Watchdog {
    /// `[flags, measurement limit (u32), reference limit (u32)]`: flag bit 0 measurement limit
    /// present, bit 1 reference limit present, bit 2 split mode; an absent limit is written 0.
    pub fn encode(&self) -> [u8; WATCHDOG_BYTES] {
        let mut out = [0u8; WATCHDOG_BYTES];
        let flag = |on: bool, bit: u8| if on { bit } else { 0 };
        out[0] = flag(self.max_measurement_age_ticks.is_some(), WATCHDOG_MEASUREMENT)
            | flag(self.max_reference_age_ticks.is_some(), WATCHDOG_REFERENCE)
            | flag(self.split, WATCHDOG_SPLIT);
        out[1..5].copy_from_slice(&self.max_measurement_age_ticks.unwrap_or(0).to_le_bytes());
        out[5..9].copy_from_slice(&self.max_reference_age_ticks.unwrap_or(0).to_le_bytes());
        out
    }

    /// Read what [`Self::encode`] wrote. Refused ([`LinkError::BadPayload`]): unknown flag bits,
    /// a non-zero absent limit, and split mode without a reference limit (a drive that holds
    /// the last feedforward forever when the central computer stops is not safe).
    pub fn decode(bytes: &[u8]) -> Result<Self, LinkError> {
        let b: &[u8; WATCHDOG_BYTES] = bytes.try_into().map_err(|_| LinkError::BadLength)?;
        let flags = b[0];
        if flags & !(WATCHDOG_MEASUREMENT | WATCHDOG_REFERENCE | WATCHDOG_SPLIT) != 0 {
            return Err(LinkError::BadPayload);
        }
        let limit = |bit: u8, at: usize| {
            let v = u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]);
            match (flags & bit != 0, v) {
                (true, v) => Ok(Some(v)),
                (false, 0) => Ok(None),
                (false, _) => Err(LinkError::BadPayload),
            }
        };
        let w = Watchdog {
            max_measurement_age_ticks: limit(WATCHDOG_MEASUREMENT, 1)?,
            max_reference_age_ticks: limit(WATCHDOG_REFERENCE, 5)?,
            split: flags & WATCHDOG_SPLIT != 0,
        };
        if w.split && w.max_reference_age_ticks.is_none() {
            return Err(LinkError::BadPayload);
        }
        Ok(w)
    }

    /// Set the two age limits of `supervision` (the other monitors are the configuration's).
    pub fn apply<const M: usize>(&self, supervision: &mut Supervision<M>) {
        supervision.max_measurement_age_ticks = self.max_measurement_age_ticks;
        supervision.max_reference_age_ticks = self.max_reference_age_ticks;
    }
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

stable_codes! {
    /// The first byte of an encoded [`Rejection`] (stable values).
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum RejectionClass {
        /// [`Rejection::Blob`].
        Blob = 1,
        /// [`Rejection::Config`].
        Config = 2,
        /// [`Rejection::JointCountNotBuilt`].
        JointCountNotBuilt = 3,
    }
}

stable_codes! {
    /// The code of each [`BlobError`] variant in a [`Rejection`] (stable values).
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum BlobErrorCode {
        /// [`BlobError::BufferTooSmall`].
        BufferTooSmall = 1,
        /// [`BlobError::Truncated`].
        Truncated = 2,
        /// [`BlobError::BadMagic`].
        BadMagic = 3,
        /// [`BlobError::UnsupportedVersion`].
        UnsupportedVersion = 4,
        /// [`BlobError::JointCountMismatch`].
        JointCountMismatch = 5,
        /// [`BlobError::BadSpringTag`].
        BadSpringTag = 6,
        /// [`BlobError::ChecksumMismatch`].
        ChecksumMismatch = 7,
        /// [`BlobError::BadFeedforwardTag`].
        BadFeedforwardTag = 8,
        /// [`BlobError::BadVelocityFeedbackTag`].
        BadVelocityFeedbackTag = 9,
        /// [`BlobError::BadPresenceFlag`].
        BadPresenceFlag = 10,
        /// [`BlobError::SupervisionNotEncodable`].
        SupervisionNotEncodable = 11,
    }
}

/// `(code, a, b)`: the blob error's code and its two numbers (0 where it has fewer).
fn blob_error_code(e: &BlobError) -> (BlobErrorCode, u32, u32) {
    use BlobErrorCode as C;
    let w = |x: usize| u32::try_from(x).unwrap_or(u32::MAX);
    match *e {
        BlobError::BufferTooSmall { needed } => (C::BufferTooSmall, w(needed), 0),
        BlobError::Truncated { needed, found } => (C::Truncated, w(needed), w(found)),
        BlobError::BadMagic => (C::BadMagic, 0, 0),
        BlobError::UnsupportedVersion { found } => (C::UnsupportedVersion, u32::from(found), 0),
        BlobError::JointCountMismatch { found, expected } => {
            (C::JointCountMismatch, u32::from(found), u32::from(expected))
        }
        BlobError::BadSpringTag { joint, tag } => (C::BadSpringTag, u32::from(joint), u32::from(tag)),
        BlobError::ChecksumMismatch => (C::ChecksumMismatch, 0, 0),
        BlobError::BadFeedforwardTag { tag } => (C::BadFeedforwardTag, u32::from(tag), 0),
        BlobError::BadVelocityFeedbackTag { joint, tag } => {
            (C::BadVelocityFeedbackTag, u32::from(joint), u32::from(tag))
        }
        BlobError::BadPresenceFlag { flag } => (C::BadPresenceFlag, u32::from(flag), 0),
        BlobError::SupervisionNotEncodable => (C::SupervisionNotEncodable, 0, 0),
    }
}

/// The blob error [`blob_error_code`] encoded; `None` if a number does not fit its field.
fn blob_error_from_code(code: BlobErrorCode, a: u32, b: u32) -> Option<BlobError> {
    use BlobErrorCode as C;
    let small = |x: u32| u8::try_from(x).ok();
    Some(match code {
        C::BufferTooSmall => BlobError::BufferTooSmall { needed: a as usize },
        C::Truncated => BlobError::Truncated { needed: a as usize, found: b as usize },
        C::BadMagic => BlobError::BadMagic,
        C::UnsupportedVersion => BlobError::UnsupportedVersion { found: u16::try_from(a).ok()? },
        C::JointCountMismatch => BlobError::JointCountMismatch { found: small(a)?, expected: small(b)? },
        C::BadSpringTag => BlobError::BadSpringTag { joint: small(a)?, tag: small(b)? },
        C::ChecksumMismatch => BlobError::ChecksumMismatch,
        C::BadFeedforwardTag => BlobError::BadFeedforwardTag { tag: small(a)? },
        C::BadVelocityFeedbackTag => BlobError::BadVelocityFeedbackTag { joint: small(a)?, tag: small(b)? },
        C::BadPresenceFlag => BlobError::BadPresenceFlag { flag: small(a)? },
        C::SupervisionNotEncodable => BlobError::SupervisionNotEncodable,
    })
}

impl Rejection {
    /// Encode as `class, code, …` ([`REJECTION_BYTES`], [`RejectionClass`]): class 1 blob error
    /// ([`BlobErrorCode`], two bytes reserved, two u32 fields), class 2 validation error
    /// ([`ConfigErrorCode`], field or column, joint or row, two f64 fields: the
    /// [`ConfigError::parts`]), class 3 joint count not built (count).
    pub fn encode(&self) -> [u8; REJECTION_BYTES] {
        let mut out = [0u8; REJECTION_BYTES];
        match self {
            Rejection::Blob(e) => {
                let (code, a, b) = blob_error_code(e);
                out[0] = RejectionClass::Blob.code();
                out[1] = code.code();
                out[4..8].copy_from_slice(&a.to_le_bytes());
                out[8..12].copy_from_slice(&b.to_le_bytes());
            }
            Rejection::Config(e) => {
                let p = e.parts();
                let field_or_col = match p.field {
                    Some(field) => field.code(),
                    None => p.col,
                };
                out[..4].copy_from_slice(&[RejectionClass::Config.code(), p.code.code(), field_or_col, p.joint]);
                out[4..12].copy_from_slice(&p.x.to_le_bytes());
                out[12..20].copy_from_slice(&p.y.to_le_bytes());
            }
            Rejection::JointCountNotBuilt { joints } => {
                out[0] = RejectionClass::JointCountNotBuilt.code();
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
        match RejectionClass::from_code(b[0]).ok_or(LinkError::BadPayload)? {
            RejectionClass::Blob => {
                let code = BlobErrorCode::from_code(b[1]).ok_or(LinkError::BadPayload)?;
                let e = blob_error_from_code(code, u32_at(4), u32_at(8)).ok_or(LinkError::BadPayload)?;
                Ok(Rejection::Blob(e))
            }
            RejectionClass::Config => {
                let parts = ConfigErrorParts {
                    code: ConfigErrorCode::from_code(b[1]).ok_or(LinkError::BadPayload)?,
                    field: Field::from_code(b[2]),
                    joint: b[3],
                    col: b[2],
                    x: f64_at(4),
                    y: f64_at(12),
                };
                ConfigError::from_parts(&parts).map(Rejection::Config).ok_or(LinkError::BadPayload)
            }
            RejectionClass::JointCountNotBuilt => Ok(Rejection::JointCountNotBuilt { joints: b[1] }),
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::error::PdBlock;
    use crate::wire::blob::crc32;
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
