//! The scalar the controller computes in.
//!
//! [`Real`] is deliberately small: the operations the per-tick step needs and nothing else, so a
//! fixed-point type implements it too ([`crate::fixed_point`]). Configuration is validated in
//! `f64` and converted once with [`Real::from_f64`]; the step never converts back.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// Scalar arithmetic used by the per-tick step.
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// Additive identity.
    const ZERO: Self;
    /// Multiplicative identity.
    const ONE: Self;
    /// Machine epsilon (spacing of representable numbers at 1).
    const EPSILON: Self;
    /// Spacing of representable numbers that does not shrink with magnitude: the LSB of a
    /// fixed-point type; zero for floating point, whose spacing is relative ([`Self::EPSILON`]).
    /// Tolerances that must survive rounding (the spring inverse's residual) add a few of these.
    const ABSOLUTE_RESOLUTION: Self;
    /// Iteration cap of the safeguarded Newton solve of nonlinear spring inverses (FF7).
    const NEWTON_MAX_ITERATIONS: u32;

    /// Conversion from configuration data (done once, at validation).
    fn from_f64(value: f64) -> Self;
    /// Conversion for logging and host-side checks (never used by the step).
    fn to_f64(self) -> f64;
    /// `false` for NaN and ±∞ — for a saturating fixed-point type, `false` at its two rails,
    /// which is where NaN, ±∞ and every overflow end up.
    fn is_finite(self) -> bool;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `(sin x, cos x)`. For `f32` this is [`sin_cos_f32`], see its accuracy statement.
    fn sin_cos(self) -> (Self, Self);

    /// `self / divisor`, where `reciprocal = 1 / divisor` was computed once at validation.
    /// Floating point divides (so results stay those of IEEE division); a fixed-point scalar
    /// multiplies by the reciprocal instead of running a long division (hundreds of
    /// instructions on a Cortex-M0+).
    #[inline(always)]
    fn div_by_constant(self, divisor: Self, reciprocal: Self) -> Self {
        let _ = reciprocal;
        self / divisor
    }

    /// The conversion of a positive bound rounded down: the representable value nearest to
    /// `value` that is not above it (a torque limit that rounds up would let the clamp exceed the
    /// configured limit: an `f32` limit of `0.1` is `0.10000000149`). Configuration data only
    /// (done once, at validation); a `value` whose rounding validation accepts (within
    /// [`COEFFICIENT_MAX_RELATIVE_ROUNDING`]) is reached within a few steps, and the search is
    /// bounded whatever `value` is.
    fn from_f64_not_above(value: f64) -> Self {
        let mut s = Self::from_f64(value);
        let mut step = libm::fabs(value) * f64::EPSILON;
        // 64 doublings take the step from one f64 ulp of `value` past `value` itself.
        for _ in 0..64 {
            if s.to_f64() <= value {
                break;
            }
            s = Self::from_f64(value - step);
            step *= 2.0;
        }
        s
    }

    /// Smaller of two values (`self` if they compare equal or unordered).
    #[inline(always)]
    fn min_of(self, other: Self) -> Self {
        if other < self { other } else { self }
    }
    /// Clamp into `[-limit, limit]`; returns the value and whether it was clamped.
    #[inline(always)]
    fn clamp_symmetric(self, limit: Self) -> (Self, bool) {
        if self > limit {
            (limit, true)
        } else if self < -limit {
            (-limit, true)
        } else {
            (self, false)
        }
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const EPSILON: Self = f64::EPSILON;
    const ABSOLUTE_RESOLUTION: Self = 0.0;
    const NEWTON_MAX_ITERATIONS: u32 = 48;

    #[inline(always)]
    fn from_f64(value: f64) -> Self {
        value
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        libm::fabs(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        libm::sincos(self)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const EPSILON: Self = f32::EPSILON;
    const ABSOLUTE_RESOLUTION: Self = 0.0;
    const NEWTON_MAX_ITERATIONS: u32 = 32;

    #[inline(always)]
    fn from_f64(value: f64) -> Self {
        value as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        libm::fabsf(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        sin_cos_f32(self)
    }
}

/// Largest relative rounding a coefficient (gain, stiffness, gear ratio and its inverse, filter
/// coefficient, spring breakpoint) or a limit may suffer in the controller's scalar: its
/// relative error becomes the relative error of a torque term or of a fault threshold. `f32`
/// rounds by ≤ 6e-8; `I32F32` by ≤ 2.3e-10 / |value|, i.e. ≤ 1e-7 for every coefficient of the
/// shipped arms; `I16F16` passes only coefficients ≥ 7.6e-4. [`crate::Config::validate`]
/// checks it; also at `fw_core::config::COEFFICIENT_MAX_RELATIVE_ROUNDING`.
pub const COEFFICIENT_MAX_RELATIVE_ROUNDING: f64 = 0.01;

/// Largest `|x|` for which [`sin_cos_f32`] keeps its stated accuracy. Link-angle limits in a
/// configuration are checked against it.
pub const SIN_COS_F32_ACCURATE_RANGE_RAD: f64 = 1024.0;

/// Beyond this `|x|` the Cody–Waite reduction of [`sin_cos_f32`] is no longer exact.
pub const SIN_COS_F32_REDUCTION_LIMIT_RAD: f32 = 6000.0;

// π/2 split for Cody–Waite range reduction: the high part has 12 significant bits so `k * HI`
// is exact for |k| < 2^12, i.e. |x| up to ~6400 rad.
const FRAC_PI_2_HI: f32 = 1.570_312_5; // 3216 / 2^11, exact
#[allow(clippy::excessive_precision)]
const FRAC_PI_2_LO: f32 = 4.838_267_949e-4; // π/2 − HI, rounded to f32

// Digits kept as published so the constants can be checked against the source.
// Minimax kernels on [−π/4, π/4] (the coefficients of musl's __sindf / __cosdf).
#[allow(clippy::excessive_precision)]
const SIN_C1: f32 = -0.166_666_666_416_265_24;
#[allow(clippy::excessive_precision)]
const SIN_C2: f32 = 0.008_333_329_385_889_463;
#[allow(clippy::excessive_precision)]
const SIN_C3: f32 = -0.000_198_393_348_360_966_32;
#[allow(clippy::excessive_precision)]
const SIN_C4: f32 = 2.718_311_493_989_822e-6;
#[allow(clippy::excessive_precision)]
const COS_C1: f32 = -0.499_999_997_251_031;
#[allow(clippy::excessive_precision)]
const COS_C2: f32 = 0.041_666_623_323_739_06;
#[allow(clippy::excessive_precision)]
const COS_C3: f32 = -0.001_388_676_377_460_993;
#[allow(clippy::excessive_precision)]
const COS_C4: f32 = 2.439_044_879_627_741e-5;

/// `(sin x, cos x)` in single precision without software double arithmetic.
///
/// Cody–Waite reduction by π/2 and degree-9/8 minimax polynomials, evaluated in `f32`; about
/// thirty floating-point instructions (vs ~1,250 for `libm::sinf` on a Cortex-M4F).
/// Accuracy, measured against `f64` in this crate's tests: absolute error ≤ 2.5e-7 for
/// `|x| ≤` [`SIN_COS_F32_ACCURATE_RANGE_RAD`]. Beyond that the result stays finite and in
/// `[-1, 1]` but loses accuracy, and beyond [`SIN_COS_F32_REDUCTION_LIMIT_RAD`] it is the
/// constant `(0, 1)`; non-finite input gives NaN.
#[inline]
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    if x.is_nan() || libm::fabsf(x) > SIN_COS_F32_REDUCTION_LIMIT_RAD {
        return if x.is_finite() { (0.0, 1.0) } else { (f32::NAN, f32::NAN) };
    }
    let y = x * core::f32::consts::FRAC_2_PI;
    // `as` saturates, so huge inputs cannot overflow the quadrant count.
    let k = if y >= 0.0 { (y + 0.5) as i32 } else { (y - 0.5) as i32 };
    let kf = k as f32;
    let r = (x - kf * FRAC_PI_2_HI) - kf * FRAC_PI_2_LO;
    let r2 = r * r;
    let s = r + r * r2 * (SIN_C1 + r2 * (SIN_C2 + r2 * (SIN_C3 + r2 * SIN_C4)));
    let c = 1.0 + r2 * (COS_C1 + r2 * (COS_C2 + r2 * (COS_C3 + r2 * COS_C4)));
    match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// A dual number `re + du·ε`, `ε² = 0`: evaluating a function on `x + v·ε` yields its value and
/// its directional derivative `∇f(x)·v` in one pass. Used for the gravity rate `∇g_l(θ_l)·θ̇_l`
/// that (5.31) and the FF8 velocity need, so the derivative is never a second hand-written
/// formula.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dual<S> {
    /// Value.
    pub re: S,
    /// Directional derivative.
    pub du: S,
}

impl<S: Real> Dual<S> {
    /// `re + du·ε`.
    #[inline(always)]
    pub fn new(re: S, du: S) -> Self {
        Self { re, du }
    }
}

impl<S: Real> PartialOrd for Dual<S> {
    #[inline(always)]
    fn partial_cmp(&self, other: &Self) -> Option<core::cmp::Ordering> {
        self.re.partial_cmp(&other.re)
    }
}

impl<S: Real> Add for Dual<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.du + o.du)
    }
}
impl<S: Real> Sub for Dual<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.du - o.du)
    }
}
impl<S: Real> Mul for Dual<S> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self::new(self.re * o.re, self.re * o.du + self.du * o.re)
    }
}
impl<S: Real> Div for Dual<S> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let q = self.re / o.re;
        Self::new(q, (self.du - q * o.du) / o.re)
    }
}
impl<S: Real> Neg for Dual<S> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.re, -self.du)
    }
}
impl<S: Real> AddAssign for Dual<S> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<S: Real> SubAssign for Dual<S> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}
impl<S: Real> MulAssign for Dual<S> {
    #[inline(always)]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl<S: Real> Real for Dual<S> {
    const ZERO: Self = Self { re: S::ZERO, du: S::ZERO };
    const ONE: Self = Self { re: S::ONE, du: S::ZERO };
    const EPSILON: Self = Self { re: S::EPSILON, du: S::ZERO };
    const ABSOLUTE_RESOLUTION: Self = Self { re: S::ABSOLUTE_RESOLUTION, du: S::ZERO };
    const NEWTON_MAX_ITERATIONS: u32 = S::NEWTON_MAX_ITERATIONS;

