//! Tests of the SDP certificate: the affine parametrization, the exact verification against a
//! perturbed candidate, and certificates on planar2 and spong1 checked along simulated runs. (The
//! `V̇` decomposition behind the LMIs, checked against a finite difference along the exact motion,
//! is a unit test of the certificate crate: it builds the SDP's internals. It runs on
//! `certificate::testing::planar2_scenario`, which a test here holds equal to the shipped scenario.)

use certificate::coordinates::Coordinates;
use certificate::error_system::{DesiredSamples, ErrorSystem, FeedforwardKind, desired_along, mass_matrix};
use certificate::sampled::SampledData;
use certificate::sdp::*;
use certificate::testing::{planar2_scenario, short_run, short_run_loop};
use certificate::ticks::{self, Tick};
use fw_core::Config;
use host_sim::controllers::ControllerKind;
use host_sim::scenario::{Experiment, SCENARIOS_DIR, Scenario, scenario_path};
use plant::load::load_named;
use plant::plant::Plant;
use plant::trajectory::Trajectory;

fn scenario<const M: usize>(name: &str, ff: ControllerKind, speed: f64) -> (Plant<M>, Config<M>, Trajectory<M>) {
    let arm = load_named(name).unwrap();
    let mut s = Scenario::from_file(&scenario_path(name)).unwrap();
    s.controller.kind = ff;
    s.trajectory.scale_speed(speed);
    let Experiment { plant, config, trajectory, .. } = s.build::<M>(&arm).unwrap();
    (plant, config, trajectory)
}

#[test]
fn planar2_dynamics_are_affine_in_the_planar_features_and_a_spatial_arm_is_rejected() {
    let (plant, config, _) = scenario::<2>("planar2", ControllerKind::Ff7, 1.0);
    let system = ErrorSystem::new(&plant, &config).unwrap();
    let gear = *plant.model().gear_ratio();
    let coordinates = Coordinates::link_side(&gear);
    let d = affine_dynamics(&system, &coordinates, &Parametrization::planar(2), 1e-9).unwrap();
    let label = |k: usize| d.parametrization.features[k].label();
    // M depends on cos θ2 only, the Christoffel slices on sin θ2 only, ∇g on sin θ1, sin(θ1+θ2).
    let mass: Vec<String> = d.mass.terms.iter().map(|(k, _)| label(*k)).collect();
    assert_eq!(mass, ["cos(θ2)"]);
    for (j, c) in d.christoffel.iter().enumerate() {
        let f: Vec<String> = c.terms.iter().map(|(k, _)| label(*k)).collect();
        assert_eq!(c.constant.amax(), 0.0, "C^({j}) constant part");
        if j < 2 {
            assert_eq!(f, ["sin(θ2)"], "C^({j})");
        } else {
            assert!(f.is_empty(), "rotor slice C^({j}) = {f:?}");
        }
    }
    let mut g: Vec<String> = d.rbar_gradient.terms.iter().map(|(k, _)| label(*k)).collect();
    g.sort();
    assert_eq!(g, ["sin(θ1)", "sin(θ1+θ2)"]);
    // The fit reproduces M at a configuration it was not fitted on.
    let q = [0.4, -1.3, 40.0, -104.0];
    let phi: Vec<f64> = d.parametrization.features.iter().map(|f| f.value(&q[..2])).collect();
    let exact = coordinates.form(&mass_matrix(&plant, &q));
    assert!((d.mass.at(&phi) - exact).amax() < 1e-12);
    // A yaw-pitch-roll arm is not affine in these features.
    let arm = load_named("ypr3").unwrap();
    let path = std::path::Path::new(SCENARIOS_DIR).join("ypr3.toml");
    let Experiment { plant: plant3, config: config3, .. } =
        Scenario::from_file(&path).unwrap().build::<3>(&arm).unwrap();
    let system3 = ErrorSystem::new(&plant3, &config3).unwrap();
    let gear3 = *plant3.model().gear_ratio();
    let err =
        affine_dynamics(&system3, &Coordinates::link_side(&gear3), &Parametrization::planar(3), 1e-9).unwrap_err();
    assert!(matches!(err, SdpError::NotAffine { .. }), "{err}");
}

