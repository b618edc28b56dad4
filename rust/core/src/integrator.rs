//! Classical fixed-step fourth-order Runge-Kutta.

use nalgebra::{DVector, SVector};

/// One RK4 step of s' = f(s) from s over dt.
pub fn rk4_step<const N: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
    s: &SVector<f64, N>,
    dt: f64,
) -> SVector<f64, N> {
    let half = 0.5 * dt;
    let k1 = f(s);
    let k2 = f(&(s + k1 * half));
    let k3 = f(&(s + k2 * half));
    let k4 = f(&(s + k3 * dt));
    s + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0)
}

/// One RK4 step for a state whose size is known only at run time (a team of n robots).
pub fn rk4_step_dyn(
    f: impl Fn(&DVector<f64>) -> DVector<f64>,
    s: &DVector<f64>,
    dt: f64,
) -> DVector<f64> {
    let half = 0.5 * dt;
    let k1 = f(s);
    let k2 = f(&(s + &k1 * half));
    let k3 = f(&(s + &k2 * half));
    let k4 = f(&(s + &k3 * dt));
    s + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0)
}
