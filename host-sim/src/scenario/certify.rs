//! The certificate policy: which certificate applies to which controller, in one place.

use super::build::Experiment;
use super::error::ScenarioError;
use super::schema::CertificateSection;
use crate::controllers::ControllerKind;
use certificate::{CertifyError, RunCertificate};
use plant::closed_loop::TraceRow;

/// What certifies a controller's runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CertificatePolicy {
    /// The Section 8 certificate (Proposition 8.1, and the SDP one when asked for), computed
    /// for the run's configuration and trajectory and checked along its trace: fw-core's
    /// controller with the rigid reference, FF7 or FF8.
    Section8,
    /// None, and why.
    NotApplicable(&'static str),
}

/// The certificate policy of `kind`.
pub fn certificate_policy(kind: ControllerKind) -> CertificatePolicy {
    match kind {
        ControllerKind::Rigid | ControllerKind::Ff7 | ControllerKind::Ff8 => CertificatePolicy::Section8,
        ControllerKind::Cascaded => {
            CertificatePolicy::NotApplicable("the cascaded baseline is not the paper's controller: no certificate")
        }
        ControllerKind::Ff1 => CertificatePolicy::NotApplicable(
            "FF1 is the exact-inverse reference (e = 0 but for sampling): no certificate computed",
        ),
    }
}

/// The run's certificates as `section` asks and the policy allows, or why there are none. A
/// certified run that crosses its envelope is an error (a bug in the certificate). No
/// certificate accounts for injected faults (sensors, parameter error, actuator limit) or for a
/// latched controller fault (the law stopped): such runs are "not certified", with the reason.
pub(crate) fn certify<const M: usize>(
    experiment: &Experiment<M>,
    trace: &[TraceRow<M>],
    section: &CertificateSection,
) -> Result<(Option<RunCertificate>, Option<String>), ScenarioError> {
    if let CertificatePolicy::NotApplicable(why) = certificate_policy(experiment.controller) {
        return Ok((None, Some(why.into())));
    }
    if let Some(faults) = experiment.faults.as_ref().filter(|f| f.plan.injects_anything()) {
        let kinds = faults.plan.kinds().join(", ");
        return Ok((None, Some(format!("not certified: faults injected ({kinds}); no certificate accounts for them"))));
    }
    if !section.enabled {
        return Ok((None, Some("certificate disabled in the scenario".into())));
    }
    if let Some(row) = trace.iter().find(|r| r.fault_code != 0) {
        let (t, code) = (row.time_s, row.fault_code);
        return Ok((
            None,
            Some(format!("not certified: controller fault {code} latched at t = {t} s (the law stopped)")),
        ));
    }
    let mut options = certificate::Options::for_joints(M);
    if let Some(p) = section.points_per_joint {
        options.points_per_joint = p.max(1);
    }
    if !section.search_scaling {
        options.scaling_search_rounds = 0;
    }
    options.sdp = section.sdp;
    let loop_model = loop_model(experiment);
    match certificate::certify_run(&experiment.plant, &experiment.config, trace, &loop_model, &options) {
        Ok(c) => Ok((Some(c), None)),
        Err(e @ (CertifyError::Envelope(_) | CertifyError::SdpEnvelope(_))) => Err(ScenarioError::Certificate(e)),
        Err(e) => Ok((None, Some(e.to_string()))),
    }
}

/// The digital loop of `experiment` as the certificate models it (one source: the scenario).
pub fn loop_model<const M: usize>(experiment: &Experiment<M>) -> certificate::LoopModel<M> {
    use super::schema::ScalarName;
    let scalar = match experiment.scalar {
        ScalarName::F32 => certificate::LoopScalar::F32,
        ScalarName::F64 => certificate::LoopScalar::F64,
        ScalarName::I32F32 => certificate::LoopScalar::Fixed { lsb: 2f64.powi(-32) },
        ScalarName::I16F16 => certificate::LoopScalar::Fixed { lsb: 2f64.powi(-16) },
    };
    certificate::LoopModel::new(
        &experiment.plant,
        &experiment.sensors,
        experiment.timing.sample_period_s,
        scalar,
        &experiment.trajectory,
    )
}

/// How many ticks [`sdp_lyapunov`] evaluates `V` at (about): plenty for a 960 px plot.
pub const LYAPUNOV_SAMPLES: usize = 2000;

/// `(t [s], V(t))` of `run`'s SDP certificate along `trace`, at every k-th tick from the first
/// (about [`LYAPUNOV_SAMPLES`]; the first is the `V(0)` of its envelope), for the plot; empty
/// when the SDP did not certify the run.
pub(crate) fn sdp_lyapunov<const M: usize>(
    experiment: &Experiment<M>,
    trace: &[TraceRow<M>],
    run: Option<&RunCertificate>,
) -> Vec<(f64, f64)> {
    let Some(c) = run.and_then(|r| r.sdp.as_ref()).and_then(|s| s.certificate.as_ref()) else { return Vec::new() };
    // The run certified, so its error system was built from the same plant and configuration.
    let Ok(mut system) = certificate::error_system::ErrorSystem::new(&experiment.plant, &experiment.config) else {
        return Vec::new();
    };
    let stride = trace.len().div_ceil(LYAPUNOV_SAMPLES).max(1);
    certificate::ticks::ticks(&mut system, trace, stride).iter().map(|t| (t.time_s, c.value_at(&system, t))).collect()
}
