//! The passivity-based control law (6) and the closed loop (8)-(9) it produces with the plant.

use nalgebra::Vector2;

use crate::model::{Plant, State, THETA, V, W, X, Y};
use crate::potential::Quadratic;

/// Damping gains b, b_w and the heading spring k_w of (6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    pub b: f64,
    pub b_w: f64,
    pub k_w: f64,
}

/// Everything (6) needs; `decouple = false` drops its first (Coriolis-cancelling) term, so the
/// coupling of (4)-(5) acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlLaw {
    pub plant: Plant,
    pub gains: Gains,
    pub potential: Quadratic,
    pub decouple: bool,
}

impl ControlLaw {
    /// u = (u_v, u_w) of (6), pulling the heading to theta_sigma.
    pub fn u(&self, s: &State, theta_sigma: f64) -> Vector2<f64> {
        let (sin, cos) = s[THETA].sin_cos();
        let grad = self.potential.gradient(s[X], s[Y]);
        let g = &self.gains;
        let feedback = Vector2::new(
            g.b * s[V] + grad[0] * cos + grad[1] * sin,
            g.b_w * s[W] + g.k_w * (s[THETA] - theta_sigma),
        );
        if self.decouple {
            self.plant.coriolis(s[V], s[W]) - feedback
        } else {
            -feedback
        }
    }

    /// The closed-loop vector field: the plant (1)-(2) under (6).
    pub fn closed_loop(&self, s: &State, theta_sigma: f64) -> State {
        self.plant.derivative(s, self.u(s, theta_sigma))
    }
}
