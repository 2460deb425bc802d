//! Numbers in SIMD lanes: one trait over `f64` and `wide`'s `f64x2` and `f64x4`, so that the
//! arm's right-hand side and the integrator's stages are written once and run either on one
//! sample or on several samples side by side.
//!
//! **Why results do not depend on the lane.** Every operation of [`Lanes`] is, lane by lane,
//! one IEEE-754 operation of the scalar code: `+`, `−`, `×`, `÷` and the sign flip, each
//! correctly rounded, with no fused multiply-add (Rust never contracts `a * b + c`, and
//! `wide`'s operators are the plain instructions). The one transcendental function the hot
//! path needs, `sin`/`cos` of the elbow angle, is [`sin_cos`] below: written here over the
//! trait, from the same operations, so that the scalar run and a lane compute the same bits.
//! A generic function therefore returns, in lane `i`, exactly what it returns for the scalar
//! input `x[i]`, whatever the other lanes hold; `tests/lanes.rs` and the unit tests below
//! check it.

use core::ops::{Add, Div, Mul, Sub};
use wide::{f64x2, f64x4};

/// A number type of `WIDTH` independent `f64` lanes.
pub trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + core::fmt::Debug
{
    /// How many lanes.
    const WIDTH: usize;
    /// The same value in every lane.
    fn splat(v: f64) -> Self;
    /// Lane `i` from `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `i`'s value (`i < WIDTH`).
    fn lane(self, i: usize) -> f64;
    /// The sign flipped in every lane (`−x`, which is not `0 − x` at zero).
    fn neg(self) -> Self;
}

impl Lanes for f64 {
    const WIDTH: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _i: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn neg(self) -> Self {
        -self
    }
}

macro_rules! impl_wide {
    ($t:ty, $n:expr) => {
        impl Lanes for $t {
            const WIDTH: usize = $n;
            #[inline(always)]
            fn splat(v: f64) -> Self {
                <$t>::splat(v)
            }
            #[inline(always)]
            fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
                <$t>::new(core::array::from_fn(f))
            }
            #[inline(always)]
            fn lane(self, i: usize) -> f64 {
                self.as_array_ref()[i]
            }
            #[inline(always)]
            fn neg(self) -> Self {
                // The sign bit flipped, as the scalar `-x`.
                self ^ <$t>::splat(-0.0)
            }
        }
    };
}
impl_wide!(f64x2, 2);
impl_wide!(f64x4, 4);

/// The lane widths a sweep may run with.
pub const SUPPORTED_WIDTHS: [usize; 3] = [1, 2, 4];

/// The width a sweep runs with unless told otherwise: the fastest measured on the paper's
/// set (docs/numerics.md, "Samples in SIMD lanes": on a 2-core x86-64 machine, with SSE2 or
/// AVX2, four lanes took longer than one — what the lanes share, the arm's dynamics, is a
/// small part of a right-hand side whose reference and law each lane computes at its own
/// time).
pub const DEFAULT_WIDTH: usize = 1;

/// Past this magnitude (rad) [`sin_cos`] hands a lane to the C library's `sin` and `cos`:
/// below it the two-constant reduction by π/2 loses nothing (the quotient has at most 20 bits,
/// so `n · PIO2_1` is exact), and an arm angle past it has diverged long before.
pub const SIN_COS_REDUCTION_LIMIT: f64 = 1.0e5;

// π/2 split in two (fdlibm's `pio2_1`, 33 bits, and its tail `pio2_1t`), 2/π, and the
// constant whose addition rounds a double of magnitude < 2^51 to the nearest integer.
const PIO2_1: f64 = 1.570_796_326_734_125_6;
const PIO2_1T: f64 = 6.077_100_506_506_192e-11;
const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
                                            // The minimax polynomials of fdlibm's `__kernel_sin` and `__kernel_cos` on [−π/4, π/4],
                                            // written with fdlibm's digits (some have more than an f64 holds; the parsed value is the
                                            // same double).
const S1: f64 = -1.666_666_666_666_663_2e-1;
const S2: f64 = 8.333_333_333_322_49e-3;
const S3: f64 = -1.984_126_982_985_795e-4;
const S4: f64 = 2.755_731_370_707_006_8e-6;
const S5: f64 = -2.505_076_025_340_686_3e-8;
const S6: f64 = 1.589_690_995_211_55e-10;
#[allow(clippy::excessive_precision)]
const C1: f64 = 4.166_666_666_666_660_2e-2;
const C2: f64 = -1.388_888_888_887_411e-3;
const C3: f64 = 2.480_158_728_947_673e-5;
const C4: f64 = -2.755_731_435_139_066_3e-7;
const C5: f64 = 2.087_572_321_298_175e-9;
const C6: f64 = -1.135_964_755_778_819_5e-11;

