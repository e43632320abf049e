//! What a drive holds between link frames: the last measurement and reference (`Tick`), the last
//! accepted [`FeedforwardFrame`] (split mode), and how many ticks old each is — the ages the
//! watchdog of [`crate::Supervision`] checks. The drive firmware's control tick and a host
//! replay of it run this same code, so their outputs are equal bit for bit.
//!
//! Hold rule: a tick without a new frame reuses the held input, one tick older (ages saturate at
//! `u32::MAX`, which is also the age of an input never received). A feedforward frame whose
//! sequence number is not newer than the last accepted one (serial-number arithmetic, so the
//! counter may wrap) is dropped and counted.

use super::link::FeedforwardFrame;
use crate::controller::{Controller, Measurement, Output, Reference};
use crate::feedforward::FeedforwardOutput;
use crate::supervision::InputAge;

/// Age of an input never received.
pub const NEVER_RECEIVED: u32 = u32::MAX;

/// The held inputs of a drive and their ages, in ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkInputs<const M: usize> {
    measurement: Measurement<f32, M>,
    reference: Reference<f32, M>,
    sample_age_ticks: u32,
    feedforward: FeedforwardOutput<f32, M>,
    feedforward_age_ticks: u32,
    last_sequence: Option<u32>,
    /// Feedforward frames accepted.
    pub feedforward_accepted: u32,
    /// Feedforward frames dropped: sequence number not newer than the last accepted.
    pub feedforward_stale: u32,
}

impl<const M: usize> Default for LinkInputs<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const M: usize> LinkInputs<M> {
    /// Nothing received yet: zero inputs, every age [`NEVER_RECEIVED`].
    pub const fn new() -> Self {
        let z = [0.0f32; M];
        Self {
            measurement: Measurement {
                link_angle_rad: z,
                link_velocity_rad_per_s: z,
                motor_angle_rad: z,
                motor_velocity_rad_per_s: z,
            },
            reference: Reference { link_angle_rad: z, link_velocity_rad_per_s: z },
            sample_age_ticks: NEVER_RECEIVED,
            feedforward: FeedforwardOutput {
                motor_angle_desired_rad: z,
                motor_velocity_desired_rad_per_s: z,
                torque_nm: z,
                inexact_mask: 0,
            },
            feedforward_age_ticks: NEVER_RECEIVED,
            last_sequence: None,
            feedforward_accepted: 0,
            feedforward_stale: 0,
        }
    }

    /// A `Tick` frame's measurement and reference: fresh (age 0) for the next step.
    pub fn sample(&mut self, measurement: &Measurement<f32, M>, reference: &Reference<f32, M>) {
        self.measurement = *measurement;
        self.reference = *reference;
        self.sample_age_ticks = 0;
    }

    /// Whether a `Tick` frame has arrived since [`Self::new`].
    pub fn has_sample(&self) -> bool {
        self.sample_age_ticks != NEVER_RECEIVED
    }

    /// Hold `frame` if its sequence number is newer than the last accepted one (or it is the
    /// first); otherwise drop it and count it. Returns whether it was accepted.
    pub fn offer_feedforward(&mut self, frame: &FeedforwardFrame<M>) -> bool {
        let newer = match self.last_sequence {
            None => true,
            Some(last) => (frame.sequence.wrapping_sub(last) as i32) > 0,
        };
        if newer {
            self.last_sequence = Some(frame.sequence);
            self.feedforward = frame.feedforward;
            self.feedforward_age_ticks = 0;
            self.feedforward_accepted = self.feedforward_accepted.wrapping_add(1);
        } else {
            self.feedforward_stale = self.feedforward_stale.wrapping_add(1);
        }
        newer
    }

    /// The ages the next step will see: the sample's, and the reference's — the tick's own
    /// reference, or in `split` mode the held feedforward's.
    pub fn age(&self, split: bool) -> InputAge {
        InputAge {
            measurement_ticks: self.sample_age_ticks,
            reference_ticks: if split { self.feedforward_age_ticks } else { self.sample_age_ticks },
        }
    }

    /// One control tick on the held inputs: [`Controller::step_with_age`] with the tick's
    /// reference, or in `split` mode [`Controller::step_with_feedforward_and_age`] with the held
    /// feedforward; then every held input is one tick older.
    pub fn step(&mut self, controller: &mut Controller<f32, M>, split: bool) -> Output<f32, M> {
        let age = self.age(split);
        let out = if split {
            controller.step_with_feedforward_and_age(&self.measurement, &self.feedforward, &age)
        } else {
            controller.step_with_age(&self.measurement, &self.reference, &age)
        };
        self.sample_age_ticks = self.sample_age_ticks.saturating_add(1);
        self.feedforward_age_ticks = self.feedforward_age_ticks.saturating_add(1);
        out
    }
}
