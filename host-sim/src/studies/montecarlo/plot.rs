//! The campaign's plot: the histogram of detection latencies (ticks from the first injected
//! sensor fault to the controller's fault), drawn with the one plot helper.

use super::run::McRow;
use crate::output::plot::{Chart, Figure, Scale, Series, line_figure};

/// The histogram of [`McRow::detection_latency_ticks`] as a figure (bars drawn as a step outline;
/// an empty chart, titled so, when no fault was flagged).
pub fn latency_histogram(rows: &[McRow]) -> std::io::Result<Figure> {
    let latencies: Vec<u64> = rows.iter().filter_map(|r| r.detection_latency_ticks).collect();
    let top = latencies.iter().copied().max().unwrap_or(0) as usize;
    let mut counts = vec![0usize; top + 1];
    for &l in &latencies {
        counts[l as usize] += 1;
    }
    let mut outline = vec![(-0.5, 0.0)];
    for (k, &c) in counts.iter().enumerate() {
        let (lo, hi) = (k as f64 - 0.5, k as f64 + 0.5);
        outline.extend([(lo, c as f64), (hi, c as f64), (hi, 0.0)]);
    }
    let injected = rows.iter().filter(|r| r.sensor_faults > 0).count();
    let title = format!(
        "detection latency: {} of {injected} runs with sensor faults flagged ({} runs)",
        latencies.len(),
        rows.len()
    );
    let series: Vec<Series> = vec![("runs per latency".into(), outline)];
    let y_top = counts.iter().copied().max().unwrap_or(0) as f64 * 1.1 + 1.0;
    let chart = Chart {
        title: &title,
        size: (960, 480),
        x: -1.0..(top as f64 + 1.0),
        y: 0.0..y_top,
        x_desc: "detection latency: injection to the controller's fault [ticks]",
        y_desc: "runs [count]",
        x_scale: Scale::Linear,
        y_scale: Scale::Linear,
    };
    line_figure(&chart, &series)
}
