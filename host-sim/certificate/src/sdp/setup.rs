//! What every SDP of one certification shares: the method's applicability (the controller's `R`
//! the springs' linear part; a nonlinear spring's stated range and sector, `springs.rs`), the affine fit of [`super::features`], the a-priori
//! disturbance bound `w̄` (the structure of `e` in [`super`]), the desired-velocity box, and the
//! plant's matrices in working (link-side) coordinates.

use super::certificate::SdpInitial;
use super::error::SdpError;
use super::features::{AffineDynamics, Feature, Parametrization, affine_dynamics, chain_affine_dynamics};
use super::options::SdpOptions;
use super::sampled_terms::{MotorErrorHypotheses, sampled_terms};
use super::springs::{SpringSector, check_desired_deflection, spring_energy_sum, spring_sectors};
use super::time_bounds::{desired_rates, disturbance_rate, tube_disturbance_rate};
use crate::coordinates::Coordinates;
use crate::error_system::{DesiredSamples, ErrorSystem, FeedforwardKind, dense_r, mass_matrix};
use crate::sampled::SampledData;
use nalgebra::{DMatrix, DVector};

/// What every SDP of one certification shares (working coordinates).
#[derive(Debug)]
pub(super) struct Setup {
    /// `n = 2m`.
    pub(super) n: usize,
    /// Working coordinates (link side).
    pub(super) coordinates: Coordinates,
    /// `M`, `C^(j)`, `∇r̄` affine in the features.
    pub(super) dynamics: AffineDynamics,
    /// Feature labels.
    pub(super) labels: Vec<String>,
    /// `w̄` (widened by the disturbance margin).
    pub(super) w_bar: DVector<f64>,
    /// `sup|θ̇_dj|` (proven between the samples when the reference's rates are).
    pub(super) velocity_box: Vec<f64>,
    /// The sampled-data part of `w̄` (included in it).
    pub(super) sampled_bound: DVector<f64>,
    /// What that part assumes of the motor error.
    pub(super) hypotheses: MotorErrorHypotheses,
    /// Velocity coordinates `C` depends on: the region is needed on those.
    pub(super) coupled: Vec<usize>,
    /// `s_g`.
    pub(super) gradient_weight: f64,
    /// `P`.
    pub(super) p: DMatrix<f64>,
    /// `D_v`.
    pub(super) dv: DMatrix<f64>,
    /// `L`: picks `Δθ_l` out of `z`.
    pub(super) link: DMatrix<f64>,
    /// `M(θ(0))`, `Δθ(0)`, `Δθ̇(0)`.
    pub(super) initial_w: (DMatrix<f64>, DVector<f64>, DVector<f64>),
    /// The nonlinear springs' stated ranges and sectors (`springs.rs`).
    pub(super) springs: Vec<SpringSector>,
    /// Their energy term `Σ_j B_j` at `t = 0` (FF7 and rigid; zero for FF8).
    pub(super) initial_spring_energy: f64,
    /// A spatial arm's configuration boxes along the path (`cover.rs`; `None`: planar vertices).
    pub(super) cover: Option<super::cover::Cover>,
}

