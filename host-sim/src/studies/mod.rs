//! Studies built from scenario runs:
//! - [`demo`]: the shipped demo and its tables;
//! - [`sweep`]: scenarios × controllers × speeds (× gravity), sharded, merged, with the certified
//!   speed limits and the measured Tables 1–2;
//! - [`montecarlo`]: seeded random cases (arms, gains, trajectories, sensors, faults) under
//!   `catch_unwind`, sharded like the sweep, with certificate, error and detection figures;
//! - [`fixed_point`]: the fixed-point controller against the `f32` one;
//! - [`pil_streams`]: processor-in-the-loop streams for the firmware.
//!
//! `demo` uses `sweep` (the certified speed limits in its certificate table); `sweep` uses
//! neither, and both run their scenarios through [`crate::scenario`].

pub mod demo;
pub mod fixed_point;
pub mod montecarlo;
pub mod pil_streams;
pub mod sweep;
