//! Processor-in-the-loop stream format: what the host sends the emulated MCU (a controller
//! configuration, then one measurement + reference per tick) and what the MCU sends back (one
//! [`Output`] per tick). The host writes expected outputs in the same format, so agreement is a
//! byte comparison. Little-endian; configuration numbers in `f64` (validated on the target, as a
//! drive does at start-up), tick data in `f32`, exactly the values the host's `f32` step saw.
//!
//! Input: magic `PIL1`, `M` (u8), feedforward (u8: 0 rigid, 1 FF7, 2 FF8 with the springs' `R`),
//! 2 reserved bytes, tick count (u32), sample period (f64), `K_p` (`M` × f64), `C_v` per joint
//! (tag u8: 0 static, 1 lead/lag; then gain, zero, pole as f64), limits (5 × `M` × f64: torque,
//! link angle, link velocity, motor angle, motor velocity), the arm model as a
//! [`fw_core::blob`]; then per tick `θ_l, θ̇_l, θ_m, θ̇_m, θ_ld, θ̇_ld` (6 × `M` × f32).
//!
//! Output per tick: `u, u_ff, θ_md, θ̇_md` (4 × `M` × f32), saturated mask, inexact mask, fault
//! code, fault joint (4 × u8).
//!
//! The fixed-point (`Q32`) replay reads the same input: each `f32` tick value is converted with
//! [`tick_to_q32`] (exact widening to `f64`, then `Q32::from_f64`, an integer-exact rounding), and
//! writes [`output_len_q32`] bytes per tick: the four arrays as `Q32` raw bits (i64), then the
//! same 4 × u8. Integer arithmetic is the same on every target, so host and MCU must agree to
//! the bit.

use fw_core::blob::blob_len;
use fw_core::{
    ArmModelSpec, BlobError, Config, FeedforwardSpec, Limits, Measurement, Output, Q32, Real, Reference,
    VelocityFeedbackSpec,
};

/// `PIL1`.
pub const MAGIC: [u8; 4] = *b"PIL1";

/// Bytes of the configuration header for `M` joints.
pub const fn header_len(m: usize) -> usize {
    4 + 4 + 4 + 8 + m * 8 + m * (1 + 3 * 8) + 5 * m * 8 + blob_len(m)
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
    /// Bad feedforward or filter tag.
    BadTag,
    /// The arm model blob.
    Blob(BlobError),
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
    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.put(&x.to_le_bytes());
        }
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
    fn f64(&mut self) -> Result<f64, PilError> {
        Ok(f64::from_le_bytes(self.take()?))
    }
    fn f64s<const M: usize>(&mut self) -> Result<[f64; M], PilError> {
        let mut out = [0.0; M];
        for o in &mut out {
            *o = self.f64()?;
        }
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

/// The joint count announced by a stream header.
pub fn joint_count(header: &[u8]) -> Result<usize, PilError> {
    match header {
        [a, b, c, d, m, ..] if [*a, *b, *c, *d] == MAGIC => Ok(usize::from(*m)),
        _ => Err(PilError::BadMagic),
    }
}

/// Write the configuration header (at least [`header_len`] bytes); returns its length.
/// A user `R` for FF8 is not representable: the stream carries FF8 with the springs' `R`.
pub fn encode_header<const M: usize>(config: &Config<M>, ticks: u32, out: &mut [u8]) -> Result<usize, PilError> {
    if out.len() < header_len(M) {
        return Err(PilError::Truncated);
    }
    let mut w = W { buf: out, at: 0 };
    w.put(&MAGIC);
    let ff = match config.feedforward {
        FeedforwardSpec::RigidNone => 0u8,
        FeedforwardSpec::Ff7 => 1,
        FeedforwardSpec::Ff8 { r: None } => 2,
        FeedforwardSpec::Ff8 { r: Some(_) } => return Err(PilError::BadTag),
    };
    w.put(&[M as u8, ff, 0, 0]);
    w.put(&ticks.to_le_bytes());
    w.f64s(&[config.sample_period_s]);
    w.f64s(&config.position_gain_nm_per_rad);
    for v in &config.velocity_feedback {
        match *v {
            VelocityFeedbackSpec::Static { gain_nm_s_per_rad } => {
                w.put(&[0]);
                w.f64s(&[gain_nm_s_per_rad, 0.0, 0.0]);
            }
            VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad, zero_rad_per_s, pole_rad_per_s } => {
                w.put(&[1]);
                w.f64s(&[gain_nm_s_per_rad, zero_rad_per_s, pole_rad_per_s]);
            }
        }
    }
    let l = &config.limits;
    for a in [
        &l.torque_limit_nm,
        &l.link_angle_limit_rad,
        &l.link_velocity_limit_rad_per_s,
        &l.motor_angle_limit_rad,
        &l.motor_velocity_limit_rad_per_s,
    ] {
        w.f64s(a);
    }
    let at = w.at;
    let n = config.model.to_blob(w.buf.get_mut(at..).unwrap_or(&mut [])).map_err(PilError::Blob)?;
    Ok(at + n)
}

