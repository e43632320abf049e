//! Joint spring laws, motor side.
//!
//! Conventions (docs/DESIGN.md): motor-side deflection `δ = N θ_l − θ_m`, motor-side spring torque
//! `k_1(δ)`, so `r_1 = g_l(θ_l) + N k_1(δ)` and `r_2 = −k_1(δ)` (3.11). Catalogs give link-side
//! data: link-side deflection `φ = δ / N`, link-side torque `τ_l = N k_1`. Hence
//! `k_1(δ) = τ_l(δ / N) / N`, and a link-side stiffness `K_l` becomes `K_m = K_l / N²`.
//!
//! Every law here is odd, strictly increasing with slope bounded below by a positive constant,
//! and has range ℝ — the conditions of Example 5.6 under which `k_1` is globally invertible and
//! FF7's (5.33) has a unique solution for every desired link angle.

use crate::error::{ConfigError, Field};
use crate::scalar::Real;
use crate::validate::{coefficient, fits, non_negative, positive};

/// Spring data as a catalog gives it: link side, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)
)]
pub enum SpringSpec {
    /// `τ_l = K_l φ`.
    Linear {
        /// Link-side stiffness `K_l`, N·m/rad.
        stiffness_link_side_nm_per_rad: f64,
    },
    /// Hardening spring `τ_l = K_l φ + K_3 φ³`.
    CubicHardening {
        /// Link-side stiffness at zero deflection, N·m/rad.
        stiffness_link_side_nm_per_rad: f64,
        /// Link-side cubic coefficient `K_3 ≥ 0`, N·m/rad³.
        cubic_link_side_nm_per_rad3: f64,
    },
    /// The three-segment piecewise-linear torque–deflection curve of harmonic-drive catalogs:
    /// slope `K1` for `|τ| ≤ T1`, `K2` for `T1 < |τ| ≤ T2`, `K3` beyond, odd symmetric.
    HarmonicDrive {
        /// Link-side stiffness below `T1`, N·m/rad.
        k1_link_side_nm_per_rad: f64,
        /// Link-side stiffness between `T1` and `T2`, N·m/rad.
        k2_link_side_nm_per_rad: f64,
        /// Link-side stiffness above `T2`, N·m/rad.
        k3_link_side_nm_per_rad: f64,
        /// First torque breakpoint `T1 > 0`, link side, N·m.
        t1_link_side_nm: f64,
        /// Second torque breakpoint `T2 > T1`, link side, N·m.
        t2_link_side_nm: f64,
    },
}

/// Half-width of the C¹ blend at each harmonic-drive breakpoint, as a fraction of the shorter
/// adjacent segment (in deflection). See [`PiecewiseLinear`].
pub const HARMONIC_DRIVE_CORNER_FRACTION: f64 = 0.1;

/// One piece of a [`PiecewiseLinear`] curve, valid for `|δ| ≥ start_rad` up to the next piece:
/// `k_1 = torque_nm + stiffness_nm_per_rad·x + curvature_nm_per_rad2·x²`, `x = |δ| − start_rad`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece<S> {
    /// Start of the piece, motor-side deflection, rad.
    pub start_rad: S,
    /// Torque at the start, N·m.
    pub torque_nm: S,
    /// Slope at the start, N·m/rad.
    pub stiffness_nm_per_rad: S,
    /// Half the second derivative, N·m/rad² (zero on straight pieces).
    pub curvature_nm_per_rad2: S,
    /// Stored energy at the start, J.
    pub energy_j: S,
}

/// The catalog's three-segment curve on the motor side, with its two corners rounded.
///
/// FF7's `θ̇_md` (5.31) and FF8's (derivative of (5.38)) need `k_1` differentiable (the paper
/// says so below (5.39)); the catalog curve has slope jumps, which make `θ̇_md` jump by
/// `(K2/K1 − 1)·δ̇` when the deflection crosses a breakpoint. Each corner is therefore replaced,
/// over `±h` around it (`h` = [`HARMONIC_DRIVE_CORNER_FRACTION`] of the shorter adjacent segment),
/// by the quadratic whose slope goes linearly from one segment's stiffness to the next. Outside
/// the blends the curve is exactly the catalog's; at a breakpoint the torque differs from the
/// catalog by `(K_b − K_a) h / 4` (about 1.5 % of `T1` for typical CSF data).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PiecewiseLinear<S> {
    /// Catalog segment slopes, motor side, N·m/rad.
    pub stiffness_nm_per_rad: [S; 3],
    /// Straight, blend, straight, blend, straight.
    pub pieces: [Piece<S>; 5],
}

impl<S: Real> PiecewiseLinear<S> {
    /// The piece containing `a ≥ 0` (by deflection).
    #[inline(always)]
    fn piece_at(&self, a: S) -> &Piece<S> {
        let mut p = &self.pieces[0];
        for q in &self.pieces[1..] {
            if a >= q.start_rad {
                p = q;
            }
        }
        p
    }
    /// The piece containing torque `t ≥ 0` (the torque is increasing).
    #[inline(always)]
    fn piece_at_torque(&self, t: S) -> &Piece<S> {
        let mut p = &self.pieces[0];
        for q in &self.pieces[1..] {
            if t >= q.torque_nm {
                p = q;
            }
        }
        p
    }
}

