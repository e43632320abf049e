//! Helpers shared by the fuzz targets in `fuzz_targets/`: valid starting points (the shipped
//! scenarios' configurations), the canonical form of a configuration blob, and the invariants
//! every controller output must satisfy. Not part of the main workspace (see `fuzz/run.sh`).

use fw_core::wire::blob::{blob_len, config_blob_len, crc32};
use fw_core::{Config, Controller, FaultCode, Measurement, Output, Real, Reference};
use host_sim::scenario::{SCENARIOS_DIR, Scenario, scenario_path};
use std::path::Path;
use std::sync::OnceLock;

/// Shipped scenarios whose configurations seed the binary targets (1, 2, 3 and 6 joints).
pub const SEED_SCENARIOS: [&str; 4] = ["spong1", "planar2", "rrr3", "puma6"];

fn config_of<const M: usize>(name: &str) -> Config<M> {
    let s = Scenario::from_file(&scenario_path(name)).expect("shipped scenario parses");
    let arm = s.load_arm(Path::new(SCENARIOS_DIR)).expect("shipped arm loads");
    s.build::<M>(&arm).expect("shipped scenario builds").config
}

fn blob_of<const M: usize>(name: &str) -> Vec<u8> {
    let mut buf = vec![0u8; config_blob_len(M)];
    let n = config_of::<M>(name).to_blob(&mut buf).expect("shipped configuration encodes");
    buf.truncate(n);
    buf
}

/// The configuration blobs of [`SEED_SCENARIOS`], built once per process.
pub fn seed_blobs() -> &'static [Vec<u8>] {
    static BLOBS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    BLOBS.get_or_init(|| {
        vec![blob_of::<1>("spong1"), blob_of::<2>("planar2"), blob_of::<3>("rrr3"), blob_of::<6>("puma6")]
    })
}

/// A seed blob (picked by `pick`) with `patch` XORed over it from `offset`: a starting point
/// inside the format that random bytes alone would rarely reach.
pub fn patched_seed(pick: u8, offset: u16, patch: &[u8]) -> Vec<u8> {
    let seeds = seed_blobs();
    let mut blob = seeds[usize::from(pick) % seeds.len()].clone();
    let n = blob.len();
    for (k, b) in patch.iter().enumerate() {
        blob[(usize::from(offset) + k) % n] ^= b;
    }
    blob
}

/// Byte offsets inside an `M`-joint configuration blob (the table in `fw_core::wire::blob`,
/// written out again here so the target checks the decoder against a second reading of it).
struct ConfigLayout {
    joints: usize,
}

impl ConfigLayout {
    const FF: usize = 7;
    fn velocity(&self, i: usize) -> usize {
        16 + self.joints * 8 + i * 25
    }
    fn flag(&self) -> usize {
        self.velocity(self.joints) + 5 * self.joints * 8
    }
    fn damping(&self) -> usize {
        self.flag() + 1
    }
    fn r(&self) -> usize {
        self.damping() + self.joints * 8
    }
    fn model(&self) -> usize {
        self.r() + 4 * self.joints * self.joints * 8
    }
    fn model_joint(&self, i: usize) -> usize {
        self.model() + 32 + i * 161
    }
    fn model_crc(&self) -> usize {
        self.model() + blob_len(self.joints) - 4
    }
    fn crc(&self) -> usize {
        config_blob_len(self.joints) - 4
    }
}

/// Recompute both CRCs (the arm model's, then the whole configuration's) of an `M`-joint blob.
pub fn reseal_config(blob: &mut [u8], joints: usize) {
    let l = ConfigLayout { joints };
    if blob.len() < config_blob_len(joints) {
        return;
    }
    let crc = crc32(&blob[l.model()..l.model_crc()]);
    blob[l.model_crc()..l.model_crc() + 4].copy_from_slice(&crc.to_le_bytes());
    let crc = crc32(&blob[..l.crc()]);
    blob[l.crc()..l.crc() + 4].copy_from_slice(&crc.to_le_bytes());
}

/// What an encoder writes for the blob it decoded from `blob`: the same bytes with the slots
/// the format leaves unused set to 0 (the model's reserved byte, unused spring parameters, a
/// static `C_v`'s zero and pole, damping without its flag, `R` unless FF8 carries one) and
/// the CRCs recomputed; trailing bytes dropped.
pub fn canonical_config(blob: &[u8], joints: usize) -> Vec<u8> {
    let l = ConfigLayout { joints };
    let mut c = blob[..config_blob_len(joints)].to_vec();
    let zero = |c: &mut Vec<u8>, from: usize, len: usize| c[from..from + len].fill(0);
    for i in 0..joints {
        if c[l.velocity(i)] == 0 {
            zero(&mut c, l.velocity(i) + 1 + 8, 16);
        }
    }
    if c[l.flag()] == 0 {
        zero(&mut c, l.damping(), joints * 8);
    }
    if c[ConfigLayout::FF] != 3 {
        zero(&mut c, l.r(), 4 * joints * joints * 8);
    }
    zero(&mut c, l.model() + 7, 1);
    for i in 0..joints {
        let tag = l.model_joint(i) + 8;
        let used = match c[tag] {
            0 => 1,
            1 => 2,
            _ => 5,
        };
        zero(&mut c, tag + 1 + used * 8, (5 - used) * 8);
    }
    reseal_config(&mut c, joints);
    c
}