/// Read the configuration header: `(config, ticks, header length)`.
pub fn decode_header<const M: usize>(bytes: &[u8]) -> Result<(Config<M>, u32, usize), PilError> {
    let mut r = R { buf: bytes, at: 0 };
    if r.take::<4>()? != MAGIC {
        return Err(PilError::BadMagic);
    }
    let [m, ff, _, _] = r.take::<4>()?;
    if usize::from(m) != M {
        return Err(PilError::Blob(BlobError::JointCountMismatch { found: m, expected: M as u8 }));
    }
    let ticks = u32::from_le_bytes(r.take()?);
    let sample_period_s = r.f64()?;
    let position_gain_nm_per_rad = r.f64s::<M>()?;
    let mut velocity_feedback = [VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.0 }; M];
    for v in &mut velocity_feedback {
        let [tag] = r.take::<1>()?;
        let [g, z, p] = r.f64s::<3>()?;
        *v = match tag {
            0 => VelocityFeedbackSpec::Static { gain_nm_s_per_rad: g },
            1 => VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: g, zero_rad_per_s: z, pole_rad_per_s: p },
            _ => return Err(PilError::BadTag),
        };
    }
    let limits = Limits {
        torque_limit_nm: r.f64s()?,
        link_angle_limit_rad: r.f64s()?,
        link_velocity_limit_rad_per_s: r.f64s()?,
        motor_angle_limit_rad: r.f64s()?,
        motor_velocity_limit_rad_per_s: r.f64s()?,
    };
    let model = ArmModelSpec::<M>::from_blob(bytes.get(r.at..).unwrap_or(&[])).map_err(PilError::Blob)?;
    let feedforward = match ff {
        0 => FeedforwardSpec::RigidNone,
        1 => FeedforwardSpec::Ff7,
        2 => FeedforwardSpec::Ff8 { r: None },
        _ => return Err(PilError::BadTag),
    };
    let config = Config {
        model,
        feedforward,
        position_gain_nm_per_rad,
        velocity_feedback,
        sample_period_s,
        limits,
        plant_link_damping_nm_s_per_rad: None,
    };
    Ok((config, ticks, r.at + blob_len(M)))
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

    #[test]
    fn header_round_trips() {
        let model = crate::arms::planar2::ARM_MODEL;
        let config = Config {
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
        };
        let mut buf = std::vec![0u8; header_len(2)];
        let n = encode_header(&config, 77, &mut buf).unwrap();
        assert_eq!(n, header_len(2));
        assert_eq!(joint_count(&buf), Ok(2));
        let (back, ticks, len) = decode_header::<2>(&buf).unwrap();
        assert_eq!((back, ticks, len), (config, 77, n));
    }
}
