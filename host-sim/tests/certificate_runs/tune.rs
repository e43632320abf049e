//! `host-sim tune` (issue 13 item 4): the chosen gains are certified, re-certify to the same bound
//! from the printed scenario fragment alone, and are no worse than the hand-set gains.

use host_sim::scenario::{Scenario, scenario_path};
use host_sim::studies::tune::{Tier, TuneError, TuneOptions, certify_experiment, tune};

fn options() -> TuneOptions {
    TuneOptions { factors: vec![0.5, 1.0, 2.0], refine: false, ..TuneOptions::default() }
}

#[test]
fn spong1_ff7_tuned_gains_are_certified_and_no_worse_than_the_hand_set_ones() {
    let arm = plant::load::load_named("spong1").unwrap();
    let s = Scenario::from_file(&scenario_path("spong1")).unwrap();
    let report = tune(&s, &arm, 0.5, &options()).unwrap();
    eprintln!("{}", report.render());
    assert_eq!(report.candidates.len(), 9);
    let hand = report.hand_set();
    assert_eq!(hand.factors, (1.0, 1.0));
    assert_eq!(hand.position_gain_nm_per_rad, s.controller.position_gain_nm_per_rad);
    let chosen = report.chosen().expect("a certified candidate");
    let bound = chosen.bound_rad().unwrap();
    // spong1 FF7 at ×0.5 is a priori with saturation proven absent for the hand-set gains.
    assert_eq!(hand.tier(), Some(Tier::APriori), "{:?}", hand.certificate.as_ref().map(|c| c.basis_label()));
    assert_eq!(chosen.tier(), Some(Tier::APriori));
    assert!(chosen.within_torque_limits());
    assert!(bound <= hand.bound_rad().unwrap());
    for c in &report.candidates {
        if c.tier() == Some(Tier::APriori) {
            assert!(bound <= c.bound_rad().unwrap(), "{:?} beats the chosen {:?}", c.factors, chosen.factors);
        }
    }
    // The printed fragment alone gives back the chosen gains and the same certified bound.
    let fragment: toml::Table = toml::from_str(&chosen.scenario_fragment()).unwrap();
    let controller = fragment["controller"].as_table().unwrap();
    let mut tuned = s.clone();
    tuned.controller.position_gain_nm_per_rad = controller["position_gain_nm_per_rad"].clone().try_into().unwrap();
    tuned.controller.velocity_feedback = controller["velocity_feedback"].clone().try_into().unwrap();
    tuned.trajectory.scale_speed(0.5);
    let experiment = tuned.build::<1>(&arm).unwrap();
    let again = certify_experiment(&experiment, &options().sdp).unwrap();
    let rel = (again.ultimate_link_error_bound_rad / bound - 1.0).abs();
    assert!(rel < 1e-9, "re-certified {} vs {bound}", again.ultimate_link_error_bound_rad);
    // What it does not search is refused, not searched wrongly.
    let no_one = TuneOptions { factors: vec![0.5, 2.0], ..options() };
    assert!(matches!(tune(&s, &arm, 0.5, &no_one), Err(TuneError::Unsupported(_))));
    let mut ff8 = s.clone();
    ff8.controller.kind = host_sim::controllers::ControllerKind::Ff8;
    assert!(matches!(tune(&ff8, &arm, 0.5, &options()), Err(TuneError::Unsupported(_))));
}
