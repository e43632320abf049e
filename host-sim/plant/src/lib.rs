//! # plant
//!
//! Simulated flexible-joint arms and the sampled-data loop that runs `fw-core`'s controller
//! against them. No board crate, no BLAS.
//!
//! - [`load`]: arms as robotics users write them, a URDF plus a drives file (TOML) keyed by
//!   joint name; six arms ship in `host-sim/arms/` (embedded). [`urdf`]: a published URDF
//!   reduced to the driven chain (base/tip, fixed and locked joints merged). [`arm`]: the parsed arm.
//! - [`spatial`], [`dynamics`], [`plant`]: the tree of link and rotor bodies (Featherstone's
//!   spatial algebra), `M(q)`, Christoffel `C(q, q̇)`, and the full plant (3.1) with fw-core's
//!   springs and gravity and viscous + Coulomb friction on both sides of every spring.
//! - [`integrate`]: RK4 and adaptive Dormand–Prince 5(4).
//! - [`template`]: a `drives.toml` template for a URDF's chain.
//! - [`trajectory`]: reference trajectories.
//! - [`closed_loop`]: the sampled-data loop (zero-order hold, encoder quantization, noise, delay)
//!   calling the real `Controller::step`, or any [`closed_loop::Stepper`].
//! - [`faults`]: fault injection around that loop (sensor glitches, drops, delays, NaN, stuck
//!   sensors, actuator saturation) and plant parameter errors, seeded and recorded.
//! - [`mjcf`]: the plant as a MuJoCo model, for the comparison in `benches/mujoco/`.
//! - [`testing`]: arm fixtures built in code, shared with other crates' tests.
//! - [`with_joint_count!`]: dispatch on an arm's joint count to a const-generic function.

pub mod arm;
pub mod closed_loop;
pub mod dynamics;
pub mod faults;
pub mod integrate;
pub mod load;
pub mod load_error;
pub mod mjcf;
pub mod plant;
pub mod spatial;
pub mod template;
#[doc(hidden)]
pub mod testing;
pub mod trajectory;
pub mod urdf;

/// Call `$f::<M>($args)` for the arm's joint count `M` (1..=7), or evaluate `$none` otherwise.
#[macro_export]
macro_rules! with_joint_count {
    ($m:expr, $none:expr, $f:ident ( $($args:expr),* )) => {
        match $m {
            1 => $f::<1>($($args),*),
            2 => $f::<2>($($args),*),
            3 => $f::<3>($($args),*),
            4 => $f::<4>($($args),*),
            5 => $f::<5>($($args),*),
            6 => $f::<6>($($args),*),
            7 => $f::<7>($($args),*),
            _ => $none,
        }
    };
}
