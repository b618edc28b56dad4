//! The constants of Theorem 1 for the quadratic potential: the bound (15) on c_m and the
//! kinetic-energy threshold of condition 1).

use std::f64::consts::PI;

/// psi_o of (15): the angle in [0, pi/2] between the lines M_1 and M_2, whose normals are at
/// theta1 and theta2.
pub fn psi_o(theta1: f64, theta2: f64) -> f64 {
    let diff = (theta2 - theta1).rem_euclid(PI);
    diff.min(PI - diff)
}

/// The bound (15): c_m <= alpha [sin(psi_o - dpsi) - sin(dpsi)], alpha = sqrt(2/k_v),
/// dpsi = asin(delta_m / (alpha delta_o)). NaN when the strip is wider than the level set.
pub fn cm_bound(k_v: f64, theta1: f64, theta2: f64, delta_o: f64, delta_m: f64) -> f64 {
    let alpha = (2.0 / k_v).sqrt();
    let ratio = delta_m / (alpha * delta_o);
    if ratio > 1.0 {
        return f64::NAN;
    }
    let dpsi = ratio.asin();
    alpha * ((psi_o(theta1, theta2) - dpsi).sin() - dpsi.sin())
}

/// Condition 1) of Theorem 1: kappa_v <= 2 b^2 c_m^2 delta_o^2 / m.
pub fn kappa_max(b: f64, c_m: f64, delta_o: f64, m: f64) -> f64 {
    2.0 * b * b * c_m * c_m * delta_o * delta_o / m
}
