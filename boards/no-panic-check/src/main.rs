//! Link-time proof that `fw-core`'s `Config::validate`, `Controller::step` and
//! `Controller::step_with_feedforward` (also with every supervision monitor on: `step_with_age`,
//! `step_with_feedforward_and_age`, `clear_fault`, `clear_fault_with_feedforward`) keep no panic path
//! after optimization, for the shipped shapes (`f32` and the fixed-point `Q32`; 1, 2, 6 joints;
//! rigid, FF7 and FF8; every spring law), nor do the start-up decoders (arm-model and
//! configuration blobs), the lock-step link's frame reader, frame encoder and record codecs that
//! the closed-loop firmware runs on untrusted bytes, and the PIL replay loop (`f32` and `Q32`) of
//! the QEMU firmware.
//!
//! The panic handler calls a function that is declared but defined nowhere. If the optimizer
//! cannot remove every panic (bounds check, overflow, `unwrap`, assertion) reachable from the
//! calls below, the handler stays in the binary and the link fails with an undefined symbol
//! naming this check. Inputs pass through `black_box`, so nothing is constant-folded away.
//! Build only for a bare-metal target, in release:
//! `cargo build --release -p no-panic-check --target thumbv7em-none-eabihf`.
#![no_std]
#![no_main]
// The entry symbol and the deliberately undefined extern function are the only unsafe items.
#![allow(unsafe_code)]

use core::hint::black_box;
use fw_core::*;

unsafe extern "Rust" {
    /// Intentionally undefined: referencing it means a panic path survived.
    fn fw_core_contains_a_reachable_panic_path() -> !;
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // SAFETY: never defined; a surviving reference is a link error, which is the point.
    unsafe { fw_core_contains_a_reachable_panic_path() }
}

fn limits<const M: usize>() -> Limits<f64, M> {
    Limits {
        torque_limit_nm: black_box([5.0; M]),
        link_angle_limit_rad: black_box([7.0; M]),
        link_velocity_limit_rad_per_s: black_box([20.0; M]),
        motor_angle_limit_rad: black_box([2000.0; M]),
        motor_velocity_limit_rad_per_s: black_box([3000.0; M]),
    }
}

/// One of board-common's monomorphized step entry points.
type StepFn<S, const M: usize> = fn(&mut Controller<S, M>, &Measurement<S, M>, &Reference<S, M>) -> Output<S, M>;

fn exercise<S: Real, const M: usize>(step: StepFn<S, M>) {
    let joint = JointGravitySpec {
        origin_xyz_m: black_box([0.1, 0.0, 0.3]),
        origin_rpy_rad: black_box([0.2, 0.0, 0.0]),
        axis: black_box([0.0, 1.0, 0.0]),
        link_mass_kg: black_box(2.0),
        link_com_m: black_box([0.3, 0.0, 0.0]),
        rotor_mass_kg: black_box(0.5),
    };
    // The spring law is opaque to the optimizer, so every law's code stays reachable.
    let springs = black_box(
        [SpringSpec::HarmonicDrive {
            k1_link_side_nm_per_rad: 3.1e4,
            k2_link_side_nm_per_rad: 5.0e4,
            k3_link_side_nm_per_rad: 5.7e4,
            t1_link_side_nm: 14.0,
            t2_link_side_nm: 48.0,
        }; M],
    );
    let model = ArmModelSpec {
        gear_ratio: black_box([100.0; M]),
        springs,
        gravity: GravitySpec { gravity_m_per_s2: black_box([0.0, 0.0, -9.81]), joints: [joint; M] },
    };
    let velocity = black_box(
        [VelocityFeedbackSpec::LeadLag { gain_nm_s_per_rad: 0.05, zero_rad_per_s: 30.0, pole_rad_per_s: 600.0 }; M],
    );
    // The blob decoders run at start-up on the target too.
    let mut blob = [0u8; fw_core::wire::blob::blob_len(7)];
    if model.to_blob(&mut blob).is_ok() {
        let _ = black_box(ArmModelSpec::<M>::from_blob(black_box(&blob)));
    }
    for feedforward in [FeedforwardSpec::Ff7, FeedforwardSpec::Ff8 { r: None }, FeedforwardSpec::RigidNone] {
        let config = Config {
            model,
            feedforward: black_box(feedforward),
            position_gain_nm_per_rad: black_box([2.0; M]),
            velocity_feedback: velocity,
            sample_period_s: black_box(1e-4),
            limits: limits(),
            plant_link_damping_nm_s_per_rad: black_box(Some([0.1; M])),
            supervision: fw_core::Supervision::OFF,
        };
        let mut config_blob = [0u8; fw_core::wire::blob::config_blob_len(7)];
        if config.to_blob(&mut config_blob).is_ok() {
            let _ = black_box(fw_core::wire::blob::config_joint_count(black_box(&config_blob)));
            let _ = black_box(Config::<M>::from_blob(black_box(&config_blob)));
        }
        match config.validate::<S>() {
            Ok(mut controller) => {
                let m = black_box(Measurement::<S, M>::default());
                let r = black_box(Reference::<S, M>::default());
                black_box(step(&mut controller, &m, &r));
                controller.reset();
                // The drive side of the deployment split: the feedforward arrives from outside.
                let ff = black_box(fw_core::feedforward::FeedforwardOutput::<S, M> {
                    motor_angle_desired_rad: [S::ZERO; M],
                    motor_velocity_desired_rad_per_s: [S::ZERO; M],
                    torque_nm: [S::ZERO; M],
                    inexact_mask: 0,
                });
                black_box(controller.step_with_feedforward(&m, &ff));
                controller.reset();
            }
            Err(e) => {
                black_box(e);
            }
        }
        // Every supervision monitor and the slew limit on, through the aged steps and the
        // conditional clears.
        let supervision = black_box(Supervision {
            max_motor_step_rad: Some([0.5; M]),
            max_link_step_rad: Some([0.05; M]),
            max_link_side_deflection_rad: Some([0.02; M]),
            max_motor_speed_rad_per_s: Some([500.0; M]),
            max_measurement_age_ticks: Some(2),
            max_reference_age_ticks: Some(10),
            torque_rate_limit_nm_per_s: Some([1.0e3; M]),
        });
        match (Config { supervision, ..config }).validate::<S>() {
            Ok(mut controller) => {
                let m = black_box(Measurement::<S, M>::default());
                let r = black_box(Reference::<S, M>::default());
                let age = black_box(InputAge { measurement_ticks: 1, reference_ticks: 11 });
                black_box(controller.step_with_age(&m, &r, &age));
                let _ = black_box(controller.clear_fault(&m, &r, &age));
                let ff = black_box(fw_core::feedforward::FeedforwardOutput::<S, M> {
                    motor_angle_desired_rad: [S::ZERO; M],
                    motor_velocity_desired_rad_per_s: [S::ZERO; M],
                    torque_nm: [S::ZERO; M],
                    inexact_mask: 0,
                });
                black_box(controller.step_with_feedforward_and_age(&m, &ff, &age));
                let _ = black_box(controller.clear_fault_with_feedforward(&m, &ff, &age));
            }
            Err(e) => {
                black_box(e);
            }
        }
    }
}

