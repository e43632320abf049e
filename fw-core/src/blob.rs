//! A versioned binary encoding of [`ArmModelSpec`], so the firmware and the simulation use the
//! same numbers: `host-sim export ARM --format blob` writes it, the firmware decodes it (e.g.
//! from a flash page) without allocation.
//!
//! Layout, little-endian, version 1:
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

use crate::gravity::{GravitySpec, JointGravitySpec};
use crate::model::{ArmModelSpec, JointCount};
use crate::spring::SpringSpec;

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
        }
    }
}

impl core::error::Error for BlobError {}

/// CRC-32/IEEE (reflected, polynomial 0xEDB88320), bitwise: small and only run at start-up.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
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
        if blob.len() < HEADER_BYTES {
            return Err(BlobError::Truncated { needed: HEADER_BYTES, found: blob.len() });
        }
        let mut r = Reader { buf: blob, at: 0 };
        if r.take::<4>() != MAGIC {
            return Err(BlobError::BadMagic);
        }
        let version = u16::from_le_bytes(r.take::<2>());
        if version != VERSION {
            return Err(BlobError::UnsupportedVersion { found: version });
        }
        let [count, _] = r.take::<2>();
        if usize::from(count) != M {
            return Err(BlobError::JointCountMismatch { found: count, expected: M as u8 });
        }
        let needed = blob_len(M);
        if blob.len() < needed {
            return Err(BlobError::Truncated { needed, found: blob.len() });
        }
        let (body, tail) = blob.split_at(needed - 4);
        let stored = tail.get(..4).and_then(|t| <[u8; 4]>::try_from(t).ok()).map_or(0, u32::from_le_bytes);
        if crc32(body) != stored {
            return Err(BlobError::ChecksumMismatch);
        }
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
}
