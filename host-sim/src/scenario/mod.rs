//! Scenarios: arm, controller, trajectory, duration, rates, sensors and integrator in one TOML
//! file, and running one end to end.
//!
//! ```toml
//! arm = "planar2"              # shipped arm, or a directory with arm.urdf + drives.toml
//! [controller]
//! kind = "ff7"                 # rigid | ff7 | ff8 | cascaded | ff1 (old files: feedforward = "…")
//! scalar = "f32"               # f32 | f64 | i32f32 | i16f16
//! sample_rate_hz = 10000
//! position_gain_nm_per_rad = [1.0, 0.5]
//! velocity_feedback = [{ type = "static", gain_nm_s_per_rad = 0.012 }, { type = "static", gain_nm_s_per_rad = 0.006 }]
//! [trajectory]
//! type = "point-to-point"      # or "sinusoid"
//! waypoints_rad = [[0.0, 0.0], [0.9, -0.6]]
//! move_s = 1.0
//! ```
//!
//! The controller kinds ([`ControllerKind`]):
//! - `rigid`: fw-core's controller with the rigid-joint reference (`θ_md = N θ_ld`, `u_ff = 0`);
//! - `ff7`, `ff8`: fw-core's controller with the simplified feedforwards FF7 and FF8 (FF8 reads
//!   the link-side sensors, so `sensors.link_sensors` must stay on);
//! - `cascaded`: the cascaded drive loop ([`crate::controllers::cascaded`]), host side;
//! - `ff1`: the exact inverse around fw-core's feedback ([`crate::controllers::ff1`]), host side,
//!   for arms without gyroscopic coupling.
//!
//! The Section 8 certificate is computed and checked for the fw-core kinds
//! ([`certificate_policy`]); the host-side kinds run in process only.
//!
//! Files: `schema` (the TOML types), `build` (a [`Scenario`] made concrete for an `M`-joint arm,
//! once: the [`Experiment`]), `run` (site and scalar dispatch, [`RunOutput`]), `certify` (the
//! certificate policy), `ranges` (every numeric field's range, the tick bound), `variant` (shipped scenarios by name; runs varied in controller, speed,
//! gravity), `faults` (the `[supervision]` and `[faults]` sections), `error`.

mod build;
mod certify;
mod error;
mod faults;
mod ranges;
mod run;
mod schema;
mod step_hint;
mod variant;

pub use build::Experiment;
pub use certify::{CertificatePolicy, certificate_policy, loop_model};
pub use error::{FieldError, ScenarioError, field_line};
pub use faults::{FaultsSection, PerJoint, PlantFaultSection, RunFacts, SensorFaultEntry, SupervisionSection};
pub use ranges::{MAX_DELAY_SAMPLES, MAX_GRID_POINTS, MAX_SAMPLE_RATE_HZ, MAX_SUBSTEPS, MAX_TICKS, tick_count};
pub use run::{ControllerSite, RunOutput};
pub use schema::{CertificateSection, ControllerSection, IntegratorSection, ScalarName, Scenario, TrajectorySection};
pub use step_hint::{RK4_IMAGINARY_LIMIT, stiffest_mode_rad_per_s};
pub use variant::{SCENARIOS_DIR, Variant, resolve, run_variant, run_variant_with, scenario_arm, scenario_path};
