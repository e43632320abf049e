//! `trace.csv`: the [`Trace`]'s header, then one line per tick, every value as `{:.9e}`.

use crate::trace::Trace;

/// The trace as CSV.
pub fn trace_csv(trace: &Trace) -> csv::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(trace.header())?;
    for row in trace.rows() {
        w.write_record(row.iter().map(|v| format!("{v:.9e}")))?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}
