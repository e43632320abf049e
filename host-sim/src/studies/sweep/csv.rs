//! The sweep's CSV: one file per shard (`sweep-K-of-N.csv`), merged into `sweep.csv`.

use super::error::SweepError;
use super::run::{SweepRow, sort_rows};
use crate::output::write_atomic;
use std::path::Path;

fn same_point(a: &SweepRow, b: &SweepRow) -> bool {
    a.scenario == b.scenario
        && a.controller == b.controller
        && a.speed_scale == b.speed_scale
        && a.gravity_scale == b.gravity_scale
}

/// Write rows as CSV (sorted), atomically.
pub fn write_csv(rows: &[SweepRow], path: &Path) -> Result<(), SweepError> {
    let mut rows = rows.to_vec();
    sort_rows(&mut rows);
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        w.serialize(r).map_err(SweepError::Csv)?;
    }
    let bytes = w.into_inner().map_err(|e| SweepError::Csv(e.into_error().into()))?;
    write_atomic(path, &bytes).map_err(|source| SweepError::Write { file: path.to_path_buf(), source })
}

/// Read a CSV written by [`write_csv`].
pub fn read_csv(path: &Path) -> Result<Vec<SweepRow>, SweepError> {
    let failed = |source| SweepError::ReadCsv { file: path.to_path_buf(), source };
    let mut r = csv::Reader::from_path(path).map_err(failed)?;
    r.deserialize().map(|row| row.map_err(failed)).collect()
}

/// Merge shard files; a point present twice (same scenario, controller, speed) is an error.
pub fn merge(files: &[impl AsRef<Path>]) -> Result<Vec<SweepRow>, SweepError> {
    let mut rows = Vec::new();
    for f in files {
        rows.extend(read_csv(f.as_ref())?);
    }
    sort_rows(&mut rows);
    for w in rows.windows(2) {
        if same_point(&w[0], &w[1]) {
            return Err(SweepError::Duplicate {
                scenario: w[0].scenario.clone(),
                controller: w[0].controller.label(),
                speed_scale: w[0].speed_scale,
                gravity_scale: w[0].gravity_scale,
            });
        }
    }
    Ok(rows)
}
