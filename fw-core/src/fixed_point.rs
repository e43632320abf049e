//! Fixed-point scalars for MCUs without an FPU (Cortex-M0+/M3): [`Sat<F>`], a number of the
//! `fixed` crate whose every operation saturates instead of wrapping or panicking, implementing
//! [`Real`] so the whole controller runs on it unchanged.
//!
//! [`Q32`] (`I32F32`: range ±2.1e9, resolution 2.3e-10) is the shipped format. [`Q16`]
//! (`I16F16`: ±32768, 1.5e-5) is kept to show, with numbers, where 32-bit storage fails
//! (`docs/fixed-point.md`).
//!
//! **One format for every signal.** The controller is generic over one scalar, so one Q format
//! must hold every signal's range *and* resolution: motor angles `N θ_l` of hundreds of rad and
//! motor velocities of thousands of rad/s on one side; velocity gains of `2e-3` N·m·s/rad,
//! `1/N ≈ 1e-2` and `1/(K N) ≈ 5e-3` on the other, whose relative quantization becomes relative
//! torque error. That is ~17 integer bits plus ~22 fraction bits: no 32-bit format has both, so
//! the storage is 64 bits and the split is the `fixed` crate's `I32F32`. Validation
//! ([`crate::Config::validate`]) rejects, with a typed error, every configuration value that the
//! format cannot hold or cannot resolve to 1 %
//! ([`crate::scalar::COEFFICIENT_MAX_RELATIVE_ROUNDING`]).
//!
//! **What "finite" means.** Fixed point has no NaN or infinity. Their place is taken by the two
//! rails, `MIN` and `MAX`: [`Real::from_f64`] maps NaN and −∞ to `MIN` and +∞ (and every
//! out-of-range value) to the nearer rail, and every operation that overflows saturates to one.
//! [`Real::is_finite`] is `false` exactly at the rails, so the step's fault codes keep their
//! meaning: a measurement at a rail is `MeasurementNonFinite` (its conversion overflowed or was
//! NaN), a torque at a rail is `OutputNonFinite` (an intermediate overflowed), and the range
//! checks against the configured limits apply unchanged.
//!
//! **Rounding.** Products and quotients truncate toward −∞ (the `fixed` crate's choice), sums
//! are exact unless they saturate; conversions from `f64` round to nearest.
//!
//! **Trigonometry** ([`sin_cos_q32`]) is integer-only: an exact binary-angle reduction, a
//! 257-entry quarter-wave sine table computed at compile time, and the angle-addition formula
//! with a cubic correction; absolute error ≤ [`SIN_COS_Q32_MAX_ERROR`] over the whole `I32F32`
//! range (measured in this module's tests).

use crate::scalar::Real;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};
use fixed::types::{I16F16, I32F32};

/// A `fixed` number with saturating arithmetic: `+ − × ÷` and negation never wrap and never
/// panic (division by zero gives the rail of the dividend's sign, `0/0 = 0`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(transparent)]
pub struct Sat<F>(F);

/// The shipped fixed-point scalar: `I32F32`, 64-bit storage, 32 fraction bits.
pub type Q32 = Sat<I32F32>;
/// `I16F16`, 32-bit storage: too coarse for the controller's gains (see the module docs).
pub type Q16 = Sat<I16F16>;

/// Fraction bits of [`Q32`]: one LSB is `2^-32` of the signal's SI unit (rad, rad/s, N·m, …).
pub const Q32_FRAC_BITS: u32 = 32;
/// Fraction bits of [`Q16`].
pub const Q16_FRAC_BITS: u32 = 16;

impl<F> Sat<F> {
    /// Wrap a `fixed` value.
    pub const fn new(value: F) -> Self {
        Self(value)
    }
    /// The `fixed` value.
    pub const fn get(self) -> F
    where
        F: Copy,
    {
        self.0
    }
}

impl Q32 {
    /// From raw bits: `bits · 2^-32` (e.g. an encoder count times a scale computed once).
    pub const fn from_bits(bits: i64) -> Self {
        Self(I32F32::from_bits(bits))
    }
    /// Raw bits (`value · 2^32`).
    pub const fn to_bits(self) -> i64 {
        self.0.to_bits()
    }
}

