//! The shipped demo: each demo scenario run with the rigid-joint baseline, the cascaded drive
//! loop, FF1 (where it applies), FF7 and FF8, the `f32` controller at its scenario rate, on the
//! full plant built from the arm's URDF, with the SDP certificate wherever it applies (planar
//! chains); its detail tables; and the speed sweep for the certified speed limits, run in the
//! same batch. The first screen is [`super::answer`], the files [`super::demo_report`].

use crate::controllers::ControllerKind;
use crate::controllers::ff1::ExactInverseError;
use crate::output::write_run;
use crate::scenario::{RunOutput, ScenarioError, Variant, run_variant_with};
use crate::studies::sweep::{
    Method, Outcome, SpeedLimit, SweepError, SweepPoint, SweepResult, SweepRow, certified_speed_limits, collect,
    limit_of, outcome_of, variant_of,
};
use plant::arm::Arm;
use rayon::prelude::*;
use std::path::PathBuf;

/// The scenarios the demo runs.
pub const DEMO_SCENARIOS: &[&str] = &["spong1", "planar2", "puma6"];

/// The directory of a demo row's outputs under the demo's output directory.
pub fn run_dir(scenario: &str, controller: ControllerKind) -> String {
    let name = std::path::Path::new(scenario).file_stem().and_then(|s| s.to_str()).unwrap_or(scenario);
    format!("{name}-{}", controller.name())
}

/// One line of the demo table.
#[derive(Clone, Debug, PartialEq)]
pub struct DemoRow {
    /// Scenario.
    pub scenario: String,
    /// Controller.
    pub controller: ControllerKind,
    /// The run.
    pub run: RunOutput,
    /// Why the demo did not search this run's SDP certificate (`None`: searched, or the
    /// controller has no certificate).
    pub sdp_skipped: Option<String>,
}

/// What the demo runs.
#[derive(Clone, Debug, PartialEq)]
pub struct DemoOptions {
    /// Scenarios (shipped names or files).
    pub scenarios: Vec<String>,
    /// Trajectory speed scale.
    pub speed_scale: f64,
    /// Search the SDP certificate wherever it applies ([`sdp_applies`]).
    pub sdp: bool,
    /// Search it at the sweep's points too for every arm it applies to; otherwise only for
    /// single-joint arms (two vertex LMIs: cheap).
    pub sweep_sdp: bool,
    /// Write every run's outputs under this directory (`<scenario>-<controller>/`).
    pub out: Option<PathBuf>,
}

impl Default for DemoOptions {
    fn default() -> Self {
        Self {
            scenarios: DEMO_SCENARIOS.iter().map(|s| s.to_string()).collect(),
            speed_scale: 1.0,
            sdp: true,
            sweep_sdp: false,
            out: None,
        }
    }
}

