//! Fault injection in host-sim (issue 14 item 3): each fault class in a short deterministic run
//! of planar2 (FF7 or FF8, f32, 10 kHz) with its expected code, joint, output and latch
//! behaviour under fw-core's supervision; the edge checks of `[supervision]` and `[faults]`; and
//! a scenario without `[faults]` running bit for bit as before.
//!
//! The move is slow (0.03 rad in 0.2 s): the healthy motor step stays below 0.004 rad per tick,
//! well under the 0.05 rad jump limit, so every fault below is the injected one.

use fw_core::{Controller, Measurement};
use host_sim::output::json::summary_json;
use host_sim::scenario::{FieldError, Scenario, ScenarioError};
use plant::closed_loop::{Summary, TraceRow};
use plant::faults::{InjectedKind, InjectionSummary, SensorFaultKind};
use std::path::{Path, PathBuf};

const ARMS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/arms");
const BIN: &str = env!("CARGO_BIN_EXE_host-sim");

/// planar2 (joints `shoulder`, `elbow`), FF7, 0.3 s, certificate off.
const BASE: &str = r#"
arm = "planar2"
duration_s = 0.3
[controller]
kind = "ff7"
scalar = "f32"
sample_rate_hz = 10000
position_gain_nm_per_rad = [1.0, 0.5]
velocity_feedback = [{ type = "static", gain_nm_s_per_rad = 0.012 }, { type = "static", gain_nm_s_per_rad = 0.006 }]
[trajectory]
type = "point-to-point"
waypoints_rad = [[0.0, 0.0], [0.03, -0.03]]
move_s = 0.2
[integrator]
method = "rk4"
substeps = 4
[certificate]
enabled = false
"#;

/// The velocity feedback gains `H_i(1)` of BASE.
const KV: [f64; 2] = [0.012, 0.006];
/// Tick of `start_s = 0.1`.
const T0: usize = 1000;

struct Run {
    rows: Vec<TraceRow<2>>,
    summary: Summary,
    /// What the controller was handed, every tick.
    seen: Vec<Measurement<f32, 2>>,
}

impl Run {
    fn injected(&self) -> &InjectionSummary {
        self.summary.injected_faults.as_ref().expect("a run with [faults]")
    }
    /// `(tick, code, joint)` of the first fault.
    fn fault(&self) -> Option<(usize, u8, u8)> {
        let (t, code, joint) = self.summary.first_fault?;
        Some(((t * 1e4).round() as usize, code, joint))
    }
    fn max_error(&self) -> f64 {
        self.summary.max_link_error_rad.iter().copied().fold(0.0, f64::max)
    }
}

