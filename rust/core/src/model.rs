//! The wheeled mobile robot: kinematics (1) and dynamics (2) projected on the admissible
//! distribution, with the centre of mass a distance d ahead of the geometric centre.

use nalgebra::{SVector, Vector2};

/// (x, y, theta, v, w): position of the geometric centre, heading, forward and angular velocity.
pub type State = SVector<f64, 5>;

/// Index names for the components of a [`State`].
pub const X: usize = 0;
pub const Y: usize = 1;
pub const THETA: usize = 2;
pub const V: usize = 3;
pub const W: usize = 4;

/// The inertial parameters of the plant (2): D = diag(m, I), Q from m d theta'.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    pub m: f64,
    pub inertia: f64,
    pub d: f64,
}

impl Plant {
    /// kappa_v = m v^2 / 2, the kinetic energy of the forward motion (4).
    pub fn kappa_v(&self, v: f64) -> f64 {
        0.5 * self.m * v * v
    }

    /// kappa = m v^2/2 + I w^2/2, the storage function of the passivity (3).
    pub fn kappa(&self, s: &State) -> f64 {
        self.kappa_v(s[V]) + 0.5 * self.inertia * s[W] * s[W]
    }

    /// The Coriolis term Q(theta') nu of (2); skew-symmetric, so it moves energy between
    /// v and w without creating any.
    pub fn coriolis(&self, v: f64, w: f64) -> Vector2<f64> {
        let mdw = self.m * self.d * w;
        Vector2::new(-mdw * w, mdw * v)
    }

    /// The time derivative of the state under the input u = (u_v, u_w): (1) and (2).
    pub fn derivative(&self, s: &State, u: Vector2<f64>) -> State {
        let (sin, cos) = s[THETA].sin_cos();
        let q_nu = self.coriolis(s[V], s[W]);
        State::from([
            s[V] * cos,
            s[V] * sin,
            s[W],
            (u[0] - q_nu[0]) / self.m,
            (u[1] - q_nu[1]) / self.inertia,
        ])
    }
}