impl Setup {
    /// Check that the method applies to `system`, fit its dynamics and bound `w̄` over `desired`.
    pub(super) fn new<const M: usize>(
        system: &ErrorSystem<'_, M>,
        desired: &DesiredSamples,
        sampled: &SampledData,
        initial: &SdpInitial,
        options: &SdpOptions,
    ) -> Result<Self, SdpError> {
        let n = 2 * M;
        let plant = system.plant();
        let model = plant.model();
        let r_spring = dense_r(&fw_core::RMatrix::spring_linear_part(model));
        if (&system.r - r_spring).amax() > 1e-9 * system.r.amax() {
            return Err(SdpError::Unsupported("the controller's R is not the springs' linear part".into()));
        }
        if desired.is_empty() {
            return Err(SdpError::Unsupported("no desired-state samples".into()));
        }
        let gear = *model.gear_ratio();
        let coordinates = Coordinates::link_side(&gear);
        // The affine planar fit and the vertices of its box (spatial arms refused by the fit); or,
        // with `configuration_cover`, the exact trigonometric polynomials of any serial chain and
        // the cover of the path (`cover.rs`).
        let (dynamics, covered) = if options.configuration_cover {
            (chain_affine_dynamics(system, &coordinates)?, true)
        } else {
            (affine_dynamics(system, &coordinates, &Parametrization::planar(M), options.fit_tolerance)?, false)
        };
        let labels: Vec<String> = dynamics.parametrization.features.iter().map(Feature::label).collect();
        let d0 = coordinates.form(&system.d0);
        if let Some(b) = &options.motor_error_hypotheses {
            b.validate(M).map_err(SdpError::Unsupported)?;
        }
        // Linear or not from the law itself (a harmonic drive's first corner may lie beyond any
        // sample); a nonlinear spring gets a stated deflection range and its sector.
        let stated_ranges = options.motor_error_hypotheses.as_ref().and_then(|b| b.deflection_rad.as_deref());
        let mut springs = spring_sectors(system, desired, stated_ranges).map_err(SdpError::Unsupported)?;
        let stated_tube = options.motor_error_hypotheses.as_ref().and_then(|b| b.link_angle_rad.clone());
        // The cover needs a tube: stated, or the default (a hypothesis the run checks).
        let tube = stated_tube.or_else(|| covered.then(|| vec![options.default_link_tube_rad; M]));
        let epsilon = tube.as_deref().map(|t| tube_widths(&dynamics.parametrization, t));
        let (mut w_bar, mut w_tube, mut velocity_box) =
            disturbance_bounds(system, &coordinates, &dynamics, desired, epsilon.as_deref());
        // Between the samples: the Lipschitz margins of time_bounds.rs (proven), when the
        // desired state is a function of the reference alone.
        let rates = desired
            .reference_rates
            .as_ref()
            .map(|r| desired_rates(system, &coordinates, &dynamics, r, (&springs, desired.step_s)));
        if let Some(rates) = &rates {
            let rigid = system.kind == FeedforwardKind::Rigid;
            w_bar += disturbance_rate(&dynamics, &d0, rigid, rates) * desired.step_s;
            if let (Some(w), Some(e)) = (w_tube.as_mut(), epsilon.as_deref()) {
                *w += tube_disturbance_rate(&dynamics, &d0, rigid, rates, e) * desired.step_s;
            }
            for (j, v) in velocity_box.iter_mut().enumerate() {
                *v += rates.rates[1][j] * desired.step_s;
            }
        }
        let cover = match (&tube, covered) {
            (Some(tube), true) => {
                let acceleration_box: Vec<f64> = match &rates {
                    Some(r) => r.rates[1].iter().copied().collect(),
                    None => (0..n)
                        .map(|j| {
                            desired.iter().map(|d| (d.acceleration[j] * coordinates.scale[j]).abs()).fold(0.0, f64::max)
                        })
                        .collect(),
                };
                let c = super::cover::cover(
                    &dynamics,
                    &coordinates,
                    desired,
                    desired.step_s,
                    (&velocity_box, &acceleration_box),
                    tube,
                    options.cover_half_width_rad,
                )
                .ok_or_else(|| {
                    SdpError::Unsupported("the chain's features are not all trigonometric products".into())
                })?;
                Some(c)
            }
            _ => None,
        };
        check_desired_deflection(&mut springs, rates.as_ref().map(|r| r.deflection_rate.as_slice()), desired.step_s)
            .map_err(SdpError::Unsupported)?;
        // Both are bounds on the same |w_i|: the smaller holds.
        if let Some(w) = &w_tube {
            w_bar = w_bar.zip_map(w, f64::min);
        }
        let (sampled_bound, mut hypotheses) = sampled_terms(
            system,
            &coordinates,
            &dynamics,
            desired,
            rates.as_ref(),
            sampled,
            (
                options.motor_error_fraction,
                options.motor_acceleration_factor,
                options.motor_error_hypotheses.as_ref(),
                &springs,
            ),
        )
        .map_err(SdpError::Unsupported)?;
        if cover.is_some() {
            hypotheses.link_angle_rad = tube.clone();
        }
        let w_bar =
            (w_bar + coordinates.force(&system.coulomb_nm)) * (1.0 + options.disturbance_margin) + &sampled_bound;
        // Velocity coordinates C depends on: the region is needed on those.
        let coupled: Vec<usize> = (0..n)
            .filter(|&j| dynamics.christoffel[j].constant.amax() > 0.0 || !dynamics.christoffel[j].terms.is_empty())
            .collect();
        let gradient_weight = if system.kind == FeedforwardKind::Ff8 { 0.0 } else { 1.0 };
        let p = coordinates.form(&system.p);
        let dv = coordinates.form(&system.dv);
        let link = DMatrix::from_fn(M, 2 * n, |r, c| if r == c { 1.0 } else { 0.0 });
        let desired_start: Vec<f64> =
            initial.configuration_rad.iter().zip(initial.angle_error.iter()).map(|(q, e)| q - e).collect();
        let initial_spring_energy = if gradient_weight > 0.0 {
            spring_energy_sum(system, &springs, &desired_start, initial.angle_error.as_slice())
        } else {
            0.0
        };
        let initial_w = (
            coordinates.form(&mass_matrix(plant, initial.configuration_rad.as_slice())),
            coordinates.displacement(&initial.angle_error),
            coordinates.displacement(&initial.velocity_error),
        );
        Ok(Self {
            n,
            coordinates,
            dynamics,
            labels,
            w_bar,
            velocity_box,
            sampled_bound,
            hypotheses,
            coupled,
            gradient_weight,
            p,
            dv,
            link,
            initial_w,
            initial_spring_energy,
            springs,
            cover,
        })
    }

    /// The springs whose energy is in `V` and whose remainder is in `Ḡ`: FF7's and the rigid
    /// baseline's (FF8's `r̄` terms cancel).
    pub(super) fn energy_springs(&self) -> &[SpringSector] {
        if self.gradient_weight > 0.0 { &self.springs } else { &[] }
    }

