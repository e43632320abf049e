//! # host-sim
//!
//! The std harness that runs `fw-core`'s controller — the very same `step` the firmware runs —
//! in closed loop against simulated flexible-joint plants.
//!
//! - [`load`]: arms as robotics users write them, a URDF plus a drives file (TOML) keyed by
//!   joint name; five arms ship in `arms/`.
//! - [`dynamics`], [`plant`]: the tree of link and rotor bodies (Featherstone's spatial algebra),
//!   `M(q)`, Christoffel `C(q, q̇)`, and the full plant (3.1) with fw-core's springs and gravity
//!   and viscous + Coulomb friction on both sides of every spring.
//! - [`integrate`]: RK4 and adaptive Dormand–Prince 5(4).
//! - [`closed_loop`], [`scenario`]: the sampled-data loop (zero-order hold, encoder quantization,
//!   noise, delay) calling the real `Controller::step`, driven by scenario files.
//! - [`qemu`]: the same loop with the controller being the Cortex-M4F firmware in QEMU, in
//!   lock-step (configuration validated on the target; traces bit-identical to in-process runs).
//! - [`pil`]: processor-in-the-loop streams for replay on the emulated MCU.
//! - [`output`], [`demo`]: trace CSV, summary JSON, SVG plots; the shipped demo.
//! - [`export`]: the fw-core model of an arm as Rust source or binary blob; `M`, `C`, `g`, `k`
//!   at a state as JSON.
//! - [`fixed_point`]: the fixed-point controller against the `f32` one, on the same streams and
//!   in closed loop.
//!
//! Not here yet (issue 6): the Lagrange-stability certificate and the sweeps.

pub mod arm;
pub mod baseline;
pub mod certificate;
pub mod closed_loop;
pub mod demo;
pub mod dynamics;
pub mod exact_inverse;
pub mod export;
pub mod fixed_point;
pub mod integrate;
pub mod load;
pub mod output;
pub mod pil;
pub mod plant;
pub mod qemu;
pub mod scenario;
pub mod spatial;
pub mod sweep;
pub mod trajectory;
