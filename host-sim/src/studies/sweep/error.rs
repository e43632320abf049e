//! Why a sweep, or the merge of its shards, failed.

use crate::scenario::ScenarioError;
use std::path::PathBuf;

/// Why a sweep, or the merge of its shards, failed.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A point's run failed (`what`: scenario, controller, speed and gravity scale).
    #[error("{what}: {source}")]
    Run {
        /// The point.
        what: String,
        /// Why.
        source: Box<ScenarioError>,
    },
    /// Rows could not be written as CSV.
    #[error("{0}")]
    Csv(csv::Error),
    /// A shard file could not be read or parsed.
    #[error("{}: {source}", file.display())]
    ReadCsv {
        /// The file.
        file: PathBuf,
        /// Why.
        source: csv::Error,
    },
    /// An output file could not be written.
    #[error("{}: {source}", file.display())]
    Write {
        /// The file.
        file: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A point appears in two shards.
    #[error("point {scenario} {controller} ×{speed_scale} g×{gravity_scale} appears in two shards")]
    Duplicate {
        /// Scenario.
        scenario: String,
        /// Controller label.
        controller: &'static str,
        /// Speed scale.
        speed_scale: f64,
        /// Gravity scale.
        gravity_scale: f64,
    },
    /// A merge without shard files (`stem`: `sweep` or `montecarlo`).
    #[error("no shard files to merge (give every {stem}-K-of-N.csv of the {stem})")]
    NoShards {
        /// The command whose shards these are.
        stem: &'static str,
    },
    /// A file that is not named as a shard (`STEM-K-of-N.csv`).
    #[error("{}: not a shard file (expected the name {stem}-K-of-N.csv that `host-sim {stem} --shard K/N` writes)", file.display())]
    ShardName {
        /// The file.
        file: PathBuf,
        /// The command whose shards these are.
        stem: &'static str,
    },
    /// Shards of sweeps split differently (`…-of-4` beside `…-of-3`), or one shard given twice.
    #[error("shard files do not form one set: {0}")]
    ShardSet(String),
    /// Shards of the set missing.
    #[error("incomplete shard set: shard(s) {missing:?} of {count} missing; nothing merged")]
    MissingShards {
        /// The missing shard indices.
        missing: Vec<usize>,
        /// Number of shards.
        count: usize,
    },
    /// A shard file without its completion marker, or one that does not match it (the shard is
    /// still running, was killed, or the CSV was replaced).
    #[error("{}: shard not complete ({reason}); nothing merged", file.display())]
    ShardIncomplete {
        /// The shard's CSV.
        file: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// A plot could not be drawn or written.
    #[error("{0}")]
    Plot(std::io::Error),
}