    #[inline(always)]
    fn from_f64(value: f64) -> Self {
        Self::new(S::from_f64(value), S::ZERO)
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self.re.to_f64()
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        self.re.is_finite() && self.du.is_finite()
    }
    #[inline(always)]
    fn abs(self) -> Self {
        if self.re < S::ZERO { -self } else { self }
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (Self::new(s, c * self.du), Self::new(c, -(s * self.du)))
    }
}

/// Scalars that can be built from, and scaled by, a constant of the base scalar `S`: `S` itself
/// and [`Dual<S>`]. Lets one generic kernel run on plain values or on dual numbers while its
/// constant tables stay in `S` (scaling a dual by a constant costs two multiplies, not three).
pub trait Lift<S: Real>: Real {
    /// The constant `k` (zero derivative).
    fn lift(k: S) -> Self;
    /// `self · k` for a constant `k`.
    fn scale(self, k: S) -> Self;
}

impl<S: Real> Lift<S> for S {
    #[inline(always)]
    fn lift(k: S) -> Self {
        k
    }
    #[inline(always)]
    fn scale(self, k: S) -> Self {
        self * k
    }
}

impl<S: Real> Lift<S> for Dual<S> {
    #[inline(always)]
    fn lift(k: S) -> Self {
        Self::new(k, S::ZERO)
    }
    #[inline(always)]
    fn scale(self, k: S) -> Self {
        Self::new(self.re * k, self.du * k)
    }
}

