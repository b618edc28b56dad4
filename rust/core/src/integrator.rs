//! Classical fixed-step fourth-order Runge-Kutta.

use nalgebra::{DVector, SVector};

use crate::model::{State, THETA};
use crate::real::{Real, turn};

/// A vector field s' = f(s). A field on the hot path is a struct with an always-inlined method
/// (the run's is a [`HeadingField`]), not a closure: a closure is compiled apart, without the
/// SIMD instruction set of the kernel that calls it.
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
    let half = T::splat(0.5 * dt);
    let k1 = f.eval(s);
    let k2 = f.eval(&(s + k1 * half));
    let k3 = f.eval(&(s + k2 * half));
    let k4 = f.eval(&(s + k3 * T::splat(dt)));
    s + (k1 + (k2 + k3) * T::splat(2.0) + k4) * T::splat(dt / 6.0)
}

/// The robot's vector field with (sin, cos) of the heading passed in by the caller, and a rate
/// r(s) integrated alongside by the same RK4 (the run's: the dissipation of (10)).
pub trait HeadingField<T> {
    fn eval_with(&self, s: &State<T>, heading: (T, T)) -> State<T>;
    fn rate(&self, s: &State<T>) -> T;
    /// The field a time tau after the step's start, for a field that depends on time (the
    /// rotating reference); the same as [`HeadingField::eval_with`] for one that does not.
    #[inline(always)]
    fn eval_at(&self, s: &State<T>, heading: (T, T), tau: T) -> State<T> {
        let _ = tau;
        self.eval_with(s, heading)
    }
    /// The rate a time tau after the step's start (the rotating reference's work on the
    /// spring); the same as [`HeadingField::rate`] for a field that does not depend on time.
    #[inline(always)]
    fn rate_at(&self, s: &State<T>, tau: T) -> T {
        let _ = tau;
        self.rate(s)
    }
}

/// One RK4 stage: the field at z = s + h k and at the time h after the step's start, its heading
/// `heading` (of s) turned through h k_theta, and the rate at z.
#[inline(always)]
fn stage<T: Real>(
    f: &impl HeadingField<T>,
    s: &State<T>,
    heading: (T, T),
    k: &State<T>,
    h: T,
) -> (State<T>, T) {
    let z = s + k * h;
    (
        f.eval_at(&z, turn(heading, k[THETA] * h, z[THETA]), h),
        f.rate_at(&z, h),
    )
}

/// One RK4 step whose first stage k1 = f(s) the caller has already evaluated with `heading` =
/// (sin, cos) of s's theta. The later stages turn that heading through their increment of theta
/// (see [`turn`]) instead of reducing a fresh angle: one sin/cos reduction per step, not four.
/// Also returns the integral of f.rate over the step with RK4's weights on the same stages
/// (what RK4 would give for the rate appended to the state).
#[inline(always)]
pub fn rk4_step_from<T: Real>(
    f: &impl HeadingField<T>,
    s: &State<T>,
    heading: (T, T),
    k1: State<T>,
    dt: f64,
) -> (State<T>, T) {
    rk4_step_by(f, s, heading, k1, T::splat(dt))
}

/// [`rk4_step_from`] with a step of its own in each lane (the pieces of a step split at an
/// event). Bit for bit the same as it where h is dt: h/2 and h/6 round as 0.5 dt and dt/6 do.
#[inline(always)]
pub fn rk4_step_by<T: Real>(
    f: &impl HeadingField<T>,
    s: &State<T>,
    heading: (T, T),
    k1: State<T>,
    h: T,
) -> (State<T>, T) {
    let half = h * 0.5;
    let (k2, r2) = stage(f, s, heading, &k1, half);
    let (k3, r3) = stage(f, s, heading, &k2, half);
    let (k4, r4) = stage(f, s, heading, &k3, h);
    let sixth = h / T::splat(6.0);
    let step = s + (k1 + (k2 + k3) * T::splat(2.0) + k4) * sixth;
    let r1 = f.rate_at(s, T::splat(0.0));
    (step, (r1 + (r2 + r3) * T::splat(2.0) + r4) * sixth)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ClosedLoop, ControlLaw, Gains};
    use crate::model::{Plant, W};
    use crate::potential::Quadratic;

    struct Field<'a>(&'a ControlLaw);

    impl HeadingField<f64> for Field<'_> {
        fn eval_with(&self, s: &State, heading: (f64, f64)) -> State {
            let u = self.0.u_with(s, 0.4, heading);
            self.0.plant.derivative_with(s, u, heading)
        }
        fn rate(&self, _: &State) -> f64 {
            0.0
        }
    }

    /// The step of the run (turned headings) is RK4 itself: it stays within rounding of the
    /// step that takes a fresh sin/cos at every stage, over thousands of steps.
    #[test]
    fn turned_stages_make_the_same_rk4_step() {
        let plant = Plant {
            m: 1.2,
            inertia: 0.7,
            d: 0.3,
        };
        let law = ControlLaw {
            plant,
            estimate: plant,
            gains: Gains {
                b: 2.0,
                b_w: 1.5,
                k_w: 9.0,
            },
            potential: Quadratic {
                k_v: 3.0,
                x_d: 0.2,
                y_d: -0.1,
            },
            decouple: true,
        };
        let fresh = ClosedLoop {
            law: &law,
            theta_sigma: 0.4,
        };
        let dt = 2e-2; // large turns per stage: w reaches several rad/s
        let (mut a, mut b) = (State::from([1.0, -0.5, 3.0, 0.4, -6.0]), State::zeros());
        b.copy_from(&a);
        let mut worst: f64 = 0.0;
        for _ in 0..2000 {
            a = rk4_step(fresh, &a, dt);
            let heading = b[THETA].sin_cos();
            let k1 = Field(&law).eval_with(&b, heading);
            b = rk4_step_from(&Field(&law), &b, heading, k1, dt).0;
            worst = worst.max((a - b).amax());
        }
        assert!(worst < 1e-13, "worst deviation {worst:e}");
        assert!(b.iter().all(|c| c.is_finite()) && b[W].abs() < 1e-3); // it did settle
    }
}
