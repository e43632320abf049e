//! `host-sim tune`: gains chosen by the SDP certificate (issue 13 item 4).
//!
//! **Search.** The scenario's hand-set `K_p`, `K_v` (static `C_v` only: the SDP certificate's) are
//! scaled by common factors `(f_p, f_v)`, every joint alike, on a log grid ([`TuneOptions::factors`],
//! the hand-set gains at `(1, 1)` among them), then, around the best point, on the grid of half the
//! log step ([`TuneOptions::refine`]). Each candidate is built exactly as a run would be (the
//! scenario's validation and fw-core's: Assumption 6.1, limits) and certified **a priori** by
//! [`certificate::sdp::certify_a_priori`] on the loop as the scenario models it (period, delay,
//! quantization, scalar), from rest with zero error at the trajectory's start — no run.
//!
//! **Ranking**, by tiers, then by the certified ultimate bound on `‖Δθ_l‖` within the best
//! non-empty tier ([`Tier`]): *a priori* (every hypothesis derived, saturation included), then
//! *within the torque limits* (saturation proven absent on the certified set,
//! `|u_i| ≤ sup|u_ff,i| + K_pE_i + K_vΓ_i + δ̄_i ≤` the drive limit, some other hypothesis stated),
//! then any certificate. A certificate below the first tier rests on stated hypotheses (its basis
//! names them) that only a run of the chosen gains can check: no run is made here. Since the
//! hand-set gains are a candidate, the chosen bound is never larger than theirs within the same
//! tier. FF8's certificate reads the run's measured state (a posteriori): not tuned here.

use crate::controllers::ControllerKind;
use crate::scenario::{Experiment, Scenario, ScenarioError, loop_model};
use certificate::error_system::{ErrorSystem, desired_along};
use certificate::sdp::{SdpCertificate, SdpInitial, SdpOptions, certify_a_priori};
use fw_core::VelocityFeedbackSpec;
use plant::arm::Arm;
use rayon::prelude::*;

/// The search grid.
#[derive(Clone, Debug, PartialEq)]
pub struct TuneOptions {
    /// Common factors on the hand-set `K_p` and `K_v` (each pair is a candidate); must contain 1.
    pub factors: Vec<f64>,
    /// One refinement round around the best point at half the grid's log step.
    pub refine: bool,
    /// The SDP search (default: [`SdpOptions::default`]).
    pub sdp: SdpOptions,
}

impl Default for TuneOptions {
    fn default() -> Self {
        Self { factors: vec![0.25, 0.5, 1.0, 2.0, 4.0], refine: true, sdp: SdpOptions::default() }
    }
}

/// How much of a candidate's certificate is derived (module docs), best first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Tier {
    /// Every hypothesis derived from the reference and the model.
    APriori,
    /// Saturation proven absent; some other hypothesis stated.
    WithinTorqueLimits,
    /// Saturation (and perhaps more) stated.
    Hypotheses,
}

impl Tier {
    /// In words, for the report.
    pub fn describe(self) -> &'static str {
        match self {
            Tier::APriori => "a priori: every hypothesis derived, saturation proven absent",
            Tier::WithinTorqueLimits => {
                "within the torque limits (saturation proven absent), other hypotheses stated: run the chosen gains to \
                 check them"
            }
            Tier::Hypotheses => {
                "no candidate proves saturation absent: chosen among the certified ones; its stated hypotheses \
                 (basis) hold only if a run of the chosen gains shows them"
            }
        }
    }
}

/// One candidate's gains and its certificate (or why none).
#[derive(Clone, Debug)]
pub struct Candidate {
    /// `(f_p, f_v)`.
    pub factors: (f64, f64),
    /// `K_p` per joint, N·m/rad.
    pub position_gain_nm_per_rad: Vec<f64>,
    /// `K_v` per joint, N·m·s/rad.
    pub velocity_gain_nm_s_per_rad: Vec<f64>,
    /// The certificate, or why there is none (invalid gains, not certified).
    pub certificate: Result<SdpCertificate, String>,
}

impl Candidate {
    /// The certified ultimate bound on `‖Δθ_l‖`, rad.
    pub fn bound_rad(&self) -> Option<f64> {
        self.certificate.as_ref().ok().map(|c| c.ultimate_link_error_bound_rad)
    }

    /// Certified with saturation proven absent.
    pub fn within_torque_limits(&self) -> bool {
        self.certificate.as_ref().is_ok_and(|c| c.saturation_proven_absent)
    }

    /// The ranking tier (module docs); `None` when not certified.
    pub fn tier(&self) -> Option<Tier> {
        let c = self.certificate.as_ref().ok()?;
        Some(if c.basis_reasons().is_empty() {
            Tier::APriori
        } else if c.saturation_proven_absent {
            Tier::WithinTorqueLimits
        } else {
            Tier::Hypotheses
        })
    }

