//! The fixed-point controller (`I32F32`) against the `f32` one on host-sim's full plants: the
//! same streams replayed through both, and each closing the loop (spong1, planar2, puma6; FF7,
//! FF8; quantized, noisy, delayed sensors). Tolerances, stated:
//!
//! - fixed-point arithmetic: `|u_Q32 − u_f64| ≤ 1e-6 N·m` on every stream;
//! - against `f32`: `|u_Q32 − u_f32| ≤ |u_f32 − u_f64|max + 1e-6 N·m` — the difference is the
//!   `f32` step's own rounding;
//! - closed loop: `|e_Q32(t) − e_f32(t)| ≤ 1e-5 rad` and `|e_Q32(t) − e_f64(t)| ≤ 1e-5 rad` (the
//!   tracking errors are 1–3 mrad), the same max tracking error to 1 %, no fault. With quantized
//!   encoders the loop is discontinuous: any difference eventually flips an encoder count, after
//!   which two runs differ by a few µrad whatever the scalar (`f32` and `f64` do too), so the
//!   closed-loop tolerance is absolute, not "closer to `f64` than `f32` is".

use host_sim::controllers::ControllerKind;
use host_sim::scenario::{ScalarName, Scenario, scenario_path};
use host_sim::studies::fixed_point;

const TORQUE_TOLERANCE_NM: f64 = 1e-6;
const LINK_ERROR_TOLERANCE_RAD: f64 = 1e-5;

#[test]
fn q32_controller_matches_f32_on_the_same_streams_and_in_closed_loop() {
    for name in ["spong1", "planar2", "puma6"] {
        for ff in [ControllerKind::Ff7, ControllerKind::Ff8] {
            let c = fixed_point::case(name, ff, ScalarName::I32F32, Some(1.5), 3000).unwrap();
            let what = format!("{name} {ff:?}: {c:#?}");
            for s in [&c.random, &c.closed_loop_streams] {
                assert!(s.ticks >= 3000, "{what}");
                assert!(s.fixed_vs_f64.max <= TORQUE_TOLERANCE_NM, "{what}");
                assert!(s.fixed_vs_f32.max <= s.f32_vs_f64.max + TORQUE_TOLERANCE_NM, "{what}");
            }
            let l = &c.closed_loop;
            assert!(l.fixed_fault.is_none(), "{what}");
            assert!(l.link_error_difference_rad.max <= LINK_ERROR_TOLERANCE_RAD, "{what}");
            assert!(l.fixed_vs_f64_rad.max <= LINK_ERROR_TOLERANCE_RAD, "{what}");
            assert!((l.fixed_max_link_error_rad - l.f32_max_link_error_rad).abs() <= 0.01 * l.f32_max_link_error_rad);
        }
    }
}

#[test]
fn scenario_files_select_the_fixed_point_scalars() {
    let path = scenario_path("planar2");
    let text = std::fs::read_to_string(&path).unwrap().replace("scalar = \"f32\"", "scalar = \"i32f32\"");
    let mut s: Scenario = toml::from_str(&text).unwrap();
    assert_eq!(s.controller.scalar, ScalarName::I32F32);
    s.duration_s = Some(0.3);
    let arm = s.load_arm(path.parent().unwrap()).unwrap();
    let fixed = s.run(&arm, |_| {}).unwrap();
    s.controller.scalar = ScalarName::F32;
    let float = s.run(&arm, |_| {}).unwrap();
    assert!(fixed.summary.first_fault.is_none());
    // Link angles (both joints) agree to far below the tracking error.
    let worst = (0..fixed.trace.len().min(float.trace.len()))
        .flat_map(|k| (0..2).map(move |j| (k, j)))
        .map(|(k, j)| (fixed.trace.link_angle_rad(k, j) - float.trace.link_angle_rad(k, j)).abs())
        .fold(0.0, f64::max);
    assert!(worst < LINK_ERROR_TOLERANCE_RAD, "{worst:e}");
    let text = text.replace("scalar = \"i32f32\"", "scalar = \"i16f16\"");
    assert_eq!(toml::from_str::<Scenario>(&text).unwrap().controller.scalar, ScalarName::I16F16);
}
