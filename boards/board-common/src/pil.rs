//! Processor-in-the-loop stream format: what the host sends the emulated MCU (a controller
//! configuration, then one measurement + reference per tick) and what the MCU sends back (one
//! [`Output`] per tick). The host writes expected outputs in the same format, so agreement is a
//! byte comparison. Little-endian; the configuration is fw-core's [`fw_core::blob`] encoding
//! (`f64`, validated on the target, as a drive does at start-up), tick data in `f32`, exactly
//! the values the host's `f32` step saw. The tick and output records are also the payloads of
//! the lock-step link ([`crate::link`]).
//!
//! Input: magic `PIL2`, tick count (u32), the configuration blob
//! ([`fw_core::blob::config_blob_len`] bytes); then per tick `θ_l, θ̇_l, θ_m, θ̇_m, θ_ld, θ̇_ld`
//! (6 × `M` × f32).
//!
//! Output per tick: `u, u_ff, θ_md, θ̇_md` (4 × `M` × f32), saturated mask, inexact mask, fault
//! code (0: none), fault joint (4 × u8).
//!
//! The fixed-point (`Q32`) replay reads the same input: each `f32` tick value is converted with
//! [`tick_to_q32`] (exact widening to `f64`, then `Q32::from_f64`, an integer-exact rounding), and
//! writes [`output_len_q32`] bytes per tick: the four arrays as `Q32` raw bits (i64), then the
//! same 4 × u8. Integer arithmetic is the same on every target, so host and MCU must agree to
//! the bit.
//!
//! [`replay`] is the firmware's side, for every scalar ([`ReplayScalar`]) and any byte I/O: one
//! loop, so the FPU and the FPU-less builds cannot drift apart on the header they read.

use fw_core::blob::{config_blob_len, config_joint_count};
use fw_core::{
    BlobError, Config, ConfigError, Controller, Fault, FaultCode, JointMask, Measurement, Output, Q32, Real, Reference,
};

/// `PIL2` (version 1 carried its own configuration encoding).
pub const MAGIC: [u8; 4] = *b"PIL2";

/// Bytes before the configuration blob.
const PREFIX_BYTES: usize = 8;
/// Bytes of the stream header needed to learn the joint count.
pub const JOINT_COUNT_PREFIX_BYTES: usize = PREFIX_BYTES + 7;

/// Bytes of the configuration header for `M` joints.
pub const fn header_len(m: usize) -> usize {
    PREFIX_BYTES + config_blob_len(m)
}
/// Bytes of one input tick.
pub const fn tick_len(m: usize) -> usize {
    6 * m * 4
}
/// Bytes of one output tick.
pub const fn output_len(m: usize) -> usize {
    4 * m * 4 + 4
}
/// Bytes of one fixed-point output tick.
pub const fn output_len_q32(m: usize) -> usize {
    4 * m * 8 + 4
}

/// Why a stream could not be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PilError {
    /// Input shorter than announced.
    Truncated,
    /// Not a PIL stream.
    BadMagic,
    /// Unknown fault code in an output record.
    BadTag,
    /// The configuration blob.
    Blob(BlobError),
}

impl core::fmt::Display for PilError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PilError::Truncated => write!(f, "record truncated"),
            PilError::BadMagic => write!(f, "not a PIL stream (bad magic)"),
            PilError::BadTag => write!(f, "unknown fault code in an output record"),
            PilError::Blob(e) => write!(f, "configuration: {e}"),
        }
    }
}

struct W<'a> {
    buf: &'a mut [u8],
    at: usize,
}
impl W<'_> {
    fn put(&mut self, b: &[u8]) {
        if let Some(d) = self.buf.get_mut(self.at..self.at + b.len()) {
            d.copy_from_slice(b);
        }
        self.at += b.len();
    }
    fn f32s(&mut self, v: &[f32]) {
        for x in v {
            self.put(&x.to_le_bytes());
        }
    }
}

struct R<'a> {
    buf: &'a [u8],
    at: usize,
}
impl R<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], PilError> {
        let s = self.buf.get(self.at..self.at + N).ok_or(PilError::Truncated)?;
        self.at += N;
        let mut out = [0u8; N];
        out.copy_from_slice(s);
        Ok(out)
    }
    fn f32s<const M: usize>(&mut self) -> Result<[f32; M], PilError> {
        let mut out = [0.0; M];
        for o in &mut out {
            *o = f32::from_le_bytes(self.take()?);
        }
        Ok(out)
    }
}

