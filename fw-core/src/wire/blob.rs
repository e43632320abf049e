//! Versioned binary encodings, so the firmware and the simulation use the same numbers:
//! [`ArmModelSpec`] (`host-sim export ARM --format blob` writes it) and the whole [`Config`]
//! (the host sends it to a drive, e.g. the QEMU closed loop; it embeds the model blob). The
//! firmware decodes them (from a flash page, a link) without allocation and without a panic
//! path; a decoded value still needs validation, like any configuration.
//!
//! Arm model, little-endian, version 1:
//!
//! | bytes | content |
//! |---|---|
//! | 4 | magic `FWAM` |
//! | 2 | format version (`1`) |
//! | 1 | joint count `M` |
//! | 1 | reserved (0) |
//! | 24 | gravity vector, 3 × f64 |
//! | `M` × 161 | per joint: gear ratio f64; spring tag u8 (0 linear, 1 cubic hardening, 2 harmonic drive) and five f64 slots (unused slots 0); origin xyz, rpy, axis (9 × f64); link mass, link COM (4 × f64); rotor mass f64 |
//! | 4 | CRC-32 (IEEE 802.3) of everything before it |
//!
//! Configuration, little-endian, version 1 (fixed length for a given `M`, so a drive can
//! reserve one buffer or flash page):
//!
//! | bytes | content |
//! |---|---|
//! | 4 | magic `FWCF` |
//! | 2 | format version (`1`) |
//! | 1 | joint count `M` |
//! | 1 | feedforward: 0 rigid baseline, 1 FF7, 2 FF8 with the springs' `R`, 3 FF8 with the `R` below |
//! | 8 | sample period, s, f64 |
//! | `M` × 8 | `K_p`, f64 |
//! | `M` × 25 | `C_v` per joint: tag u8 (0 static, 1 lead/lag), gain, zero, pole (3 × f64; unused 0) |
//! | 5 × `M` × 8 | limits, f64: torque, link angle, link velocity, motor angle, motor velocity (`M` each) |
//! | 1 | plant link damping given (0 or 1) |
//! | `M` × 8 | plant link damping `b_l`, f64 (0 when not given) |
//! | 4 × `M`² × 8 | `R_11, R_12, R_21, R_22`, row-major f64 (0 unless feedforward is 3) |
//! | [`blob_len`]`(M)` | the arm model blob above |
//! | 4 | CRC-32 of everything before it |

use crate::config::{Config, Limits};
use crate::feedback::VelocityFeedbackSpec;
use crate::feedforward::{FeedforwardSpec, RMatrix};
use crate::gravity::{GravitySpec, JointGravitySpec};
use crate::model::{ArmModelSpec, JointCount};
use crate::spring::SpringSpec;
use crate::supervision::Supervision;

/// `FWAM`.
pub const MAGIC: [u8; 4] = *b"FWAM";
/// Format version written by [`ArmModelSpec::to_blob`].
pub const VERSION: u16 = 1;
const HEADER_BYTES: usize = 8 + 24;
const JOINT_BYTES: usize = 8 + 1 + 5 * 8 + 9 * 8 + 4 * 8 + 8;

/// Encoded size of an `M`-joint model, bytes.
pub const fn blob_len(joints: usize) -> usize {
    HEADER_BYTES + joints * JOINT_BYTES + 4
}

/// `FWCF`.
pub const CONFIG_MAGIC: [u8; 4] = *b"FWCF";
/// Format version written by [`Config::to_blob`].
pub const CONFIG_VERSION: u16 = 1;
const CONFIG_HEADER_BYTES: usize = 8;

/// Encoded size of an `M`-joint configuration, bytes.
pub const fn config_blob_len(joints: usize) -> usize {
    CONFIG_HEADER_BYTES + 8 + joints * (8 + 25 + 5 * 8 + 8) + 1 + 4 * joints * joints * 8 + blob_len(joints) + 4
}

