//! # host-sim
//!
//! The std harness that runs `fw-core`'s controller — the very same `step` the firmware runs —
//! in closed loop against simulated flexible-joint plants.
//!
//! Today it holds the single-joint plant (Spong's model, exact for one link whose rotor sits on
//! the base), a smooth trajectory generator, and the sampled-data closed loop with zero-order
//! hold. The multi-body plant built from URDF, the scenarios, the certificate and the sweeps
//! are planned (issues 3 and 6) and are not here yet.

pub mod arm;
pub mod closed_loop;
pub mod demo;
pub mod dynamics;
pub mod integrate;
pub mod load;
pub mod plant;
pub mod single_joint;
pub mod spatial;
pub mod trajectory;