#[test]
fn the_certificate_crates_planar2_fixture_is_the_shipped_scenario() {
    // The certificate crate's own test of the V̇ identity runs on this fixture instead of the
    // scenario file: it must stay the configuration and trajectory host-sim builds from it.
    for (ff, kind) in [
        (ControllerKind::Ff7, FeedforwardKind::Ff7),
        (ControllerKind::Ff8, FeedforwardKind::Ff8),
        (ControllerKind::Rigid, FeedforwardKind::Rigid),
    ] {
        let (_, config, trajectory) = scenario::<2>("planar2", ff, 1.0);
        let (_, fixture_config, fixture_trajectory) = planar2_scenario(kind);
        assert_eq!(fixture_config, config, "{ff:?}");
        assert_eq!(fixture_trajectory, trajectory, "{ff:?}");
    }
}

/// A quicker search than the default (tests share two cores).
fn test_options() -> SdpOptions {
    SdpOptions {
        sigma_grid_per_s: vec![3.0, 10.0, 30.0],
        golden_iterations: 2,
        region_factors: vec![12.0, 4.0],
        ..SdpOptions::default()
    }
}

struct Checked<const M: usize> {
    cert: SdpCertificate,
    run: SdpRunCheck,
    desired: DesiredSamples,
    sampled: SampledData,
    initial: SdpInitial,
    ticks: Vec<Tick>,
}

fn certify_and_check<const M: usize>(name: &str, ff: ControllerKind, speed: f64, duration_s: f64) -> Checked<M> {
    let (plant, config, trajectory) = scenario::<M>(name, ff, speed);
    let trace = short_run(&plant, &config, &trajectory, duration_s);
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let ticks = ticks::ticks(&mut system, &trace, 1);
    let desired = if system.kind == FeedforwardKind::Ff8 {
        DesiredSamples::sampled(ticks.iter().map(|t| t.desired.clone()).collect(), config.sample_period_s)
    } else {
        desired_along(&mut system, &trajectory, 1e-4)
    };
    let initial = SdpInitial::at(&ticks[0]);
    let sampled = short_run_loop(&plant, &config, &trajectory).sampled_data().unwrap();
    let cert = certify(&system, &desired, &sampled, &initial, &test_options())
        .unwrap_or_else(|e| panic!("{name} {ff:?}: {e}"));
    let run = check_sdp_run(&system, &cert, &ticks).unwrap_or_else(|e| panic!("{name} {ff:?}: {e}"));
    eprintln!(
        "{name} {ff:?}: σ = {:.3} 1/s, bound {:.3e} rad, measured {:.3e} rad, ratio {:.1}, V/envelope ≤ {:.3}, \
         worst |w|/w̄ {:.3}, {} vertices, {} solves, {:.2} s",
        cert.sigma_per_s,
        cert.ultimate_link_error_bound_rad,
        run.measured_ultimate_link_error_rad,
        run.conservatism_ratio,
        run.max_envelope_ratio,
        run.worst_disturbance_ratio,
        cert.vertices,
        cert.sdp_solves,
        cert.solve_time_s
    );
    assert!(run.hypotheses_hold, "{name} {ff:?}: {run:?}");
    assert!(run.min_envelope_margin >= -1e-9, "{run:?}");
    assert!(cert.ultimate_link_error_bound_rad >= run.measured_ultimate_link_error_rad);
    // Per joint: |Δθ_l,i| ≤ b_i with max_i b_i ≤ ‖·‖ bound ≤ sqrt(Σ b_i²) (λ_max ≤ trace), and
    // the run's own joint errors inside.
    for (bounds, euclid) in [
        (&cert.ultimate_joint_error_bound_rad, cert.ultimate_link_error_bound_rad),
        (&cert.joint_error_bound_rad, cert.link_error_bound_rad),
    ] {
        assert_eq!(bounds.len(), M);
        let largest = bounds.iter().copied().fold(0.0, f64::max);
        let root_sum = bounds.iter().map(|b| b * b).sum::<f64>().sqrt();
        assert!(largest <= euclid * (1.0 + 1e-9) && euclid <= root_sum * (1.0 + 1e-9), "{bounds:?} vs {euclid}");
    }
    for (i, (b, m)) in
        cert.ultimate_joint_error_bound_rad.iter().zip(&run.measured_ultimate_joint_error_rad).enumerate()
    {
        assert!(m <= b, "{name} {ff:?}: joint {}: measured {m:.3e} rad beyond the bound {b:.3e} rad", i + 1);
    }
    let sci = |v: &[f64]| v.iter().map(|x| format!("{x:.3e}")).collect::<Vec<_>>().join(", ");
    eprintln!(
        "{name} {ff:?}: per-joint ultimate bounds [{}] rad, measured [{}] rad, ratios {:.2?}",
        sci(&cert.ultimate_joint_error_bound_rad),
        sci(&run.measured_ultimate_joint_error_rad),
        run.joint_conservatism_ratio
    );
    assert!(cert.hessian_min_eigenvalue > 0.0 && cert.kappa > 0.0 && cert.kinetic_weight > 0.0);
    reverify(&system, &desired, &sampled, &initial, &cert, &test_options()).unwrap();
    Checked { cert, run, desired, sampled, initial, ticks }
}

