//! The number type of the model: `f64` for one robot, or `Lanes<L>` for L robots stepped
//! together (structure of arrays). Every operation is lane-wise and branch-free, so a lane's
//! arithmetic is the same whatever L is, and LLVM turns the lane loops into SIMD instructions.
//! Both types share one sin/cos (below), so one robot's result is bit-identical either way.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use nalgebra::Scalar;
use nalgebra::{ClosedAddAssign, ClosedDivAssign, ClosedMulAssign, ClosedSubAssign};

/// A real number, or a pack of them, as the model's equations need it.
pub trait Real:
    Scalar
    + Copy
    + ClosedAddAssign
    + ClosedSubAssign
    + ClosedMulAssign
    + ClosedDivAssign
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
{
    /// One flag per lane.
    type Mask: Copy + Debug;

    fn splat(value: f64) -> Self;
    fn sin_cos(self) -> (Self, Self);
    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    fn powf(self, exponent: f64) -> Self;
    fn min(self, other: Self) -> Self;
    fn max(self, other: Self) -> Self;
    fn atan2(self, x: Self) -> Self;
    fn le(self, other: Self) -> Self::Mask;
    fn is_finite(self) -> Self::Mask;
    /// `a` where the mask is set, else `b`.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
}

impl Real for f64 {
    type Mask = bool;

