//! # host-sim
//!
//! The std harness that runs `fw-core`'s controller — the very same `step` the firmware runs —
//! in closed loop against simulated flexible-joint plants.
//!
//! Two crates nested here hold the parts that are not the application:
//! - `plant` (`host-sim/plant`): arms (URDF + drives, six shipped in `arms/`, embedded), their rigid-body
//!   dynamics, the full plant (3.1), integrators, trajectories and the sampled-data closed loop
//!   (zero-order hold, encoder quantization, noise, delay) calling the real `Controller::step`.
//! - `certificate` (`host-sim/certificate`): the Lagrange-stability certificate (the paper's
//!   Proposition 8.1 and the SDP certificate) and its check along runs.
//!
//! This crate, the application (docs/DESIGN.md, "Architecture" and "Data flow"):
//! - [`scenario`]: scenario files (schema), each built once into an
//!   [`Experiment`](scenario::Experiment) for its arm and run in process or on the firmware,
//!   with the certificate policy.
//! - [`controllers`]: [`ControllerKind`](controllers::ControllerKind), the one name of every
//!   controller; the cascaded baseline and the FF1 exact inverse compared against fw-core's; the
//!   Cortex-M4F firmware in QEMU as the controller, in lock-step (configuration validated on the
//!   target; traces bit-identical to in-process runs).
//! - [`trace`]: a run's trace and its one column table.
//! - [`studies`]: the shipped demo; the sweep (scenarios × controllers × speeds, with the
//!   certified speed limits); the fixed-point controller against the `f32` one; the
//!   processor-in-the-loop streams for replay on the emulated MCU.
//! - [`output`]: trace CSV, summary JSON, SVG plots (one plot helper).
//! - [`check`]: what loading an arm did and what the controller and certificate need of it.
//! - [`export`]: the fw-core model of an arm as Rust source or binary blob; `M`, `C`, `g`, `k`
//!   at a state as JSON.

pub mod check;
pub mod controllers;
pub mod export;
pub mod output;
pub mod scenario;
pub mod studies;
pub mod trace;
