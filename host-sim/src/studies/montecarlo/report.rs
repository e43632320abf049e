//! The campaign's summary table, per arm and in total, as Markdown and as plain text.

use super::run::McRow;
use certificate::envelope::ENVELOPE_RELATIVE_TOLERANCE;

/// One line of the summary: the rows of one arm, or all of them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Line {
    /// Arm, or `all`.
    pub arm: String,
    /// Cases.
    pub runs: usize,
    /// Cases whose run failed (an error or a panic; an envelope violation counts here too).
    pub failed: usize,
    /// Panics.
    pub panics: usize,
    /// Runs whose paper certificate holds in a coordinate system whose hypotheses held along the run.
    pub paper_certified: usize,
    /// Runs whose SDP certificate was searched.
    pub sdp_searched: usize,
    /// Runs with a verified SDP certificate whose hypotheses held along the run.
    pub sdp_certified: usize,
    /// Certified runs, hypotheses holding, whose `V` crossed the envelope (the runner's error,
    /// or a margin below the tolerance).
    pub violations: usize,
    /// Runs where some joint saturated.
    pub saturated: usize,
    /// Runs where the controller latched a fault.
    pub faulted: usize,
    /// Largest link error of the runs with an exact model whose controller latched no fault,
    /// rad (NaN: none). A latched run's safe torque lets the arm fall: not tracking error.
    pub max_error_exact_rad: f64,
    /// Largest link error of the runs with parameter error and no latched fault, rad (NaN: none).
    pub max_error_model_error_rad: f64,
    /// Runs with parameter error.
    pub model_error_runs: usize,
    /// Worst link-side spring deflection, rad, and where.
    pub max_deflection_rad: f64,
    /// `arm/joint` of the worst deflection.
    pub max_deflection_at: String,
    /// Runs with an injected sensor fault.
    pub sensor_fault_runs: usize,
    /// ...flagged by its monitor within its allowance (0 ticks for a jump or a NaN, the age
    /// limit for dropped frames).
    pub flagged_in_time: usize,
    /// Largest ticks from a sensor fault's first injection to the controller's fault (`None`:
    /// none flagged).
    pub max_detection_latency_ticks: Option<u64>,
    /// Runs with no sensor fault whose controller latched one (false alarms, or a drawn case the
    /// controller refuses mid-run, e.g. a reference beyond its limits).
    pub faulted_without_sensor_fault: usize,
}

/// The summary: one line per arm (in first-seen order), then `all`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Per arm.
    pub arms: Vec<Line>,
    /// Every row.
    pub total: Line,
}

fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() {
        b
    } else if b.is_nan() {
        a
    } else {
        a.max(b)
    }
}

/// A certified, hypotheses-holding run whose envelope margin is below the tolerance (the
/// runner turns that into an error first; this recounts it from the row's margins).
fn crossed(r: &McRow) -> bool {
    let low = |m: Option<f64>| m.is_some_and(|m| m < -ENVELOPE_RELATIVE_TOLERANCE);
    r.envelope_violation || low(r.paper_min_envelope_margin) || low(r.sdp_min_envelope_margin)
}

impl Line {
    fn of<'a>(arm: &str, rows: impl Iterator<Item = &'a McRow>) -> Self {
        let mut l = Line {
            arm: arm.into(),
            max_error_exact_rad: f64::NAN,
            max_error_model_error_rad: f64::NAN,
            max_deflection_rad: f64::NAN,
            ..Line::default()
        };
        for r in rows {
            l.runs += 1;
            l.failed += usize::from(r.failed());
            l.panics += usize::from(r.panicked);
            l.paper_certified += usize::from(r.paper_certified == Some(true) && r.paper_hypotheses_hold == Some(true));
            l.sdp_searched += usize::from(r.sdp_certified.is_some());
            l.sdp_certified += usize::from(r.sdp_certified == Some(true) && r.sdp_hypotheses_hold == Some(true));
            l.violations += usize::from(crossed(r));
            l.saturated += usize::from(r.saturated);
            l.faulted += usize::from(r.fault_code.is_some());
            l.sensor_fault_runs += usize::from(r.sensor_faults > 0);
            l.flagged_in_time += usize::from(r.flagged_in_time == Some(true));
            l.max_detection_latency_ticks = l.max_detection_latency_ticks.max(r.detection_latency_ticks);
            l.faulted_without_sensor_fault += usize::from(r.fault_code.is_some() && r.sensor_faults == 0);
            l.model_error_runs += usize::from(r.model_error > 0.0);
            if r.fault_code.is_none() {
                let worst =
                    if r.model_error > 0.0 { &mut l.max_error_model_error_rad } else { &mut l.max_error_exact_rad };
                *worst = nan_max(*worst, r.max_link_error_rad);
            }
            if r.max_deflection_rad.is_finite()
                && (l.max_deflection_rad.is_nan() || r.max_deflection_rad > l.max_deflection_rad)
            {
                l.max_deflection_rad = r.max_deflection_rad;
                l.max_deflection_at = format!("{}/{}", r.arm, r.max_deflection_joint);
            }
        }
        l
    }
}

