//! The processor-in-the-loop stream decoder (`fw_core::wire::pil`) as the firmware's replay
//! loop uses it: header (joint count, configuration), then tick records, each stepped through
//! the `f32` and the `Q32` controller. Raw bytes, or a shipped configuration with bytes XORed
//! in, resealed, followed by arbitrary ticks. Never a panic; every output is finite and within
//! the torque limit, and survives the output record (encode, decode, same bits).
#![no_main]

use fw_core::wire::pil;
use fw_core::{Config, Controller, Output, Q32, Real};
use libfuzzer_sys::fuzz_target;

fn record_round_trip<const M: usize>(o: &Output<f32, M>) {
    let mut rec = vec![0u8; pil::output_len(M)];
    pil::encode_output(o, &mut rec);
    let back = pil::decode_output::<M>(&rec).expect("an encoded output decodes");
    let bits = |o: &Output<f32, M>| {
        [o.torque_nm, o.feedforward_torque_nm, o.motor_angle_desired_rad, o.motor_velocity_desired_rad_per_s]
            .map(|a| a.map(f32::to_bits))
    };
    assert_eq!(bits(&back), bits(o));
    assert_eq!((back.fault, back.saturated, back.feedforward_inexact), (o.fault, o.saturated, o.feedforward_inexact));
}

fn replay<const M: usize>(stream: &[u8]) {
    let Ok((config, ticks, at)) = pil::decode_header::<M>(stream) else { return };
    let f32c: Option<Controller<f32, M>> = config.validate().ok();
    let q32c: Option<Controller<Q32, M>> = config.validate().ok();
    let (mut f, mut q) = (f32c, q32c);
    for rec in stream.get(at..).unwrap_or(&[]).chunks(pil::tick_len(M)).take(ticks.min(64) as usize) {
        let Ok((m, r)) = pil::decode_tick::<M>(rec) else {
            assert!(rec.len() < pil::tick_len(M));
            break;
        };
        if let Some(c) = f.as_mut() {
            let o = c.step(&m, &r);
            fuzz::check_output(&o, &config, 1e-6);
            record_round_trip(&o);
        }
        if let Some(c) = q.as_mut() {
            let (mq, rq) = pil::tick_to_q32(&m, &r);
            let o = c.step(&mq, &rq);
            check_q32(&o, &config);
            let mut rec = vec![0u8; pil::output_len_q32(M)];
            pil::encode_output_q32(&o, &mut rec);
        }
    }
}

/// `Q32` rounds the limit by at most 1 % (validation's bound), so allow that.
fn check_q32<const M: usize>(o: &Output<Q32, M>, config: &Config<M>) {
    fuzz::check_output(o, config, 0.01);
    let _ = o.torque_nm.map(|x| x.to_f64());
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    let stream = if mode & 1 == 0 {
        rest.to_vec()
    } else {
        let [pick, o0, o1, n, body @ ..] = rest else { return };
        let (patch, ticks) = body.split_at(body.len().min(usize::from(*n % 16)));
        let mut blob = fuzz::patched_seed(*pick, u16::from_le_bytes([*o0, *o1]), patch);
        if let Ok(m) = fw_core::wire::blob::config_joint_count(&blob) {
            fuzz::reseal_config(&mut blob, usize::from(m));
        }
        let mut s = pil::MAGIC.to_vec();
        s.extend_from_slice(&64u32.to_le_bytes());
        s.extend_from_slice(&blob);
        s.extend_from_slice(ticks);
        s
    };
    match pil::joint_count(&stream) {
        Ok(1) => replay::<1>(&stream),
        Ok(2) => replay::<2>(&stream),
        Ok(3) => replay::<3>(&stream),
        Ok(4) => replay::<4>(&stream),
        Ok(5) => replay::<5>(&stream),
        Ok(6) => replay::<6>(&stream),
        Ok(7) => replay::<7>(&stream),
        Ok(_) => {}
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
