//! The firmware's side of the processor-in-the-loop stream ([`fw_core::wire::pil`]): [`replay`]
//! reads the header, validates the configuration on the target, steps the controller on every
//! tick and writes its output records, for every scalar ([`ReplayScalar`]) and any byte I/O: one
//! loop, so the FPU and the FPU-less builds cannot drift apart on the header they read.

use fw_core::wire::pil::{
    JOINT_COUNT_PREFIX_BYTES, PilError, decode_header, decode_tick, encode_output, encode_output_q32, header_len,
    joint_count, output_len, output_len_q32, tick_len, tick_to_q32,
};
use fw_core::{ConfigError, Controller, Measurement, Output, Q32, Real, Reference};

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
    use fw_core::wire::pil::{decode_output, encode_header, encode_tick};
    use fw_core::{Config, FeedforwardSpec, Limits, VelocityFeedbackSpec};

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
            supervision: fw_core::Supervision::OFF,
        }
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
