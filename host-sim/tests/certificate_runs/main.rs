//! The certificate (`certificate` crate) on host-sim's shipped scenarios: these tests build their
//! controller configurations and trajectories with host-sim's `Scenario`, so they live here
//! rather than in the certificate crate (which host-sim depends on). Tests that need only the
//! plant and the certificate are the certificate crate's own (`host-sim/certificate/src`); the
//! helpers both use are in `certificate::testing`.
//!
//! - [`paper`]: constants, the paper's certificate, the error system and the run check.
//! - [`sdp`]: the SDP certificate.
//! - [`springs`]: a harmonic-drive spong1 certified with its deflection range.
//! - [`grid_samples`]: the configuration suprema from cached grid samples, bit for bit.

mod apriori;
mod grid_samples;
mod paper;
mod sampled;
mod sdp;
mod springs;
mod tune;
