//! Section 8 made a number: the Lagrange-stability certificate of the paper for a concrete arm,
//! gains and trajectory, in several coordinate systems, and its check along simulated runs.
//!
//! - [`error_system`]: the error equation and the exact variation `e` of a feedforward.
//! - [`coordinates`]: constant diagonal changes of coordinates (motor side, link side, scaled).
//! - [`constants`]: the bound constants of Section 3.3 (sampled suprema, exact gain bounds).
//! - [`lyapunov`]: `V_1` (8.19) and `V̇_2` (8.20), (8.6).
//! - [`paper`]: Proposition 8.1 and the 8.1 robustness argument with 8.3.1's bounds.
//! - [`check`]: `V_2(t)` against the envelope along a run, plus the a-posteriori route.
//!
//! What it assumes, stated in every report: the continuous-time loop (the firmware is sampled at
//! the tick rate; the run check evaluates the hypotheses at the ticks only), exact plant
//! parameters (the controller's model is the plant's), configuration suprema from a sampled grid,
//! static `K_v`, no torque saturation, spring deflections inside the range the spring bounds
//! cover.

pub mod check;
pub mod constants;
pub mod coordinates;
pub mod error_system;
pub mod lyapunov;
pub mod paper;
pub mod report;
pub mod sdp;

#[cfg(test)]
mod tests;

use constants::{BoundConstants, Knowledge, TrajectoryBounds, configuration_bounds, gain_bounds};
use coordinates::Coordinates;
use error_system::{Desired, ErrorSystem};
use lyapunov::InitialV;
use paper::PaperCertificate;

/// Grid density and search effort.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Options {
    /// Grid points per joint axis for the reported constants.
    pub points_per_joint: usize,
    /// Grid points per joint axis while searching the diagonal scaling.
    pub search_points_per_joint: usize,
    /// Rounds of the coordinate search over the scaling (0: skip the scaled variant).
    pub scaling_search_rounds: usize,
    /// Also search the matrix-weighted SDP certificate ([`sdp`]; seconds to minutes per run).
    pub sdp: bool,
}

impl Options {
    /// Defaults by joint count (the grid has `points^(m−1)` and `points^m` points).
    pub fn for_joints(m: usize) -> Self {
        let points_per_joint = match m {
            0..=2 => 64,
            3 => 24,
            4 => 12,
            _ => 4,
        };
        let search_points_per_joint = match m {
            0..=2 => 16,
            3 => 8,
            4 => 5,
            _ => 3,
        };
        Self { points_per_joint, search_points_per_joint, scaling_search_rounds: 2, sdp: false }
    }
}

/// One certificate in one coordinate system.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Variant {
    /// The coordinates.
    pub coordinates: Coordinates,
    /// Their constants.
    pub constants: BoundConstants,
    /// `γ_d`, `γ_dd` in these coordinates.
    pub trajectory: TrajectoryBounds,
    /// The optimized certificate.
    pub certificate: PaperCertificate,
}

/// Smallest scale of the link coordinates (turns a bound on `‖Δθ'‖` into one on `‖Δθ_l‖`).
pub fn link_scale_min(coordinates: &Coordinates, joints: usize) -> f64 {
    coordinates.scale[..joints].iter().copied().fold(f64::INFINITY, f64::min)
}

/// The paper's certificate in `coordinates`, for the desired-state samples `desired`.
pub fn paper_variant<const M: usize>(
    system: &ErrorSystem<'_, M>,
    coordinates: Coordinates,
    desired: &[Desired],
    knowledge: Knowledge,
    initial: &InitialV,
    points_per_joint: usize,
) -> Variant {
    let constants = BoundConstants {
        coordinates: coordinates.name.clone(),
        configuration: configuration_bounds(system, &coordinates, points_per_joint),
        gains: gain_bounds(system, &coordinates),
    };
    let trajectory = TrajectoryBounds::from_samples(
        desired.iter().map(|d| (&d.angle, &d.velocity, &d.acceleration)),
        &system.r,
        &coordinates,
        knowledge,
    );
    let certificate = paper::optimize(&constants, &trajectory, system.kind, initial, link_scale_min(&coordinates, M));
    Variant { coordinates, constants, trajectory, certificate }
}