    #[inline(always)]
    fn splat(value: f64) -> Self {
        value
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        sin_cos(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn powf(self, exponent: f64) -> Self {
        f64::powf(self, exponent)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn select(mask: bool, a: Self, b: Self) -> Self {
        if mask { a } else { b }
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

/// L robots' values of one quantity.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct Lanes<const L: usize>(pub [f64; L]);

impl<const L: usize> Lanes<L> {
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Self(std::array::from_fn(f))
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self::from_fn(|i| f(self.0[i]))
    }

    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self::from_fn(|i| f(self.0[i], other.0[i]))
    }
}

macro_rules! lane_op {
    ($trait:ident, $method:ident, $assign:ident, $assign_method:ident, $op:tt) => {
        impl<const L: usize> $trait for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                self.zip(other, |a, b| a $op b)
            }
        }
        impl<const L: usize> $assign for Lanes<L> {
            #[inline(always)]
            fn $assign_method(&mut self, other: Self) {
                *self = *self $op other;
            }
        }
    };
}

lane_op!(Add, add, AddAssign, add_assign, +);
lane_op!(Sub, sub, SubAssign, sub_assign, -);
lane_op!(Mul, mul, MulAssign, mul_assign, *);
lane_op!(Div, div, DivAssign, div_assign, /);

impl<const L: usize> Mul<f64> for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, other: f64) -> Self {
        self.map(|a| a * other)
    }
}

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl<const L: usize> Real for Lanes<L> {
    type Mask = [bool; L];

    #[inline(always)]
    fn splat(value: f64) -> Self {
        Self([value; L])
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (mut sin, mut cos) = ([0.0; L], [0.0; L]);
        for i in 0..L {
            (sin[i], cos[i]) = sin_cos(self.0[i]);
        }
        (Self(sin), Self(cos))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn powf(self, exponent: f64) -> Self {
        self.map(|a| a.powf(exponent))
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        self.zip(other, f64::min)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.zip(other, f64::max)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        self.zip(x, f64::atan2)
    }
    #[inline(always)]
    fn select(mask: [bool; L], a: Self, b: Self) -> Self {
        Self::from_fn(|i| if mask[i] { a.0[i] } else { b.0[i] })
    }
    #[inline(always)]
    fn le(self, other: Self) -> [bool; L] {
        std::array::from_fn(|i| self.0[i] <= other.0[i])
    }
    #[inline(always)]
    fn is_finite(self) -> [bool; L] {
        std::array::from_fn(|i| self.0[i].is_finite())
    }
}

/// 2^52: adding and subtracting it rounds an f64 of smaller magnitude to an integer.
const ROUNDER: f64 = 4_503_599_627_370_496.0;

/// floor(x) for 0 <= x < 2^51, without a libm call, so that it vectorizes on any x86-64.
#[inline(always)]
fn floor_small(x: f64) -> f64 {
    let r = (x + ROUNDER) - ROUNDER;
    if r > x { r - 1.0 } else { r }
}

/// (sin x, cos x), branch-free: Cody-Waite reduction by pi/4 in three parts and the minimax
/// polynomials of Cephes on [-pi/4, pi/4]. About 1 ulp for |x| < 1e6; NaN in, NaN out, and NaN
/// for |x| >= 2^50, where the reduction has no digits left (a heading that large has diverged).
#[allow(clippy::excessive_precision)] // the constants as Cephes publishes them
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    const FOUR_OVER_PI: f64 = 1.273_239_544_735_162_7;
    const DP1: f64 = 7.853_981_256_484_985_351_56e-1;
    const DP2: f64 = 3.774_894_707_930_798_176_68e-8;
    const DP3: f64 = 2.695_151_429_079_059_526_45e-15;
    const SIN: [f64; 6] = [
        1.589_623_015_765_465_680_60e-10,
        -2.505_074_776_285_780_728_66e-8,
        2.755_731_362_138_572_452_13e-6,
        -1.984_126_982_958_953_859_96e-4,
        8.333_333_333_322_118_588_78e-3,
        -1.666_666_666_666_663_072_95e-1,
    ];
    const COS: [f64; 6] = [
        -1.135_853_652_138_768_173_00e-11,
        2.087_570_084_197_473_167_78e-9,
        -2.755_731_417_929_673_881_12e-7,
        2.480_158_728_885_170_453_48e-5,
        -1.388_888_888_887_305_641_16e-3,
        4.166_666_666_666_659_292_18e-2,
    ];
    let ax = x.abs();
    let mut y = floor_small(ax * FOUR_OVER_PI);
    y += y - 2.0 * floor_small(0.5 * y); // round an odd octant up: y is even
    let octant = y - 8.0 * floor_small(0.125 * y); // 0, 2, 4 or 6
    let z = ((ax - y * DP1) - y * DP2) - y * DP3; // ax - y pi/4, in [-pi/4, pi/4]
    let zz = z * z;
    let horner = |c: &[f64; 6]| c.iter().fold(0.0, |acc, &ci| acc * zz + ci);
    let s = z + z * zz * horner(&SIN);
    let c = 1.0 - 0.5 * zz + zz * zz * horner(&COS);
    // ax = z + (octant/2) pi/2: rotate (sin z, cos z) by that many quarter turns.
    let odd = octant == 2.0 || octant == 6.0;
    let (sin_ax, cos_ax) = if odd { (c, s) } else { (s, c) };
    let sin_sign = if octant >= 4.0 { -1.0 } else { 1.0 };
    let cos_sign = if octant == 2.0 || octant == 4.0 {
        -1.0
    } else {
        1.0
    };
    let x_sign = if x < 0.0 { -1.0 } else { 1.0 };
    let valid = if ax < 1.125_899_906_842_624e15 {
        1.0
    } else {
        f64::NAN
    }; // 2^50
    (
        sin_ax * sin_sign * x_sign * valid,
        cos_ax * cos_sign * valid,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_agrees_with_libm_to_a_few_ulp() {
        let mut worst: f64 = 0.0;
        for i in -200_000..=200_000 {
            let x = f64::from(i) * 1.7e-3 + 1e-4;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst error {worst:e}");
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
        assert!(sin_cos(2f64.powi(50)).0.is_nan() && sin_cos(-1e16).1.is_nan());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }

    #[test]
    fn lanes_compute_what_each_scalar_does() {
        let x = Lanes::<4>([0.3, -2.0, 7.5, 1e3]);
        let (s, c) = Real::sin_cos(x);
        for i in 0..4 {
            assert_eq!((s.0[i], c.0[i]), sin_cos(x.0[i]));
        }
    }
}