fn harmonic_pieces(k: [f64; 3], t: [f64; 2]) -> [Piece<f64>; 5] {
    let d1 = t[0] / k[0];
    let d2 = d1 + (t[1] - t[0]) / k[1];
    let h1 = HARMONIC_DRIVE_CORNER_FRACTION * d1.min(d2 - d1);
    let h2 = HARMONIC_DRIVE_CORNER_FRACTION * (d2 - d1);
    let straight = |start: f64, torque: f64, stiffness: f64| Piece {
        start_rad: start,
        torque_nm: torque,
        stiffness_nm_per_rad: stiffness,
        curvature_nm_per_rad2: 0.0,
        energy_j: 0.0,
    };
    let mut pieces = [
        straight(0.0, 0.0, k[0]),
        Piece { curvature_nm_per_rad2: (k[1] - k[0]) / (4.0 * h1), ..straight(d1 - h1, k[0] * (d1 - h1), k[0]) },
        straight(d1 + h1, t[0] + k[1] * h1, k[1]),
        Piece {
            curvature_nm_per_rad2: (k[2] - k[1]) / (4.0 * h2),
            ..straight(d2 - h2, t[0] + k[1] * (d2 - h2 - d1), k[1])
        },
        straight(d2 + h2, t[1] + k[2] * h2, k[2]),
    ];
    for i in 1..5 {
        let p = pieces[i - 1];
        let x = pieces[i].start_rad - p.start_rad;
        pieces[i].energy_j =
            p.energy_j + x * (p.torque_nm + x * (0.5 * p.stiffness_nm_per_rad + x * p.curvature_nm_per_rad2 / 3.0));
    }
    pieces
}

/// A spring law on the motor side: `k_1(δ)` and what the controller and the plant need of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpringLaw<S> {
    /// `k_1 = K δ`.
    Linear {
        /// Motor-side stiffness, N·m/rad.
        stiffness_nm_per_rad: S,
        /// `1/K`, rad/(N·m): the inverse law without a division ([`Real::div_by_constant`]).
        compliance_rad_per_nm: S,
    },
    /// `k_1 = K δ + K_3 δ³`.
    CubicHardening {
        /// Motor-side stiffness at zero deflection, N·m/rad.
        stiffness_nm_per_rad: S,
        /// Motor-side cubic coefficient, N·m/rad³.
        cubic_nm_per_rad3: S,
    },
    /// Three-segment piecewise linear.
    PiecewiseLinear(PiecewiseLinear<S>),
}

/// Result of inverting a spring law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringInverse<S> {
    /// Deflection `δ` with `k_1(δ) ≈ τ`, rad.
    pub deflection_rad: S,
    /// `|k_1(δ) − τ| ≤` [`SpringLaw::inverse_residual_tolerance`]; always true for closed forms.
    pub converged: bool,
}

impl SpringSpec {
    /// Validate the catalog data and express it on the motor side for gear ratio `N`
    /// (already validated positive). `joint` only labels errors.
    pub fn to_motor_side(&self, gear_ratio: f64, joint: usize) -> Result<SpringLaw<f64>, ConfigError> {
        let n2 = gear_ratio * gear_ratio;
        match *self {
            SpringSpec::Linear { stiffness_link_side_nm_per_rad } => {
                let k = positive(stiffness_link_side_nm_per_rad, Field::SpringStiffness, joint)?;
                Ok(SpringLaw::Linear { stiffness_nm_per_rad: k / n2, compliance_rad_per_nm: n2 / k })
            }
            SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad, cubic_link_side_nm_per_rad3 } => {
                let k = positive(stiffness_link_side_nm_per_rad, Field::SpringStiffness, joint)?;
                let k3 = non_negative(cubic_link_side_nm_per_rad3, Field::SpringCubicCoefficient, joint)?;
                // τ_l(φ) = K φ + K3 φ³ with φ = δ/N, k_1 = τ_l / N.
                Ok(SpringLaw::CubicHardening { stiffness_nm_per_rad: k / n2, cubic_nm_per_rad3: k3 / (n2 * n2) })
            }
            SpringSpec::HarmonicDrive {
                k1_link_side_nm_per_rad,
                k2_link_side_nm_per_rad,
                k3_link_side_nm_per_rad,
                t1_link_side_nm,
                t2_link_side_nm,
            } => {
                let k1 = positive(k1_link_side_nm_per_rad, Field::SpringStiffness, joint)?;
                let k2 = positive(k2_link_side_nm_per_rad, Field::SpringStiffness, joint)?;
                let k3 = positive(k3_link_side_nm_per_rad, Field::SpringStiffness, joint)?;
                let t1 = positive(t1_link_side_nm, Field::SpringTorqueBreakpoint, joint)?;
                let t2 = positive(t2_link_side_nm, Field::SpringTorqueBreakpoint, joint)?;
                if t2 <= t1 {
                    return Err(ConfigError::SpringBreakpointsNotIncreasing { joint: joint as u8 });
                }
                let stiffness = [k1 / n2, k2 / n2, k3 / n2];
                let torque = [t1 / gear_ratio, t2 / gear_ratio];
                Ok(SpringLaw::PiecewiseLinear(PiecewiseLinear {
                    stiffness_nm_per_rad: stiffness,
                    pieces: harmonic_pieces(stiffness, torque),
                }))
            }
        }
    }
}