    /// The gains as a scenario's `[controller]` lines.
    pub fn scenario_fragment(&self) -> String {
        let kp: Vec<String> = self.position_gain_nm_per_rad.iter().map(|k| format!("{k:e}")).collect();
        let kv: Vec<String> = self
            .velocity_gain_nm_s_per_rad
            .iter()
            .map(|k| format!("{{ type = \"static\", gain_nm_s_per_rad = {k:e} }}"))
            .collect();
        format!(
            "[controller]\nposition_gain_nm_per_rad = [{}]\nvelocity_feedback = [{}]\n",
            kp.join(", "),
            kv.join(", ")
        )
    }
}

/// What [`tune`] found.
#[derive(Clone, Debug)]
pub struct TuneReport {
    /// The arm's name.
    pub arm: String,
    /// The controller tuned.
    pub controller: ControllerKind,
    /// Every candidate, the hand-set gains first.
    pub candidates: Vec<Candidate>,
    /// Index of the chosen candidate in `candidates`.
    pub best: Option<usize>,
    /// The drives' torque limits, N·m (motor side).
    pub torque_limit_nm: Vec<f64>,
}

impl TuneReport {
    /// The hand-set gains' candidate.
    pub fn hand_set(&self) -> &Candidate {
        &self.candidates[0]
    }

    /// The chosen candidate.
    pub fn chosen(&self) -> Option<&Candidate> {
        self.best.map(|i| &self.candidates[i])
    }

    /// The table, the chosen gains as a scenario fragment, and what the choice means.
    pub fn render(&self) -> String {
        let mut out = format!(
            "tune {} {}: {} candidates (K_p, K_v = the hand-set gains × f_p, f_v), each certified without a run on the \
             sampled loop from rest (the basis says what a certificate still assumes)\n",
            self.arm,
            self.controller.label(),
            self.candidates.len()
        );
        out.push_str(&format!(
            "{:>7} {:>7}  {:>12}  {:<34} {:<26} {}\n",
            "f_p", "f_v", "bound [rad]", "per joint [rad]", "basis", "torque bound / limit [N·m]"
        ));
        for (i, c) in self.candidates.iter().enumerate() {
            let mark = if Some(i) == self.best {
                " ← chosen"
            } else if i == 0 {
                " (hand-set)"
            } else {
                ""
            };
            match &c.certificate {
                Ok(cert) => {
                    let joints: Vec<String> =
                        cert.ultimate_joint_error_bound_rad.iter().map(|b| format!("{b:.3e}")).collect();
                    let torque: Vec<String> = cert
                        .torque_bound_nm
                        .iter()
                        .zip(&self.torque_limit_nm)
                        .map(|(t, l)| format!("{t:.3}/{l:.3}"))
                        .collect();
                    out.push_str(&format!(
                        "{:>7.3} {:>7.3}  {:>12.4e}  {:<34} {:<26} {}{mark}\n",
                        c.factors.0,
                        c.factors.1,
                        cert.ultimate_link_error_bound_rad,
                        joints.join(" "),
                        cert.basis_label(),
                        torque.join(" "),
                    ));
                }
                Err(why) => out.push_str(&format!(
                    "{:>7.3} {:>7.3}  {:>12}  not certified: {}{mark}\n",
                    c.factors.0,
                    c.factors.1,
                    "-",
                    why.chars().take(110).collect::<String>()
                )),
            }
        }
        match self.chosen() {
            Some(c) => {
                let class = c.tier().map_or("", Tier::describe);
                out.push_str(&format!("\nchosen: f_p = {:.4}, f_v = {:.4}, {class}\n", c.factors.0, c.factors.1));
                if let (Some(b), Some(h)) = (c.bound_rad(), self.hand_set().bound_rad()) {
                    out.push_str(&format!(
                        "certified bound {b:.4e} rad against the hand-set gains' {h:.4e} rad (×{:.2})\n",
                        b / h
                    ));
                }
                out.push_str(&c.scenario_fragment());
            }
            None => out.push_str("\nno candidate was certified\n"),
        }
        out
    }
}

/// Why `tune` did not search.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// The scenario (with its hand-set gains) does not build.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// What the search does not cover.
    #[error("tune: {0}")]
    Unsupported(String),
}

/// Tune `scenario` on `arm` (module docs); `speed_scale` multiplies the trajectory's speed first.
pub fn tune(scenario: &Scenario, arm: &Arm, speed_scale: f64, options: &TuneOptions) -> Result<TuneReport, TuneError> {
    let n = arm.joint_count();
    plant::with_joint_count!(
        n,
        Err(ScenarioError::from(crate::scenario::FieldError::JointCount(n)).into()),
        tune_joints(scenario, arm, speed_scale, options)
    )
}

