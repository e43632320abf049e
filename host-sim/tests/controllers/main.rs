//! The host-side controllers (`host_sim::controllers`) on host-sim's shipped scenarios: these
//! tests build their configurations with `Scenario`, which sits above the controllers, so they
//! live here rather than beside the controllers.
//!
//! - [`cascaded`]: the cascaded drive-loop baseline.
//! - [`ff1`]: FF1, the exact inverse.

mod cascaded;
mod ff1;