impl SpringLaw<f64> {
    /// Whether every number of the law survives the conversion to `S` (range, and 1 %-level
    /// resolution of slopes, breakpoints and corner torques). `joint` only labels errors.
    pub(crate) fn check_fits<S: Real>(&self, joint: usize) -> Result<(), ConfigError> {
        match *self {
            SpringLaw::Linear { stiffness_nm_per_rad, compliance_rad_per_nm } => {
                coefficient::<S>(stiffness_nm_per_rad, Field::SpringStiffness, joint)?;
                coefficient::<S>(compliance_rad_per_nm, Field::SpringStiffness, joint)
            }
            SpringLaw::CubicHardening { stiffness_nm_per_rad, cubic_nm_per_rad3 } => {
                coefficient::<S>(stiffness_nm_per_rad, Field::SpringStiffness, joint)?;
                coefficient::<S>(cubic_nm_per_rad3, Field::SpringCubicCoefficient, joint)
            }
            SpringLaw::PiecewiseLinear(p) => {
                for k in p.stiffness_nm_per_rad {
                    coefficient::<S>(k, Field::SpringStiffness, joint)?;
                }
                for q in p.pieces {
                    coefficient::<S>(q.start_rad, Field::SpringTorqueBreakpoint, joint)?;
                    coefficient::<S>(q.torque_nm, Field::SpringTorqueBreakpoint, joint)?;
                    coefficient::<S>(q.stiffness_nm_per_rad, Field::SpringStiffness, joint)?;
                    fits::<S>(q.curvature_nm_per_rad2, Field::SpringStiffness, joint)?;
                    fits::<S>(q.energy_j, Field::SpringTorqueBreakpoint, joint)?;
                }
                Ok(())
            }
        }
    }