impl Q16 {
    /// From raw bits: `bits · 2^-16`.
    pub const fn from_bits(bits: i32) -> Self {
        Self(I16F16::from_bits(bits))
    }
    /// Raw bits (`value · 2^16`).
    pub const fn to_bits(self) -> i32 {
        self.0.to_bits()
    }
}

/// ARMv6-M (Cortex-M0/M0+) has no 32×32→64 multiply (`MULS` keeps the low word) and LLVM
/// calls `__aeabi_lmul`, a full 64×64 multiply, for every widening product; 16×16 partial
/// products are several times cheaper there. ARMv6-M is the Arm target without 32-bit atomics.
const NO_WIDENING_MULTIPLY: bool = cfg!(all(target_arch = "arm", not(target_has_atomic = "32")));

/// `(a · b) >> 32` for unsigned 32-bit `a`, `b`.
#[inline(always)]
fn mul_u32_high(a: u32, b: u32) -> u32 {
    if NO_WIDENING_MULTIPLY { mul_u32_high_by_halves(a, b) } else { ((u64::from(a) * u64::from(b)) >> 32) as u32 }
}

/// [`mul_u32_high`] from four 16×16 products (the ARMv6-M form; tested on every target). The
/// cross terms are summed in 64 bits: the textbook 32-bit carry form is recognized by LLVM as a
/// multiply-high and turned back into `__aeabi_lmul`.
#[inline(always)]
fn mul_u32_high_by_halves(a: u32, b: u32) -> u32 {
    let (a0, a1, b0, b1) = (a & 0xFFFF, a >> 16, b & 0xFFFF, b >> 16);
    let cross = u64::from(a0 * b1) + u64::from(a1 * b0) + u64::from((a0 * b0) >> 16);
    (a1 * b1).wrapping_add((cross >> 16) as u32)
}

/// `s · u` for `|s| ≤ 2^15` (exact).
#[inline(always)]
fn mul_small_u32(s: i32, u: u32) -> i64 {
    if NO_WIDENING_MULTIPLY { mul_small_u32_by_halves(s, u) } else { i64::from(s) * i64::from(u) }
}

/// [`mul_small_u32`] from two 32-bit products (the ARMv6-M form; tested on every target):
/// `|s| · (2^16 − 1) < 2^31`, so both halves fit `i32`.
#[inline(always)]
fn mul_small_u32_by_halves(s: i32, u: u32) -> i64 {
    let low = s * (u & 0xFFFF) as i32;
    let high = s * (u >> 16) as i32;
    (i64::from(high) << 16) + i64::from(low)
}

/// Operands below this magnitude (`2^47` in bits, i.e. `|x| < 32768`) take the fast path of
/// [`mul_q32_bits`]: every controller signal of the shipped arms does.
const Q32_SMALL_BITS: i64 = 1 << 47;

/// `floor(a·b / 2^32)` saturated to `i64`: the `I32F32` product, bit-identical to `fixed`'s
/// `saturating_mul` (a test checks) but without its 128-bit overflow-checked multiply (a library
/// call of ~150 instructions on Cortex-M). With `|a|, |b| < 2^15` it is four partial products in
/// 64-bit arithmetic that cannot overflow (about 25 instructions on a Cortex-M3); larger operands
/// take the exact 128-bit path and saturate.
#[inline]
pub fn mul_q32_bits(a: i64, b: i64) -> i64 {
    let small = |x: i64| (x.wrapping_add(Q32_SMALL_BITS) as u64) < (2 * Q32_SMALL_BITS) as u64;
    if small(a) && small(b) {
        let (ah, al) = ((a >> 32) as i32, a as u32);
        let (bh, bl) = ((b >> 32) as i32, b as u32);
        // |ah bh| < 2^30, |ah bl|, |al bh| < 2^47: the sum stays below 2^63.
        return (i64::from(ah * bh) << 32)
            + mul_small_u32(ah, bl)
            + mul_small_u32(bh, al)
            + i64::from(mul_u32_high(al, bl));
    }
    mul_q32_bits_wide(a, b)
}

