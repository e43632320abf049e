//! The certificate (`certificate` crate) on host-sim's shipped scenarios: these tests build their
//! controller configurations and trajectories with host-sim's `Scenario`, so they live here
//! rather than in the certificate crate (which host-sim depends on).
//!
//! - [`paper`]: constants, the paper's certificate, the error system and the run check.
//! - [`sdp`]: the SDP certificate.

mod paper;
mod sdp;

use fw_core::Config;
use plant::closed_loop::{self, TraceRow};
use plant::plant::Plant;
use plant::trajectory::Trajectory;

/// A short closed-loop run with the f64 controller (noise-free sensors, RK4).
pub(crate) fn short_run<const M: usize>(
    plant: &Plant<M>,
    config: &Config<M>,
    trajectory: &Trajectory<M>,
    duration_s: f64,
) -> Vec<TraceRow<M>> {
    let mut controller = config.validate::<f64>().unwrap();
    let timing = closed_loop::Timing {
        duration_s,
        sample_period_s: config.sample_period_s,
        integrator: closed_loop::Integrator::Rk4 { substeps: 4 },
    };
    closed_loop::run(plant, &mut controller, trajectory, &timing, &closed_loop::Sensors::default(), |_| {}).unwrap().0
}