    /// The deflections `|δ| ≤` this over which the law is exactly its linear part `K δ` (`K` the
    /// slope at zero), decided from the law's data, not from samples: `f64::INFINITY` for a law
    /// that is linear everywhere (the linear law, a cubic with `K_3 = 0`, a harmonic drive with
    /// `K1 = K2 = K3`), `0` for a hardening cubic, and the start of the first corner blend for a
    /// harmonic drive. A certificate that assumes a linear spring holds only inside this range.
    pub fn linear_range_rad(&self) -> f64 {
        match *self {
            SpringLaw::Linear { .. } => f64::INFINITY,
            SpringLaw::CubicHardening { cubic_nm_per_rad3, .. } => {
                if cubic_nm_per_rad3 == 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                }
            }
            SpringLaw::PiecewiseLinear(p) => {
                let k = p.stiffness_nm_per_rad[0];
                p.pieces[1..]
                    .iter()
                    .find(|q| q.curvature_nm_per_rad2 != 0.0 || q.stiffness_nm_per_rad != k)
                    .map_or(f64::INFINITY, |q| q.start_rad)
            }
        }
    }

    /// `sup |k_1''(δ)|` over `|δ| ≤ range_rad`, N·m/rad², from the law's data: `0` for the linear
    /// law, `6K_3·range` for the cubic, twice the largest curvature of a blend that starts inside
    /// the range for the three-segment law (its straight pieces have none).
    pub fn curvature_bound_nm_per_rad2(&self, range_rad: f64) -> f64 {
        let r = range_rad.abs();
        match *self {
            SpringLaw::Linear { .. } => 0.0,
            SpringLaw::CubicHardening { cubic_nm_per_rad3, .. } => 6.0 * cubic_nm_per_rad3.abs() * r,
            SpringLaw::PiecewiseLinear(p) => p
                .pieces
                .iter()
                .filter(|q| q.start_rad < r)
                .map(|q| 2.0 * q.curvature_nm_per_rad2.abs())
                .fold(0.0, f64::max),
        }
    }

    /// Whether the law is `K δ` at every deflection ([`Self::linear_range_rad`] is unbounded).
    pub fn is_linear(&self) -> bool {
        self.linear_range_rad() == f64::INFINITY
    }

    /// The exact range `[min, max]` of the tangent stiffness `k_1'(δ)` over `|δ| ≤ range_rad`,
    /// N·m/rad, from the law's data: `k_1'` is even; the cubic's is `K + 3K_3δ²` (extremes at 0
    /// and the range's end); the three-segment law's is piecewise linear in `|δ|` (constant on the
    /// straight pieces, linear on the blends), so its extremes over `[0, range]` lie at `0`, at
    /// `range` or at a piece start inside. A certificate's sector bound on the spring rests on it.
    pub fn stiffness_range_nm_per_rad(&self, range_rad: f64) -> (f64, f64) {
        let r = range_rad.abs();
        match *self {
            SpringLaw::Linear { stiffness_nm_per_rad, .. } => (stiffness_nm_per_rad, stiffness_nm_per_rad),
            SpringLaw::CubicHardening { stiffness_nm_per_rad, .. } => {
                let (a, b) = (stiffness_nm_per_rad, self.stiffness_nm_per_rad(r));
                (a.min(b), a.max(b))
            }
            SpringLaw::PiecewiseLinear(p) => {
                let mut lo = self.stiffness_nm_per_rad(r);
                let mut hi = lo;
                for q in p.pieces.iter().filter(|q| q.start_rad < r) {
                    lo = lo.min(q.stiffness_nm_per_rad);
                    hi = hi.max(q.stiffness_nm_per_rad);
                }
                (lo, hi)
            }
        }
    }

    /// Convert the (validated) law to the controller's scalar.
    pub fn cast<S: Real>(&self) -> SpringLaw<S> {
        let c = S::from_f64;
        match *self {
            SpringLaw::Linear { stiffness_nm_per_rad, compliance_rad_per_nm } => SpringLaw::Linear {
                stiffness_nm_per_rad: c(stiffness_nm_per_rad),
                compliance_rad_per_nm: c(compliance_rad_per_nm),
            },
            SpringLaw::CubicHardening { stiffness_nm_per_rad, cubic_nm_per_rad3 } => SpringLaw::CubicHardening {
                stiffness_nm_per_rad: c(stiffness_nm_per_rad),
                cubic_nm_per_rad3: c(cubic_nm_per_rad3),
            },
            SpringLaw::PiecewiseLinear(p) => SpringLaw::PiecewiseLinear(PiecewiseLinear {
                stiffness_nm_per_rad: p.stiffness_nm_per_rad.map(c),
                pieces: p.pieces.map(|q| Piece {
                    start_rad: c(q.start_rad),
                    torque_nm: c(q.torque_nm),
                    stiffness_nm_per_rad: c(q.stiffness_nm_per_rad),
                    curvature_nm_per_rad2: c(q.curvature_nm_per_rad2),
                    energy_j: c(q.energy_j),
                }),
            }),
        }
    }
}

#[inline(always)]
fn odd<S: Real>(x: S, f: impl FnOnce(S) -> S) -> S {
    if x < S::ZERO { -f(-x) } else { f(x) }
}

impl<S: Real> SpringLaw<S> {
    /// Motor-side spring torque `k_1(δ)`, N·m.
    #[inline]
    pub fn torque_nm(&self, deflection_rad: S) -> S {
        let d = deflection_rad;
        match self {
            SpringLaw::Linear { stiffness_nm_per_rad, .. } => *stiffness_nm_per_rad * d,
            SpringLaw::CubicHardening { stiffness_nm_per_rad, cubic_nm_per_rad3 } => {
                d * (*stiffness_nm_per_rad + *cubic_nm_per_rad3 * d * d)
            }
            SpringLaw::PiecewiseLinear(p) => odd(d, |a| {
                let q = p.piece_at(a);
                let x = a - q.start_rad;
                q.torque_nm + x * (q.stiffness_nm_per_rad + x * q.curvature_nm_per_rad2)
            }),
        }
    }

    /// Tangent stiffness `k_1'(δ)`, N·m/rad (continuous for every law).
    #[inline]
    pub fn stiffness_nm_per_rad(&self, deflection_rad: S) -> S {
        let d = deflection_rad;
        match self {
            SpringLaw::Linear { stiffness_nm_per_rad, .. } => *stiffness_nm_per_rad,
            SpringLaw::CubicHardening { stiffness_nm_per_rad, cubic_nm_per_rad3 } => {
                let three = S::ONE + S::ONE + S::ONE;
                *stiffness_nm_per_rad + three * *cubic_nm_per_rad3 * d * d
            }
            SpringLaw::PiecewiseLinear(p) => {
                let a = d.abs();
                let q = p.piece_at(a);
                let x = a - q.start_rad;
                q.stiffness_nm_per_rad + (x + x) * q.curvature_nm_per_rad2
            }
        }
    }

