//! `host-sim sweep`: scenarios × controllers × trajectory speed scales (× gravity scales), each
//! run with its certificates (the paper's; the SDP one with `--sdp`), in parallel (rayon),
//! shardable (`--shard K/N`, point `i` belongs to shard `i mod N + 1`) so a batch scheduler's job
//! array can spread a big sweep, then merged (`host-sim sweep-merge`) into one CSV, plots and the
//! certified speed limits.
//!
//! Files: `points` (points, shards, defaults), `run` (running them: [`SweepRow`]), `fit`
//! (settling rate, slopes), `csv` (shard files and their merge), `limits` (certified speed
//! limits), `plots`, `report` (`summary.md`), `outputs` (the output directory), `error`.

mod csv;
mod error;
mod fit;
mod limits;
mod outputs;
mod plots;
mod points;
mod report;
mod run;

pub use self::csv::{merge, read_csv, write_csv};
pub use error::SweepError;
pub use fit::{SETTLING_WINDOW_S, log_log_slope, settling_rate_per_s};
pub use limits::{Method, SpeedLimit, certified_speed_limits, limit_of};
pub use outputs::{
    MERGED_FILES, check_shard_set, check_shard_set_named, prepare_shard, prepare_shard_named, shard_files,
    shard_files_named, write_merged, write_shard, write_shard_with,
};
pub use plots::write_plots;
pub use points::{DEFAULT_CONTROLLERS, DEFAULT_SCENARIOS, DEFAULT_SPEEDS, Shard, ShardError, SweepPoint, points};
pub use report::{summary_markdown, summary_md, tables_markdown};
pub(crate) use run::{Outcome, collect, outcome_of};
pub use run::{SweepResult, SweepRow, run, variant_of};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controllers::ControllerKind;

    #[test]
    fn shard_files_merge_and_duplicates_are_rejected() {
        let dir = std::env::temp_dir().join(format!("host-sim-sweep-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let points = points(
            &["spong1".into(), "planar2".into()],
            &[ControllerKind::Ff8, ControllerKind::Cascaded, ControllerKind::Ff1],
            &[0.5],
            &[1.0],
        );
        let a = Shard { index: 1, count: 2 }.select(points.clone());
        let b = Shard { index: 2, count: 2 }.select(points);
        let (fa, fb) = (dir.join("a.csv"), dir.join("b.csv"));
        let (ra, rb) = (run(&a, false, || {}).unwrap(), run(&b, false, || {}).unwrap());
        // FF1 does not apply to planar2 (its elbow rotor rides on link 1): skipped, with the reason.
        let skipped: Vec<&String> = ra.skipped.iter().chain(rb.skipped.iter()).collect();
        assert_eq!(skipped.len(), 1, "{skipped:?}");
        assert!(skipped[0].contains("planar2 FF1") && skipped[0].contains("M_12"), "{}", skipped[0]);
        write_csv(&ra.rows, &fa).unwrap();
        write_csv(&rb.rows, &fb).unwrap();
        let merged = merge(&[&fa, &fb]).unwrap();
        assert_eq!(merged.len(), 5);
        let ff1 = merged.iter().find(|r| r.controller == ControllerKind::Ff1).unwrap();
        let ff8 = merged.iter().find(|r| r.controller == ControllerKind::Ff8 && r.scenario == "spong1").unwrap();
        assert!(ff1.max_link_error_rad < ff8.max_link_error_rad / 10.0, "{ff1:?} vs {ff8:?}");
        assert!(summary_markdown(&merged).contains("| spong1 | ×0.5 |"));
        assert_eq!(ff8.paper_certified, Some(true), "{ff8:?}");
        // The basis survives the CSV round trip and is printed beside FF8's speed limit.
        assert_eq!(ff8.certificate_basis.as_deref(), Some("a posteriori"), "{ff8:?}");
        assert!(summary_markdown(&merged).contains("| spong1 | FF8 | a posteriori | ×0.5 |"));
        assert!(
            merged.iter().filter(|r| r.controller == ControllerKind::Cascaded).all(|r| r.paper_certified.is_none())
        );
        assert!(merge(&[&fa, &fa]).unwrap_err().to_string().contains("two shards"));
        // The CSV keeps the controllers' labels.
        let text = std::fs::read_to_string(&fa).unwrap();
        assert!(["FF8", "cascaded"].iter().all(|l| text.contains(&format!(",{l},"))), "{text}");
        write_plots(&merged, &dir).unwrap();
        assert!(dir.join("sweep-spong1.svg").exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
