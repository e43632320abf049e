//! What a sweep leaves in its output directory: each shard's CSV, and once merged `sweep.csv`,
//! one plot per scenario and `summary.md`.

use super::csv::{merge, write_csv};
use super::error::SweepError;
use super::plots::write_plots;
use super::points::Shard;
use super::report::summary_md;
use super::run::SweepRow;
use crate::output::write_atomic;
use std::path::{Path, PathBuf};

fn create_dir(dir: &Path) -> Result<(), SweepError> {
    std::fs::create_dir_all(dir).map_err(|source| SweepError::Write { file: dir.to_path_buf(), source })
}

/// Write `shard`'s rows to `out/sweep-K-of-N.csv`; returns the file.
pub fn write_shard(rows: &[SweepRow], shard: Shard, out: &Path) -> Result<PathBuf, SweepError> {
    create_dir(out)?;
    let file = out.join(format!("sweep-{}-of-{}.csv", shard.index, shard.count));
    write_csv(rows, &file)?;
    Ok(file)
}

/// Merge shard `files` into `out`: `sweep.csv`, the plots and `summary.md`; returns the
/// summary's Markdown.
pub fn write_merged(files: &[PathBuf], out: &Path) -> Result<String, SweepError> {
    let rows = merge(files)?;
    create_dir(out)?;
    write_csv(&rows, &out.join("sweep.csv"))?;
    write_plots(&rows, out)?;
    let md = summary_md(&rows);
    let file = out.join("summary.md");
    write_atomic(&file, md.as_bytes()).map_err(|source| SweepError::Write { file, source })?;
    Ok(md)
}