fn tune_joints<const M: usize>(
    scenario: &Scenario,
    arm: &Arm,
    speed_scale: f64,
    options: &TuneOptions,
) -> Result<TuneReport, TuneError> {
    let mut base = scenario.clone();
    base.trajectory.scale_speed(speed_scale);
    // Build once: the hand-set scenario must be valid as it stands.
    let experiment = base.build::<M>(arm)?;
    let controller = experiment.controller;
    if !matches!(controller, ControllerKind::Ff7 | ControllerKind::Rigid) {
        return Err(TuneError::Unsupported(format!(
            "{}: only FF7 and the rigid baseline are certified a priori (FF8's certificate reads the run)",
            controller.label()
        )));
    }
    let kp0 = base.controller.position_gain_nm_per_rad.clone();
    let kv0: Vec<f64> = base
        .controller
        .velocity_feedback
        .iter()
        .map(|v| match v {
            VelocityFeedbackSpec::Static { gain_nm_s_per_rad } => Ok(*gain_nm_s_per_rad),
            _ => Err(TuneError::Unsupported("the SDP certificate covers a static K_v only".into())),
        })
        .collect::<Result<_, _>>()?;
    if !options.factors.contains(&1.0) || options.factors.iter().any(|f| !(f.is_finite() && *f > 0.0)) {
        return Err(TuneError::Unsupported(
            "the factors must be finite, > 0 and contain 1 (the hand-set gains)".into(),
        ));
    }
    let candidate = |fp: f64, fv: f64| -> Candidate {
        let kp: Vec<f64> = kp0.iter().map(|k| k * fp).collect();
        let kv: Vec<f64> = kv0.iter().map(|k| k * fv).collect();
        let mut s = base.clone();
        s.controller.position_gain_nm_per_rad = kp.clone();
        s.controller.velocity_feedback =
            kv.iter().map(|&k| VelocityFeedbackSpec::Static { gain_nm_s_per_rad: k }).collect();
        let certificate =
            s.build::<M>(arm).map_err(|e| e.to_string()).and_then(|e| certify_experiment(&e, &options.sdp));
        Candidate { factors: (fp, fv), position_gain_nm_per_rad: kp, velocity_gain_nm_s_per_rad: kv, certificate }
    };
    let mut grid: Vec<(f64, f64)> = vec![(1.0, 1.0)];
    for &fp in &options.factors {
        for &fv in &options.factors {
            if (fp, fv) != (1.0, 1.0) {
                grid.push((fp, fv));
            }
        }
    }
    let mut candidates: Vec<Candidate> = grid.par_iter().map(|&(fp, fv)| candidate(fp, fv)).collect();
    if options.refine
        && let Some(b) = best_of(&candidates)
    {
        let (fp, fv) = candidates[b].factors;
        let step = log_step(&options.factors).sqrt();
        let around: Vec<(f64, f64)> = [1.0 / step, 1.0, step]
            .iter()
            .flat_map(|a| [1.0 / step, 1.0, step].map(|b| (fp * a, fv * b)))
            .filter(|p| !candidates.iter().any(|c| close(c.factors, *p)))
            .collect();
        candidates.extend(around.par_iter().map(|&(a, b)| candidate(a, b)).collect::<Vec<_>>());
    }
    let best = best_of(&candidates);
    let torque_limit_nm = experiment.config.limits.torque_limit_nm.to_vec();
    Ok(TuneReport { arm: arm.name.clone(), controller, candidates, best, torque_limit_nm })
}

/// The SDP certificate of `experiment` a priori: its desired state at the controller's period, its
/// loop model, from rest with zero error.
pub fn certify_experiment<const M: usize>(
    experiment: &Experiment<M>,
    options: &SdpOptions,
) -> Result<SdpCertificate, String> {
    let mut system = ErrorSystem::new(&experiment.plant, &experiment.config).map_err(|e| e.to_string())?;
    let desired = desired_along(&mut system, &experiment.trajectory, experiment.timing.sample_period_s);
    let sampled = loop_model(experiment).sampled_data().map_err(|e| e.to_string())?;
    let start = desired.first().ok_or("empty trajectory")?.angle.clone();
    certify_a_priori(&system, &desired, &sampled, &SdpInitial::zero(start), options).map_err(|e| e.to_string())
}

/// The best candidate (module docs: the best tier, then the smallest bound).
fn best_of(candidates: &[Candidate]) -> Option<usize> {
    candidates
        .iter()
        .enumerate()
        .filter_map(|(i, c)| Some((i, c.tier()?, c.bound_rad()?)))
        .min_by(|a, b| a.1.cmp(&b.1).then(a.2.total_cmp(&b.2)))
        .map(|(i, _, _)| i)
}

fn log_step(factors: &[f64]) -> f64 {
    let mut f = factors.to_vec();
    f.sort_by(f64::total_cmp);
    f.windows(2).map(|w| w[1] / w[0]).fold(f64::INFINITY, f64::min).clamp(1.0 + 1e-6, 4.0)
}

fn close(a: (f64, f64), b: (f64, f64)) -> bool {
    (a.0 / b.0 - 1.0).abs() < 1e-9 && (a.1 / b.1 - 1.0).abs() < 1e-9
}