/// Why the SDP certificate does not apply to `arm`, or `Ok` for a planar chain: every joint
/// axis, mapped into its parent joint's frame by its fixed origin rotation, parallel to the
/// parent's axis (rotating about that axis keeps it, so this holds at every configuration).
/// The SDP's features are the cosines and sines of angle sums, which describe such chains only.
pub fn sdp_applies(arm: &Arm) -> Result<(), String> {
    for pair in arm.joints.windows(2) {
        let r = fw_core::gravity::rpy_to_rotation(pair[1].origin_rpy_rad);
        let a: [f64; 3] = core::array::from_fn(|i| (0..3).map(|k| r[i][k] * pair[1].axis[k]).sum());
        let b = pair[0].axis;
        let cross = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
        let norm = |v: [f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm(cross) > 1e-9 * norm(a) * norm(b) {
            return Err(format!(
                "spatial arm: the SDP certificate covers planar chains only (joint '{}' is not parallel to '{}')",
                pair[1].name, pair[0].name
            ));
        }
    }
    Ok(())
}

/// Per scenario: search the demo row's SDP (`Ok(true)` for the sweep's points too), or why not.
struct SdpPlan(Vec<(String, Result<bool, String>)>);

impl SdpPlan {
    fn new<'a>(options: &DemoOptions, scenarios: impl IntoIterator<Item = &'a str>) -> Result<Self, DemoError> {
        let mut plan: Vec<(String, Result<bool, String>)> = Vec::new();
        for name in scenarios {
            if plan.iter().any(|(s, _)| s == name) {
                continue;
            }
            let decision = if options.sdp {
                let arm = crate::scenario::scenario_arm(name).map_err(DemoError::Run)?;
                sdp_applies(&arm).map(|()| options.sweep_sdp || arm.joint_count() == 1)
            } else {
                Err("SDP certificate not searched (--no-sdp)".to_string())
            };
            plan.push((name.to_string(), decision));
        }
        Ok(Self(plan))
    }

    /// Every scenario [`Self::new`] saw is in the plan.
    fn get(&self, scenario: &str) -> Option<&Result<bool, String>> {
        self.0.iter().find(|(s, _)| s == scenario).map(|(_, d)| d)
    }

    /// The demo row's run searches the SDP.
    fn row(&self, scenario: &str) -> bool {
        self.get(scenario).is_some_and(Result::is_ok)
    }

    /// A sweep point's run searches it.
    fn point(&self, scenario: &str) -> bool {
        matches!(self.get(scenario), Some(Ok(true)))
    }

    /// Why a demo row's SDP is not searched (none for controllers without a certificate).
    fn skipped(&self, scenario: &str, controller: ControllerKind) -> Option<String> {
        let certified = crate::scenario::certificate_policy(controller) == crate::scenario::CertificatePolicy::Section8;
        self.get(scenario).and_then(|d| d.as_ref().err()).filter(|_| certified).cloned()
    }
}

/// What the demo reports while it runs.
#[derive(Debug)]
pub enum DemoEvent<'a> {
    /// A run starts.
    Started {
        /// Scenario.
        scenario: &'a str,
        /// Controller.
        controller: ControllerKind,
    },
    /// Fraction of the current run done.
    Progress(f64),
    /// The current run ended.
    Finished,
    /// FF1 does not apply to this scenario's arm: no row.
    Skipped {
        /// Scenario.
        scenario: &'a str,
        /// Why.
        reason: &'a ExactInverseError,
    },
}

/// Why the demo stopped.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// A run failed.
    #[error("{0}")]
    Run(ScenarioError),
    /// A run's outputs could not be written.
    #[error("{0}")]
    Output(std::io::Error),
    /// A sweep point failed.
    #[error("{0}")]
    Sweep(SweepError),
}

