//! The C header is current, and a C program linking the static library runs a closed loop with
//! numbers from the Rust side.

use std::path::PathBuf;
use std::process::Command;

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn generate_header() -> String {
    let config = cbindgen::Config::from_file(crate_dir().join("cbindgen.toml")).unwrap();
    let mut out = Vec::new();
    cbindgen::Builder::new().with_crate(crate_dir()).with_config(config).generate().unwrap().write(&mut out);
    String::from_utf8(out).unwrap()
}

#[test]
fn checked_in_header_is_current() {
    let path = crate_dir().join("include/fw_core.h");
    let generated = generate_header();
    if std::env::var_os("FWC_UPDATE_HEADER").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let found = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(found == generated, "{} is out of date: rerun this test with FWC_UPDATE_HEADER=1", path.display());
}

fn static_lib() -> PathBuf {
    // Cargo builds the library's staticlib next to this test executable (target/<profile>/deps)
    // as libfw_core_c-<hash>.a; take the newest.
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    std::fs::read_dir(deps)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("libfw_core_c") && n.ends_with(".a"))
        })
        .max_by_key(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok())
        .unwrap_or_else(|| deps.join("libfw_core_c.a"))
}

/// The spong1 model as exported for the firmware, as C initializers.
fn spong1_header() -> String {
    let m = board_common::arms::spong1::ARM_MODEL;
    let j = m.gravity.joints[0];
    let fw_core::SpringSpec::Linear { stiffness_link_side_nm_per_rad: k } = m.springs[0] else {
        panic!("spong1 has a linear spring")
    };
    let v = |a: &[f64]| a.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
    format!(
        "#define SPONG1_GEAR_RATIO {:?}\n#define SPONG1_STIFFNESS_LINK {k:?}\n#define SPONG1_GRAVITY {{ {} }}\n\
         #define SPONG1_ORIGIN_XYZ {{ {} }}\n#define SPONG1_ORIGIN_RPY {{ {} }}\n#define SPONG1_AXIS {{ {} }}\n\
         #define SPONG1_LINK_MASS {:?}\n#define SPONG1_LINK_COM {{ {} }}\n#define SPONG1_ROTOR_MASS {:?}\n",
        m.gear_ratio[0],
        v(&m.gravity.gravity_m_per_s2),
        v(&j.origin_xyz_m),
        v(&j.origin_rpy_rad),
        v(&j.axis),
        j.link_mass_kg,
        v(&j.link_com_m),
        j.rotor_mass_kg
    )
}

#[test]
fn c_program_runs_a_closed_loop_through_the_static_library() {
    if Command::new("gcc").arg("--version").output().is_err() {
        panic!("gcc is needed for the C ABI test");
    }
    let lib = static_lib();
    assert!(lib.exists(), "{} not built", lib.display());
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fw-core-c");
    std::fs::create_dir_all(&tmp).unwrap();
    std::fs::write(tmp.join("spong1.h"), spong1_header()).unwrap();
    let exe = tmp.join("closed_loop");
    let status = Command::new("gcc")
        .args(["-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(crate_dir().join("include"))
        .arg("-I")
        .arg(&tmp)
        .arg(crate_dir().join("c/closed_loop.c"))
        .arg(&lib)
        .args(["-lm", "-lpthread", "-ldl", "-o"])
        .arg(&exe)
        .status()
        .unwrap();
    assert!(status.success(), "gcc failed");
    let out = Command::new(&exe).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "C program failed: {text}{}", String::from_utf8_lossy(&out.stderr));
    let value = |key: &str| -> f64 {
        text.lines()
            .find_map(|l| l.strip_prefix(key)?.trim().strip_prefix('=')?.trim().parse().ok())
            .unwrap_or_else(|| panic!("no {key} in {text}"))
    };
    // Bad configurations get their stable codes through the ABI.
    assert_eq!(value("bad_gear_ratio_code"), -11.0);
    assert_eq!(value("bad_gear_ratio_field"), 1.0);
    assert_eq!(value("bad_joints_code"), -2.0);
    // FF7 holds the link where asked: the final error converges to zero (gravity and spring
    // compensated), and the move is tracked to a few mrad.
    assert!(value("final_error_rad").abs() < 1e-4, "{text}");
    assert!(value("max_error_rad") < 0.01, "{text}");
    // The first tick's torque equals fw-core's own f32 step on the same input, to the bit
    // (printed with 9 significant digits, which round-trips an f32).
    let model = board_common::arms::spong1::ARM_MODEL;
    let config = fw_core::Config {
        model,
        feedforward: fw_core::FeedforwardSpec::Ff7,
        position_gain_nm_per_rad: [0.4],
        velocity_feedback: [fw_core::VelocityFeedbackSpec::Static { gain_nm_s_per_rad: 0.006 }],
        sample_period_s: 1e-4,
        limits: fw_core::Limits {
            torque_limit_nm: [0.5],
            link_angle_limit_rad: [3.5],
            link_velocity_limit_rad_per_s: [20.0],
            motor_angle_limit_rad: [400.0],
            motor_velocity_limit_rad_per_s: [2000.0],
        },
        plant_link_damping_nm_s_per_rad: None,
    };
    let mut c: fw_core::Controller<f32, 1> = config.validate().unwrap();
    let n = model.gear_ratio[0];
    let fw_core::SpringSpec::Linear { stiffness_link_side_nm_per_rad: k_link } = model.springs[0] else {
        unreachable!()
    };
    let mgl = model.gravity.joints[0].link_mass_kg * 9.81 * 0.3;
    let m = fw_core::Measurement { motor_angle_rad: [(mgl / (n * (k_link / (n * n)))) as f32], ..Default::default() };
    let rust = c.step(&m, &fw_core::Reference::default()).torque_nm[0];
    assert_eq!(value("first_torque_nm") as f32, rust, "{text}");
}