#[test]
fn planar2_ff7_is_certified_at_speed_1_and_a_perturbed_candidate_fails_verification() {
    let c = certify_and_check::<2>("planar2", ControllerKind::Ff7, 1.0, 1.5);
    assert_eq!(c.cert.vertices, 128, "{:?}", c.cert.parameters);
    let (plant, config, _) = scenario::<2>("planar2", ControllerKind::Ff7, 1.0);
    let system = ErrorSystem::new(&plant, &config).unwrap();
    let options = test_options();
    // σ doubled, Π perturbed, a multiplier shrunk: each must fail the exact vertex check.
    let mut wrong = c.cert.clone();
    wrong.sigma_per_s *= 2.0;
    let e = reverify(&system, &c.desired, &c.sampled, &c.initial, &wrong, &options).unwrap_err();
    assert!(matches!(e, SdpError::Verification(_)), "{e}");
    let mut wrong = c.cert.clone();
    wrong.pi[0][2] += 0.2 * (wrong.pi[0][2].abs() + 1.0);
    assert!(reverify(&system, &c.desired, &c.sampled, &c.initial, &wrong, &options).is_err());
    let mut wrong = c.cert.clone();
    wrong.lambda[0] *= 0.5;
    assert!(reverify(&system, &c.desired, &c.sampled, &c.initial, &wrong, &options).is_err());
    // A certificate that claims a smaller ultimate bound than its matrices give is rejected too.
    let mut wrong = c.cert.clone();
    wrong.ultimate_link_error_bound_rad *= 0.5;
    assert!(reverify(&system, &c.desired, &c.sampled, &c.initial, &wrong, &options).is_err());
    // So is one that claims a smaller bound on one joint, ultimate or for all time.
    let mut wrong = c.cert.clone();
    wrong.ultimate_joint_error_bound_rad[1] *= 0.9;
    assert!(reverify(&system, &c.desired, &c.sampled, &c.initial, &wrong, &options).is_err());
    let mut wrong = c.cert.clone();
    wrong.joint_error_bound_rad[0] *= 0.9;
    assert!(reverify(&system, &c.desired, &c.sampled, &c.initial, &wrong, &options).is_err());
    let _ = (&c.run, &c.ticks);
}

