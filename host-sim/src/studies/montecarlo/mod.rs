//! `host-sim montecarlo`: seeded random cases over the shipped arms (gains from the valid set,
//! point-to-point trajectories inside the URDF limits, random move times, sensors), each written
//! as scenario TOML text and run through the normal scenario loader and runner under
//! `catch_unwind`, in parallel (rayon), shardable like the sweep (`--shard K/N`, case `i` in
//! shard `i mod N + 1`, the sweep's [`Shard`](crate::studies::sweep::Shard) and shard-set
//! checks) and merged (`host-sim montecarlo-merge`) into one CSV, a summary table and the
//! detection-latency histogram.
//!
//! Files: `generate` (drawing a case: [`Case`], [`Options`]), `run` (running cases:
//! [`McRow`]), `outputs` (shard files, merge, the output directory), `report` (the summary
//! table), `plot`, `error`.

mod error;
mod generate;
mod outputs;
mod plot;
mod report;
mod run;

pub use error::MonteCarloError;
pub use generate::{Case, DEFAULT_ARMS, Options, case, case_seed};
pub use outputs::{
    MERGED_FILES, STEM, merge, prepare_shard, read_csv, shard_files, write_csv, write_merged, write_shard,
};
pub use plot::latency_histogram;
pub use report::{CERTIFICATE_NOTE, Line, Summary, summary_markdown, summary_text};
pub use run::{McResult, McRow, case_file_name, run, run_case};
