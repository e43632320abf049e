//! Studies built from scenario runs:
//! - [`demo`]: the shipped demo's runs (with the sweep in one batch) and its detail tables;
//! - [`answer`]: the demo's first screen (per arm and controller: error, certified bound or why
//!   not, basis, speed limit);
//! - [`demo_report`]: the demo's `report.md` and `tables.txt`;
//! - [`sweep`]: scenarios × controllers × speeds (× gravity), sharded, merged, with the certified
//!   speed limits and the measured Tables 1–2;
//! - [`montecarlo`]: seeded random cases (arms, gains, trajectories, sensors, faults) under
//!   `catch_unwind`, sharded like the sweep, with certificate, error and detection figures;
//! - [`fixed_point`]: the fixed-point controller against the `f32` one;
//! - [`pil_streams`]: processor-in-the-loop streams for the firmware;
//! - [`tune`]: gains chosen by the SDP certificate.
//!
//! `demo` uses `sweep` (the certified speed limits in its certificate table); `answer` uses
//! `demo` and `sweep`; `demo_report` uses all three; `sweep` uses none of them, and all run
//! their scenarios through [`crate::scenario`].

pub mod answer;
pub mod demo;
pub mod demo_report;
pub mod fixed_point;
pub mod montecarlo;
pub mod pil_streams;
pub mod sweep;
pub mod tune;
