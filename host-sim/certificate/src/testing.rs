//! Test support shared with host-sim's `tests/certificate_runs` (as `plant::testing` is shared):
//! a short closed-loop run, random vectors, and host-sim's shipped planar2 scenario built in code
//! (so that this crate's own tests need no host-sim; host-sim's tests check that it is the same).

use crate::error_system::FeedforwardKind;
use fw_core::{Config, FeedforwardSpec, Limits, VelocityFeedbackSpec};
use nalgebra::DVector;
use plant::closed_loop::{self, TraceRow};
use plant::plant::Plant;
use plant::trajectory::{PointToPoint, Trajectory};
use rand::RngExt;

/// A vector of `n` entries uniform in `[−scale, scale)`.
pub fn random_vector(rng: &mut impl RngExt, n: usize, scale: f64) -> DVector<f64> {
    DVector::from_fn(n, |_, _| scale * rng.random_range(-1.0..1.0))
}

/// A short closed-loop run with the f64 controller (noise-free sensors, RK4).
pub fn short_run<const M: usize>(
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

/// The loop [`short_run`] runs: the f64 controller at the configuration's period, noise-free,
/// unquantized, undelayed sensors.
pub fn short_run_loop<const M: usize>(
    plant: &Plant<M>,
    config: &Config<M>,
    trajectory: &Trajectory<M>,
) -> crate::LoopModel<M> {
    crate::LoopModel::new(
        plant,
        &closed_loop::Sensors::default(),
        config.sample_period_s,
        crate::LoopScalar::F64,
        trajectory,
    )
}

/// What an SDP certification of a [`short_run`] over the trajectory (plus 0.5 s) takes: the
/// run's ticks, the desired samples (FF8: the run's own ticks, an a-posteriori box; otherwise the
/// reference every 0.1 ms), the initial error state at the first tick, and the loop it ran.
#[derive(Debug)]
pub struct SdpInputs {
    /// The run's ticks (stride 1).
    pub ticks: Vec<crate::ticks::Tick>,
    /// The desired samples the SDP bounds `w̄` over.
    pub desired: crate::error_system::DesiredSamples,
    /// The error state at the first tick.
    pub initial: crate::sdp::SdpInitial,
    /// The loop [`short_run_loop`] models.
    pub sampled: crate::sampled::SampledData,
}

/// [`SdpInputs`] of a [`short_run`] of `system`'s plant and controller along `trajectory`.
pub fn sdp_inputs<const M: usize>(
    system: &mut crate::error_system::ErrorSystem<'_, M>,
    config: &Config<M>,
    trajectory: &Trajectory<M>,
) -> SdpInputs {
    use crate::error_system::{DesiredSamples, desired_along};
    let plant = system.plant();
    let trace = short_run(plant, config, trajectory, trajectory.duration_s() + 0.5);
    let sampled = short_run_loop(plant, config, trajectory).sampled_data().expect("a noise-free loop");
    let ticks = crate::ticks::ticks(system, &trace, 1);
    let desired = if system.kind == FeedforwardKind::Ff8 {
        DesiredSamples::sampled(ticks.iter().map(|t| t.desired.clone()).collect(), config.sample_period_s)
    } else {
        desired_along(system, trajectory, 1e-4)
    };
    let t0 = &ticks[0];
    let initial = crate::sdp::SdpInitial::at(t0);
    SdpInputs { ticks, desired, initial, sampled }
}

/// The shipped arm `planar2` with the controller and trajectory of host-sim's
/// `scenarios/planar2.toml` (feedforward `feedforward`, speed scale 1), as host-sim builds them.
pub fn planar2_scenario(feedforward: FeedforwardKind) -> (Plant<2>, Config<2>, Trajectory<2>) {
    let arm = plant::load::load_named("planar2").unwrap();
    let plant = Plant::<2>::new(&arm).unwrap();
    let model = arm.arm_model_spec::<2>().unwrap();
    let n = model.gear_ratio;
    // As host-sim's scenario build: 2π, never looser than the URDF's joint limits.
    let link_velocity = 20.0;
    let link_angle: [f64; 2] = core::array::from_fn(|i| {
        arm.joints[i]
            .limits
            .position_rad
            .map_or(std::f64::consts::TAU, |[lo, hi]| std::f64::consts::TAU.min(lo.abs().max(hi.abs())))
    });
    let config = Config {
        model,
        feedforward: match feedforward {
            FeedforwardKind::Rigid => FeedforwardSpec::RigidNone,
            FeedforwardKind::Ff7 => FeedforwardSpec::Ff7,
            FeedforwardKind::Ff8 => FeedforwardSpec::Ff8 { r: None },
        },
        position_gain_nm_per_rad: [1.0, 0.5],
        velocity_feedback: [
            VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.012 },
            VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.006 },
        ],
        sample_period_s: 1.0 / 10000.0,
        limits: Limits {
            torque_limit_nm: core::array::from_fn(|i| arm.joints[i].drive.torque_limit_nm),
            link_angle_limit_rad: link_angle,
            link_velocity_limit_rad_per_s: [link_velocity; 2],
            motor_angle_limit_rad: core::array::from_fn(|i| n[i] * (link_angle[i] + 1.0)),
            motor_velocity_limit_rad_per_s: core::array::from_fn(|i| 2.0 * n[i] * link_velocity),
        },
        plant_link_damping_nm_s_per_rad: Some(core::array::from_fn(|i| arm.joints[i].drive.link_viscous_nm_s_per_rad)),
        supervision: fw_core::Supervision::OFF,
    };
    let trajectory = Trajectory::PointToPoint(PointToPoint {
        waypoints_rad: vec![[0.0, 0.0], [0.9, -0.6], [-0.3, 1.0], [0.4, 0.2]],
        move_s: 1.0,
        hold_s: 0.4,
        speed_scale: 1.0,
    });
    (plant, config, trajectory)
}
