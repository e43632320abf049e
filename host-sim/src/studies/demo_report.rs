//! The demo's files beside its first screen: `tables.txt` (every detail table) and `report.md`
//! (one page: the answer, the figures, links to the rest), then `complete.json`.

use crate::output::{prepare_dir, write_atomic, write_complete_marker};
use crate::studies::answer::{AnswerRow, answer_markdown, legend};
use crate::studies::demo::{self, DemoRuns, run_dir};
use crate::studies::sweep::{SweepRow, summary_markdown, tables_markdown};
use std::path::Path;

/// The files [`write_report`] owns in the demo's output directory (besides the marker).
pub const REPORT_FILES: [&str; 2] = ["report.md", "tables.txt"];

/// Every detail table: the error table, the per-run certificate table with its assumptions,
/// and with a sweep its certified speed limits, error ratios and the measured Tables 1–2.
pub fn tables_text(runs: &DemoRuns, sweep: Option<&[SweepRow]>, speed_scale: f64) -> String {
    let mut out = format!("fw-core f32 controller on the full elastic-joint plant, speed x{speed_scale}\n");
    out += &demo::table(&runs.rows);
    for (scenario, reason) in &runs.skipped {
        out += &format!("{scenario}: no FF1 row: {reason}\n");
    }
    out += "\nSection 8 certificate per run (speed limit: the largest swept speed scale certified by that method)\n";
    out += &demo::certificate_table(&runs.rows, sweep);
    if let Some(rows) = sweep {
        out += "\nSpeed sweep: certified speed limits and max-error ratios\n\n";
        out += &summary_markdown(rows);
        out += "\nTables 1–2, measured\n";
        out += &tables_markdown(rows);
        for s in &runs.sweep.skipped {
            out += &format!("sweep point skipped: {s}\n");
        }
    }
    out
}

/// `report.md`, one page: the answer table and its legend; embedded as PNG (the SVG linked) the
/// sweep plots and, for every SDP-certified run, `V(t)` against its bound; the paper
/// certificate's `V_2(t)` plots and the detail files linked (only figures present in `dir`).
pub fn report_markdown(answer: &[AnswerRow], runs: &DemoRuns, speed_scale: f64, dir: &Path) -> String {
    let mut out = format!(
        "# host-sim demo\n\nfw-core's `f32` controller at each scenario's rate on the full elastic-joint plant built \
         from the arm's URDF, trajectory speed ×{speed_scale}.\n\n## The answer\n\n"
    );
    out += &answer_markdown(answer);
    out += "\n";
    for line in legend(answer).lines() {
        out += &format!("{}\n", line.trim_start());
    }
    let mut scenarios: Vec<&str> = runs.sweep.rows.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.dedup();
    let plots: Vec<String> = scenarios
        .iter()
        .map(|s| format!("sweep/sweep-{}", Path::new(s).file_stem().and_then(|n| n.to_str()).unwrap_or(s)))
        .filter(|f| dir.join(format!("{f}.png")).exists())
        .collect();
    if !plots.is_empty() {
        out += "\n## Error and certified bounds against speed\n\n";
        for f in &plots {
            out += &embedded(f, f.trim_start_matches("sweep/"));
        }
    }
    let stems = |file: &str| -> Vec<String> {
        runs.rows
            .iter()
            .map(|r| format!("{}/{file}", run_dir(&r.scenario, r.controller)))
            .filter(|f| dir.join(format!("{f}.png")).exists())
            .collect()
    };
    let sdp = stems("certificate_sdp");
    if !sdp.is_empty() {
        out += "\n## V(t) against its certified bound e^(−σt)(V(0) − V_∞) + V_∞ (SDP certificate, log axis)\n\n";
        for f in &sdp {
            out += &embedded(f, f.trim_end_matches("/certificate_sdp"));
        }
    }
    let paper = stems("certificate");
    if !paper.is_empty() {
        out += "\n## V_2(t) along each run against its envelope (paper certificate, log axis)\n\n";
        let links: Vec<String> = paper
            .iter()
            .map(|f| format!("[{}]({f}.png) ([SVG]({f}.svg))", f.trim_end_matches("/certificate")))
            .collect();
        out += &links.join(" · ");
        out += "\n";
    }
    out += "\n## Details\n\n- [tables.txt](tables.txt): the error table, the per-run certificate table with what \
            each certificate assumes, the sweep's certified speed limits and the measured Tables 1–2.\n";
    if dir.join("sweep/summary.md").exists() {
        out += "- [sweep/summary.md](sweep/summary.md), [sweep/sweep.csv](sweep/sweep.csv): the speed sweep.\n";
    }
    out += "- One directory per run (`<arm>-<controller>/`): trace.csv, summary.json, certificate.json and the figures (PNG and SVG).\n";
    out
}

/// The figure `<stem>.png` embedded under `caption`, its SVG linked below it.
fn embedded(stem: &str, caption: &str) -> String {
    format!("![{caption}]({stem}.png)\n\n{caption}: [SVG]({stem}.svg)\n\n")
}

/// Write `tables.txt` and `report.md` to `dir` (this command's old ones and the marker removed
/// first), then `complete.json`.
pub fn write_report(
    dir: &Path,
    answer: &[AnswerRow],
    runs: &DemoRuns,
    sweep: Option<&[SweepRow]>,
    speed_scale: f64,
) -> std::io::Result<()> {
    prepare_dir(dir, &REPORT_FILES)?;
    write_atomic(&dir.join("tables.txt"), tables_text(runs, sweep, speed_scale).as_bytes())?;
    write_atomic(&dir.join("report.md"), report_markdown(answer, runs, speed_scale, dir).as_bytes())?;
    let written: Vec<String> = REPORT_FILES.iter().map(|f| f.to_string()).collect();
    write_complete_marker(dir, "demo", &written)
}