/// The general case of [`mul_q32_bits`], kept out of line.
#[inline(never)]
#[cold]
fn mul_q32_bits_wide(a: i64, b: i64) -> i64 {
    let (ah, al) = (a >> 32, a & 0xFFFF_FFFF);
    let (bh, bl) = (b >> 32, b & 0xFFFF_FFFF);
    // Every partial product fits i64/u64: |ah|, |bh| ≤ 2^31, al, bl < 2^32.
    let low = ((al as u64 * bl as u64) >> 32) as i64;
    let mid = i128::from(ah * bl) + i128::from(al * bh) + i128::from(low);
    let total = (i128::from(ah * bh) << 32) + mid;
    if total > i128::from(i64::MAX) {
        i64::MAX
    } else if total < i128::from(i64::MIN) {
        i64::MIN
    } else {
        total as i64
    }
}

/// `a·2^32 / b` truncated toward zero and saturated (`b = 0`: the rail of `a`'s sign, `0/0 = 0`):
/// the `I32F32` quotient, bit-identical to `fixed`'s `checked_div` where that is `Some` (a test
/// checks). A numerator below `2^31` — every one in the step — needs one 64-by-64 division
/// instead of a 128-by-128 one.
#[inline]
pub fn div_q32_bits(a: i64, b: i64) -> i64 {
    let (ua, ub) = (a.unsigned_abs(), b.unsigned_abs());
    if ub != 0 && ua < 1 << 31 {
        // ua · 2^32 < 2^63: exact, and the quotient fits.
        let q = ((ua << 32) / ub) as i64;
        return if (a < 0) != (b < 0) { -q } else { q };
    }
    div_q32_bits_wide(a, b)
}

/// The general case of [`div_q32_bits`], kept out of line.
#[inline(never)]
#[cold]
fn div_q32_bits_wide(a: i64, b: i64) -> i64 {
    match I32F32::from_bits(a).checked_div(I32F32::from_bits(b)) {
        Some(q) => q.to_bits(),
        None if a == 0 => 0,
        None if (a < 0) != (b < 0) => i64::MIN,
        None => i64::MAX,
    }
}

/// `a·2^16 / b` for `I16F16`, saturated like [`div_q32_bits`] (`fixed`'s 64-bit quotient).
#[inline]
pub fn div_q16_bits(a: i32, b: i32) -> i32 {
    match I16F16::from_bits(a).checked_div(I16F16::from_bits(b)) {
        Some(q) => q.to_bits(),
        None if a == 0 => 0,
        None if (a < 0) != (b < 0) => i32::MIN,
        None => i32::MAX,
    }
}

/// `floor(a·b / 2^16)` saturated to `i32`: the `I16F16` product from one 32×32→64 multiply
/// (exact, cannot overflow), bit-identical to `fixed`'s `saturating_mul`.
#[inline]
pub fn mul_q16_bits(a: i32, b: i32) -> i32 {
    let p = (i64::from(a) * i64::from(b)) >> Q16_FRAC_BITS;
    if p > i64::from(i32::MAX) {
        i32::MAX
    } else if p < i64::from(i32::MIN) {
        i32::MIN
    } else {
        p as i32
    }
}

