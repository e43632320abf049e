//! What a campaign leaves in its output directory, with the sweep's shard machinery
//! ([`crate::studies::sweep`]: `montecarlo-K-of-N.csv`, its completion marker, a merge that takes
//! only a complete shard set): each failed case's TOML under `cases/`, and once merged
//! `montecarlo.csv`, `summary.md`, `summary.txt`, `detection_latency.svg`, then `complete.json`.

use super::error::MonteCarloError;
use super::plot::latency_histogram;
use super::report::{Summary, summary_markdown, summary_text};
use super::run::{McResult, McRow};
use crate::output::{COMPLETE_MARKER, prepare_dir, write_atomic, write_complete_marker, write_figure};
use crate::studies::sweep::{
    Shard, SweepError, check_shard_set_named, prepare_shard_named, shard_files_named, write_shard_with,
};
use std::path::{Path, PathBuf};

/// Shard file stem: `montecarlo-K-of-N.csv`.
pub const STEM: &str = "montecarlo";

/// The merged outputs (besides the marker).
pub const MERGED_FILES: [&str; 5] =
    ["montecarlo.csv", "summary.md", "summary.txt", "detection_latency.svg", "detection_latency.png"];

/// `shard`'s CSV and marker file names.
pub fn shard_files(shard: Shard) -> [String; 2] {
    shard_files_named(STEM, shard)
}

/// Make `out` ready for `shard` before it runs (created, writable, its old files removed).
pub fn prepare_shard(shard: Shard, out: &Path) -> Result<(), MonteCarloError> {
    Ok(prepare_shard_named(STEM, &MERGED_FILES, shard, out)?)
}

fn write_err(file: &Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |source| SweepError::Write { file: file.to_path_buf(), source }
}

/// Rows as CSV (sorted by case index), atomically.
pub fn write_csv(rows: &[McRow], path: &Path) -> Result<(), SweepError> {
    let mut rows = rows.to_vec();
    rows.sort_by_key(|r| r.index);
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        w.serialize(r).map_err(SweepError::Csv)?;
    }
    let bytes = w.into_inner().map_err(|e| SweepError::Csv(e.into_error().into()))?;
    write_atomic(path, &bytes).map_err(write_err(path))
}

/// Read a CSV written by [`write_csv`].
pub fn read_csv(path: &Path) -> Result<Vec<McRow>, SweepError> {
    let failed = |source| SweepError::ReadCsv { file: path.to_path_buf(), source };
    let mut r = csv::Reader::from_path(path).map_err(failed)?;
    r.deserialize().map(|row| row.map_err(failed)).collect()
}

/// Write a shard: the failed cases' TOML under `out/cases/`, its CSV, then its marker.
/// Returns the CSV.
pub fn write_shard(result: &McResult, shard: Shard, out: &Path) -> Result<PathBuf, MonteCarloError> {
    if !result.failed_cases.is_empty() {
        let dir = out.join("cases");
        std::fs::create_dir_all(&dir).map_err(write_err(&dir))?;
        for (name, toml) in &result.failed_cases {
            let file = dir.join(name);
            write_atomic(&file, toml.as_bytes()).map_err(write_err(&file))?;
        }
    }
    let rows = &result.rows;
    let failed = rows.iter().filter(|r| r.failed()).count();
    let elapsed_s = rows.iter().map(|r| r.elapsed_s).sum();
    Ok(write_shard_with(STEM, shard, out, rows.len(), failed, elapsed_s, |csv| write_csv(rows, csv))?)
}

/// Merge shard files (a case present twice is an error), in case order.
pub fn merge(files: &[PathBuf]) -> Result<Vec<McRow>, MonteCarloError> {
    let mut rows = Vec::new();
    for f in files {
        rows.extend(read_csv(f)?);
    }
    rows.sort_by_key(|r| r.index);
    if let Some(w) = rows.windows(2).find(|w| w[0].index == w[1].index) {
        return Err(SweepError::ShardSet(format!("case {} appears in two shards", w[0].index)).into());
    }
    Ok(rows)
}

/// Merge a complete shard set `files` (otherwise nothing is written) into `out`:
/// `montecarlo.csv`, `summary.md`, `summary.txt`, `detection_latency.svg`, then `complete.json`.
/// Returns the summary.
pub fn write_merged(files: &[PathBuf], out: &Path, command: &str) -> Result<Summary, MonteCarloError> {
    check_shard_set_named(STEM, files, |f| Ok(read_csv(f)?.len()))?;
    let rows = merge(files)?;
    prepare_dir(out, &MERGED_FILES).map_err(write_err(out))?;
    write_csv(&rows, &out.join("montecarlo.csv"))?;
    let summary = Summary::of(&rows);
    let md = summary_markdown(&summary, command);
    let text = summary_text(&summary, command);
    for (name, bytes) in [("summary.md", md.as_bytes()), ("summary.txt", text.as_bytes())] {
        let file = out.join(name);
        write_atomic(&file, bytes).map_err(write_err(&file))?;
    }
    let figure = latency_histogram(&rows).map_err(SweepError::Plot)?;
    write_figure(out, "detection_latency", &figure).map_err(write_err(&out.join("detection_latency.svg")))?;
    let mut written: Vec<String> = MERGED_FILES.iter().map(|f| f.to_string()).collect();
    written.extend(files.iter().filter_map(|f| f.file_name().map(|n| n.to_string_lossy().to_string())));
    write_complete_marker(out, "montecarlo-merge", &written).map_err(write_err(&out.join(COMPLETE_MARKER)))?;
    Ok(summary)
}