fn scenario(text: &str) -> Scenario {
    toml::from_str(text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// BASE with `edit` applied and `extra` sections appended, run in process (f32).
fn run_text(text: &str) -> Run {
    let s = scenario(text);
    let arm = s.load_arm(Path::new(ARMS)).unwrap();
    let experiment = s.build::<2>(&arm).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let mut controller: Controller<f32, 2> = experiment.config.validate().unwrap();
    let mut seen = Vec::new();
    let (rows, summary) = experiment.closed_loop_observed(&mut controller, |_| {}, |m, _, _| seen.push(*m)).unwrap();
    Run { rows, summary, seen }
}

fn run(extra: &str) -> Run {
    run_text(&format!("{BASE}{extra}"))
}

/// Damping only on `joint` at row `k`: `u = −K_v θ̇_m` (no noise: the measured velocity is the
/// state's, rounded to f32).
fn damping(row: &TraceRow<2>, joint: usize) -> bool {
    let want = -KV[joint] * row.motor_velocity_rad_per_s[joint];
    (row.torque_nm[joint] - want).abs() <= 1e-6 * want.abs().max(1e-9)
}

const JUMP_LIMIT: &str = "[supervision]\nmax_motor_step_rad = [0.05, 0.05]\n";

#[test]
fn the_healthy_run_flags_nothing_under_every_motor_monitor() {
    let r = run(&format!("{JUMP_LIMIT}max_motor_speed_rad_per_s = [300.0, 300.0]\nmax_measurement_age_ticks = 0\n"));
    assert_eq!(r.summary.first_fault, None);
    let step = r.seen.windows(2).map(|w| (w[1].motor_angle_rad[0] - w[0].motor_angle_rad[0]).abs()).fold(0.0, f32::max);
    assert!(step < 0.004, "healthy motor step {step} rad");
}

#[test]
fn an_encoder_jump_beyond_the_step_limit_is_code_11_on_its_joint_at_the_injection_tick_with_zero_torque_there() {
    let faults = "[faults]\nseed = 7\n[[faults.sensor]]\nkind = \"encoder_jump\"\njoint = \"shoulder\"\n\
                  signal = \"motor_angle\"\nstart_s = 0.1\nsize = 0.2\n";
    let r = run(&format!("{JUMP_LIMIT}{faults}"));
    assert_eq!(r.fault(), Some((T0, 11, 0)));
    assert_eq!(r.injected().ticks_until_flagged(), Some(0));
    let e = &r.injected().events;
    assert_eq!(e.len(), 1);
    assert_eq!((e[0].tick, e[0].joint, e[0].size), (T0, 0, 0.2));
    assert_eq!(
        e[0].kind,
        InjectedKind::Sensor { kind: SensorFaultKind::EncoderJump, signal: Some(plant::faults::Signal::MotorAngle) }
    );
    // Latched to the end: zero torque on the jumping joint, damping on the other.
    for row in &r.rows[T0..] {
        assert_eq!((row.fault_code, row.torque_nm[0]), (11, 0.0));
        assert!(damping(row, 1), "{row:?}");
    }
    assert!(r.rows[..T0].iter().all(|row| row.fault_code == 0));
    // The same jump as a one-tick glitch jumps back at once: still latched.
    let glitch = run(&format!("{JUMP_LIMIT}{faults}duration_s = 0\n"));
    assert_eq!(glitch.fault(), Some((T0, 11, 0)));
    assert!(glitch.rows.last().unwrap().fault_code == 11);
    // Below the limit: nothing flagged.
    let small = run(&format!("{JUMP_LIMIT}{}", faults.replace("size = 0.2", "size = 0.04")));
    assert_eq!(small.summary.first_fault, None);
}

#[test]
fn a_nan_burst_is_code_1_within_one_tick_with_zero_torque_on_a_joint_whose_velocity_is_bad() {
    let r = run("[faults]\n[[faults.sensor]]\nkind = \"nan_burst\"\njoint = \"elbow\"\nsignal = \"motor_velocity\"\n\
                 start_s = 0.1\nduration_s = 0.001\n");
    assert_eq!(r.fault(), Some((T0, 1, 1)));
    // Zero torque on the elbow while its velocity is NaN (10 ticks), damping once it is back;
    // latched throughout.
    for (k, row) in r.rows.iter().enumerate().skip(T0) {
        assert_eq!(row.fault_code, 1);
        assert!(damping(row, 0), "{row:?}");
        assert!(if k < T0 + 10 { row.torque_nm[1] == 0.0 } else { damping(row, 1) }, "{k}: {row:?}");
    }
    // A NaN angle (velocity finite): damping on every joint.
    let angle = run("[faults]\n[[faults.sensor]]\nkind = \"nan_burst\"\njoint = \"elbow\"\nsignal = \"motor_angle\"\n\
                     start_s = 0.1\nduration_s = 0\n");
    assert_eq!(angle.fault(), Some((T0, 1, 1)));
    assert!(angle.rows[T0..].iter().all(|row| damping(row, 0) && damping(row, 1)));
}

#[test]
fn dropped_frames_age_the_measurement_and_the_watchdog_flags_41_after_the_age_limit() {
    let drop = "[[faults.sensor]]\nkind = \"drop\"\nstart_s = 0.1\nduration_s = 0.01\n";
    let r = run(&format!("[supervision]\nmax_measurement_age_ticks = 3\n[faults]\n{drop}"));
    // Ages 1, 2, 3 pass; the fourth dropped tick is 4 > 3.
    assert_eq!(r.fault(), Some((T0 + 3, 41, 0)));
    assert_eq!(r.injected().ticks_until_flagged(), Some(3));
    // Stale: zero torque on every joint, latched after the frames return.
    assert!(r.rows[T0 + 3..].iter().all(|row| row.fault_code == 41 && row.torque_nm == [0.0; 2]));
    // The controller got the last delivered frame over and over.
    assert!(r.seen[T0..T0 + 3].iter().all(|m| *m == r.seen[T0 - 1]));
    // Without the watchdog the same drops go unflagged (the release step is under no limit).
    let free = run(&format!("[faults]\n{drop}"));
    assert_eq!(free.summary.first_fault, None);
    assert!(free.seen[T0..T0 + 100].iter().all(|m| *m == free.seen[T0 - 1]));
}

#[test]
fn extra_delay_beyond_the_age_limit_is_41_at_once_and_within_it_unflagged() {
    let delay = |ticks: u32| {
        format!(
            "[supervision]\nmax_measurement_age_ticks = 3\n[faults]\n[[faults.sensor]]\nkind = \"delay\"\n\
             start_s = 0.1\nduration_s = 0.01\nsize = {ticks}\n"
        )
    };
    let late = run(&delay(5));
    assert_eq!(late.fault(), Some((T0, 41, 0)));
    let within = run(&delay(3));
    assert_eq!(within.summary.first_fault, None);
    // The delayed frames are the ones sampled 3 ticks earlier (the runs agree until the delay).
    let healthy = run("");
    assert_eq!(within.seen[..T0], healthy.seen[..T0]);
    assert_eq!(within.seen[T0..T0 + 3], healthy.seen[T0 - 3..T0]);
}

#[test]
fn a_stuck_motor_encoder_is_caught_only_when_it_releases_as_a_jump() {
    let r = run(&format!(
        "{JUMP_LIMIT}[faults]\n[[faults.sensor]]\nkind = \"stuck\"\njoint = \"shoulder\"\nsignal = \"motor_angle\"\n\
         start_s = 0.05\nduration_s = 0.02\n"
    ));
    let (start, release) = (500, 700);
    // Stuck for 200 ticks, unflagged: each tick's step is zero.
    assert!(r.seen[start..release].iter().all(|m| m.motor_angle_rad[0] == r.seen[start].motor_angle_rad[0]));
    assert!(r.rows[..release].iter().all(|row| row.fault_code == 0));
    // The release is a jump of everything the motor moved meanwhile: code 11 at the release tick.
    assert_eq!(r.fault(), Some((release, 11, 0)));
    assert_eq!(r.injected().ticks_until_flagged(), Some(200));
}

#[test]
fn a_noise_burst_beyond_the_step_limit_is_flagged_within_two_ticks_and_is_the_same_for_the_same_seed() {
    let text = |seed: u64| {
        format!(
            "{JUMP_LIMIT}[faults]\nseed = {seed}\n[[faults.sensor]]\nkind = \"noise_burst\"\njoint = \"shoulder\"\n\
             signal = \"motor_angle\"\nstart_s = 0.1\nduration_s = 0.005\nsize = 1.0\n"
        )
    };
    let (a, b, c) = (run(&text(7)), run(&text(7)), run(&text(8)));
    let (tick, code, joint) = a.fault().unwrap();
    assert!((T0..=T0 + 1).contains(&tick) && (code, joint) == (11, 0), "{:?}", a.fault());
    assert_eq!(a.rows, b.rows);
    assert_ne!(a.seen[T0], c.seen[T0]);
}

#[test]
fn repeated_frames_look_fresh_and_pass_the_watchdog_unflagged() {
    // A frame re-sent without a sequence counter has age 0: no monitor of fw-core sees it.
    let r = run("[supervision]\nmax_measurement_age_ticks = 0\n[faults]\n[[faults.sensor]]\nkind = \"repeat\"\n\
                 start_s = 0.1\nduration_s = 0.002\n");
    assert_eq!(r.summary.first_fault, None);
    assert!(r.seen[T0..T0 + 20].iter().all(|m| *m == r.seen[T0 - 1]));
    assert_ne!(r.seen[T0 + 20], r.seen[T0 - 1]);
}

#[test]
fn coarse_quantization_is_not_a_fault_but_the_controller_sees_only_multiples_of_the_quantum() {
    let q = 0.01;
    let r = run(&format!(
        "[faults]\n[[faults.sensor]]\nkind = \"quantize\"\nsignal = \"motor_angle\"\nstart_s = 0.0\nsize = {q}\n"
    ));
    assert_eq!(r.summary.first_fault, None);
    for m in &r.seen {
        for v in m.motor_angle_rad {
            let x = f64::from(v) / q;
            assert!((x - x.round()).abs() < 1e-4, "{v}");
        }
    }
    assert_ne!(r.rows, run("").rows);
}

#[test]
fn an_actuator_limit_clamps_the_plants_torque_without_a_fault_and_is_counted() {
    let healthy = run("");
    let peak = healthy.summary.max_torque_nm.clone();
    let limit = [0.8 * peak[0], 0.8 * peak[1]];
    let r = run(&format!("[faults]\n[faults.plant]\ntorque_limit_nm = [{}, {}]\n", limit[0], limit[1]));
    assert_eq!(r.summary.first_fault, None);
    for row in &r.rows {
        assert!(row.torque_nm[0].abs() <= limit[0] && row.torque_nm[1].abs() <= limit[1]);
    }
    let clamped = &r.injected().clamped_ticks;
    assert!(clamped[0] > 0 && clamped[1] > 0, "{clamped:?}");
    // Clamped ticks count as saturated (outside the law).
    assert_eq!(r.rows.iter().filter(|row| row.saturated & 1 != 0).count(), clamped[0]);
    assert!(r.max_error() > healthy.max_error());
}

#[test]
fn parameter_error_changes_the_plant_only_and_the_error_grows_with_it() {
    let healthy = run("");
    let with = |e: f64| {
        run(&format!(
            "[faults]\n[faults.plant]\nlink_mass_error = {e}\nlink_inertia_error = {e}\nstiffness_error = {}\n\
             viscous_friction_error = {e}\n",
            -e
        ))
    };
    let (small, large) = (with(0.1), with(0.3));
    assert_eq!((small.summary.first_fault, large.summary.first_fault), (None, None));
    let (e0, e1, e2) = (healthy.max_error(), small.max_error(), large.max_error());
    assert!(e0 < e1 && e1 < e2, "nominal {e0}, 10 % {e1}, 30 % {e2}");
    // Each entry is an event at tick 0 on each joint.
    assert_eq!(large.injected().events.len(), 8);
    assert!(large.injected().events.iter().all(|e| e.tick == 0 && matches!(e.kind, InjectedKind::Plant(_))));
    // The plant starts in its own equilibrium (heavier links, softer springs: more deflection),
    // the controller's model is the nominal one.
    let s = scenario(&format!("{BASE}[faults]\n[faults.plant]\nlink_mass_error = 0.3\n"));
    let arm = s.load_arm(Path::new(ARMS)).unwrap();
    let x = s.build::<2>(&arm).unwrap();
    let nominal = scenario(BASE).build::<2>(&arm).unwrap();
    assert_eq!(x.config, nominal.config);
    assert_eq!(x.plant, nominal.plant);
    assert_ne!(x.faults.unwrap().plant, nominal.plant);
}

#[test]
fn unmodelled_coulomb_friction_changes_the_plant_and_raises_no_fault() {
    let healthy = run("");
    let r = run("[faults]\n[faults.plant]\ncoulomb_friction_nm = [0.5, 0.2]\n");
    assert_eq!(r.summary.first_fault, None);
    // On this slow move the friction holds the links nearer their target at rest (final error
    // 3.8e-4, 2.8e-4 rad against 5.7e-4, 4.5e-4 nominal): it changes the run, it is not flagged.
    let (h, f) = (&healthy.summary.final_link_error_rad, &r.summary.final_link_error_rad);
    assert!(f[0] != h[0] && f[1] != h[1], "healthy {h:?}, friction {f:?}");
    assert_eq!(r.injected().events.len(), 2);
}

#[test]
fn ff8_link_encoder_jump_is_code_12_and_a_link_monitor_is_refused_for_ff7() {
    let ff8 = BASE.replace("kind = \"ff7\"", "kind = \"ff8\"");
    let r = run_text(&format!(
        "{ff8}[supervision]\nmax_link_step_rad = [0.01, 0.01]\nmax_link_side_deflection_rad = [0.02, 0.02]\n\
         [faults]\n[[faults.sensor]]\nkind = \"encoder_jump\"\njoint = \"elbow\"\nsignal = \"link_angle\"\n\
         start_s = 0.1\nsize = 0.015\n"
    ));
    assert_eq!(r.fault(), Some((T0, 12, 1)));
    assert!(r.rows[T0..].iter().all(|row| row.fault_code == 12 && damping(row, 0) && damping(row, 1)));
    // The same link-side fault with FF7 goes unnoticed: FF7 never reads the link sensors.
    let ff7 = run("[faults]\n[[faults.sensor]]\nkind = \"nan_burst\"\nsignal = \"link_angle\"\nstart_s = 0.1\n");
    assert_eq!(ff7.summary.first_fault, None);
}

/// The error `validate` gives for BASE + `extra`, written to a file (so it is named).
fn file_error(name: &str, text: &str) -> (PathBuf, ScenarioError) {
    let dir = std::env::temp_dir().join(format!("host-sim-faults-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    let e = match Scenario::from_file(&path) {
        Err(e) => e,
        Ok(s) => {
            let arm = s.load_arm(Path::new(ARMS)).unwrap();
            s.validate(&arm).map_err(|e| e.in_file(&path)).err().unwrap_or_else(|| panic!("accepted:\n{text}"))
        }
    };
    (path, e)
}

#[test]
fn bad_sections_are_typed_errors_naming_the_file_the_field_and_its_line() {
    let sensor = |body: &str| format!("{BASE}[faults]\nseed = 7\n[[faults.sensor]]\n{body}");
    let jump = "kind = \"encoder_jump\"\nstart_s = 0.1\nsize = 0.1\n";
    let cases: Vec<(&str, String, &str)> = vec![
        ("unknown-key", sensor(&format!("{jump}sizee = 1\n")), "unknown field `sizee`"),
        ("unknown-kind", sensor("kind = \"glitch\"\nstart_s = 0.1\n"), "unknown variant `glitch`"),
        (
            "mass",
            format!("{BASE}[faults]\n[faults.plant]\nlink_mass_error = 0.31\n"),
            "faults.plant.link_mass_error = 0.31",
        ),
        (
            "stiffness-list",
            format!("{BASE}[faults]\n[faults.plant]\nstiffness_error = [0.1, -0.4]\n"),
            "faults.plant.stiffness_error[1] = -0.4",
        ),
        ("joint", sensor(&format!("{jump}joint = \"joint1\"\n")), "faults.sensor[0].joint = \"joint1\""),
        ("start", sensor("kind = \"drop\"\nstart_s = 0.3\n"), "faults.sensor[0].start_s = 0.3"),
        ("size-drop", sensor("kind = \"drop\"\nstart_s = 0.1\nsize = 1\n"), "faults.sensor[0].size = 1"),
        ("size-missing", sensor("kind = \"noise_burst\"\nstart_s = 0.1\n"), "faults.sensor[0].size = absent"),
        ("delay", sensor("kind = \"delay\"\nstart_s = 0.1\nsize = 2.5\n"), "faults.sensor[0].size = 2.5"),
        (
            "link-monitor",
            format!("{BASE}[supervision]\nmax_link_step_rad = [0.01, 0.01]\n"),
            "supervision.max_link_step_rad",
        ),
        ("per-joint", format!("{BASE}[supervision]\nmax_motor_step_rad = [0.05]\n"), "supervision.max_motor_step_rad"),
        (
            "negative",
            format!("{BASE}[supervision]\nmax_motor_speed_rad_per_s = [300, -1]\n"),
            "max_motor_speed_rad_per_s[1] = -1",
        ),
        (
            "cascaded",
            format!("{}[supervision]\nmax_motor_step_rad = [0.05, 0.05]\n", BASE.replace("\"ff7\"", "\"cascaded\"")),
            "does not run it",
        ),
        (
            "no-link-sensors",
            format!(
                "{BASE}[sensors]\nlink_sensors = false\n[faults]\n[[faults.sensor]]\n{jump}signal = \"link_angle\"\n"
            ),
            "sensors.link_sensors = false",
        ),
    ];
    for (name, text, want) in &cases {
        let (path, e) = file_error(name, text);
        let message = e.to_string();
        assert!(
            message.contains(path.to_str().unwrap()) && message.contains(want),
            "{name}: want '{want}' in: {message}"
        );
        std::fs::remove_dir_all(path.parent().unwrap()).ok();
    }
    // fw-core's own error for a link monitor on FF7, with the field it names.
    let (_, e) = file_error("link-monitor-type", &cases[9].1);
    assert!(
        matches!(
            &e,
            ScenarioError::File {
                source: FieldError::LinkMonitor { error: fw_core::ConfigError::LinkSensorsNotRead { .. }, .. },
                ..
            }
        ),
        "{e:?}"
    );
    // Lines: a `[faults.plant]` key, and the key of the second `[[faults.sensor]]` entry.
    let text = sensor(&format!("{jump}[[faults.sensor]]\nkind = \"drop\"\nstart_s = 9.0\n"));
    let (path, e) = file_error("line", &text);
    let line = text.lines().position(|l| l == "start_s = 9.0").unwrap() + 1;
    assert!(e.to_string().starts_with(&format!("{}:{line}: faults.sensor[1].start_s", path.display())), "{e}");
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
    let mass = &cases[2].1;
    let line = mass.lines().position(|l| l.starts_with("link_mass_error")).unwrap() + 1;
    assert_eq!(host_sim::scenario::field_line(mass, "faults.plant.link_mass_error"), Some(line));
}

#[test]
fn a_run_with_faults_reports_events_and_the_named_fault_and_is_never_certified() {
    let text = format!(
        "{}{JUMP_LIMIT}[faults]\nseed = 3\n[[faults.sensor]]\nkind = \"encoder_jump\"\njoint = \"elbow\"\n\
         signal = \"motor_angle\"\nstart_s = 0.1\nsize = -0.1\n",
        BASE.replace("enabled = false", "enabled = true")
    );
    let s = scenario(&text);
    let arm = s.load_arm(Path::new(ARMS)).unwrap();
    let out = s.run(&arm, |_| {}).unwrap();
    assert!(out.certificate.is_none());
    assert!(out.certificate_note.as_deref().unwrap().starts_with("not certified: faults injected (encoder_jump)"));
    let json = summary_json(&out);
    let f = &json["faults"];
    assert_eq!(f["seed"], 3);
    assert_eq!(f["events"][0]["kind"], "encoder_jump");
    assert_eq!((f["events"][0]["joint"].as_str(), f["events"][0]["tick"].as_u64()), (Some("elbow"), Some(1000)));
    let c = &f["controller_fault"];
    assert_eq!((c["code"].as_u64(), c["name"].as_str()), (Some(11), Some("MotorEncoderJump")));
    assert_eq!((c["joint"].as_str(), c["tick"].as_u64()), (Some("elbow"), Some(1000)));
    assert_eq!(f["ticks_until_flagged"], 0);
    // Parameter error alone: not certified either.
    let plant = scenario(&format!(
        "{}[faults]\n[faults.plant]\nstiffness_error = 0.05\n",
        BASE.replace("enabled = false", "enabled = true")
    ));
    let out = plant.run(&arm, |_| {}).unwrap();
    assert!(out.certificate_note.unwrap().contains("faults injected (stiffness_error)"));
}

#[test]
fn a_scenario_without_faults_runs_bit_for_bit_as_before() {
    // An empty `[faults]` goes through the injector and changes nothing.
    let (plain, empty) = (run(""), run("[faults]\nseed = 7\n"));
    assert_eq!(plain.rows, empty.rows);
    assert_eq!(plain.seen, empty.seen);
    assert!(plain.summary.injected_faults.is_none() && empty.injected().events.is_empty());
    // The CLI's trace of the shipped planar2 scenario (0.3 s, certificate off) is the one the code
    // before fault injection wrote (FNV-1a of trace.csv, recorded with main at 4d6deee).
    let dir = std::env::temp_dir().join(format!("host-sim-faults-bits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("planar2.toml");
    let shipped =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/planar2.toml")).unwrap();
    std::fs::write(&file, format!("{shipped}\n[certificate]\nenabled = false\n")).unwrap();
    let status = std::process::Command::new(BIN)
        .args(["run", file.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap(), "--duration", "0.3"])
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let csv = std::fs::read(dir.join("out/trace.csv")).unwrap();
    let hash =
        csv.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3));
    assert_eq!(hash, RECORDED_TRACE_FNV, "trace.csv changed: {hash:#018x}");
    std::fs::remove_dir_all(&dir).ok();
}

const RECORDED_TRACE_FNV: u64 = 0xc329_2cd5_68ff_696d;
