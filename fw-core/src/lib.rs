//! # fw-core
//!
//! The control tick of an elastic-joint robot arm, as a motor-drive microcontroller runs it:
//! the passivity-based tracking controller of Sicard, Wen & Lanari (1992),
//!
//! `u = sat( u_ff − K_p (θ_m − θ_md) − C_v(θ̇_m − θ̇_md) )`,
//!
//! with the simplified model-based feedforward FF7 (5.29)–(5.31) or FF8 (5.36)–(5.39) and a
//! model-independent, strictly passive motor-state feedback (6.8): a static `K_v` or a
//! lead/lag filter whose strict positive realness is checked when it is built.
//!
//! `#![no_std]`, no allocator, no `unsafe`. The joint count `M` (1..=7) and the scalar
//! ([`Real`]: `f32`, `f64`, or the saturating fixed-point [`Q32`] for MCUs without an FPU, see
//! [`fixed_point`]) are type parameters. A [`Config`] is validated once
//! ([`Config::validate`]) into a [`Controller`]; every inverse, factorization and filter
//! coefficient is computed there, so [`Controller::step`] is mat-vec and scalar work only, never
//! fails, never panics, and never reads a clock.
//!
//! Conventions (see docs/DESIGN.md): `θ = [θ_l; θ_m]`, motor-side deflection `δ = N θ_l − θ_m`,
//! motor-side spring torque `k_1(δ)`, `r_1 = g_l(θ_l) + N k_1`, `r_2 = −k_1` (3.11), motor
//! torque `u` in N·m on the motor side.
//!
//! ```
//! use fw_core::*;
//! let spec = ArmModelSpec {
//!     gear_ratio: [100.0],
//!     springs: [SpringSpec::Linear { stiffness_link_side_nm_per_rad: 1.0e4 }],
//!     gravity: GravitySpec {
//!         gravity_m_per_s2: [0.0, 0.0, -9.81],
//!         joints: [JointGravitySpec {
//!             link_mass_kg: 2.0,
//!             link_com_m: [0.3, 0.0, 0.0],
//!             ..JointGravitySpec::revolute([0.0; 3], [0.0, -1.0, 0.0])
//!         }],
//!     },
//! };
//! let config = Config {
//!     model: spec,
//!     feedforward: FeedforwardSpec::Ff7,
//!     position_gain_nm_per_rad: [2.0],
//!     velocity_feedback: [VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.05 }],
//!     sample_period_s: 1e-4,
//!     limits: Limits {
//!         torque_limit_nm: [1.0],
//!         link_angle_limit_rad: [3.2],
//!         link_velocity_limit_rad_per_s: [10.0],
//!         motor_angle_limit_rad: [400.0],
//!         motor_velocity_limit_rad_per_s: [1000.0],
//!     },
//!     plant_link_damping_nm_s_per_rad: None,
//!     supervision: Supervision::OFF,
//! };
//! let mut controller: Controller<f32, 1> = config.validate().unwrap();
//! let reference = Reference { link_angle_rad: [0.0], link_velocity_rad_per_s: [0.0] };
//! let out = controller.step(&Measurement::default(), &reference);
//! // Holding the horizontal link: u_ff = g_l / N = 2 · 9.81 · 0.3 / 100.
//! assert!((out.feedforward_torque_nm[0] - 0.05886).abs() < 1e-6);
//! ```
//!
//! The joint count is checked at compile time: seven joints build,
//!
//! ```
//! # use fw_core::*;
//! fn build(spec: &ArmModelSpec<7>) { let _ = spec.validate(); }
//! let f: fn(&ArmModelSpec<7>) = build;
//! core::hint::black_box(f);
//! ```
//!
//! while `M = 0` or `M > 7` is rejected ("fw-core supports 1 to 7 joints"):
//!
//! ```compile_fail
//! # use fw_core::*;
//! fn build(spec: &ArmModelSpec<8>) { let _ = spec.validate(); }
//! let f: fn(&ArmModelSpec<8>) = build; // referencing it instantiates it
//! core::hint::black_box(f);
//! ```
//!
//! Panic-freedom of `validate` and `step` (`f32` and `Q32`) is checked at link time on
//! Cortex-M0+, M3 and M4F by `boards/no-panic-check`.
//!
//! [`wire`] is the host↔firmware contract: the configuration blobs, the processor-in-the-loop
//! records and the framed link, with their stable codes, shared by the simulator and the
//! firmware.
#![no_std]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]
#![warn(missing_docs)]
// Parallel per-joint arrays read clearest with an index.
#![allow(clippy::needless_range_loop)]

mod codes;
pub mod config;
pub mod controller;
pub mod error;
pub mod feedback;
pub mod feedforward;
pub mod fixed_point;
pub mod gravity;
pub mod linalg;
pub mod model;
pub mod scalar;
pub mod spring;
pub mod supervision;
mod validate;
pub mod wire;

pub use config::{Assumption81, Config, Limits, ValidationReport};
pub use controller::{Controller, JointMask, Measurement, Output, Reference};
pub use error::{ConfigError, ConfigErrorCode, ConfigErrorParts, Fault, FaultCode, Field, PdBlock};
pub use feedback::VelocityFeedbackSpec;
pub use feedforward::{FeedforwardSpec, RMatrix};
pub use fixed_point::{Q16, Q32, Sat};
pub use gravity::{GravityModel, GravitySpec, JointGravitySpec};
pub use model::{ArmModel, ArmModelSpec};
pub use scalar::{Dual, Real};
pub use spring::{SpringLaw, SpringSpec};
pub use supervision::{InputAge, Supervision};
pub use wire::blob::BlobError;

#[cfg(test)]
extern crate std;