impl Summary {
    /// The summary of `rows`.
    pub fn of(rows: &[McRow]) -> Self {
        let mut arms: Vec<&str> = Vec::new();
        for r in rows {
            if !arms.contains(&r.arm.as_str()) {
                arms.push(&r.arm);
            }
        }
        Self {
            arms: arms.iter().map(|a| Line::of(a, rows.iter().filter(|r| r.arm == *a))).collect(),
            total: Line::of("all", rows.iter()),
        }
    }
}

const HEADER: [&str; 16] = [
    "arm",
    "runs",
    "failed",
    "panics",
    "paper cert.",
    "SDP cert./searched",
    "violations",
    "saturated",
    "faulted",
    "max err exact model, no fault (rad)",
    "max err model error (rad) [runs]",
    "max deflection (rad)",
    "at",
    "sensor faults: flagged in time/injected",
    "max latency (ticks)",
    "faulted, no sensor fault",
];

fn sci(v: f64) -> String {
    if v.is_nan() { "–".into() } else { format!("{v:.3e}") }
}

fn cells(l: &Line) -> Vec<String> {
    vec![
        l.arm.clone(),
        l.runs.to_string(),
        l.failed.to_string(),
        l.panics.to_string(),
        l.paper_certified.to_string(),
        format!("{}/{}", l.sdp_certified, l.sdp_searched),
        l.violations.to_string(),
        l.saturated.to_string(),
        l.faulted.to_string(),
        sci(l.max_error_exact_rad),
        format!("{} [{}]", sci(l.max_error_model_error_rad), l.model_error_runs),
        sci(l.max_deflection_rad),
        l.max_deflection_at.clone(),
        format!("{}/{}", l.flagged_in_time, l.sensor_fault_runs),
        l.max_detection_latency_ticks.map_or("–".into(), |t| t.to_string()),
        l.faulted_without_sensor_fault.to_string(),
    ]
}

/// What the certificate columns mean (printed under both tables).
pub const CERTIFICATE_NOTE: &str = "paper cert.: Proposition 8.1 holds in some coordinate system (configuration suprema \
sampled on a grid: an estimate) and its hypotheses held along the run. SDP cert.: the matrix-weighted certificate, found \
and verified, hypotheses holding along the run; searched for spong1 runs without injected faults (under a second a run) and for planar2 only with \
--sdp-planar2 (tens of CPU seconds a run); spatial arms (rrr3, ypr3, puma6, ur5) are refused by its planar-feature fit, \
so it is not searched there. violations: certified runs, hypotheses holding, whose V crossed the envelope (must be 0). \
Deflection: link side, |θ_l − θ_m/N|. Runs with injected faults are not certified (\"not certified: faults \
injected\"). Sensor faults: a 2 rad motor-encoder jump against a 0.5 rad step limit and a one-tick NaN motor velocity \
must be flagged on the tick they arrive (latency 0), 20 dropped frames against an age limit of 3 ticks within 3 ticks.";

fn lines(s: &Summary) -> Vec<Vec<String>> {
    s.arms.iter().chain(std::iter::once(&s.total)).map(cells).collect()
}

/// The summary as a Markdown table, with the command that produced it.
pub fn summary_markdown(s: &Summary, command: &str) -> String {
    let mut md = format!("```sh\n{command}\n```\n\n| {} |\n|{}\n", HEADER.join(" | "), "---|".repeat(HEADER.len()));
    for row in lines(s) {
        md += &format!("| {} |\n", row.join(" | "));
    }
    md + &format!("\n{CERTIFICATE_NOTE}\n")
}

/// The summary as a plain-text table (columns padded).
pub fn summary_text(s: &Summary, command: &str) -> String {
    let mut rows: Vec<Vec<String>> = vec![HEADER.iter().map(|h| h.to_string()).collect()];
    rows.extend(lines(s));
    let widths: Vec<usize> =
        (0..HEADER.len()).map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0)).collect();
    let mut text = format!("{command}\n\n");
    for r in &rows {
        let padded: Vec<String> =
            r.iter().zip(&widths).map(|(c, w)| format!("{c}{}", " ".repeat(w - c.chars().count()))).collect();
        text += padded.join("  ").trim_end();
        text.push('\n');
    }
    text + &format!("\n{CERTIFICATE_NOTE}\n")
}
