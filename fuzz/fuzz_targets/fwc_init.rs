//! `fwc_init` of the C ABI (`boards/fw-core-c`) on an arbitrary `fwc_config` (raw bytes, or a
//! shipped configuration with bytes XORed in), then `fwc_step` on arbitrary ticks. Never a
//! panic (it would abort a C caller); the return is `FWC_OK` or a documented `FWC_E_*` code,
//! equal to the code written to `error`, whose field and joint are in range; a controller it
//! builds gives finite torques within the configured limits with known fault codes, and the
//! same torque for the same first tick after `fwc_reset`.
#![no_main]

use fw_core::{Config, FaultCode, FeedforwardSpec, Field, SpringSpec, VelocityFeedbackSpec};
use fw_core_c::*;
use libfuzzer_sys::fuzz_target;
use std::mem::size_of;
use std::sync::OnceLock;

fn c_config<const M: usize>(c: &Config<M>) -> fwc_config {
    // SAFETY: fwc_config is plain old data (u8, u32, f64 and arrays of them): all-zero is valid.
    let mut o: fwc_config = unsafe { std::mem::zeroed() };
    o.joints = M as u8;
    o.feedforward = match c.feedforward {
        FeedforwardSpec::RigidNone => FWC_FF_RIGID,
        FeedforwardSpec::Ff7 => FWC_FF7,
        FeedforwardSpec::Ff8 { .. } => FWC_FF8,
    };
    let m = &c.model;
    o.gravity_m_per_s2 = m.gravity.gravity_m_per_s2;
    for i in 0..M {
        o.gear_ratio[i] = m.gear_ratio[i];
        o.spring[i] = match m.springs[i] {
            SpringSpec::Linear { stiffness_link_side_nm_per_rad: k } => {
                fwc_spring { kind: 0, p: [k, 0.0, 0.0, 0.0, 0.0] }
            }
            SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad: k, cubic_link_side_nm_per_rad3: k3 } => {
                fwc_spring { kind: 1, p: [k, k3, 0.0, 0.0, 0.0] }
            }
            SpringSpec::HarmonicDrive {
                k1_link_side_nm_per_rad: a,
                k2_link_side_nm_per_rad: b,
                k3_link_side_nm_per_rad: d,
                t1_link_side_nm: t1,
                t2_link_side_nm: t2,
            } => fwc_spring { kind: 2, p: [a, b, d, t1, t2] },
        };
        let j = &m.gravity.joints[i];
        o.joint[i] = fwc_joint {
            origin_xyz_m: j.origin_xyz_m,
            origin_rpy_rad: j.origin_rpy_rad,
            axis: j.axis,
            link_mass_kg: j.link_mass_kg,
            link_com_m: j.link_com_m,
            rotor_mass_kg: j.rotor_mass_kg,
        };
        o.position_gain_nm_per_rad[i] = c.position_gain_nm_per_rad[i];
        o.velocity[i] = match c.velocity_feedback[i] {
            VelocityFeedbackSpec::Static { gain_nm_s_per_rad } => {
                fwc_velocity_feedback { kind: 0, gain_nm_s_per_rad, zero_rad_per_s: 0.0, pole_rad_per_s: 0.0 }
            }
            VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad, zero_rad_per_s, pole_rad_per_s } => {
                fwc_velocity_feedback { kind: 1, gain_nm_s_per_rad, zero_rad_per_s, pole_rad_per_s }
            }
        };
        let l = &c.limits;
        o.torque_limit_nm[i] = l.torque_limit_nm[i];
        o.link_angle_limit_rad[i] = l.link_angle_limit_rad[i];
        o.link_velocity_limit_rad_per_s[i] = l.link_velocity_limit_rad_per_s[i];
        o.motor_angle_limit_rad[i] = l.motor_angle_limit_rad[i];
        o.motor_velocity_limit_rad_per_s[i] = l.motor_velocity_limit_rad_per_s[i];
    }
    o.sample_period_s = c.sample_period_s;
    o
}

/// The shipped configurations as `fwc_config`s (each accepted by `fwc_init`).
fn seeds() -> &'static [fwc_config] {
    static SEEDS: OnceLock<Vec<fwc_config>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let blobs = fuzz::seed_blobs();
        vec![
            c_config(&Config::<1>::from_blob(&blobs[0]).unwrap()),
            c_config(&Config::<2>::from_blob(&blobs[1]).unwrap()),
            c_config(&Config::<3>::from_blob(&blobs[2]).unwrap()),
            c_config(&Config::<6>::from_blob(&blobs[3]).unwrap()),
        ]
    })
}

fn bytes_of<T>(v: &mut T) -> &mut [u8] {
    // SAFETY: every T here is repr(C) plain old data, for which any byte pattern is valid.
    unsafe { std::slice::from_raw_parts_mut((v as *mut T).cast::<u8>(), size_of::<T>()) }
}