/// Motor-side, link-side and the best diagonal scaling found (coordinate search over per-joint
/// link and motor scales in `[10⁻³, 10³]` around link-side coordinates, objective as in
/// [`paper`], on the coarse search grid; the winner is re-evaluated on the full grid).
pub fn paper_variants<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &[Desired],
    knowledge: Knowledge,
    initial: &InitialV,
    options: &Options,
) -> Vec<Variant> {
    let gear = *system.plant().model().gear_ratio();
    let mut variants = vec![
        paper_variant(system, Coordinates::motor_side(M), desired, knowledge, initial, options.points_per_joint),
        paper_variant(system, Coordinates::link_side(&gear), desired, knowledge, initial, options.points_per_joint),
    ];
    if options.scaling_search_rounds > 0 {
        let mut link = [1.0; M];
        let mut motor = [1.0; M];
        let eval = |link: &[f64; M], motor: &[f64; M]| {
            let c = Coordinates::scaled("scaled", &gear, link, motor);
            paper_variant(system, c, desired, knowledge, initial, options.search_points_per_joint).certificate
        };
        let score = |c: &PaperCertificate| {
            if c.certified {
                (0u8, c.ultimate_link_error_bound_rad)
            } else {
                (1u8, c.worst_condition().map_or(f64::INFINITY, paper::Condition::decades))
            }
        };
        let mut best = score(&eval(&link, &motor));
        for _ in 0..options.scaling_search_rounds {
            for p in 0..2 * M {
                // Link scale of joint 0 is the unit: only ratios matter.
                if p == 0 {
                    continue;
                }
                for factor in [1e-2, 0.1, 0.3, 3.0, 10.0, 1e2] {
                    let (mut l, mut m) = (link, motor);
                    let v = if p < M { &mut l[p] } else { &mut m[p - M] };
                    *v = (*v * factor).clamp(1e-3, 1e3);
                    let s = score(&eval(&l, &m));
                    if s.partial_cmp(&best) == Some(std::cmp::Ordering::Less) {
                        best = s;
                        (link, motor) = (l, m);
                    }
                }
            }
        }
        variants.push(paper_variant(
            system,
            Coordinates::scaled("best diagonal", &gear, &link, &motor),
            desired,
            knowledge,
            initial,
            options.points_per_joint,
        ));
    }
    variants
}

/// Desired-state samples along a trajectory every `step_s` (FF7 and the rigid baseline: a priori).
pub fn desired_along<const M: usize>(
    system: &mut ErrorSystem<'_, M>,
    trajectory: &plant::trajectory::Trajectory<M>,
    step_s: f64,
) -> Vec<Desired> {
    let steps = (trajectory.duration_s() / step_s).ceil() as usize;
    let x = vec![0.0; 4 * M];
    (0..=steps).map(|k| system.desired(&trajectory.sample(k as f64 * step_s), &x, &x)).collect()
}

/// A certificate variant with its check along the run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CheckedVariant {
    /// The certificate.
    pub variant: Variant,
    /// Its check.
    pub check: check::RunCheck,
}

/// The certificates of a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunCertificate {
    /// Feedforward.
    pub feedforward: error_system::FeedforwardKind,
    /// A priori (FF7, rigid) or a posteriori (FF8) trajectory bounds.
    pub knowledge: Knowledge,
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
            let key = |v: &CheckedVariant| {
                let c = &v.variant.certificate;
                if c.certified {
                    (0u8, c.ultimate_link_error_bound_rad)
                } else {
                    (1u8, c.worst_condition().map_or(f64::INFINITY, paper::Condition::decades))
                }
            };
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
    Envelope(check::EnvelopeViolated),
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
    options: &Options,
) -> Result<RunCertificate, CertifyError> {
    let start = std::time::Instant::now();
    let mut system = ErrorSystem::new(plant, config).map_err(CertifyError::NotApplicable)?;
    let stride = if M <= 2 { 1 } else { 10 };
    let ticks = check::ticks(&mut system, trace, stride);
    let knowledge = match system.kind {
        error_system::FeedforwardKind::Ff8 => Knowledge::APosteriori,
        _ => Knowledge::APriori,
    };
    let desired: Vec<Desired> = ticks.iter().map(|t| t.desired.clone()).collect();
    let initial = ticks.first().map_or(InitialV::ZERO, |t| t.initial_v(&system.p, &system.dv));
    let variants = paper_variants(&system, &desired, knowledge, &initial, options);
    let mut checked = Vec::with_capacity(variants.len());
    for variant in variants {
        let check = check::check_run(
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
        let initial = ticks.first().map(|t| sdp::SdpInitial {
            configuration_rad: &t.desired.angle + &t.angle_error,
            angle_error: t.angle_error.clone(),
            velocity_error: t.velocity_error.clone(),
        });
        Some(match initial.map(|i| sdp::certify(&system, &desired, &i, &sdp::SdpOptions::default())) {
            Some(Ok(c)) => {
                let check = sdp::check_sdp_run(&system, &c, &ticks).map_err(CertifyError::SdpEnvelope)?;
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
        variants: checked,
        sdp,
        check_stride: stride,
        elapsed_s: start.elapsed().as_secs_f64(),
    })
}
