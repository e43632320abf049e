//! The shipped arms' fw-core models, generated from their URDF and drives files by
//! `host-sim export ARM --out boards/board-common/src/arms/ARM.rs`, so the firmware and the
//! simulation use the same numbers. A workspace test fails if a file is out of date.

#[rustfmt::skip]
pub mod planar2;
#[rustfmt::skip]
pub mod puma6;
#[rustfmt::skip]
pub mod spong1;
