//! The coordination control of Sec. V: each robot runs (6) with its second term replaced by (16),
//! and the closed loop of the whole team that this produces with the plants (1)-(2). Generic over
//! [`Real`]: one team (`f64`), or L teams of one size in lanes (`Lanes<L>`), lane by lane the same
//! arithmetic, so a team's bits do not depend on its pack mates.

use nalgebra::DVector;

use crate::real::Real;
use crate::team::potentials::{Graph, gradient};

/// The blocks of a team's state, which is coordinate-major: component c of robot k is at c n + k
/// (c = X, Y, THETA, V, W of crate::model).
pub fn blocks(s: &DVector<f64>) -> [&[f64]; 5] {
    let n = s.len() / 5;
    let all = s.as_slice();
    [0, 1, 2, 3, 4].map(|c| &all[c * n..(c + 1) * n])
}

/// Everything (6) with (16) needs, for every robot of a team (or of L teams, lane by lane).
/// A team's state is coordinate-major: component c of robot k is at c n + k (c = X, Y, THETA,
/// V, W of crate::model).
#[derive(Debug, Clone, PartialEq)]
pub struct TeamLaw<T> {
    pub graph: Graph,
    /// m_k d_k, 1/m_k and 1/I_k of each robot k (the reciprocals hoisted out of the steps, as
    /// the robots' plant does).
    pub md: Vec<T>,
    pub inv_m: Vec<T>,
    pub inv_inertia: Vec<T>,
    /// The team-level gains of (16) and of the potentials.
    pub b: T,
    pub b_w: T,
    pub k_w: T,
    pub k_v: T,
    pub k_theta: T,
    /// Keep the Coriolis-cancelling first term of (6).
    pub decouple: bool,
}

impl<T: Real> TeamLaw<T> {
    pub fn n(&self) -> usize {
        self.md.len()
    }

    /// `out` = the closed-loop vector field of the team at `s`: each plant (1)-(2) under its u_k,
    /// (6) with its second term replaced by (16); `headings[k]` is (sin, cos) of theta_k.
    #[inline(always)]
    pub fn derivative(&self, s: &[T], headings: &[(T, T)], theta_sigma: T, out: &mut [T]) {
        let n = self.n();
        let (x, y, theta, v, w) = (
            &s[..n],
            &s[n..2 * n],
            &s[2 * n..3 * n],
            &s[3 * n..4 * n],
            &s[4 * n..5 * n],
        );
        let out = &mut out[..5 * n];
        let headings = &headings[..n];
        for k in 0..n {
            let (sin, cos) = headings[k];
            let gx = gradient(self.graph, self.k_v, x, k); // d phi_bar_v / dx_k
            let gy = gradient(self.graph, self.k_v, y, k);
            let gw = gradient(self.graph, self.k_theta, theta, k); // d phi_bar_w / d theta_k
            let feedback_v = self.b * v[k] + gx * cos + gy * sin; // (16)
            let feedback_w = self.b_w * w[k] + gw + self.k_w * (theta[k] - theta_sigma);
            // Q(theta') nu of (2), as the robots' plant computes it
            let mdw = self.md[k] * w[k];
            let (q_v, q_w) = (-(mdw * w[k]), mdw * v[k]);
            let (u_v, u_w) = if self.decouple {
                (q_v - feedback_v, q_w - feedback_w) // (6)
            } else {
                (-feedback_v, -feedback_w)
            };
            out[k] = v[k] * cos;
            out[n + k] = v[k] * sin;
            out[2 * n + k] = w[k];
            out[3 * n + k] = (u_v - q_v) * self.inv_m[k];
            out[4 * n + k] = (u_w - q_w) * self.inv_inertia[k];
        }
    }
}