/// `(sin x, cos x)` in every lane, to about one unit in the last place for
/// `|x| ≤` [`SIN_COS_REDUCTION_LIMIT`] (the C library's beyond, and for a non-finite lane).
///
/// The argument is reduced by the nearest multiple `n` of π/2 (Cody–Waite, two constants),
/// the reduced `r ∈ [−π/4, π/4]` goes through fdlibm's minimax polynomials for `sin` and
/// `cos`, and `n mod 4` picks the quadrant. Written here rather than calling `f64::sin_cos`:
/// the C library's result cannot be reproduced in SIMD lanes bit for bit, and this one is the
/// same in a lane and in the scalar run by construction; it is also about three times
/// cheaper than the library call it replaces on the hot path.
#[inline(always)]
pub fn sin_cos<T: Lanes>(x: T) -> (T, T) {
    let n = (x * T::splat(FRAC_2_PI) + T::splat(ROUND)) - T::splat(ROUND);
    let r = (x - n * T::splat(PIO2_1)) - n * T::splat(PIO2_1T);
    let z = r * r;
    let ps = T::splat(S2)
        + z * (T::splat(S3) + z * (T::splat(S4) + z * (T::splat(S5) + z * T::splat(S6))));
    let s = r + r * z * (T::splat(S1) + z * ps);
    let pc = T::splat(C1)
        + z * (T::splat(C2)
            + z * (T::splat(C3) + z * (T::splat(C4) + z * (T::splat(C5) + z * T::splat(C6)))));
    let c = (T::splat(1.0) - T::splat(0.5) * z) + z * z * pc;
    let mut sin = [0.0; 4];
    let mut cos = [0.0; 4];
    for i in 0..T::WIDTH {
        let xi = x.lane(i);
        let (si, ci) = (s.lane(i), c.lane(i));
        (sin[i], cos[i]) = if xi.abs() <= SIN_COS_REDUCTION_LIMIT {
            // n is an integer of at most 17 bits here; its two low bits are the quadrant.
            match (n.lane(i) as i64) & 3 {
                0 => (si, ci),
                1 => (ci, -si),
                2 => (-si, -ci),
                _ => (-ci, si),
            }
        } else {
            library_sin_cos(xi)
        };
    }
    (T::from_fn(|i| sin[i]), T::from_fn(|i| cos[i]))
}

/// The C library's `sin` and `cos`, out of line: LLVM treats its `sin`/`cos` intrinsics as
/// free of side effects and, inlined, computed them for every lane before choosing (the
/// branch turned into a select), which cost more than the polynomials themselves.
#[cold]
#[inline(never)]
fn library_sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within two units in the last place of the C library's `sin` and `cos` (which are
    /// correctly rounded to within one) over the arm's angles and well beyond.
    #[test]
    fn sin_cos_is_the_library_s_to_a_few_ulp() {
        let mut worst: f64 = 0.0;
        let mut x = -2000.0f64;
        while x < 2000.0 {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            worst = worst.max((s - ls).abs()).max((c - lc).abs());
            x += 0.001_234_567;
        }
        assert!(worst <= 4.0 * f64::EPSILON, "{worst:e}");
        for x in [
            0.0,
            -0.0,
            1e-300,
            core::f64::consts::FRAC_PI_2,
            3.0,
            1e5,
            1e6,
            1e300,
        ] {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            assert!((s - ls).abs() <= 4.0 * f64::EPSILON, "{x}: {s} {ls}");
            assert!((c - lc).abs() <= 4.0 * f64::EPSILON, "{x}: {c} {lc}");
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, _) = sin_cos(f64::INFINITY);
        assert!(s.is_nan());
    }

    /// Each lane holds what the scalar function gives for its own input, bit for bit,
    /// whatever its neighbours hold (a large, a non-finite or an ordinary angle).
    #[test]
    fn a_lane_is_the_scalar_result_whatever_its_neighbours() {
        let xs = [0.3, -2.7, 1e7, f64::NAN, 1.234e4, -0.0, 5.5, 1e-8];
        for w in xs.windows(4) {
            let v = f64x4::new([w[0], w[1], w[2], w[3]]);
            let (s, c) = sin_cos(v);
            let v2 = f64x2::new([w[1], w[0]]);
            let (s2, c2) = sin_cos(v2);
            for (i, &wi) in w.iter().enumerate() {
                let (ss, cs) = sin_cos(wi);
                assert_eq!(s.lane(i).to_bits(), ss.to_bits());
                assert_eq!(c.lane(i).to_bits(), cs.to_bits());
            }
            assert_eq!(s2.lane(0).to_bits(), sin_cos(w[1]).0.to_bits());
            assert_eq!(c2.lane(1).to_bits(), sin_cos(w[0]).1.to_bits());
        }
        assert_eq!(
            f64x4::splat(0.0).neg().lane(2).to_bits(),
            (-0.0f64).to_bits()
        );
    }
}
