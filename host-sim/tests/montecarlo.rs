//! The Monte Carlo at 50 short runs: its invariants (no panic, no envelope violation among
//! certified runs whose hypotheses hold, one CSV row per run, shards merged equal the
//! unsharded run, cases reproducible from their seed and their TOML).

use host_sim::studies::montecarlo::{self, McRow, Options, Summary};
use host_sim::studies::sweep::Shard;
use std::path::PathBuf;

fn options(runs: usize) -> Options {
    Options { runs, seed: 14, min_move_s: 0.1, max_move_s: 0.2, hold_s: 0.05, ..Options::default() }
}

/// The rows whose sensor fault was not flagged in time, or that faulted without one.
fn late(rows: &[McRow]) -> Vec<String> {
    rows.iter()
        .filter(|r| r.flagged_in_time == Some(false) || (r.fault_code.is_some() && r.sensor_faults == 0))
        .map(|r| {
            format!(
                "{} {} {}: {:?} {:?} {:?}",
                r.index, r.arm, r.faults, r.detection_latency_ticks, r.fault_code, r.fault_tick
            )
        })
        .collect()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("host-sim-montecarlo-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn fifty_runs_keep_the_invariants_and_shards_merge_to_the_unsharded_run() {
    let dir = temp_dir("fifty");
    let all = options(50);
    let result = montecarlo::run(&all, Shard::ALL, || {}).unwrap();
    let rows = &result.rows;
    let summary = Summary::of(rows);
    let t = &summary.total;
    let failed: Vec<String> =
        rows.iter().filter(|r| r.failed()).map(|r| format!("{}: {:?}", r.index, r.error)).collect();
    assert_eq!(t.panics, 0, "{failed:?}");
    assert_eq!(t.violations, 0, "{failed:?}");
    assert!(failed.is_empty(), "{failed:?}");
    // Faults: some of each kind drawn; every sensor fault flagged within its allowance (0 ticks
    // for a jump or a NaN, the age limit for dropped frames), no fault without one.
    assert!(t.sensor_fault_runs >= 10 && t.model_error_runs >= 3, "{t:?}");
    assert_eq!(t.flagged_in_time, t.sensor_fault_runs, "{:?}", late(rows));
    assert_eq!(t.faulted_without_sensor_fault, 0, "{:?}", late(rows));
    for kind in ["encoder_jump", "nan_burst", "drop"] {
        assert!(rows.iter().any(|r| r.faults.starts_with(kind)), "no {kind} drawn");
    }
    let jumps_and_nans =
        rows.iter().filter(|r| r.faults.starts_with("encoder_jump") || r.faults.starts_with("nan_burst"));
    assert!(jumps_and_nans.clone().all(|r| r.detection_latency_ticks == Some(0)), "{:?}", late(rows));
    assert!(rows.iter().filter(|r| r.model_error > 0.0).all(|r| r.model_error <= 0.3 && r.sensor_faults == 0));
    // Every arm drawn, round robin.
    assert_eq!(summary.arms.len(), montecarlo::DEFAULT_ARMS.len());
    assert!(summary.arms.iter().all(|l| l.runs >= 8), "{summary:?}");
    // The SDP certificate is searched for spong1 only (planar2 without --sdp-planar2), on the
    // runs without injected faults (the others are not certified).
    let spong1 = summary.arms.iter().find(|l| l.arm == "spong1").unwrap();
    let spong1_clean = rows.iter().filter(|r| r.arm == "spong1" && r.faults == "none").count();
    assert!(spong1_clean > 0 && spong1_clean < spong1.runs, "{spong1:?}");
    assert_eq!(spong1.sdp_searched, spong1_clean);
    assert_eq!(t.sdp_searched, spong1_clean);
    // Figures present and physical: a finite error, a deflection (gravity loads every arm's springs).
    for r in rows {
        assert!(r.max_link_error_rad.is_finite() && r.max_link_error_rad > 0.0, "{r:?}");
        assert!(r.max_deflection_rad > 0.0 && r.max_deflection_rad < 0.1, "{r:?}");
        assert!(r.case_file.is_none());
    }

    // One CSV row per run, in case order, and the file reads back to the same rows.
    let shard_csv = montecarlo::write_shard(&result, Shard::ALL, &dir).unwrap();
    let back = montecarlo::read_csv(&shard_csv).unwrap();
    assert_eq!(back.len(), 50);
    assert!(back.iter().enumerate().all(|(i, r)| r.index == i));
    let text = std::fs::read_to_string(&shard_csv).unwrap();
    assert_eq!(text.lines().count(), 51, "header + one line per run");
    let summary_back = montecarlo::write_merged(std::slice::from_ref(&shard_csv), &dir, "test").unwrap();
    assert_eq!(summary_back.total.runs, 50);
    for f in montecarlo::MERGED_FILES.iter().chain(&["complete.json"]) {
        assert!(dir.join(f).exists(), "{f}");
    }
    assert!(std::fs::read_to_string(dir.join("summary.md")).unwrap().contains("| all | 50 | 0 | 0 |"));

    // Shards 1/2 and 2/2 of the first 12 cases, merged, are the unsharded run's first 12 rows.
    let few = options(12);
    let shard_dir = temp_dir("shards");
    let files: Vec<PathBuf> = (1..=2)
        .map(|k| {
            let shard = Shard { index: k, count: 2 };
            let r = montecarlo::run(&few, shard, || {}).unwrap();
            assert_eq!(r.rows.len(), 6);
            montecarlo::write_shard(&r, shard, &shard_dir).unwrap()
        })
        .collect();
    montecarlo::write_merged(&files, &shard_dir, "test").unwrap();
    let unsharded = shard_dir.join("first-12.csv");
    montecarlo::write_csv(&rows[..12], &unsharded).unwrap();
    assert_eq!(
        std::fs::read(shard_dir.join("montecarlo.csv")).unwrap(),
        std::fs::read(&unsharded).unwrap(),
        "merged shards differ from the unsharded run"
    );
    // An incomplete shard set merges nothing.
    assert!(montecarlo::write_merged(&files[..1], &temp_dir("half"), "test").is_err());
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&shard_dir).ok();
}

#[test]
fn a_case_is_its_seed_and_a_failing_case_keeps_its_toml() {
    let o = options(4);
    let (a, b) = (montecarlo::case(&o, 3).unwrap(), montecarlo::case(&o, 3).unwrap());
    assert_eq!(a, b);
    assert_ne!(montecarlo::case(&o, 2).unwrap().toml, a.toml);
    assert!(a.toml.contains("arm = \"ypr3\""), "{}", a.toml);
    // Broken text: the run fails with the case's file name, as a row, not a panic.
    let broken = montecarlo::Case { toml: a.toml.replace("[integrator]", "[integrator]\nbogus = 1"), ..a.clone() };
    let row: McRow = montecarlo::run_case(&broken);
    assert!(!row.panicked && row.failed(), "{row:?}");
    assert!(row.error.as_deref().unwrap().contains("case-00003.toml"), "{row:?}");
    assert_eq!(row.case_file.as_deref(), Some("cases/case-00003.toml"));
}
