//! The host↔firmware contract: every byte format the simulator and a drive's firmware both
//! read or write, so neither side needs the other's crate. `no_std`, no allocation, no panic
//! path, like the rest of fw-core.
//!
//! - [`blob`]: the versioned, CRC-checked encodings of an [`crate::ArmModelSpec`] and of a whole
//!   [`crate::Config`] (what `host-sim export --format blob` writes and what a drive decodes
//!   and validates at start-up).
//! - [`pil`]: the processor-in-the-loop stream (header with the configuration, one tick record
//!   of measurement and reference, one output record) in `f32` and the fixed-point `Q32`.
//! - [`link`]: the lock-step framed link (frames, message kinds, [`link::LinkError`]), the
//!   firmware's [`link::Rejection`] of a configuration, and the drive's feedforward and
//!   watchdog frames.
//! - [`drive`]: the inputs a drive holds between frames and their ages (the hold rule).
//!
//! Every enum whose numeric code crosses the wire has one code table, written once (see
//! [`crate::Field::from_code`] and the `stable_codes!` macro); validation errors are encoded
//! through [`crate::ConfigError::parts`], the same mapping the C ABI uses.

pub mod blob;
pub mod drive;
pub mod link;
pub mod pil;
