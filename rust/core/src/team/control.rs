//! The coordination control of Sec. V: each robot runs (6) with its second term replaced by (16),
//! and the closed loop of the whole team that this produces with the plants (1)-(2).

use nalgebra::{DVector, Vector2};

use crate::control::Gains;
use crate::model::{Plant, State};
use crate::real::sin_cos_unfused;
use crate::team::potentials::Potentials;

/// Index of the blocks of a team's state, which is coordinate-major: component c of robot k is
/// at c n + k (c = X, Y, THETA, V, W of crate::model).
pub fn blocks(s: &DVector<f64>) -> [&[f64]; 5] {
    let n = s.len() / 5;
    let all = s.as_slice();
    [0, 1, 2, 3, 4].map(|c| &all[c * n..(c + 1) * n])
}

/// Everything (6) with (16) needs, for every robot of one team.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamLaw {
    pub plants: Vec<Plant>,
    pub gains: Gains,
    pub potentials: Potentials,
    /// Keep the Coriolis-cancelling first term of (6).
    pub decouple: bool,
}

impl TeamLaw {
    /// u_k = (u_v, u_w) of robot k: (6) with its second term replaced by (16); `heading` is
    /// (sin theta_k, cos theta_k).
    pub fn u(
        &self,
        s: &DVector<f64>,
        k: usize,
        theta_sigma: f64,
        heading: (f64, f64),
    ) -> Vector2<f64> {
        let [x, y, theta, v, w] = blocks(s);
        let (gx, gy) = self.potentials.grad_v(x, y, k);
        let gw = self.potentials.grad_w(theta, k);
        let (sin, cos) = heading;
        let g = &self.gains;
        let feedback = Vector2::new(
            g.b * v[k] + gx * cos + gy * sin,
            g.b_w * w[k] + gw + g.k_w * (theta[k] - theta_sigma),
        ); // (16)
        if self.decouple {
            self.plants[k].coriolis(v[k], w[k]) - feedback // (6)
        } else {
            -feedback
        }
    }

    /// The closed-loop vector field of the team: each plant (1)-(2) under its u_k.
    pub fn closed_loop(&self, s: &DVector<f64>, theta_sigma: f64) -> DVector<f64> {
        let n = self.plants.len();
        let [x, y, theta, v, w] = blocks(s);
        let mut out = DVector::zeros(5 * n);
        for (k, plant) in self.plants.iter().enumerate() {
            let state = State::from([x[k], y[k], theta[k], v[k], w[k]]);
            // The model's sin/cos, unfused: this scalar code is not compiled with FMA.
            let heading = sin_cos_unfused(theta[k]);
            let ds = plant.derivative_with(&state, self.u(s, k, theta_sigma, heading), heading);
            for (c, value) in ds.iter().enumerate() {
                out[c * n + k] = *value;
            }
        }
        out
    }
}