/// Hyper-dual numbers: a function evaluated on `X = (x + ẋε₂) + (ẋ + ẍε₂)ε₁` yields
/// `d²f(x(t))/dt²` in the `ε₁ε₂` part (`X.du.du`), so a time jet of second order runs through the
/// same generic kernel (host-side exact inverse dynamics).
impl<S: Real> Lift<S> for Dual<Dual<S>> {
    #[inline(always)]
    fn lift(k: S) -> Self {
        Self::new(Dual::new(k, S::ZERO), Dual::new(S::ZERO, S::ZERO))
    }
    #[inline(always)]
    fn scale(self, k: S) -> Self {
        Self::new(self.re.scale(k), self.du.scale(k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_f32_accuracy_over_documented_range() {
        let mut worst = 0.0f64;
        let n = 2_000_000;
        for i in 0..=n {
            let x = -SIN_COS_F32_ACCURATE_RANGE_RAD + 2.0 * SIN_COS_F32_ACCURATE_RANGE_RAD * (i as f64) / (n as f64);
            let xf = x as f32;
            let (s, c) = sin_cos_f32(xf);
            let (se, ce) = libm::sincos(f64::from(xf));
            worst = worst.max((f64::from(s) - se).abs()).max((f64::from(c) - ce).abs());
        }
        assert!(worst <= 2.5e-7, "worst abs error {worst:e}");
    }

    #[test]
    fn sin_cos_f32_quadrant_boundaries_and_symmetry() {
        for k in -40..=40 {
            let x = (k as f32) * core::f32::consts::FRAC_PI_4;
            let (s, c) = sin_cos_f32(x);
            let (sn, cn) = sin_cos_f32(-x);
            assert!((s + sn).abs() <= 1e-7 && (c - cn).abs() <= 1e-7);
            assert!((s * s + c * c - 1.0).abs() <= 4e-7);
        }
    }

    #[test]
    fn sin_cos_f32_huge_and_non_finite_inputs_do_not_panic() {
        for x in [1e30f32, -1e30, f32::MAX, f32::MIN] {
            let (s, c) = sin_cos_f32(x);
            assert!(s.is_finite() && c.is_finite() && s.abs() <= 1.0 && c.abs() <= 1.0);
        }
        let (s, c) = sin_cos_f32(f32::NAN);
        assert!(s.is_nan() && c.is_nan());
        assert!(!sin_cos_f32(f32::INFINITY).0.is_finite());
    }

    #[test]
    fn dual_numbers_give_directional_derivatives() {
        // f(x) = sin(x)·x / (1 + x²); compare with a central difference.
        fn f<T: Real>(x: T) -> T {
            let (s, _) = x.sin_cos();
            s * x / (T::ONE + x * x)
        }
        let x = 0.7f64;
        let d = f(Dual::new(x, 1.0)).du;
        let h = 1e-6;
        let fd = (f(x + h) - f(x - h)) / (2.0 * h);
        assert!((d - fd).abs() < 1e-9, "{d} vs {fd}");
    }

    #[test]
    fn hyper_dual_numbers_give_second_time_derivatives() {
        // x(t) = t³ through f(x) = sin(x)·x: d²f/dt² against the closed form at t = 0.9.
        fn f<T: Lift<f64>>(x: T) -> T {
            let (s, _) = x.sin_cos();
            s * x
        }
        let t = 0.9f64;
        let (x, xd, xdd) = (t * t * t, 3.0 * t * t, 6.0 * t);
        let jet = Dual::new(Dual::new(x, xd), Dual::new(xd, xdd));
        let y = f(jet);
        let (fp, fpp) = (x.sin() + x * x.cos(), 2.0 * x.cos() - x * x.sin());
        assert!((y.re.re - x * x.sin()).abs() < 1e-12);
        assert!((y.re.du - fp * xd).abs() < 1e-12 && (y.du.re - fp * xd).abs() < 1e-12);
        let expected = fpp * xd * xd + fp * xdd;
        assert!((y.du.du - expected).abs() < 1e-10, "{} vs {expected}", y.du.du);
        assert_eq!(<Dual<Dual<f64>> as Lift<f64>>::lift(2.0).scale(3.0).re.re, 6.0);
    }
}