/// The joint count a configuration blob announces, read before choosing the `M` to decode
/// with (firmware built for several shapes).
pub fn config_joint_count(blob: &[u8]) -> Result<u8, BlobError> {
    match blob {
        [a, b, c, d, v0, v1, m, ..] => {
            if [*a, *b, *c, *d] != CONFIG_MAGIC {
                return Err(BlobError::BadMagic);
            }
            let version = u16::from_le_bytes([*v0, *v1]);
            if version != CONFIG_VERSION {
                return Err(BlobError::UnsupportedVersion { found: version });
            }
            Ok(*m)
        }
        _ => Err(BlobError::Truncated { needed: CONFIG_HEADER_BYTES, found: blob.len() }),
    }
}

/// Why a blob could not be encoded or decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum BlobError {
    /// The output buffer is smaller than [`blob_len`].
    BufferTooSmall {
        /// Bytes needed.
        needed: usize,
    },
    /// The input is shorter than the model it announces.
    Truncated {
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        found: usize,
    },
    /// Not a model blob.
    BadMagic,
    /// A version this firmware does not read.
    UnsupportedVersion {
        /// The blob's version.
        found: u16,
    },
    /// The blob describes another joint count than the controller is built for.
    JointCountMismatch {
        /// In the blob.
        found: u8,
        /// Compiled in.
        expected: u8,
    },
    /// Unknown spring type.
    BadSpringTag {
        /// Zero-based joint.
        joint: u8,
        /// The tag.
        tag: u8,
    },
    /// The CRC does not match: corrupted or partially written.
    ChecksumMismatch,
    /// Unknown feedforward mode in a configuration blob.
    BadFeedforwardTag {
        /// The tag.
        tag: u8,
    },
    /// Unknown velocity-feedback type in a configuration blob.
    BadVelocityFeedbackTag {
        /// Zero-based joint.
        joint: u8,
        /// The tag.
        tag: u8,
    },
    /// The "plant link damping given" byte is neither 0 nor 1.
    BadPresenceFlag {
        /// The byte.
        flag: u8,
    },
    /// The configuration sets [`crate::Supervision`], which format version 1 does not carry:
    /// [`Config::to_blob`] refuses rather than drop it silently.
    SupervisionNotEncodable,
}

impl core::fmt::Display for BlobError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            BlobError::BufferTooSmall { needed } => write!(f, "buffer too small: {needed} bytes needed"),
            BlobError::Truncated { needed, found } => write!(f, "blob truncated: {found} of {needed} bytes"),
            BlobError::BadMagic => write!(f, "not an arm-model blob (bad magic)"),
            BlobError::UnsupportedVersion { found } => {
                write!(f, "unsupported blob version {found} (this build reads {VERSION})")
            }
            BlobError::JointCountMismatch { found, expected } => {
                write!(f, "blob has {found} joints, controller built for {expected}")
            }
            BlobError::BadSpringTag { joint, tag } => write!(f, "joint {joint}: unknown spring type {tag}"),
            BlobError::ChecksumMismatch => write!(f, "blob checksum mismatch"),
            BlobError::BadFeedforwardTag { tag } => write!(f, "unknown feedforward mode {tag}"),
            BlobError::BadVelocityFeedbackTag { joint, tag } => {
                write!(f, "joint {joint}: unknown velocity feedback type {tag}")
            }
            BlobError::BadPresenceFlag { flag } => write!(f, "plant damping flag {flag} (expected 0 or 1)"),
            BlobError::SupervisionNotEncodable => {
                write!(f, "the configuration blob (version {CONFIG_VERSION}) cannot carry fault supervision")
            }
        }
    }
}

impl core::error::Error for BlobError {}

/// CRC-32/IEEE (reflected, polynomial 0xEDB88320), bitwise: small and only run at start-up.
pub fn crc32(bytes: &[u8]) -> u32 {
    crc32_update(0, bytes)
}

/// Continue a CRC-32 over more bytes: `crc32_update(crc32(a), b) == crc32(a ‖ b)`, so a framed
/// message can be checked without copying its parts together.
pub fn crc32_update(crc: u32, bytes: &[u8]) -> u32 {
    let mut crc = !crc;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            let mask = (crc & 1).wrapping_neg();
            crc = (crc >> 1) ^ (0xEDB8_8320 & mask);
        }
    }
    !crc
}