/// An untrusted byte source: `read_exact` over bytes the optimizer cannot see.
fn untrusted_source(fill: u8) -> impl FnMut(&mut [u8]) -> Result<(), ()> {
    let source = black_box([fill; 64]);
    let mut at = 0usize;
    move |buf: &mut [u8]| {
        for b in buf {
            *b = *source.get(at % 64).ok_or(())?;
            at = black_box(at.wrapping_add(1));
        }
        Ok(())
    }
}

/// The closed-loop firmware's link: frames read from an untrusted byte source, tick and output
/// records, rejections.
fn exercise_link<const M: usize>() {
    use fw_core::wire::link::{self, Kind, Rejection};
    use fw_core::wire::pil;
    let mut read_exact = untrusted_source(0xA5);
    let mut payload = [0u8; link::MAX_PAYLOAD];
    if let Ok(Ok(frame)) = link::read_frame(&mut read_exact, &mut payload) {
        let bytes = payload.get(..frame.len).unwrap_or(&[]);
        if let Ok((m, r)) = pil::decode_tick::<M>(bytes) {
            black_box((m, r));
        }
        let _ = black_box(Rejection::decode(bytes));
        let _ = black_box(pil::decode_output::<M>(bytes));
    }
    let mut out = [0u8; pil::output_len(7)];
    let output = Output::<f32, M> {
        torque_nm: black_box([0.5; M]),
        feedforward_torque_nm: black_box([0.25; M]),
        motor_angle_desired_rad: black_box([1.0; M]),
        motor_velocity_desired_rad_per_s: black_box([2.0; M]),
        saturated: JointMask(black_box(1)),
        rate_limited: JointMask(0),
        feedforward_inexact: JointMask(0),
        fault: black_box(Some(Fault { code: FaultCode::MeasurementOutOfRange, joint: 0 })),
    };
    pil::encode_output(&output, &mut out);
    let rejection = Rejection::Config(black_box(ConfigError::ZeroAxis { joint: 1 }));
    let mut frame = [0u8; link::HEADER_BYTES + pil::output_len(7) + 4];
    let _ = black_box(link::encode_frame(Kind::Output, black_box(&out[..pil::output_len(M)]), &mut frame));
    let _ = black_box(link::encode_frame(Kind::Rejected, &rejection.encode(), &mut frame));
}

/// The PIL firmware's replay loop (every joint count it carries) on an untrusted stream, writing
/// to a sink that stands in for the output file.
fn exercise_replay<S: board_common::pil::ReplayScalar>() {
    let create_output = || {
        Ok(|record: &[u8]| {
            black_box(record);
            Ok(())
        })
    };
    let _ = black_box(board_common::pil::replay::<S, _, _>(untrusted_source(b'P'), create_output));
}

/// Entry point (never run: this binary exists to be linked).
#[unsafe(no_mangle)]
pub extern "C" fn _start() -> ! {
    exercise::<f32, 1>(board_common::step_f32_m1);
    exercise::<f32, 2>(board_common::step_f32_m2);
    exercise::<f32, 6>(board_common::step_f32_m6);
    exercise::<Q32, 1>(board_common::step_q32_m1);
    exercise::<Q32, 2>(board_common::step_q32_m2);
    exercise::<Q32, 6>(board_common::step_q32_m6);
    exercise_link::<1>();
    exercise_link::<2>();
    exercise_link::<6>();
    exercise_replay::<f32>();
    exercise_replay::<Q32>();
    loop {
        core::hint::spin_loop();
    }
}
