//! Figures fit for a report (issue 15 item 5): `host-sim run` writes every figure as SVG and PNG,
//! with no font found on the machine (fontconfig pointed at nothing, no font directories), and
//! an SDP-certified run gets its `V(t)`-against-bound figure.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A short spong1 scenario (0.2 s) with the paper's and the SDP certificate.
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
sdp = true
"#;

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("host-sim-plots-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Width and height from the IHDR chunk, after checking the signature; then a full decode.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    assert_eq!(&bytes[12..16], b"IHDR", "{}", path.display());
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    let size = (be(&bytes[16..20]), be(&bytes[20..24]));
    let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes)).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), size, "{}", path.display());
    size
}

#[test]
fn a_run_writes_every_figure_as_svg_and_png_without_system_fonts() {
    let dir = scratch();
    let scenario = dir.join("short.toml");
    std::fs::write(&scenario, SCENARIO).unwrap();
    let out = dir.join("out");
    let empty = dir.join("no-fonts");
    std::fs::create_dir_all(&empty).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_host-sim"))
        .args(["run"])
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        // No font configuration and no font directory to find one in.
        .env("FONTCONFIG_FILE", "/dev/null")
        .env("FONTCONFIG_PATH", &empty)
        .env("XDG_DATA_HOME", &empty)
        .env("XDG_DATA_DIRS", &empty)
        .env("HOME", &empty)
        .output()
        .expect("the host-sim binary runs");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    for stem in ["link_angles", "link_errors", "torques", "certificate", "certificate_sdp"] {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("font-family=\"DejaVu Sans, sans-serif\""), "{stem}.svg");
        assert_eq!(png_size(&out.join(format!("{stem}.png"))), (960, 480), "{stem}.png");
    }
    // The SDP figure: V(t) and its bound, on a log axis, with its unit.
    let svg = std::fs::read_to_string(out.join("certificate_sdp.svg")).unwrap();
    for want in ["V(t)", "bound e^(−σt)(V(0) − V_∞) + V_∞", "[J]"] {
        assert!(svg.contains(want), "{want} not in certificate_sdp.svg");
    }
    let decade = |l: &str| l.trim().starts_with("1e") && l.trim().parse::<f64>().is_ok();
    assert!(svg.lines().filter(|l| decade(l)).count() >= 2, "no decade ticks in certificate_sdp.svg");
    let marker = std::fs::read_to_string(out.join("complete.json")).unwrap();
    assert!(marker.contains("certificate_sdp.png") && marker.contains("torques.png"), "{marker}");
    std::fs::remove_dir_all(&dir).ok();
}

/// No font library is linked: the text can only come from the bundled font.
#[test]
fn the_binary_links_no_font_library() {
    let Ok(ldd) = Command::new("ldd").arg(env!("CARGO_BIN_EXE_host-sim")).output() else { return };
    let libs = String::from_utf8_lossy(&ldd.stdout);
    assert!(ldd.status.success() && libs.contains("libc"), "{libs}");
    for lib in ["fontconfig", "freetype"] {
        assert!(!libs.contains(lib), "host-sim links {lib}:\n{libs}");
    }
}
