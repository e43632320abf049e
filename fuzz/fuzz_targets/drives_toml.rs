//! The drives file parser (`plant::load::load_texts`) on arbitrary text, against a shipped
//! URDF picked by the first byte. It must never panic; an error names the drives file (or the
//! URDF) and says something; an arm it accepts has every drive number in its documented range
//! and a model fw-core validates.
#![no_main]

use libfuzzer_sys::fuzz_target;
use plant::load::{ChainOverride, SHIPPED_ARMS, load_texts, shipped};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else { return };
    let Some(drives) = fuzz::text(rest) else { return };
    let name = SHIPPED_ARMS[usize::from(pick) % SHIPPED_ARMS.len()];
    let (urdf, _) = shipped(name).expect("shipped arm");
    let (urdf_path, drives_path) = (Path::new("arm.urdf"), Path::new("drives.toml"));
    match load_texts(urdf, urdf_path, drives, drives_path, &ChainOverride::default()) {
        Ok(loaded) => {
            let arm = loaded.arm;
            assert!((1..=7).contains(&arm.joint_count()));
            for j in &arm.joints {
                let d = &j.drive;
                for (field, v, strictly) in [
                    ("gear_ratio", d.gear_ratio, true),
                    ("rotor_axial_inertia_kg_m2", d.rotor_axial_inertia_kg_m2, true),
                    ("rotor_transverse_inertia_kg_m2", d.rotor_transverse_inertia_kg_m2, false),
                    ("rotor_mass_kg", d.rotor_mass_kg, false),
                    ("link_viscous_nm_s_per_rad", d.link_viscous_nm_s_per_rad, false),
                    ("link_coulomb_nm", d.link_coulomb_nm, false),
                    ("motor_viscous_nm_s_per_rad", d.motor_viscous_nm_s_per_rad, false),
                    ("motor_coulomb_nm", d.motor_coulomb_nm, false),
                    ("torque_limit_nm", d.torque_limit_nm, true),
                ] {
                    assert!(v.is_finite() && (v > 0.0 || (!strictly && v == 0.0)), "{}.{field} = {v} accepted", j.name);
                }
                assert!(d.motor_encoder_counts_per_rev != Some(0) && d.link_encoder_counts_per_rev != Some(0));
                if let Some([lo, hi]) = j.limits.position_rad {
                    assert!(lo.is_finite() && hi.is_finite() && lo < hi, "{}: limits [{lo}, {hi}] accepted", j.name);
                }
            }
            let ok = plant::with_joint_count!(arm.joint_count(), true, valid(&arm));
            assert!(ok, "an accepted arm whose model fw-core rejects");
        }
        Err(e) => {
            assert!(e.file == drives_path || e.file == urdf_path, "error names {}", e.file.display());
            assert!(!e.message.trim().is_empty());
        }
    }
});

fn valid<const M: usize>(arm: &plant::arm::Arm) -> bool {
    arm.arm_model_spec::<M>().is_some_and(|s| s.validate().is_ok())
}
