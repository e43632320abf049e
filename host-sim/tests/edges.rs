//! Hostile input at the command line's edges (issue 14 item 5, issue 16 item 5): the binary
//! run as a user runs it, each case with what it must print, exit with and leave on disk.

use host_sim::controllers::ControllerKind;
use host_sim::scenario::{FieldError, MAX_TICKS, Scenario, ScenarioError, Variant, run_variant_with};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_host-sim");
const ARMS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/arms");

/// A short spong1 scenario (0.2 s, certificate on).
const SCENARIO: &str = r#"
arm = "spong1"
duration_s = 0.2
[controller]
kind = "ff7"
sample_rate_hz = 10000
position_gain_nm_per_rad = [0.4]
velocity_feedback = [{ type = "static", gain_nm_s_per_rad = 0.006 }]
[trajectory]
type = "point-to-point"
waypoints_rad = [[0.0], [0.3]]
move_s = 0.2
[integrator]
method = "rk4"
substeps = 4
[certificate]
enabled = true
"#;

/// A fresh, empty directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("host-sim-edges-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `text` as `dir/name`.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A copy of the shipped spong1 arm in `dir/arm` with `edit` applied to its drives.toml.
fn arm_copy(dir: &Path, edit: impl Fn(&str) -> String) -> PathBuf {
    let arm = dir.join("arm");
    std::fs::create_dir_all(&arm).unwrap();
    std::fs::copy(Path::new(ARMS).join("spong1/arm.urdf"), arm.join("arm.urdf")).unwrap();
    let drives = std::fs::read_to_string(Path::new(ARMS).join("spong1/drives.toml")).unwrap();
    let edited = edit(&drives);
    assert_ne!(edited, drives, "the edit must change drives.toml");
    std::fs::write(arm.join("drives.toml"), edited).unwrap();
    arm
}