macro_rules! saturating_real {
    ($fixed:ty, $mul:path, $div:path, $newton:expr, $to_q32:expr, $from_q32:expr) => {
        impl Add for Sat<$fixed> {
            type Output = Self;
            #[inline(always)]
            fn add(self, o: Self) -> Self {
                Self(self.0.saturating_add(o.0))
            }
        }
        impl Sub for Sat<$fixed> {
            type Output = Self;
            #[inline(always)]
            fn sub(self, o: Self) -> Self {
                Self(self.0.saturating_sub(o.0))
            }
        }
        impl Mul for Sat<$fixed> {
            type Output = Self;
            #[inline(always)]
            fn mul(self, o: Self) -> Self {
                Self(<$fixed>::from_bits($mul(self.0.to_bits(), o.0.to_bits())))
            }
        }
        impl Div for Sat<$fixed> {
            type Output = Self;
            /// Saturating, never panics: a zero divisor or an overflowing quotient gives the rail
            /// of the quotient's sign; `0 / 0 = 0`.
            #[inline]
            fn div(self, o: Self) -> Self {
                Self(<$fixed>::from_bits($div(self.0.to_bits(), o.0.to_bits())))
            }
        }
        impl Neg for Sat<$fixed> {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                Self(self.0.saturating_neg())
            }
        }
        impl AddAssign for Sat<$fixed> {
            #[inline(always)]
            fn add_assign(&mut self, o: Self) {
                *self = *self + o;
            }
        }
        impl SubAssign for Sat<$fixed> {
            #[inline(always)]
            fn sub_assign(&mut self, o: Self) {
                *self = *self - o;
            }
        }
        impl MulAssign for Sat<$fixed> {
            #[inline(always)]
            fn mul_assign(&mut self, o: Self) {
                *self = *self * o;
            }
        }

        impl Real for Sat<$fixed> {
            const ZERO: Self = Self(<$fixed>::ZERO);
            const ONE: Self = Self(<$fixed>::ONE);
            const EPSILON: Self = Self(<$fixed>::DELTA);
            const ABSOLUTE_RESOLUTION: Self = Self(<$fixed>::DELTA);
            const NEWTON_MAX_ITERATIONS: u32 = $newton;

            /// Round to nearest; NaN and −∞ give `MIN`, +∞ and values beyond the range the
            /// nearer rail (validation rejects configuration values that would).
            #[inline]
            fn from_f64(value: f64) -> Self {
                match <$fixed>::checked_from_num(value) {
                    Some(x) => Self(x),
                    None if value > 0.0 => Self(<$fixed>::MAX),
                    None => Self(<$fixed>::MIN),
                }
            }
            #[inline]
            fn to_f64(self) -> f64 {
                self.0.to_num::<f64>()
            }
            /// `false` at the rails (see the module docs).
            #[inline(always)]
            fn is_finite(self) -> bool {
                self.0 != <$fixed>::MIN && self.0 != <$fixed>::MAX
            }
            #[inline(always)]
            fn abs(self) -> Self {
                Self(self.0.saturating_abs())
            }
            /// One multiply: the reciprocal is exact to half an LSB.
            #[inline(always)]
            fn div_by_constant(self, _divisor: Self, reciprocal: Self) -> Self {
                self * reciprocal
            }
            /// [`sin_cos_q32`], on the value widened to `I32F32` (exact).
            #[inline]
            fn sin_cos(self) -> (Self, Self) {
                let (s, c) = sin_cos_q32(($to_q32)(self.0.to_bits()));
                (Self(<$fixed>::from_bits(($from_q32)(s))), Self(<$fixed>::from_bits(($from_q32)(c))))
            }
        }
    };
}

// Bisection alone needs log2(bracket / LSB) ≈ 32 halvings for a bracket of 1 rad in I32F32;
// Newton steps converge in a handful where they apply.
saturating_real!(I32F32, mul_q32_bits, div_q32_bits, 40, |bits: i64| bits, |q32: i64| q32);
saturating_real!(
    I16F16,
    mul_q16_bits,
    div_q16_bits,
    24,
    |bits: i32| i64::from(bits) << (Q32_FRAC_BITS - Q16_FRAC_BITS),
    // |sin|, |cos| ≤ 1 + 2^-31, so the rounded value always fits 16.16.
    |q32: i64| ((q32 + (1 << (Q32_FRAC_BITS - Q16_FRAC_BITS - 1))) >> (Q32_FRAC_BITS - Q16_FRAC_BITS)) as i32
);

/// `round(2π · 2^32)`: one turn in [`Q32`] bits (0.04 LSB too small per turn).
pub const TURN_Q32_BITS: i64 = 26_986_075_409;

