//! Classical fixed-step fourth-order Runge-Kutta.

use nalgebra::{DVector, SVector};

use crate::real::Real;

/// A vector field s' = f(s). The hot path implements it on a struct with an always-inlined
/// `eval`, not as a closure: a closure is compiled apart, without the SIMD instruction set of
/// the kernel that calls it.
pub trait VectorField<T, const N: usize> {
    fn eval(&self, s: &SVector<T, N>) -> SVector<T, N>;
}

impl<T, const N: usize, F: Fn(&SVector<T, N>) -> SVector<T, N>> VectorField<T, N> for F {
    #[inline(always)]
    fn eval(&self, s: &SVector<T, N>) -> SVector<T, N> {
        self(s)
    }
}

/// One RK4 step of s' = f(s) from s over dt.
#[inline(always)]
pub fn rk4_step<T: Real, const N: usize>(
    f: impl VectorField<T, N>,
    s: &SVector<T, N>,
    dt: f64,
) -> SVector<T, N> {
    let k1 = f.eval(s);
    rk4_step_from(f, s, k1, dt)
}

/// One RK4 step whose first stage k1 = f(s) the caller has already evaluated.
#[inline(always)]
pub fn rk4_step_from<T: Real, const N: usize>(
    f: impl VectorField<T, N>,
    s: &SVector<T, N>,
    k1: SVector<T, N>,
    dt: f64,
) -> SVector<T, N> {
    let half = T::splat(0.5 * dt);
    let k2 = f.eval(&(s + k1 * half));
    let k3 = f.eval(&(s + k2 * half));
    let k4 = f.eval(&(s + k3 * T::splat(dt)));
    s + (k1 + (k2 + k3) * T::splat(2.0) + k4) * T::splat(dt / 6.0)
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
