//! Section 8 made a number: Lagrange-stability certificates of fw-core's controller for a
//! concrete arm, gains and trajectory, and their check along simulated runs (docs/DESIGN.md
//! places this crate; docs/certificate.md is the user's guide).
//!
//! [`certify_run`] takes a finished run and returns its [`RunCertificate`]: the paper's
//! certificate in several coordinate systems, optionally the SDP certificate, each checked along
//! the run.
//!
//! - [`paper`]: the paper's certificate, Proposition 8.1 with 8.1's robustness argument and
//!   8.3.1's bounds: its constants, `V_1`, the proposition, the coordinate search, the run check.
//! - [`sdp`]: a matrix-weighted Lyapunov certificate found by semidefinite programming (Clarabel)
//!   and verified exactly, and its run check.
//! - [`error_system`]: the error equation and the exact variation `e` of a feedforward (both
//!   certificates).
//! - [`coordinates`]: constant diagonal changes of coordinates (motor side, link side, scaled).
//! - [`ticks`]: what both run checks need of each tick of a run, computed once.
//! - [`trig`]: a serial revolute chain's `M`, its derivatives, Christoffel slices and gravity as
//!   exact trigonometric polynomials with derived sup and Lipschitz bounds (no certificate uses
//!   it yet: the groundwork for spatial arms).
//! - [`envelope`]: the named tolerance of the envelope comparison both run checks use.
//! - [`report`]: the certificate table `host-sim demo` prints.
//!
//! What it assumes, stated in every report: the paper's certificate, the continuous-time loop
//! (the firmware is sampled at the run's tick rate, the controller's `sample_period_s`, checked
//! against the trace; its run check evaluates the hypotheses at the ticks); the SDP
//! certificate, the sampled loop of the run's [`LoopModel`] ([`sampled`]; checked at the
//! substeps with [`certify_run_substeps`]); exact plant parameters (the controller's model is the
//! plant's: [`error_system::model_mismatch`] refuses otherwise), configuration suprema from a
//! sampled grid (so the paper certificate's verdict is an estimate), static `K_v`, no torque
//! saturation, spring deflections inside the range the spring bounds cover. FF8's certificates
//! are a posteriori ([`paper::constants::Knowledge`], the one label every printer shows).

pub mod coordinates;
pub mod envelope;
pub mod error_system;
mod options;
pub mod paper;
pub mod report;
pub mod sampled;
pub mod sdp;
#[cfg(test)]
mod soundness_tests;
#[doc(hidden)]
pub mod testing;
pub mod ticks;
pub mod trig;

pub use options::Options;

use error_system::{Desired, DesiredSamples, ErrorSystem};
use paper::constants::Knowledge;
use paper::lyapunov::InitialV;
use paper::{Variant, paper_variants};
pub use sampled::{LoopModel, LoopScalar};

/// A certificate variant with its check along the run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CheckedVariant {
    /// The certificate.
    pub variant: Variant,
    /// Its check.
    pub check: paper::check::RunCheck,
}

/// The certificates of a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunCertificate {
    /// Feedforward.
    pub feedforward: error_system::FeedforwardKind,
    /// A priori (FF7, rigid) or a posteriori (FF8) trajectory bounds: the one value every
    /// printer labels the run's certificates with ([`Knowledge::label`]).
    pub knowledge: Knowledge,
    /// The controller's sample period the run ticked at, s (checked against the trace).
    pub sample_period_s: f64,
    /// One per coordinate system.
    pub variants: Vec<CheckedVariant>,
    /// The SDP certificate and its check, when requested.
    pub sdp: Option<SdpOutcome>,
    /// Every-`stride`-th tick was checked.
    pub check_stride: usize,
    /// Seconds spent (constants, search, check).
    pub elapsed_s: f64,
}

impl RunCertificate {
    /// The variant with the best result (certified with the smallest bound, else the closest).
    pub fn best(&self) -> Option<&CheckedVariant> {
        self.variants.iter().min_by(|a, b| {
            let key = |v: &CheckedVariant| v.variant.certificate.score();
            key(a).partial_cmp(&key(b)).unwrap_or(std::cmp::Ordering::Equal)
        })
    }
}

/// The SDP certificate of a run: found and checked, or why not.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SdpOutcome {
    /// The verified certificate.
    pub certificate: Option<sdp::SdpCertificate>,
    /// Its check along the run.
    pub check: Option<sdp::SdpRunCheck>,
    /// Why there is none.
    pub note: Option<String>,
}

/// Why a run has no certificate report, or why its check failed.
#[derive(Clone, Debug, PartialEq)]
pub enum CertifyError {
    /// The configuration is outside Proposition 8.1.
    NotApplicable(error_system::NotApplicable),
    /// A certified run crossed its envelope: a bug.
    Envelope(paper::check::EnvelopeViolated),
    /// An SDP-certified run crossed its envelope: a bug.
    SdpEnvelope(sdp::SdpEnvelopeViolated),
}