/// Run every scenario with every controller ([`ControllerKind::COMPARED`]); `observe` hears of
/// each run's start, progress and end, and of the FF1 rows skipped.
pub fn run(options: &DemoOptions, mut observe: impl FnMut(DemoEvent<'_>)) -> Result<Vec<DemoRow>, DemoError> {
    let plan = SdpPlan::new(options, options.scenarios.iter().map(String::as_str))?;
    let mut rows = Vec::new();
    for name in &options.scenarios {
        let variant = Variant { speed_scale: options.speed_scale, sdp: plan.row(name), ..Variant::default() };
        for controller in ControllerKind::COMPARED {
            observe(DemoEvent::Started { scenario: name, controller });
            let run = run_variant_with(name, controller, &variant, |f| observe(DemoEvent::Progress(f)));
            observe(DemoEvent::Finished);
            // FF1 is built before the first tick: where it does not apply, say so and go on.
            let run = match run {
                Err(ScenarioError::ExactInverse(reason)) => {
                    observe(DemoEvent::Skipped { scenario: name, reason: &reason });
                    continue;
                }
                other => other.map_err(DemoError::Run)?,
            };
            if let Some(dir) = &options.out {
                write_run(&run, &dir.join(run_dir(name, controller))).map_err(DemoError::Output)?;
            }
            rows.push(DemoRow { scenario: name.clone(), controller, run, sdp_skipped: plan.skipped(name, controller) });
        }
    }
    Ok(rows)
}

/// What [`run_with_sweep`] produced.
#[derive(Clone, Debug, Default)]
pub struct DemoRuns {
    /// The demo's rows, as [`run`] gives them.
    pub rows: Vec<DemoRow>,
    /// The demo's FF1 rows left out: scenario, and why FF1 does not apply.
    pub skipped: Vec<(String, ExactInverseError)>,
    /// The sweep's rows and skipped points, as [`crate::studies::sweep::run`] gives them.
    pub sweep: SweepResult,
}

/// One distinct run of [`run_with_sweep`]: a demo row's, a sweep point's, or both.
struct Job {
    scenario: String,
    controller: ControllerKind,
    variant: Variant,
    /// A demo row needs this run.
    demo: bool,
    /// The sweep point (index) this run is.
    point: Option<usize>,
}

/// The demo's runs ([`run`]) and the sweep's `points` together, in parallel (rayon) and each
/// distinct run once: a demo row whose run is also a sweep point (same scenario, controller,
/// speed, gravity and SDP setting) shares it. Runs are deterministic, so every row and every
/// sweep row is the one [`run`] and [`crate::studies::sweep::run`] give, in the same order (a
/// sweep row's `elapsed_s` is its run's). `done` hears of each run finished, of how many.
pub fn run_with_sweep(
    options: &DemoOptions,
    points: &[SweepPoint],
    done: impl Fn(usize) + Sync,
) -> Result<DemoRuns, DemoError> {
    let scenarios = options.scenarios.iter().map(String::as_str).chain(points.iter().map(|p| p.scenario.as_str()));
    let plan = SdpPlan::new(options, scenarios)?;
    let mut jobs: Vec<Job> = Vec::new();
    for name in &options.scenarios {
        let variant = Variant { speed_scale: options.speed_scale, sdp: plan.row(name), ..Variant::default() };
        for controller in ControllerKind::COMPARED {
            jobs.push(Job { scenario: name.clone(), controller, variant, demo: true, point: None });
        }
    }
    for (i, p) in points.iter().enumerate() {
        let v = variant_of(p, plan.point(&p.scenario));
        match jobs.iter_mut().find(|j| j.scenario == p.scenario && j.controller == p.controller && j.variant == v) {
            Some(shared) if shared.point.is_none() => shared.point = Some(i),
            _ => jobs.push(Job {
                scenario: p.scenario.clone(),
                controller: p.controller,
                variant: v,
                demo: false,
                point: Some(i),
            }),
        }
    }
    let total = jobs.len();
    // The costliest (certified, many-joint) runs are not known here; rayon's work stealing
    // balances the rest. A sweep point's run is reduced to its row at once (traces are large).
    type JobResult = (Option<Result<RunOutput, ScenarioError>>, Option<(usize, Result<Outcome, SweepError>)>);
    let results: Vec<JobResult> = jobs
        .par_iter()
        .map(|job| {
            let start = std::time::Instant::now();
            let run = run_variant_with(&job.scenario, job.controller, &job.variant, |_| {});
            let elapsed_s = start.elapsed().as_secs_f64();
            let outcome = job.point.and_then(|i| {
                let p = &points[i];
                match &run {
                    Ok(r) => Some((i, outcome_of(p, Ok(r), elapsed_s))),
                    Err(ScenarioError::ExactInverse(e)) => {
                        Some((i, outcome_of(p, Err(ScenarioError::ExactInverse(*e)), elapsed_s)))
                    }
                    // Another error: the demo row reports it (first, as before), or, for a
                    // sweep-only run, the sweep (below).
                    Err(_) => None,
                }
            });
            let (demo, outcome) = match (job.demo, outcome, run) {
                (true, outcome, run) => (Some(run), outcome),
                (false, None, Err(e)) => (None, job.point.map(|i| (i, outcome_of(&points[i], Err(e), elapsed_s)))),
                (false, outcome, _) => (None, outcome),
            };
            done(total);
            (demo, outcome)
        })
        .collect();
    let mut out = DemoRuns::default();
    let mut outcomes: Vec<Option<Result<Outcome, SweepError>>> = (0..points.len()).map(|_| None).collect();
    for (job, (demo, outcome)) in jobs.iter().zip(results) {
        if let Some((i, o)) = outcome {
            outcomes[i] = Some(o);
        }
        let Some(run) = demo else { continue };
        let run = match run {
            Err(ScenarioError::ExactInverse(reason)) => {
                out.skipped.push((job.scenario.clone(), reason));
                continue;
            }
            other => other.map_err(DemoError::Run)?,
        };
        if let Some(dir) = &options.out {
            write_run(&run, &dir.join(run_dir(&job.scenario, job.controller))).map_err(DemoError::Output)?;
        }
        let sdp_skipped = plan.skipped(&job.scenario, job.controller);
        out.rows.push(DemoRow { scenario: job.scenario.clone(), controller: job.controller, run, sdp_skipped });
    }
    // Every point has its outcome: a shared run's error stopped the demo above.
    out.sweep = collect(outcomes.into_iter().flatten()).map_err(DemoError::Sweep)?;
    Ok(out)
}

/// Format the demo table.
pub fn table(rows: &[DemoRow]) -> String {
    let mut out = format!(
        "{:<9} {:<6} {:>13} {:>12} {:>13} {:>10} {:>8}\n",
        "arm", "ff", "max |e| mrad", "rms e mrad", "final e mrad", "max |u| N·m", "sat s"
    );
    for r in rows {
        let s = &r.run.summary;
        let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        out += &format!(
            "{:<9} {:<6} {:>13.3} {:>12.3} {:>13.4} {:>10.3} {:>8.3}{}\n",
            r.scenario,
            r.controller.label(),
            1e3 * max(&s.max_link_error_rad),
            1e3 * max(&s.rms_link_error_rad),
            1e3 * max(&s.final_link_error_rad),
            max(&s.max_torque_nm),
            max(&s.saturation_time_s),
            s.first_fault.map_or(String::new(), |(t, code, joint)| format!("  fault {code} joint {joint} at {t:.3} s")),
        );
    }
    out
}

/// The certificate table of the demo rows: one line per coordinate system, plus what the
/// certificate assumes; with a sweep, each line also gets its method's certified speed limit.
pub fn certificate_table(rows: &[DemoRow], sweep: Option<&[SweepRow]>) -> String {
    let limits = sweep.map(|s| (certified_speed_limits(s, Method::Paper), certified_speed_limits(s, Method::Sdp)));
    let shown = |all: &[SpeedLimit], scenario: &str, controller: ControllerKind| {
        limit_of(all, scenario, controller)
            .map_or("-".to_string(), |l| l.speed_scale.map_or("none".into(), |v| format!("×{v}")))
    };
    let mut out = certificate::report::header();
    for r in rows {
        match (&r.run.certificate, &r.run.certificate_note) {
            (Some(c), _) => {
                let speed_limits = match &limits {
                    Some((paper, sdp)) => certificate::report::SpeedLimits {
                        paper: shown(paper, &r.scenario, r.controller),
                        sdp: shown(sdp, &r.scenario, r.controller),
                    },
                    None => certificate::report::SpeedLimits::unknown(),
                };
                out += &certificate::report::lines_with_limits(&r.scenario, c, &speed_limits)
            }
            (None, note) => {
                out += &format!("{:<9} {:<6} {}\n", r.scenario, r.controller.label(), note.as_deref().unwrap_or("-"))
            }
        }
    }
    out += &certificate::report::assumptions(rows.iter().filter_map(|r| r.run.certificate.as_ref()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sdp_applies_to_planar_chains_only() {
        let planar = plant::testing::planar2(plant::arm::RotorMounting::PrecedingLink);
        assert_eq!(sdp_applies(&planar), Ok(()));
        // A joint origin turned a quarter turn about x: its axis (y before) now lies along z.
        let mut turned = planar.clone();
        turned.joints[1].origin_rpy_rad = [std::f64::consts::FRAC_PI_2, 0.0, 0.0];
        let why = sdp_applies(&turned).unwrap_err();
        assert!(why.starts_with("spatial arm: the SDP certificate covers planar chains only"), "{why}");
        // The same turn undone by the joint's own axis keeps the chain planar.
        let a = planar.joints[1].axis;
        turned.joints[1].axis = [a[0], a[2], -a[1]];
        assert_eq!(sdp_applies(&turned), Ok(()), "{:?}", planar.joints[1].axis);
        // The shipped arms: spong1 and planar2 planar, puma6 spatial.
        for (scenario, planar) in [("spong1", true), ("planar2", true), ("puma6", false)] {
            let arm = crate::scenario::scenario_arm(scenario).unwrap();
            assert_eq!(sdp_applies(&arm).is_ok(), planar, "{scenario}");
        }
    }
}