/// The exit code, standard output and standard error of `host-sim args…`; a run longer than
/// `timeout` is killed and fails the test (a hang is a defect).
fn host_sim(args: &[&str], timeout: Duration) -> (i32, String, String) {
    let mut child = Command::new(BIN).args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > timeout {
            child.kill().ok();
            child.wait().ok();
            panic!("host-sim {args:?} still running after {timeout:?}: killed");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let text = |b: &[u8]| String::from_utf8_lossy(b).to_string();
    (out.status.code().unwrap_or(-1), text(&out.stdout), text(&out.stderr))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn build_error(text: &str) -> ScenarioError {
    let scenario: Scenario = toml::from_str(text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let arm = scenario.load_arm(Path::new(ARMS)).unwrap();
    scenario.build::<1>(&arm).err().unwrap_or_else(|| panic!("accepted:\n{text}"))
}

#[test]
fn zero_tick_runs_are_rejected_at_validation_and_never_reach_the_plots() {
    let dir = scratch("zero-ticks");
    // 0.4e-4 s is less than half of the 1e-4 s period: round(0.4) = 0 ticks.
    for duration in ["0.0", "-1.0", "nan", "0.4e-4"] {
        let file = write(&dir, "s.toml", &SCENARIO.replace("duration_s = 0.2", &format!("duration_s = {duration}")));
        let out = dir.join(format!("out-{duration}"));
        let (code, _, err) = host_sim(&["run", s(&file), "--out", s(&out)], Duration::from_secs(60));
        assert_eq!(code, 1, "duration {duration}: {err}");
        assert!(err.contains(s(&file)) && err.contains("duration_s"), "duration {duration}: {err}");
        assert!(!out.join("trace.csv").exists() && !out.join("complete.json").exists(), "{duration}");
    }
    // The library says the same with the field: zero ticks is `Ticks`, the rest `Range`.
    let e = build_error(&SCENARIO.replace("duration_s = 0.2", "duration_s = 0.4e-4"));
    assert!(matches!(e, ScenarioError::Field(FieldError::Ticks { ticks, .. }) if ticks == 0.0), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn out_of_range_fields_are_typed_errors_naming_the_field() {
    let replace = |from: &str, to: &str| SCENARIO.replace(from, to);
    let p2p = |speed: &str| {
        replace("move_s = 0.2", &format!("move_s = 0.2\nspeed_scale = {speed}")).replace("duration_s = 0.2\n", "")
    };
    let cases = [
        (replace("sample_rate_hz = 10000", "sample_rate_hz = 1e9"), "controller.sample_rate_hz"),
        (replace("duration_s = 0.2", "duration_s = 1e12"), "ticks"),
        (replace("duration_s = 0.2", "duration_s = inf"), "duration_s = inf"),
        (p2p("inf"), "trajectory.speed_scale = inf"),
        (p2p("0.0"), "trajectory.speed_scale = 0"),
        (replace("substeps = 4", "substeps = 0"), "integrator.substeps = 0"),
        (replace("substeps = 4", "substeps = 100000"), "integrator.substeps = 100000"),
        (replace("[certificate]", "[sensors]\nangle_noise_rad = -1e-3\n[certificate]"), "sensors.angle_noise_rad"),
        (
            replace("[certificate]", "[sensors]\nvelocity_noise_rad_per_s = nan\n[certificate]"),
            "sensors.velocity_noise_rad_per_s",
        ),
        (replace("[certificate]", "[sensors]\ndelay_samples = 100000\n[certificate]"), "sensors.delay_samples"),
        (
            replace("method = \"rk4\"\nsubsteps = 4", "method = \"dopri54\"\nrtol = -1e-6\natol = 1e-9"),
            "integrator.rtol",
        ),
        (replace("method = \"rk4\"\nsubsteps = 4", "method = \"dopri54\"\nrtol = 1e-6\natol = 0"), "integrator.atol"),
        (replace("[[0.0], [0.3]]", "[[0.0], [nan]]"), "trajectory.waypoints_rad[1][0]"),
        (replace("move_s = 0.2", "move_s = inf"), "trajectory.move_s"),
        (replace("enabled = true", "enabled = true\npoints_per_joint = 0"), "certificate.points_per_joint"),
        (replace("[controller]", "[controller]\nlink_angle_limit_rad = -1"), "controller.link_angle_limit_rad"),
    ];
    for (text, field) in &cases {
        let e = build_error(text);
        assert!(matches!(e, ScenarioError::Field(FieldError::Range { .. } | FieldError::Ticks { .. })), "{e:?}");
        assert!(e.to_string().contains(field), "want '{field}' in: {e}");
    }
    // A long run is bounded by a stated tick count, not by an allocation failure.
    let at_bound = replace("duration_s = 0.2", &format!("duration_s = {}", MAX_TICKS as f64 / 10_000.0 + 1.0));
    assert!(build_error(&at_bound).to_string().contains(&MAX_TICKS.to_string()));
    // The line of the field, where the file writes it.
    assert_eq!(host_sim::scenario::field_line(SCENARIO, "controller.sample_rate_hz"), Some(6));
    assert_eq!(host_sim::scenario::field_line(SCENARIO, "duration_s"), Some(3));
    assert_eq!(host_sim::scenario::field_line(SCENARIO, "integrator.substeps"), Some(15));
    assert_eq!(host_sim::scenario::field_line(SCENARIO, "sensors.delay_samples"), None);
    // Through the command line: the file is named, nothing is allocated, nothing is written.
    let dir = scratch("ranges");
    for (text, field) in [&cases[0], &cases[1], &cases[2], &cases[3]] {
        let file = write(&dir, "s.toml", text);
        let out = dir.join("out");
        let (code, _, err) = host_sim(&["run", s(&file), "--out", s(&out)], Duration::from_secs(30));
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(s(&file)) && err.contains(field), "{field}: {err}");
        let line = if *field == "trajectory.speed_scale = inf" {
            12
        } else if *field == "controller.sample_rate_hz" {
            6
        } else {
            3
        };
        assert!(err.contains(&format!("{}:{line}:", s(&file))), "line {line} of {field}: {err}");
        assert!(!err.contains("capacity overflow") && !err.contains("memory allocation"), "{err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn zero_encoder_counts_in_the_drives_file_are_rejected_with_the_joint() {
    let dir = scratch("encoder");
    arm_copy(&dir, |d| d.replace("motor_encoder_counts_per_rev = 16384", "motor_encoder_counts_per_rev = 0"));
    let file = write(&dir, "s.toml", &SCENARIO.replace("arm = \"spong1\"", "arm = \"arm\""));
    let e = run_variant_with(s(&file), ControllerKind::Ff7, &Variant::default(), |_| {}).unwrap_err().to_string();
    assert!(e.contains("motor_encoder_counts_per_rev") && e.contains("joint1"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_bad_out_is_found_before_the_run_and_named() {
    let dir = scratch("bad-out");
    // 20 s of model time: minutes of work if the check came after the run.
    let file = write(&dir, "s.toml", &SCENARIO.replace("duration_s = 0.2", "duration_s = 20.0"));
    let a_file = write(&dir, "a-file", "not a directory");
    for out in [a_file.clone(), a_file.join("under")] {
        let start = Instant::now();
        let (code, _, err) = host_sim(&["run", s(&file), "--out", s(&out)], Duration::from_secs(60));
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(s(&out)), "the message names {}: {err}", out.display());
        assert!(start.elapsed() < Duration::from_secs(10), "found after {:?}", start.elapsed());
    }
    // Read-only: only meaningful when permissions bind (not as root).
    let ro = dir.join("read-only");
    std::fs::create_dir_all(&ro).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    if std::fs::write(ro.join("probe"), b"x").is_err() {
        let (code, _, err) = host_sim(&["run", s(&file), "--out", s(&ro)], Duration::from_secs(60));
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(s(&ro)) && err.contains("write"), "{err}");
    }
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_reused_out_never_mixes_two_runs() {
    let dir = scratch("reuse");
    let out = dir.join("out");
    let with = write(&dir, "with.toml", SCENARIO);
    let (code, _, err) = host_sim(&["run", s(&with), "--out", s(&out)], Duration::from_secs(120));
    assert_eq!(code, 0, "{err}");
    for f in ["trace.csv", "summary.json", "certificate.json", "certificate.svg", "complete.json"] {
        assert!(out.join(f).exists(), "{f} after the certified run");
    }
    // A file of the user's own is kept.
    write(&out, "notes.txt", "mine");
    let without = write(&dir, "without.toml", &SCENARIO.replace("enabled = true", "enabled = false"));
    let (code, _, err) = host_sim(&["run", s(&without), "--out", s(&out)], Duration::from_secs(120));
    assert_eq!(code, 0, "{err}");
    assert!(!out.join("certificate.json").exists() && !out.join("certificate.svg").exists());
    assert!(out.join("trace.csv").exists() && out.join("complete.json").exists() && out.join("notes.txt").exists());
    let marker: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("complete.json")).unwrap()).unwrap();
    assert_eq!(marker["complete"], true);
    assert!(!marker["files"].as_array().unwrap().iter().any(|f| f.as_str().unwrap().starts_with("certificate")));
    // A failing run into the same directory leaves no marker and none of the old run's files.
    let bad = write(&dir, "bad.toml", &SCENARIO.replace("substeps = 4", "substeps = 0"));
    let (code, _, _) = host_sim(&["run", s(&bad), "--out", s(&out)], Duration::from_secs(60));
    assert_eq!(code, 1);
    // (validation fails before the directory is touched: the old, complete run stays intact)
    assert!(out.join("complete.json").exists() && out.join("trace.csv").exists());
    let diverging = dir.join("stiff");
    std::fs::create_dir_all(&diverging).unwrap();
    arm_copy(&diverging, |d| {
        d.replace("stiffness_link_side_nm_per_rad = 15000", "stiffness_link_side_nm_per_rad = 1e10")
    });
    let stiff = write(&diverging, "stiff.toml", &SCENARIO.replace("arm = \"spong1\"", "arm = \"arm\""));
    let (code, _, err) = host_sim(&["run", s(&stiff), "--out", s(&out)], Duration::from_secs(60));
    assert_eq!(code, 1, "{err}");
    assert!(!out.join("complete.json").exists(), "a failed run leaves no completion marker");
    assert!(!out.join("trace.csv").exists() && !out.join("summary.json").exists(), "no file of the old run is left");
    assert!(out.join("notes.txt").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_stiff_spring_fails_with_the_integration_step_named() {
    let dir = scratch("stiff");
    arm_copy(&dir, |d| d.replace("stiffness_link_side_nm_per_rad = 15000", "stiffness_link_side_nm_per_rad = 1e10"));
    let file = write(&dir, "s.toml", &SCENARIO.replace("arm = \"spong1\"", "arm = \"arm\""));
    let e = run_variant_with(s(&file), ControllerKind::Ff7, &Variant::default(), |_| {}).unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, ScenarioError::Diverged { .. }), "{text}");
    assert!(text.contains(s(&file)) && text.contains("ω·h") && text.contains("raise integrator.substeps"), "{text}");
    // The shipped stiffness is resolved by 4 substeps: the hint would say so.
    let ok = Scenario::from_file(&write(&dir, "ok.toml", SCENARIO)).unwrap();
    let arm = ok.load_arm(Path::new(ARMS)).unwrap();
    let hint = ok.build::<1>(&arm).unwrap().step_hint();
    assert!(hint.contains("≤ 2.83"), "{hint}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_faulted_run_exits_2_and_names_the_fault_and_the_joint() {
    let dir = scratch("fault");
    // The reference leaves the accepted link range: fault 4 (reference out of range) on joint1.
    let text = SCENARIO.replace("[controller]", "[controller]\nlink_angle_limit_rad = 0.2");
    let file = write(&dir, "s.toml", &text.replace("enabled = true", "enabled = false"));
    let out = dir.join("out");
    let (code, _, err) = host_sim(&["run", s(&file), "--out", s(&out)], Duration::from_secs(60));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("reference out of range") && err.contains("joint 'joint1'"), "{err}");
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["first_fault"]["joint_name"], "joint1");
    assert_eq!(summary["first_fault"]["code"], 4);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn controller_configuration_errors_name_the_file_and_the_joint_by_name() {
    let dir = scratch("config");
    let planar2 = std::fs::read_to_string(host_sim::scenario::scenario_path("planar2")).unwrap();
    let gains = planar2.lines().find(|l| l.starts_with("position_gain_nm_per_rad")).unwrap().to_string();
    let first = gains.split('[').nth(1).unwrap().split(',').next().unwrap().trim().to_string();
    let file = write(&dir, "p.toml", &planar2.replace(&gains, &format!("position_gain_nm_per_rad = [{first}, -0.5]")));
    let e = run_variant_with(s(&file), ControllerKind::Ff7, &Variant::default(), |_| {}).unwrap_err().to_string();
    assert!(e.contains(s(&file)) && e.contains("joint 'elbow' (index 1)"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `host-sim sweep` of `scenario` over three controllers at two speeds into `out`.
fn sweep(scenarios: &[&Path], shard: &str, out: &Path) -> (i32, String, String) {
    let mut args = vec!["sweep"];
    for sc in scenarios {
        args.extend(["--scenario", s(sc)]);
    }
    args.extend(["--controllers", "ff7,rigid,cascaded", "--speeds", "0.5,1", "--shard", shard, "--out", s(out)]);
    host_sim(&args, Duration::from_secs(120))
}

#[test]
fn shards_and_their_merge_give_the_one_process_sweep_byte_for_byte() {
    let dir = scratch("shards");
    let file = write(&dir, "short.toml", SCENARIO);
    let one = dir.join("one");
    let (code, _, err) = sweep(&[&file], "1/1", &one);
    assert_eq!(code, 0, "{err}");
    let many = dir.join("many");
    for k in 1..=3 {
        let (code, _, err) = sweep(&[&file], &format!("{k}/3"), &many);
        assert_eq!(code, 0, "{err}");
    }
    let shard = |k: usize| many.join(format!("sweep-{k}-of-3.csv"));
    let merged = dir.join("merged");
    let (code, _, err) = host_sim(
        &["sweep-merge", "--out", s(&merged), s(&shard(1)), s(&shard(2)), s(&shard(3))],
        Duration::from_secs(60),
    );
    assert_eq!(code, 0, "{err}");
    let (a, b) = (std::fs::read(one.join("sweep.csv")).unwrap(), std::fs::read(merged.join("sweep.csv")).unwrap());
    assert_eq!(String::from_utf8_lossy(&a), String::from_utf8_lossy(&b));
    assert_eq!(a.lines_count(), 7, "a header and six points");
    assert!(merged.join("complete.json").exists() && one.join("complete.json").exists());

    // Incomplete sets exit non-zero and write nothing.
    let nothing = |out: &Path| !out.exists() || std::fs::read_dir(out).unwrap().next().is_none();
    let cases: [(&str, Vec<PathBuf>); 3] = [
        ("no shard files", vec![]),
        ("missing", vec![shard(1), shard(3)]),
        ("twice", vec![shard(1), shard(1), shard(2), shard(3)]),
    ];
    for (what, files) in cases {
        let out = dir.join(format!("merge-{}", what.replace(' ', "-")));
        let mut args = vec!["sweep-merge".to_string(), "--out".into(), s(&out).into()];
        args.extend(files.iter().map(|f| s(f).to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, _, err) = host_sim(&args, Duration::from_secs(60));
        assert_ne!(code, 0, "{what}: {err}");
        assert!(nothing(&out), "{what}: wrote into {}", out.display());
    }
    // A shard without its completion marker (still running, or killed) is not merged.
    std::fs::remove_file(many.join("sweep-2-of-3.complete.json")).unwrap();
    let out = dir.join("merge-unmarked");
    let (code, _, err) =
        host_sim(&["sweep-merge", "--out", s(&out), s(&shard(1)), s(&shard(2)), s(&shard(3))], Duration::from_secs(60));
    assert_ne!(code, 0);
    assert!(err.contains("sweep-2-of-3") && err.contains("not complete") && nothing(&out), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_diverging_point_is_a_failed_row_and_the_good_points_are_kept() {
    let dir = scratch("diverging");
    let good = write(&dir, "good.toml", SCENARIO);
    arm_copy(&dir, |d| d.replace("stiffness_link_side_nm_per_rad = 15000", "stiffness_link_side_nm_per_rad = 1e10"));
    let bad = write(&dir, "bad.toml", &SCENARIO.replace("arm = \"spong1\"", "arm = \"arm\""));
    let out = dir.join("out");
    let (code, _, err) = sweep(&[&good, &bad], "1/1", &out);
    assert_eq!(code, 0, "{err}");
    let rows = host_sim::studies::sweep::read_csv(&out.join("sweep-1-of-1.csv")).unwrap();
    assert_eq!(rows.len(), 12);
    let (failed, ran): (Vec<_>, Vec<_>) = rows.iter().partition(|r| r.error.is_some());
    assert_eq!(failed.len(), 6, "{failed:?}");
    assert!(failed.iter().all(|r| r.scenario == s(&bad) && r.max_link_error_rad.is_nan()));
    assert!(failed.iter().all(|r| r.error.as_deref().unwrap().contains("plant state not finite")));
    // FF7 and rigid are the paper's controller: a failed point is not certified.
    assert!(
        failed.iter().filter(|r| r.controller != ControllerKind::Cascaded).all(|r| r.paper_certified == Some(false))
    );
    assert!(ran.iter().all(|r| r.scenario == s(&good) && r.max_link_error_rad.is_finite()));
    assert!(std::fs::read_to_string(out.join("summary.md")).unwrap().contains("Failed points (6)"));
    assert!(err.contains("failed "), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

trait LinesCount {
    fn lines_count(&self) -> usize;
}

impl LinesCount for Vec<u8> {
    fn lines_count(&self) -> usize {
        self.iter().filter(|b| **b == b'\n').count()
    }
}
