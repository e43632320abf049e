//! The certificate of the loop as it runs (issue 12 items 1, 2, 4): suprema over time proven
//! between samples, the sampled-data disturbance, and the run check between the ticks.

use certificate::error_system::{DesiredSamples, ErrorSystem, desired_along};
use certificate::sampled::SampledData;
use certificate::sdp::{SdpOptions, disturbance_and_velocity_bounds};
use fw_core::Config;
use host_sim::controllers::ControllerKind;
use host_sim::scenario::{Experiment, Scenario, scenario_path};
use plant::load::load_named;
use plant::plant::Plant;
use plant::trajectory::{PointToPoint, Trajectory};

pub(super) fn scenario<const M: usize>(name: &str, ff: ControllerKind) -> (Plant<M>, Config<M>, Trajectory<M>) {
    let arm = load_named(name).unwrap();
    let mut s = Scenario::from_file(&scenario_path(name)).unwrap();
    s.controller.kind = ff;
    let Experiment { plant, config, trajectory, .. } = s.build::<M>(&arm).unwrap();
    (plant, config, trajectory)
}

/// One fast move of the scenario's first segment (short enough for a 1 µs brute force).
fn one_move<const M: usize>(trajectory: &Trajectory<M>) -> Trajectory<M> {
    let Trajectory::PointToPoint(p) = trajectory else { panic!("point-to-point scenario") };
    Trajectory::PointToPoint(PointToPoint {
        waypoints_rad: p.waypoints_rad[..2].to_vec(),
        move_s: 0.25,
        hold_s: 0.0,
        speed_scale: 1.0,
    })
}

fn bounds<const M: usize>(system: &ErrorSystem<'_, M>, desired: &DesiredSamples, margin: f64) -> (Vec<f64>, Vec<f64>) {
    let options = SdpOptions { disturbance_margin: margin, ..SdpOptions::default() };
    disturbance_and_velocity_bounds(system, desired, &SampledData::continuous(M), &options).unwrap()
}

fn proven_suprema_cover_the_time_between_samples<const M: usize>(name: &str, ff: ControllerKind) {
    let (plant, config, trajectory) = scenario::<M>(name, ff);
    let trajectory = one_move(&trajectory);
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let coarse = desired_along(&mut system, &trajectory, 1e-2);
    let fine = desired_along(&mut system, &trajectory, 1e-5);
    assert!(coarse.proven() && fine.proven());
    let brute = desired_along(&mut system, &trajectory, 1e-6);
    let brute = DesiredSamples::sampled(brute.samples, 1e-6);
    let (w_coarse, v_coarse) = bounds(&system, &coarse, 0.0);
    let (w_fine, v_fine) = bounds(&system, &fine, 0.0);
    let (w_brute, v_brute) = bounds(&system, &brute, 0.0);
    // Without the margin the 10 ms samples miss the peaks: the test could fail.
    let unproven = DesiredSamples::sampled(coarse.samples.clone(), 1e-2);
    let (w_sampled, _) = bounds(&system, &unproven, 0.0);
    eprintln!(
        "{name} {ff:?}: w̄ 10 ms {w_coarse:.4?}, 10 µs {w_fine:.4?}, 1 µs max {w_brute:.4?}, 10 ms unwidened {w_sampled:.4?}"
    );
    for i in 0..2 * M {
        assert!(w_coarse[i] >= w_fine[i] && w_fine[i] >= w_brute[i], "{name} {ff:?} w̄_{i}");
        assert!(v_coarse[i] >= v_fine[i] && v_fine[i] >= v_brute[i], "{name} {ff:?} box_{i}");
        // The fine bound is tight: within 1 % of the brute force where it is not negligible.
        assert!(w_fine[i] <= w_brute[i] * 1.01 + 1e-9 * w_brute.iter().cloned().fold(0.0, f64::max), "{name} w̄_{i}");
    }
    assert!((0..2 * M).any(|i| w_sampled[i] < w_brute[i]), "{name} {ff:?}: 10 ms samples hit every peak");
}

#[test]
fn proven_suprema_spong1_and_planar2() {
    for ff in [ControllerKind::Ff7, ControllerKind::Rigid] {
        proven_suprema_cover_the_time_between_samples::<1>("spong1", ff);
        proven_suprema_cover_the_time_between_samples::<2>("planar2", ff);
    }
}

/// The controller's torque one tick late: a loop with one more sample of delay than modelled.
struct OneTickLate<S: fw_core::Real, const M: usize> {
    inner: fw_core::Controller<S, M>,
    previous: Option<fw_core::Output<S, M>>,
}

impl<S: fw_core::Real, const M: usize> plant::closed_loop::Stepper<M> for OneTickLate<S, M> {
    type Scalar = S;
    type Error = std::convert::Infallible;
    fn step(
        &mut self,
        measurement: &fw_core::Measurement<S, M>,
        reference: &fw_core::Reference<S, M>,
    ) -> Result<fw_core::Output<S, M>, Self::Error> {
        let now = self.inner.step(measurement, reference);
        Ok(self.previous.replace(now).unwrap_or(now))
    }
}

