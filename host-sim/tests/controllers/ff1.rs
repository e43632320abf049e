//! FF1, the exact inverse, on the shipped scenarios: its defining identity, the deflection
//! rates, its closed loop against FF7's, and the arms it refuses.

use fw_core::{Config, Controller, FeedforwardSpec};
use host_sim::controllers::ff1::{ExactInverse, ExactInverseError};
use host_sim::scenario::{Experiment, Scenario};
use plant::closed_loop::{self, Integrator, Sensors, Timing};
use plant::load::load_named;
use plant::plant::Plant;
use plant::trajectory::Trajectory;

fn shipped<const M: usize>(name: &str) -> (Plant<M>, Config<M>, Trajectory<M>, Timing) {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml"));
    let scenario = Scenario::from_file(&file).unwrap();
    let arm = scenario.load_arm(file.parent().unwrap()).unwrap();
    let Experiment { plant, config, trajectory, timing, .. } = scenario.build::<M>(&arm).unwrap();
    (plant, config, trajectory, timing)
}

fn spong1() -> (Plant<1>, Config<1>, Trajectory<1>, Timing) {
    shipped("spong1")
}

/// The defining identity, checked by the plant's own forward dynamics (full `M`, Cholesky):
/// at the desired state with `u_ff`, the plant's accelerations are `θ̈_ld` and `θ̈_md`.
fn check_plant_follows_the_desired_accelerations<const M: usize>(name: &str) {
    let (plant, config, trajectory, _) = shipped::<M>(name);
    let mut ff1 = ExactInverse::<f64, M>::new(&plant, &config, &trajectory).unwrap();
    let (mut worst, mut scale): (f64, f64) = (0.0, 0.0);
    let n = *plant.model().gear_ratio();
    for k in 1..90 {
        let t = k as f64 * 0.05;
        let d = trajectory.derivatives(t);
        let (ff, motor_acceleration) = ff1.feedforward_at(t);
        let mut x = vec![0.0; 4 * M];
        for i in 0..M {
            x[i] = d[0][i];
            x[M + i] = ff.motor_angle_desired_rad[i];
            x[2 * M + i] = d[1][i];
            x[3 * M + i] = ff.motor_velocity_desired_rad_per_s[i];
        }
        let mut dx = vec![0.0; 4 * M];
        plant.derivative(&x, &ff.torque_nm, &mut dx);
        for i in 0..M {
            worst = worst.max((dx[2 * M + i] - d[2][i]).abs());
            worst = worst.max((dx[3 * M + i] - motor_acceleration[i]).abs() / n[i]);
            scale = scale.max(d[2][i].abs());
        }
    }
    assert!(scale > 1.0, "{name}: the trajectory should accelerate");
    assert!(worst < 1e-6 * scale, "{name}: residual {worst:e} (scale {scale})");
}

#[test]
fn the_plant_driven_by_ff1_at_the_desired_state_follows_the_desired_accelerations() {
    check_plant_follows_the_desired_accelerations::<1>("spong1");
    // Two coupled links (Coriolis, gravity coupling) in Spong's model.
    check_plant_follows_the_desired_accelerations::<2>("planar2-spong");
}

/// The deflection `δ_d = N θ_ld − θ_md` (small beside `N θ_ld`, so checked on its own): the
/// jets' `δ̇_d` and `δ̈_d` are the rates of `δ_d` and `δ̇_d` (central differences).
#[test]
fn deflection_rates_are_the_derivatives_of_the_deflection() {
    let (plant, config, trajectory, _) = spong1();
    check_deflection_rates(&plant, &config, &trajectory);
    // A hardening spring (a third of the torque in the cubic term at the run's deflection):
    // δ̈ then carries the curvature term −k_1'' δ̇² / k_1'.
    let mut arm = load_named("spong1").unwrap();
    arm.joints[0].drive.spring =
        fw_core::SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad: 1.5e4, cubic_link_side_nm_per_rad3: 5e9 };
    let cubic = Plant::<1>::new(&arm).unwrap();
    check_deflection_rates(&cubic, &config, &trajectory);
}

fn check_deflection_rates(plant: &Plant<1>, config: &Config<1>, trajectory: &Trajectory<1>) {
    let mut ff1 = ExactInverse::<f64, 1>::new(plant, config, trajectory).unwrap();
    let n = plant.model().gear_ratio()[0];
    let mut deflection = |t: f64| {
        let d = trajectory.derivatives(t);
        let (ff, acc) = ff1.feedforward_at(t);
        [
            n * d[0][0] - ff.motor_angle_desired_rad[0],
            n * d[1][0] - ff.motor_velocity_desired_rad_per_s[0],
            n * d[2][0] - acc[0],
        ]
    };
    let h = 1e-5;
    let mut largest: f64 = 0.0;
    for t in [0.1, 0.3, 0.55, 0.9, 1.7] {
        let (p, m, c) = (deflection(t + h), deflection(t - h), deflection(t));
        for order in 0..2 {
            let fd = (p[order] - m[order]) / (2.0 * h);
            assert!(
                (fd - c[order + 1]).abs() < 1e-5 * (1.0 + c[order + 1].abs()),
                "t {t} order {order}: {fd} vs {}",
                c[order + 1]
            );
        }
        largest = largest.max(c[2].abs());
    }
    assert!(largest > 1.0, "the deflection should accelerate: {largest}");
}

/// In closed loop FF1 leaves only the sampling (zero-order hold) error: far below FF7's, and
/// shrinking with the sample period.
#[test]
fn ff1_tracks_far_better_than_ff7_and_its_error_is_the_sampling_error() {
    let (plant, config, trajectory, timing) = spong1();
    let sensors = Sensors { quantize: false, ..Sensors::default() };
    let max_error = |period: f64, exact: bool| {
        let config = Config { sample_period_s: period, feedforward: FeedforwardSpec::Ff7, ..config };
        let timing = Timing { sample_period_s: period, integrator: Integrator::Rk4 { substeps: 4 }, ..timing };
        let summary = if exact {
            let mut c = ExactInverse::<f64, 1>::new(&plant, &config, &trajectory).unwrap();
            closed_loop::run(&plant, &mut c, &trajectory, &timing, &sensors, |_| {}).unwrap().1
        } else {
            let mut c: Controller<f64, 1> = config.validate().unwrap();
            closed_loop::run(&plant, &mut c, &trajectory, &timing, &sensors, |_| {}).unwrap().1
        };
        summary.max_link_error_rad[0]
    };
    let ff7 = max_error(1e-4, false);
    let ff1 = max_error(1e-4, true);
    let ff1_coarse = max_error(4e-4, true);
    assert!(ff1 < ff7 / 100.0, "FF1 {ff1:e} vs FF7 {ff7:e}");
    assert!(ff1_coarse > 2.0 * ff1, "FF1 error should grow with the period: {ff1:e} → {ff1_coarse:e}");
}

#[test]
fn arms_with_rotors_on_moving_links_are_rejected() {
    let arm = load_named("planar2").unwrap();
    let plant = Plant::<2>::new(&arm).unwrap();
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/planar2.toml");
    let Experiment { config, trajectory, .. } = Scenario::from_file(&file).unwrap().build::<2>(&arm).unwrap();
    match ExactInverse::<f64, 2>::new(&plant, &config, &trajectory) {
        Err(ExactInverseError::GyroscopicCoupling { relative_size }) => assert!(relative_size > 1e-6),
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("planar2's elbow rotor rides on link 1: M_12 ≠ 0"),
    }
}