    /// The nonlinear remainder `k̃(δ) = k_1(δ) − K δ` (`K` the slope at zero) and its slope
    /// `k_1'(δ) − K`: what FF8's `r̄` keeps of the spring when `R` holds its linear part.
    /// Exactly zero for the linear law, without arithmetic.
    #[inline]
    pub fn nonlinear_remainder(&self, deflection_rad: S) -> (S, S) {
        match self {
            SpringLaw::Linear { .. } => (S::ZERO, S::ZERO),
            SpringLaw::CubicHardening { cubic_nm_per_rad3, .. } => {
                let d2 = deflection_rad * deflection_rad;
                let three = S::ONE + S::ONE + S::ONE;
                (*cubic_nm_per_rad3 * d2 * deflection_rad, three * *cubic_nm_per_rad3 * d2)
            }
            SpringLaw::PiecewiseLinear(p) => {
                let k = p.stiffness_nm_per_rad[0];
                (self.torque_nm(deflection_rad) - k * deflection_rad, self.stiffness_nm_per_rad(deflection_rad) - k)
            }
        }
    }

    /// Slope at zero deflection: the linear part used by the default `R` of FF8 (3.9).
    #[inline]
    pub fn stiffness_at_zero_nm_per_rad(&self) -> S {
        match self {
            SpringLaw::Linear { stiffness_nm_per_rad, .. } | SpringLaw::CubicHardening { stiffness_nm_per_rad, .. } => {
                *stiffness_nm_per_rad
            }
            SpringLaw::PiecewiseLinear(p) => p.stiffness_nm_per_rad[0],
        }
    }

    /// A lower bound on `k_1'` over all deflections (> 0 for every validated law).
    #[inline]
    pub fn min_stiffness_nm_per_rad(&self) -> S {
        match self {
            SpringLaw::Linear { stiffness_nm_per_rad, .. } | SpringLaw::CubicHardening { stiffness_nm_per_rad, .. } => {
                *stiffness_nm_per_rad
            }
            SpringLaw::PiecewiseLinear(p) => {
                let [k1, k2, k3] = p.stiffness_nm_per_rad;
                k1.min_of(k2).min_of(k3)
            }
        }
    }

    /// Stored energy `∫₀^δ k_1`, J (for the plant's energy balance).
    pub fn potential_energy_j(&self, deflection_rad: S) -> S {
        let d = deflection_rad;
        let half = S::ONE / (S::ONE + S::ONE);
        match self {
            SpringLaw::Linear { stiffness_nm_per_rad, .. } => half * *stiffness_nm_per_rad * d * d,
            SpringLaw::CubicHardening { stiffness_nm_per_rad, cubic_nm_per_rad3 } => {
                let quarter = half * half;
                d * d * (half * *stiffness_nm_per_rad + quarter * *cubic_nm_per_rad3 * d * d)
            }
            SpringLaw::PiecewiseLinear(p) => {
                let a = d.abs();
                let q = p.piece_at(a);
                let x = a - q.start_rad;
                let third = S::ONE / (S::ONE + S::ONE + S::ONE);
                q.energy_j
                    + x * (q.torque_nm + x * (half * q.stiffness_nm_per_rad + x * q.curvature_nm_per_rad2 * third))
            }
        }
    }

    /// Residual tolerance of [`Self::inverse`] at target torque `τ`: `16 ε |τ|` for floating
    /// point (zero target is solved exactly by `δ = 0`). A fixed-point scalar rounds by an
    /// absolute amount, so it adds `16 LSB · (1 + k')` (`k'` bounded over the Newton bracket):
    /// one LSB of deflection moves the torque by `k'` LSB, so nothing tighter is reachable.
    #[inline]
    pub fn inverse_residual_tolerance(&self, torque_nm: S) -> S {
        let sixteen = S::from_f64(16.0);
        let relative = sixteen * S::EPSILON * torque_nm.abs();
        // A constant condition: folded away for `f32`/`f64`, whose tolerance stays `16 ε |τ|`.
        if S::ABSOLUTE_RESOLUTION > S::ZERO {
            let bracket_end = torque_nm.abs() / self.min_stiffness_nm_per_rad();
            let slope = match self {
                SpringLaw::PiecewiseLinear(p) => {
                    let [k1, k2, k3] = p.stiffness_nm_per_rad;
                    // The blends' slopes lie between their segments'.
                    let k12 = if k1 > k2 { k1 } else { k2 };
                    if k12 > k3 { k12 } else { k3 }
                }
                _ => self.stiffness_nm_per_rad(bracket_end),
            };
            relative + sixteen * S::ABSOLUTE_RESOLUTION * (S::ONE + slope)
        } else {
            relative
        }
    }

    /// `δ` with `k_1(δ) = τ`: closed form for the linear law and on the straight pieces of the
    /// piecewise-linear law; the safeguarded Newton solve [`Self::newton_inverse`] for the cubic
    /// law (warm-started at `guess`) and inside the piecewise law's rounded corners (started
    /// from the tangent line of the piece).
    #[inline]
    pub fn inverse(&self, torque_nm: S, guess_rad: S) -> SpringInverse<S> {
        match self {
            SpringLaw::Linear { stiffness_nm_per_rad, compliance_rad_per_nm } => SpringInverse {
                deflection_rad: torque_nm.div_by_constant(*stiffness_nm_per_rad, *compliance_rad_per_nm),
                converged: true,
            },
            SpringLaw::CubicHardening { .. } => self.newton_inverse(torque_nm, guess_rad),
            SpringLaw::PiecewiseLinear(p) => {
                let q = p.piece_at_torque(torque_nm.abs());
                let linear = odd(torque_nm, |t| q.start_rad + (t - q.torque_nm) / q.stiffness_nm_per_rad);
                if q.curvature_nm_per_rad2 == S::ZERO {
                    SpringInverse { deflection_rad: linear, converged: true }
                } else {
                    self.newton_inverse(torque_nm, linear)
                }
            }
        }
    }

