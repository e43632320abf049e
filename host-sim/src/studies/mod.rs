//! Studies built from scenario runs.

pub mod demo;
pub mod fixed_point;
pub mod pil_streams;
pub mod sweep;