struct Writer<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    fn bytes(&mut self, b: &[u8]) {
        if let Some(dst) = self.buf.get_mut(self.at..self.at + b.len()) {
            dst.copy_from_slice(b);
        }
        self.at += b.len();
    }
    fn f64(&mut self, v: f64) {
        self.bytes(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }
}

struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        if let Some(src) = self.buf.get(self.at..self.at + N) {
            out.copy_from_slice(src);
        }
        self.at += N;
        out
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take::<8>())
    }
    fn f64x3(&mut self) -> [f64; 3] {
        [self.f64(), self.f64(), self.f64()]
    }
    fn f64s<const M: usize>(&mut self) -> [f64; M] {
        let mut out = [0.0; M];
        for o in &mut out {
            *o = self.f64();
        }
        out
    }
    fn mat<const M: usize>(&mut self) -> [[f64; M]; M] {
        let mut out = [[0.0; M]; M];
        for row in &mut out {
            *row = self.f64s();
        }
        out
    }
}

/// Check magic, version, joint count, length and CRC; returns the body (without the CRC).
fn checked_body<const M: usize>(
    blob: &[u8],
    magic: [u8; 4],
    version: u16,
    header: usize,
    needed: usize,
) -> Result<&[u8], BlobError> {
    if blob.len() < header {
        return Err(BlobError::Truncated { needed: header, found: blob.len() });
    }
    let mut r = Reader { buf: blob, at: 0 };
    if r.take::<4>() != magic {
        return Err(BlobError::BadMagic);
    }
    let found = u16::from_le_bytes(r.take::<2>());
    if found != version {
        return Err(BlobError::UnsupportedVersion { found });
    }
    let [count] = r.take::<1>();
    if usize::from(count) != M {
        return Err(BlobError::JointCountMismatch { found: count, expected: M as u8 });
    }
    if blob.len() < needed {
        return Err(BlobError::Truncated { needed, found: blob.len() });
    }
    let (body, tail) = blob.split_at(needed - 4);
    let stored = tail.get(..4).and_then(|t| <[u8; 4]>::try_from(t).ok()).map_or(0, u32::from_le_bytes);
    if crc32(body) != stored {
        return Err(BlobError::ChecksumMismatch);
    }
    Ok(body)
}