/// `M` f32 values from `bytes` at `*at` (0 past the end), advancing `*at`.
pub fn f32s<const M: usize>(bytes: &[u8], at: &mut usize) -> [f32; M] {
    core::array::from_fn(|_| {
        let mut b = [0u8; 4];
        for x in &mut b {
            *x = bytes.get(*at).copied().unwrap_or(0);
            *at += 1;
        }
        f32::from_le_bytes(b)
    })
}

/// A measurement and reference from `bytes` (6 × `M` f32).
pub fn tick_from<const M: usize>(bytes: &[u8], at: &mut usize) -> (Measurement<f32, M>, Reference<f32, M>) {
    let m = Measurement {
        link_angle_rad: f32s(bytes, at),
        link_velocity_rad_per_s: f32s(bytes, at),
        motor_angle_rad: f32s(bytes, at),
        motor_velocity_rad_per_s: f32s(bytes, at),
    };
    let r = Reference { link_angle_rad: f32s(bytes, at), link_velocity_rad_per_s: f32s(bytes, at) };
    (m, r)
}

/// What every output of `Controller::step` must satisfy, whatever the inputs: a finite torque
/// within the configured limit (`slack` relative, for the scalar's rounding of the limit), and
/// a fault, when latched, with a known code on an existing joint.
pub fn check_output<S: Real, const M: usize>(o: &Output<S, M>, config: &Config<M>, slack: f64) {
    for i in 0..M {
        let u = o.torque_nm[i].to_f64();
        let limit = config.limits.torque_limit_nm[i];
        assert!(u.is_finite(), "joint {i}: torque {u} not finite");
        assert!(u.abs() <= limit * (1.0 + slack), "joint {i}: |u| = {u} beyond the limit {limit}");
    }
    if let Some(f) = o.fault {
        assert!(FaultCode::from_code(f.code as u8) == Some(f.code), "fault code {} has no table entry", f.code as u8);
        assert!(usize::from(f.joint) < M, "fault on joint {} of {M}", f.joint);
        for i in 0..M {
            assert!(o.feedforward_torque_nm[i].to_f64() == 0.0, "feedforward not zero while faulted");
        }
    }
}

/// Step a validated controller through the ticks in `bytes` (at most `max_ticks`), checking
/// every output; then reset and replay the first tick, which must give the same output.
pub fn step_through<S: Real, const M: usize>(
    mut c: Controller<S, M>,
    config: &Config<M>,
    bytes: &[u8],
    max_ticks: usize,
    slack: f64,
) {
    let mut at = 0;
    let conv = |v: [f32; M]| v.map(|x| S::from_f64(f64::from(x)));
    let mut first = None;
    for _ in 0..max_ticks.max(1) {
        let (m, r) = tick_from::<M>(bytes, &mut at);
        let m = Measurement {
            link_angle_rad: conv(m.link_angle_rad),
            link_velocity_rad_per_s: conv(m.link_velocity_rad_per_s),
            motor_angle_rad: conv(m.motor_angle_rad),
            motor_velocity_rad_per_s: conv(m.motor_velocity_rad_per_s),
        };
        let r = Reference {
            link_angle_rad: conv(r.link_angle_rad),
            link_velocity_rad_per_s: conv(r.link_velocity_rad_per_s),
        };
        let o = c.step(&m, &r);
        check_output(&o, config, slack);
        first.get_or_insert((m, r, o));
        if at >= bytes.len() {
            break;
        }
    }
    if let Some((m, r, o)) = first {
        c.reset();
        let again = c.step(&m, &r);
        let bits = |o: &Output<S, M>| o.torque_nm.map(|x| x.to_f64().to_bits());
        assert_eq!(bits(&again), bits(&o), "the same first tick after reset gives another torque");
        assert_eq!(again.fault, o.fault);
    }
}

/// An in-memory byte stream for the link reader: `read_exact` fails at the end.
#[derive(Debug)]
pub struct Memory<'a> {
    /// The bytes.
    pub input: &'a [u8],
    /// Read position.
    pub at: usize,
}

impl Memory<'_> {
    /// Fill `buf` from the stream, or fail at its end.
    pub fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), ()> {
        let src = self.input.get(self.at..self.at + buf.len()).ok_or(())?;
        buf.copy_from_slice(src);
        self.at += buf.len();
        Ok(())
    }
}

/// The text of `data` if it is UTF-8 (the parsers read `&str`).
pub fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}