#[test]
fn planar2_ff8_is_certified_and_a_wrong_envelope_is_caught_along_the_run() {
    let c = certify_and_check::<2>("planar2", ControllerKind::Ff8, 1.0, 1.5);
    let (plant, config, _) = scenario::<2>("planar2", ControllerKind::Ff8, 1.0);
    let system = ErrorSystem::new(&plant, &config).unwrap();
    // σ doubled: caught only if V comes close enough to the envelope (reported, not asserted).
    let mut wrong = c.cert.clone();
    wrong.sigma_per_s *= 2.0;
    let doubled = check_sdp_run(&system, &wrong, &c.ticks);
    eprintln!("planar2 FF8 with σ doubled: caught = {}", doubled.is_err());
    // The ultimate level shrunk to the measured error's scale is caught.
    let mut wrong = c.cert.clone();
    let v_max = c.ticks.iter().map(|t| c.cert.value(&t.mass, &t.angle_error, &t.velocity_error)).fold(0.0, f64::max);
    wrong.ultimate_v = 0.5 * v_max;
    let err = check_sdp_run(&system, &wrong, &c.ticks).unwrap_err();
    assert!(err.v > err.envelope);
}

#[test]
fn spong1_is_certified_within_a_factor_5_and_a_shrunk_ultimate_level_is_caught() {
    for ff in [ControllerKind::Rigid, ControllerKind::Ff7, ControllerKind::Ff8] {
        let c = certify_and_check::<1>("spong1", ff, 1.0, 1.5);
        // One joint: M constant, no Coriolis; FF7 and rigid add ∇g = −m g l_c sin θ.
        assert_eq!(c.cert.vertices, if ff == ControllerKind::Ff8 { 1 } else { 2 });
        assert!(c.cert.region_level.is_infinite());
        assert!(c.run.conservatism_ratio < 5.0, "{ff:?}: {:?}", c.run);
        // V reaches a fraction r of its envelope; an ultimate level shrunk to r/2 is crossed.
        let (plant, config, _) = scenario::<1>("spong1", ff, 1.0);
        let system = ErrorSystem::new(&plant, &config).unwrap();
        let mut wrong = c.cert.clone();
        wrong.ultimate_v *= 0.5 * c.run.max_envelope_ratio;
        let err = check_sdp_run(&system, &wrong, &c.ticks).unwrap_err();
        assert!(err.v > err.envelope, "{err}");
        // σ doubled only steepens the rise from V(0): not caught on these runs.
        let mut doubled = c.cert.clone();
        doubled.sigma_per_s *= 2.0;
        eprintln!("spong1 {ff:?} with σ doubled: caught = {}", check_sdp_run(&system, &doubled, &c.ticks).is_err());
    }
}

/// The report table (`cargo test -p host-sim --test certificate_runs sdp::study -- --ignored
/// --nocapture`): whole scenario runs, default search.
#[test]
#[ignore = "minutes: the full σ/region search on whole scenario runs"]
fn study() {
    fn row<const M: usize>(name: &str, ff: ControllerKind) {
        let (plant, config, trajectory) = scenario::<M>(name, ff, 1.0);
        let trace = short_run(&plant, &config, &trajectory, trajectory.duration_s() + 0.5);
        let mut system = ErrorSystem::new(&plant, &config).unwrap();
        let ticks = ticks::ticks(&mut system, &trace, 1);
        let desired = if system.kind == FeedforwardKind::Ff8 {
            DesiredSamples::sampled(ticks.iter().map(|t| t.desired.clone()).collect(), config.sample_period_s)
        } else {
            desired_along(&mut system, &trajectory, 1e-4)
        };
        match certify(
            &system,
            &desired,
            &short_run_loop(&plant, &config, &trajectory).sampled_data().unwrap(),
            &SdpInitial::at(&ticks[0]),
            &SdpOptions::default(),
        ) {
            Ok(cert) => {
                let run = check_sdp_run(&system, &cert, &ticks).unwrap();
                println!(
                    "| {name} | {} | yes | {:.2} | {:.3e} | {:.3e} | {:.1} | {} | {:.3} | {} | {:.1} |",
                    system.kind.label(),
                    cert.sigma_per_s,
                    cert.ultimate_link_error_bound_rad,
                    run.measured_ultimate_link_error_rad,
                    run.conservatism_ratio,
                    run.hypotheses_hold,
                    run.max_envelope_ratio,
                    cert.vertices,
                    cert.solve_time_s
                );
            }
            Err(e) => println!("| {name} | {} | no: {e} |", system.kind.label()),
        }
    }
    println!(
        "| arm | FF | certified | σ 1/s | bound rad | measured rad | ratio | hypotheses | max V/env | vertices | s |"
    );
    for ff in [ControllerKind::Rigid, ControllerKind::Ff7, ControllerKind::Ff8] {
        row::<1>("spong1", ff);
    }
    for ff in [ControllerKind::Rigid, ControllerKind::Ff7, ControllerKind::Ff8] {
        row::<2>("planar2", ff);
    }
}