impl<const M: usize> ArmModelSpec<M> {
    /// Encode into `buf` (at least [`blob_len`]`(M)` bytes); returns the length written.
    pub fn to_blob(&self, buf: &mut [u8]) -> Result<usize, BlobError> {
        let () = JointCount::<M>::OK;
        let needed = blob_len(M);
        if buf.len() < needed {
            return Err(BlobError::BufferTooSmall { needed });
        }
        let mut w = Writer { buf, at: 0 };
        w.bytes(&MAGIC);
        w.bytes(&VERSION.to_le_bytes());
        w.bytes(&[M as u8, 0]);
        w.f64s(&self.gravity.gravity_m_per_s2);
        for i in 0..M {
            w.f64(self.gear_ratio[i]);
            let (tag, p) = match self.springs[i] {
                SpringSpec::Linear { stiffness_link_side_nm_per_rad } => {
                    (0u8, [stiffness_link_side_nm_per_rad, 0.0, 0.0, 0.0, 0.0])
                }
                SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad, cubic_link_side_nm_per_rad3 } => {
                    (1, [stiffness_link_side_nm_per_rad, cubic_link_side_nm_per_rad3, 0.0, 0.0, 0.0])
                }
                SpringSpec::HarmonicDrive {
                    k1_link_side_nm_per_rad,
                    k2_link_side_nm_per_rad,
                    k3_link_side_nm_per_rad,
                    t1_link_side_nm,
                    t2_link_side_nm,
                } => (
                    2,
                    [
                        k1_link_side_nm_per_rad,
                        k2_link_side_nm_per_rad,
                        k3_link_side_nm_per_rad,
                        t1_link_side_nm,
                        t2_link_side_nm,
                    ],
                ),
            };
            w.bytes(&[tag]);
            w.f64s(&p);
            let j = &self.gravity.joints[i];
            w.f64s(&j.origin_xyz_m);
            w.f64s(&j.origin_rpy_rad);
            w.f64s(&j.axis);
            w.f64(j.link_mass_kg);
            w.f64s(&j.link_com_m);
            w.f64(j.rotor_mass_kg);
        }
        let body_len = w.at;
        let crc = crc32(w.buf.get(..body_len).unwrap_or(&[]));
        w.bytes(&crc.to_le_bytes());
        Ok(w.at)
    }

    /// Decode a blob written by [`Self::to_blob`]. The result still needs
    /// [`ArmModelSpec::validate`] (or [`crate::Config::validate`]), like any configuration.
    pub fn from_blob(blob: &[u8]) -> Result<Self, BlobError> {
        let () = JointCount::<M>::OK;
        let body = checked_body::<M>(blob, MAGIC, VERSION, HEADER_BYTES, blob_len(M))?;
        let mut r = Reader { buf: body, at: 8 };
        let gravity_m_per_s2 = r.f64x3();
        let mut gear_ratio = [0.0; M];
        let mut springs = [SpringSpec::Linear { stiffness_link_side_nm_per_rad: 0.0 }; M];
        let mut joints = [JointGravitySpec::revolute([0.0; 3], [0.0, 0.0, 1.0]); M];
        for i in 0..M {
            gear_ratio[i] = r.f64();
            let [tag] = r.take::<1>();
            let p = [r.f64(), r.f64(), r.f64(), r.f64(), r.f64()];
            springs[i] = match tag {
                0 => SpringSpec::Linear { stiffness_link_side_nm_per_rad: p[0] },
                1 => SpringSpec::CubicHardening {
                    stiffness_link_side_nm_per_rad: p[0],
                    cubic_link_side_nm_per_rad3: p[1],
                },
                2 => SpringSpec::HarmonicDrive {
                    k1_link_side_nm_per_rad: p[0],
                    k2_link_side_nm_per_rad: p[1],
                    k3_link_side_nm_per_rad: p[2],
                    t1_link_side_nm: p[3],
                    t2_link_side_nm: p[4],
                },
                tag => return Err(BlobError::BadSpringTag { joint: i as u8, tag }),
            };
            joints[i] = JointGravitySpec {
                origin_xyz_m: r.f64x3(),
                origin_rpy_rad: r.f64x3(),
                axis: r.f64x3(),
                link_mass_kg: r.f64(),
                link_com_m: r.f64x3(),
                rotor_mass_kg: r.f64(),
            };
        }
        Ok(ArmModelSpec { gear_ratio, springs, gravity: GravitySpec { gravity_m_per_s2, joints } })
    }
}

