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
    /// (sin z, cos z - 1), accurate only for |z| <= pi/4 (see [`turn`]).
    fn sin_cosm1_reduced(self) -> (Self, Self);
    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    fn powf(self, exponent: f64) -> Self;
    fn min(self, other: Self) -> Self;
    fn max(self, other: Self) -> Self;
    fn atan2(self, x: Self) -> Self;
    fn le(self, other: Self) -> Self::Mask;
    fn is_finite(self) -> Self::Mask;
    /// Whether every lane of the mask is set.
    fn all(mask: Self::Mask) -> bool;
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
    fn sin_cosm1_reduced(self) -> (Self, Self) {
        sin_cosm1_reduced(self)
    }
    #[inline(always)]
    fn all(mask: bool) -> bool {
        mask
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

    /// Two quantities of every lane at once (a sine and a cosine, say).
    #[inline(always)]
    fn map_pair(self, f: impl Fn(f64) -> (f64, f64)) -> (Self, Self) {
        let (mut a, mut b) = ([0.0; L], [0.0; L]);
        for i in 0..L {
            (a[i], b[i]) = f(self.0[i]);
        }
        (Self(a), Self(b))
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
        self.map_pair(sin_cos)
    }
    #[inline(always)]
    fn sin_cosm1_reduced(self) -> (Self, Self) {
        self.map_pair(sin_cosm1_reduced)
    }
    #[inline(always)]
    fn all(mask: [bool; L]) -> bool {
        mask.iter().fold(true, |all, &m| all & m)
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

/// The minimax polynomials of Cephes for sin and cos on [-pi/4, pi/4].
#[allow(clippy::excessive_precision)] // the constants as Cephes publishes them
mod cephes {
    pub const SIN: [f64; 6] = [
        1.589_623_015_765_465_680_60e-10,
        -2.505_074_776_285_780_728_66e-8,
        2.755_731_362_138_572_452_13e-6,
        -1.984_126_982_958_953_859_96e-4,
        8.333_333_333_322_118_588_78e-3,
        -1.666_666_666_666_663_072_95e-1,
    ];
    pub const COS: [f64; 6] = [
        -1.135_853_652_138_768_173_00e-11,
        2.087_570_084_197_473_167_78e-9,
        -2.755_731_417_929_673_881_12e-7,
        2.480_158_728_885_170_453_48e-5,
        -1.388_888_888_887_305_641_16e-3,
        4.166_666_666_666_659_292_18e-2,
    ];
}

/// Fused multiply-adds where FUSED: one rounding per term, and 11 % less time per robot-step in
/// the AVX-512 kernel. Code compiled for baseline x86-64 would call a software fma per term.
#[inline(always)]
fn horner<const FUSED: bool>(c: &[f64; 6], zz: f64) -> f64 {
    c.iter().fold(0.0, |acc, &ci| {
        if FUSED {
            acc.mul_add(zz, ci)
        } else {
            acc * zz + ci
        }
    })
}

/// (sin z, cos z - 1) for |z| <= pi/4, by the polynomials alone (no reduction).
#[inline(always)]
fn sin_cosm1_reduced(z: f64) -> (f64, f64) {
    let zz = z * z;
    let sin = z + z * zz * horner::<true>(&cephes::SIN, zz);
    (sin, zz * zz * horner::<true>(&cephes::COS, zz) - 0.5 * zz)
}

/// (sin x, cos x), branch-free: Cody-Waite reduction by pi/4 in three parts and the minimax
/// polynomials of Cephes on [-pi/4, pi/4]. About 1 ulp for |x| < 1e6; NaN in, NaN out, and NaN
/// for |x| >= 2^50, where the reduction has no digits left (a heading that large has diverged).
/// This is the sin/cos of every robot's run, in every kernel (fused, so the kernels that have
/// FMA run it natively and bit-identically to the others).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    sin_cos_with::<true>(x)
}

/// [`sin_cos`] without fused multiply-adds, for scalar code compiled for baseline x86-64 (the
/// team runs, the sensor's Gaussian draws), where each fused term would be a call: a few ulp
/// from [`sin_cos`], and the same on every CPU.
#[inline(always)]
pub fn sin_cos_unfused(x: f64) -> (f64, f64) {
    sin_cos_with::<false>(x)
}

#[allow(clippy::excessive_precision)] // the constants as Cephes publishes them
#[inline(always)]
fn sin_cos_with<const FUSED: bool>(x: f64) -> (f64, f64) {
    const FOUR_OVER_PI: f64 = 1.273_239_544_735_162_7;
    const DP1: f64 = 7.853_981_256_484_985_351_56e-1;
    const DP2: f64 = 3.774_894_707_930_798_176_68e-8;
    const DP3: f64 = 2.695_151_429_079_059_526_45e-15;
    let ax = x.abs();
    let mut y = floor_small(ax * FOUR_OVER_PI);
    y += y - 2.0 * floor_small(0.5 * y); // round an odd octant up: y is even
    let octant = y - 8.0 * floor_small(0.125 * y); // 0, 2, 4 or 6
    let z = ((ax - y * DP1) - y * DP2) - y * DP3; // ax - y pi/4, in [-pi/4, pi/4]
    let zz = z * z;
    let s = z + z * zz * horner::<FUSED>(&cephes::SIN, zz);
    let c = 1.0 - 0.5 * zz + zz * zz * horner::<FUSED>(&cephes::COS, zz);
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

/// (sin, cos) of theta = theta_0 + delta, given `heading` = (sin, cos) of theta_0: the heading
/// turned through the small angle delta (the polynomials alone, no reduction), or, in a lane
/// where |delta| > pi/4 or is not finite, sin_cos(theta) afresh. RK4's later stages turn by
/// dt w, so this saves three of the four reductions of a step. Each lane's result depends only
/// on its own inputs, so it is the same whatever the pack width.
#[inline(always)]
pub fn turn<T: Real>(heading: (T, T), delta: T, theta: T) -> (T, T) {
    let small = delta.abs().le(T::splat(std::f64::consts::FRAC_PI_4));
    let (sin_d, cosm1_d) = delta.sin_cosm1_reduced();
    let (sin0, cos0) = heading;
    // the rotation, written as a small correction to (sin0, cos0)
    let turned = (
        sin0 + (sin0 * cosm1_d + cos0 * sin_d),
        cos0 + (cos0 * cosm1_d - sin0 * sin_d),
    );
    if T::all(small) {
        turned
    } else {
        let fresh = theta.sin_cos();
        (
            T::select(small, turned.0, fresh.0),
            T::select(small, turned.1, fresh.1),
        )
    }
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
    fn turning_a_heading_agrees_with_sin_cos_of_the_sum() {
        let mut worst: f64 = 0.0;
        for i in -2000..=2000 {
            let theta0 = f64::from(i) * 3.1e-3 - 0.7;
            let delta = f64::from(i % 97) * 7.9e-3 - 0.38; // |delta| < pi/4
            let theta = theta0 + delta;
            let (s, c) = turn(sin_cos(theta0), delta, theta);
            worst = worst
                .max((s - theta.sin()).abs())
                .max((c - theta.cos()).abs());
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst error {worst:e}");
        // no turn is no change, bit for bit (a noiseless lane of a noisy pack relies on it)
        let heading = sin_cos(2.5);
        assert_eq!(turn(heading, 0.0, 2.5), heading);
        // a large, infinite or NaN turn falls back to sin_cos of the angle itself
        assert_eq!(turn(heading, 1.0, 3.5), sin_cos(3.5));
        assert!(turn(heading, f64::INFINITY, f64::INFINITY).0.is_nan());
        assert!(turn(heading, f64::NAN, f64::NAN).1.is_nan());
        // lane by lane, whatever the other lanes need
        let lanes = turn(
            (Lanes([heading.0; 2]), Lanes([heading.1; 2])),
            Lanes([0.1, 2.0]),
            Lanes([2.6, 4.5]),
        );
        assert_eq!((lanes.0.0[0], lanes.1.0[0]), turn(heading, 0.1, 2.6));
        assert_eq!((lanes.0.0[1], lanes.1.0[1]), sin_cos(4.5));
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