/// The joint count announced by a stream header (at least [`JOINT_COUNT_PREFIX_BYTES`] bytes).
pub fn joint_count(header: &[u8]) -> Result<usize, PilError> {
    match header {
        [a, b, c, d, _, _, _, _, config @ ..] if [*a, *b, *c, *d] == MAGIC => {
            config_joint_count(config).map(usize::from).map_err(PilError::Blob)
        }
        _ => Err(PilError::BadMagic),
    }
}

/// Write the configuration header (at least [`header_len`] bytes); returns its length.
pub fn encode_header<const M: usize>(config: &Config<M>, ticks: u32, out: &mut [u8]) -> Result<usize, PilError> {
    let (prefix, rest) = out.split_at_mut_checked(PREFIX_BYTES).ok_or(PilError::Truncated)?;
    prefix[..4].copy_from_slice(&MAGIC);
    prefix[4..].copy_from_slice(&ticks.to_le_bytes());
    Ok(PREFIX_BYTES + config.to_blob(rest).map_err(PilError::Blob)?)
}

/// Read the configuration header: `(config, ticks, header length)`.
pub fn decode_header<const M: usize>(bytes: &[u8]) -> Result<(Config<M>, u32, usize), PilError> {
    let mut r = R { buf: bytes, at: 0 };
    if r.take::<4>()? != MAGIC {
        return Err(PilError::BadMagic);
    }
    let ticks = u32::from_le_bytes(r.take()?);
    let config = Config::<M>::from_blob(bytes.get(PREFIX_BYTES..).unwrap_or(&[])).map_err(PilError::Blob)?;
    Ok((config, ticks, header_len(M)))
}

/// Write one input tick (at least [`tick_len`] bytes).
pub fn encode_tick<const M: usize>(m: &Measurement<f32, M>, r: &Reference<f32, M>, out: &mut [u8]) {
    let mut w = W { buf: out, at: 0 };
    for a in [&m.link_angle_rad, &m.link_velocity_rad_per_s, &m.motor_angle_rad, &m.motor_velocity_rad_per_s] {
        w.f32s(a);
    }
    w.f32s(&r.link_angle_rad);
    w.f32s(&r.link_velocity_rad_per_s);
}

/// Read one input tick.
pub fn decode_tick<const M: usize>(bytes: &[u8]) -> Result<(Measurement<f32, M>, Reference<f32, M>), PilError> {
    let mut r = R { buf: bytes, at: 0 };
    let m = Measurement {
        link_angle_rad: r.f32s()?,
        link_velocity_rad_per_s: r.f32s()?,
        motor_angle_rad: r.f32s()?,
        motor_velocity_rad_per_s: r.f32s()?,
    };
    let reference = Reference { link_angle_rad: r.f32s()?, link_velocity_rad_per_s: r.f32s()? };
    Ok((m, reference))
}

/// Write one output tick (at least [`output_len`] bytes).
pub fn encode_output<const M: usize>(o: &Output<f32, M>, out: &mut [u8]) {
    let mut w = W { buf: out, at: 0 };
    for a in [&o.torque_nm, &o.feedforward_torque_nm, &o.motor_angle_desired_rad, &o.motor_velocity_desired_rad_per_s] {
        w.f32s(a);
    }
    let (code, joint) = o.fault.map_or((0, 0), |f| (f.code as u8, f.joint));
    w.put(&[o.saturated.0, o.feedforward_inexact.0, code, joint]);
}

/// Read one output tick.
pub fn decode_output<const M: usize>(bytes: &[u8]) -> Result<Output<f32, M>, PilError> {
    let mut r = R { buf: bytes, at: 0 };
    let torque_nm = r.f32s()?;
    let feedforward_torque_nm = r.f32s()?;
    let motor_angle_desired_rad = r.f32s()?;
    let motor_velocity_desired_rad_per_s = r.f32s()?;
    let [saturated, inexact, code, joint] = r.take::<4>()?;
    let fault = match code {
        0 => None,
        c => Some(Fault { code: FaultCode::from_code(c).ok_or(PilError::BadTag)?, joint }),
    };
    Ok(Output {
        torque_nm,
        feedforward_torque_nm,
        motor_angle_desired_rad,
        motor_velocity_desired_rad_per_s,
        saturated: JointMask(saturated),
        feedforward_inexact: JointMask(inexact),
        fault,
    })
}

