//! Running the cases: each drawn ([`super::generate::case`]), parsed from its TOML text and run
//! through the normal scenario loader and runner, under `catch_unwind` (a panic is a row), in
//! parallel (rayon). One [`McRow`] per case.

use super::error::MonteCarloError;
use super::generate::{Case, Options, case};
use crate::controllers::ControllerKind;
use crate::scenario::{RunOutput, SCENARIOS_DIR, Scenario, ScenarioError};
use crate::studies::sweep::Shard;
use crate::trace::{Column, Group};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

/// One CSV row: a case and what its run gave.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct McRow {
    /// Case index (0-based).
    pub index: usize,
    /// Case seed.
    pub seed: u64,
    /// Arm.
    pub arm: String,
    /// Controller (its label).
    #[serde(with = "crate::controllers::by_label")]
    pub controller: ControllerKind,
    /// Controller scalar.
    pub scalar: String,
    /// Controller rate, Hz.
    pub sample_rate_hz: f64,
    /// Gain draws until fw-core accepted one.
    pub gain_draws: usize,
    /// Largest relative plant parameter error injected (0: the controller's model is exact).
    pub model_error: f64,
    /// The fault mix (`none`, or the injected faults).
    pub faults: String,
    /// Sensor fault events injected.
    pub sensor_faults: usize,
    /// Tick of the first injected sensor fault.
    pub first_injection_tick: Option<u64>,
    /// Ticks from the first injected sensor fault to the controller's fault (empty: not flagged
    /// or none injected).
    pub detection_latency_ticks: Option<u64>,
    /// A sensor fault whose monitor is on was flagged within one tick (empty: none injected
    /// whose monitor is on).
    pub flagged_in_time: Option<bool>,
    /// Largest link error over joints and time, rad (NaN: the run failed).
    pub max_link_error_rad: f64,
    /// Largest per-joint RMS link error, rad.
    pub rms_link_error_rad: f64,
    /// Largest link-side spring deflection `|θ_l − θ_m/N|` over joints and ticks, rad.
    pub max_deflection_rad: f64,
    /// The joint where it occurred.
    pub max_deflection_joint: String,
    /// Some joint hit its torque limit.
    pub saturated: bool,
    /// The controller's first fault: code (empty: none).
    pub fault_code: Option<u8>,
    /// Its joint's name.
    pub fault_joint: Option<String>,
    /// Its tick.
    pub fault_tick: Option<u64>,
    /// The paper's certificate (Proposition 8.1, sampled suprema: an estimate) holds in some
    /// coordinate system (empty: not computed).
    pub paper_certified: Option<bool>,
    /// ...and its hypotheses held along the run in one such system.
    pub paper_hypotheses_hold: Option<bool>,
    /// Smallest envelope margin `min (envelope − V)/envelope` of the certified, hypotheses-holding
    /// paper variants (empty: none).
    pub paper_min_envelope_margin: Option<f64>,
    /// The SDP certificate was found and verified (empty: not searched).
    pub sdp_certified: Option<bool>,
    /// ...and its hypotheses held along the run.
    pub sdp_hypotheses_hold: Option<bool>,
    /// Its smallest envelope margin.
    pub sdp_min_envelope_margin: Option<f64>,
    /// Why the SDP certificate is absent, or why the run has no certificate.
    pub certificate_note: Option<String>,
    /// A certified run crossed its envelope with its hypotheses holding (the runner's error).
    pub envelope_violation: bool,
    /// The case panicked.
    pub panicked: bool,
    /// Why the run failed (empty: it ran).
    pub error: Option<String>,
    /// The case's TOML, written beside the CSV when the case failed (relative to the output
    /// directory).
    pub case_file: Option<String>,
    /// Seconds the case took (not in the CSV, which is the same bytes however the campaign is
    /// sharded).
    #[serde(skip)]
    pub elapsed_s: f64,
}

impl McRow {
    /// The case failed: panicked, errored, crossed its envelope.
    pub fn failed(&self) -> bool {
        self.panicked || self.envelope_violation || self.error.is_some()
    }

    fn of_case(case: &Case) -> Self {
        Self {
            index: case.index,
            seed: case.seed,
            arm: case.arm.clone(),
            controller: case.controller,
            scalar: case.scalar.name().into(),
            sample_rate_hz: case.sample_rate_hz,
            gain_draws: case.gain_draws,
            model_error: case.faults.model_error,
            faults: case.faults.label.clone(),
            sensor_faults: 0,
            first_injection_tick: None,
            detection_latency_ticks: None,
            flagged_in_time: None,
            max_link_error_rad: f64::NAN,
            rms_link_error_rad: f64::NAN,
            max_deflection_rad: f64::NAN,
            max_deflection_joint: String::new(),
            saturated: false,
            fault_code: None,
            fault_joint: None,
            fault_tick: None,
            paper_certified: None,
            paper_hypotheses_hold: None,
            paper_min_envelope_margin: None,
            sdp_certified: None,
            sdp_hypotheses_hold: None,
            sdp_min_envelope_margin: None,
            certificate_note: None,
            envelope_violation: false,
            panicked: false,
            error: None,
            case_file: None,
            elapsed_s: 0.0,
        }
    }
}

/// A case's name in its TOML file and in errors: `case-00042.toml`.
pub fn case_file_name(index: usize) -> String {
    format!("case-{index:05}.toml")
}

