//! What a sweep leaves in its output directory: each shard's CSV and, written after it, its
//! completion marker (`sweep-K-of-N.complete.json`), and once merged `sweep.csv`, one plot per
//! scenario, `summary.md` and last `complete.json`. The merge takes only a complete shard set
//! (every `K` of `1..=N`, each with its marker, row counts matching) and otherwise writes
//! nothing.

use super::csv::{merge, write_csv};
use super::error::SweepError;
use super::plots::write_plots;
use super::points::Shard;
use super::report::summary_md;
use super::run::SweepRow;
use crate::output::{COMPLETE_MARKER, prepare_dir, write_atomic, write_complete_marker};
use std::path::{Path, PathBuf};

/// The merged outputs [`write_merged`] owns (besides the plots and the marker).
pub const MERGED_FILES: [&str; 2] = ["sweep.csv", "summary.md"];

/// The shard file stem of the sweep: `sweep-K-of-N.csv`.
const STEM: &str = "sweep";

/// `shard`'s CSV and completion marker file names.
pub fn shard_files(shard: Shard) -> [String; 2] {
    shard_files_named(STEM, shard)
}

/// `shard`'s CSV and completion marker file names for a sharded command whose files are named
/// `{stem}-K-of-N.csv` and `{stem}-K-of-N.complete.json` (the sweep, the Monte Carlo).
pub fn shard_files_named(stem: &str, shard: Shard) -> [String; 2] {
    let stem = format!("{stem}-{}-of-{}", shard.index, shard.count);
    [format!("{stem}.csv"), format!("{stem}.complete.json")]
}

/// Make `out` ready for `shard` before it runs: created, writable, and this shard's old CSV
/// and marker (for the whole sweep, also the merged outputs) removed. Errors name the path.
pub fn prepare_shard(shard: Shard, out: &Path) -> Result<(), SweepError> {
    prepare_shard_named(STEM, &MERGED_FILES, shard, out)
}

/// [`prepare_shard`] for the command of shard files `stem` whose merge owns `merged` files.
pub fn prepare_shard_named(stem: &str, merged: &[&str], shard: Shard, out: &Path) -> Result<(), SweepError> {
    let own = shard_files_named(stem, shard);
    let mut owned: Vec<&str> = own.iter().map(String::as_str).collect();
    if shard == Shard::ALL {
        owned.extend(merged);
    }
    prepare_dir(out, &owned).map_err(|source| SweepError::Write { file: out.to_path_buf(), source })
}

/// Write `shard`'s rows to `out/sweep-K-of-N.csv`, then its completion marker (rows, failed
/// rows, seconds of run time); returns the CSV.
pub fn write_shard(rows: &[SweepRow], shard: Shard, out: &Path) -> Result<PathBuf, SweepError> {
    let [csv, _] = shard_files(shard).map(|f| out.join(f));
    let failed = rows.iter().filter(|r| r.error.is_some()).count();
    let elapsed_s = rows.iter().map(|r| r.elapsed_s).sum::<f64>();
    write_shard_with(STEM, shard, out, rows.len(), failed, elapsed_s, |csv| write_csv(rows, csv))?;
    Ok(csv)
}

/// Write a shard of command `stem`: remove its old marker, write its CSV with `write`, then
/// the marker (`rows`, `failed` rows, `elapsed_s` seconds of run time). Returns the CSV.
pub fn write_shard_with(
    stem: &str,
    shard: Shard,
    out: &Path,
    rows: usize,
    failed: usize,
    elapsed_s: f64,
    write: impl FnOnce(&Path) -> Result<(), SweepError>,
) -> Result<PathBuf, SweepError> {
    let [csv, marker] = shard_files_named(stem, shard).map(|f| out.join(f));
    let _ = std::fs::remove_file(&marker);
    std::fs::create_dir_all(out).map_err(|source| SweepError::Write { file: out.to_path_buf(), source })?;
    write(&csv)?;
    let json = serde_json::json!({
        "complete": true,
        "command": stem,
        "shard": format!("{}/{}", shard.index, shard.count),
        "rows": rows,
        "failed": failed,
        "elapsed_s": elapsed_s,
    });
    let bytes =
        serde_json::to_vec_pretty(&json).map_err(|e| SweepError::Csv(csv::Error::from(std::io::Error::other(e))))?;
    write_atomic(&marker, &bytes).map_err(|source| SweepError::Write { file: marker.clone(), source })?;
    Ok(csv)
}