impl<const M: usize> Config<M> {
    /// Encode into `buf` (at least [`config_blob_len`]`(M)` bytes); returns the length written.
    /// A configuration with [`Config::supervision`] set is refused
    /// ([`BlobError::SupervisionNotEncodable`]): this version does not carry it.
    pub fn to_blob(&self, buf: &mut [u8]) -> Result<usize, BlobError> {
        let () = JointCount::<M>::OK;
        if self.supervision != Supervision::OFF {
            return Err(BlobError::SupervisionNotEncodable);
        }
        let needed = config_blob_len(M);
        if buf.len() < needed {
            return Err(BlobError::BufferTooSmall { needed });
        }
        let mut w = Writer { buf, at: 0 };
        w.bytes(&CONFIG_MAGIC);
        w.bytes(&CONFIG_VERSION.to_le_bytes());
        let (ff, r) = match self.feedforward {
            FeedforwardSpec::RigidNone => (0u8, None),
            FeedforwardSpec::Ff7 => (1, None),
            FeedforwardSpec::Ff8 { r: None } => (2, None),
            FeedforwardSpec::Ff8 { r: Some(r) } => (3, Some(r)),
        };
        w.bytes(&[M as u8, ff]);
        w.f64(self.sample_period_s);
        w.f64s(&self.position_gain_nm_per_rad);
        for v in &self.velocity_feedback {
            let (tag, p) = match *v {
                VelocityFeedbackSpec::Static { gain_nm_s_per_rad } => (0u8, [gain_nm_s_per_rad, 0.0, 0.0]),
                VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad, zero_rad_per_s, pole_rad_per_s } => {
                    (1, [gain_nm_s_per_rad, zero_rad_per_s, pole_rad_per_s])
                }
            };
            w.bytes(&[tag]);
            w.f64s(&p);
        }
        let l = &self.limits;
        for a in [
            &l.torque_limit_nm,
            &l.link_angle_limit_rad,
            &l.link_velocity_limit_rad_per_s,
            &l.motor_angle_limit_rad,
            &l.motor_velocity_limit_rad_per_s,
        ] {
            w.f64s(a);
        }
        match self.plant_link_damping_nm_s_per_rad {
            Some(b) => {
                w.bytes(&[1]);
                w.f64s(&b);
            }
            None => {
                w.bytes(&[0]);
                w.f64s(&[0.0; M]);
            }
        }
        let zero = [[0.0; M]; M];
        let r = r.unwrap_or(RMatrix { r11: zero, r12: zero, r21: zero, r22: zero });
        for block in [&r.r11, &r.r12, &r.r21, &r.r22] {
            for row in block {
                w.f64s(row);
            }
        }
        let at = w.at;
        let model_len = self.model.to_blob(w.buf.get_mut(at..).unwrap_or(&mut []))?;
        w.at += model_len;
        let body_len = w.at;
        let crc = crc32(w.buf.get(..body_len).unwrap_or(&[]));
        w.bytes(&crc.to_le_bytes());
        Ok(w.at)
    }

    /// Decode a blob written by [`Self::to_blob`]. The result still needs [`Config::validate`];
    /// its supervision is [`Supervision::OFF`] (version 1 has none).
    pub fn from_blob(blob: &[u8]) -> Result<Self, BlobError> {
        let () = JointCount::<M>::OK;
        let body = checked_body::<M>(blob, CONFIG_MAGIC, CONFIG_VERSION, CONFIG_HEADER_BYTES, config_blob_len(M))?;
        let mut r = Reader { buf: body, at: 7 };
        let [ff] = r.take::<1>();
        let sample_period_s = r.f64();
        let position_gain_nm_per_rad = r.f64s::<M>();
        let mut velocity_feedback = [VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.0 }; M];
        for (i, v) in velocity_feedback.iter_mut().enumerate() {
            let [tag] = r.take::<1>();
            let [gain_nm_s_per_rad, zero_rad_per_s, pole_rad_per_s] = r.f64x3();
            *v = match tag {
                0 => VelocityFeedbackSpec::Static { gain_nm_s_per_rad },
                1 => VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad, zero_rad_per_s, pole_rad_per_s },
                tag => return Err(BlobError::BadVelocityFeedbackTag { joint: i as u8, tag }),
            };
        }
        let limits = Limits {
            torque_limit_nm: r.f64s(),
            link_angle_limit_rad: r.f64s(),
            link_velocity_limit_rad_per_s: r.f64s(),
            motor_angle_limit_rad: r.f64s(),
            motor_velocity_limit_rad_per_s: r.f64s(),
        };
        let [flag] = r.take::<1>();
        let damping = r.f64s::<M>();
        let plant_link_damping_nm_s_per_rad = match flag {
            0 => None,
            1 => Some(damping),
            flag => return Err(BlobError::BadPresenceFlag { flag }),
        };
        let user_r = RMatrix { r11: r.mat(), r12: r.mat(), r21: r.mat(), r22: r.mat() };
        let feedforward = match ff {
            0 => FeedforwardSpec::RigidNone,
            1 => FeedforwardSpec::Ff7,
            2 => FeedforwardSpec::Ff8 { r: None },
            3 => FeedforwardSpec::Ff8 { r: Some(user_r) },
            tag => return Err(BlobError::BadFeedforwardTag { tag }),
        };
        let model = ArmModelSpec::from_blob(blob.get(r.at..).unwrap_or(&[]))?;
        Ok(Config {
            model,
            feedforward,
            position_gain_nm_per_rad,
            velocity_feedback,
            sample_period_s,
            limits,
            plant_link_damping_nm_s_per_rad,
            supervision: Supervision::OFF,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gravity::tests::spatial6;

    fn model() -> ArmModelSpec<6> {
        ArmModelSpec {
            gear_ratio: [100.0, 120.0, 80.0, 60.0, 50.0, 50.5],
            springs: [
                SpringSpec::Linear { stiffness_link_side_nm_per_rad: 2.0e4 },
                SpringSpec::CubicHardening {
                    stiffness_link_side_nm_per_rad: 1.0e4,
                    cubic_link_side_nm_per_rad3: 3.0e8,
                },
                SpringSpec::HarmonicDrive {
                    k1_link_side_nm_per_rad: 3.1e4,
                    k2_link_side_nm_per_rad: 5.0e4,
                    k3_link_side_nm_per_rad: 5.7e4,
                    t1_link_side_nm: 14.0,
                    t2_link_side_nm: 48.0,
                },
                SpringSpec::Linear { stiffness_link_side_nm_per_rad: 5.0e3 },
                SpringSpec::Linear { stiffness_link_side_nm_per_rad: 4.0e3 },
                SpringSpec::Linear { stiffness_link_side_nm_per_rad: 1.0 / 3.0 },
            ],
            gravity: spatial6(),
        }
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let m = model();
        let mut buf = [0u8; blob_len(6)];
        let n = m.to_blob(&mut buf).unwrap();
        assert_eq!(n, blob_len(6));
        assert_eq!(ArmModelSpec::<6>::from_blob(&buf).unwrap(), m);
    }

    #[test]
    fn crc_matches_the_standard_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32_update(crc32(b"1234"), b"56789"), 0xCBF4_3926);
    }

    #[test]
    fn corrupt_or_mismatched_blobs_are_rejected() {
        let m = model();
        let mut buf = [0u8; blob_len(6)];
        m.to_blob(&mut buf).unwrap();
        let mut flipped = buf;
        flipped[100] ^= 0x10;
        assert_eq!(ArmModelSpec::<6>::from_blob(&flipped), Err(BlobError::ChecksumMismatch));
        assert_eq!(ArmModelSpec::<5>::from_blob(&buf), Err(BlobError::JointCountMismatch { found: 6, expected: 5 }));
        assert_eq!(
            ArmModelSpec::<6>::from_blob(&buf[..200]),
            Err(BlobError::Truncated { needed: blob_len(6), found: 200 })
        );
        let mut bad = buf;
        bad[0] = b'X';
        assert_eq!(ArmModelSpec::<6>::from_blob(&bad), Err(BlobError::BadMagic));
        let mut v2 = buf;
        v2[4] = 2;
        assert_eq!(ArmModelSpec::<6>::from_blob(&v2), Err(BlobError::UnsupportedVersion { found: 2 }));
        let mut small = [0u8; 10];
        assert_eq!(m.to_blob(&mut small), Err(BlobError::BufferTooSmall { needed: blob_len(6) }));
    }

    fn config() -> Config<6> {
        let m = model();
        let r = crate::feedforward::RMatrix::spring_linear_part(&m.validate().unwrap());
        Config {
            model: m,
            feedforward: FeedforwardSpec::Ff8 { r: Some(r) },
            position_gain_nm_per_rad: [1.0, 0.5, 0.25, 0.1, 0.05, 1.0 / 3.0],
            velocity_feedback: core::array::from_fn(|i| {
                if i % 2 == 0 {
                    VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.01 * (i + 1) as f64 }
                } else {
                    VelocityFeedbackSpec::LeadLag {
                        gain_nm_s_per_rad: 0.02,
                        zero_rad_per_s: 30.0,
                        pole_rad_per_s: 600.0,
                    }
                }
            }),
            sample_period_s: 1e-4,
            limits: Limits {
                torque_limit_nm: [3.0, 2.0, 1.0, 0.5, 0.25, 0.125],
                link_angle_limit_rad: [6.0; 6],
                link_velocity_limit_rad_per_s: [20.0; 6],
                motor_angle_limit_rad: [700.0; 6],
                motor_velocity_limit_rad_per_s: [4000.0; 6],
            },
            plant_link_damping_nm_s_per_rad: Some([0.1, 0.2, 0.3, 0.0, 0.5, 0.6]),
            supervision: crate::Supervision::OFF,
        }
    }

    /// Recompute the trailing CRC after tampering, to reach the checks behind it.
    fn reseal(buf: &mut [u8]) {
        let n = buf.len() - 4;
        let crc = crc32(&buf[..n]);
        buf[n..].copy_from_slice(&crc.to_le_bytes());
    }

    #[test]
    fn config_round_trip_is_bit_exact_for_every_mode() {
        let full = config();
        let mut buf = [0u8; config_blob_len(6)];
        for ff in [FeedforwardSpec::RigidNone, FeedforwardSpec::Ff7, FeedforwardSpec::Ff8 { r: None }, full.feedforward]
        {
            for damping in [None, full.plant_link_damping_nm_s_per_rad] {
                let c = Config { feedforward: ff, plant_link_damping_nm_s_per_rad: damping, ..full };
                assert_eq!(c.to_blob(&mut buf), Ok(config_blob_len(6)));
                assert_eq!(config_joint_count(&buf), Ok(6));
                assert_eq!(Config::<6>::from_blob(&buf), Ok(c));
            }
        }
        // The decoded configuration validates like the original.
        let back = Config::<6>::from_blob(&buf).unwrap();
        assert_eq!(back.validate::<f32>().is_ok(), full.validate::<f32>().is_ok());
    }

    #[test]
    fn corrupt_or_mismatched_config_blobs_are_rejected() {
        let c = config();
        let mut buf = [0u8; config_blob_len(6)];
        c.to_blob(&mut buf).unwrap();
        for at in [7, 100, config_blob_len(6) - 100, config_blob_len(6) - 1] {
            let mut flipped = buf;
            flipped[at] ^= 0x01;
            assert_eq!(Config::<6>::from_blob(&flipped), Err(BlobError::ChecksumMismatch), "byte {at}");
        }
        assert_eq!(Config::<2>::from_blob(&buf), Err(BlobError::JointCountMismatch { found: 6, expected: 2 }));
        let n = config_blob_len(6);
        assert_eq!(Config::<6>::from_blob(&buf[..n - 1]), Err(BlobError::Truncated { needed: n, found: n - 1 }));
        assert_eq!(Config::<6>::from_blob(&buf[..3]), Err(BlobError::Truncated { needed: 8, found: 3 }));
        assert_eq!(config_joint_count(&buf[..3]), Err(BlobError::Truncated { needed: 8, found: 3 }));
        // An arm-model blob is not a configuration blob.
        let mut model = [0u8; blob_len(6)];
        c.model.to_blob(&mut model).unwrap();
        assert_eq!(Config::<6>::from_blob(&model), Err(BlobError::BadMagic));
        assert_eq!(config_joint_count(&model), Err(BlobError::BadMagic));
        let mut v2 = buf;
        v2[4] = 2;
        assert_eq!(Config::<6>::from_blob(&v2), Err(BlobError::UnsupportedVersion { found: 2 }));
        assert_eq!(config_joint_count(&v2), Err(BlobError::UnsupportedVersion { found: 2 }));
        let mut small = [0u8; 100];
        assert_eq!(c.to_blob(&mut small), Err(BlobError::BufferTooSmall { needed: n }));
        // Tags behind a valid CRC.
        let mut ff = buf;
        ff[7] = 9;
        reseal(&mut ff);
        assert_eq!(Config::<6>::from_blob(&ff), Err(BlobError::BadFeedforwardTag { tag: 9 }));
        let joint1_tag = 8 + 8 + 6 * 8 + 25;
        let mut cv = buf;
        cv[joint1_tag] = 7;
        reseal(&mut cv);
        assert_eq!(Config::<6>::from_blob(&cv), Err(BlobError::BadVelocityFeedbackTag { joint: 1, tag: 7 }));
        let flag_at = 8 + 8 + 6 * (8 + 25 + 40);
        let mut flag = buf;
        flag[flag_at] = 2;
        reseal(&mut flag);
        assert_eq!(Config::<6>::from_blob(&flag), Err(BlobError::BadPresenceFlag { flag: 2 }));
        // The embedded model keeps its own CRC.
        let model_at = n - 4 - blob_len(6);
        let mut inner = buf;
        inner[model_at + 40] ^= 0x40;
        reseal(&mut inner);
        assert_eq!(Config::<6>::from_blob(&inner), Err(BlobError::ChecksumMismatch));
    }
}