const CODES: [i32; 16] = [
    FWC_E_NULL,
    FWC_E_BAD_TAG,
    FWC_E_NON_FINITE,
    FWC_E_NOT_POSITIVE,
    FWC_E_NEGATIVE,
    FWC_E_SPRING_BREAKPOINTS,
    FWC_E_ZERO_AXIS,
    FWC_E_ANGLE_LIMIT_RANGE,
    FWC_E_R_NOT_SYMMETRIC,
    FWC_E_R12_SINGULAR,
    FWC_E_ASSUMPTION_6_1_MOTOR_BLOCK,
    FWC_E_ASSUMPTION_6_1_SCHUR,
    FWC_E_FILTER_NOT_PASSIVE,
    FWC_E_OUT_OF_SCALAR_RANGE,
    FWC_E_BELOW_SCALAR_RESOLUTION,
    FWC_E_LINK_SENSORS_NOT_READ,
];

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    let (cfg, ticks) = if mode & 1 == 0 {
        // SAFETY: plain old data, see `c_config`.
        let mut cfg: fwc_config = unsafe { std::mem::zeroed() };
        let b = bytes_of(&mut cfg);
        let n = rest.len().min(b.len());
        b[..n].copy_from_slice(&rest[..n]);
        (cfg, &rest[n..])
    } else {
        let [pick, o0, o1, n, body @ ..] = rest else { return };
        let (patch, ticks) = body.split_at(body.len().min(usize::from(*n % 16)));
        let mut cfg = seeds()[usize::from(*pick) % seeds().len()];
        let b = bytes_of(&mut cfg);
        let at = usize::from(u16::from_le_bytes([*o0, *o1]));
        for (k, x) in patch.iter().enumerate() {
            b[(at + k) % b.len()] ^= x;
        }
        (cfg, ticks)
    };
    let mut ctl = fwc_controller { opaque: [0; FWC_CONTROLLER_WORDS] };
    let mut err = fwc_error { code: 12345, field: 200, joint: 200 };
    // SAFETY: all three pointers are valid locals.
    let code = unsafe { fwc_init(&mut ctl, &cfg, &mut err) };
    assert_eq!(code, err.code, "return {code} but error.code {}", err.code);
    if code != FWC_OK {
        assert!(CODES.contains(&code), "undocumented code {code}");
        // The joint, or R's row (up to 2M − 1) for FWC_E_R_NOT_SYMMETRIC; the field code + 1.
        assert!(usize::from(err.joint) < 2 * FWC_MAX_JOINTS, "joint {}", err.joint);
        assert!(err.field == 0 || Field::from_code(err.field - 1).is_some(), "field {}", err.field);
        assert!(ctl.opaque.iter().all(|&w| w == 0), "a failed fwc_init wrote the controller");
        return;
    }
    let m = usize::from(cfg.joints);
    assert!((1..=FWC_MAX_JOINTS).contains(&m));
    let mut first = None;
    for (k, rec) in ticks.chunks(size_of::<fwc_measurement>() + size_of::<fwc_reference>()).take(8).enumerate() {
        let (mut meas, mut reference) = (fwc_measurement::default(), fwc_reference::default());
        let (a, b) = rec.split_at(rec.len().min(size_of::<fwc_measurement>()));
        bytes_of(&mut meas)[..a.len()].copy_from_slice(a);
        bytes_of(&mut reference)[..b.len()].copy_from_slice(b);
        let mut out = fwc_output::default();
        // SAFETY: valid locals; `ctl` was initialized by a successful fwc_init.
        unsafe { fwc_step(&mut ctl, &meas, &reference, &mut out) };
        for i in 0..m {
            let (u, limit) = (out.torque_nm[i], cfg.torque_limit_nm[i] as f32);
            assert!(u.is_finite() && u.abs() <= limit * (1.0 + 1e-6), "joint {i}: u = {u}, limit {limit}");
        }
        if out.fault_code != 0 {
            assert!(FaultCode::from_code(out.fault_code).is_some(), "fault code {}", out.fault_code);
            assert!(usize::from(out.fault_joint) < m);
        }
        if k == 0 {
            first = Some((meas, reference, out));
        }
    }
    if let Some((meas, reference, out)) = first {
        let mut again = fwc_output::default();
        // SAFETY: as above.
        unsafe {
            fwc_reset(&mut ctl);
            fwc_step(&mut ctl, &meas, &reference, &mut again);
        }
        assert_eq!(again.torque_nm.map(f32::to_bits), out.torque_nm.map(f32::to_bits), "not the same after fwc_reset");
        assert_eq!(again.fault_code, out.fault_code);
    }
});
