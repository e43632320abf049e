//! Running the sweep's points (in parallel, rayon): one [`SweepRow`] per point, from the run
//! and its best certificates.

use super::error::SweepError;
use super::fit::settling_rate_per_s;
use super::points::SweepPoint;
use crate::controllers::ControllerKind;
use crate::scenario::{ScenarioError, Variant, run_variant_with};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One CSV row: a run and its best certificate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// Scenario.
    pub scenario: String,
    /// Arm.
    pub arm: String,
    /// Controller (its label in the CSV: `rigid`, `FF7`, …).
    #[serde(with = "crate::controllers::by_label")]
    pub controller: ControllerKind,
    /// Speed scale.
    pub speed_scale: f64,
    /// Gravity scale.
    pub gravity_scale: f64,
    /// Largest link error over joints and time, rad.
    pub max_link_error_rad: f64,
    /// Largest per-joint RMS link error, rad.
    pub rms_link_error_rad: f64,
    /// Largest final link error, rad.
    pub final_link_error_rad: f64,
    /// Decay rate of `‖Δθ_l‖` once the reference is at rest (least-squares slope of `−ln‖Δθ_l‖`
    /// over the final hold), 1/s; empty if the error does not decay there (rest error, or the
    /// hold is too short).
    pub settling_rate_per_s: Option<f64>,
    /// Ultimate link error (second half), rad; empty without a certificate.
    pub measured_ultimate_link_error_rad: Option<f64>,
    /// Some joint hit its torque limit during the run.
    pub saturated: bool,
    /// The paper's certificate holds in at least one coordinate system *and* its hypotheses
    /// (no saturation, perturbation bound, region, deflection range) held along this run.
    pub paper_certified: Option<bool>,
    /// Coordinates of the best paper variant.
    pub paper_coordinates: Option<String>,
    /// Its ultimate bound on `‖Δθ_l‖`, rad (infinite when not certified).
    pub paper_bound_rad: Option<f64>,
    /// Its worst condition, and by how many decades it fails.
    pub paper_worst_condition: Option<String>,
    /// Decades of the worst condition.
    pub paper_worst_decades: Option<f64>,
    /// The a-posteriori bound (paper route, V̇_2 along the run), rad.
    pub a_posteriori_bound_rad: Option<f64>,
    /// The SDP certificate was found, verified, *and* its hypotheses held along this run (empty:
    /// not searched).
    pub sdp_certified: Option<bool>,
    /// Its ultimate bound on `‖Δθ_l‖`, rad.
    pub sdp_bound_rad: Option<f64>,
    /// Its decay rate `σ`, 1/s.
    pub sdp_sigma_per_s: Option<f64>,
    /// Seconds for the run and its certificate.
    pub elapsed_s: f64,
    /// `a priori` or `a posteriori` (FF8): the certificate's [`certificate::RunCertificate`]
    /// knowledge label; empty without a certificate (and in CSVs written before the column).
    #[serde(default)]
    pub certificate_basis: Option<String>,
}

/// What a sweep produced: a row per point run, and the points that do not apply (FF1 on an arm
/// with gyroscopic coupling), each with the reason.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SweepResult {
    /// Rows.
    pub rows: Vec<SweepRow>,
    /// Points left out, and why.
    pub skipped: Vec<String>,
}

/// Run every point (in parallel), calling `progress` after each; `sdp` also searches the SDP
/// certificate at every point.
pub fn run(points: &[SweepPoint], sdp: bool, progress: impl Fn() + Sync) -> Result<SweepResult, SweepError> {
    let results: Vec<Result<Outcome, SweepError>> = points
        .par_iter()
        .map(|p| {
            let start = std::time::Instant::now();
            let what = format!("{} {} ×{} g×{}", p.scenario, p.controller.label(), p.speed_scale, p.gravity_scale);
            let variant = Variant { speed_scale: p.speed_scale, gravity_scale: p.gravity_scale, sdp };
            let run = match run_variant_with(&p.scenario, p.controller, &variant, |_| {}) {
                Ok(run) => run,
                Err(ScenarioError::ExactInverse(e)) => {
                    progress();
                    return Ok(Outcome::Skipped(format!("{what}: {e}")));
                }
                Err(e) => return Err(SweepError::Run { what, source: Box::new(e) }),
            };
            let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
            let best = run.certificate.as_ref().and_then(|c| c.best());
            let sdp_outcome = run.certificate.as_ref().and_then(|c| c.sdp.as_ref());
            let sdp_found = sdp_outcome.and_then(|o| o.certificate.as_ref().zip(o.check.as_ref()));
            let row = SweepRow {
                scenario: p.scenario.clone(),
                arm: run.arm.clone(),
                controller: p.controller,
                speed_scale: p.speed_scale,
                gravity_scale: p.gravity_scale,
                max_link_error_rad: max(&run.summary.max_link_error_rad),
                rms_link_error_rad: max(&run.summary.rms_link_error_rad),
                final_link_error_rad: max(&run.summary.final_link_error_rad),
                settling_rate_per_s: settling_rate_per_s(&run.trace),
                measured_ultimate_link_error_rad: best.map(|b| b.check.measured_ultimate_link_error_rad),
                saturated: run.summary.saturation_time_s.iter().any(|t| *t > 0.0),
                paper_certified: run
                    .certificate
                    .as_ref()
                    .map(|c| c.variants.iter().any(|v| v.variant.certificate.certified && v.check.hypotheses_hold)),
                paper_coordinates: best.map(|b| b.variant.certificate.coordinates.clone()),
                paper_bound_rad: best.map(|b| b.variant.certificate.ultimate_link_error_bound_rad),
                paper_worst_condition: best
                    .and_then(|b| b.variant.certificate.worst_condition().map(|w| w.name.to_string())),
                paper_worst_decades: best.and_then(|b| b.variant.certificate.worst_condition().map(|w| w.decades())),
                a_posteriori_bound_rad: best.map(|b| b.check.a_posteriori_link_error_bound_rad),
                sdp_certified: sdp_outcome.map(|_| sdp_found.is_some_and(|(_, k)| k.hypotheses_hold)),
                sdp_bound_rad: sdp_found.map(|(c, _)| c.ultimate_link_error_bound_rad),
                sdp_sigma_per_s: sdp_found.map(|(c, _)| c.sigma_per_s),
                elapsed_s: start.elapsed().as_secs_f64(),
                certificate_basis: run.certificate.as_ref().map(|c| c.knowledge.label().to_string()),
            };
            progress();
            Ok(Outcome::Row(Box::new(row)))
        })
        .collect();
    let mut out = SweepResult::default();
    for r in results {
        match r? {
            Outcome::Row(row) => out.rows.push(*row),
            Outcome::Skipped(why) => out.skipped.push(why),
        }
    }
    Ok(out)
}

/// A point's outcome: its row, or why it does not apply.
enum Outcome {
    Row(Box<SweepRow>),
    Skipped(String),
}

/// Sort rows by scenario, controller label, gravity scale, speed scale (the CSV's order).
pub(crate) fn sort_rows(rows: &mut [SweepRow]) {
    rows.sort_by(|a, b| {
        (&a.scenario, a.controller.label())
            .cmp(&(&b.scenario, b.controller.label()))
            .then(a.gravity_scale.total_cmp(&b.gravity_scale))
            .then(a.speed_scale.total_cmp(&b.speed_scale))
    });
}
