//! The team's navigation potentials of Sec. V: phi_bar_v(p_e) on positions and phi_bar_w(theta_e)
//! on headings, each a sum of quadratic springs over the edges of a graph, and the geometry they
//! induce in p_e space (the level sets and the switching submanifolds T_sigma).
//!
//! Robots are indexed 0..n in chain order; p_e = (p_1 - p_2, ..., p_{n-1} - p_n) is always the
//! chain of consecutive differences (the paper's definition), whichever graph the potential uses.

use std::f64::consts::PI;

use crate::real::Real;

/// Which pairs of robots the springs join.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Graph {
    /// Consecutive robots: phi = k/2 sum_k (q_k - q_{k+1})^2, a function of q_e alone.
    Chain,
    /// Every pair: phi = k/2 sum_{j<k} (q_j - q_k)^2, also a function of q_e.
    Complete,
}

impl Graph {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "chain" => Some(Self::Chain),
            "complete" => Some(Self::Complete),
            _ => None,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Self::Chain => "chain",
            Self::Complete => "complete",
        }
    }

    /// Row k of the graph Laplacian applied to q: sum over the neighbours j of k of (q_k - q_j),
    /// so that d/dq_k of (1/2) sum_edges (q_i - q_j)^2 is this. Generic over [`Real`]: one team,
    /// or a pack of teams of one size in lanes (the same bits in every lane).
    #[inline(always)]
    pub fn laplacian_row<T: Real>(self, q: &[T], k: usize) -> T {
        let zero = T::splat(0.0);
        match self {
            Self::Chain => {
                let before = if k > 0 { q[k] - q[k - 1] } else { zero };
                let after = if k + 1 < q.len() {
                    q[k] - q[k + 1]
                } else {
                    zero
                };
                before + after
            }
            Self::Complete => {
                let mut total = zero;
                for (j, &qj) in q.iter().enumerate() {
                    if j != k {
                        total += q[k] - qj;
                    }
                }
                total
            }
        }
    }

    /// sum over the edges (i, j), i < j, of term(i, j).
    fn edge_sum(self, n: usize, term: impl Fn(usize, usize) -> f64) -> f64 {
        let mut total = 0.0;
        match self {
            Self::Chain => {
                for j in 1..n {
                    total += term(j - 1, j);
                }
            }
            Self::Complete => {
                for i in 0..n {
                    for j in i + 1..n {
                        total += term(i, j);
                    }
                }
            }
        }
        total
    }

    /// sum_edges ||p_i - p_j||^2 of the positions (x, y). Loops, not [`Self::edge_sum`]: a
    /// closure on the pack's hot path is compiled apart, without the kernel's SIMD instructions.
    #[inline(always)]
    pub fn position_springs<T: Real>(self, x: &[T], y: &[T]) -> T {
        #[inline(always)]
        fn spring<T: Real>(x: &[T], y: &[T], i: usize, j: usize) -> T {
            let (dx, dy) = (x[i] - x[j], y[i] - y[j]);
            dx * dx + dy * dy
        }
        let n = x.len();
        let mut total = T::splat(0.0);
        match self {
            Self::Chain => {
                for j in 1..n {
                    total += spring(x, y, j - 1, j);
                }
            }
            Self::Complete => {
                for i in 0..n {
                    for j in i + 1..n {
                        total += spring(x, y, i, j);
                    }
                }
            }
        }
        total
    }

    /// a_hi: the largest eigenvalue of the matrix A for which (1/2) sum_edges ||p_i - p_j||^2
    /// = (1/2) p_e^T (A (x) I_2) p_e. Chain: A = I, so 1. Complete: A = n (E E^T)^{-1} with E
    /// the chain's incidence, whose smallest eigenvalue is 2 - 2 cos(pi/n).
    pub fn level_stiffness(self, n: usize) -> f64 {
        match self {
            Self::Chain => 1.0,
            Self::Complete => n as f64 / (2.0 - 2.0 * (PI / n as f64).cos()),
        }
    }
}

/// phi_bar_v(p_e) with gain k_v and phi_bar_w(theta_e) with gain k_theta, on one graph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Potentials {
    pub graph: Graph,
    pub k_v: f64,
    pub k_theta: f64,
}

