//! The drive's link frames (`Feedforward`, `Watchdog`) and the hold rule of
//! `fw_core::wire::drive`: round trips through a framed, checksummed link, refusal of wrong
//! lengths and payloads, and the ages the watchdog sees when frames stop.

mod common;
use common::*;
use fw_core::feedforward::FeedforwardOutput;
use fw_core::wire::drive::{LinkInputs, NEVER_RECEIVED};
use fw_core::wire::link::{
    self, FeedforwardFrame, Kind, LinkError, MAX_FRAME, MAX_PAYLOAD, WATCHDOG_BYTES, Watchdog, feedforward_len,
};
use fw_core::*;

fn ff_frame<const M: usize>(sequence: u32, scale: f32) -> FeedforwardFrame<M> {
    FeedforwardFrame {
        sequence,
        feedforward: FeedforwardOutput {
            motor_angle_desired_rad: core::array::from_fn(|i| scale * (1.5 + i as f32)),
            motor_velocity_desired_rad_per_s: core::array::from_fn(|i| -scale * (0.25 + i as f32)),
            torque_nm: core::array::from_fn(|i| scale * 1e-3 * (7.0 - i as f32)),
            inexact_mask: 0,
        },
    }
}

/// A frame as read back: kind and payload, or why it was refused.
type Read = Result<(Kind, Vec<u8>), LinkError>;

/// Frame `payload` as `kind` and read it back through `read_frame`.
fn through_link(kind: Kind, payload: &[u8]) -> (Vec<u8>, Read) {
    let mut wire = vec![0u8; MAX_FRAME];
    let n = link::encode_frame(kind, payload, &mut wire).unwrap();
    wire.truncate(n);
    let got = read_one(&wire);
    (wire, got)
}

fn read_one(wire: &[u8]) -> Read {
    let mut at = 0;
    let mut buf = [0u8; MAX_PAYLOAD];
    let r = link::read_frame(
        |b: &mut [u8]| {
            let src = wire.get(at..at + b.len()).ok_or(())?;
            b.copy_from_slice(src);
            at += b.len();
            Ok::<(), ()>(())
        },
        &mut buf,
    );
    match r {
        Ok(r) => r.map(|h| (h.kind, buf[..h.len].to_vec())),
        Err(()) => Err(LinkError::BadLength),
    }
}

fn round_trip<const M: usize>() {
    let frame = ff_frame::<M>(0xDEAD_BEEF, 3.0);
    let mut payload = vec![0u8; feedforward_len(M)];
    assert_eq!(frame.encode(&mut payload), Ok(4 + 12 * M));
    // Layout: sequence, then per joint θ_md, θ̇_md, u_ff.
    assert_eq!(payload[..4], 0xDEAD_BEEFu32.to_le_bytes());
    assert_eq!(payload[4 + 12 * (M - 1) + 8..], frame.feedforward.torque_nm[M - 1].to_le_bytes());
    let (wire, got) = through_link(Kind::Feedforward, &payload);
    let (kind, body) = got.unwrap();
    assert_eq!(kind, Kind::Feedforward);
    assert_eq!(FeedforwardFrame::<M>::decode(&body), Ok(frame));
    // Every single-bit flip in kind, length, payload or CRC is caught (the sync bytes only
    // make the reader hunt, and then the stream ends).
    for byte in 2..wire.len() {
        for bit in 0..8 {
            let mut bad = wire.clone();
            bad[byte] ^= 1 << bit;
            let got = read_one(&bad);
            assert!(got.is_err() || got.as_ref().is_ok_and(|(_, b)| *b != body), "byte {byte} bit {bit}: {got:?}");
        }
    }
    // Truncated or padded payloads, and another joint count, are refused.
    assert_eq!(FeedforwardFrame::<M>::decode(&payload[..payload.len() - 1]), Err(LinkError::BadLength));
    let mut longer = payload.clone();
    longer.push(0);
    assert_eq!(FeedforwardFrame::<M>::decode(&longer), Err(LinkError::BadLength));
    assert_eq!(FeedforwardFrame::<M>::decode(&[]), Err(LinkError::BadLength));
    let mut short = vec![0u8; feedforward_len(M) - 1];
    assert_eq!(frame.encode(&mut short), Err(LinkError::BadLength));
}

#[test]
fn feedforward_frames_round_trip_and_wrong_lengths_are_refused() {
    round_trip::<1>();
    round_trip::<2>();
    round_trip::<6>();
    let mut payload = vec![0u8; feedforward_len(6)];
    ff_frame::<6>(1, 1.0).encode(&mut payload).unwrap();
    assert_eq!(FeedforwardFrame::<1>::decode(&payload), Err(LinkError::BadLength));
    // Non-finite values cross the wire bit for bit (the step, not the decoder, refuses them).
    let mut nan = ff_frame::<1>(9, 1.0);
    nan.feedforward.torque_nm[0] = f32::from_bits(0x7FC0_1234);
    let mut p = vec![0u8; feedforward_len(1)];
    nan.encode(&mut p).unwrap();
    let back = FeedforwardFrame::<1>::decode(&p).unwrap();
    assert_eq!(back.feedforward.torque_nm[0].to_bits(), 0x7FC0_1234);
}