    /// Safeguarded Newton solve of `k_1(δ) = τ` for any law here (monotone, slope `≥ k_min > 0`).
    ///
    /// The root lies in the bracket between `0` and `τ / k_min`. Each iteration shrinks the
    /// bracket by the residual's sign and takes the Newton step if it stays strictly inside,
    /// else bisects — so it converges for every input, at most
    /// [`Real::NEWTON_MAX_ITERATIONS`] iterations, and stops early once the residual is within
    /// [`Self::inverse_residual_tolerance`]. `converged` reports the final residual check.
    pub fn newton_inverse(&self, torque_nm: S, guess_rad: S) -> SpringInverse<S> {
        let tolerance = self.inverse_residual_tolerance(torque_nm);
        let bound = torque_nm / self.min_stiffness_nm_per_rad();
        let (mut lo, mut hi) = if bound < S::ZERO { (bound, S::ZERO) } else { (S::ZERO, bound) };
        let half = S::ONE / (S::ONE + S::ONE);
        let mut x = if guess_rad > lo && guess_rad < hi { guess_rad } else { half * (lo + hi) };
        if !x.is_finite() {
            return SpringInverse { deflection_rad: S::ZERO, converged: false };
        }
        for _ in 0..S::NEWTON_MAX_ITERATIONS {
            let residual = self.torque_nm(x) - torque_nm;
            if residual.abs() <= tolerance {
                return SpringInverse { deflection_rad: x, converged: true };
            }
            if residual > S::ZERO {
                hi = x;
            } else {
                lo = x;
            }
            let next = x - residual / self.stiffness_nm_per_rad(x);
            x = if next > lo && next < hi { next } else { half * (lo + hi) };
        }
        let converged = (self.torque_nm(x) - torque_nm).abs() <= tolerance;
        SpringInverse { deflection_rad: x, converged }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: f64 = 100.0;

    fn harmonic() -> SpringLaw<f64> {
        // CSF-25-100-like catalog: K1 = 3.1e4, K2 = 5.0e4, K3 = 5.7e4 N·m/rad, T1 = 14, T2 = 48 N·m.
        SpringSpec::HarmonicDrive {
            k1_link_side_nm_per_rad: 3.1e4,
            k2_link_side_nm_per_rad: 5.0e4,
            k3_link_side_nm_per_rad: 5.7e4,
            t1_link_side_nm: 14.0,
            t2_link_side_nm: 48.0,
        }
        .to_motor_side(N, 0)
        .unwrap()
    }

    fn cubic() -> SpringLaw<f64> {
        SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad: 2.0e4, cubic_link_side_nm_per_rad3: 4.0e9 }
            .to_motor_side(N, 0)
            .unwrap()
    }

    #[test]
    fn link_side_catalog_maps_to_motor_side() {
        let s = SpringSpec::Linear { stiffness_link_side_nm_per_rad: 1.0e4 }.to_motor_side(N, 0).unwrap();
        // Link-side torque at link-side deflection φ: N k_1(N φ) = K_l φ.
        let phi = 1e-3;
        assert!((N * s.torque_nm(N * phi) - 1.0e4 * phi).abs() < 1e-12);
        let c = cubic();
        let phi = 2e-3;
        let tau_link = 2.0e4 * phi + 4.0e9 * phi * phi * phi;
        assert!((N * c.torque_nm(N * phi) - tau_link).abs() < 1e-9 * tau_link);
        let h = harmonic();
        // Link-side: at T1 the deflection is T1/K1; at T2 it is T1/K1 + (T2-T1)/K2.
        // Outside the rounded corners the curve is the catalog's three lines.
        let phi1 = 14.0 / 3.1e4;
        let phi2 = phi1 + 34.0 / 5.0e4;
        let link = |phi: f64| N * h.torque_nm(N * phi);
        assert!((link(0.5 * phi1) - 3.1e4 * 0.5 * phi1).abs() < 1e-9);
        assert!((link(0.5 * (phi1 + phi2)) - (14.0 + 5.0e4 * 0.5 * (phi2 - phi1))).abs() < 1e-9);
        assert!((link(-(phi2 + 1e-3)) + 48.0 + 5.7e4 * 1e-3).abs() < 1e-9);
        // At a breakpoint the blend sits (K2 − K1) h / 4 above it, h = 10 % of the shorter segment.
        let h1 = HARMONIC_DRIVE_CORNER_FRACTION * phi1.min(phi2 - phi1);
        assert!((link(phi1) - (14.0 + (5.0e4 - 3.1e4) * h1 / 4.0)).abs() < 1e-9);
        assert!((link(phi1) - 14.0) / 14.0 < 0.016);
    }

