//! The demo's printed tables are a contract: the layout refactor (and any change that claims to
//! keep behaviour) must print them byte for byte as recorded from main at 08ed523
//! (`cargo run --profile test -p host-sim -- demo --no-sweep`, stdout); re-recorded on branch
//! cert-sound for the certificate table's labels only (the `basis` column, the paper verdict
//! "estimate", the assumptions paragraph with the run's rate): every number is unchanged.

use std::process::Command;

#[test]
fn demo_tables_are_byte_identical_to_the_recorded_ones() {
    let out = Command::new(env!("CARGO_BIN_EXE_host-sim"))
        .args(["demo", "--no-sweep"])
        .output()
        .expect("the host-sim binary runs");
    assert!(out.status.success(), "demo failed: {}", String::from_utf8_lossy(&out.stderr));
    let want = include_str!("data/demo_no_sweep.txt");
    let got = String::from_utf8_lossy(&out.stdout);
    if got != want {
        let line = got.lines().zip(want.lines()).position(|(a, b)| a != b);
        panic!(
            "demo output differs from tests/data/demo_no_sweep.txt (first differing line {line:?}):\n--- got\n{got}\n--- want\n{want}"
        );
    }
}
