//! The URDF loader on arbitrary text: `plant::urdf::chain` (the checked, bounded reduction to
//! the driven chain), then `drives-template` on what it accepts, then loading the template
//! once its two marked numbers per joint are filled. Never a panic or a hang; an accepted
//! chain has finite geometry, unit axes, finite ordered limits and possible mass properties;
//! the template is valid TOML that names every joint and loads (or fails on something other
//! than its own syntax).
#![no_main]

use libfuzzer_sys::fuzz_target;
use plant::load::{ChainOverride, load_texts};
use plant::template::drives_template;
use plant::urdf::{ChainSelection, chain};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some(text) = fuzz::text(data) else { return };
    let file = Path::new("arm.urdf");
    let sel = ChainSelection::default();
    let c = match chain(text, file, &sel) {
        Ok(c) => c,
        Err(e) => {
            assert_eq!(e.file, file);
            assert!(!e.message.trim().is_empty());
            return;
        }
    };
    assert!(!c.joints.is_empty());
    for j in &c.joints {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        assert!(finite(&j.xyz) && finite(&j.rpy), "joint '{}': origin {:?} {:?}", j.name, j.xyz, j.rpy);
        let norm = j.axis.iter().map(|a| a * a).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-9, "joint '{}': axis {:?}", j.name, j.axis);
        if let Some([lo, hi]) = j.limits.position_rad {
            assert!(lo.is_finite() && hi.is_finite() && lo < hi, "joint '{}': limits [{lo}, {hi}]", j.name);
        }
        for v in [j.limits.effort_nm, j.limits.velocity_rad_per_s].into_iter().flatten() {
            assert!(v.is_finite() && v > 0.0);
        }
        let b = &j.body;
        assert!(b.mass_kg.is_finite() && b.mass_kg >= 0.0, "joint '{}': mass {}", j.name, b.mass_kg);
        assert!(finite(&b.com_m) && b.inertia_com_kg_m2.iter().all(|r| finite(r)), "joint '{}': body {b:?}", j.name);
    }
    let t = drives_template(text, file, &sel).expect("the template of an accepted chain");
    let table: toml::Table = match toml::from_str(&t) {
        Ok(t) => t,
        Err(e) => panic!("drives-template wrote invalid TOML: {e}\n{t}"),
    };
    let joints = table.get("joints").and_then(|j| j.as_table()).expect("[joints]");
    for j in &c.joints {
        assert!(joints.contains_key(&j.name), "template has no [joints] entry for '{}'", j.name);
    }
    let filled =
        t.replace("gear_ratio = 0.0", "gear_ratio = 101.0").replace("torque_limit_nm = 0.0", "torque_limit_nm = 1.0");
    let drives = Path::new("drives.toml");
    if let Err(e) = load_texts(text, file, &filled, drives, &ChainOverride::default()) {
        assert!(
            !(e.file == drives && e.message.contains("TOML parse error")),
            "the filled template does not parse: {e}\n{filled}"
        );
    }
});