/// `K` and `N` of a shard file's name `{stem}-K-of-N.csv`.
fn shard_of(stem: &str, file: &Path) -> Option<Shard> {
    let name = file.file_name()?.to_str()?;
    let (k, n) = name.strip_prefix(stem)?.strip_prefix('-')?.strip_suffix(".csv")?.split_once("-of-")?;
    format!("{k}/{n}").parse().ok()
}

/// Check that `files` are one complete shard set: named `sweep-K-of-N.csv` with one `N`, every
/// `K` of `1..=N` once, each beside its completion marker whose row count is the CSV's.
pub fn check_shard_set(files: &[PathBuf]) -> Result<(), SweepError> {
    check_shard_set_named(STEM, files, |f| Ok(super::csv::read_csv(f)?.len()))
}

/// [`check_shard_set`] for shard files `{stem}-K-of-N.csv` whose rows `rows_of` counts.
pub fn check_shard_set_named(
    stem: &'static str,
    files: &[PathBuf],
    rows_of: impl Fn(&Path) -> Result<usize, SweepError>,
) -> Result<(), SweepError> {
    let shards: Vec<Shard> = files
        .iter()
        .map(|f| shard_of(stem, f).ok_or_else(|| SweepError::ShardName { file: f.clone(), stem }))
        .collect::<Result<_, _>>()?;
    let Some(count) = shards.first().map(|s| s.count) else { return Err(SweepError::NoShards { stem }) };
    if let Some(other) = shards.iter().find(|s| s.count != count) {
        return Err(SweepError::ShardSet(format!("shards of {count} beside shards of {}", other.count)));
    }
    let mut seen = vec![false; count];
    for s in &shards {
        if std::mem::replace(&mut seen[s.index - 1], true) {
            return Err(SweepError::ShardSet(format!("shard {}/{count} given twice", s.index)));
        }
    }
    let missing: Vec<usize> = (1..=count).filter(|k| !seen[k - 1]).collect();
    if !missing.is_empty() {
        return Err(SweepError::MissingShards { missing, count });
    }
    for (file, shard) in files.iter().zip(&shards) {
        let marker = file.with_file_name(&shard_files_named(stem, *shard)[1]);
        let incomplete = |reason: String| SweepError::ShardIncomplete { file: file.clone(), reason };
        let text = std::fs::read_to_string(&marker)
            .map_err(|e| incomplete(format!("no completion marker {}: {e}", marker.display())))?;
        let json: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| incomplete(format!("{}: {e}", marker.display())))?;
        let rows = rows_of(file)?;
        if json["complete"] != true || json["rows"].as_u64() != Some(rows as u64) {
            return Err(incomplete(format!("{} says {} rows, the CSV has {rows}", marker.display(), json["rows"])));
        }
    }
    Ok(())
}

/// Merge a complete shard set `files` ([`check_shard_set`]; otherwise nothing is written) into
/// `out`: `sweep.csv`, the plots, `summary.md` (with the failed points listed), then
/// `complete.json`; returns the summary's Markdown.
pub fn write_merged(files: &[PathBuf], out: &Path) -> Result<String, SweepError> {
    check_shard_set(files)?;
    let rows = merge(files)?;
    prepare_dir(out, &MERGED_FILES).map_err(|source| SweepError::Write { file: out.to_path_buf(), source })?;
    write_csv(&rows, &out.join("sweep.csv"))?;
    write_plots(&rows, out)?;
    let mut md = summary_md(&rows);
    let failed: Vec<&SweepRow> = rows.iter().filter(|r| r.error.is_some()).collect();
    if !failed.is_empty() {
        md += &format!(
            "
## Failed points ({})

",
            failed.len()
        );
        for r in failed {
            md += &format!("- {}\n", r.error.as_deref().unwrap_or_default());
        }
    }
    let file = out.join("summary.md");
    write_atomic(&file, md.as_bytes()).map_err(|source| SweepError::Write { file, source })?;
    let mut written: Vec<String> = MERGED_FILES.iter().map(|f| f.to_string()).collect();
    written.extend(files.iter().filter_map(|f| f.file_name().map(|n| n.to_string_lossy().to_string())));
    write_complete_marker(out, "sweep-merge", &written)
        .map_err(|source| SweepError::Write { file: out.join(COMPLETE_MARKER), source })?;
    Ok(md)
}
