//! Processor-in-the-loop stream format: what the host sends the emulated MCU (a controller
//! configuration, then one measurement + reference per tick) and what the MCU sends back (one
//! [`Output`] per tick). The host writes expected outputs in the same format, so agreement is a
//! byte comparison. Little-endian; the configuration is the [`super::blob`] encoding
//! (`f64`, validated on the target, as a drive does at start-up), tick data in `f32`, exactly
//! the values the host's `f32` step saw. The tick and output records are also the payloads of
//! the lock-step link ([`super::link`]).
//!
//! Input: magic `PIL2`, tick count (u32), the configuration blob
//! ([`super::blob::config_blob_len`] bytes); then per tick `θ_l, θ̇_l, θ_m, θ̇_m, θ_ld, θ̇_ld`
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
//! The firmware's side, the replay loop over these records, is `board_common::pil::replay`.

use super::blob::{BlobError, config_blob_len, config_joint_count};
use crate::config::Config;
use crate::controller::{JointMask, Measurement, Output, Reference};
use crate::error::{Fault, FaultCode};
use crate::fixed_point::Q32;
use crate::scalar::Real;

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
        // The version-1 record has no slot for it: PIL runs use no slew limit.
        rate_limited: JointMask(0),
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

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::config::Limits;
    use crate::feedback::VelocityFeedbackSpec;
    use crate::feedforward::FeedforwardSpec;
    use crate::gravity::{GravitySpec, JointGravitySpec};
    use crate::model::ArmModelSpec;
    use crate::spring::SpringSpec;

    /// The shipped `planar2` arm (the numbers of `boards/board-common/src/arms/planar2.rs`).
    fn planar2_config() -> Config<2> {
        let joint = |xyz: [f64; 3], link_mass_kg: f64, com_x: f64| JointGravitySpec {
            link_mass_kg,
            link_com_m: [com_x, 0.0, 0.0],
            rotor_mass_kg: 0.8,
            ..JointGravitySpec::revolute(xyz, [0.0, -1.0, 0.0])
        };
        let model = ArmModelSpec {
            gear_ratio: [100.0, 80.0],
            springs: [
                SpringSpec::Linear { stiffness_link_side_nm_per_rad: 20000.0 },
                SpringSpec::Linear { stiffness_link_side_nm_per_rad: 10000.0 },
            ],
            gravity: GravitySpec {
                gravity_m_per_s2: [0.0, 0.0, -9.81],
                joints: [joint([0.0, 0.0, 0.4], 3.0, 0.25), joint([0.6, 0.0, 0.0], 2.0, 0.3)],
            },
        };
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
            supervision: crate::Supervision::OFF,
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
            rate_limited: JointMask(0),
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
}