/// A multi-turn encoder count as a [`Q32`] angle, rad, for `2^bits_per_turn` counts per turn
/// (`bits_per_turn ≤ 24`). Whole turns times [`TURN_Q32_BITS`] plus the count within the turn
/// times one turn, shifted: exact to 1 LSB plus 0.04 LSB per turn, where multiplying by a
/// rounded "rad per count" constant would err by `count · 2^-33` (2e-4 rad after 100 turns of a
/// 14-bit encoder). Beyond `±2^31` rad it saturates (and the step faults on the motor-angle
/// limit long before).
#[inline]
pub fn angle_from_counts(count: i64, bits_per_turn: u32) -> Q32 {
    let bits = bits_per_turn.min(24);
    let turns = count >> bits;
    let within = count & ((1i64 << bits) - 1);
    // |turns| < 2^26 keeps turns · TURN_Q32_BITS (< 2^35 per turn) below 2^61.
    if turns.unsigned_abs() >= 1 << 26 {
        return Q32::new(if turns < 0 { I32F32::MIN } else { I32F32::MAX });
    }
    Q32::from_bits(turns * TURN_Q32_BITS + ((within * TURN_Q32_BITS) >> bits))
}

/// Segments of the quarter-wave sine table; the remainder `b < π/(2·SEGMENTS)` is left to a
/// cubic.
pub const SIN_TABLE_SEGMENTS: usize = 256;
/// Fraction bits of the table entries: unsigned Q1.31, so `sin(π/2) = 1` is exactly `2^31`.
pub const SIN_TABLE_FRAC_BITS: u32 = 31;
/// Largest absolute error of [`sin_cos_q32`] for any `I32F32` input, as measured by this
/// module's tests (a sweep of ±1024 rad plus large multi-turn angles: 1.03e-9), with margin.
pub const SIN_COS_Q32_MAX_ERROR: f64 = 1.5e-9;

/// `round(2^64 / 2π)`: one radian in units of `2^-64` turn (the binary angle of the integer part).
const TURNS_PER_RAD_Q64: u64 = 2_935_890_503_282_001_226;
/// `round(2^34 / 2π)`: one radian in units of `2^-64` turn, for the 32 fraction bits, with two
/// guard bits (`(lo · this) >> 2`).
const TURNS_PER_RAD_Q32_GUARD2: u64 = 2_734_261_102;
/// `round(π · 2^30)`: one table segment (`π/512` rad) in units of `2^-39` rad.
const SEGMENT_RAD_Q39: u64 = 3_373_259_426;
/// `round(2^32 / 6)`.
const ONE_SIXTH_Q32: i64 = 715_827_883;
/// Binary-angle bits: 2 for the quadrant, 8 for the segment, the rest is the remainder.
const QUADRANT_SHIFT: u32 = 62;
const SEGMENT_SHIFT: u32 = QUADRANT_SHIFT - SIN_TABLE_SEGMENTS.trailing_zeros();

/// `sin(k π / 512)`, `k = 0..=256`, in unsigned Q1.31, rounded to nearest — computed at compile
/// time by a Taylor series in `f64` (truncation below 1e-24 on `[0, π/2]`; a test checks every
/// entry against `libm::sin`).
static SIN_TABLE: [u32; SIN_TABLE_SEGMENTS + 1] = sin_table();

const fn sin_table() -> [u32; SIN_TABLE_SEGMENTS + 1] {
    let mut table = [0u32; SIN_TABLE_SEGMENTS + 1];
    let step = core::f64::consts::FRAC_PI_2 / SIN_TABLE_SEGMENTS as f64;
    let mut k = 0;
    while k <= SIN_TABLE_SEGMENTS {
        let x = k as f64 * step;
        let x2 = x * x;
        let (mut term, mut sum, mut n) = (x, x, 1u32);
        while n < 14 {
            term = -term * x2 / ((2 * n * (2 * n + 1)) as f64);
            sum += term;
            n += 1;
        }
        table[k] = (sum * (1u64 << SIN_TABLE_FRAC_BITS) as f64 + 0.5) as u32;
        k += 1;
    }
    table
}

