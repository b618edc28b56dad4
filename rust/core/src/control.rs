//! The passivity-based control law (6) and the closed loop (8)-(9) it produces with the plant.

use nalgebra::Vector2;

use crate::integrator::VectorField;
use crate::model::{Plant, State, THETA, V, W, X, Y};
use crate::potential::{Potential, Quadratic};
use crate::real::{Lanes, Real};

/// Damping gains b, b_w and the heading spring k_w of (6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains<T = f64> {
    pub b: T,
    pub b_w: T,
    pub k_w: T,
}

impl Gains {
    /// L robots' gains in lanes, lane i's from `lane(i)`.
    #[inline(always)]
    pub fn gather<const L: usize>(lane: impl Fn(usize) -> Self) -> Gains<Lanes<L>> {
        Gains {
            b: Lanes::from_fn(|i| lane(i).b),
            b_w: Lanes::from_fn(|i| lane(i).b_w),
            k_w: Lanes::from_fn(|i| lane(i).k_w),
        }
    }
}

/// Everything (6) needs; `decouple = false` drops its first (Coriolis-cancelling) term, so the
/// coupling of (4)-(5) acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlLaw<T = f64, P = Quadratic<T>> {
    /// The plant being driven.
    pub plant: Plant<T>,
    /// The controller's model of it (m_hat, d_hat): the decoupling term uses these.
    pub estimate: Plant<T>,
    pub gains: Gains<T>,
    pub potential: P,
    pub decouple: bool,
}

impl<T: Real, P: Potential<T>> ControlLaw<T, P> {
    /// u = (u_v, u_w) of (6) pulling the heading to theta_sigma, given (sin, cos) of theta.
    #[inline(always)]
    pub fn u_with(&self, s: &State<T>, theta_sigma: T, heading: (T, T)) -> Vector2<T> {
        let (sin, cos) = heading;
        let grad = self.potential.gradient(s[X], s[Y]);
        let g = &self.gains;
        let feedback = Vector2::new(
            g.b * s[V] + grad[0] * cos + grad[1] * sin,
            g.b_w * s[W] + g.k_w * (s[THETA] - theta_sigma),
        );
        if self.decouple {
            self.estimate.coriolis(s[V], s[W]) - feedback
        } else {
            -feedback
        }
    }

    /// u = (u_v, u_w) of (6), pulling the heading to theta_sigma.
    pub fn u(&self, s: &State<T>, theta_sigma: T) -> Vector2<T> {
        self.u_with(s, theta_sigma, s[THETA].sin_cos())
    }

    /// The closed-loop vector field: the plant (1)-(2) under (6); one sin/cos per call.
    #[inline(always)]
    pub fn closed_loop(&self, s: &State<T>, theta_sigma: T) -> State<T> {
        let heading = s[THETA].sin_cos();
        self.plant
            .derivative_with(s, self.u_with(s, theta_sigma, heading), heading)
    }
}

/// The closed loop with the heading pulled to a fixed theta_sigma, as a vector field for RK4.
#[derive(Debug, Clone, Copy)]
pub struct ClosedLoop<'a, T, P = Quadratic<T>> {
    pub law: &'a ControlLaw<T, P>,
    pub theta_sigma: T,
}

impl<T: Real, P: Potential<T>> VectorField<T, 5> for ClosedLoop<'_, T, P> {
    #[inline(always)]
    fn eval(&self, s: &State<T>) -> State<T> {
        self.law.closed_loop(s, self.theta_sigma)
    }
}
