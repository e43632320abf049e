//! The controllers a scenario can run.

pub mod cascaded;
pub mod ff1;
pub mod qemu;