/// `(sin x, cos x)` for `x` in `I32F32` bits (`x · 2^32`), results in the same format.
///
/// Integer-only and branch-free apart from the quadrant: `x` is reduced exactly to a 64-bit
/// binary angle (a wrapping multiply: no range limit, multi-turn angles lose nothing), the top 2
/// bits pick the quadrant, the next 8 a table entry `a`, the rest is `b ∈ [0, π/512)`; then
/// `sin(a+b) = sin a (1 − b²/2) + cos a (b − b³/6)` and likewise for the cosine (dropped terms
/// ≤ b⁴/24 = 6e-11). Absolute error ≤ [`SIN_COS_Q32_MAX_ERROR`].
#[inline]
pub fn sin_cos_q32(x_bits: i64) -> (i64, i64) {
    let whole_rad = x_bits >> Q32_FRAC_BITS; // floor
    let fraction = x_bits as u64 & 0xFFFF_FFFF;
    let turn =
        (whole_rad as u64).wrapping_mul(TURNS_PER_RAD_Q64).wrapping_add((fraction * TURNS_PER_RAD_Q32_GUARD2) >> 2);
    let quadrant = (turn >> QUADRANT_SHIFT) as u32;
    let in_quadrant = turn & ((1u64 << QUADRANT_SHIFT) - 1);
    let k = (in_quadrant >> SEGMENT_SHIFT) as usize;
    let remainder_q32 = (in_quadrant >> (SEGMENT_SHIFT - 32)) & 0xFFFF_FFFF;
    // b in Q32 rad: < π/512 · 2^32 < 2^25.
    let b = ((remainder_q32 * SEGMENT_RAD_Q39) >> 39) as i64;
    let b2 = (b * b) >> 32;
    let half_b2 = b2 >> 1;
    let b3_over_6 = (((b * b2) >> 16) * ONE_SIXTH_Q32) >> 48;
    let sin_b = b - b3_over_6;
    // k ≤ 255, so both indices are in bounds; `get` keeps the step free of a panic path anyway.
    let sa = i64::from(SIN_TABLE.get(k).copied().unwrap_or(0));
    let ca = i64::from(SIN_TABLE.get(SIN_TABLE_SEGMENTS - k).copied().unwrap_or(0));
    let s = 2 * sa - ((sa * half_b2) >> 31) + ((ca * sin_b) >> 31);
    let c = 2 * ca - ((ca * half_b2) >> 31) - ((sa * sin_b) >> 31);
    match quadrant & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(x: f64) -> Q32 {
        Q32::from_f64(x)
    }

    #[test]
    fn table_entries_are_the_rounded_sine() {
        for (k, &entry) in SIN_TABLE.iter().enumerate() {
            let exact = libm::sin(k as f64 * core::f64::consts::FRAC_PI_2 / SIN_TABLE_SEGMENTS as f64);
            let err = (f64::from(entry) / f64::from(1u32 << SIN_TABLE_FRAC_BITS) - exact).abs();
            assert!(err <= 0.5 / f64::from(1u32 << SIN_TABLE_FRAC_BITS) + 1e-15, "entry {k}: {err:e}");
        }
        assert_eq!(SIN_TABLE[0], 0);
        assert_eq!(SIN_TABLE[SIN_TABLE_SEGMENTS], 1 << SIN_TABLE_FRAC_BITS);
    }

    fn worst_error(xs: impl Iterator<Item = i64>) -> f64 {
        let mut worst = 0.0f64;
        for bits in xs {
            let (s, c) = sin_cos_q32(bits);
            // The input as exactly represented (bits · 2^-32), reduced in f64: exact for |x|
            // up to ~1e6 rad; beyond, the comparison loses accuracy, not the function.
            let x = bits as f64 / 4_294_967_296.0;
            let (se, ce) = libm::sincos(x);
            let scale = 4_294_967_296.0;
            worst = worst.max((s as f64 / scale - se).abs()).max((c as f64 / scale - ce).abs());
        }
        worst
    }

    #[test]
    fn sin_cos_q32_accuracy_over_the_link_angle_range() {
        // ±1024 rad (the link-angle limit validation allows) in 2,000,001 steps, plus the
        // neighbourhood of every table point and quadrant boundary of the first turns.
        let n = 2_000_000i64;
        let range = 1024.0 * 4_294_967_296.0;
        let sweep = (0..=n).map(|i| (-range + 2.0 * range * i as f64 / n as f64) as i64);
        let worst = worst_error(sweep);
        let step = core::f64::consts::FRAC_PI_2 / SIN_TABLE_SEGMENTS as f64;
        let corners = (-2048i64..=2048).flat_map(|k| {
            let at = (k as f64 * step * 4_294_967_296.0) as i64;
            [at - 1, at, at + 1]
        });
        let worst = worst.max(worst_error(corners));
        assert!(worst <= SIN_COS_Q32_MAX_ERROR, "worst abs error {worst:e}");
        std::println!("sin_cos_q32: max abs error over ±1024 rad = {worst:e}");
    }

    #[test]
    fn sin_cos_q32_keeps_its_accuracy_for_multi_turn_angles() {
        // 1e4..1e6 rad (motor-side angles of many turns): the reduction is exact, and f64 still
        // reduces these to ~1e-10.
        let xs = (0..20_000i64).map(|i| ((1.0e4 + 49.5 * i as f64) * 4_294_967_296.0) as i64);
        let worst = worst_error(xs);
        assert!(worst <= SIN_COS_Q32_MAX_ERROR, "worst abs error {worst:e}");
        // The rails stay bounded: the whole I32F32 range is valid input.
        for bits in [i64::MIN, i64::MAX, i64::MIN + 1, -1, 1] {
            let (s, c) = sin_cos_q32(bits);
            assert!(s.abs() <= (1 << 32) + 4 && c.abs() <= (1 << 32) + 4);
        }
    }

    #[test]
    fn the_armv6m_partial_product_forms_are_exact() {
        // Edges, then a deterministic pseudo-random sweep (xorshift64*).
        let edges = [0u32, 1, 0xFFFF, 0x1_0000, 0x8000_0000, 0xFFFF_FFFF, 0x7FFF_FFFF, 0xFFFF_0000, 0x0000_FFFF];
        let mut pairs: std::vec::Vec<(u32, u32)> =
            edges.iter().flat_map(|&a| edges.iter().map(move |&b| (a, b))).collect();
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..1_000_000 {
            x ^= x >> 12;
            x ^= x << 25;
            x ^= x >> 27;
            let r = x.wrapping_mul(0x2545_F491_4F6C_DD1D);
            pairs.push((r as u32, (r >> 32) as u32));
        }
        for (a, b) in pairs {
            assert_eq!(mul_u32_high_by_halves(a, b), ((u64::from(a) * u64::from(b)) >> 32) as u32, "{a:#x} {b:#x}");
            let s = (a as i32) >> 16; // |s| ≤ 2^15
            assert_eq!(mul_small_u32_by_halves(s, b), i64::from(s) * i64::from(b), "{s} {b:#x}");
        }
        assert_eq!(mul_small_u32_by_halves(-(1 << 15), u32::MAX), -(1i64 << 15) * i64::from(u32::MAX));
        assert_eq!(mul_small_u32_by_halves(1 << 15, u32::MAX), (1i64 << 15) * i64::from(u32::MAX));
    }

    #[test]
    fn encoder_counts_convert_without_drift() {
        // 14-bit motor encoder: every count up to ±200 turns, against f64.
        let mut worst = 0.0f64;
        for count in (-200i64 * 16384..=200 * 16384).step_by(7) {
            let exact = count as f64 * core::f64::consts::TAU / 16384.0;
            worst = worst.max((angle_from_counts(count, 14).to_f64() - exact).abs());
        }
        // 1 LSB plus 200 turns × 0.04 LSB, plus the f64 reference's own rounding.
        assert!(worst < 12.0 / 4_294_967_296.0, "{worst:e}");
        assert_eq!(angle_from_counts(0, 14), Q32::ZERO);
        assert_eq!(angle_from_counts(16384, 14).to_bits(), TURN_Q32_BITS);
        assert_eq!(angle_from_counts(-16384, 14).to_bits(), -TURN_Q32_BITS);
        assert_eq!(angle_from_counts(i64::MAX, 14), Q32::new(I32F32::MAX));
        assert_eq!(angle_from_counts(i64::MIN, 0), Q32::new(I32F32::MIN));
    }

    #[test]
    fn saturation_at_both_rails_for_every_operation() {
        let max = Q32::new(I32F32::MAX);
        let min = Q32::new(I32F32::MIN);
        let one = Q32::ONE;
        assert_eq!(max + one, max);
        assert_eq!(min - one, min);
        assert_eq!(max * q(2.0), max);
        assert_eq!(max * q(-2.0), min);
        assert_eq!(min * q(-2.0), max);
        assert_eq!(min * min, max);
        assert_eq!(-min, max);
        assert_eq!(min.abs(), max);
        assert_eq!(q(3.0) / Q32::ZERO, max);
        assert_eq!(q(-3.0) / Q32::ZERO, min);
        assert_eq!(Q32::ZERO / Q32::ZERO, Q32::ZERO);
        assert_eq!(max / q(0.5), max);
        assert_eq!(min / q(0.5), min);
        assert_eq!(min / q(-0.25), max);
        // Just inside the rails nothing saturates.
        let big = q(1.0e9);
        assert_eq!((big + big).to_f64(), 2.0e9);
        assert_eq!((q(4.0e4) * q(5.0e4)).to_f64(), 2.0e9);
        assert!((big + big).is_finite() && !(big + big + big).is_finite());
    }

    #[test]
    fn conversions_round_to_nearest_and_map_non_finite_to_the_rails() {
        assert_eq!(q(f64::NAN), Q32::new(I32F32::MIN));
        assert_eq!(q(f64::NEG_INFINITY), Q32::new(I32F32::MIN));
        assert_eq!(q(f64::INFINITY), Q32::new(I32F32::MAX));
        assert_eq!(q(1e300), Q32::new(I32F32::MAX));
        assert_eq!(q(-1e300), Q32::new(I32F32::MIN));
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300] {
            assert!(!q(x).is_finite());
        }
        // Half an LSB rounds to even, a bit more rounds up.
        let lsb = 1.0 / 4_294_967_296.0;
        assert_eq!(q(0.5 * lsb).to_bits(), 0);
        assert_eq!(q(0.6 * lsb).to_bits(), 1);
        assert_eq!(q(-0.6 * lsb).to_bits(), -1);
        assert_eq!(q(0.123_456_789).to_f64(), (0.123_456_789f64 * 4_294_967_296.0).round() / 4_294_967_296.0);
        assert_eq!(Q16::from_f64(f64::NAN), Q16::new(I16F16::MIN));
        assert_eq!(Q16::from_f64(40_000.0), Q16::new(I16F16::MAX));
        assert_eq!(Q16::from_f64(1.5).to_bits(), 3 << 15);
    }

    #[test]
    fn products_truncate_toward_minus_infinity() {
        let lsb = Q32::from_bits(1);
        assert_eq!((lsb * q(0.5)).to_bits(), 0);
        assert_eq!((-lsb * q(0.5)).to_bits(), -1);
        assert_eq!((q(3.0) * q(0.25)).to_f64(), 0.75);
        assert_eq!((q(1.0) / q(3.0)).to_bits(), (1i64 << 32) / 3);
    }

    #[test]
    fn q16_trig_goes_through_q32() {
        let mut worst = 0.0f64;
        for i in -4000..=4000 {
            let x = Q16::from_f64(i as f64 * 0.01);
            let (s, c) = x.sin_cos();
            let (se, ce) = libm::sincos(x.to_f64());
            worst = worst.max((s.to_f64() - se).abs()).max((c.to_f64() - ce).abs());
        }
        // Rounding to 16 fraction bits: half an LSB plus the Q32 error.
        assert!(worst <= 0.5 / 65536.0 + SIN_COS_Q32_MAX_ERROR, "{worst:e}");
    }
}