/// Parse a case's text and run it as `host-sim run` would (arm resolved beside the shipped
/// scenarios, i.e. shipped).
fn run_text(name: &str, text: &str) -> Result<(Scenario, plant::arm::Arm, RunOutput), ScenarioError> {
    let file = PathBuf::from(name);
    let s: Scenario = toml::from_str(text).map_err(|source| ScenarioError::Parse { file: file.clone(), source })?;
    let arm = s.load_arm(Path::new(SCENARIOS_DIR))?;
    let run = s.run(&arm, |_| {}).map_err(|e| e.in_file(&file))?;
    Ok((s, arm, run))
}

/// Run one case under `catch_unwind`.
pub fn run_case(case: &Case) -> McRow {
    let start = std::time::Instant::now();
    let mut row = McRow::of_case(case);
    let name = case_file_name(case.index);
    match catch_unwind(AssertUnwindSafe(|| run_text(&name, &case.toml))) {
        Ok(Ok((s, arm, run))) => fill(&mut row, case, &s, &arm, &run),
        Ok(Err(e)) => {
            row.envelope_violation = matches!(e, ScenarioError::Certificate(_));
            row.error = Some(e.to_string());
        }
        Err(panic) => {
            row.panicked = true;
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "non-string panic payload".into());
            row.error = Some(format!("panicked: {what}"));
        }
    }
    if row.failed() {
        row.case_file = Some(format!("cases/{name}"));
    }
    row.elapsed_s = start.elapsed().as_secs_f64();
    row
}

/// The row's figures from a finished run.
fn fill(row: &mut McRow, case: &Case, s: &Scenario, arm: &plant::arm::Arm, run: &RunOutput) {
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    row.max_link_error_rad = max(&run.summary.max_link_error_rad);
    row.rms_link_error_rad = max(&run.summary.rms_link_error_rad);
    row.saturated = run.summary.saturation_time_s.iter().any(|t| *t > 0.0);
    let names = run.trace.joint_names();
    let (mut worst, mut joint) = (0.0_f64, String::new());
    for (j, name) in names.iter().enumerate() {
        let n = arm.joints[j].drive.gear_ratio;
        let link = run.trace.column(Column::Joint(Group::LinkAngle, j));
        let motor = run.trace.column(Column::Joint(Group::MotorAngle, j));
        let d = link.zip(motor).map(|(l, m)| (l - m / n).abs()).fold(0.0, f64::max);
        if d > worst || joint.is_empty() {
            (worst, joint) = (d, name.clone());
        }
    }
    (row.max_deflection_rad, row.max_deflection_joint) = (worst, joint);
    if let Some((t, code, j)) = run.summary.first_fault {
        row.fault_code = Some(code);
        row.fault_joint = names.get(usize::from(j)).cloned();
        row.fault_tick = Some((t * s.controller.sample_rate_hz).round() as u64);
    }
    if let Some(injected) = &run.summary.injected_faults {
        row.sensor_faults =
            injected.events.iter().filter(|e| matches!(e.kind, plant::faults::InjectedKind::Sensor { .. })).count();
        row.first_injection_tick = injected.first_sensor_tick().map(|t| t as u64);
        row.detection_latency_ticks = injected.ticks_until_flagged().map(|t| t as u64);
        row.flagged_in_time = case
            .faults
            .allowed_latency_ticks
            .filter(|_| row.sensor_faults > 0)
            .map(|allowed| row.detection_latency_ticks.is_some_and(|l| l <= allowed));
    }
    row.certificate_note = run.certificate_note.clone();
    if let Some(c) = &run.certificate {
        let certified: Vec<_> = c.variants.iter().filter(|v| v.variant.certificate.certified).collect();
        row.paper_certified = Some(!certified.is_empty());
        row.paper_hypotheses_hold = Some(certified.iter().any(|v| v.check.hypotheses_hold));
        row.paper_min_envelope_margin =
            certified.iter().filter(|v| v.check.hypotheses_hold).map(|v| v.check.min_envelope_margin).reduce(f64::min);
        if let Some(o) = &c.sdp {
            row.sdp_certified = Some(o.certificate.is_some());
            row.sdp_hypotheses_hold = o.check.as_ref().map(|k| k.hypotheses_hold);
            row.sdp_min_envelope_margin = o.check.as_ref().filter(|k| k.hypotheses_hold).map(|k| k.min_envelope_margin);
            if o.certificate.is_none() {
                row.certificate_note = o.note.clone().map(|n| format!("SDP: {n}"));
            }
        }
    }
}

/// What a campaign's shard produced: the rows (in case order) and the failed cases' TOML.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct McResult {
    /// One per case.
    pub rows: Vec<McRow>,
    /// `(file name, TOML)` of every failed case.
    pub failed_cases: Vec<(String, String)>,
}

/// Draw and run `shard`'s cases of `options` in parallel, calling `progress` after each.
/// Drawing errors (a bad arm name) end the campaign; a case's own failure is its row.
pub fn run(options: &Options, shard: Shard, progress: impl Fn() + Sync) -> Result<McResult, MonteCarloError> {
    let indices = shard.select((0..options.runs).collect());
    let results: Vec<Result<(McRow, Case), MonteCarloError>> = indices
        .par_iter()
        .map(|&i| {
            let case = case(options, i)?;
            let row = run_case(&case);
            progress();
            Ok((row, case))
        })
        .collect();
    let mut out = McResult::default();
    for r in results {
        let (row, case) = r?;
        if row.failed() {
            out.failed_cases.push((case_file_name(case.index), case.toml));
        }
        out.rows.push(row);
    }
    Ok(out)
}