/// How far the planar2 FF7 certificate stretches with the trajectory's speed (default search).
#[test]
#[ignore = "minutes: several certifications"]
fn speed_scan() {
    for speed in [1.5, 2.0, 2.5] {
        let (plant, config, trajectory) = scenario::<2>("planar2", ControllerKind::Ff7, speed);
        let trace = short_run(&plant, &config, &trajectory, trajectory.duration_s() + 0.5);
        let mut system = ErrorSystem::new(&plant, &config).unwrap();
        let ticks = ticks::ticks(&mut system, &trace, 1);
        let desired = desired_along(&mut system, &trajectory, 1e-4);
        match certify(
            &system,
            &desired,
            &short_run_loop(&plant, &config, &trajectory).sampled_data().unwrap(),
            &SdpInitial::at(&ticks[0]),
            &SdpOptions::default(),
        ) {
            Ok(cert) => {
                let run = check_sdp_run(&system, &cert, &ticks).unwrap();
                println!(
                    "planar2 FF7 speed {speed}: σ = {:.2}, bound {:.3e} rad, measured {:.3e} rad, ratio {:.1}, hypotheses {}",
                    cert.sigma_per_s,
                    cert.ultimate_link_error_bound_rad,
                    run.measured_ultimate_link_error_rad,
                    run.conservatism_ratio,
                    run.hypotheses_hold
                );
            }
            Err(e) => println!("planar2 FF7 speed {speed}: not certified: {e}"),
        }
    }
}

#[test]
fn an_envelope_crossing_beyond_the_named_tolerance_is_reported_and_round_off_is_counted() {
    use certificate::envelope::ENVELOPE_RELATIVE_TOLERANCE;
    let c = certify_and_check::<1>("spong1", ControllerKind::Ff8, 1.0, 1.5);
    let (plant, config, _) = scenario::<1>("spong1", ControllerKind::Ff8, 1.0);
    let system = ErrorSystem::new(&plant, &config).unwrap();
    // The comparison's scale at t0 (the check's: the envelope or V_∞, whichever is larger).
    let scale = c.cert.envelope(0.0).max(c.cert.ultimate_v);
    // Tick 0 with its velocity error pushed along the motor axis until V(0) exceeds the envelope
    // by f × tolerance × scale (V is increasing in the push: bisection).
    let pushed = |f: f64| {
        let target = c.cert.envelope(0.0) + f * ENVELOPE_RELATIVE_TOLERANCE * scale;
        let t0 = &c.ticks[0];
        let at = |s: f64| {
            let mut dqd = t0.velocity_error.clone();
            dqd[1] += s;
            dqd
        };
        let value = |s: f64| c.cert.value(&t0.mass, &t0.angle_error, &at(s));
        let (mut lo, mut hi) = (0.0, 1.0);
        while value(hi) < target {
            hi *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if value(mid) < target { lo = mid } else { hi = mid }
        }
        let mut ticks = c.ticks.clone();
        ticks[0].velocity_error = at(hi);
        ticks
    };
    let ok = check_sdp_run(&system, &c.cert, &pushed(0.5)).unwrap();
    assert!(ok.hypotheses_hold && ok.round_off_envelope_crossings >= 1, "{ok:?}");
    assert!(ok.min_envelope_margin < 0.0 && ok.min_envelope_margin >= -ENVELOPE_RELATIVE_TOLERANCE, "{ok:?}");
    let err = check_sdp_run(&system, &c.cert, &pushed(2.0)).unwrap_err();
    assert_eq!(err.time_s, c.ticks[0].time_s);
    assert!(err.v > err.envelope, "{err}");
}