#[test]
fn watchdog_frames_round_trip_and_bad_payloads_are_refused() {
    for m in [None, Some(0), Some(3), Some(u32::MAX)] {
        for r in [None, Some(1), Some(5)] {
            for split in [false, true] {
                let w = Watchdog { max_measurement_age_ticks: m, max_reference_age_ticks: r, split };
                let (_, got) = through_link(Kind::Watchdog, &w.encode());
                let (kind, body) = got.unwrap();
                assert_eq!((kind, body.len()), (Kind::Watchdog, WATCHDOG_BYTES));
                let want = if split && r.is_none() { Err(LinkError::BadPayload) } else { Ok(w) };
                assert_eq!(Watchdog::decode(&body), want, "{w:?}");
            }
        }
    }
    let w = Watchdog { max_measurement_age_ticks: Some(3), max_reference_age_ticks: None, split: false }.encode();
    assert_eq!(w, [1, 3, 0, 0, 0, 0, 0, 0, 0]);
    assert_eq!(Watchdog::decode(&w[..8]), Err(LinkError::BadLength));
    assert_eq!(Watchdog::decode(&[0; 10]), Err(LinkError::BadLength));
    assert_eq!(Watchdog::decode(&[8, 0, 0, 0, 0, 0, 0, 0, 0]), Err(LinkError::BadPayload), "unknown flag");
    assert_eq!(Watchdog::decode(&[1, 3, 0, 0, 0, 7, 0, 0, 0]), Err(LinkError::BadPayload), "absent limit set");
    // Applied over a configuration's supervision: only the two ages change.
    let mut s = Supervision::<2> { max_motor_speed_rad_per_s: Some([9.0; 2]), ..Supervision::OFF };
    s.max_reference_age_ticks = Some(40);
    Watchdog { max_measurement_age_ticks: Some(3), max_reference_age_ticks: None, split: false }.apply(&mut s);
    assert_eq!(
        s,
        Supervision {
            max_motor_speed_rad_per_s: Some([9.0; 2]),
            max_measurement_age_ticks: Some(3),
            ..Supervision::OFF
        }
    );
}

fn drive(watchdog: Watchdog) -> Controller<f32, 1> {
    let mut c = config(single_link(linear(300.0), 50.0), FeedforwardSpec::Ff7);
    watchdog.apply(&mut c.supervision);
    c.validate().unwrap()
}

fn sample() -> (Measurement<f32, 1>, Reference<f32, 1>) {
    let m = Measurement {
        link_angle_rad: [0.1],
        link_velocity_rad_per_s: [0.02],
        motor_angle_rad: [5.02],
        motor_velocity_rad_per_s: [1.5],
    };
    (m, Reference { link_angle_rad: [0.11], link_velocity_rad_per_s: [0.0] })
}

#[test]
fn a_held_sample_ages_one_tick_per_step_until_the_watchdog_trips() {
    let w = Watchdog { max_measurement_age_ticks: Some(3), max_reference_age_ticks: None, split: false };
    let (mut held, mut direct) = (drive(w), drive(w));
    let mut inputs = LinkInputs::<1>::new();
    assert!(!inputs.has_sample());
    assert_eq!(inputs.age(false).measurement_ticks, NEVER_RECEIVED);
    let (m, r) = sample();
    inputs.sample(&m, &r);
    for k in 0..6u32 {
        assert_eq!(inputs.age(false), InputAge { measurement_ticks: k, reference_ticks: k });
        let got = inputs.step(&mut held, false);
        let want = direct.step_with_age(&m, &r, &InputAge { measurement_ticks: k, reference_ticks: k });
        assert_eq!(got, want, "tick {k}");
        // Ages 0..=3 run the tracking law; age 4 trips 41 and the output is zero torque.
        let stale = Some(Fault { code: FaultCode::MeasurementStale, joint: 0 });
        assert_eq!(got.fault, if k >= 4 { stale } else { None }, "tick {k}");
        if k >= 4 {
            assert_eq!(got.torque_nm, [0.0]);
        }
    }
    // A fresh sample does not clear a latched fault.
    inputs.sample(&m, &r);
    assert!(inputs.step(&mut held, false).fault.is_some());
}

#[test]
fn the_feedforward_is_held_stale_sequence_numbers_are_dropped_and_its_age_trips_42() {
    let w = Watchdog { max_measurement_age_ticks: Some(100), max_reference_age_ticks: Some(2), split: true };
    let (mut held, mut direct) = (drive(w), drive(w));
    let mut inputs = LinkInputs::<1>::new();
    let (m, r) = sample();
    let first = ff_frame::<1>(u32::MAX - 1, 0.5);
    assert!(inputs.offer_feedforward(&first));
    assert!(!inputs.offer_feedforward(&ff_frame(u32::MAX - 1, 9.0)), "same sequence");
    assert!(!inputs.offer_feedforward(&ff_frame(u32::MAX - 5, 9.0)), "older");
    // Serial-number arithmetic: 0 follows u32::MAX.
    let wrapped = ff_frame::<1>(0, 0.75);
    assert!(inputs.offer_feedforward(&wrapped));
    assert_eq!((inputs.feedforward_accepted, inputs.feedforward_stale), (2, 2));
    for k in 0..5u32 {
        inputs.sample(&m, &r);
        let got = inputs.step(&mut held, true);
        let age = InputAge { measurement_ticks: 0, reference_ticks: k };
        let want = direct.step_with_feedforward_and_age(&m, &wrapped.feedforward, &age);
        assert_eq!(got, want, "tick {k}");
        if k <= 2 {
            // Held: the output tracks the last accepted frame, not the dropped ones.
            assert_eq!(got.motor_angle_desired_rad, wrapped.feedforward.motor_angle_desired_rad);
        } else {
            assert_eq!(got.fault, Some(Fault { code: FaultCode::ReferenceStale, joint: 0 }), "tick {k}");
            // Reference stale: damping only, −K_v θ̇_m (K_v = 0.05).
            assert_eq!(got.torque_nm, [-(0.05f32 * 1.5)]);
        }
    }
}