    #[test]
    fn stiffness_range_is_the_exact_extent_of_the_slope() {
        let h = harmonic();
        let SpringLaw::PiecewiseLinear(p) = h else { unreachable!() };
        let [k1, k2, k3] = p.stiffness_nm_per_rad;
        // Inside the first straight piece: exactly K1; past the last corner: K1 to K3.
        assert_eq!(h.stiffness_range_nm_per_rad(0.5 * p.pieces[1].start_rad), (k1, k1));
        assert_eq!(h.stiffness_range_nm_per_rad(2.0 * p.pieces[4].start_rad), (k1.min(k2), k3.max(k2)));
        let c = cubic();
        let SpringLaw::CubicHardening { stiffness_nm_per_rad: k, cubic_nm_per_rad3: k3c } = c else { unreachable!() };
        let (lo, hi) = c.stiffness_range_nm_per_rad(-0.2);
        assert!(lo == k && (hi - (k + 3.0 * k3c * 0.04)).abs() <= 1e-12 * hi, "({lo}, {hi})");
        // Dense samples of k_1' lie inside the range and reach both ends (to the sampling step).
        for law in [h, c] {
            for range in [0.01, 0.05, 0.08, 0.12, 0.3] {
                let (lo, hi) = law.stiffness_range_nm_per_rad(range);
                let (mut seen_lo, mut seen_hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for i in -4000..=4000 {
                    let s = law.stiffness_nm_per_rad(range * i as f64 / 4000.0);
                    assert!(s >= lo * (1.0 - 1e-12) && s <= hi * (1.0 + 1e-12), "{s} outside [{lo}, {hi}] at {range}");
                    seen_lo = seen_lo.min(s);
                    seen_hi = seen_hi.max(s);
                }
                assert!(
                    seen_lo - lo <= 1e-3 * hi && hi - seen_hi <= 1e-3 * hi,
                    "{range}: [{lo}, {hi}] vs [{seen_lo}, {seen_hi}]"
                );
                // k_1'' by central differences stays within the curvature bound.
                let bound = law.curvature_bound_nm_per_rad2(range);
                for i in -999..=999 {
                    let (d, e) = (range * i as f64 / 1000.0, 1e-7 * range);
                    let second = (law.stiffness_nm_per_rad(d + e) - law.stiffness_nm_per_rad(d - e)) / (2.0 * e);
                    assert!(second.abs() <= bound * (1.0 + 1e-6) + 1e-9 * hi / range, "{second} > {bound} at {d}");
                }
            }
        }
    }

    #[test]
    fn laws_are_odd_monotone_and_derivative_matches_torque() {
        for law in [harmonic(), cubic()] {
            let mut prev = f64::NEG_INFINITY;
            for i in -2000..=2000 {
                let d = i as f64 * 1e-4;
                let t = law.torque_nm(d);
                assert!(t > prev, "not increasing at {d}");
                prev = t;
                assert!((t + law.torque_nm(-d)).abs() <= 1e-12 * (1.0 + t.abs()));
                let h = 1e-8;
                let fd = (law.torque_nm(d + h) - law.torque_nm(d - h)) / (2.0 * h);
                let k = law.stiffness_nm_per_rad(d);
                // The tangent stiffness is the difference quotient everywhere (C¹ curve).
                assert!((fd - k).abs() <= 1e-5 * k, "{d}: {fd} vs {k}");
                assert!(k >= law.min_stiffness_nm_per_rad());
            }
        }
    }

    #[test]
    fn potential_energy_is_the_integral_of_torque() {
        for law in
            [harmonic(), cubic(), SpringLaw::Linear { stiffness_nm_per_rad: 3.0, compliance_rad_per_nm: 1.0 / 3.0 }]
        {
            for &d in &[-0.25, -0.05, 0.01, 0.08, 0.2] {
                // Simpson on a fine grid.
                let n = 20_000;
                let h = d / n as f64;
                let mut sum = law.torque_nm(0.0) + law.torque_nm(d);
                for i in 1..n {
                    let w = if i % 2 == 1 { 4.0 } else { 2.0 };
                    sum += w * law.torque_nm(i as f64 * h);
                }
                let integral = sum * h / 3.0;
                let e = law.potential_energy_j(d);
                assert!((e - integral).abs() <= 1e-7 * e.abs().max(1e-12), "{d}: {e} vs {integral}");
            }
        }
    }

    fn check_newton_residual<S: Real>(law: SpringLaw<S>, max_torque: f64) {
        let n = 4001;
        for i in 0..n {
            let tau = S::from_f64(-max_torque + 2.0 * max_torque * i as f64 / (n - 1) as f64);
            for guess in [S::ZERO, S::from_f64(1e3), -tau] {
                let inv = law.newton_inverse(tau, guess);
                let residual = (law.torque_nm(inv.deflection_rad) - tau).abs();
                assert!(inv.converged, "{law:?} τ={tau:?}");
                assert!(residual <= law.inverse_residual_tolerance(tau), "{law:?} τ={tau:?} r={residual:?}");
            }
        }
    }

    #[test]
    fn newton_residual_below_tolerance_over_the_range_for_every_nonlinear_spring() {
        // Range: ±5 × the second harmonic-drive breakpoint, motor side (well past T2), and a cubic
        // spring driven deep into its hardening region.
        let max_motor_torque = 5.0 * 48.0 / N;
        check_newton_residual(harmonic(), max_motor_torque);
        check_newton_residual(cubic(), max_motor_torque);
        check_newton_residual(harmonic().cast::<f32>(), max_motor_torque);
        check_newton_residual(cubic().cast::<f32>(), max_motor_torque);
        // Fixed point: the tolerance adds 16 LSB · (1 + k'), which the solve reaches too.
        check_newton_residual(harmonic().cast::<crate::Q32>(), max_motor_torque);
        check_newton_residual(cubic().cast::<crate::Q32>(), max_motor_torque);
    }

    #[test]
    fn closed_form_inverses_agree_with_newton() {
        let h = harmonic();
        for i in -100..=100 {
            let tau = i as f64 * 0.02;
            let a = h.inverse(tau, 0.0).deflection_rad;
            let b = h.newton_inverse(tau, 0.0).deflection_rad;
            assert!((a - b).abs() <= 1e-12 + 1e-9 * a.abs());
            assert!((h.torque_nm(a) - tau).abs() <= 1e-12);
        }
    }

    #[test]
    fn bad_catalog_data_is_rejected_with_the_field() {
        let e = SpringSpec::Linear { stiffness_link_side_nm_per_rad: -1.0 }.to_motor_side(N, 3).unwrap_err();
        assert_eq!(e, ConfigError::NotPositive { field: Field::SpringStiffness, joint: 3 });
        let e =
            SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad: 1.0, cubic_link_side_nm_per_rad3: f64::NAN }
                .to_motor_side(N, 1)
                .unwrap_err();
        assert_eq!(e, ConfigError::NonFinite { field: Field::SpringCubicCoefficient, joint: 1 });
        let e = SpringSpec::HarmonicDrive {
            k1_link_side_nm_per_rad: 1.0,
            k2_link_side_nm_per_rad: 1.0,
            k3_link_side_nm_per_rad: 1.0,
            t1_link_side_nm: 5.0,
            t2_link_side_nm: 5.0,
        }
        .to_motor_side(N, 2)
        .unwrap_err();
        assert_eq!(e, ConfigError::SpringBreakpointsNotIncreasing { joint: 2 });
    }

