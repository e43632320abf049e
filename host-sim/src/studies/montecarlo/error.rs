//! Why a Monte Carlo campaign, or the merge of its shards, failed (a case's own failure is a
//! row, never this).

use crate::scenario::ScenarioError;
use crate::studies::sweep::SweepError;

/// Why a campaign could not be drawn, run or merged.
#[derive(Debug, thiserror::Error)]
pub enum MonteCarloError {
    /// No arms to draw from.
    #[error("no arms given")]
    NoArms,
    /// An arm's shipped scenario (the base of its cases) could not be read or its arm loaded.
    #[error("arm {arm}: its shipped scenario: {source}")]
    Base {
        /// The arm.
        arm: String,
        /// Why.
        source: Box<ScenarioError>,
    },
    /// A generated case is not a scenario (a bug in the generator).
    #[error("case {index}: generated TOML does not parse: {reason}\n{toml}")]
    Generated {
        /// The case.
        index: usize,
        /// The parser's message.
        reason: String,
        /// The text.
        toml: String,
    },
    /// fw-core refused every gain draw of a case.
    #[error("case {index} ({arm}): fw-core refused all {draws} gain draws")]
    NoValidGains {
        /// The case.
        index: usize,
        /// The arm.
        arm: String,
        /// Draws tried.
        draws: usize,
    },
    /// Shards, CSV files, output directory (the sweep's shard machinery).
    #[error("{0}")]
    Shards(#[from] SweepError),
}
