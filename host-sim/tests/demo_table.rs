//! The demo leads with its answer (issue 15 item 4): `demo --no-sweep` prints one table first —
//! per arm and controller the max link error, the certified bound or why there is none, the
//! bound's basis — within its first 30 lines, byte for byte as recorded in
//! `data/demo_first_screen.txt` (the output directory written as `OUT`; nothing timed in it),
//! and writes the details to its output directory. The error table in `tables.txt` is the one
//! recorded from main at 08ed523 (`data/demo_error_table.txt`): the SDP search by default
//! changes no run.

use std::path::PathBuf;
use std::process::Command;

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("host-sim-demo-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn demo(args: &[&str], dir: &PathBuf) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_host-sim"))
        .args(["demo", "--out"])
        .arg(dir)
        .args(args)
        .output()
        .expect("the host-sim binary runs");
    assert!(out.status.success(), "demo failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).replace(&dir.display().to_string(), "OUT")
}

#[test]
fn demo_prints_its_answer_first_and_writes_the_details() {
    let dir = out_dir("answer");
    let got = demo(&["--no-sweep"], &dir);
    let lines: Vec<&str> = got.lines().collect();
    let header = lines.iter().position(|l| l.starts_with("arm ") && l.contains("bound")).expect("a table header");
    let rows: Vec<usize> = (0..lines.len())
        .filter(|&i| ["spong1 ", "planar2 ", "puma6 "].iter().any(|a| lines[i].starts_with(a)))
        .collect();
    assert_eq!(rows.len(), 13, "{got}");
    assert!(header < rows[0] && rows.iter().all(|&i| i < 30), "the first table is not within 30 lines:\n{got}");
    // The SDP certificate is in the default demo where it applies, and says why where not.
    let row = |arm: &str, ctrl: &str| {
        lines[rows.iter().copied().find(|&i| lines[i].starts_with(&format!("{arm:<9} {ctrl:<8} "))).unwrap()]
    };
    assert!(row("planar2", "FF7").contains("SDP, all t"), "{got}");
    assert!(row("planar2", "FF8").contains("a posteriori (own ticks"), "{got}");
    assert!(
        row("puma6", "FF7").contains("not certified: spatial arm: the SDP certificate covers planar chains only"),
        "{got}"
    );
    let want = include_str!("data/demo_first_screen.txt");
    if got != want {
        let line = got.lines().zip(want.lines()).position(|(a, b)| a != b);
        panic!(
            "demo output differs from tests/data/demo_first_screen.txt (first differing line {line:?}):\n--- got\n{got}\n--- want\n{want}"
        );
    }
    let tables = std::fs::read_to_string(dir.join("tables.txt")).unwrap();
    assert!(tables.contains(include_str!("data/demo_error_table.txt")), "{tables}");
    assert!(tables.contains("SDP matrix V"), "{tables}");
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("## The answer") && report.contains("[tables.txt](tables.txt)"), "{report}");
    assert!(report.contains("planar2-ff7/certificate.svg") && dir.join("planar2-ff7/certificate.svg").exists());
    assert!(dir.join("complete.json").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn without_the_sdp_the_rows_say_so() {
    let dir = out_dir("no-sdp");
    let got = demo(&["--no-sweep", "--no-sdp", "--only", "spong1"], &dir);
    let ff7 = got.lines().find(|l| l.starts_with("spong1    FF7 ")).expect("an FF7 row");
    assert!(ff7.contains("not certified: SDP certificate not searched (--no-sdp); paper: "), "{got}");
    // FF8 is certified by the paper's route only: an ultimate bound, an estimate, a posteriori.
    let ff8 = got.lines().find(|l| l.starts_with("spong1    FF8 ")).expect("an FF8 row");
    assert!(ff8.contains("paper, ultimate") && ff8.contains("a posteriori (own ticks; grid, δ range)"), "{got}");
    std::fs::remove_dir_all(&dir).ok();
}