    #[test]
    fn linear_range_is_decided_from_the_law() {
        let linear = SpringSpec::Linear { stiffness_link_side_nm_per_rad: 1e4 }.to_motor_side(N, 0).unwrap();
        assert!(linear.is_linear() && linear.linear_range_rad() == f64::INFINITY);
        assert_eq!(cubic().linear_range_rad(), 0.0);
        let flat_cubic =
            SpringSpec::CubicHardening { stiffness_link_side_nm_per_rad: 2.0e4, cubic_link_side_nm_per_rad3: 0.0 }
                .to_motor_side(N, 0)
                .unwrap();
        assert!(flat_cubic.is_linear());
        let same = |k: f64| SpringSpec::HarmonicDrive {
            k1_link_side_nm_per_rad: 3.1e4,
            k2_link_side_nm_per_rad: k,
            k3_link_side_nm_per_rad: k,
            t1_link_side_nm: 14.0,
            t2_link_side_nm: 48.0,
        };
        assert!(same(3.1e4).to_motor_side(N, 0).unwrap().is_linear());
        // The law: the first corner lies beyond 0.05 motor-rad, where sampling saw none.
        let late = SpringSpec::HarmonicDrive {
            k1_link_side_nm_per_rad: 54e3,
            k2_link_side_nm_per_rad: 67e3,
            k3_link_side_nm_per_rad: 86e3,
            t1_link_side_nm: 29.0,
            t2_link_side_nm: 108.0,
        }
        .to_motor_side(120.0, 0)
        .unwrap();
        for h in [harmonic(), late, same(5.0e4).to_motor_side(N, 0).unwrap()] {
            let range = h.linear_range_rad();
            assert!(!h.is_linear() && range > 0.0 && range.is_finite());
            // Exactly linear inside, not beyond: the range is the law's, not an estimate.
            for f in [0.0, 0.3, 0.999_999] {
                assert_eq!(h.nonlinear_remainder(f * range).0, 0.0, "{h:?} at {f}");
            }
            assert_ne!(h.nonlinear_remainder(1.001 * range).0, 0.0, "{h:?}");
        }
        assert!(late.linear_range_rad() > 0.05);
    }
}
