//! The wheels (Sec. II): u_v = (tau_r + tau_l)/r, u_w = c (tau_r - tau_l)/r, and the torque
//! limit that real motors impose.

use nalgebra::Vector2;

use crate::real::{Lanes, Real};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheels<T = f64> {
    /// Wheel radius r.
    pub r: T,
    /// Half the cart width c.
    pub c: T,
    /// The torque limit of each wheel; infinite for none.
    pub tau_max: T,
}

impl Wheels {
    /// L robots' wheels in lanes, lane i's from `lane(i)`.
    #[inline(always)]
    pub fn gather<const L: usize>(lane: impl Fn(usize) -> Self) -> Wheels<Lanes<L>> {
        Wheels {
            r: Lanes::from_fn(|i| lane(i).r),
            c: Lanes::from_fn(|i| lane(i).c),
            tau_max: Lanes::from_fn(|i| lane(i).tau_max),
        }
    }
}

impl<T: Real> Wheels<T> {
    /// The input the plant receives when the wheels are asked for `u`: each wheel torque is
    /// clipped to [-tau_max, tau_max].
    #[inline(always)]
    pub fn saturate(&self, u: Vector2<T>) -> Vector2<T> {
        let half_r = self.r * 0.5;
        let turn = u[1] / self.c;
        // By comparisons, so that a NaN torque stays NaN (min/max would turn it into a limit).
        let clip = |tau: T| {
            let low = -self.tau_max;
            T::select(
                tau.le(low),
                low,
                T::select(self.tau_max.le(tau), self.tau_max, tau),
            )
        };
        let tau_r = clip(half_r * (u[0] + turn));
        let tau_l = clip(half_r * (u[0] - turn));
        let limited = Vector2::new((tau_r + tau_l) / self.r, self.c * (tau_r - tau_l) / self.r);
        let unlimited = self.tau_max.is_finite();
        Vector2::new(
            T::select(unlimited, limited[0], u[0]),
            T::select(unlimited, limited[1], u[1]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torques_within_the_limit_pass_and_larger_ones_are_clipped() {
        let wheels = Wheels {
            r: 0.1,
            c: 0.2,
            tau_max: 0.05,
        };
        let small = Vector2::new(0.3, 0.02);
        assert!((wheels.saturate(small) - small).norm() < 1e-15);
        let big = wheels.saturate(Vector2::new(10.0, 0.0));
        assert!((big[0] - 1.0).abs() < 1e-15 && big[1].abs() < 1e-15); // 2 tau_max / r
        let none = Wheels {
            tau_max: f64::INFINITY,
            ..wheels
        };
        assert_eq!(
            none.saturate(Vector2::new(1e9, -3.0)),
            Vector2::new(1e9, -3.0)
        );
    }
}