fn run_rows<const M: usize, C: plant::closed_loop::Stepper<M>>(
    plant: &Plant<M>,
    config: &Config<M>,
    trajectory: &Trajectory<M>,
    controller: &mut C,
    duration_s: f64,
) -> (Vec<plant::closed_loop::TraceRow<M>>, Vec<f64>)
where
    C::Error: std::fmt::Debug,
{
    run_rows_with(plant, config, trajectory, controller, duration_s, &plant::closed_loop::Sensors::default())
}

pub(super) fn run_rows_with<const M: usize, C: plant::closed_loop::Stepper<M>>(
    plant: &Plant<M>,
    config: &Config<M>,
    trajectory: &Trajectory<M>,
    controller: &mut C,
    duration_s: f64,
    sensors: &plant::closed_loop::Sensors,
) -> (Vec<plant::closed_loop::TraceRow<M>>, Vec<f64>)
where
    C::Error: std::fmt::Debug,
{
    use plant::closed_loop::{Integrator, Timing, run_substeps};
    let timing =
        Timing { duration_s, sample_period_s: config.sample_period_s, integrator: Integrator::Rk4 { substeps: 4 } };
    let (trace, _, substeps) = run_substeps(plant, controller, trajectory, &timing, sensors).unwrap();
    certificate::ticks::merged_with_hold(&trace, &substeps)
}

/// The loop as it runs (quantized encoders, one sample of delay, the f32 controller) over the
/// whole trajectory: its substep rows with the hold, the desired state every 0.1 ms, the loop
/// model's sampled data, and the first row's state.
pub(super) fn f32_loop_as_it_runs<const M: usize>(
    plant: &Plant<M>,
    config: &Config<M>,
    trajectory: &Trajectory<M>,
    system: &mut ErrorSystem<'_, M>,
) -> (Vec<certificate::ticks::Tick>, DesiredSamples, SampledData, certificate::sdp::SdpInitial) {
    let sensors = plant::closed_loop::Sensors { quantize: true, delay_samples: 1, ..Default::default() };
    let mut controller = config.validate::<f32>().unwrap();
    let (rows, held) = run_rows_with(plant, config, trajectory, &mut controller, trajectory.duration_s(), &sensors);
    let rows = certificate::ticks::with_hold(certificate::ticks::ticks(system, &rows, 1), &held);
    let desired = desired_along(system, trajectory, 1e-4);
    let sampled =
        certificate::LoopModel::new(plant, &sensors, config.sample_period_s, certificate::LoopScalar::F32, trajectory)
            .sampled_data()
            .unwrap();
    let initial = certificate::sdp::SdpInitial::at(&rows[0]);
    (rows, desired, sampled, initial)
}

#[test]
fn substep_rows_extend_the_run_bit_for_bit() {
    let (plant, config, trajectory) = scenario::<2>("planar2", ControllerKind::Ff7);
    let timing = plant::closed_loop::Timing {
        duration_s: 0.05,
        sample_period_s: config.sample_period_s,
        integrator: plant::closed_loop::Integrator::Rk4 { substeps: 4 },
    };
    let sensors = plant::closed_loop::Sensors::default();
    let mut c = config.validate::<f32>().unwrap();
    let (trace, summary) = plant::closed_loop::run(&plant, &mut c, &trajectory, &timing, &sensors, |_| {}).unwrap();
    let mut c = config.validate::<f32>().unwrap();
    let (trace2, summary2, substeps) =
        plant::closed_loop::run_substeps(&plant, &mut c, &trajectory, &timing, &sensors).unwrap();
    assert_eq!((trace.clone(), summary), (trace2, summary2));
    assert_eq!(substeps.len(), 4 * trace.len());
    for (k, pair) in trace.windows(2).enumerate() {
        let end = &substeps[4 * k + 3];
        // The period's last substep is the next tick's state, under the held torque.
        assert_eq!(end.link_angle_rad, pair[1].link_angle_rad);
        assert_eq!(end.motor_velocity_rad_per_s, pair[1].motor_velocity_rad_per_s);
        assert_eq!(end.torque_nm, pair[0].torque_nm);
        assert!((end.time_s - pair[1].time_s).abs() < 1e-12);
    }
}