/// An `f32` tick as the fixed-point controller reads it (host and firmware alike).
pub fn tick_to_q32<const M: usize>(
    m: &Measurement<f32, M>,
    r: &Reference<f32, M>,
) -> (Measurement<Q32, M>, Reference<Q32, M>) {
    let c = |v: &[f32; M]| v.map(|x| Q32::from_f64(f64::from(x)));
    (
        Measurement {
            link_angle_rad: c(&m.link_angle_rad),
            link_velocity_rad_per_s: c(&m.link_velocity_rad_per_s),
            motor_angle_rad: c(&m.motor_angle_rad),
            motor_velocity_rad_per_s: c(&m.motor_velocity_rad_per_s),
        },
        Reference { link_angle_rad: c(&r.link_angle_rad), link_velocity_rad_per_s: c(&r.link_velocity_rad_per_s) },
    )
}

/// Write one fixed-point output tick (at least [`output_len_q32`] bytes).
pub fn encode_output_q32<const M: usize>(o: &Output<Q32, M>, out: &mut [u8]) {
    let mut w = W { buf: out, at: 0 };
    for a in [&o.torque_nm, &o.feedforward_torque_nm, &o.motor_angle_desired_rad, &o.motor_velocity_desired_rad_per_s] {
        for x in a {
            w.put(&x.to_bits().to_le_bytes());
        }
    }
    let (code, joint) = o.fault.map_or((0, 0), |f| (f.code as u8, f.joint));
    w.put(&[o.saturated.0, o.feedforward_inexact.0, code, joint]);
}

/// A scalar the firmware replays a stream in: how its controller reads a recorded `f32` tick and
/// what output record it writes.
pub trait ReplayScalar: Real {
    /// What the replay's console line adds after the joint count (nothing for `f32`: its line
    /// predates the fixed-point build).
    const CONSOLE_TAG: &'static str;
    /// Bytes of one output record for `m` joints.
    fn record_len(m: usize) -> usize;
    /// A recorded tick as this scalar's controller reads it.
    fn from_tick<const M: usize>(
        m: Measurement<f32, M>,
        r: Reference<f32, M>,
    ) -> (Measurement<Self, M>, Reference<Self, M>);
    /// Write one output record (at least [`Self::record_len`] bytes).
    fn encode_record<const M: usize>(o: &Output<Self, M>, out: &mut [u8]);
}

impl ReplayScalar for f32 {
    const CONSOLE_TAG: &'static str = "";
    fn record_len(m: usize) -> usize {
        output_len(m)
    }
    fn from_tick<const M: usize>(
        m: Measurement<f32, M>,
        r: Reference<f32, M>,
    ) -> (Measurement<f32, M>, Reference<f32, M>) {
        (m, r)
    }
    fn encode_record<const M: usize>(o: &Output<f32, M>, out: &mut [u8]) {
        encode_output(o, out);
    }
}

impl ReplayScalar for Q32 {
    const CONSOLE_TAG: &'static str = ", Q32";
    fn record_len(m: usize) -> usize {
        output_len_q32(m)
    }
    fn from_tick<const M: usize>(
        m: Measurement<f32, M>,
        r: Reference<f32, M>,
    ) -> (Measurement<Q32, M>, Reference<Q32, M>) {
        tick_to_q32(&m, &r)
    }
    fn encode_record<const M: usize>(o: &Output<Q32, M>, out: &mut [u8]) {
        encode_output_q32(o, out);
    }
}

/// Most joints a stream can announce (fw-core's limit): the size of the replay's buffers.
const MAX_JOINTS: usize = 7;
/// The larger output record, so one buffer serves every [`ReplayScalar`].
const MAX_RECORD_BYTES: usize = output_len_q32(MAX_JOINTS);
const _: () = assert!(output_len(MAX_JOINTS) <= MAX_RECORD_BYTES);

/// What a finished replay did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Replayed {
    /// Ticks stepped (the header's count).
    pub ticks: u32,
    /// Joints of the stream.
    pub joints: usize,
}