#[test]
fn vertex_generation_is_verified_at_every_vertex_and_no_worse_than_the_full_sdp() {
    // The working-set SDP is a relaxation of the full one: its verified bound may not exceed the
    // full SDP's (beyond solver tolerance), and its certificate must pass the exact re-check that
    // rebuilds every vertex LMI.
    let (plant, config, trajectory) = scenario::<2>("planar2", ControllerKind::Ff8, 1.0);
    let trace = short_run(&plant, &config, &trajectory, 1.0);
    let mut system = ErrorSystem::new(&plant, &config).unwrap();
    let ticks = ticks::ticks(&mut system, &trace, 1);
    let desired = DesiredSamples::sampled(ticks.iter().map(|t| t.desired.clone()).collect(), config.sample_period_s);
    let sampled = short_run_loop(&plant, &config, &trajectory).sampled_data().unwrap();
    let initial = SdpInitial::at(&ticks[0]);
    let generated = test_options();
    assert!(generated.vertex_batch > 0);
    let full = SdpOptions { vertex_batch: 0, ..test_options() };
    let a = certify(&system, &desired, &sampled, &initial, &generated).unwrap();
    let b = certify(&system, &desired, &sampled, &initial, &full).unwrap();
    reverify(&system, &desired, &sampled, &initial, &a, &full).unwrap();
    reverify(&system, &desired, &sampled, &initial, &b, &full).unwrap();
    assert_eq!(a.vertices, b.vertices);
    assert!(
        a.ultimate_link_error_bound_rad <= b.ultimate_link_error_bound_rad * (1.0 + 1e-3),
        "generated {:.6e} vs full {:.6e}",
        a.ultimate_link_error_bound_rad,
        b.ultimate_link_error_bound_rad
    );
    eprintln!(
        "planar2 FF8: generated {:.6e} rad ({} SDPs, {:.2} s), full {:.6e} rad ({} SDPs, {:.2} s)",
        a.ultimate_link_error_bound_rad,
        a.sdp_solves,
        a.solve_time_s,
        b.ultimate_link_error_bound_rad,
        b.sdp_solves,
        b.solve_time_s
    );
}

/// `summary.json` states the SDP certificate's bound per joint, by name, beside the measured error.
#[test]
fn summary_json_states_the_sdp_bound_of_each_joint_by_name() {
    use host_sim::scenario::{Variant, run_variant_with};
    let variant = Variant { sdp: true, ..Variant::default() };
    let out = run_variant_with("spong1", ControllerKind::Ff7, &variant, |_| {}).unwrap();
    let summary = host_sim::output::json::summary_json(&out);
    let sdp = &summary["certificate"]["sdp"];
    assert_eq!(sdp["certified"], true, "{sdp}");
    let joints = sdp["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 1);
    assert_eq!(joints[0]["joint"], "joint1");
    let bound = joints[0]["ultimate_error_bound_rad"].as_f64().unwrap();
    let measured = joints[0]["measured_ultimate_error_rad"].as_f64().unwrap();
    // One joint: the per-joint bound is the Euclidean one.
    let euclid = sdp["ultimate_link_error_bound_rad"].as_f64().unwrap();
    assert!(measured > 0.0 && measured <= bound && (bound - euclid).abs() <= 1e-9 * euclid, "{sdp}");
}
