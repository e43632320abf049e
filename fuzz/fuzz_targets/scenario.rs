//! The scenario parser on arbitrary text: `toml` into `Scenario`, then every check a run makes
//! before its first tick (`Scenario::build` against the arm it names, or spong1), then
//! fw-core's validation of the configuration it built. Never a panic, a hang or an allocation
//! the size of a field's value; errors are `ScenarioError`s whose field, where they name one,
//! `field_line` can look up.
#![no_main]

use fw_core::Q32;
use host_sim::scenario::{MAX_TICKS, Scenario, ScenarioError, field_line};
use libfuzzer_sys::fuzz_target;
use plant::arm::Arm;
use plant::load::{ChainOverride, load_texts, shipped};
use std::path::Path;

fn arm(name: &str) -> Arm {
    let name = if shipped(name).is_some() { name } else { "spong1" };
    let (urdf, drives) = shipped(name).expect("shipped arm");
    load_texts(urdf, Path::new("arm.urdf"), drives, Path::new("drives.toml"), &ChainOverride::default())
        .expect("shipped arm loads")
        .arm
}

fn build<const M: usize>(s: &Scenario, arm: &Arm, text: &str) {
    match s.build::<M>(arm) {
        Ok(e) => {
            // 1 to MAX_TICKS ticks (rounded; the bound with a little slack for the rounding).
            let ticks = e.timing.duration_s / e.timing.sample_period_s;
            let max = MAX_TICKS as f64 + 0.5;
            assert!(ticks.is_finite() && (0.5 * (1.0 - 1e-9)..=max * (1.0 + 1e-9)).contains(&ticks), "{ticks} ticks");
            let _ = e.config.validate::<f32>();
            let _ = e.config.validate::<f64>();
            let _ = e.config.validate::<Q32>();
        }
        Err(ScenarioError::Field(f)) => {
            assert!(!f.to_string().is_empty());
            if let Some(field) = f.field() {
                let _ = field_line(text, &field);
            }
        }
        Err(other) => assert!(!other.to_string().is_empty()),
    }
}

fuzz_target!(|data: &[u8]| {
    let Some(text) = fuzz::text(data) else { return };
    let Ok(s) = toml::from_str::<Scenario>(text) else { return };
    let mut arm = arm(&s.arm);
    if let Some(m) = s.rotor_mounting {
        arm.mounting = m;
    }
    let n = arm.joint_count();
    plant::with_joint_count!(n, panic!("shipped arm with {n} joints"), build(&s, &arm, text));
});