/// Why a replay stopped; `E` is the I/O's error. Displays as the firmware's console line (the
/// details stay in the variant: formatting a [`ConfigError`]'s `f64` fields would link float
/// printing into the firmware).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ReplayError<E> {
    /// The input ended inside the header.
    ShortHeader(E),
    /// The joint-count prefix is not a PIL stream's.
    NotPil(PilError),
    /// [`replay`] has no controller built for this joint count.
    JointCountNotBuilt {
        /// Joints announced by the stream.
        joints: usize,
    },
    /// The header does not decode.
    BadHeader(PilError),
    /// fw-core's validation on the target rejected the configuration.
    Rejected(ConfigError),
    /// The output cannot be created.
    CreateOutput(E),
    /// The input ended before the announced ticks.
    Truncated(E),
    /// A tick record does not decode.
    BadTick(PilError),
    /// An output record could not be written.
    Write(E),
}

impl<E> core::fmt::Display for ReplayError<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ReplayError::ShortHeader(_) => "short header",
            ReplayError::NotPil(_) => "not a PIL stream",
            ReplayError::JointCountNotBuilt { .. } => "joint count not built into this firmware (1, 2, 6)",
            ReplayError::BadHeader(_) => "bad header",
            ReplayError::Rejected(_) => "configuration rejected",
            ReplayError::CreateOutput(_) => "cannot create the output",
            ReplayError::Truncated(_) => "stream truncated",
            ReplayError::BadTick(_) => "bad tick",
            ReplayError::Write(_) => "write failed",
        })
    }
}

/// Replay a stream on the target: read the header's joint-count prefix, then the rest of the
/// header for that count; validate the configuration (as a drive does at start-up); only then
/// create the output (a rejected stream leaves none), and step `S`'s controller on every tick,
/// writing its output record. `read_exact` fills its whole buffer or fails. Built for 1, 2 and 6
/// joints, the shipped arms.
pub fn replay<S: ReplayScalar, E, W: FnMut(&[u8]) -> Result<(), E>>(
    mut read_exact: impl FnMut(&mut [u8]) -> Result<(), E>,
    create_output: impl FnOnce() -> Result<W, E>,
) -> Result<Replayed, ReplayError<E>> {
    let mut header = [0u8; header_len(MAX_JOINTS)];
    read_exact(&mut header[..JOINT_COUNT_PREFIX_BYTES]).map_err(ReplayError::ShortHeader)?;
    match joint_count(&header).map_err(ReplayError::NotPil)? {
        1 => replay_m::<S, E, W, 1>(read_exact, create_output, &mut header),
        2 => replay_m::<S, E, W, 2>(read_exact, create_output, &mut header),
        6 => replay_m::<S, E, W, 6>(read_exact, create_output, &mut header),
        joints => Err(ReplayError::JointCountNotBuilt { joints }),
    }
}

