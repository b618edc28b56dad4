//! The wheeled mobile robot: kinematics (1) and dynamics (2) projected on the admissible
//! distribution, with the centre of mass a distance d ahead of the geometric centre.
//! Generic over [`Real`]: one robot (`f64`) or a pack of robots in lanes.

use nalgebra::{SVector, Vector2};

use crate::real::{Lanes, Real};

/// (x, y, theta, v, w): position of the geometric centre, heading, forward and angular velocity.
pub type State<T = f64> = SVector<T, 5>;

/// Index names for the components of a [`State`].
pub const X: usize = 0;
pub const Y: usize = 1;
pub const THETA: usize = 2;
pub const V: usize = 3;
pub const W: usize = 4;

/// The inertial parameters of the plant (2): D = diag(m, I), Q from m d theta'.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant<T = f64> {
    pub m: T,
    pub inertia: T,
    pub d: T,
}

impl Plant {
    /// L plants in lanes, lane i's from `lane(i)`.
    #[inline(always)]
    pub fn gather<const L: usize>(lane: impl Fn(usize) -> Self) -> Plant<Lanes<L>> {
        Plant {
            m: Lanes::from_fn(|i| lane(i).m),
            inertia: Lanes::from_fn(|i| lane(i).inertia),
            d: Lanes::from_fn(|i| lane(i).d),
        }
    }
}

impl<T: Real> Plant<T> {
    /// kappa_v = m v^2 / 2, the kinetic energy of the forward motion (4).
    #[inline(always)]
    pub fn kappa_v(&self, v: T) -> T {
        self.m * v * v * 0.5
    }

    /// kappa = m v^2/2 + I w^2/2, the storage function of the passivity (3).
    #[inline(always)]
    pub fn kappa(&self, s: &State<T>) -> T {
        self.kappa_v(s[V]) + self.inertia * s[W] * s[W] * 0.5
    }

    /// The Coriolis term Q(theta') nu of (2); skew-symmetric, so it moves energy between
    /// v and w without creating any.
    #[inline(always)]
    pub fn coriolis(&self, v: T, w: T) -> Vector2<T> {
        let mdw = self.m * self.d * w;
        Vector2::new(-(mdw * w), mdw * v)
    }

    /// The time derivative of the state under the input u = (u_v, u_w): (1) and (2).
    /// `heading` is (sin theta, cos theta), which the caller has already computed.
    #[inline(always)]
    pub fn derivative_with(&self, s: &State<T>, u: Vector2<T>, heading: (T, T)) -> State<T> {
        let (sin, cos) = heading;
        let q_nu = self.coriolis(s[V], s[W]);
        // times 1/m, not over m: the reciprocal is hoisted out of the step loop, and a multiply
        // costs a fraction of a divide (measured: 7 % of a robot-step)
        State::from([
            s[V] * cos,
            s[V] * sin,
            s[W],
            (u[0] - q_nu[0]) * (T::splat(1.0) / self.m),
            (u[1] - q_nu[1]) * (T::splat(1.0) / self.inertia),
        ])
    }

    /// The time derivative of the state under the input u = (u_v, u_w): (1) and (2).
    #[inline(always)]
    pub fn derivative(&self, s: &State<T>, u: Vector2<T>) -> State<T> {
        self.derivative_with(s, u, s[THETA].sin_cos())
    }
}