    /// Region half-widths `γ_j` for a factor.
    pub(super) fn region(&self, factor: f64, options: &SdpOptions) -> Vec<f64> {
        (0..self.n)
            .map(|j| {
                if self.coupled.contains(&j) {
                    factor * self.velocity_box[j].max(options.min_region_rad_per_s)
                } else {
                    f64::INFINITY
                }
            })
            .collect()
    }
}

/// `ε_f = min(2, Σ_j w_fj tube_j)` ([`Feature::weighted`]): on the tube `|Δθ_l,j| ≤ tube_j`, a
/// feature `φ_f` (within `[−1, 1]`, slope `w_fj` along link `j`) is within `ε_f` of its value at
/// the desired configuration.
fn tube_widths(parametrization: &Parametrization, tube: &[f64]) -> Vec<f64> {
    parametrization.features.iter().map(|f| f.weighted(tube).min(2.0)).collect()
}

/// What [`disturbance_bounds`] returns: `w̄` over every configuration, over the tube (with one),
/// and the desired-velocity box.
type Bounds = (DVector<f64>, Option<DVector<f64>>, Vec<f64>);

/// `max_k F_i(t_k)` (working coordinates, without Coulomb friction): the sup over every
/// configuration of `|w_i|` at each desired sample, `|a_0| + Σ_f |a_f|`; with a tube (`epsilon`,
/// [`tube_widths`]) also the sup over the configurations in it, `|a_0 + Σ_f φ_f(θ_ld) a_f| +
/// Σ_f ε_f |a_f|` (`w = a_0 + Σ_f φ_f(θ) a_f`, `|φ_f(θ) − φ_f(θ_ld)| ≤ ε_f`); and the largest `|θ̇_dj|`
/// over the samples. [`Setup::new`] adds the margins that cover the time between the samples.
fn disturbance_bounds<const M: usize>(
    system: &ErrorSystem<'_, M>,
    coordinates: &Coordinates,
    dynamics: &AffineDynamics,
    desired: &[crate::error_system::Desired],
    epsilon: Option<&[f64]>,
) -> Bounds {
    let n = 2 * M;
    let d0 = coordinates.form(&system.d0);
    let mut bound = DVector::<f64>::zeros(n);
    let mut tube = epsilon.map(|_| DVector::<f64>::zeros(n));
    let features = &dynamics.parametrization.features;
    let k = features.len();
    for d in desired {
        let (qd, qdd) = (coordinates.displacement(&d.velocity), coordinates.displacement(&d.acceleration));
        // w = a_0 + Σ_k φ_k a_k, sup over φ ∈ [−1,1]^k = |a_0| + Σ|a_k|.
        let mut parts = vec![DVector::<f64>::zeros(n); k + 1];
        parts[0] -= &dynamics.mass.constant * &qdd + &d0 * &qd;
        for (f, a) in &dynamics.mass.terms {
            parts[f + 1] -= a * &qdd;
        }
        for (j, slice) in dynamics.christoffel.iter().enumerate() {
            parts[0] -= &slice.constant * &qd * qd[j];
            for (f, a) in &slice.terms {
                parts[f + 1] -= a * &qd * qd[j];
            }
        }
        if system.kind == FeedforwardKind::Rigid {
            // − r̄(θ_d) − Rθ_d, exact at the sample.
            let mut x = d.angle.as_slice().to_vec();
            x.extend(std::iter::repeat_n(0.0, n));
            parts[0] -= coordinates.force(&(system.rbar(&x) + &system.r * &d.angle));
        }
        for i in 0..n {
            let s: f64 = parts.iter().map(|p| p[i].abs()).sum();
            bound[i] = bound[i].max(s);
        }
        if let (Some(tube), Some(epsilon)) = (tube.as_mut(), epsilon) {
            let link = &d.angle.as_slice()[..M];
            let mut at = parts[0].clone();
            let mut spread = DVector::<f64>::zeros(n);
            for (f, feature) in features.iter().enumerate() {
                at += &parts[f + 1] * feature.value(link);
                spread += parts[f + 1].abs() * epsilon[f];
            }
            for i in 0..n {
                tube[i] = tube[i].max(at[i].abs() + spread[i]);
            }
        }
    }
    let velocity_box = (0..n)
        .map(|j| desired.iter().map(|d| (d.velocity[j] * coordinates.scale[j]).abs()).fold(0.0, f64::max))
        .collect();
    (bound, tube, velocity_box)
}

/// `w̄` and the desired-velocity box (working coordinates) the SDP would use for `system` along
/// `desired` and the loop `sampled`, without solving it.
pub fn disturbance_and_velocity_bounds<const M: usize>(
    system: &ErrorSystem<'_, M>,
    desired: &DesiredSamples,
    sampled: &SampledData,
    options: &SdpOptions,
) -> Result<(Vec<f64>, Vec<f64>), SdpError> {
    let q = desired.first().map_or_else(|| DVector::zeros(2 * M), |d| d.angle.clone());
    let setup = Setup::new(system, desired, sampled, &SdpInitial::zero(q), options)?;
    Ok((setup.w_bar.iter().copied().collect(), setup.velocity_box))
}