impl Potentials {
    /// phi_bar_v = k_v/2 sum_edges ||p_i - p_j||^2.
    pub fn phi_v(&self, x: &[f64], y: &[f64]) -> f64 {
        phi_v(self.graph, self.k_v, x, y)
    }

    /// (d phi_bar_v/dx_k, d phi_bar_v/dy_k), the terms of (16).
    pub fn grad_v(&self, x: &[f64], y: &[f64], k: usize) -> (f64, f64) {
        (
            gradient(self.graph, self.k_v, x, k),
            gradient(self.graph, self.k_v, y, k),
        )
    }

    /// d phi_bar_w / d theta_k, the term of (16).
    pub fn grad_w(&self, theta: &[f64], k: usize) -> f64 {
        gradient(self.graph, self.k_theta, theta, k)
    }

    /// phi_bar_w = k_theta/2 sum_edges (theta_i - theta_j)^2; angles are not wrapped, as in
    /// the single robot's spring k_w (theta - theta_sigma).
    pub fn phi_w(&self, theta: &[f64]) -> f64 {
        let sum = self.graph.edge_sum(theta.len(), |i, j| {
            let d = theta[i] - theta[j];
            d * d
        });
        0.5 * self.k_theta * sum
    }
}

/// phi_bar_v = k_v/2 sum_edges ||p_i - p_j||^2, for one team or a pack (k_v per lane).
#[inline(always)]
pub fn phi_v<T: Real>(graph: Graph, k_v: T, x: &[T], y: &[T]) -> T {
    T::splat(0.5) * k_v * graph.position_springs(x, y)
}

/// d/dq_k of gain/2 sum_edges (q_i - q_j)^2: gain times row k of the Laplacian, the terms of
/// (16), for one team or a pack (a gain per lane).
#[inline(always)]
pub fn gradient<T: Real>(graph: Graph, gain: T, q: &[T], k: usize) -> T {
    gain * graph.laplacian_row(q, k)
}

/// ||p_e||, the Euclidean norm of p_e in R^{2(n-1)}.
pub fn p_e_norm(x: &[f64], y: &[f64]) -> f64 {
    x.windows(2)
        .zip(y.windows(2))
        .map(|(x, y)| {
            let (dx, dy) = (x[0] - x[1], y[0] - y[1]);
            dx * dx + dy * dy
        })
        .sum::<f64>()
        .sqrt()
}

/// ||theta_e||, the Euclidean norm of theta_e in R^{n-1}.
pub fn theta_e_norm(theta: &[f64]) -> f64 {
    theta
        .windows(2)
        .map(|t| (t[0] - t[1]) * (t[0] - t[1]))
        .sum::<f64>()
        .sqrt()
}

/// The Euclidean distance in p_e space from p_e to T_sigma.
///
/// For a connected graph, d phi_bar_v/dx c + d phi_bar_v/dy s = k_v L (x c + y s) vanishes iff
/// every robot has the same projection on (c, s) = (cos theta_sigma, sin theta_sigma), i.e. iff
/// every difference e_k = p_k - p_{k+1} is normal to (c, s). So T_sigma is the linear subspace
/// {e_k . (c, s) = 0 for all k} of p_e space, the same for chain and complete graph, and the
/// distance to it is ||(x_e c + y_e s)||, the norm of the n - 1 projections.
pub fn dist_to_t_sigma(x: &[f64], y: &[f64], theta_sigma: f64) -> f64 {
    let (sin, cos) = theta_sigma.sin_cos();
    dist_along(x, y, (cos, sin))
}

/// dist(p_e, T_sigma) given the unit normal (cos theta_sigma, sin theta_sigma), for one team
/// or a pack (a normal per lane).
#[inline(always)]
pub fn dist_along<T: Real>(x: &[T], y: &[T], (cos, sin): (T, T)) -> T {
    let mut total = T::splat(0.0);
    for k in 1..x.len() {
        let p = (x[k - 1] - x[k]) * cos + (y[k - 1] - y[k]) * sin;
        total += p * p;
    }
    total.sqrt()
}