fn certified_between_ticks_and_one_tick_late_is_caught<const M: usize>(name: &str, ff: ControllerKind) {
    use certificate::sdp::{SdpInitial, certify, check_sdp_run};
    use certificate::ticks;
    let (plant, config, trajectory) = scenario::<M>(name, ff);
    let duration_s = 1.0;
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let mut controller = config.validate::<f64>().unwrap();
    let (rows, held) = run_rows(&plant, &config, &trajectory, &mut controller, duration_s);
    let rows = ticks::with_hold(ticks::ticks(&mut system, &rows, 1), &held);
    let desired = desired_along(&mut system, &trajectory, 1e-4);
    let sampled = certificate::testing::short_run_loop(&plant, &config, &trajectory).sampled_data().unwrap();
    let t0 = &rows[0];
    let initial = SdpInitial::at(t0);
    let options = SdpOptions {
        sigma_grid_per_s: vec![3.0, 10.0, 30.0],
        golden_iterations: 2,
        region_factors: vec![12.0, 4.0],
        ..SdpOptions::default()
    };
    let cert =
        certify(&system, &desired, &sampled, &initial, &options).unwrap_or_else(|e| panic!("{name} {ff:?}: {e}"));
    let check = check_sdp_run(&system, &cert, &rows).unwrap_or_else(|e| panic!("{name} {ff:?}: {e}"));
    let worst_motor = |rows: &[ticks::Tick]| {
        let h = &cert.motor_error_hypotheses;
        let mut w = [0.0f64; 3];
        for r in rows {
            for i in 0..M {
                w[0] = w[0].max(r.angle_error[M + i].abs() / h.angle_rad[i]);
                w[1] = w[1].max(r.velocity_error[M + i].abs() / h.velocity_rad_per_s[i]);
                w[2] = w[2].max(r.acceleration_error[M + i].abs() / h.acceleration_rad_per_s2[i]);
            }
        }
        w
    };
    eprintln!(
        "{name} {ff:?}: {} rows, bound {:.3e} rad, measured {:.3e}, ratio {:.2}, worst |w|/w̄ {:.3}, motor error / hypotheses \
         {:.3?}, sampled part of w̄ {:.3?} of {:.3?}",
        check.rows_checked,
        cert.ultimate_link_error_bound_rad,
        check.measured_ultimate_link_error_rad,
        check.conservatism_ratio,
        check.worst_disturbance_ratio,
        worst_motor(&rows),
        cert.sampled_disturbance_bound,
        cert.disturbance_bound
    );
    assert!(check.hypotheses_hold, "{name} {ff:?}: {check:?}");
    assert!(check.min_envelope_margin >= -1e-9, "{name} {ff:?}: {check:?}");
    assert_eq!(check.rows_checked, 5 * (duration_s / config.sample_period_s).round() as usize);
    // One tick of torque delay beyond the model: caught (hypotheses fail, or V crosses).
    let mut late = OneTickLate { inner: config.validate::<f64>().unwrap(), previous: None };
    let (late_rows, held) = run_rows(&plant, &config, &trajectory, &mut late, duration_s);
    let late_rows = ticks::with_hold(ticks::ticks(&mut system, &late_rows, 1), &held);
    let caught = match check_sdp_run(&system, &cert, &late_rows) {
        Ok(c) => {
            eprintln!(
                "{name} {ff:?} one tick late: worst |w|/w̄ {:.3} (modelled {:.3}), worst hold ratio {:.3} (modelled {:.3}), \
                 {} hold violations, {} disturbance and {} motor violations, motor {:.3?}",
                c.worst_disturbance_ratio,
                check.worst_disturbance_ratio,
                c.worst_hold_ratio,
                check.worst_hold_ratio,
                c.hold_violations,
                c.disturbance_violations,
                c.motor_hypothesis_violations,
                worst_motor(&late_rows)
            );
            !c.hypotheses_hold
        }
        Err(e) => {
            eprintln!("{name} {ff:?} one tick late: {e}");
            true
        }
    };
    assert!(caught, "{name} {ff:?}: a loop one tick later than modelled passed the run check");
}

#[test]
fn spong1_certified_envelope_holds_at_every_substep_and_a_late_torque_is_caught() {
    for ff in [ControllerKind::Ff7, ControllerKind::Rigid] {
        certified_between_ticks_and_one_tick_late_is_caught::<1>("spong1", ff);
    }
}

/// The f32 controller's torque stays within the derived rounding (and hold) bound of the
/// continuous law at every tick and substep.
#[test]
fn spong1_f32_controller_stays_within_the_derived_rounding_bound() {
    use certificate::sdp::{SdpInitial, certify, check_sdp_run};
    use certificate::ticks;
    let (plant, config, trajectory) = scenario::<1>("spong1", ControllerKind::Ff7);
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let mut controller = config.validate::<f32>().unwrap();
    let (rows, held) = run_rows(&plant, &config, &trajectory, &mut controller, 0.5);
    let rows = ticks::with_hold(ticks::ticks(&mut system, &rows, 1), &held);
    let desired = desired_along(&mut system, &trajectory, 1e-4);
    let sampled = certificate::LoopModel::new(
        &plant,
        &plant::closed_loop::Sensors::default(),
        config.sample_period_s,
        certificate::LoopScalar::F32,
        &trajectory,
    )
    .sampled_data()
    .unwrap();
    let t0 = &rows[0];
    let initial = SdpInitial::at(t0);
    let options = SdpOptions { sigma_grid_per_s: vec![10.0, 30.0], golden_iterations: 1, ..SdpOptions::default() };
    let cert = certify(&system, &desired, &sampled, &initial, &options).unwrap();
    let check = check_sdp_run(&system, &cert, &rows).unwrap();
    eprintln!("spong1 FF7 f32: worst hold ratio {:.3}, {check:?}", check.worst_hold_ratio);
    assert_eq!(check.hold_violations, 0, "{check:?}");
    assert!(check.hypotheses_hold, "{check:?}");
}
