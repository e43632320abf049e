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
    /// A plot could not be drawn or written.
    #[error("{0}")]
    Plot(std::io::Error),
}
