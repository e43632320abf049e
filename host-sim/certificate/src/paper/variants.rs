//! The paper's certificate in a coordinate system, and the three systems every run gets:
//! motor side (the paper's), link side, and the best diagonal scaling a coordinate search finds.

use super::constants::{
    BoundConstants, GridSamples, Knowledge, TrajectoryBounds, configuration_bounds_from, gain_bounds,
};
use super::lyapunov::InitialV;
use super::proposition::{PaperCertificate, optimize};
use crate::coordinates::Coordinates;
use crate::error_system::{Desired, ErrorSystem};
use crate::options::Options;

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
    let samples = GridSamples::of(system, points_per_joint);
    paper_variant_from(system, &samples, coordinates, desired, knowledge, initial)
}

/// [`paper_variant`] on the arm's grid `samples` (of this system's plant).
pub fn paper_variant_from<const M: usize>(
    system: &ErrorSystem<'_, M>,
    samples: &GridSamples<M>,
    coordinates: Coordinates,
    desired: &[Desired],
    knowledge: Knowledge,
    initial: &InitialV,
) -> Variant {
    let constants = BoundConstants {
        coordinates: coordinates.name.clone(),
        configuration: configuration_bounds_from(system, samples, &coordinates),
        gains: gain_bounds(system, &coordinates),
    };
    let trajectory = TrajectoryBounds::from_samples(
        desired.iter().map(|d| (&d.angle, &d.velocity, &d.acceleration)),
        &system.r,
        &coordinates,
        knowledge,
    );
    let certificate = optimize(&constants, &trajectory, system.kind, initial, link_scale_min(&coordinates, M));
    Variant { coordinates, constants, trajectory, certificate }
}

/// Motor-side, link-side and the best diagonal scaling found (coordinate search over per-joint
/// link and motor scales in `[10⁻³, 10³]` around link-side coordinates, objective as in
/// [`optimize`], on the coarse search grid; the winner is re-evaluated on the full grid).
pub fn paper_variants<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &[Desired],
    knowledge: Knowledge,
    initial: &InitialV,
    options: &Options,
) -> Vec<Variant> {
    let gear = *system.plant().model().gear_ratio();
    // The dynamics on both grids once (and for every run on this arm, see GridSamples::of).
    let full = GridSamples::of(system, options.points_per_joint);
    let mut variants = vec![
        paper_variant_from(system, &full, Coordinates::motor_side(M), desired, knowledge, initial),
        paper_variant_from(system, &full, Coordinates::link_side(&gear), desired, knowledge, initial),
    ];
    if options.scaling_search_rounds > 0 {
        let search = GridSamples::of(system, options.search_points_per_joint);
        let mut link = [1.0; M];
        let mut motor = [1.0; M];
        let eval = |link: &[f64; M], motor: &[f64; M]| {
            let c = Coordinates::scaled("scaled", &gear, link, motor);
            paper_variant_from(system, &search, c, desired, knowledge, initial).certificate
        };
        let score = PaperCertificate::score;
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
        variants.push(paper_variant_from(
            system,
            &full,
            Coordinates::scaled("best diagonal", &gear, &link, &motor),
            desired,
            knowledge,
            initial,
        ));
    }
    variants
}
