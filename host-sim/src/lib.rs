//! # host-sim
//!
//! The std harness that runs `fw-core`'s controller — the very same `step` the firmware runs —
//! in closed loop against simulated flexible-joint plants.
//!
//! Two crates nested here hold the parts that are not the application:
//! - `plant` (`host-sim/plant`): arms (URDF + drives, five shipped in `arms/`), their rigid-body
//!   dynamics, the full plant (3.1), integrators, trajectories and the sampled-data closed loop
//!   (zero-order hold, encoder quantization, noise, delay) calling the real `Controller::step`.
//! - `certificate` (`host-sim/certificate`): the Lagrange-stability certificate (the paper's
//!   Proposition 8.1 and the SDP certificate) and its check along runs.
//!
//! This crate, the application:
//! - [`scenario`]: scenario files driving the closed loop.
//! - [`baseline`], [`exact_inverse`]: the cascaded baseline and the FF1 exact-inverse
//!   feedforward, controllers compared against fw-core's.
//! - [`qemu`]: the same loop with the controller being the Cortex-M4F firmware in QEMU, in
//!   lock-step (configuration validated on the target; traces bit-identical to in-process runs).
//! - [`pil`]: processor-in-the-loop streams for replay on the emulated MCU.
//! - [`output`], [`demo`]: trace CSV, summary JSON, SVG plots; the shipped demo.
//! - [`sweep`]: scenarios × controllers × speeds, with the certified speed limits.
//! - [`export`]: the fw-core model of an arm as Rust source or binary blob; `M`, `C`, `g`, `k`
//!   at a state as JSON.
//! - [`fixed_point`]: the fixed-point controller against the `f32` one, on the same streams and
//!   in closed loop.

pub mod controllers;
pub mod export;
pub mod output;
pub mod scenario;
pub mod studies;