fn replay_m<S: ReplayScalar, E, W: FnMut(&[u8]) -> Result<(), E>, const M: usize>(
    mut read_exact: impl FnMut(&mut [u8]) -> Result<(), E>,
    create_output: impl FnOnce() -> Result<W, E>,
    header: &mut [u8; header_len(MAX_JOINTS)],
) -> Result<Replayed, ReplayError<E>> {
    let header = &mut header[..header_len(M)];
    read_exact(&mut header[JOINT_COUNT_PREFIX_BYTES..]).map_err(ReplayError::ShortHeader)?;
    let (config, ticks, _) = decode_header::<M>(header).map_err(ReplayError::BadHeader)?;
    let mut controller: Controller<S, M> = config.validate().map_err(ReplayError::Rejected)?;
    let mut write_all = create_output().map_err(ReplayError::CreateOutput)?;
    let (mut tick, mut record) = ([0u8; tick_len(MAX_JOINTS)], [0u8; MAX_RECORD_BYTES]);
    let (tick, record) = (&mut tick[..tick_len(M)], &mut record[..S::record_len(M)]);
    for _ in 0..ticks {
        read_exact(tick).map_err(ReplayError::Truncated)?;
        let (m, r) = decode_tick::<M>(tick).map_err(ReplayError::BadTick)?;
        let (m, r) = S::from_tick(m, r);
        S::encode_record(&controller.step(&m, &r), record);
        write_all(record).map_err(ReplayError::Write)?;
    }
    Ok(Replayed { ticks, joints: M })
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use fw_core::{FeedforwardSpec, Limits, VelocityFeedbackSpec};

    fn planar2_config() -> Config<2> {
        let model = crate::arms::planar2::ARM_MODEL;
        Config {
            model,
            feedforward: FeedforwardSpec::Ff8 { r: None },
            position_gain_nm_per_rad: [1.0, 0.5],
            velocity_feedback: [
                VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.01 },
                VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: 0.02, zero_rad_per_s: 10.0, pole_rad_per_s: 90.0 },
            ],
            sample_period_s: 1e-4,
            limits: Limits {
                torque_limit_nm: [1.5, 0.8],
                link_angle_limit_rad: [6.0; 2],
                link_velocity_limit_rad_per_s: [20.0; 2],
                motor_angle_limit_rad: [700.0; 2],
                motor_velocity_limit_rad_per_s: [4000.0; 2],
            },
            plant_link_damping_nm_s_per_rad: None,
        }
    }

    #[test]
    fn header_round_trips() {
        let config = planar2_config();
        let mut buf = std::vec![0u8; header_len(2)];
        let n = encode_header(&config, 77, &mut buf).unwrap();
        assert_eq!(n, header_len(2));
        assert_eq!(joint_count(&buf), Ok(2));
        let (back, ticks, len) = decode_header::<2>(&buf).unwrap();
        assert_eq!((back, ticks, len), (config, 77, n));
        assert_eq!(joint_count(&buf[..JOINT_COUNT_PREFIX_BYTES]), Ok(2));
        assert_eq!(joint_count(b"PIL1xxxxxxxxxxxxxxx"), Err(PilError::BadMagic));
    }

    #[test]
    fn output_round_trips() {
        let o = Output::<f32, 2> {
            torque_nm: [0.5, -1.0e-7],
            feedforward_torque_nm: [f32::MIN_POSITIVE, 3.0],
            motor_angle_desired_rad: [-0.0, 100.0],
            motor_velocity_desired_rad_per_s: [1.0, 2.0],
            saturated: JointMask(2),
            feedforward_inexact: JointMask(1),
            fault: Some(Fault { code: FaultCode::ReferenceOutOfRange, joint: 1 }),
        };
        let mut buf = [0u8; output_len(2)];
        encode_output(&o, &mut buf);
        let back = decode_output::<2>(&buf).unwrap();
        assert_eq!(back, o);
        assert_eq!(back.motor_angle_desired_rad[0].to_bits(), (-0.0f32).to_bits());
        buf[output_len(2) - 2] = 99;
        assert_eq!(decode_output::<2>(&buf), Err(PilError::BadTag));
        assert_eq!(decode_output::<2>(&buf[..10]), Err(PilError::Truncated));
    }

    /// Ticks of a small tracking error around a moving reference.
    fn ticks(n: u32) -> std::vec::Vec<(Measurement<f32, 2>, Reference<f32, 2>)> {
        (0..n)
            .map(|k| {
                let t = k as f32 * 1e-3;
                let q = [0.3 * t, -0.2 * t];
                let m = Measurement {
                    link_angle_rad: q,
                    link_velocity_rad_per_s: [0.3, -0.2],
                    motor_angle_rad: [q[0] * 100.0 + 0.01, q[1] * 100.0],
                    motor_velocity_rad_per_s: [30.0, -20.0],
                };
                let r = Reference {
                    link_angle_rad: [q[0] + 0.05 * t, q[1] + 2.0 * t],
                    link_velocity_rad_per_s: [0.35, 1.8],
                };
                (m, r)
            })
            .collect()
    }

    /// A stream as host-sim writes it.
    fn stream(config: &Config<2>, ticks: &[(Measurement<f32, 2>, Reference<f32, 2>)]) -> std::vec::Vec<u8> {
        let mut bytes = std::vec![0u8; header_len(2)];
        encode_header(config, ticks.len() as u32, &mut bytes).unwrap();
        for (m, r) in ticks {
            let mut tick = [0u8; tick_len(2)];
            encode_tick(m, r, &mut tick);
            bytes.extend_from_slice(&tick);
        }
        bytes
    }

    /// The input ended.
    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Eof;

    /// [`replay`] over `input`: its result and the output, `None` if it created none.
    fn run<S: ReplayScalar>(input: &[u8]) -> (Result<Replayed, ReplayError<Eof>>, Option<std::vec::Vec<u8>>) {
        let mut rest = input;
        let read_exact = |buf: &mut [u8]| {
            let (head, tail) = rest.split_at_checked(buf.len()).ok_or(Eof)?;
            buf.copy_from_slice(head);
            rest = tail;
            Ok(())
        };
        let mut output = None;
        let slot = &mut output;
        let create_output = move || {
            // Moved out, so the sink may keep the borrow.
            let slot = slot;
            let out = slot.insert(std::vec::Vec::new());
            Ok(|record: &[u8]| {
                out.extend_from_slice(record);
                Ok(())
            })
        };
        let result = replay::<S, _, _>(read_exact, create_output);
        (result, output)
    }

    /// What the host writes: `S`'s controller stepped on the decoded ticks.
    fn expected<S: ReplayScalar>(
        config: &Config<2>,
        ticks: &[(Measurement<f32, 2>, Reference<f32, 2>)],
    ) -> std::vec::Vec<u8> {
        let mut c: Controller<S, 2> = config.validate().unwrap();
        let mut out = std::vec::Vec::new();
        for (m, r) in ticks {
            let (m, r) = S::from_tick(*m, *r);
            let mut record = std::vec![0u8; S::record_len(2)];
            S::encode_record(&c.step(&m, &r), &mut record);
            out.extend_from_slice(&record);
        }
        out
    }

    #[test]
    fn replay_writes_the_host_records_in_both_scalars() {
        let config = planar2_config();
        let ticks = ticks(300);
        let input = stream(&config, &ticks);
        let done = Ok(Replayed { ticks: 300, joints: 2 });
        let (result, out) = run::<f32>(&input);
        assert_eq!((result, out.unwrap()), (done, expected::<f32>(&config, &ticks)));
        let (result, out) = run::<Q32>(&input);
        let out = out.unwrap();
        assert_eq!(out.len(), 300 * output_len_q32(2));
        assert_eq!((result, out), (done, expected::<Q32>(&config, &ticks)));
        // The f32 records are the ones `decode_output` reads back.
        let (_, out) = run::<f32>(&input);
        let back = decode_output::<2>(&out.unwrap()[output_len(2)..2 * output_len(2)]).unwrap();
        let mut c: Controller<f32, 2> = config.validate().unwrap();
        c.step(&ticks[0].0, &ticks[0].1);
        assert_eq!(back, c.step(&ticks[1].0, &ticks[1].1));
    }

    #[test]
    fn replay_reports_what_stopped_it() {
        let config = planar2_config();
        let ticks = ticks(10);
        let input = stream(&config, &ticks);
        assert_eq!(run::<f32>(&[]), (Err(ReplayError::ShortHeader(Eof)), None));
        assert_eq!(run::<f32>(&input[..header_len(2) - 1]), (Err(ReplayError::ShortHeader(Eof)), None));
        let mut bad = input.clone();
        bad[0] = b'X';
        assert_eq!(run::<f32>(&bad), (Err(ReplayError::NotPil(PilError::BadMagic)), None));
        // The joint count sits in the configuration blob's header, ahead of its checksum.
        let mut three = input.clone();
        three[JOINT_COUNT_PREFIX_BYTES - 1] = 3;
        assert_eq!(run::<Q32>(&three), (Err(ReplayError::JointCountNotBuilt { joints: 3 }), None));
        let mut corrupt = input.clone();
        corrupt[header_len(2) - 1] ^= 1;
        let (result, out) = run::<f32>(&corrupt);
        assert!(matches!(result, Err(ReplayError::BadHeader(PilError::Blob(_)))), "{result:?}");
        assert_eq!(out, None);
        // Validation on the target refuses before any output exists.
        let rejected = stream(&Config { sample_period_s: -1e-4, ..config }, &ticks);
        let (result, out) = run::<Q32>(&rejected);
        assert!(matches!(result, Err(ReplayError::Rejected(_))), "{result:?}");
        assert_eq!(out, None);
        // A stream cut inside tick 7 keeps the seven records before it.
        let cut = &input[..header_len(2) + 7 * tick_len(2) + 5];
        let (result, out) = run::<f32>(cut);
        assert_eq!(result, Err(ReplayError::Truncated(Eof)));
        assert_eq!(out.unwrap(), expected::<f32>(&config, &ticks[..7]));
        assert_eq!(
            std::format!("{}", ReplayError::<Eof>::JointCountNotBuilt { joints: 3 }),
            "joint count not built into this firmware (1, 2, 6)"
        );
    }
}
