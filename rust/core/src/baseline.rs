//! The baseline to compare the switching law against: the kinematic posture-stabilizing law of
//! Aicardi et al. (1995) in polar coordinates, wrapped in an inner velocity-tracking loop that
//! drives the second-order plant (2) towards its velocity commands.

use nalgebra::Vector2;

use crate::model::{Plant, State, THETA, V, W, X, Y};
use crate::real::{Lanes, Real};

/// Gains of the polar law (gamma, k, h of Aicardi et al.) and of the inner loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarGains<T = f64> {
    pub k_rho: T,
    pub k_alpha: T,
    pub k_beta: T,
    pub k_inner: T,
}

impl PolarGains {
    /// L robots' gains in lanes, lane i's from `lane(i)`.
    #[inline(always)]
    pub fn gather<const L: usize>(lane: impl Fn(usize) -> Self) -> PolarGains<Lanes<L>> {
        PolarGains {
            k_rho: Lanes::from_fn(|i| lane(i).k_rho),
            k_alpha: Lanes::from_fn(|i| lane(i).k_alpha),
            k_beta: Lanes::from_fn(|i| lane(i).k_beta),
            k_inner: Lanes::from_fn(|i| lane(i).k_inner),
        }
    }
}

/// The baseline controller: targets (x_d, y_d) with heading theta_d.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarLaw<T = f64> {
    pub gains: PolarGains<T>,
    /// The controller's model of the plant (m_hat, inertia_hat, d_hat).
    pub estimate: Plant<T>,
    pub x_d: T,
    pub y_d: T,
    pub theta_d: T,
}

/// An angle wrapped to (-pi, pi].
#[inline(always)]
fn wrap<T: Real>(angle: T) -> T {
    let (sin, cos) = angle.sin_cos();
    sin.atan2(cos)
}

impl<T: Real> PolarLaw<T> {
    /// The kinematic commands (v_ref, w_ref) of the polar law.
    #[inline(always)]
    pub fn commands(&self, s: &State<T>) -> (T, T) {
        let (ex, ey) = (self.x_d - s[X], self.y_d - s[Y]);
        let rho = (ex * ex + ey * ey).sqrt();
        let psi = ey.atan2(ex);
        let alpha = wrap(psi - s[THETA]);
        let vartheta = wrap(psi - self.theta_d);
        let (sin_a, cos_a) = alpha.sin_cos();
        let tiny = alpha.abs().le(T::splat(1e-12));
        let sinc = T::select(
            tiny,
            T::splat(1.0),
            sin_a / T::select(tiny, T::splat(1.0), alpha),
        );
        let g = &self.gains;
        let v_ref = g.k_rho * cos_a * rho;
        let w_ref = g.k_alpha * alpha + g.k_rho * cos_a * sinc * (alpha + g.k_beta * vartheta);
        (v_ref, w_ref)
    }

    /// u = Q_hat nu + D_hat k_inner (nu_ref - nu): the inner loop on the plant (2).
    #[inline(always)]
    pub fn u(&self, s: &State<T>) -> Vector2<T> {
        let (v_ref, w_ref) = self.commands(s);
        let e = &self.estimate;
        let k = self.gains.k_inner;
        e.coriolis(s[V], s[W])
            + Vector2::new(e.m * k * (v_ref - s[V]), e.inertia * k * (w_ref - s[W]))
    }
}