impl std::fmt::Display for CertifyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NotApplicable(e) => write!(f, "no certificate: {e}"),
            Self::Envelope(e) => e.fmt(f),
            Self::SdpEnvelope(e) => e.fmt(f),
        }
    }
}
impl std::error::Error for CertifyError {}

/// Certify a finished run in every coordinate system and check each along the trace.
pub fn certify_run<const M: usize>(
    plant: &plant::plant::Plant<M>,
    config: &fw_core::Config<M>,
    trace: &[plant::closed_loop::TraceRow<M>],
    loop_model: &LoopModel<M>,
    options: &Options,
) -> Result<RunCertificate, CertifyError> {
    certify_run_substeps(plant, config, trace, &[], loop_model, options)
}

/// [`certify_run`] whose SDP check also runs at the integrator's substeps `substeps` (from
/// [`plant::closed_loop::run_substeps`]), with the held torque: between the ticks.
pub fn certify_run_substeps<const M: usize>(
    plant: &plant::plant::Plant<M>,
    config: &fw_core::Config<M>,
    trace: &[plant::closed_loop::TraceRow<M>],
    substeps: &[plant::closed_loop::TraceRow<M>],
    loop_model: &LoopModel<M>,
    options: &Options,
) -> Result<RunCertificate, CertifyError> {
    let start = std::time::Instant::now();
    let mut system = ErrorSystem::new(plant, config).map_err(CertifyError::NotApplicable)?;
    if let (Some(first), Some(last)) = (trace.first(), trace.last())
        && trace.len() > 1
    {
        let trace_s = (last.time_s - first.time_s) / (trace.len() - 1) as f64;
        if (trace_s - system.sample_period_s).abs() > 1e-9 * system.sample_period_s {
            return Err(CertifyError::NotApplicable(error_system::NotApplicable::SamplePeriodMismatch {
                config_s: system.sample_period_s,
                trace_s,
            }));
        }
    }
    let stride = if M <= 2 { 1 } else { 10 };
    let ticks = ticks::ticks(&mut system, trace, stride);
    let knowledge = Knowledge::of(system.kind);
    let samples: Vec<Desired> = ticks.iter().map(|t| t.desired.clone()).collect();
    let step_s = loop_model.sample_period_s * stride as f64;
    // FF7 and the rigid baseline: θ_d is a function of the reference, whose derivative bounds are
    // proven, so the suprema between the ticks are too (a priori). FF8 reads the measured state.
    let desired = match (&loop_model.reference_rates, knowledge) {
        (Some(rates), Knowledge::APriori) => DesiredSamples::with_rates(samples, step_s, rates),
        _ => DesiredSamples::sampled(samples, step_s),
    };
    let initial = ticks.first().map_or(InitialV::ZERO, |t| t.initial_v(&system.p, &system.dv));
    let variants = paper_variants(&system, &desired, knowledge, &initial, options);
    let mut checked = Vec::with_capacity(variants.len());
    for variant in variants {
        let check = paper::check::check_run(
            &system.p,
            &system.dv,
            &variant.certificate,
            &variant.coordinates,
            &variant.constants.configuration.deflection_range_rad,
            &ticks,
        )
        .map_err(CertifyError::Envelope)?;
        checked.push(CheckedVariant { variant, check });
    }
    let sdp = if options.sdp {
        let initial = ticks.first().map(sdp::SdpInitial::at);
        let certified = match (initial, loop_model.sampled_data()) {
            (Some(i), Ok(sampled)) => {
                Some(sdp::certify_a_priori(&system, &desired, &sampled, &i, &sdp::SdpOptions::default()))
            }
            (Some(_), Err(noisy)) => Some(Err(sdp::SdpError::Unsupported(noisy.to_string()))),
            (None, _) => None,
        };
        Some(match certified {
            Some(Ok(c)) => {
                let fine = if substeps.is_empty() {
                    None
                } else {
                    let (rows, held) = ticks::merged_with_hold(trace, substeps);
                    Some(ticks::with_hold(ticks::ticks(&mut system, &rows, 1), &held))
                };
                let rows = fine.as_deref().unwrap_or(&ticks);
                let check = sdp::check_sdp_run(&system, &c, rows).map_err(CertifyError::SdpEnvelope)?;
                SdpOutcome { certificate: Some(c), check: Some(check), note: None }
            }
            Some(Err(e)) => SdpOutcome { certificate: None, check: None, note: Some(e.to_string()) },
            None => SdpOutcome { certificate: None, check: None, note: Some("empty run".into()) },
        })
    } else {
        None
    };
    Ok(RunCertificate {
        feedforward: system.kind,
        knowledge,
        sample_period_s: system.sample_period_s,
        variants: checked,
        sdp,
        check_stride: stride,
        elapsed_s: start.elapsed().as_secs_f64(),
    })
}
