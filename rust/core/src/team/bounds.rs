//! The constants of the team's centralized supervisor, Theorem 1 carried over to p_e space
//! (Sec. V); the supervisor itself is [`crate::team::params::Team::supervisor`].
//!
//! The decision itself is the single robot's ([`crate::supervisor::Supervisor`]) with team
//! quantities put in: kappa_bar_v = sum_k m_k v_k^2 / 2 for kappa_v, phi_bar_v(p_e) for phi_v,
//! and dist(p_e, T_sigma) in p_e space for dist((x, y), M_sigma). What changes are the two
//! constants, derived here.
//!
//! Condition 1). Between switchings, sum_k b v_k^2 >= (b / lambda) ||v_e||^2 = b_bar ||v_e||^2,
//! where lambda = 2 + 2 cos(pi/n) is the largest eigenvalue of E^T E for the chain incidence E
//! (v_e = E v componentwise, so ||v_e||^2 <= lambda sum_k v_k^2). Likewise kappa_bar_v >=
//! (m_min / lambda) ||v_e||^2 / 2, so m_bar = m_min / lambda plays the robot's m in Lemma 1 on
//! p_e space, whose threshold 2 b_bar^2 D^2 / m_bar with D > c_m delta_o gives
//! kappa_max = 2 b^2 c_m^2 delta_o^2 / (lambda m_min).
//!
//! The bound on c_m. With phi_bar_v = k_v/2 p_e^T (A (x) I_2) p_e and a_hi = lambda_max(A),
//! sqrt(phi_bar_v) <= ||p_e|| / alpha_hi with alpha_hi = sqrt(2 / (k_v a_hi)), and outside the
//! level set ||p_e|| > alpha_hi delta_o. Writing p_e as the 2 x (n-1) matrix of its differences,
//! its distances to T_1 and T_2 are the norms of its projections on the two normals, so the worst
//! case is the planar one of (15): c_m = cm_bound(k_v a_hi, theta1, theta2, delta_o, delta_m).
//! For the chain (A = I) this is the single robot's bound exactly.

use std::f64::consts::PI;

use crate::bounds::cm_bound;
use crate::team::potentials::Potentials;

/// lambda = 2 + 2 cos(pi/n): ||v_e||^2 <= lambda sum_k v_k^2 for the chain differences v_e.
pub fn velocity_gain(n: usize) -> f64 {
    2.0 + 2.0 * (PI / n as f64).cos()
}

/// The team's condition 1): kappa_bar_v <= 2 b^2 c_m^2 delta_o^2 / (lambda m_min).
pub fn kappa_max_team(b: f64, c_m: f64, delta_o: f64, m_min: f64, n: usize) -> f64 {
    2.0 * b * b * c_m * c_m * delta_o * delta_o / (velocity_gain(n) * m_min)
}

/// The bound (15) carried to p_e space: cm_bound with k_v scaled by a_hi of the graph.
pub fn cm_bound_team(
    potentials: &Potentials,
    n: usize,
    theta: [f64; 2],
    delta_o: f64,
    delta_m: f64,
) -> f64 {
    let stiffness = potentials.k_v * potentials.graph.level_stiffness(n);
    cm_bound(stiffness, theta[0], theta[1], delta_o, delta_m)
}
